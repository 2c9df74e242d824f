//! The scene file as written (TOML, `deny_unknown_fields`): plain serde structs, validated
//! into [`Scene`](super::Scene) in a separate step. Units are in the field names.

use serde::Deserialize;

/// A pose as people write it.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PoseFile {
    /// Translation (m).
    pub xyz_m: [f64; 3],
    /// Roll, pitch, yaw (deg), `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy_deg: [f64; 3],
}

/// One robot.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Arm URDF, relative to the scene file.
    pub arm: String,
    /// Tool URDF, relative to the scene file.
    pub tool: String,
    /// Ground truth: the pose of the arm's base link in the world.
    pub world_from_base: PoseFile,
    /// Joint configuration at the start (rad), chain order.
    pub home_rad: Vec<f64>,
    /// Encoder zero offsets (deg) of the true robot relative to the nominal model, per joint.
    #[serde(default)]
    pub zero_offsets_deg: Option<Vec<f64>>,
    /// Link-length errors (mm) of the true robot: each joint origin lengthened by this.
    #[serde(default)]
    pub link_length_errors_mm: Option<Vec<f64>>,
    /// `"urdf"` (default: the URDF's collision shapes, meshes as convex hulls) or `"none"`
    /// (no collision shapes on the arm's links; the tool keeps its own; said in every report).
    #[serde(default)]
    pub collision: Option<crate::geometry::Collision>,
    /// The chain's base link, the controller's base frame (default: the URDF root; a UR's is
    /// `base`).
    #[serde(default)]
    pub base_link: Option<String>,
    /// The arm's link the tool is mounted on (default: `tool0`, else the arm's one moving
    /// leaf).
    #[serde(default)]
    pub flange_link: Option<String>,
    /// The tool's root in the flange frame (default: identity).
    #[serde(default)]
    pub tool_mount: Option<PoseFile>,
    /// The TCP link (default: the tool's one fixed leaf; a dual tool has two and names one).
    #[serde(default)]
    pub tcp_link: Option<String>,
    /// The true TCP minus the nominal one, in the TCP frame (mm): a wrongly taught TCP. The
    /// simulated tool is the true one; the calibration sees the nominal one.
    #[serde(default)]
    pub tcp_error_mm: Option<[f64; 3]>,
}

/// Both robots.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotsFile {
    /// Robot A (holds the probe).
    pub a: RobotFile,
    /// Robot B (holds the clasp gripper).
    pub b: RobotFile,
}

/// How B finds A's probe.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachFile {
    /// Size of the error of B's nominal base guess (mm), in a seeded random direction.
    pub approach_error_mm: f64,
    /// Size of the rotation error of the nominal guess (deg), about a seeded random axis.
    pub approach_error_deg: f64,
    /// An explicit nominal `base_a_from_base_b` instead of a random perturbation.
    #[serde(default)]
    pub nominal_base_a_from_base_b: Option<PoseFile>,
    /// B's approach uses a running estimate from the clasps made so far instead of the
    /// nominal guess: after the first clasp the translation is refitted, and from
    /// `full_estimate_after` clasps on the whole transform (as a careful operator would).
    #[serde(default)]
    pub running_estimate: bool,
    /// Clasps after which the running estimate refits the rotation too (at least 3).
    #[serde(default = "default_full_estimate_after")]
    pub full_estimate_after: usize,
}

fn default_full_estimate_after() -> usize {
    4
}

