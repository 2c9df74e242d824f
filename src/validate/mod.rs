//! `handclasp validate`: canonical contact and compliance experiments run with a scene's own
//! physics settings, each against a closed-form prediction, so that a user can see whether
//! the engine and the cell obey the mechanics the testbed's claims rest on.
//!
//! The experiments: `block-slip-onset`, `block-hold-drift`, `finger-slip-onset`,
//! `finger-wedge-onset`, `grip-force`, `float-compliance` (per gripper axis), `arm-stiffness`
//! (per world axis), `clasp-pull-out` and `clasp-hold-drift` (per signed clasp axis),
//! `clasp-centring` and `clasp-centring-time` (across each groove). Conventions: SI units
//! inside; reported in the unit named per experiment (`N`, `um/s`, `mm`, `um`, `s`).
//!
//! [`cross_slip`] is not a row: it shows where Rapier's friction departs from Coulomb's (a
//! sliding multibody contact's friction does not point against its slip).

pub use crate::sim::cross_slip;

use nalgebra::Vector3;
use serde::Serialize;

use crate::plan::{ClaspPlan, plan_all};
use crate::scene::{Disturbance, LoadFrame, Pushed, Scene, SoftFloat, SoftFloatJoints};
use crate::sim::rig::{
    BlockRig, WedgeRig, arm_mass_matrix, finger_contact_forces, finger_mass_kg, finger_side, grip_contact_forces,
};
use crate::sim::{Cell, Event, Observer, Phase, SimError, clasp_frame, probe_centre, probe_in_fingers, run_clasps};

/// How a tolerance is meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ToleranceKind {
    /// `|measured - predicted| <= tolerance * |predicted|`.
    Relative,
    /// `|measured - predicted| <= tolerance`, or for a drift `measured <= tolerance`.
    Absolute,
}

/// One experiment's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Experiment {
    /// Name, as in the README (`block-slip-onset`, ...).
    pub name: String,
    /// The gripper axis (`x`, `y`, `z`) for per-axis experiments.
    pub axis: Option<String>,
    /// What the simulation gave.
    pub measured: f64,
    /// What mechanics predicts.
    pub predicted: f64,
    /// Unit of both.
    pub unit: String,
    /// Tolerance.
    pub tolerance: f64,
    /// How the tolerance is meant.
    pub tolerance_kind: ToleranceKind,
    /// Whether the measurement is within it.
    pub pass: bool,
}

impl Experiment {
    fn new(
        name: &str,
        axis: Option<&str>,
        measured: f64,
        predicted: f64,
        unit: &str,
        tolerance: f64,
        kind: ToleranceKind,
    ) -> Self {
        let pass = measured.is_finite()
            && match kind {
                ToleranceKind::Relative => (measured - predicted).abs() <= tolerance * predicted.abs(),
                ToleranceKind::Absolute => (measured - predicted).abs() <= tolerance,
            };
        Experiment {
            name: name.into(),
            axis: axis.map(String::from),
            measured,
            predicted,
            unit: unit.into(),
            tolerance,
            tolerance_kind: kind,
            pass,
        }
    }
}

/// All experiments of one scene.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Scene name.
    pub scene: String,
    /// The experiments, in run order.
    pub experiments: Vec<Experiment>,
}

impl Report {
    /// Whether every experiment passed.
    pub fn pass(&self) -> bool {
        self.experiments.iter().all(|e| e.pass)
    }

    /// The table printed on stdout.
    pub fn table(&self) -> String {
        let mut s = format!("validate {}:\n", self.scene);
        s.push_str("  experiment          axis   measured    predicted   unit   tolerance      result\n");
        for e in &self.experiments {
            let tol = match e.tolerance_kind {
                ToleranceKind::Relative => format!("{:.0}% rel", e.tolerance * 100.0),
                ToleranceKind::Absolute => {
                    // three decimals at most: 1, 0.05, 0.072
                    let t = format!("{:.3}", e.tolerance);
                    format!("{} abs", t.trim_end_matches('0').trim_end_matches('.'))
                }
            };
            s.push_str(&format!(
                "  {:<19} {:<5} {:>10.4} {:>12.4}   {:<6} {:<14} {}\n",
                e.name,
                e.axis.as_deref().unwrap_or("-"),
                e.measured,
                e.predicted,
                e.unit,
                tol,
                if e.pass { "pass" } else { "FAIL" }
            ));
        }
        s
    }
}

/// Runs every built experiment at the scene's physics.
pub fn validate(scene: &Scene) -> Result<Report, SimError> {
    validate_with_progress(scene, &mut |_, _, _| {})
}

/// [`validate`], telling `progress` each stage as it starts: `(stage, index, stages)`.
pub fn validate_with_progress(scene: &Scene, progress: &mut dyn FnMut(&str, usize, usize)) -> Result<Report, SimError> {
    const STAGES: [&str; 8] = [
        "block on a plate",
        "block under a finger",
        "finger wedge",
        "grip force",
        "float compliance",
        "arm stiffness",
        "clasp pull-out and hold",
        "clasp centring",
    ];
    let mut stage = 0;
    let mut next = |progress: &mut dyn FnMut(&str, usize, usize)| {
        progress(STAGES[stage], stage, STAGES.len());
        stage += 1;
    };
    next(progress);
    let mut experiments = block_experiments(scene)?;
    next(progress);
    experiments.push(finger_slip_onset(scene)?);
    next(progress);
    experiments.push(finger_wedge_onset(scene)?);
    next(progress);
    experiments.push(grip_force(scene)?);
    next(progress);
    experiments.extend(float_compliance(scene)?);
    next(progress);
    experiments.extend(arm_stiffness(scene)?);
    next(progress);
    experiments.extend(clasp_load_experiments(scene)?);
    next(progress);
    experiments.extend(clasp_centring(scene)?);
    Ok(Report { scene: scene.name.clone(), experiments })
}

/// The push protocol: settle 0.5 s, hold at 0.8 `capacity` for 5 s (the drift over its last
/// 4 s, um/s), then ramp to 1.5 `capacity` over 15 s; the onset is the push when the block has
/// moved 50 um from where the ramp began. `each_step` applies any other load before a step.
fn push_protocol(
    rig: &mut BlockRig,
    capacity: f64,
    dt: f64,
    row: &str,
    mut each_step: impl FnMut(&mut BlockRig),
) -> Result<(f64, f64), SimError> {
    let push_dir = rig.push_dir();
    let position = |w: &BlockRig| w.position();
    let mut watch = Watch::new(row, dt);
    let mut push = |w: &mut BlockRig, f: f64| {
        w.push(f);
        each_step(w);
        let diverged = w.step(Watch::MAX_SPEED_M_S);
        watch.check(diverged)
    };
    let world = rig;
    for _ in 0..(0.5 / dt) as usize {
        push(world, 0.0)?;
    }
    let hold_steps = (5.0 / dt) as usize;
    let mut at_1s = Vector3::zeros();
    for k in 0..hold_steps {
        push(world, 0.8 * capacity)?;
        if k == (1.0 / dt) as usize {
            at_1s = position(world);
        }
    }
    let drift_um_s = (position(world) - at_1s).dot(&push_dir).abs() / 4.0 * 1e6;
    let start = position(world);
    let ramp_steps = (15.0 / dt) as usize;
    for k in 0..ramp_steps {
        let f = capacity * (0.8 + 0.7 * k as f64 / ramp_steps as f64);
        push(world, f)?;
        if (position(world) - start).dot(&push_dir) > 50e-6 {
            return Ok((f, drift_um_s));
        }
    }
    Ok((f64::NAN, drift_um_s))
}

