//! The scene's typed settings by stage: the robots, the physics, the controllers, the motion,
//! the aiming, the sensors, the disturbance and the calibration (every key in SI units,
//! named in its field). The plan stage's own settings are `crate::plan::PlanSettings`.

use std::path::PathBuf;

use nalgebra::{Isometry3, Vector3};

/// One robot of the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpec {
    /// Arm URDF.
    pub arm: PathBuf,
    /// Tool URDF.
    pub tool: PathBuf,
    /// Ground truth pose of the base link in the world.
    pub world_from_base: Isometry3<f64>,
    /// Start configuration (rad).
    pub home: Vec<f64>,
    /// True minus nominal joint zero (rad): the encoder reads `q_true + offset`... see [`crate::sim`].
    pub zero_offsets_rad: Vec<f64>,
    /// Lengthening of each joint origin of the true robot (m).
    pub link_length_errors_m: Vec<f64>,
    /// Whether the arm's links collide.
    pub collision: crate::geometry::Collision,
    /// The chain's base link, the tool's flange and mount, and the TCP (`tcp_link`, else the
    /// tool's one fixed leaf).
    pub chain: crate::kinematics::ChainSpec,
    /// The true TCP minus the nominal one, in the TCP frame (m).
    pub tcp_error_m: Vector3<f64>,
}

impl RobotSpec {
    /// The nominal model: arm and tool as the scene names them.
    pub fn model(&self) -> Result<crate::kinematics::RobotModel, crate::kinematics::KinematicsError> {
        crate::kinematics::RobotModel::load(&self.arm, Some(&self.tool), &self.chain)
    }
}

/// Which of B's joints float during the clasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SoftFloatJoints {
    /// The last three (the wrist).
    Wrist,
    /// All six.
    All,
}

/// How B floats during the clasp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SoftFloat {
    /// B's joint gains scaled down (`soft_float_scale`, on `soft_float_joints`).
    Joint,
    /// A Cartesian spring at the clasp centre: stiffness along and about the gripper's axes,
    /// mapped to joint torques `J^T (K_t dp; K_r dθ)` at every step, with joint damping.
    Cartesian {
        /// Translational stiffness along the gripper's x, y, z (N/m).
        translation_n_per_m: Vector3<f64>,
        /// Rotational stiffness about the gripper's x, y, z (N m/rad).
        rotation_nm_per_rad: Vector3<f64>,
    },
}

/// When gravity is compensated by feed-forward.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GravityCompensation {
    /// Never: the arms sag by load over stiffness.
    Never,
    /// While B floats (as industrial soft-float modes do).
    SoftFloat,
    /// Always.
    Always,
}

/// How a multibody contact's friction is projected onto its friction disc
/// (`physics.friction_projection`; `vendor/rapier3d/PATCH.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionProjection {
    /// Rapier's: each tangent row stepped by its own effective mass, so a sliding contact's
    /// friction points against its slip weighted by those masses (up to 54 degrees off the
    /// slip on a 9-to-1 multibody: `examples/cross_slip.rs`).
    Rapier,
    /// One step size for both rows while the contact slides: the friction converges
    /// against the slip (Coulomb's maximum dissipation). The default.
    #[default]
    Coulomb,
}

/// When a multibody's joint-space mass matrix is formed (`physics.mass_matrix_update`;
/// `vendor/rapier3d/PATCH.md`, patch 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MassMatrixUpdate {
    /// Once per step, kept over its substeps (as the constraints' `M⁻¹ Jᵀ` are): each substep
    /// still recomputes the free accelerations at its own state. The default.
    #[default]
    Step,
    /// Rapier's: formed again, with both its LU factors, before every substep but the last.
    Substep,
}

/// What to do with a failed clasp.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OnFailure {
    /// Skip it and report it.
    Skip,
    /// Fail the run.
    Fail,
}

/// Physics settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Physics {
    /// Time step (s).
    pub dt_s: f64,
    /// Solver iterations.
    pub solver_iterations: usize,
    /// Gauss-Seidel passes per solver iteration.
    pub pgs_iterations: usize,
    /// Unbiased relaxation passes per substep (0: friction is solved in the biased pass).
    pub stabilization_iterations: usize,
    /// How multibody contacts project their friction (see [`FrictionProjection`]).
    pub friction_projection: FrictionProjection,
    /// When the multibodies' mass matrices are formed (see [`MassMatrixUpdate`]).
    pub mass_matrix_update: MassMatrixUpdate,
    /// Contact recycling distance (mm; 0: none).
    pub contact_recycle_mm: f64,
    /// Contact natural frequency (Hz).
    pub contact_natural_frequency_hz: f64,
    /// Finger friction.
    pub finger_friction: f64,
    /// Probe friction.
    pub probe_friction: f64,
    /// Gravity (m/s^2).
    pub gravity: Vector3<f64>,
}

impl Physics {
    /// The friction coefficient of the clasp's contacts: the finger pad's times the probe
    /// ball's, as the testbed's contacts combine them.
    pub fn clasp_mu(&self) -> f64 {
        self.finger_friction * self.probe_friction
    }
}