/// The clasp targets.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaspsFile {
    /// Explicit probe-centre targets in base A (m).
    #[serde(default)]
    pub targets_m: Option<Vec<[f64; 3]>>,
    /// Number of generated targets.
    #[serde(default)]
    pub count: Option<usize>,
    /// Generator box, lower corner in base A (m).
    #[serde(default)]
    pub box_min_m: Option<[f64; 3]>,
    /// Generator box, upper corner in base A (m).
    #[serde(default)]
    pub box_max_m: Option<[f64; 3]>,
    /// Generated targets keep at least this distance from each other (m).
    #[serde(default)]
    pub min_spread_m: Option<f64>,
    /// Margin kept from every joint limit (deg).
    #[serde(default = "default_limit_margin")]
    pub limit_margin_deg: f64,
    /// Smallest singular value of each arm's Jacobian allowed at a target (m or m/rad).
    #[serde(default = "default_min_manip")]
    pub min_singular_value: f64,
    /// Random tilt of the probe axis per clasp (deg), for varied joint configurations.
    #[serde(default)]
    pub probe_tilt_deg: f64,
    /// How generated clasps are chosen: "random", "d-optimal", "a-optimal", "e-optimal", "o4".
    #[serde(default)]
    pub plan: Option<PlanChoice>,
    /// Candidates a designed plan draws in the box.
    #[serde(default)]
    pub plan_candidates: Option<usize>,

    /// A clasp's misalignment 1-sigma along B's clasp axes x, y, z (mm), for the design.
    #[serde(default)]
    pub clasp_sigma_mm: Option<[f64; 3]>,
    /// 1-sigma of a constant offset of the clasp centre along B's clasp axes (mm).
    #[serde(default)]
    pub clasp_offset_sigma_mm: Option<[f64; 3]>,
    /// Clearance a designed plan keeps between the robots on every move (mm).
    #[serde(default)]
    pub clearance_mm: Option<f64>,
}

/// How B floats (`controller.soft_float`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SoftFloatKind {
    /// B's joint gains scaled down.
    #[default]
    Joint,
    /// A Cartesian spring at the clasp centre.
    Cartesian,
}

/// How generated clasps are chosen (`clasps.plan`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlanChoice {
    /// Uniform in the box.
    Random,
    /// D-optimal.
    DOptimal,
    /// A-optimal.
    AOptimal,
    /// E-optimal.
    EOptimal,
    /// The noise amplification index.
    O4,
}

fn default_limit_margin() -> f64 {
    10.0
}
fn default_min_manip() -> f64 {
    0.02
}

/// Physics.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PhysicsFile {
    /// Time step (s).
    pub dt_s: f64,
    /// Solver iterations per step.
    pub solver_iterations: usize,
    /// Gauss-Seidel passes per solver iteration (Rapier's `num_internal_pgs_iterations`;
    /// default 8 here, Rapier's 1: at 1 the arms' joint servos do not converge and the stiff arm
    /// gives way several times more than its gains say; at 5 a 16 N clasp at finger friction
    /// 1.0 gives way early).
    #[serde(default)]
    pub pgs_iterations: Option<usize>,
    /// Rapier's unbiased relaxation passes per substep (`num_internal_stabilization_iterations`;
    /// default 0 here, Rapier's 1). With none, friction is solved in the biased pass, with the
    /// contacts' tangential anchor; with one or more, only in the relaxation passes.
    #[serde(default)]
    pub stabilization_iterations: Option<usize>,
    /// How a multibody contact's friction is projected onto its disc: `"coulomb"` (default:
    /// a sliding contact's two tangent rows stepped by one step size, so that its friction
    /// points against its slip; `vendor/rapier3d/PATCH.md`) or `"rapier"` (Rapier's own
    /// solver). A setting of the world (its integration parameters).
    #[serde(default)]
    pub friction_projection: Option<super::FrictionProjection>,
    /// When each arm's joint-space mass matrix (and its LU factors) is formed: `"step"`
    /// (default: once per step, at its start, and kept over the substeps, as the constraints'
    /// `M⁻¹ Jᵀ` are; each substep still recomputes gravity, Coriolis and spring accelerations at
    /// its own state) or `"substep"` (Rapier's: again before every substep but the last, about
    /// 1.4x the step's time on the default cell; `vendor/rapier3d/PATCH.md`, patch 6).
    #[serde(default)]
    pub mass_matrix_update: Option<super::MassMatrixUpdate>,
    /// Contact recycling distance (mm): a pair whose relative pose moved less than this since
    /// its last full narrow-phase update keeps its contact points, and the friction its
    /// tangential anchor; 0 regenerates every pair every step (default 0.1).
    #[serde(default)]
    pub contact_recycle_mm: Option<f64>,
    /// Contact softness natural frequency (Hz): higher is stiffer (less penetration).
    pub contact_natural_frequency_hz: f64,
    /// Friction coefficient of the finger pads against the probe.
    pub finger_friction: f64,
    /// Friction coefficient of the probe ball (combined with the finger's by their product).
    pub probe_friction: f64,
    /// Gravity in the world (m/s^2).
    pub gravity_m_s2: [f64; 3],
}