/// Steps a rig's world and refuses a step that leaves physics, naming the experiment and the
/// simulated time: a diverged rig's numbers are no measurement.
struct Watch<'a> {
    row: &'a str,
    dt: f64,
    t_s: f64,
}

impl<'a> Watch<'a> {
    /// No rig body moves faster than this (m/s): the blocks and fingers creep at um/s.
    const MAX_SPEED_M_S: f64 = 5.0;

    fn new(row: &'a str, dt: f64) -> Self {
        Watch { row, dt, t_s: 0.0 }
    }

    /// After a step: `diverged` is what left physics in it, if anything.
    fn check(&mut self, diverged: Option<String>) -> Result<(), SimError> {
        self.t_s += self.dt;
        match diverged {
            Some(m) => Err(SimError::Diverged {
                experiment: self.row.into(),
                message: format!("at t = {:.3} s: {m}", self.t_s),
            }),
            None => Ok(()),
        }
    }
}

/// A clasp of an experiment: a diverged simulation is an error naming the experiment; any
/// other failure leaves the experiment's measurement missing (NaN, a failed row).
fn clasp_ran(r: Result<crate::sim::SimRun, crate::sim::ClaspFailure>, row: &str) -> Result<(), SimError> {
    match r {
        Err(f) if f.kind == crate::sim::FailureKind::Diverged => {
            Err(SimError::Diverged { experiment: row.into(), message: f.message })
        }
        _ => Ok(()),
    }
}

/// A cell step of an experiment, refused with the experiment's name if it diverges.
fn cell_step(cell: &mut Cell, row: &str) -> Result<(), SimError> {
    cell.step().map_err(|d| SimError::Diverged { experiment: row.into(), message: d.to_string() })
}

/// `block-slip-onset` and `block-hold-drift`: the block on the plate, friction `mu` = finger
/// friction x probe friction (the clasp's), pushed horizontally at its centre of mass.
/// Coulomb: it stays while the push is below `mu m g` and slides above; onset within 10%,
/// hold drift below 1 um/s.
fn block_experiments(scene: &Scene) -> Result<Vec<Experiment>, SimError> {
    let mu = scene.physics.finger_friction * scene.physics.probe_friction;
    let g = scene.physics.gravity.norm();
    let mut rig = BlockRig::new(&scene.physics, mu);
    let capacity = mu * 1.0 * g;
    let (onset, drift_um_s) = push_protocol(&mut rig, capacity, scene.physics.dt_s, "block-slip-onset", |_| {})?;
    Ok(vec![
        Experiment::new("block-slip-onset", None, onset, capacity, "N", 0.10, ToleranceKind::Relative),
        Experiment::new("block-hold-drift", None, drift_um_s, 0.0, "um/s", 1.0, ToleranceKind::Absolute),
    ])
}

/// `finger-slip-onset`: the same block pressed onto the plate by a multibody finger (another
/// solver path: a fixed root and a 0.05 kg finger on a prismatic joint along gravity), pushed
/// down with the scene's grip force `N`, applied as a force pair between the finger and its
/// root (as the gripper's drive). Friction `mu` at both faces, and the finger cannot follow
/// the block sideways, so Coulomb's onset is `mu (m g + N) + mu N`; 10%.
fn finger_slip_onset(scene: &Scene) -> Result<Experiment, SimError> {
    let mu = scene.physics.finger_friction * scene.physics.probe_friction;
    let g = scene.physics.gravity.norm();
    let press = scene.controller.grip_force_n;
    let mut rig = BlockRig::new(&scene.physics, mu);
    let finger = rig.add_pressing_finger(press);
    let capacity = mu * (1.0 * g + press) + mu * press;
    let (onset, _) = push_protocol(&mut rig, capacity, scene.physics.dt_s, "finger-slip-onset", |w| w.press(&finger))?;
    Ok(Experiment::new("finger-slip-onset", None, onset, capacity, "N", 0.10, ToleranceKind::Relative))
}

/// `finger-wedge-onset`: one of the clasp's V-groove fingers (finger 1's two walls at 45
/// degrees, as in `robots/gripper.urdf`) on a prismatic joint, pushed onto a fixed 30 mm
/// ball with the scene's grip force `F` as a force pair with its carriage; the carriage, on
/// a prismatic joint across the groove (a multibody chain: fixed root, 1 kg carriage, 0.05 kg
/// finger), is pushed with a ramp to 1.5 times the wedge's capacity over 12 s. The ball can
/// only leave by sliding up one wall while the finger opens against `F`: Coulomb's wedge
/// holds until `F (1 + mu) / (1 - mu)`; the onset (the push when the finger has opened by
/// 50 um) against it; 10%. The clasp's pull-out across a groove adds the other
/// finger's friction to this.
fn finger_wedge_onset(scene: &Scene) -> Result<Experiment, SimError> {
    let mu = scene.physics.finger_friction * scene.physics.probe_friction;
    let grip = scene.controller.grip_force_n;
    let capacity = if mu < 1.0 { grip * (1.0 + mu) / (1.0 - mu) } else { f64::INFINITY };
    let mut w = WedgeRig::new(&scene.physics);
    let dt = scene.physics.dt_s;
    let settle = (1.0 / dt) as usize;
    let ramp = (12.0 / dt) as usize;
    let mut y0 = 0.0;
    let mut onset = f64::NAN;
    let mut watch = Watch::new("finger-wedge-onset", dt);
    for k in 0..settle + ramp {
        let load = if k < settle { 0.0 } else { 1.5 * capacity * (k - settle) as f64 / ramp as f64 };
        w.load(grip, load);
        let diverged = w.step(Watch::MAX_SPEED_M_S);
        watch.check(diverged)?;
        let y = w.finger_opening_m();
        if k == settle {
            y0 = y;
        }
        // the ball rides up a wall: the finger opens
        if k > settle && y - y0 > SLIP_ONSET_M {
            onset = load;
            break;
        }
    }
    Ok(Experiment::new("finger-wedge-onset", None, onset, capacity, "N", 0.10, ToleranceKind::Relative))
}

/// Records the finger forces along the closing axis at the first clasp's readings.
struct GripProbe {
    measured: Option<f64>,
}

/// The contact force of each finger on the probe along the gripper's closing axis (y, N), from
/// [`contact_forces`].
fn finger_closing_forces(cell: &Cell) -> Vec<f64> {
    cell.b
        .fingers()
        .iter()
        .map(|f| finger_contact_forces(cell, f).iter().map(|(_, force)| force).sum::<Vector3<f64>>().y.abs())
        .collect()
}

impl Observer for GripProbe {
    fn event(&mut self, cell: &Cell, event: &Event) {
        if !matches!(event, Event::Read(_)) || self.measured.is_some() {
            return;
        }
        let per_finger = finger_closing_forces(cell);
        if !per_finger.is_empty() {
            self.measured = Some(per_finger.iter().sum::<f64>() / per_finger.len() as f64);
        }
    }
}

/// A scene as one clasp experiment runs it (`edit` applied to a copy), its cell, and its first
/// planned clasp.
fn first_clasp(scene: &Scene, edit: impl FnOnce(&mut Scene)) -> Result<(Scene, Cell, ClaspPlan), SimError> {
    let mut one = scene.clone();
    edit(&mut one);
    let cell = Cell::new(&one)?;
    let model_err = |message: String| SimError::Model { robot: "B".into(), message };
    let plans = plan_all(&cell.a.nominal, &cell.b.nominal, &one.plan_settings())
        .map_err(|e| model_err(one.plan_error(e).to_string()))?;
    let plan = plans.into_iter().next().ok_or_else(|| model_err("the scene plans no clasp".into()))?;
    Ok((one, cell, plan))
}

