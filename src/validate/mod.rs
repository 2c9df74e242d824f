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

mod block;
mod centring;
mod clasp_load;
mod compliance;
mod grip;
mod protocol;
mod settings;

pub use crate::sim::cross_slip;
use block::{block_experiments, finger_slip_onset, finger_wedge_onset};
use centring::clasp_centring;
use clasp_load::clasp_load_experiments;
pub use clasp_load::{LoadSample, clasp_under_load, slip_onset_n};
use compliance::{arm_stiffness, float_compliance};
use grip::grip_force;
pub use settings::ValidateSettings;

use serde::Serialize;

use crate::sim::SimError;

/// How a tolerance is meant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ToleranceKind {
    /// `|measured - predicted| <= tolerance * |predicted|`.
    Relative,
    /// `|measured - predicted| <= tolerance`, or for a drift `measured <= tolerance`.
    Absolute,
}

/// An experiment (a row of the report), by its name in docs/validate.md.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExperimentId {
    /// `block-slip-onset`.
    BlockSlipOnset,
    /// `block-hold-drift`.
    BlockHoldDrift,
    /// `finger-slip-onset`.
    FingerSlipOnset,
    /// `finger-wedge-onset`.
    FingerWedgeOnset,
    /// `grip-force`.
    GripForce,
    /// `float-compliance`.
    FloatCompliance,
    /// `arm-stiffness`.
    ArmStiffness,
    /// `clasp-pull-out`.
    ClaspPullOut,
    /// `clasp-hold-drift`.
    ClaspHoldDrift,
    /// `clasp-centring`.
    ClaspCentring,
    /// `clasp-centring-time`.
    ClaspCentringTime,
}

impl ExperimentId {
    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            ExperimentId::BlockSlipOnset => "block-slip-onset",
            ExperimentId::BlockHoldDrift => "block-hold-drift",
            ExperimentId::FingerSlipOnset => "finger-slip-onset",
            ExperimentId::FingerWedgeOnset => "finger-wedge-onset",
            ExperimentId::GripForce => "grip-force",
            ExperimentId::FloatCompliance => "float-compliance",
            ExperimentId::ArmStiffness => "arm-stiffness",
            ExperimentId::ClaspPullOut => "clasp-pull-out",
            ExperimentId::ClaspHoldDrift => "clasp-hold-drift",
            ExperimentId::ClaspCentring => "clasp-centring",
            ExperimentId::ClaspCentringTime => "clasp-centring-time",
        }
    }
}

/// The axis of a per-axis experiment: a gripper or world axis (0, 1, 2 for x, y, z), or a
/// signed clasp axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Along an axis (`x`).
    Along(usize),
    /// Along its positive sense (`+x`).
    Plus(usize),
    /// Along its negative sense (`-x`).
    Minus(usize),
}

impl std::fmt::Display for Axis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = |k: usize| ["x", "y", "z"].get(k).copied().unwrap_or("?");
        f.pad(&match self {
            Axis::Along(k) => name(*k).to_string(),
            Axis::Plus(k) => format!("+{}", name(*k)),
            Axis::Minus(k) => format!("-{}", name(*k)),
        })
    }
}

/// The unit an experiment is reported in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Newton.
    Newton,
    /// Micrometre per second (a drift).
    MicronPerSecond,
    /// Millimetre.
    Millimetre,
    /// Micrometre.
    Micron,
    /// Second.
    Second,
}

impl std::fmt::Display for Unit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(match self {
            Unit::Newton => "N",
            Unit::MicronPerSecond => "um/s",
            Unit::Millimetre => "mm",
            Unit::Micron => "um",
            Unit::Second => "s",
        })
    }
}

impl std::fmt::Display for ExperimentId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Serialises a value by its `Display` (the report's JSON keeps the names it always had).
fn by_name<T: std::fmt::Display, S: serde::Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(v)
}

fn axis_by_name<S: serde::Serializer>(v: &Option<Axis>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(a) => s.collect_str(a),
        None => s.serialize_none(),
    }
}

/// One experiment's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Experiment {
    /// Which experiment.
    #[serde(serialize_with = "by_name")]
    pub name: ExperimentId,
    /// The axis, for per-axis experiments.
    #[serde(serialize_with = "axis_by_name")]
    pub axis: Option<Axis>,
    /// What the simulation gave.
    pub measured: f64,
    /// What mechanics predicts.
    pub predicted: f64,
    /// Unit of both.
    #[serde(serialize_with = "by_name")]
    pub unit: Unit,
    /// Tolerance.
    pub tolerance: f64,
    /// How the tolerance is meant.
    pub tolerance_kind: ToleranceKind,
    /// Whether the measurement is within it.
    pub pass: bool,
}

impl Experiment {
    fn new(
        name: ExperimentId,
        axis: Option<Axis>,
        measured: f64,
        predicted: f64,
        unit: Unit,
        tolerance: f64,
        kind: ToleranceKind,
    ) -> Self {
        let pass = measured.is_finite()
            && match kind {
                ToleranceKind::Relative => (measured - predicted).abs() <= tolerance * predicted.abs(),
                ToleranceKind::Absolute => (measured - predicted).abs() <= tolerance,
            };
        Experiment { name, axis, measured, predicted, unit, tolerance, tolerance_kind: kind, pass }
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
}

/// Runs every built experiment at the scene's physics.
pub fn validate(s: &ValidateSettings) -> Result<Report, SimError> {
    validate_with_progress(s, &mut |_, _, _| {})
}

/// [`validate`], telling `progress` each stage as it starts: `(stage, index, stages)`.
pub fn validate_with_progress(
    s: &ValidateSettings,
    progress: &mut dyn FnMut(&str, usize, usize),
) -> Result<Report, SimError> {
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
    let mut experiments = block_experiments(s)?;
    next(progress);
    experiments.push(finger_slip_onset(s)?);
    next(progress);
    experiments.push(finger_wedge_onset(s)?);
    next(progress);
    experiments.push(grip_force(s)?);
    next(progress);
    experiments.extend(float_compliance(s)?);
    next(progress);
    experiments.extend(arm_stiffness(s)?);
    next(progress);
    experiments.extend(clasp_load_experiments(s)?);
    next(progress);
    experiments.extend(clasp_centring(s)?);
    Ok(Report { scene: s.name.clone(), experiments })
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
        let rig = super::centring::CentringRig {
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
        let path = super::centring::centring_path(&rig, 3e-3);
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
        let total = super::centring::centring_time_s(&rig, 3e-3);
        assert!(total > 0.0 && total < (3e-3 - super::protocol::CENTRED_M) / speed, "{total} s");
    }

    #[test]
    fn the_joint_float_gives_way_as_its_gains_and_gravity_say() {
        // B on its joint float (gains 0.001 of the arm's): the deflection under 0.5 N against
        // J (K + H)^-1 J^T; without the gravity stiffness H the prediction along y was 15%
        // short (1.53 mm against 1.77), so the 10% tolerance separates the two
        let overrides = [("controller.soft_float".to_string(), "\"joint\"".to_string())];
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
        let scene = crate::scene::load_scene(&path, &overrides).unwrap();
        let rows = super::compliance::float_compliance(&super::ValidateSettings::of(&scene)).unwrap();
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
        let rows = super::centring::clasp_centring(&super::ValidateSettings::of(&scene)).unwrap();
        let time_z = rows
            .iter()
            .find(|r| r.name == super::ExperimentId::ClaspCentringTime && r.axis == Some(super::Axis::Along(2)))
            .unwrap();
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
