//! One clasp as a sequence of phases ([`Phase::SEQUENCE`]: move A, B far, stand-off,
//! approach, close, float, disturb, resettle, read, release), and the run of every planned
//! clasp: B re-aimed through the running estimate, a failed clasp recovered and tried again.
//!
//! Execution (physics): both arms move in joint space within velocity limits, B approaches
//! along the line, the fingers close until they touch and then squeeze with the grip force,
//! B floats, and the sequence waits until every joint coordinate changes less than the
//! threshold over the window. Then the encoders are read, B stiffens where it is
//! (bumpless), opens and retreats. Each phase is announced to the observer
//! ([`Event::Phase`]).
//!
//! Longer than 600 lines: the phase machine is one `Runner` whose methods are the phases in
//! the order they run (move, approach, close, float, disturb, read, release, recover); split
//! across files, one clasp's transitions and the state they share would no longer read top to
//! bottom.

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::cell::{Cell, Which};
use super::events::{Event, Observer, Phase};
use super::outcome::{ClaspFailure, ClaspRecord, FailureKind};
use super::settings::SimSettings;
use super::truth::{ClaspTruth, clasp_frame, grip_force, probe_centre};
use crate::plan::{ClaspPlan, Trajectory, joint_move, plan_b, smoothstep};
use crate::scene::{Controller, LoadFrame, OnFailure, Pushed};

/// How far short of their seated stroke the fingers may stand at a settled clasp (m): the
/// default cell's seated clasps stand 0.03-0.05 mm beyond it (the contacts' softness), and a
/// ball 0.5 mm up a groove's wall would hold them 0.25 mm short.
const SEAT_TOLERANCE_M: f64 = 0.25e-3;

/// Everything a scene run produced.
#[derive(Debug, Clone)]
pub struct SimRun {
    /// The plans, in order.
    pub plans: Vec<ClaspPlan>,
    /// Successful clasps.
    pub records: Vec<ClaspRecord>,
    /// Failed clasps.
    pub failures: Vec<ClaspFailure>,
    /// Simulated time (s).
    pub sim_time_s: f64,
    /// Steps.
    pub steps: u64,
    /// Simulated time spent in each phase over all clasps, tries and recoveries (s), in
    /// [`Phase::ALL`] order; what the sum leaves of `sim_time_s` is the cell's first settle.
    pub phase_time_s: [(Phase, f64); 11],
}

struct Runner<'a, O: Observer> {
    cell: &'a mut Cell,
    observer: &'a mut O,
    /// Simulated time per phase so far (s), indexed as [`Phase::ALL`].
    phase_time_s: [f64; 11],
    /// The load now acting (body, force, torque) and until when (s of simulated time).
    load: Option<Load>,
    /// While B floats: how far the finger-probe contacts have slid.
    sliding: Option<super::truth::SlipMeter>,
}

/// A load on a body while clasped.
#[derive(Debug, Clone, Copy)]
struct Load {
    on: Pushed,
    force: Vector3<f64>,
    torque: Vector3<f64>,
    until_s: Option<f64>,
    /// Growing from zero: (start s, duration s).
    ramp: Option<(f64, f64)>,
}

/// What one clasp's phases hand on to the later ones.
struct ClaspState {
    /// B's move to its far stand-off, from where it was when the clasp began.
    b_far: Trajectory,
    /// The probe centre in the clasp frame at the grip (for the centring).
    probe_in_clasp_0: Point3<f64>,
    /// When the float began (s).
    float_start_s: f64,
    /// The readings and truth, once read.
    record: Option<ClaspRecord>,
}

impl Load {
    /// The share of the full load acting at `t` (s).
    fn scale(&self, t: f64) -> f64 {
        self.ramp.map_or(1.0, |(t0, d)| ((t - t0) / d).clamp(0.0, 1.0))
    }
}