/// `grip-force`: the scene's gripper closed on the probe at its first clasp; the mean contact
/// force of a finger along the closing axis against the commanded grip force; 5%.
fn grip_force(scene: &Scene) -> Result<Experiment, SimError> {
    let (one, mut cell, plan) = first_clasp(scene, |s| s.motion.retries = 1)?;
    let mut probe = GripProbe { measured: None };
    clasp_ran(run_clasps(&mut cell, &one, std::slice::from_ref(&plan), &mut probe), "grip-force")?;
    let measured = probe.measured.unwrap_or(f64::NAN);
    Ok(Experiment::new("grip-force", None, measured, scene.controller.grip_force_n, "N", 0.05, ToleranceKind::Relative))
}

/// `float-compliance` (per gripper axis): B floating at its first clasp's stand-off, free of
/// any contact, a 0.5 N force at its clasp centre along one of the gripper's axes. The static
/// deflection along the force against the float's compliance: for the Cartesian float
/// `1 / K_t` on that axis; for the joint float `f^T J (K + H)^-1 J^T f` (J the nominal
/// Jacobian, K the floating joint gains, the stiff joints' as they are, H the gravity
/// stiffness: the joint float's gravity feed-forward is taken at the commanded pose, so its
/// soft joints feel the holding torque change as they deflect; left out, the prediction along
/// y at the default clasp was 1.53 mm where B gave 1.77). 10%. Each load acts until the
/// deflection rests (the float's slowest time constant is seconds: its joint damping is
/// heavy along directions that need large wrist motion).
fn float_compliance(scene: &Scene) -> Result<Vec<Experiment>, SimError> {
    let force_n = 0.5;
    let mut out = Vec::new();
    let dt = scene.physics.dt_s;
    let step = |cell: &mut Cell, n: usize| -> Result<(), SimError> {
        for _ in 0..n {
            cell_step(cell, "float-compliance")?;
        }
        Ok(())
    };
    // the deflection under +F and under -F from the same floating start: half their
    // difference, so that a static offset of the float (the gravity model's residual) cancels
    // B floats where it works: at the first planned clasp's stand-off (its home pose is
    // close to a singularity, where the float settles too slowly to measure)
    let q_b = first_clasp(scene, |_| {})?.2.q_b_standoff;
    let deflect = |k: usize, sign: f64| -> Result<(f64, Cell, Vector3<f64>), SimError> {
        let mut cell = Cell::new(scene)?;
        let physical: Vec<f64> = q_b.iter().zip(&cell.b.zero_offsets).map(|(q, o)| q - o).collect();
        cell.b.sim.set_chain_q(&mut cell.world, &physical);
        cell.b.set_command(&q_b);
        step(&mut cell, (0.5 / dt) as usize)?;
        cell.set_soft_float(&scene.controller, true);
        let tcp0 = cell.b.tcp_world(&cell.world);
        let dir_world = tcp0.rotation * Vector3::ith(k, 1.0);
        cell.set_load(Some((Pushed::Gripper, dir_world * (sign * force_n), Vector3::zeros())));
        // until the deflection changes by less than 2 um over 0.5 s (at most 30 s)
        let along =
            |cell: &Cell| (cell.b.tcp_world(&cell.world).translation.vector - tcp0.translation.vector).dot(&dir_world);
        let mut last = along(&cell);
        for _ in 0..60 {
            step(&mut cell, (0.5 / dt) as usize)?;
            let now = along(&cell);
            let settled = (now - last).abs() < 2e-6;
            last = now;
            if settled {
                break;
            }
        }
        let moved = last;
        Ok((moved, cell, dir_world))
    };
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let (plus, cell, dir_world) = deflect(k, 1.0)?;
        let (minus, _, _) = deflect(k, -1.0)?;
        let moved = 0.5 * (plus - minus);
        let predicted = match scene.controller.soft_float {
            SoftFloat::Cartesian { translation_n_per_m, .. } => force_n / translation_n_per_m[k],
            SoftFloat::Joint => {
                let q = cell.b.q_encoder(&cell.world);
                let chain = &cell.b.nominal.chain;
                let j = chain.jacobian(&q);
                let n = q.len();
                let first = match scene.controller.soft_float_joints {
                    SoftFloatJoints::Wrist => n.saturating_sub(3),
                    SoftFloatJoints::All => 0,
                };
                let base_dir = cell.b.sim.world_from_base.rotation.inverse() * dir_world;
                let gains = |i: usize| {
                    scene.controller.arm_stiffness * if i >= first { scene.controller.soft_float_scale } else { 1.0 }
                };
                let gravity = gravity_stiffness(&cell.b, &q, &scene.physics.gravity);
                compliance_along(&j, &base_dir, gains, &gravity) * force_n
            }
        };
        out.push(Experiment::new(
            "float-compliance",
            Some(axis),
            moved * 1e3,
            predicted * 1e3,
            "mm",
            0.10,
            ToleranceKind::Relative,
        ));
    }
    Ok(out)
}

/// A serial arm's translational compliance at its tip along the unit direction `dir` (m/N):
/// `dir^T J_t (K + H)^-1 J_t^T dir` for joint gains `gain(i)` (N m/rad, the diagonal `K`) and
/// the gravity stiffness `H` ([`gravity_stiffness`]), with `J` the geometric Jacobian and
/// `dir` in its base frame; `NaN` where `K + H` is singular (the arm would fall).
fn compliance_along(
    j: &nalgebra::Matrix6xX<f64>,
    dir: &Vector3<f64>,
    gain: impl Fn(usize) -> f64,
    gravity: &nalgebra::DMatrix<f64>,
) -> f64 {
    let n = j.ncols();
    let stiffness = nalgebra::DMatrix::from_fn(n, n, |r, c| if r == c { gain(r) } else { 0.0 }) + gravity;
    let lever: nalgebra::DVector<f64> = j.fixed_rows::<3>(0).transpose() * dir;
    stiffness.lu().solve(&lever).map_or(f64::NAN, |dq| lever.dot(&dq))
}

/// The gravity stiffness of `robot`'s nominal model at joint values `q` (N m/rad): `H = d tau /
/// dq` of the torques that hold it against gravity (central differences, 1e-6 rad). A servo
/// whose gravity feed-forward is fixed (the joint float's and the stiff servos' is taken at
/// the commanded pose, or absent) carries the change of the holding torque with its own
/// deflection, so the joints act as `K + H`: where gravity pulls the arm further as it
/// deflects, `H` softens it. Its potential energy's Hessian, so symmetric.
fn gravity_stiffness(robot: &crate::sim::Robot, q: &[f64], gravity_world: &Vector3<f64>) -> nalgebra::DMatrix<f64> {
    let g = robot.sim.world_from_base.rotation.inverse() * gravity_world;
    let h = 1e-6;
    let n = q.len();
    let mut out = nalgebra::DMatrix::zeros(n, n);
    for c in 0..n {
        let at = |d: f64| {
            let mut qd = q.to_vec();
            qd[c] += d;
            robot.gravity_torques(&qd, &g)
        };
        let (plus, minus) = (at(h), at(-h));
        for r in 0..n {
            out[(r, c)] = (plus[r] - minus[r]) / (2.0 * h);
        }
    }
    (&out + out.transpose()) / 2.0
}

