//! The clasp under load: its pull-out and hold drift per signed clasp axis, and the traced
//! clasp under a ramped load ([`clasp_under_load`]).

use nalgebra::Vector3;

use super::ValidateSettings;
use super::protocol::{SLIP_ONSET_M, clasp_ran, first_clasp};
use super::{Axis, Experiment, ExperimentId, ToleranceKind, Unit};
use crate::scene::{Disturbance, LoadFrame, Pushed};
use crate::sim::rig::grip_contact_forces;
use crate::sim::{Cell, Event, Observer, Phase, SimError, clasp_frame, probe_centre, probe_in_fingers, run_clasps};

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
pub(super) struct LoadTrace {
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
            self.start_s = cell.time_s();
            self.probe_0 = probe;
            self.fingers_0 = fingers.clone();
        }
        self.slip.step(cell);
        let on_fingers = fingers.iter().zip(&self.fingers_0).map(|(p, p0)| p - p0).collect();
        self.samples.push(LoadSample {
            t_s: cell.time_s() - self.start_s,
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
    s: &ValidateSettings,
    direction: Vector3<f64>,
    force_n: f64,
    ramp_s: f64,
    hold_s: f64,
) -> Result<Vec<LoadSample>, SimError> {
    let (one, mut cell, plan) = first_clasp(s, |one| {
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
pub(super) fn predicted_capacity(s: &ValidateSettings) -> [f64; 3] {
    let mu = s.sim.physics.clasp_mu();
    crate::gripper::clasp_capacity_n(s.sim.controller.grip_force_n, mu)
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
pub(super) fn clasp_load_experiments(s: &ValidateSettings) -> Result<Vec<Experiment>, SimError> {
    let capacity = predicted_capacity(s);
    let mut pull = Vec::new();
    let mut hold = Vec::new();
    for (k, &c) in capacity.iter().enumerate() {
        for (sign, name) in [(1.0, Axis::Plus(k)), (-1.0, Axis::Minus(k))] {
            let samples = clasp_under_load(s, Vector3::ith(k, sign), 1.5 * c, 12.0, 0.0)?;
            let onset = slip_onset_n(&samples, c);
            pull.push(Experiment::new(
                ExperimentId::ClaspPullOut,
                Some(name),
                onset,
                c,
                Unit::Newton,
                0.10,
                ToleranceKind::Relative,
            ));
            let (ramp_s, hold_s) = (1.0, 5.0);
            let samples = clasp_under_load(s, Vector3::ith(k, sign), 0.8 * c, ramp_s, hold_s)?;
            let end = ramp_s + hold_s - 0.05;
            let drift_um_s = hold_drift_um_s(&samples, end - 3.0, end);
            hold.push(Experiment::new(
                ExperimentId::ClaspHoldDrift,
                Some(name),
                drift_um_s,
                0.0,
                Unit::MicronPerSecond,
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
pub(super) fn hold_drift_um_s(samples: &[LoadSample], from_s: f64, to_s: f64) -> f64 {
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