/// Controllers.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerFile {
    /// Arm joint position gain (N m/rad). Formerly `arm_stiffness`, still read.
    #[serde(alias = "arm_stiffness")]
    pub arm_stiffness_nm_per_rad: f64,
    /// Arm joint damping (N m s/rad). Formerly `arm_damping`, still read.
    #[serde(alias = "arm_damping")]
    pub arm_damping_nms_per_rad: f64,
    /// How B floats during the clasp: "joint" (its joint gains scaled by `soft_float_scale`,
    /// on `soft_float_joints`) or "cartesian" (a spring at the clasp centre with the
    /// `float_*` stiffnesses, mapped to joint torques through the Jacobian at every step).
    #[serde(default)]
    pub soft_float: SoftFloatKind,
    /// How B floats once the grooves have seated the probe (default: as `soft_float`): its
    /// reference moves to the seated pose and it holds there in this mode until the readings.
    #[serde(default)]
    pub seated_float: Option<SoftFloatKind>,
    /// Cartesian float: translational stiffness along the gripper's x, y, z (N/m).
    #[serde(default)]
    pub float_stiffness_n_per_m: Option<[f64; 3]>,
    /// Cartesian float: rotational stiffness about the gripper's x, y, z (N m/rad).
    #[serde(default)]
    pub float_stiffness_nm_per_rad: Option<[f64; 3]>,
    /// Scale of B's stiffness during the clasp (joint soft float).
    pub soft_float_scale: f64,
    /// Scale of B's damping during the clasp (keep the floating joints near critical damping).
    pub soft_float_damping_scale: f64,
    /// Which of B's joints float: "wrist" (the last three) or "all".
    pub soft_float_joints: super::SoftFloatJoints,
    /// Feed-forward gravity compensation: "never", "soft-float" (while floating) or "always".
    pub gravity_compensation: super::GravityCompensation,
    /// Finger spring stiffness (N/m). Formerly `finger_stiffness`, still read.
    #[serde(alias = "finger_stiffness")]
    pub finger_stiffness_n_per_m: f64,
    /// Finger damping (N s/m). Formerly `finger_damping`, still read.
    #[serde(alias = "finger_damping")]
    pub finger_damping_ns_per_m: f64,
    /// Grip force (N): applied to each finger along its closing axis while the gripper is closed.
    pub grip_force_n: f64,
    /// Stiffness (N/m) holding the closed fingers at their mean position: a parallel gripper's
    /// synchronisation (default: 5 x `finger_stiffness_n_per_m`). Formerly
    /// `finger_sync_stiffness`, still read.
    #[serde(default)]
    #[serde(alias = "finger_sync_stiffness")]
    pub finger_sync_stiffness_n_per_m: Option<f64>,
    /// Damping (N s/m) of that synchronisation (default: 2.5 x `finger_damping_ns_per_m`).
    /// Formerly `finger_sync_damping`, still read.
    #[serde(default)]
    #[serde(alias = "finger_sync_damping")]
    pub finger_sync_damping_ns_per_m: Option<f64>,
    /// Finger position while the gripper is open (m, 0 = fully open): a pre-closed gripper
    /// closes faster but leaves a smaller opening for the probe.
    #[serde(default)]
    pub finger_open_m: f64,
    /// Finger closing speed until contact (m/s).
    #[serde(default = "default_finger_speed")]
    pub finger_speed_m_s: f64,
    /// Finger position at which the grooves touch a centred probe (m). Optional: the testbed
    /// computes it from the gripper's and the probe's collision geometry (0.025 for
    /// `robots/gripper.urdf` with `robots/probe.urdf`) and refuses a stated value more than
    /// 0.25 mm from that. A settled clasp whose fingers stand more than 0.25 mm more open is
    /// not seated.
    #[serde(default)]
    pub seated_stroke_m: Option<f64>,
}

fn default_finger_speed() -> f64 {
    0.05
}