/// `arm-stiffness` (world x, y, z): robot A alone at its first clasp's pose, holding
/// position on its stiff joint servos (gain `K` per joint), a force of 10 N at its TCP (the
/// probe centre), held 2 s. Its static deflection along the force, the mean of those under
/// `+F` and `-F` from the same start (so that gravity's sag cancels), against
/// `f^T J (K + H)^-1 J^T f` (J the nominal Jacobian, H the gravity stiffness, 0.1% of K here;
/// the links themselves are rigid); 10%.
///
/// This is what A's compliance is in every clasp: the probe is pushed by the fingers and B's
/// float, and the calibration's compliance model takes the joints to be springs of gain `K`.
/// Rapier solves a multibody's joint motors with Gauss-Seidel passes and no warm start, so a
/// chain of stiff, heavily damped servos converges only over several passes: at one pass per
/// substep and the damping of 4000 N m s/rad this arm deflected 5 to 13 times the prediction
/// (docs/validate.md), and the clasp's pull-out along -y fell to 0.80 of its capacity.
fn arm_stiffness(scene: &Scene) -> Result<Vec<Experiment>, SimError> {
    let force_n = 10.0;
    let dt = scene.physics.dt_s;
    let q_a = first_clasp(scene, |_| {})?.2.q_a;
    let deflect = |dir: Vector3<f64>| -> Result<f64, SimError> {
        let mut cell = Cell::new(scene)?;
        let physical: Vec<f64> = q_a.iter().zip(&cell.a.zero_offsets).map(|(q, o)| q - o).collect();
        cell.a.sim.set_chain_q(&mut cell.world, &physical);
        cell.a.set_command(&q_a);
        for _ in 0..(1.0 / dt).ceil() as usize {
            cell_step(&mut cell, "arm-stiffness")?;
        }
        let start = cell.a.tcp_world(&cell.world).translation.vector;
        cell.set_load(Some((Pushed::Probe, dir * force_n, Vector3::zeros())));
        for _ in 0..(2.0 / dt).ceil() as usize {
            cell_step(&mut cell, "arm-stiffness")?;
        }
        Ok((cell.a.tcp_world(&cell.world).translation.vector - start).dot(&dir))
    };
    let cell = Cell::new(scene)?;
    let j = cell.a.nominal.chain.jacobian(&q_a);
    let gravity = gravity_stiffness(&cell.a, &q_a, &scene.physics.gravity);
    let mut out = Vec::new();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let dir = Vector3::ith(k, 1.0);
        // each deflection is measured along its own force: their mean cancels gravity's sag
        let moved = 0.5 * (deflect(dir)? + deflect(-dir)?);
        let base_dir = cell.a.sim.world_from_base.rotation.inverse() * dir;
        let predicted = compliance_along(&j, &base_dir, |_| scene.controller.arm_stiffness, &gravity) * force_n;
        out.push(Experiment::new(
            "arm-stiffness",
            Some(axis),
            moved * 1e6,
            predicted * 1e6,
            "um",
            0.10,
            ToleranceKind::Relative,
        ));
    }
    Ok(out)
}

/// One physics step of a clasp under a load (see [`clasp_under_load`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadSample {
    /// Time since the load began (s).
    pub t_s: f64,
    /// The load's size now (N).
    pub load_n: f64,
    /// The probe centre in the clasp frame, less where it was when the load began (m).
    pub probe_in_clasp_m: Vector3<f64>,
    /// The clasp frame's rotation since the load began (rotation vector in the world, rad).
    pub clasp_turn_rad: Vector3<f64>,
    /// The probe centre in each finger's frame, less where it was when the load began (m).
    pub probe_on_fingers_m: Vec<Vector3<f64>>,
    /// The contacts' sliding along the finger surfaces since the load began, averaged over
    /// the contacts (m).
    pub slid_m: f64,
    /// Each finger-probe contact: its point and the force on the probe, both in the clasp
    /// frame (m, N).
    pub contacts: Vec<(Vector3<f64>, Vector3<f64>)>,
}

/// Records each step of the first clasp's disturbance.
#[derive(Default)]
struct LoadTrace {
    active: bool,
    done: bool,
    start_s: f64,
    probe_0: Vector3<f64>,
    frame_0: nalgebra::UnitQuaternion<f64>,
    fingers_0: Vec<nalgebra::Point3<f64>>,
    slip: crate::sim::SlipMeter,
    samples: Vec<LoadSample>,
}

impl Observer for LoadTrace {
    fn step(&mut self, cell: &Cell) {
        if !self.active || self.done {
            return;
        }
        let frame = clasp_frame(cell);
        let probe = (frame.inverse() * probe_centre(cell)).coords;
        let fingers = probe_in_fingers(cell);
        if self.samples.is_empty() {
            self.frame_0 = frame.rotation;
            self.start_s = cell.time_s;
            self.probe_0 = probe;
            self.fingers_0 = fingers.clone();
        }
        self.slip.step(cell);
        let on_fingers = fingers.iter().zip(&self.fingers_0).map(|(p, p0)| p - p0).collect();
        self.samples.push(LoadSample {
            t_s: cell.time_s - self.start_s,
            load_n: cell.load().map_or(0.0, |l| l.1.norm()),
            probe_in_clasp_m: probe - self.probe_0,
            clasp_turn_rad: (frame.rotation * self.frame_0.inverse()).scaled_axis(),
            probe_on_fingers_m: on_fingers,
            slid_m: self.slip.mean_m(),
            contacts: grip_contact_forces(cell),
        });
    }

    fn event(&mut self, _cell: &Cell, event: &Event) {
        match event {
            Event::Phase { phase: Phase::Disturb, .. } if !self.done => self.active = true,
            Event::Phase { .. } if self.active => {
                self.active = false;
                self.done = true;
            }
            _ => {}
        }
    }
}

/// The scene's first clasp, settled, then a force on B's gripper at its clasp centre along
/// `direction` (clasp frame: x, y closing, z along the tool; fixed in the world once it
/// starts) growing from zero to `force_n` over `ramp_s` and held for `hold_s`; every step of
/// that, while B floats. The scene's own disturbance is replaced.
///
/// B aims at the probe exactly (no approach or kinematic error), as in `clasp-centring`, so
/// the clasp seats from the closing alone. The contacts of a seated clasp carry friction at
/// its limit, three or all four of them (the closing slides them all), and the capacity
/// ([`crate::gripper`]) holds for that seat. Through the scene's rough base guess the first
/// clasp centres over about 8 mm first, which sets the friction against the centring's
/// direction, and where the drive
/// barely beats the friction (mu 0.18-0.3 with a 4-6 N grip) it stops the ball short: at
/// finger friction 1.0 and 4 N the ball rested 0.22 mm off centre on one wall of the crossing
/// groove, the other finger's friction along x at its limit (1.73 N of mu N = 1.73), and a +z
/// load released it (0.17 mm) at 0.59 of the capacity; seated from the exact aim it pulls
/// out at 1.03. docs/validate.md.
pub fn clasp_under_load(
    scene: &Scene,
    direction: Vector3<f64>,
    force_n: f64,
    ramp_s: f64,
    hold_s: f64,
) -> Result<Vec<LoadSample>, SimError> {
    let (one, mut cell, plan) = first_clasp(scene, |one| {
        one.motion.retries = 0;
        one.sensors.kinematic_errors = false;
        one.nominal_base_a_from_base_b = one.truth_base_a_from_base_b();
        one.disturbance = Disturbance {
            on: Pushed::Gripper,
            frame: LoadFrame::Gripper,
            force_n: direction.normalize() * force_n,
            torque_nm: Vector3::zeros(),
            impulse_s: None,
            ramp_s: Some(ramp_s),
            hold_s,
            a_shift_m: Vector3::zeros(),
        };
    })?;
    let mut trace = LoadTrace::default();
    clasp_ran(run_clasps(&mut cell, &one, std::slice::from_ref(&plan), &mut trace), "clasp under load")?;
    Ok(trace.samples)
}