/// Controller settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// Arm stiffness (N m/rad).
    pub arm_stiffness_nm_per_rad: f64,
    /// Arm damping (N m s/rad).
    pub arm_damping_nms_per_rad: f64,
    /// How B floats.
    pub soft_float: SoftFloat,
    /// How B floats once the probe is seated (its reference then moved to the seated pose).
    pub seated_float: SoftFloat,
    /// Soft-float stiffness scale.
    pub soft_float_scale: f64,
    /// Soft-float damping scale.
    pub soft_float_damping_scale: f64,
    /// Soft-float joints.
    pub soft_float_joints: SoftFloatJoints,
    /// Gravity compensation.
    pub gravity_compensation: GravityCompensation,
    /// Finger stiffness (N/m).
    pub finger_stiffness_n_per_m: f64,
    /// Finger damping (N s/m).
    pub finger_damping_ns_per_m: f64,
    /// Grip force (N).
    pub grip_force_n: f64,
    /// Synchronisation stiffness of the closed fingers (N/m).
    pub finger_sync_stiffness_n_per_m: f64,
    /// Synchronisation damping of the closed fingers (N s/m).
    pub finger_sync_damping_ns_per_m: f64,
    /// Finger position while open (m).
    pub finger_open_m: f64,
    /// Finger closing speed (m/s).
    pub finger_speed_m_s: f64,
    /// Finger position at which the grooves touch a centred probe (m), as the scene states it;
    /// the testbed computes it from the gripper's and probe's geometry and refuses a stated
    /// value that differs from that by more than the seat check's 0.25 mm.
    pub seated_stroke_m: Option<f64>,
}

/// Motion settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    /// Fraction of URDF velocity limits.
    pub speed_scale: f64,
    /// Stand-off distance (m).
    pub standoff_m: f64,
    /// Approach duration (s).
    pub approach_s: f64,
    /// Approach IK waypoints.
    pub approach_waypoints: usize,
    /// Settling threshold (m, at the TCPs and fingers).
    pub settle_threshold_m: f64,
    /// Settling window (s).
    pub settle_window_s: f64,
    /// Settling timeout (s).
    pub settle_timeout_s: f64,
    /// Failed clasps.
    pub on_failure: OnFailure,
    /// Tries again after a failed clasp (from its stand-off).
    pub retries: usize,
    /// B goes from far stand-off to far stand-off while A moves (else home, after A).
    pub concurrent_moves: bool,
    /// A settled clasp whose fingers stand short of their seat fails instead of being read.
    pub reject_unseated: bool,
    /// B's wait at its stand-off before the approach (s).
    pub standoff_dwell_s: f64,
    /// The fingers' opening time before B backs off a read clasp (s).
    pub release_open_s: f64,
}

impl Motion {
    /// The parts of the motion the plan sets (B's stand-off, approach and speeds).
    pub fn plan_motion(&self) -> crate::plan::PlanMotion {
        crate::plan::PlanMotion {
            speed_scale: self.speed_scale,
            standoff_m: self.standoff_m,
            approach_waypoints: self.approach_waypoints,
            concurrent_moves: self.concurrent_moves,
        }
    }
}

/// How B aims at A's probe.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Aiming {
    /// Refit the base estimate from the clasps made so far before each approach.
    pub running_estimate: bool,
    /// From this many clasps on, the running estimate refits the rotation too.
    pub full_estimate_after: usize,
}

/// Sensor model.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    /// Counts per revolution (0: no quantisation).
    pub encoder_counts_per_rev: f64,
    /// Noise (counts, 1 sigma).
    pub encoder_noise_counts: f64,
    /// Gearbox stiffness (N m/rad; 0: rigid).
    pub joint_stiffness_nm_per_rad: f64,
    /// Kinematic errors on.
    pub kinematic_errors: bool,
}

/// How a run calibrates beyond the method (`[calibration]`).
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationSpec {
    /// Kinematic parameters identified beside the base (empty: base only).
    pub identify: crate::calib::ParamSet,
    /// The kinematic prior of the model-error term, if stated.
    pub prior: Option<crate::calib::KinematicPrior>,
    /// Held-out points where the coordination error is measured.
    pub held_out_points: usize,
    /// The compliance the user states for every joint (rad per N m), if any.
    pub known_compliance_rad_per_nm: Option<f64>,
}

/// Held-out points by default.
pub const DEFAULT_HELD_OUT_POINTS: usize = 40;

/// Which body a disturbance pushes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Pushed {
    /// B's gripper, at its clasp centre.
    #[default]
    Gripper,
    /// A's probe, at its centre.
    Probe,
}

/// The frame a disturbance's direction is given in.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum LoadFrame {
    /// The world.
    #[default]
    World,
    /// B's clasp frame at the moment the load starts (then fixed in the world).
    Gripper,
}

/// A load while clasped, to provoke slip.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Disturbance {
    /// The body pushed.
    pub on: Pushed,
    /// The frame of `force_n`, `torque_nm` (A's shift is always in the world).
    pub frame: LoadFrame,
    /// Force (N) at its centre.
    pub force_n: Vector3<f64>,
    /// Torque (N m).
    pub torque_nm: Vector3<f64>,
    /// `None`: steady until the readings; `Some(t)`: an impulse of `t` seconds.
    pub impulse_s: Option<f64>,
    /// `Some(t)`: once settled, the load grows from zero over `t` seconds and stays.
    pub ramp_s: Option<f64>,
    /// After a ramp, the full load is held this long (s) before the clasp settles again.
    pub hold_s: f64,
    /// A's probe moves this far while clasped (m).
    pub a_shift_m: Vector3<f64>,
}

impl Disturbance {
    /// Whether the force or torque is non-zero.
    pub fn loads(&self) -> bool {
        self.force_n.norm() > 0.0 || self.torque_nm.norm() > 0.0
    }
}