impl<O: Observer> Runner<'_, O> {
    fn step(&mut self) -> Result<(), (FailureKind, String)> {
        // the force acts at the moving tool centre: re-apply it every step; an impulse ends
        if let Some(l) = self.load
            && l.until_s.is_some_and(|t| self.cell.time_s >= t)
        {
            self.load = None;
        }
        let t = self.cell.time_s;
        self.cell.set_load(self.load.map(|l| (l.on, l.force * l.scale(t), l.torque * l.scale(t))));
        self.cell.step().map_err(|d| (FailureKind::Diverged, d.to_string()))?;
        if let Some(meter) = &mut self.sliding {
            meter.step(self.cell);
        }
        self.observer.step(self.cell);
        Ok(())
    }

    /// Runs joint trajectories for A and/or B together; fails on an arm collision.
    fn moves(
        &mut self,
        a: Option<Trajectory>,
        b: Option<Trajectory>,
        check_collision: bool,
    ) -> Result<(), (FailureKind, String)> {
        let duration = a.iter().chain(b.iter()).map(|t| t.duration).fold(0.0, f64::max);
        let dt = self.cell.world.integration_parameters.dt as f64;
        let steps = (duration / dt).ceil() as usize;
        for k in 1..=steps {
            let t = k as f64 * dt;
            for (which, traj) in [(Which::A, &a), (Which::B, &b)] {
                if let Some(tr) = traj {
                    let (q, v) = tr.at(t);
                    let v = if t < tr.duration { v } else { vec![0.0; tr.to.len()] };
                    self.cell.robot_mut(which).command_joints(q, v);
                }
            }
            self.step()?;
            if check_collision && self.cell.arm_collision() {
                return Err((FailureKind::Collision, self.collision_message("a move")));
            }
        }
        for which in [Which::A, Which::B] {
            self.cell.robot_mut(which).stop_joints();
        }
        Ok(())
    }

    /// Follows waypoints over `duration` (smoothstep timing, linear between waypoints).
    fn follow(
        &mut self,
        from: &[f64],
        waypoints: &[Vec<f64>],
        duration: f64,
        check_collision: bool,
    ) -> Result<(), (FailureKind, String)> {
        let dt = self.cell.world.integration_parameters.dt as f64;
        let steps = (duration / dt).ceil().max(1.0) as usize;
        let n = waypoints.len();
        let point = |i: usize| if i == 0 { from } else { waypoints[i - 1].as_slice() };
        let mut last = from.to_vec();
        for k in 1..=steps {
            let (s, _) = smoothstep(k as f64 / steps as f64);
            let x = s * n as f64;
            let i = (x.floor() as usize).min(n - 1);
            let f = x - i as f64;
            let q: Vec<f64> = point(i).iter().zip(point(i + 1)).map(|(a, b)| a + f * (b - a)).collect();
            let v: Vec<f64> = q.iter().zip(&last).map(|(a, b)| (a - b) / dt).collect();
            last.clone_from(&q);
            self.cell.robot_mut(Which::B).command_joints(q, v);
            self.step()?;
            if check_collision && self.cell.arm_collision() {
                return Err((FailureKind::Collision, self.collision_message("the approach")));
            }
        }
        self.cell.b.stop_joints();
        Ok(())
    }

    /// What touched what during `during`, for a collision's failure.
    fn collision_message(&self, during: &str) -> String {
        match self.cell.bystander_collision() {
            Some(name) => {
                format!("A or B touches the standing robot `{name}` during {during} at t = {:.2} s", self.cell.time_s)
            }
            None => match self.cell.touching_links() {
                Some((a, b)) => {
                    format!("A and B touch during {during} at t = {:.2} s (A's `{a}`, B's `{b}`)", self.cell.time_s)
                }
                None => format!("A and B touch during {during} at t = {:.2} s", self.cell.time_s),
            },
        }
    }

    fn hold(&mut self, duration: f64) -> Result<(), (FailureKind, String)> {
        let dt = self.cell.world.integration_parameters.dt as f64;
        for _ in 0..(duration / dt).ceil() as usize {
            self.step()?;
        }
        Ok(())
    }

    /// Closes the fingers until each touches the probe, then squeezes: from then on both
    /// fingers are pushed with the grip force and their servos hold them at their mean
    /// position (see [`Robot::grip_force_n`](super::Robot)), so the grip force stays the
    /// commanded one however far the probe travels while it centres, and the fingers stay
    /// synchronised, as a parallel gripper's.
    fn close(&mut self, settings: &SimSettings) -> Result<(), (FailureKind, String)> {
        let dt = self.cell.world.integration_parameters.dt as f64;
        let speed = settings.controller.finger_speed_m_s;
        let nf = self.cell.b.fingers().len();
        let mut touched: Vec<Option<f64>> = vec![None; nf];
        let limit = (0.5 / speed / dt) as usize;
        for _ in 0..limit {
            for (i, t) in touched.iter_mut().enumerate() {
                let f = &self.cell.b.fingers()[i];
                let q = self.cell.b.sim.coord(&self.cell.world, &f.dof);
                if t.is_none() && self.cell.contact_between(&f.colliders, &self.cell.probe_colliders) {
                    *t = Some(q);
                }
                match t {
                    Some(q_touch) => self.cell.b.finger_target(i, *q_touch, 0.0),
                    None => self.cell.b.finger_target(i, q + 0.004, speed),
                }
            }
            if touched.iter().all(Option::is_some) {
                self.cell.b.grip(settings.controller.grip_force_n);
                return Ok(());
            }
            self.step()?;
        }
        Err((FailureKind::NoContact, "the fingers closed without touching the probe".into()))
    }

    /// Steps until the clasp point and the fingers rest: every one of
    /// [`Cell::settle_coords`] changes less than `settle_threshold_m` over the window.
    fn settle(&mut self, settings: &SimSettings) -> Result<f64, (FailureKind, String)> {
        let dt = self.cell.world.integration_parameters.dt as f64;
        let window = (settings.motion.settle_window_s / dt).ceil() as usize;
        let mut history: std::collections::VecDeque<Vec<f64>> = std::collections::VecDeque::new();
        let start = self.cell.time_s;
        loop {
            self.step()?;
            history.push_back(self.cell.settle_coords().into_iter().map(|(_, x)| x).collect());
            if history.len() > window + 1 {
                history.pop_front();
            }
            if history.len() == window + 1 {
                let first = &history[0];
                let settled = history
                    .iter()
                    .all(|h| h.iter().zip(first).all(|(a, b)| (a - b).abs() < settings.motion.settle_threshold_m));
                if settled {
                    return Ok(self.cell.time_s - start);
                }
            }
            if self.cell.time_s - start > settings.motion.settle_timeout_s {
                let first = &history[0];
                let last = &history[history.len() - 1];
                let (worst, change) = last
                    .iter()
                    .zip(first)
                    .map(|(a, b)| (a - b).abs())
                    .enumerate()
                    .fold((0, 0.0), |w, (i, c)| if c > w.1 { (i, c) } else { w });
                let name = self.cell.settle_coords().swap_remove(worst).0;
                return Err((
                    FailureKind::NoSettling,
                    format!(
                        "not settled after {:.2} s: {name} still moved {:.1} um in the last {:.2} s",
                        settings.motion.settle_timeout_s,
                        change * 1e6,
                        settings.motion.settle_window_s
                    ),
                ));
            }
        }
    }

    /// One clasp, phase by phase ([`Phase::SEQUENCE`]), each announced to the observer.
    fn clasp(
        &mut self,
        settings: &SimSettings,
        plan: &ClaspPlan,
        rng: &mut ChaCha8Rng,
        concurrent: bool,
    ) -> Result<ClaspRecord, (FailureKind, String)> {
        let mut state = ClaspState {
            // B's move to its far stand-off starts from where it is now (its last far
            // stand-off, or home), whether it moves with A or after it
            b_far: joint_move(
                self.cell.b.command(),
                &plan.q_b_far,
                &self.cell.b.nominal.chain,
                settings.motion.speed_scale,
            ),
            probe_in_clasp_0: Point3::origin(),
            float_start_s: 0.0,
            record: None,
        };
        for phase in Phase::SEQUENCE {
            self.observer.event(self.cell, &Event::Phase { clasp: &plan.id, phase });
            self.timed(phase, |r| r.phase(phase, settings, plan, rng, concurrent, &mut state))?;
        }
        state.record.ok_or_else(|| (FailureKind::NoContact, "the clasp was never read".into()))
    }

    /// Runs `f` as (part of) `phase`, adding the simulated time it took to the phase's.
    fn timed<T>(&mut self, phase: Phase, f: impl FnOnce(&mut Self) -> T) -> T {
        let t0 = self.cell.time_s;
        let out = f(self);
        self.phase_time_s[phase as usize] += self.cell.time_s - t0;
        out
    }

    /// Runs one phase of a clasp.
    fn phase(
        &mut self,
        phase: Phase,
        settings: &SimSettings,
        plan: &ClaspPlan,
        rng: &mut ChaCha8Rng,
        concurrent: bool,
        state: &mut ClaspState,
    ) -> Result<(), (FailureKind, String)> {
        let speed = settings.motion.speed_scale;
        let d = &settings.disturbance;
        // a direction in the clasp frame is taken where the clasp is when the load starts
        let to_world = match d.frame {
            LoadFrame::World => nalgebra::UnitQuaternion::identity(),
            LoadFrame::Gripper => clasp_frame(self.cell).rotation,
        };
        let load = |until_s, ramp| Load {
            on: d.on,
            force: to_world * d.force_n,
            torque: to_world * d.torque_nm,
            until_s,
            ramp,
        };
        match phase {
            Phase::MoveA => {
                let a_move = joint_move(self.cell.a.command(), &plan.q_a, &self.cell.a.nominal.chain, speed);
                if concurrent {
                    // B from the last far stand-off (or home) to this one while A moves
                    self.moves(Some(a_move), Some(state.b_far.clone()), true)?;
                } else {
                    // A first, then B: B waits at home, away from A's path
                    self.moves(Some(a_move), None, true)?;
                }
            }
            Phase::BFar => {
                if !concurrent {
                    self.moves(None, Some(state.b_far.clone()), true)?;
                }
            }
            Phase::StandOff => {
                let b_near = joint_move(&plan.q_b_far, &plan.q_b_standoff, &self.cell.b.nominal.chain, speed);
                self.set_fingers(settings.controller.finger_open_m);
                self.moves(None, Some(b_near), true)?;
                self.hold(settings.motion.standoff_dwell_s)?;
            }
            Phase::Approach => {
                self.follow(&plan.q_b_standoff.clone(), &plan.approach, settings.motion.approach_s, true)?;
            }
            Phase::Close => {
                self.close(settings)?;
                state.probe_in_clasp_0 = clasp_frame(self.cell).inverse() * probe_centre(self.cell);
            }
            Phase::Float => {
                self.sliding = Some(Default::default());
                self.cell.set_soft_float(&settings.controller, true);
                state.float_start_s = self.cell.time_s;
                // a steady load acts from the start of the float; a knock (impulse), a ramp and
                // A's shift come once the clasp has settled, and the clasp settles again after them
                if d.loads() && d.impulse_s.is_none() && d.ramp_s.is_none() {
                    self.load = Some(load(None, None));
                }
                self.settle(settings)?;
                // seated: the float's reference moves to where B now is (bumpless: its
                // command becomes its encoders' reading), so that the float's spring no
                // longer presses the probe into one side of the grooves; B holds there in its
                // seated float mode, and the clasp settles again
                let here = self.cell.b.q_encoder(&self.cell.world);
                self.cell.b.set_command(&here);
                let seated = Controller { soft_float: settings.controller.seated_float, ..settings.controller.clone() };
                self.cell.set_soft_float(&seated, true);
                self.settle(settings)?;
            }
            Phase::Disturb => {
                if d.loads()
                    && let Some(t) = d.impulse_s
                {
                    self.load = Some(load(Some(self.cell.time_s + t), None));
                }
                if d.loads()
                    && let Some(t) = d.ramp_s
                {
                    self.load = Some(load(None, Some((self.cell.time_s, t))));
                    let dt = self.cell.world.integration_parameters.dt as f64;
                    for _ in 0..((t + d.hold_s) / dt).ceil() as usize {
                        self.step()?;
                    }
                }
                if let Some(q) = &plan.q_a_shifted {
                    let shift = joint_move(self.cell.a.command(), q, &self.cell.a.nominal.chain, speed);
                    self.moves(Some(shift), None, false)?;
                }
            }
            Phase::Resettle => {
                if d.impulse_s.is_some() || d.ramp_s.is_some() || plan.q_a_shifted.is_some() {
                    self.settle(settings)?;
                }
            }
            Phase::Read => {
                let settle_s = self.cell.time_s - state.float_start_s;
                let q_a = self.cell.read_encoders(Which::A, &settings.sensors, rng);
                let q_b = self.cell.read_encoders(Which::B, &settings.sensors, rng);
                let probe_world = probe_centre(self.cell);
                let clasp_world = Point3::from(clasp_frame(self.cell).translation.vector);
                let probe_in_clasp = clasp_frame(self.cell).inverse() * probe_world;
                let slip_m = self.sliding.take().map_or(0.0, |m| m.mean_m());
                let grip_force_n = grip_force(self.cell);
                if !self.cell.fingers_touch_probe() {
                    return Err((FailureKind::NoContact, "the probe left the fingers while settling".into()));
                }
                // what the controller sees of the seat: the fingers close symmetrically (the
                // synchronising servo holds them at their mean), and on a centred ball they
                // stand at the gripper's seated stroke; a ball stopped up a groove's wall by d
                // holds its finger open by d (45 degree walls), and the pair shares it: both
                // stand d / 2 short of the seat
                let fingers = self.cell.b.fingers();
                let mean_stroke = fingers.iter().map(|f| self.cell.b.sim.coord(&self.cell.world, &f.dof)).sum::<f64>()
                    / fingers.len().max(1) as f64;
                let short_m = self.cell.seated_stroke_m - mean_stroke;
                if settings.motion.reject_unseated && short_m > SEAT_TOLERANCE_M {
                    return Err((
                        FailureKind::NotSeated,
                        format!(
                            "the fingers stand {:.2} mm short of their seat: the probe rests about {:.1} mm up a \
                             groove's wall, held there by friction",
                            short_m * 1e3,
                            2.0 * short_m * 1e3
                        ),
                    ));
                }
                let truth = ClaspTruth {
                    probe_world,
                    clasp_world,
                    probe_in_base_a: self.cell.a.sim.world_from_base.inverse() * probe_world,
                    clasp_in_base_b: self.cell.b.sim.world_from_base.inverse() * clasp_world,
                    misalignment_m: clasp_world - probe_world,
                    misalignment_in_clasp_m: -probe_in_clasp.coords,
                    centring_m: (probe_in_clasp - state.probe_in_clasp_0).norm(),
                    slip_m,
                    grip_force_n,
                    settle_s,
                };
                let record = ClaspRecord { id: plan.id.clone(), q_a, q_b, truth };
                self.observer.event(self.cell, &Event::Read(&record));
                state.record = Some(record);
            }
            Phase::Release => self.release(settings, plan)?,
            Phase::Recover => self.recover(settings, plan)?,
        }
        Ok(())
    }

    /// Ends the load and the float: B is commanded where its encoders say it is (bumpless),
    /// stiff again; returns that command.
    fn stiffen_where_b_is(&mut self, settings: &SimSettings) -> Vec<f64> {
        self.load = None;
        self.sliding = None;
        let here = self.cell.b.q_encoder(&self.cell.world);
        self.cell.b.set_command(&here);
        self.cell.set_soft_float(&settings.controller, false);
        here
    }

    /// Opens (or closes) the fingers to `q` (m), ending a grip.
    fn set_fingers(&mut self, q: f64) {
        self.cell.b.fingers_to(q);
    }

    /// After a failed try: B stiff where it is, fingers open, no load, then back to the
    /// stand-off, the far stand-off and home, out of A's way.
    fn recover(&mut self, settings: &SimSettings, plan: &ClaspPlan) -> Result<(), (FailureKind, String)> {
        self.stiffen_where_b_is(settings);
        self.set_fingers(0.0);
        self.hold(0.15)?;
        let chain = &self.cell.b.nominal.chain;
        let speed = settings.motion.speed_scale;
        let back = joint_move(self.cell.b.command(), &plan.q_b_standoff, chain, speed);
        let far = joint_move(&plan.q_b_standoff, &plan.q_b_far, chain, speed);
        let home = joint_move(&plan.q_b_far, &settings.b.home, chain, speed);
        for m in [back, far, home] {
            self.moves(None, Some(m), false)?;
        }
        Ok(())
    }

    /// Bumpless stiffening where B is, open, retreat to the stand-off.
    fn release(&mut self, settings: &SimSettings, plan: &ClaspPlan) -> Result<(), (FailureKind, String)> {
        let here = self.stiffen_where_b_is(settings);
        self.set_fingers(settings.controller.finger_open_m);
        self.hold(settings.motion.release_open_s)?;
        let back: Vec<Vec<f64>> =
            plan.approach.iter().rev().skip(1).cloned().chain([plan.q_b_standoff.clone()]).collect();
        self.follow(&here, &back, settings.motion.approach_s * 0.5, false)?;
        // B backs off to the far stand-off; unless it moves on from there with A's next move,
        // it waits at home, out of A's way, while A moves.
        let far =
            joint_move(self.cell.b.command(), &plan.q_b_far, &self.cell.b.nominal.chain, settings.motion.speed_scale);
        self.moves(None, Some(far), false)?;
        if !settings.motion.concurrent_moves {
            let home =
                joint_move(&plan.q_b_far, &settings.b.home, &self.cell.b.nominal.chain, settings.motion.speed_scale);
            self.moves(None, Some(home), false)?;
        }
        Ok(())
    }
}