/// How far the probe must leave its elastic line to count as slipping (m).
const SLIP_ONSET_M: f64 = 50e-6;

/// The load (N) at which the probe starts to slip in a ramp: the first step at which the
/// probe's displacement in the clasp frame leaves its elastic line by [`SLIP_ONSET_M`]; `NaN`
/// if it never slips. The elastic line is fitted (per component, displacement against load)
/// to the steps with a load between 25% and 50% of `capacity_n`, where the grooves, the
/// contacts' softness and the synchronising servo deform the clasp in proportion to the load.
///
/// Not lower: across the grooves the clasp's give has a knee. The finger whose groove runs
/// along the load holds its share by friction, at most `sqrt 2 mu F`, and slides along its
/// groove beyond it, while the crossing finger's wedge, backed by its drive and the
/// synchronising servo, takes the rest elastically. So the knee comes at no less than
/// `sqrt 2 mu F` over the capacity `F (1 + mu) / (1 - mu) + sqrt 2 mu F`: 14% of it at the
/// default mu = 0.15, 19% at 0.3, 7% at 0.06, independent of the grip. A line fitted across
/// the knee (5-25%, as this was first) is too shallow above it, and at 16 N grip, where the
/// give before pull-out is 0.16 mm, it called a slip at 0.83 of the capacity where the probe
/// pulled out at 1.00 (25.0-25.8 N against 25.04).
pub fn slip_onset_n(samples: &[LoadSample], capacity_n: f64) -> f64 {
    let fit: Vec<&LoadSample> =
        samples.iter().filter(|s| s.load_n >= 0.25 * capacity_n && s.load_n <= 0.5 * capacity_n).collect();
    if fit.len() < 2 {
        return f64::NAN;
    }
    let n = fit.len() as f64;
    let mean_l = fit.iter().map(|s| s.load_n).sum::<f64>() / n;
    let mean_d = fit.iter().map(|s| s.probe_in_clasp_m).sum::<Vector3<f64>>() / n;
    let sll = fit.iter().map(|s| (s.load_n - mean_l).powi(2)).sum::<f64>();
    let sld = fit.iter().map(|s| (s.probe_in_clasp_m - mean_d) * (s.load_n - mean_l)).sum::<Vector3<f64>>();
    let slope = if sll > 0.0 { sld / sll } else { Vector3::zeros() };
    samples
        .iter()
        .filter(|s| s.load_n > 0.5 * capacity_n)
        .find(|s| (s.probe_in_clasp_m - (mean_d + slope * (s.load_n - mean_l))).norm() > SLIP_ONSET_M)
        .map_or(f64::NAN, |s| s.load_n)
}

/// The clasp's predicted capacity (N) along each clasp axis at the scene's grip and friction.
fn predicted_capacity(scene: &Scene) -> [f64; 3] {
    let mu = scene.physics.finger_friction * scene.physics.probe_friction;
    crate::gripper::clasp_capacity_n(scene.controller.grip_force_n, mu)
}

/// `clasp-pull-out` and `clasp-hold-drift`, for each sense of each clasp axis (`+x`, `-x`,
/// ... `-z`).
///
/// Pull-out: the scene's first clasp, seated with B floating from an exact aim
/// ([`clasp_under_load`]), then a force on B's gripper at
/// its clasp centre along the signed axis, growing from zero to 1.5 times the predicted
/// capacity ([`crate::gripper`]) over 12 s; the onset ([`slip_onset_n`]) against the
/// prediction; 10%.
///
/// Hold drift: the same clasp loaded along the signed axis at 80% of the predicted capacity,
/// reached in 1 s and held 5 s; the probe's drift in the fingers' frames over the last 3 s
/// (mean over the fingers), below 1 um/s.
fn clasp_load_experiments(scene: &Scene) -> Result<Vec<Experiment>, SimError> {
    let capacity = predicted_capacity(scene);
    let mut pull = Vec::new();
    let mut hold = Vec::new();
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let c = capacity[k];
        for (sign, name) in [(1.0, format!("+{axis}")), (-1.0, format!("-{axis}"))] {
            let samples = clasp_under_load(scene, Vector3::ith(k, sign), 1.5 * c, 12.0, 0.0)?;
            let onset = slip_onset_n(&samples, c);
            pull.push(Experiment::new("clasp-pull-out", Some(&name), onset, c, "N", 0.10, ToleranceKind::Relative));
            let (ramp_s, hold_s) = (1.0, 5.0);
            let samples = clasp_under_load(scene, Vector3::ith(k, sign), 0.8 * c, ramp_s, hold_s)?;
            let end = ramp_s + hold_s - 0.05;
            let drift_um_s = hold_drift_um_s(&samples, end - 3.0, end);
            hold.push(Experiment::new(
                "clasp-hold-drift",
                Some(&name),
                drift_um_s,
                0.0,
                "um/s",
                1.0,
                ToleranceKind::Absolute,
            ));
        }
    }
    pull.extend(hold);
    Ok(pull)
}

/// The probe's drift in the fingers' frames between two times of a load trace (um/s, mean
/// over the fingers); `NaN` if the trace ends before `to_s` (the clasp failed).
fn hold_drift_um_s(samples: &[LoadSample], from_s: f64, to_s: f64) -> f64 {
    let at = |t: f64| samples.iter().find(|s| s.t_s >= t - 1e-9);
    match (at(from_s), at(to_s)) {
        (Some(a), Some(b)) => {
            let n = a.probe_on_fingers_m.len().max(1) as f64;
            a.probe_on_fingers_m.iter().zip(&b.probe_on_fingers_m).map(|(p, q)| (q - p).norm()).sum::<f64>()
                / n
                / (b.t_s - a.t_s)
                * 1e6
        }
        _ => f64::NAN,
    }
}

/// Where the probe ends up when it starts off centre (see [`clasp_centring`]).
#[derive(Default)]
struct CentringTrace {
    float_start_s: Option<f64>,
    centred_s: Option<f64>,
    rest_m: Option<Vector3<f64>>,
    /// B's arm mass matrix when the float began.
    arm_mass: Option<nalgebra::DMatrix<f64>>,
}

impl Observer for CentringTrace {
    fn step(&mut self, cell: &Cell) {
        if let (Some(t0), None) = (self.float_start_s, self.centred_s) {
            let probe = (clasp_frame(cell).inverse() * probe_centre(cell)).coords;
            if probe.norm() < CENTRED_M {
                self.centred_s = Some(cell.time_s - t0);
            }
        }
    }

    fn event(&mut self, cell: &Cell, event: &Event) {
        match event {
            Event::Phase { phase: Phase::Float, .. } if self.float_start_s.is_none() => {
                self.float_start_s = Some(cell.time_s);
                self.arm_mass = arm_mass_matrix(cell);
            }
            Event::Read(record) if self.rest_m.is_none() => {
                self.rest_m = Some(record.truth.misalignment_in_clasp_m);
            }
            _ => {}
        }
    }
}

/// The side (the sign of y in the clasp frame) of the finger whose groove crosses clasp axis
/// `k`: finger 1's for x, finger 2's for z ([`crate::gripper`]), from where its colliders are.
fn wedge_finger_side(cell: &Cell, k: usize) -> f64 {
    finger_side(cell, usize::from(k == 2))
}

