//! The plan stage's own settings: what it reads of a scene, typed, without the file. The
//! scene reader builds them (`Scene::plan_settings`) and maps a [`SettingError`]'s field to
//! the file's line; the planner never sees the file.

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};

use super::design::Criterion;
use crate::calib::{KinematicPrior, ParamSet};
use crate::geometry::{Collision, PackagePaths};

/// Where the clasps happen.
#[derive(Debug, Clone, PartialEq)]
pub enum ClaspTargets {
    /// Explicit probe centres in base A, with their line in the file.
    Explicit(Vec<(Point3<f64>, usize)>),
    /// Generated: `count` targets in the box, at least `min_spread_m` apart.
    Generated {
        /// Number of targets.
        count: usize,
        /// Lower corner (base A, m).
        min: Point3<f64>,
        /// Upper corner (base A, m).
        max: Point3<f64>,
        /// Minimum distance between targets (m).
        min_spread_m: f64,
    },
}

/// How generated clasps are chosen (`clasps.plan`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ClaspChoice {
    /// Uniform in the box, redrawn where unreachable.
    Random,
    /// Selected from candidates by a design criterion ([`super::design`]).
    Designed(Criterion),
}

/// A designed plan's settings (`[clasps]`).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpec {
    /// How clasps are chosen.
    pub choice: ClaspChoice,
    /// Candidates drawn.
    pub candidates: usize,
    /// Misalignment 1-sigma along B's clasp axes (m), random from clasp to clasp.
    pub clasp_sigma_m: Vector3<f64>,
    /// 1-sigma of a constant offset of the clasp centre along B's clasp axes (m).
    pub clasp_offset_sigma_m: Vector3<f64>,
    /// Clearance between the robots on every move (m).
    pub clearance_m: f64,
}

/// Candidates a designed plan draws by default.
pub const DEFAULT_PLAN_CANDIDATES: usize = 2000;
/// A clasp's random misalignment 1-sigma along B's clasp axes by default (mm): the default
/// cell's spread over 144 clasps (seeds 1 to 4, three plans) with kinematic errors off.
pub const DEFAULT_CLASP_SIGMA_MM: [f64; 3] = [0.0056, 0.0026, 0.0106];
/// The 1-sigma of the clasp centre's constant offset by default (mm): the same clasps' mean
/// misalignment (-0.00004, -0.0159, -0.0046 mm), taken as the size of an unknown offset.
pub const DEFAULT_CLASP_OFFSET_SIGMA_MM: [f64; 3] = [0.00004, 0.0159, 0.0046];
/// Clearance kept on every move by default (mm).
pub const DEFAULT_CLEARANCE_MM: f64 = 10.0;

/// Target selection limits.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetLimits {
    /// Margin from joint limits (rad).
    pub limit_margin_rad: f64,
    /// Minimum Jacobian singular value.
    pub min_singular_value: f64,
    /// Probe tilt (rad).
    pub probe_tilt_rad: f64,
}

/// The parts of B's motion the plan sets (`[motion]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanMotion {
    /// Joint speed as a fraction of each joint's limit.
    pub speed_scale: f64,
    /// Distance of the stand-off pose from the clasp along the approach (m).
    pub standoff_m: f64,
    /// IK waypoints on the straight approach.
    pub approach_waypoints: usize,
    /// A and B move together between clasps (else A first, then B).
    pub concurrent_moves: bool,
}

/// One robot as the plan sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanRobot {
    /// Start configuration (rad).
    pub home: Vec<f64>,
    /// Whether the arm's links collide.
    pub collision: Collision,
    /// The base's orientation in the world (gravity and A's shift are given in the world).
    pub world_rotation: UnitQuaternion<f64>,
}

/// Everything the plan stage reads.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanSettings {
    /// The scene's seed (each draw salts it).
    pub seed: u64,
    /// Robot A (the probe) and B (the gripper).
    pub a: PlanRobot,
    /// Robot B.
    pub b: PlanRobot,
    /// Where `package://` meshes are found.
    pub packages: PackagePaths,
    /// The nominal guess of base A from base B.
    pub nominal_base_a_from_base_b: Isometry3<f64>,
    /// Where the clasps happen.
    pub clasps: ClaspTargets,
    /// How they are chosen and the design's model.
    pub design: DesignSpec,
    /// Target selection limits.
    pub limits: TargetLimits,
    /// B's motion.
    pub motion: PlanMotion,
    /// The gripper's open width (m): B's fingers on the approach.
    pub finger_open_m: f64,
    /// Gravity in the world (m/s^2).
    pub gravity: Vector3<f64>,
    /// A's shift during the disturbance, in the world (m).
    pub a_shift_m: Vector3<f64>,
    /// Encoder 1-sigma (rad), noise and quantisation.
    pub encoder_sigma_rad: f64,
    /// Kinematic parameters the calibration estimates beside the base.
    pub identify: ParamSet,
    /// The prior of the parameters not estimated.
    pub prior: Option<KinematicPrior>,
    /// The base's yardsticks: rotation (rad) and translation (m) tolerances.
    pub tolerance: (f64, f64),
}

/// A setting the plan cannot use: the dotted field as the scene file names it, and why. The
/// scene reader turns it into `file:line: field: message`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SettingError {
    /// Dotted field (`clasps.box_min_m`, `clasps.targets_m[2]`).
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl SettingError {
    pub(crate) fn new(field: impl Into<String>, message: impl Into<String>) -> SettingError {
        SettingError { field: field.into(), message: message.into() }
    }
}
