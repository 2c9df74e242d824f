//! The centring rows: how far the probe centres across each groove and how fast, against a
//! small integrated model (B's arm mass matrix and dampers, the synchronised fingers, the
//! groove's wedge).

use nalgebra::Vector3;

use super::ValidateSettings;
use super::protocol::{
    CENTRED_M, CENTRED_REST_MM, CENTRING_MODEL_STEP_S, CENTRING_OFFSET_M, CENTRING_TIMEOUT_S, clasp_ran, first_clasp,
};
use super::{Axis, Experiment, ExperimentId, ToleranceKind, Unit};
use crate::scene::{Disturbance, SoftFloat};
use crate::sim::rig::{arm_mass_matrix, finger_mass_kg, finger_side};
use crate::sim::{Cell, Event, Observer, Phase, SimError, clasp_frame, probe_centre, run_clasps};

/// Where the probe ends up when it starts off centre (see [`clasp_centring`]).
#[derive(Default)]
pub(super) struct CentringTrace {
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
                self.centred_s = Some(cell.time_s() - t0);
            }
        }
    }

    fn event(&mut self, cell: &Cell, event: &Event) {
        match event {
            Event::Phase { phase: Phase::Float, .. } if self.float_start_s.is_none() => {
                self.float_start_s = Some(cell.time_s());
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
pub(super) fn wedge_finger_side(cell: &Cell, k: usize) -> f64 {
    finger_side(cell, usize::from(k == 2))
}

/// What the centring model ([`centring_time_s`]) takes of the gripper and of B's float.
pub(super) struct CentringRig<'a> {
    /// B's arm mass matrix (kg m^2) and nominal Jacobian at the clasp, and its joint dampers'
    /// gain (N m s/rad, the same on every joint: the Cartesian float's).
    pub(super) mass: &'a nalgebra::DMatrix<f64>,
    pub(super) jacobian: &'a nalgebra::Matrix6xX<f64>,
    pub(super) damper: f64,
    /// The clasp frame's rotation in B's base frame.
    pub(super) clasp_in_base: nalgebra::UnitQuaternion<f64>,
    /// The clasp axis across the wedge finger's groove (0 = x, 2 = z), and that finger's side
    /// (the sign of y in the clasp frame).
    pub(super) axis: usize,
    pub(super) side: f64,
    /// The float's translational stiffness along the clasp axes (N/m).
    pub(super) float_k: Vector3<f64>,
    /// The grip force (N), the finger-probe friction, and the synchronising servo's
    /// stiffness (N/m), damping (N s/m) and force cap (N).
    pub(super) grip: f64,
    pub(super) mu: f64,
    pub(super) sync_k: f64,
    pub(super) sync_c: f64,
    pub(super) sync_max: f64,
}

/// How long (s) the probe, `offset` (m) off the centre along the rig's axis when the fingers
/// have closed on it, takes to come within [`CENTRED_M`] of it ([`clasp_centring`] derives
/// the model); `NaN` if not within 30 s.
pub(super) fn centring_time_s(rig: &CentringRig, offset: f64) -> f64 {
    let path = centring_path(rig, offset);
    match path.last() {
        Some(&(t, a, y)) if a.hypot(y) < CENTRED_M => t,
        _ => f64::NAN,
    }
}

/// The model's path of the ball in the clasp frame (time s, along the axis m, across it m,
/// with y mirrored so that the wedge finger is at +y), every 0.25 ms, until the ball is
/// within [`CENTRED_M`] of the centre or for 30 s.
pub(super) fn centring_path(rig: &CentringRig, offset: f64) -> Vec<(f64, f64, f64)> {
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
pub(super) fn rest_dead_band_mm(s: &ValidateSettings, cell: &Cell) -> f64 {
    let mu = s.sim.physics.clasp_mu();
    let grip = s.sim.controller.grip_force_n;
    let Some(m_f) = finger_mass_kg(cell) else { return f64::NAN };
    let omega = 2.0 * std::f64::consts::PI * s.sim.physics.contact_natural_frequency_hz;
    let weight = m_f * s.sim.physics.gravity.norm() / s.sim.controller.finger_sync_stiffness_n_per_m;
    let friction = 2.0 * std::f64::consts::SQRT_2 * mu * grip / (2.0 * m_f * omega * omega);
    (weight + friction) * 1e3
}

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
pub(super) fn clasp_centring(s: &ValidateSettings) -> Result<Vec<Experiment>, SimError> {
    let mut out = Vec::new();
    let mu = s.sim.physics.clasp_mu();
    let grip = s.sim.controller.grip_force_n;
    for k in [0, 2] {
        let (one, mut cell, mut plan) = first_clasp(s, |one| {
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
            &cell.b().nominal.chain,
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
        let tolerance_mm = CENTRED_REST_MM.max(rest_dead_band_mm(s, &cell));
        out.push(Experiment::new(
            ExperimentId::ClaspCentring,
            Some(Axis::Along(k)),
            rest_mm,
            0.0,
            Unit::Millimetre,
            tolerance_mm,
            ToleranceKind::Absolute,
        ));
        if let SoftFloat::Cartesian { translation_n_per_m, .. } = s.sim.controller.soft_float {
            let q = plan.q_b_clasp().to_vec();
            let chain = &cell.b().nominal.chain;
            let jacobian = chain.jacobian(&q);
            let predicted = trace.arm_mass.as_ref().map_or(f64::NAN, |mass| {
                let rig = CentringRig {
                    mass,
                    jacobian: &jacobian,
                    damper: s.sim.controller.arm_damping_nms_per_rad * s.sim.controller.soft_float_damping_scale,
                    clasp_in_base: chain.base_from_tip(&q).rotation,
                    axis: k,
                    side: wedge_finger_side(&cell, k),
                    float_k: translation_n_per_m,
                    grip,
                    mu,
                    sync_k: s.sim.controller.finger_sync_stiffness_n_per_m,
                    sync_c: s.sim.controller.finger_sync_damping_ns_per_m,
                    sync_max: cell.b().fingers().first().map_or(f64::NAN, |f| f.max_force),
                };
                centring_time_s(&rig, CENTRING_OFFSET_M)
            });
            let measured = trace.centred_s.unwrap_or(f64::NAN);
            out.push(Experiment::new(
                ExperimentId::ClaspCentringTime,
                Some(Axis::Along(k)),
                measured,
                predicted,
                Unit::Second,
                0.25,
                ToleranceKind::Relative,
            ));
        }
    }
    Ok(out)
}