/// What the centring model ([`centring_time_s`]) takes of the gripper and of B's float.
struct CentringRig<'a> {
    /// B's arm mass matrix (kg m^2) and nominal Jacobian at the clasp, and its joint dampers'
    /// gain (N m s/rad, the same on every joint: the Cartesian float's).
    mass: &'a nalgebra::DMatrix<f64>,
    jacobian: &'a nalgebra::Matrix6xX<f64>,
    damper: f64,
    /// The clasp frame's rotation in B's base frame.
    clasp_in_base: nalgebra::UnitQuaternion<f64>,
    /// The clasp axis across the wedge finger's groove (0 = x, 2 = z), and that finger's side
    /// (the sign of y in the clasp frame).
    axis: usize,
    side: f64,
    /// The float's translational stiffness along the clasp axes (N/m).
    float_k: Vector3<f64>,
    /// The grip force (N), the finger-probe friction, and the synchronising servo's
    /// stiffness (N/m), damping (N s/m) and force cap (N).
    grip: f64,
    mu: f64,
    sync_k: f64,
    sync_c: f64,
    sync_max: f64,
}

/// The centring model's step (s): a hundredth of the synchronising servo's time constant.
const CENTRING_MODEL_STEP_S: f64 = 2e-5;

/// How long (s) the probe, `offset` (m) off the centre along the rig's axis when the fingers
/// have closed on it, takes to come within [`CENTRED_M`] of it ([`clasp_centring`] derives
/// the model); `NaN` if not within 30 s.
fn centring_time_s(rig: &CentringRig, offset: f64) -> f64 {
    let path = centring_path(rig, offset);
    match path.last() {
        Some(&(t, a, y)) if a.hypot(y) < CENTRED_M => t,
        _ => f64::NAN,
    }
}

/// The model's path of the ball in the clasp frame (time s, along the axis m, across it m,
/// with y mirrored so that the wedge finger is at +y), every 0.25 ms, until the ball is
/// within [`CENTRED_M`] of the centre or for 30 s.
fn centring_path(rig: &CentringRig, offset: f64) -> Vec<(f64, f64, f64)> {
    let mut path = Vec::new();
    let n = rig.mass.nrows();
    let j_t = rig.jacobian.fixed_rows::<3>(0).into_owned();
    let r = rig.clasp_in_base;
    let along = r * Vector3::ith(rig.axis, 1.0);
    let across = r * Vector3::y();
    let held = r * Vector3::ith(2 - rig.axis, 1.0);
    let h = CENTRING_MODEL_STEP_S;
    // B's arm, its clasp centre held along `held` (a Lagrange multiplier), its damping
    // implicit: [M + h C, a^T; a, 0]
    let mut kkt = nalgebra::DMatrix::<f64>::zeros(n + 1, n + 1);
    kkt.view_mut((0, 0), (n, n)).copy_from(&(rig.mass + nalgebra::DMatrix::<f64>::identity(n, n) * (h * rig.damper)));
    let row = held.transpose() * &j_t;
    for c in 0..n {
        kkt[(n, c)] = row[c];
        kkt[(c, n)] = row[c];
    }
    let Some(kkt) = kkt.lu().try_inverse() else { return path };
    let mu = rig.mu;
    // the sign of a sliding speed, smoothed over 0.1 mm/s
    let sense = |v: f64| (v / 1e-4).tanh();
    // the ball in the clasp frame (y mirrored so that the wedge finger is at +y), and each
    // finger's closure beyond its seat: where the ball stops it, and where it is
    let (mut ball_a, mut ball_y) = (offset, 0.0_f64);
    let stop_wedge = |a: f64, y: f64| -y - a.abs();
    let stop_groove = |y: f64| y;
    let (mut wedge, mut groove) = (stop_wedge(ball_a, ball_y), stop_groove(ball_y));
    let mut qd = nalgebra::DVector::<f64>::zeros(n);
    let mut t = 0.0;
    while t < 30.0 {
        let v = &j_t * &qd;
        let (v_a, v_y) = (v.dot(&along), rig.side * v.dot(&across));
        let mean = 0.5 * (wedge + groove);
        let servo =
            |at: f64, rate: f64| (rig.sync_k * (mean - at) - rig.sync_c * rate).clamp(-rig.sync_max, rig.sync_max);
        // a finger on the ball moves with it and pushes with what its drive has left; off
        // it, it closes on its drive against its damping until it touches
        let wedge_rate = v_y + ball_a.signum() * v_a;
        let groove_rate = -v_y;
        let p_wedge = if wedge >= stop_wedge(ball_a, ball_y) - 1e-12 {
            (rig.grip + servo(wedge, wedge_rate)).max(0.0)
        } else {
            0.0
        };
        let p_groove =
            if groove >= stop_groove(ball_y) - 1e-12 { (rig.grip + servo(groove, groove_rate)).max(0.0) } else { 0.0 };
        // the wedge's push along the axis (friction against the ball's descent on its wall),
        // the groove finger's friction against the gripper's motion along it, and the
        // fingers' pushes across
        let descent = sense(v_a * ball_a.signum());
        let push_a = ball_a.signum() * p_wedge * (1.0 - mu * descent) / (1.0 + mu * descent)
            - std::f64::consts::SQRT_2 * mu * p_groove * sense(v_a);
        let push_y = p_wedge - p_groove;
        let spring_a = rig.float_k[rig.axis] * (offset - ball_a);
        let spring_y = rig.float_k[1] * -ball_y;
        let force = along * (push_a - spring_a) + across * (rig.side * (push_y - spring_y));
        let mut rhs = nalgebra::DVector::<f64>::zeros(n + 1);
        rhs.rows_mut(0, n).copy_from(&(rig.mass * &qd + j_t.transpose() * force * h));
        qd = (&kkt * rhs).rows(0, n).into_owned();
        let v = &j_t * &qd;
        ball_a -= h * v.dot(&along);
        ball_y -= h * rig.side * v.dot(&across);
        let free = |at: f64| (rig.grip + (rig.sync_k * (mean - at)).clamp(-rig.sync_max, rig.sync_max)) / rig.sync_c;
        wedge = if p_wedge > 0.0 {
            stop_wedge(ball_a, ball_y)
        } else {
            (wedge + h * free(wedge)).min(stop_wedge(ball_a, ball_y))
        };
        groove =
            if p_groove > 0.0 { stop_groove(ball_y) } else { (groove + h * free(groove)).min(stop_groove(ball_y)) };
        t += h;
        let centred = ball_a.hypot(ball_y) < CENTRED_M;
        if centred || ((t / h).round() as u64).is_multiple_of(12) {
            path.push((t, ball_a, ball_y));
        }
        if centred {
            break;
        }
    }
    path
}

/// Within this distance of the clasp centre the probe counts as centred (m).
const CENTRED_M: f64 = 0.1e-3;

/// The offset the probe starts at in the open gripper in `clasp-centring` (m).
const CENTRING_OFFSET_M: f64 = 3e-3;

/// How far from the clasp centre a centred probe may rest at least (mm): what the contacts'
/// softness and the fingers' weight leave at a seated clasp (the default cell's misalignment
/// median is 0.021 mm).
const CENTRED_REST_MM: f64 = 0.05;