/// Motion script.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionFile {
    /// Fraction of each joint's URDF velocity limit used by joint moves.
    pub speed_scale: f64,
    /// Stand-off distance of B's gripper before the straight approach (m).
    pub standoff_m: f64,
    /// Duration of the straight Cartesian approach (s).
    pub approach_s: f64,
    /// IK waypoints along the approach.
    pub approach_waypoints: usize,
    /// Settling: both TCPs (through the nominal models) and the fingers must move less than
    /// this (m; formerly `settle_threshold`, still read) ...
    #[serde(alias = "settle_threshold")]
    pub settle_threshold_m: f64,
    /// ... over a window this long (s).
    pub settle_window_s: f64,
    /// Give up settling after this long (s).
    pub settle_timeout_s: f64,
    /// A failed clasp is "skip"ped (and reported) or "fail"s the run.
    pub on_failure: super::OnFailure,
    /// A clasp that fails (no contact, no settling, a collision) is tried again this many
    /// times from its stand-off before it counts as failed.
    #[serde(default)]
    pub retries: usize,
    /// B moves from one clasp's far stand-off straight to the next one's while A moves to its
    /// next target (both collision-checked), instead of going home and waiting for A.
    #[serde(default)]
    pub concurrent_moves: bool,
    /// A settled clasp whose fingers stand short of `controller.seated_stroke_m` (the ball
    /// stopped up a groove's wall, or slipped under a load) fails "not seated" instead of being
    /// read. Off only to study what unseated clasps do to the calibration.
    #[serde(default = "default_reject_unseated")]
    pub reject_unseated: bool,
    /// B waits at its stand-off this long (s; default 0) after its move there, before the
    /// approach, for the arm's tracking error from the move to die down. A wait, not motion:
    /// the 100-seed default campaign is no worse without it (docs/benchmarks.md).
    #[serde(default = "default_standoff_dwell")]
    pub standoff_dwell_s: f64,
    /// After a clasp is read, the fingers open this long (s; default 0.05) before B backs off,
    /// so that the back-off does not drag the probe (the fingers clear it after about 1 mm of
    /// their `controller.finger_open_m`, 0.011 s at 0.09 m/s). A wait, not motion.
    #[serde(default = "default_release_open")]
    pub release_open_s: f64,
}

fn default_reject_unseated() -> bool {
    true
}

fn default_standoff_dwell() -> f64 {
    0.0
}

fn default_release_open() -> f64 {
    0.05
}

/// Sensor model.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorsFile {
    /// Encoder counts per revolution (quantisation); 0 for none.
    pub encoder_counts_per_rev: f64,
    /// Encoder noise, 1-sigma in counts.
    pub encoder_noise_counts: f64,
    /// Gearbox stiffness between the motor-side encoder and the link (N m/rad); 0 for rigid.
    /// Formerly `joint_stiffness`, still read.
    #[serde(alias = "joint_stiffness")]
    pub joint_stiffness_nm_per_rad: f64,
    /// Switch the kinematic errors (zero offsets, link lengths) on or off.
    pub kinematic_errors: bool,
}

/// A load while clasped, to provoke slip: a force and/or torque on B's gripper (a cable's
/// pull, a payload the gravity compensation does not know) or on A's probe, steady or as an
/// impulse, and/or A moving its probe a little while it is clasped.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceFile {
    /// Force (N), applied at the clasp centre (gripper) or the probe centre (probe).
    #[serde(default)]
    pub force_n: f64,
    /// Instead: the force as this fraction of the clasp's capacity along the load's direction
    /// (`handclasp::gripper`; needs `direction_gripper` along one clasp axis).
    #[serde(default)]
    pub capacity_fraction: Option<f64>,
    /// Direction in the world of the force, the torque and A's shift (normalised here).
    #[serde(default)]
    pub direction_world: Option<[f64; 3]>,
    /// Instead: the direction in B's clasp frame (x, y closing, z along the tool) at the moment
    /// the load starts, fixed in the world from then on (not with `a_shift_mm`).
    #[serde(default)]
    pub direction_gripper: Option<[f64; 3]>,
    /// What is pushed: "gripper" (B's clasp centre, the default) or "probe" (A's probe).
    #[serde(default)]
    pub on: Option<super::Pushed>,
    /// Torque (N m) about `direction_world`, on the same body.
    #[serde(default)]
    pub torque_nm: Option<f64>,
    /// 0 (default): the load acts from the moment B floats until the readings are taken;
    /// > 0: a knock lasting this long (s) once the clasp has settled, then it settles again.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Above 0: instead, once the clasp has settled the load grows from zero to its full size
    /// over this long (s) and stays (a pull-out ramp), then the clasp settles again.
    #[serde(default)]
    pub ramp_s: Option<f64>,
    /// After a ramp: the full load is held this long (s) before the clasp settles again.
    #[serde(default)]
    pub hold_s: Option<f64>,
    /// A moves its probe this far (mm) along `direction_world` once the clasp has settled
    /// (a joint move of at least 0.3 s), then it settles again.
    #[serde(default)]
    pub a_shift_mm: Option<f64>,
}