/// The base estimate B aims through before its next clasp: the nominal guess until a clasp
/// has been made; then the nominal rotation with the translation refitted to the clasps so
/// far; from `full_estimate_after` clasps on, the whole transform (SVD). The readings go
/// through the nominal models only, as on a real controller: no truth here.
pub fn running_estimate(cell: &Cell, settings: &SimSettings, records: &[ClaspRecord]) -> Isometry3<f64> {
    let nominal = settings.nominal_base_a_from_base_b;
    if !settings.aiming.running_estimate || records.is_empty() {
        return nominal;
    }
    let pairs: Vec<crate::calib::ClaspPair> = records
        .iter()
        .map(|r| {
            let p_in_a = Point3::from(cell.a.nominal.chain.base_from_tip(&r.q_a).translation.vector);
            let p_in_b = Point3::from(cell.b.nominal.chain.base_from_tip(&r.q_b).translation.vector);
            crate::calib::ClaspPair::new(r.id.clone(), p_in_a, p_in_b)
        })
        .collect();
    if pairs.len() >= settings.aiming.full_estimate_after
        && let Ok(c) =
            crate::calib::calibrate(&pairs, &crate::calib::CalibOptions::with_method(crate::calib::Method::Svd))
    {
        return c.base_a_from_base_b;
    }
    // a degenerate set (or too few clasps) fixes the translation only
    let r = nominal.rotation;
    let t = pairs.iter().map(|p| p.p_in_a.coords - r * p.p_in_b.coords).sum::<Vector3<f64>>() / pairs.len() as f64;
    Isometry3::from_parts(Translation3::from(t), r)
}