/// The edge of the band around the clasp centre in which the probe can come to rest held by
/// friction (mm), across either groove. Both walls of the crossing groove touch the ball
/// there, and at an offset `e` their normal forces differ by `2 k e sin 45`, pushing it back
/// with `k e`, `k` a contact's stiffness: Rapier's soft contact is a spring of `m (2 pi f)^2`
/// at its natural frequency `f`, `m` the contact's effective mass, twice a finger's mass for
/// a 45 degree wall on a finger that slides along the closing axis. Friction holds against
/// that with at most all of the four contacts' friction, `mu` times their normal forces,
/// about `sqrt 2 F` per finger's two walls: `2 sqrt 2 mu F` (an upper bound: along the axis
/// only the other finger's groove, `sqrt 2 mu F`, and the crossing walls' x component, `mu
/// F`, act, 2.41 against 2.83 `mu F`). So `e <= 2 sqrt 2 mu F / (2 m_f (2 pi f)^2)`. Add the
/// fingers' weight on the synchroniser, `m_f g / k_sync`. Over 21 settings of finger
/// friction 0.2-1.0 and grip 4-16 N the probe rested at about 0.013 mm plus 0.0096 mm per N
/// of `mu F` (this bound: 0.012 plus 0.0124), past the 0.05 mm from `mu F` = 3.8 N (0.051 mm
/// at 3.84 N and 0.060 at 4.8 N, where this gives 0.060 and 0.072).
fn rest_dead_band_mm(scene: &Scene, cell: &Cell) -> f64 {
    let mu = scene.physics.finger_friction * scene.physics.probe_friction;
    let grip = scene.controller.grip_force_n;
    let Some(m_f) = finger_mass_kg(cell) else { return f64::NAN };
    let omega = 2.0 * std::f64::consts::PI * scene.physics.contact_natural_frequency_hz;
    let weight = m_f * scene.physics.gravity.norm() / scene.controller.finger_sync_stiffness;
    let friction = 2.0 * std::f64::consts::SQRT_2 * mu * grip / (2.0 * m_f * omega * omega);
    (weight + friction) * 1e3
}

/// The settling time `clasp-centring` allows at least (s): a probe that centres slowly is
/// timed, not cut off at the scene's settling time (3 s in every scene).
const CENTRING_TIMEOUT_S: f64 = 12.0;

/// `clasp-centring` (clasp axes x and z, across the two grooves): the scene's first clasp
/// with B aimed 3 mm off the probe along the axis (no approach error and no kinematic errors,
/// so that the offset is exactly that), the fingers closed, B floating. Two results per axis:
///
/// - where the probe comes to rest (mm from the clasp centre): the groove that crosses the
///   axis pushes the ball toward its centre with `F (1 - mu) / (1 + mu)` while the ball slides
///   on one of its walls (the wedge with friction against the motion), against the other
///   finger's groove friction `sqrt 2 mu F` and the float's spring `k d`. While that force
///   is positive the ball is pulled all the way in, until both walls touch: it rests at the
///   centre. Predicted 0, to 0.05 mm (what the contacts' softness and the fingers' weight
///   leave at a seated clasp: the default cell's misalignment median is 0.021 mm) or, where
///   it is wider, to the friction's dead band ([`rest_dead_band_mm`]);
/// - how long the float takes to bring it within 0.1 mm of the centre (s, `clasp-centring-time`),
///   against a model of the gripper on B's arm ([`centring_time_s`]), integrated from the
///   moment both fingers touch and the grip is applied (0.02 ms steps):
///   - B's arm is its joint-space mass matrix `M` (from the URDF's inertias) and the Cartesian
///     float's joint dampers `C`; its clasp centre is held across the crossing groove (the
///     other finger's groove walls) and free to turn (the ball exerts no moment on it);
///   - the fingers are massless and synchronised: each pushes with the grip `F` plus the
///     servo `k_s (mean - q_i) - c_s q_i'` (capped at the finger's effort), and where the
///     ball stops it, it pushes the ball with that; off the ball it closes at its drive over
///     `c_s`. The wedge finger touches higher up its wall, so at first the servo drives it
///     hard and the gripper moves across until the fingers stand level: this is the first
///     fifth to third of the motion;
///   - on the gripper: the wedge finger's push `P_w` along the axis as `P_w (1 - mu) / (1 +
///     mu)` (sliding down its wall), the groove finger's friction `sqrt 2 mu P_g` against the
///     motion, `P_w - P_g` across, and the float's springs.
///
///   A quasi-static model (no mass, the fingers level from the start) predicted 0.066 s along
///   x where the probe took 0.117, and 0.42 along z against 0.37: along x B's arm has the
///   least damping, and its time constant `M / C` there (about 0.05 s) is half the motion's.
///   25%. Only for the Cartesian float.
fn clasp_centring(scene: &Scene) -> Result<Vec<Experiment>, SimError> {
    let mut out = Vec::new();
    let mu = scene.physics.finger_friction * scene.physics.probe_friction;
    let grip = scene.controller.grip_force_n;
    for (k, axis) in [(0, "x"), (2, "z")] {
        let (one, mut cell, mut plan) = first_clasp(scene, |one| {
            one.motion.retries = 0;
            // the slowest centring in the box of settings (finger friction 1.0 with a 4 N
            // grip: 4.4 s by the model along z, 4.9 s measured) must end inside the settling
            // time, or it is cut off and not timed
            one.motion.settle_timeout_s = one.motion.settle_timeout_s.max(CENTRING_TIMEOUT_S);
            one.sensors.kinematic_errors = false;
            one.nominal_base_a_from_base_b = one.truth_base_a_from_base_b();
            one.disturbance = Disturbance::default();
        })?;
        let model_err = |message: String| SimError::Model { robot: "B".into(), message };
        // B aims its clasp centre at the probe less the offset: the probe then sits at +offset
        // along the axis in the open gripper
        let flip = nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
        let clasp_in_a = plan.probe_in_a.rotation * flip;
        let offset = Vector3::ith(k, CENTRING_OFFSET_M);
        let mut aim = plan.probe_in_a;
        aim.translation.vector -= clasp_in_a * offset;
        let margin = 0.5 * one.limits.limit_margin_rad;
        let b = crate::plan::plan_b(
            &cell.b.nominal.chain,
            (&one.plan_motion(), &one.limits),
            &aim,
            &one.nominal_base_a_from_base_b,
            &plan.q_b_far,
            margin,
        )
        .map_err(|e| model_err(e.to_string()))?;
        plan.q_b_far = b.q_far;
        plan.q_b_standoff = b.q_standoff;
        plan.approach = b.approach;
        let mut trace = CentringTrace::default();
        clasp_ran(run_clasps(&mut cell, &one, std::slice::from_ref(&plan), &mut trace), "clasp-centring")?;
        let rest_mm = trace.rest_m.map_or(f64::NAN, |m| m.norm() * 1e3);
        let tolerance_mm = CENTRED_REST_MM.max(rest_dead_band_mm(scene, &cell));
        out.push(Experiment::new(
            "clasp-centring",
            Some(axis),
            rest_mm,
            0.0,
            "mm",
            tolerance_mm,
            ToleranceKind::Absolute,
        ));
        if let SoftFloat::Cartesian { translation_n_per_m, .. } = scene.controller.soft_float {
            let q = plan.q_b_clasp().to_vec();
            let chain = &cell.b.nominal.chain;
            let jacobian = chain.jacobian(&q);
            let predicted = trace.arm_mass.as_ref().map_or(f64::NAN, |mass| {
                let rig = CentringRig {
                    mass,
                    jacobian: &jacobian,
                    damper: scene.controller.arm_damping * scene.controller.soft_float_damping_scale,
                    clasp_in_base: chain.base_from_tip(&q).rotation,
                    axis: k,
                    side: wedge_finger_side(&cell, k),
                    float_k: translation_n_per_m,
                    grip,
                    mu,
                    sync_k: scene.controller.finger_sync_stiffness,
                    sync_c: scene.controller.finger_sync_damping,
                    sync_max: cell.b.fingers().first().map_or(f64::NAN, |f| f.max_force),
                };
                centring_time_s(&rig, CENTRING_OFFSET_M)
            });
            let measured = trace.centred_s.unwrap_or(f64::NAN);
            out.push(Experiment::new(
                "clasp-centring-time",
                Some(axis),
                measured,
                predicted,
                "s",
                0.25,
                ToleranceKind::Relative,
            ));
        }
    }
    Ok(out)
}

