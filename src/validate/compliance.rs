//! The compliance rows: B's float and A's stiff arm against `f^T J (K + H)^-1 J^T f`.

use nalgebra::Vector3;

use super::ValidateSettings;
use super::protocol::{cell_step, first_clasp};
use super::{Axis, Experiment, ExperimentId, ToleranceKind, Unit};
use crate::scene::{Pushed, SoftFloat, SoftFloatJoints};
use crate::sim::{Cell, SimError, Which};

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
pub(super) fn float_compliance(s: &ValidateSettings) -> Result<Vec<Experiment>, SimError> {
    let force_n = 0.5;
    let mut out = Vec::new();
    let dt = s.sim.physics.dt_s;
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
    let q_b = first_clasp(s, |_| {})?.2.q_b_standoff;
    let deflect = |k: usize, sign: f64| -> Result<(f64, Cell, Vector3<f64>), SimError> {
        let mut cell = Cell::new(&s.sim)?;
        cell.place_arm(Which::B, &q_b);
        step(&mut cell, (0.5 / dt) as usize)?;
        cell.set_soft_float(&s.sim.controller, true);
        let tcp0 = cell.b().tcp_world(cell.physics());
        let dir_world = tcp0.rotation * Vector3::ith(k, 1.0);
        cell.set_load(Some((Pushed::Gripper, dir_world * (sign * force_n), Vector3::zeros())));
        // until the deflection changes by less than 2 um over 0.5 s (at most 30 s)
        let along = |cell: &Cell| {
            (cell.b().tcp_world(cell.physics()).translation.vector - tcp0.translation.vector).dot(&dir_world)
        };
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
    for k in 0..3 {
        let (plus, cell, dir_world) = deflect(k, 1.0)?;
        let (minus, _, _) = deflect(k, -1.0)?;
        let moved = 0.5 * (plus - minus);
        let predicted = match s.sim.controller.soft_float {
            SoftFloat::Cartesian { translation_n_per_m, .. } => force_n / translation_n_per_m[k],
            SoftFloat::Joint => {
                let q = cell.b().q_encoder(cell.physics());
                let chain = &cell.b().nominal.chain;
                let j = chain.jacobian(&q);
                let n = q.len();
                let first = match s.sim.controller.soft_float_joints {
                    SoftFloatJoints::Wrist => n.saturating_sub(3),
                    SoftFloatJoints::All => 0,
                };
                let base_dir = cell.b().sim.world_from_base.rotation.inverse() * dir_world;
                let gains = |i: usize| {
                    s.sim.controller.arm_stiffness_nm_per_rad
                        * if i >= first { s.sim.controller.soft_float_scale } else { 1.0 }
                };
                let gravity = gravity_stiffness(cell.b(), &q, &s.sim.physics.gravity);
                compliance_along(&j, &base_dir, gains, &gravity) * force_n
            }
        };
        out.push(Experiment::new(
            ExperimentId::FloatCompliance,
            Some(Axis::Along(k)),
            moved * 1e3,
            predicted * 1e3,
            Unit::Millimetre,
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
pub(super) fn compliance_along(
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
pub(super) fn gravity_stiffness(
    robot: &crate::sim::Robot,
    q: &[f64],
    gravity_world: &Vector3<f64>,
) -> nalgebra::DMatrix<f64> {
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
pub(super) fn arm_stiffness(s: &ValidateSettings) -> Result<Vec<Experiment>, SimError> {
    let force_n = 10.0;
    let dt = s.sim.physics.dt_s;
    let q_a = first_clasp(s, |_| {})?.2.q_a;
    let deflect = |dir: Vector3<f64>| -> Result<f64, SimError> {
        let mut cell = Cell::new(&s.sim)?;
        cell.place_arm(Which::A, &q_a);
        for _ in 0..(1.0 / dt).ceil() as usize {
            cell_step(&mut cell, "arm-stiffness")?;
        }
        let start = cell.a().tcp_world(cell.physics()).translation.vector;
        cell.set_load(Some((Pushed::Probe, dir * force_n, Vector3::zeros())));
        for _ in 0..(2.0 / dt).ceil() as usize {
            cell_step(&mut cell, "arm-stiffness")?;
        }
        Ok((cell.a().tcp_world(cell.physics()).translation.vector - start).dot(&dir))
    };
    let cell = Cell::new(&s.sim)?;
    let j = cell.a().nominal.chain.jacobian(&q_a);
    let gravity = gravity_stiffness(cell.a(), &q_a, &s.sim.physics.gravity);
    let mut out = Vec::new();
    for k in 0..3 {
        let dir = Vector3::ith(k, 1.0);
        // each deflection is measured along its own force: their mean cancels gravity's sag
        let moved = 0.5 * (deflect(dir)? + deflect(-dir)?);
        let base_dir = cell.a().sim.world_from_base.rotation.inverse() * dir;
        let predicted =
            compliance_along(&j, &base_dir, |_| s.sim.controller.arm_stiffness_nm_per_rad, &gravity) * force_n;
        out.push(Experiment::new(
            ExperimentId::ArmStiffness,
            Some(Axis::Along(k)),
            moved * 1e6,
            predicted * 1e6,
            Unit::Micron,
            0.10,
            ToleranceKind::Relative,
        ));
    }
    Ok(out)
}