/// Runs every planned clasp. Before each, B's moves are replanned through the running
/// estimate (when the scene asks for it); a clasp that fails is tried again up to
/// `motion.retries` times from its stand-off.
pub fn run_clasps<O: Observer>(
    cell: &mut Cell,
    settings: &SimSettings,
    plans: &[ClaspPlan],
    observer: &mut O,
) -> Result<SimRun, ClaspFailure> {
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed ^ 0x5E45_0125);
    let mut records = Vec::new();
    let mut failures = Vec::new();
    let mut done = Vec::with_capacity(plans.len());
    let mut runner = Runner { cell, observer, phase_time_s: [0.0; 11], load: None, sliding: None };
    // Where the floats of clasps that touched but did not settle moved B's TCP (base B, through
    // the nominal model at the encoders, as the controller sees it), summed: before any clasp
    // has been read, the aim is corrected by it.
    let mut floated_b = Vector3::zeros();
    // The plan met the full margin through the nominal guess; an estimate moves the same
    // target by millimetres, so half the margin still keeps it clear of the limits.
    let margin = 0.5 * settings.limits.limit_margin_rad;
    let plan_motion = settings.plan_motion();
    let replan = |cell: &Cell, plan: &mut ClaspPlan, estimate: &Isometry3<f64>, what: &str| {
        plan_b(
            &cell.b.nominal.chain,
            (&plan_motion, &settings.limits),
            &plan.probe_in_a,
            estimate,
            &plan.q_b_far,
            margin,
        )
        .map(|b| {
            plan.q_b_far = b.q_far;
            plan.q_b_standoff = b.q_standoff;
            plan.approach = b.approach;
        })
        .map_err(|m| (FailureKind::Unreachable, format!("{what}: {m}")))
    };
    // the base estimate shifted so that B aims `shift` (base B) further than it would
    let shifted = |estimate: Isometry3<f64>, shift: &Vector3<f64>| {
        Isometry3::from_parts(
            Translation3::from(estimate.translation.vector - estimate.rotation * shift),
            estimate.rotation,
        )
    };
    for (k, planned) in plans.iter().enumerate() {
        runner.observer.event(runner.cell, &Event::Started { k, n: plans.len(), clasp: &planned.id });
        let mut plan = planned.clone();
        let mut outcome = Ok(());
        let mut estimate = running_estimate(runner.cell, settings, &records);
        if settings.aiming.running_estimate && !records.is_empty() {
            outcome = replan(runner.cell, &mut plan, &estimate, "through the running estimate");
        } else if settings.aiming.running_estimate && floated_b != Vector3::zeros() {
            estimate = shifted(estimate, &floated_b);
            outcome = replan(runner.cell, &mut plan, &estimate, "through where earlier floats moved B");
        }
        let mut tries = 0;
        let outcome = loop {
            if let Err(e) = outcome {
                break Err(e);
            }
            // a retry moves the arms one after the other, whatever the scene says
            match runner.clasp(settings, &plan, &mut rng, settings.motion.concurrent_moves && tries == 0) {
                Ok(r) => break Ok(r),
                Err((kind, message)) => {
                    // a clasp that touched and was still centring when it timed out: its float
                    // moved B toward the probe, so the next try aims where B has got to
                    let centring = matches!(kind, FailureKind::NoSettling | FailureKind::NotSeated);
                    let floated = (centring && settings.aiming.running_estimate).then(|| {
                        let chain = &runner.cell.b.nominal.chain;
                        let now = chain.base_from_tip(&runner.cell.b.q_encoder(&runner.cell.world));
                        now.translation.vector - chain.base_from_tip(plan.q_b_clasp()).translation.vector
                    });
                    if let Some(d) = floated
                        && records.is_empty()
                    {
                        floated_b += d;
                    }
                    if kind == FailureKind::Diverged
                        || settings.motion.on_failure == OnFailure::Fail
                        || tries >= settings.motion.retries
                    {
                        break Err((kind, message));
                    }
                    tries += 1;
                    runner.observer.event(runner.cell, &Event::Retry { clasp: &plan.id, kind, message: &message });
                    runner.observer.event(runner.cell, &Event::Phase { clasp: &plan.id, phase: Phase::Recover });
                    outcome = runner.timed(Phase::Recover, |r| r.recover(settings, &plan));
                    if let (Ok(()), Some(d)) = (&outcome, floated) {
                        estimate = shifted(estimate, &d);
                        outcome = replan(runner.cell, &mut plan, &estimate, "through where the float moved B");
                    }
                }
            }
        };
        done.push(plan.clone());
        match outcome {
            Ok(r) => records.push(r),
            Err((kind, message)) => {
                let message = if tries > 0 { format!("{message} (after {tries} retries)") } else { message };
                let failure = ClaspFailure { clasp: plan.id.clone(), kind, message };
                runner.observer.event(runner.cell, &Event::Failed(&failure));
                if settings.motion.on_failure == OnFailure::Fail || kind == FailureKind::Diverged {
                    return Err(failure);
                }
                failures.push(failure);
                runner.observer.event(runner.cell, &Event::Phase { clasp: &plan.id, phase: Phase::Recover });
                runner
                    .timed(Phase::Recover, |r| r.recover(settings, &plan))
                    .map_err(|(kind, message)| ClaspFailure { clasp: plan.id.clone(), kind, message })?;
            }
        }
    }
    let phase_time_s = Phase::ALL.map(|p| (p, runner.phase_time_s[p as usize]));
    Ok(SimRun {
        plans: done,
        records,
        failures,
        sim_time_s: runner.cell.time_s,
        steps: runner.cell.steps,
        phase_time_s,
    })
}