/// Pass/fail.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToleranceFile {
    /// Largest translation error (mm).
    pub translation_mm: f64,
    /// Largest rotation error (deg).
    pub rotation_deg: f64,
}

/// How the readings are calibrated beyond the method.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// Kinematic parameters to identify beside the base: `joint-offsets`, `link-lengths`.
    #[serde(default)]
    pub identify: Option<Vec<String>>,
    /// Kinematic prior: 1-sigma of every joint's zero offset (deg).
    #[serde(default)]
    pub joint_offset_sigma_deg: Option<f64>,
    /// Kinematic prior: 1-sigma of every joint origin's length (mm).
    #[serde(default)]
    pub link_length_sigma_mm: Option<f64>,
    /// Kinematic prior: 1-sigma of every joint's compliance (urad per N m), about zero.
    #[serde(default)]
    pub joint_compliance_sigma_urad_per_nm: Option<f64>,
    /// A known (datasheet) gearbox stiffness of every joint (N m/rad): its wind-up under the
    /// holding torques is taken out of the readings. Not the simulated truth
    /// (`sensors.joint_stiffness_nm_per_rad`): what the user believes.
    #[serde(default)]
    pub joint_stiffness_nm_per_rad: Option<f64>,
    /// Points of the shared workspace (the clasp box) where the coordination error is measured.
    #[serde(default)]
    pub held_out_points: Option<usize>,
}

/// The whole scene file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Scene name (the default output folder is `out/<name>`).
    pub name: String,
    /// Seed of every random choice.
    pub seed: u64,
    /// Folders where `package://` mesh URIs are looked for (relative to the scene file),
    /// before `AMENT_PREFIX_PATH` and `ROS_PACKAGE_PATH`.
    #[serde(default)]
    pub package_paths: Vec<String>,
    /// Calibration method for the verdict (all four are reported).
    #[serde(default)]
    pub method: Option<String>,
    /// Robots.
    pub robots: RobotsFile,
    /// Other robots standing in the cell, held still at `home_rad` (their collision shapes at
    /// that pose, fixed): `[bystanders.<name>]`, as a robot table.
    #[serde(default)]
    pub bystanders: std::collections::BTreeMap<String, RobotFile>,
    /// Approach error.
    pub approach: ApproachFile,
    /// Targets.
    pub clasps: ClaspsFile,
    /// Physics.
    pub physics: PhysicsFile,
    /// Controllers.
    pub controller: ControllerFile,
    /// Motion.
    pub motion: MotionFile,
    /// Sensors.
    pub sensors: SensorsFile,
    /// Optional disturbance during the clasp.
    #[serde(default)]
    pub disturbance: Option<DisturbanceFile>,
    /// Tolerance.
    pub tolerance: ToleranceFile,
    /// Identification and the kinematic prior (base only, no prior, when absent).
    #[serde(default)]
    pub calibration: Option<CalibrationFile>,
    /// Stress campaign defaults (read by `handclasp stress`).
    #[serde(default)]
    pub stress: Option<StressTable>,
}

/// The `[stress]` table of a scene: its default campaign (read by `handclasp stress`).
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StressTable {
    /// Trials per grid point.
    pub trials: Option<usize>,
    /// Sweeps, `KEY=START:STOP:COUNT`.
    #[serde(default)]
    pub sweeps: Vec<String>,
    /// Fixed overrides, `KEY=VALUE`.
    #[serde(default)]
    pub set: Vec<String>,
}