#[cfg(test)]
pub(crate) mod tests {
    use nalgebra::Vector3;

    use super::{LoadSample, slip_onset_n};

    #[test]
    fn the_centring_model_moves_at_the_quasi_static_speed_once_the_fingers_are_level() {
        // a Cartesian arm (three prismatic joints along the clasp axes) of negligible mass,
        // dampers c. Once the fingers stand level the gripper moves at v along the axis and
        // v/2 across, each finger closing at v/2, so each pushes with P = F - c_s v/2 less or
        // more half the across force c v/2; along the axis P_w a - P_g b = c v with
        // a = (1 - mu) / (1 + mu), b = sqrt 2 mu, so F g = (c (1 + (a + b)/4) + c_s g / 2) v,
        // g = a - b; timed from 2 to 1 mm off the centre, after the fingers have levelled
        let mut jacobian = nalgebra::Matrix6xX::<f64>::zeros(3);
        jacobian.fixed_view_mut::<3, 3>(0, 0).copy_from(&nalgebra::Matrix3::identity());
        let mass = nalgebra::DMatrix::<f64>::identity(3, 3) * 0.01;
        let (grip, mu, c, c_s) = (8.0, 0.15, 200.0, 10.0);
        let rig = super::CentringRig {
            mass: &mass,
            jacobian: &jacobian,
            damper: c,
            clasp_in_base: nalgebra::UnitQuaternion::identity(),
            axis: 0,
            side: 1.0,
            float_k: Vector3::zeros(),
            grip,
            mu,
            sync_k: 40000.0,
            sync_c: c_s,
            sync_max: 40.0,
        };
        let (a, b) = ((1.0 - mu) / (1.0 + mu), std::f64::consts::SQRT_2 * mu);
        let g = a - b;
        let speed = grip * g / (c * (1.0 + (a + b) / 4.0) + c_s * g / 2.0);
        let path = super::centring_path(&rig, 3e-3);
        let at = |a: f64| path.iter().find(|p| p.1 <= a).copied().unwrap();
        let ((t2, a2, y2), (t1, a1, y1)) = (at(2e-3), at(1e-3));
        assert!(((t1 - t2) * speed / 1e-3 - 1.0).abs() < 0.01, "{} s for 1 mm at {speed} m/s", t1 - t2);
        // the fingers stand level but for the servo's give to the across force: the ball is
        // half as far across as along, and (c v / 2) / (2 k_s) further
        let give = c * speed / 2.0 / (2.0 * 40000.0);
        for (y, a) in [(y2, a2), (y1, a1)] {
            assert!((y + a / 2.0 + give).abs() < 2e-6, "{y} m across at {a} m along");
        }
        // the whole motion: the levelling first, faster than the steady speed
        let total = super::centring_time_s(&rig, 3e-3);
        assert!(total > 0.0 && total < (3e-3 - super::CENTRED_M) / speed, "{total} s");
    }

    #[test]
    fn the_joint_float_gives_way_as_its_gains_and_gravity_say() {
        // B on its joint float (gains 0.001 of the arm's): the deflection under 0.5 N against
        // J (K + H)^-1 J^T; without the gravity stiffness H the prediction along y was 15%
        // short (1.53 mm against 1.77), so the 10% tolerance separates the two
        let overrides = [("controller.soft_float".to_string(), "\"joint\"".to_string())];
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
        let scene = crate::scene::load_scene(&path, &overrides).unwrap();
        let rows = super::float_compliance(&scene).unwrap();
        assert_eq!(rows.len(), 3);
        for r in &rows {
            assert!(r.pass, "{:?}: {} mm against {} mm", r.axis, r.measured, r.predicted);
        }
    }

    #[test]
    fn a_slow_centring_is_timed_not_cut_off_at_the_settling_time() {
        // finger friction 1.0 (mu 0.3) with a 4 N grip: the model takes 4.4 s to centre the
        // probe along z from 3 mm, past the scene's 3 s settling time, where the row read NaN
        let overrides = [
            ("physics.finger_friction".to_string(), "1.0".to_string()),
            ("controller.grip_force_n".to_string(), "4.0".to_string()),
        ];
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
        let scene = crate::scene::load_scene(&path, &overrides).unwrap();
        assert!(scene.motion.settle_timeout_s < 4.4);
        let rows = super::clasp_centring(&scene).unwrap();
        let time_z = rows.iter().find(|r| r.name == "clasp-centring-time" && r.axis.as_deref() == Some("z")).unwrap();
        assert!(time_z.predicted > 4.0 && time_z.pass, "{} s against {} s", time_z.measured, time_z.predicted);
        assert!(rows.iter().all(|r| r.measured.is_finite()), "{rows:?}");
    }

    /// A ramp from 0 to 1.5 `capacity` in 2880 steps, the probe displaced along x by `at(load)`.
    fn ramp(capacity: f64, at: impl Fn(f64) -> f64) -> Vec<LoadSample> {
        (0..=2880)
            .map(|k| {
                let load_n = 1.5 * capacity * k as f64 / 2880.0;
                LoadSample {
                    t_s: k as f64 / 240.0,
                    load_n,
                    probe_in_clasp_m: Vector3::new(at(load_n), 0.0, 0.0),
                    clasp_turn_rad: Vector3::zeros(),
                    probe_on_fingers_m: Vec::new(),
                    slid_m: 0.0,
                    contacts: Vec::new(),
                }
            })
            .collect()
    }

    #[test]
    fn the_onset_is_the_pull_out_not_the_knee_of_the_clasps_give() {
        // the 16 N clasp across its grooves, as measured: 2.5 um/N up to the knee at 14% of
        // the capacity (25 N), 5.5 um/N above it, two stick-slips of 20 um at 0.70 and 0.82 of
        // it, then the ball climbs out at the capacity
        let c = 25.0;
        let knee = 0.14 * c;
        let give = |l: f64| {
            2.5e-6 * l.min(knee)
                + 5.5e-6 * (l - knee).max(0.0)
                + 20e-6 * (f64::from(u8::from(l > 0.70 * c)) + f64::from(u8::from(l > 0.82 * c)))
        };
        let samples = ramp(c, |l| give(l) + if l > c { 1e-3 * (l - c) } else { 0.0 });
        let onset = slip_onset_n(&samples, c);
        assert!((onset / c - 1.0).abs() < 0.01, "onset {onset} N");
        // the give alone never slips
        assert!(slip_onset_n(&ramp(c, give), c).is_nan());
        // a progressive slide from 0.8 of the capacity at 60 um/N is found as it begins
        let slide = ramp(c, |l| give(l) + 60e-6 * (l - 0.8 * c).max(0.0));
        let onset = slip_onset_n(&slide, c);
        assert!(onset > 0.8 * c && onset < 0.8 * c + 1.0, "onset {onset} N");
    }
}
