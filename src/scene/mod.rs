//! Scene files: parsed with `deny_unknown_fields`, then validated into domain types.
//! Every error names the file, the line and the field.

pub mod cell;
mod file;

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use file::{PoseFile, RobotFile};
pub use file::{SceneFile, StressTable};

use crate::calib::{Method, forms};
pub use crate::plan::{
    ClaspChoice, ClaspTargets, DEFAULT_CLASP_OFFSET_SIGMA_MM, DEFAULT_CLASP_SIGMA_MM, DEFAULT_CLEARANCE_MM,
    DEFAULT_PLAN_CANDIDATES, DesignSpec, TargetLimits,
};

/// A bad scene file.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{path}:{line}: {field}: {message}")]
pub struct SceneError {
    /// The scene file.
    pub path: PathBuf,
    /// 1-based line (of the field, or of its table when the field is missing).
    pub line: usize,
    /// Dotted field name.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

/// Why no plan, with a setting's field located in the scene file.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PlanFailure {
    /// The scene asks for what cannot be planned.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Anything else.
    #[error(transparent)]
    Plan(#[from] crate::plan::PlanError),
}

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

/// Controller settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// Arm stiffness (N m/rad).
    pub arm_stiffness: f64,
    /// Arm damping (N m s/rad).
    pub arm_damping: f64,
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
    pub finger_stiffness: f64,
    /// Finger damping (N s/m).
    pub finger_damping: f64,
    /// Grip force (N).
    pub grip_force_n: f64,
    /// Synchronisation stiffness of the closed fingers (N/m).
    pub finger_sync_stiffness: f64,
    /// Synchronisation damping of the closed fingers (N s/m).
    pub finger_sync_damping: f64,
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
    pub settle_threshold: f64,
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
    pub joint_stiffness: f64,
    /// Kinematic errors on.
    pub kinematic_errors: bool,
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The file.
    pub path: PathBuf,
    /// Its text (for line numbers of later errors).
    pub text: String,
    /// The overrides applied to it (`--set`, a trial's sweep values; not the seed), so that a
    /// later error at one of their keys says the value was the override's.
    pub overrides: Vec<(String, String)>,
    /// Name.
    pub name: String,
    /// Seed.
    pub seed: u64,
    /// Where `package://` mesh URIs are found.
    pub packages: crate::geometry::PackagePaths,
    /// Verdict method.
    pub method: Method,
    /// Robot A (probe).
    pub a: RobotSpec,
    /// Robot B (gripper).
    pub b: RobotSpec,
    /// Other robots of the cell, standing still at their home (`[bystanders.<name>]`).
    pub bystanders: Vec<(String, RobotSpec)>,
    /// For a cell's pair scene: how its keys are named in the cell file (prefix to prefix),
    /// which `text` then holds; empty for a scene file.
    pub field_map: Vec<(String, String)>,
    /// The nominal `base_a_from_base_b` that B uses to find A's probe.
    pub nominal_base_a_from_base_b: Isometry3<f64>,
    /// How B aims at the probe (nominal guess or running estimate).
    pub aiming: Aiming,
    /// Targets.
    pub clasps: ClaspTargets,
    /// Target limits.
    pub limits: TargetLimits,
    /// How generated clasps are chosen, and a designed plan's settings.
    pub design: DesignSpec,
    /// Physics.
    pub physics: Physics,
    /// Controller.
    pub controller: Controller,
    /// Motion.
    pub motion: Motion,
    /// Sensors.
    pub sensors: Sensors,
    /// The load while clasped (none by default).
    pub disturbance: Disturbance,
    /// Tolerance: translation (mm).
    pub tolerance_mm: f64,
    /// Tolerance: rotation (deg).
    pub tolerance_deg: f64,
    /// The `[stress]` table, if any.
    pub stress: Option<StressTable>,
    /// Identification, the kinematic prior and the held-out points.
    pub calibration: CalibrationSpec,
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

impl Scene {
    /// The ground truth `base_a_from_base_b`.
    pub fn truth_base_a_from_base_b(&self) -> Isometry3<f64> {
        self.a.world_from_base.inverse() * self.b.world_from_base
    }

    /// The files the scene names, by their dotted fields (a campaign's identity hashes them).
    pub fn files(&self) -> Vec<(String, PathBuf)> {
        vec![
            ("robots.a.arm".into(), self.a.arm.clone()),
            ("robots.a.tool".into(), self.a.tool.clone()),
            ("robots.b.arm".into(), self.b.arm.clone()),
            ("robots.b.tool".into(), self.b.tool.clone()),
        ]
    }

    /// The plan stage's settings.
    pub fn plan_settings(&self) -> crate::plan::PlanSettings {
        let robot = |r: &RobotSpec| crate::plan::PlanRobot {
            home: r.home.clone(),
            collision: r.collision,
            world_rotation: r.world_from_base.rotation,
        };
        let s = &self.sensors;
        let count_rad =
            if s.encoder_counts_per_rev > 0.0 { std::f64::consts::TAU / s.encoder_counts_per_rev } else { 0.0 };
        crate::plan::PlanSettings {
            seed: self.seed,
            a: robot(&self.a),
            b: robot(&self.b),
            packages: self.packages.clone(),
            nominal_base_a_from_base_b: self.nominal_base_a_from_base_b,
            clasps: self.clasps.clone(),
            design: self.design.clone(),
            limits: self.limits.clone(),
            motion: self.plan_motion(),
            finger_open_m: self.controller.finger_open_m,
            gravity: self.physics.gravity,
            a_shift_m: self.disturbance.a_shift_m,
            encoder_sigma_rad: count_rad * (s.encoder_noise_counts * s.encoder_noise_counts + 1.0 / 12.0).sqrt(),
            identify: self.calibration.identify,
            prior: self.calibration.prior,
            tolerance: (self.tolerance_deg.to_radians(), self.tolerance_mm * 1e-3),
        }
    }

    /// The parts of `[motion]` the plan sets.
    pub fn plan_motion(&self) -> crate::plan::PlanMotion {
        let m = &self.motion;
        crate::plan::PlanMotion {
            speed_scale: m.speed_scale,
            standoff_m: m.standoff_m,
            approach_waypoints: m.approach_waypoints,
            concurrent_moves: m.concurrent_moves,
        }
    }

    /// A plan error with a setting's field located in this scene's file.
    pub fn plan_error(&self, e: crate::plan::PlanError) -> PlanFailure {
        match e {
            crate::plan::PlanError::Setting(s) => PlanFailure::Scene(self.error(&s.field, s.message)),
            other => PlanFailure::Plan(other),
        }
    }

    /// An error at a dotted field of this scene (saying so where an override set its value).
    pub fn error(&self, field: &str, message: impl Into<String>) -> SceneError {
        let message = with_override_note(&self.overrides, field, message.into());
        // a cell's pair scene: the key as the cell file names it
        let field = match self.field_map.iter().find(|(from, _)| field.starts_with(from.as_str())) {
            Some((from, to)) => format!("{to}{}", &field[from.len()..]),
            None => field.to_string(),
        };
        SceneError { path: self.path.clone(), line: cell::locate_cell(&self.text, &field), field, message }
    }
}

/// `message`, saying which override set `field`'s value where one did (the last one wins):
/// an error then points at the file's line, whose value is not the one in effect.
pub(crate) fn with_override_note(overrides: &[(String, String)], field: &str, message: String) -> String {
    let base = |f: &str| f.split('[').next().unwrap_or(f).to_string();
    match overrides.iter().rev().find(|(k, _)| base(k) == base(field)) {
        Some((k, v)) => format!("{message} (the value set by the override `{k}={v}`, not the file's)"),
        None => message,
    }
}

/// The 1-based line of a dotted field (`physics.dt_s`, `robots.a.arm`, `clasps.targets_m[2]`):
/// the line of `key =` inside its `[table]`, else the table header, else 1.
pub fn locate(text: &str, field: &str) -> usize {
    let (path, index) = match field.split_once('[') {
        Some((p, rest)) => (p, rest.trim_end_matches(']').parse::<usize>().ok()),
        None => (field, None),
    };
    let (table, key) = path.rsplit_once('.').unwrap_or(("", path));
    let mut in_table = table.is_empty();
    let mut table_line = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            let name = t.trim_matches(|c| c == '[' || c == ']').trim();
            in_table = name == table;
            if in_table {
                table_line = Some(i + 1);
            }
            continue;
        }
        if in_table && (t.starts_with(&format!("{key} =")) || t.starts_with(&format!("{key}="))) {
            if let Some(k) = index {
                // the k-th `[` ... `]` element after the key, counting lines
                let mut count = 0;
                for (j, l) in text.lines().enumerate().skip(i) {
                    let body = if j == i { l.split_once('=').map_or("", |x| x.1) } else { l };
                    let opens = body.matches('[').count();
                    let inner = if j == i { opens.saturating_sub(1) } else { opens };
                    if count + inner > k {
                        return j + 1;
                    }
                    count += inner;
                    if body.contains("]]") || (j > i && body.trim() == "]") {
                        break;
                    }
                }
            }
            return i + 1;
        }
    }
    table_line.unwrap_or(1)
}

/// Where an array still open at `line` began: TOML notices a missing `]` only at a later
/// line, so a parse error there belongs to the array's key. Brackets inside strings and
/// comments, and table headers, are not counted.
fn unclosed_array_start(text: &str, line: usize) -> Option<usize> {
    let mut depth = 0usize;
    let mut start = None;
    for (i, l) in text.lines().enumerate().take(line) {
        let t = l.trim_start();
        if depth == 0 && t.starts_with('[') {
            continue; // a table header
        }
        let mut in_string = None;
        for c in l.chars() {
            match (in_string, c) {
                (None, '#') => break,
                (None, '"' | '\'') => in_string = Some(c),
                (Some(q), c) if c == q => in_string = None,
                (None, '[') => {
                    if depth == 0 {
                        start = Some(i + 1);
                    }
                    depth += 1;
                }
                (None, ']') => depth = depth.saturating_sub(1),
                _ => {}
            }
        }
    }
    if depth > 0 && start.is_some_and(|s| s < line) { start } else { None }
}

/// The dotted name of the key written on `line` (`physics.dt_s`), or its table.
fn field_at(text: &str, line: usize) -> String {
    let mut table = String::new();
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            table = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
        }
        if i + 1 == line {
            let key = t.split_once('=').map(|(k, _)| k.trim().to_string());
            return match (key, table.is_empty()) {
                (Some(k), true) => k,
                (Some(k), false) => format!("{table}.{k}"),
                (None, false) => table,
                (None, true) => "(scene)".into(),
            };
        }
    }
    "(scene)".into()
}

fn pose(p: &PoseFile) -> Isometry3<f64> {
    forms::from_xyz_rpy(p.xyz_m, p.rpy_deg.map(f64::to_radians))
}

struct Checker<'a> {
    path: &'a Path,
    text: &'a str,
}

impl Checker<'_> {
    fn err(&self, field: &str, message: impl Into<String>) -> SceneError {
        SceneError {
            path: self.path.into(),
            line: locate(self.text, field),
            field: field.into(),
            message: message.into(),
        }
    }
    fn positive(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be a positive number, got {v}")))
        }
    }
    fn non_negative(&self, field: &str, v: f64) -> Result<f64, SceneError> {
        if v.is_finite() && v >= 0.0 { Ok(v) } else { Err(self.err(field, format!("must be >= 0, got {v}"))) }
    }
    fn finite(&self, field: &str, v: &[f64]) -> Result<(), SceneError> {
        match v.iter().find(|x| !x.is_finite()) {
            Some(x) => Err(self.err(field, format!("{x} is not a finite number"))),
            None => Ok(()),
        }
    }
    fn file(&self, field: &str, rel: &str) -> Result<PathBuf, SceneError> {
        let base = self.path.parent().unwrap_or(Path::new("."));
        let p = base.join(rel);
        if p.is_file() {
            Ok(p)
        } else if p.is_dir() {
            Err(self.err(field, format!("`{}` is a folder, not a file", p.display())))
        } else {
            Err(self.err(field, format!("file `{}` not found", p.display())))
        }
    }
    fn robot(&self, who: &str, r: &RobotFile) -> Result<RobotSpec, SceneError> {
        let f = |k: &str| format!("{who}.{k}");
        self.finite(&f("world_from_base"), &[r.world_from_base.xyz_m, r.world_from_base.rpy_deg].concat())?;
        self.finite(&f("home_rad"), &r.home_rad)?;
        let (arm, tool) = (self.file(&f("arm"), &r.arm)?, self.file(&f("tool"), &r.tool)?);
        // the chain the testbed builds: its joint count and limits judge the joint lists
        let chain = crate::kinematics::ChainSpec {
            base: r.base_link.clone(),
            tip: r.tcp_link.clone(),
            flange: r.flange_link.clone(),
            tool_mount: r.tool_mount.as_ref().map(pose),
        };
        if let Some(m) = &r.tool_mount {
            self.finite(&f("tool_mount"), &[m.xyz_m, m.rpy_deg].concat())?;
        }
        let model = crate::kinematics::RobotModel::load(&arm, Some(&tool), &chain).map_err(|e| {
            let key = match &e {
                crate::kinematics::KinematicsError::UnknownLink { link, .. }
                    if r.flange_link.as_deref() == Some(link.as_str()) =>
                {
                    "flange_link"
                }
                crate::kinematics::KinematicsError::UnknownLink { link, .. }
                    if r.base_link.as_deref() == Some(link.as_str()) =>
                {
                    "base_link"
                }
                crate::kinematics::KinematicsError::UnknownLink { link, .. }
                    if r.tcp_link.as_deref() == Some(link.as_str()) =>
                {
                    "tcp_link"
                }
                _ => "arm",
            };
            self.err(&f(key), e.to_string())
        })?;
        let joints = model.chain.joints();
        if r.home_rad.len() != joints.len() {
            return Err(self.err(
                &f("home_rad"),
                format!(
                    "{} values, but the chain of `{}` has {} joints ({})",
                    r.home_rad.len(),
                    arm.display(),
                    joints.len(),
                    joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        for (i, (q, j)) in r.home_rad.iter().zip(joints).enumerate() {
            if !(j.lower..=j.upper).contains(q) {
                return Err(self.err(
                    &format!("{}[{i}]", f("home_rad")),
                    format!(
                        "{q} rad is outside joint `{}`'s limits [{}, {}] (`{}`)",
                        j.name,
                        j.lower,
                        j.upper,
                        arm.display()
                    ),
                ));
            }
        }
        let n = r.home_rad.len();
        let zero = r.zero_offsets_deg.clone().unwrap_or_else(|| vec![0.0; n]);
        let links = r.link_length_errors_mm.clone().unwrap_or_else(|| vec![0.0; n]);
        for (k, v) in [("zero_offsets_deg", &zero), ("link_length_errors_mm", &links)] {
            self.finite(&f(k), v)?;
            if v.len() != n {
                return Err(self.err(&f(k), format!("{} values, but home_rad has {n} joints", v.len())));
            }
        }
        Ok(RobotSpec {
            arm,
            tool,
            world_from_base: pose(&r.world_from_base),
            home: r.home_rad.clone(),
            zero_offsets_rad: zero.iter().map(|d| d.to_radians()).collect(),
            link_length_errors_m: links.iter().map(|mm| mm * 1e-3).collect(),
            collision: r.collision.unwrap_or_default(),
            chain,
            tcp_error_m: {
                let e = r.tcp_error_mm.unwrap_or([0.0; 3]);
                self.finite(&f("tcp_error_mm"), &e)?;
                Vector3::from(e) * 1e-3
            },
        })
    }
}

/// One `KEY=VALUE` override (`--set`, a `[stress]` table's `set`): the dotted key and the
/// TOML value, both trimmed.
pub fn parse_override(kv: &str) -> Result<(String, String), String> {
    match kv.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(format!("`{kv}`: expected KEY=VALUE")),
    }
}

/// Parses and validates scene text; `path` locates relative files and labels messages.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene, SceneError> {
    let file: SceneFile = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let line = unclosed_array_start(text, line).unwrap_or(line);
        SceneError { path: path.into(), line, field: field_at(text, line), message: e.message().trim().to_string() }
    })?;
    validate(file, text, path)
}

/// Reads a scene file; `overrides` (dotted key, TOML value text) replace values first.
pub fn load_scene(path: &Path, overrides: &[(String, String)]) -> Result<Scene, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        path: path.into(),
        line: 1,
        field: "(file)".into(),
        message: format!("cannot read: {e}"),
    })?;
    if cell::is_cell(&text) {
        return Err(SceneError {
            path: path.into(),
            line: cell::locate_cell(&text, "clasps.pairs"),
            field: "clasps.pairs".into(),
            message: "this file is a cell of robots with a clasp graph: `handclasp run FILE` runs its pairs in the \
                      testbed, `plan FILE` designs them, `stress FILE` runs campaigns of them and `handclasp \
                      calibrate --cell FILE --readings CSV` calibrates it; this command takes two-robot scenes \
                      (robots `a` and `b`) only, as yet"
                .into(),
        });
    }
    let Merged { seed, rest, text: merged } = merge_overrides(path, &text, overrides, locate)?;
    // The merged text is re-serialised (keys sorted, comments gone): every error is placed
    // by its dotted field in the text the user wrote, and so are the scene's later errors.
    let relocated = |mut e: SceneError| {
        if !rest.is_empty() && e.field != "(scene)" {
            e.line = locate(&text, &e.field);
            // the value in effect is the override's, not the one written on that line
            e.message = with_override_note(&rest, &e.field, e.message);
        }
        e
    };
    let mut file: SceneFile = toml::from_str(&merged).map_err(|e| {
        let line = e.span().map_or(1, |s| merged[..s.start.min(merged.len())].matches('\n').count() + 1);
        let line = unclosed_array_start(&merged, line).unwrap_or(line);
        relocated(SceneError {
            path: path.into(),
            line,
            field: field_at(&merged, line),
            message: e.message().trim().to_string(),
        })
    })?;
    if let Some(s) = seed {
        file.seed = s;
    }
    match validate(file, &merged, path) {
        Ok(mut scene) => {
            scene.text = text;
            scene.overrides = rest;
            Ok(scene)
        }
        Err(e) => Err(relocated(e)),
    }
}

/// A file's text with `overrides` (dotted key, TOML value text) applied: the seed among them
/// (any u64, a stress trial's hash among them, more than a TOML integer holds: it is set on
/// the parsed file, not through the text), the others, and the text they give (re-serialised,
/// keys sorted, comments gone; the file's own text when there are none). Errors are placed on
/// the lines of the text as written by `locate`.
pub(crate) fn merge_overrides(
    path: &Path,
    text: &str,
    overrides: &[(String, String)],
    locate: fn(&str, &str) -> usize,
) -> Result<Merged, SceneError> {
    let mut seed = None;
    let mut rest = Vec::with_capacity(overrides.len());
    for (key, value) in overrides {
        if key == "seed" {
            seed = Some(value.trim().parse::<u64>().map_err(|e| SceneError {
                path: path.into(),
                line: locate(text, "seed"),
                field: "seed".into(),
                message: format!("`{value}` is not a seed (an integer from 0 to 2^64 - 1): {e}"),
            })?);
        } else {
            rest.push((key.clone(), value.clone()));
        }
    }
    if rest.is_empty() {
        return Ok(Merged { seed, rest, text: text.to_string() });
    }
    let mut doc: toml::Table = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let line = unclosed_array_start(text, line).unwrap_or(line);
        SceneError { path: path.into(), line, field: field_at(text, line), message: e.message().trim().to_string() }
    })?;
    for (key, value) in &rest {
        set_dotted(&mut doc, key, value).map_err(|message| SceneError {
            path: path.into(),
            line: locate(text, key),
            field: key.clone(),
            message: format!("{message} (in the override `{key}={value}`)"),
        })?;
    }
    let merged = toml::to_string(&doc).map_err(|e| SceneError {
        path: path.into(),
        line: 1,
        field: "(overrides)".into(),
        message: e.to_string(),
    })?;
    Ok(Merged { seed, rest, text: merged })
}

/// A file's text with its overrides applied ([`merge_overrides`]).
pub(crate) struct Merged {
    /// The seed given, if any.
    pub seed: Option<u64>,
    /// The other overrides, in order.
    pub rest: Vec<(String, String)>,
    /// The text they give.
    pub text: String,
}

/// Replaces the value at a dotted key (which must exist) by a TOML value given as text.
pub fn set_dotted(doc: &mut toml::Table, key: &str, value: &str) -> Result<(), String> {
    let parsed: toml::Value = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .map_err(|e| {
            let bare = !value.is_empty()
                && value.chars().next().is_some_and(|c| c.is_alphabetic())
                && !matches!(value, "true" | "false" | "inf" | "nan");
            let hint =
                if bare { format!(" (a string is quoted in TOML: --set '{key}=\"{value}\"')") } else { String::new() };
            format!("`{value}` is not a TOML value: {}{hint}", e.message().trim().replace('\n', "; "))
        })?
        .remove("v")
        .ok_or("no value")?;
    let mut parts: Vec<&str> = key.split('.').collect();
    let last = parts.pop().ok_or("empty key")?;
    let mut table = doc;
    for p in parts {
        table =
            table.get_mut(p).and_then(|v| v.as_table_mut()).ok_or_else(|| format!("no table `{p}` in the scene"))?;
    }
    let slot =
        table.get_mut(last).ok_or_else(|| format!("no key `{last}` in the scene (only existing keys can be swept)"))?;
    if std::mem::discriminant(slot) != std::mem::discriminant(&parsed)
        && !(slot.is_float() && parsed.is_integer() || slot.is_integer() && parsed.is_float())
    {
        return Err(format!("`{value}` has another type than the scene's {}", slot.type_str()));
    }
    *slot = match (&*slot, parsed) {
        (toml::Value::Float(_), toml::Value::Integer(i)) => toml::Value::Float(i as f64),
        // a swept value arrives as a float: a whole one sets an integer key
        (toml::Value::Integer(_), toml::Value::Float(x)) => {
            if x.fract() == 0.0 && x.abs() < 9.0e15 {
                toml::Value::Integer(x as i64)
            } else {
                return Err(format!("`{value}` is not a whole number, and `{key}` is an integer"));
            }
        }
        (_, v) => v,
    };
    Ok(())
}

/// The most clasps a scene may ask for: a real cell makes tens; a testbed clasp costs about
/// 2 s of simulated and 0.1 s of wall time, so 1000 is minutes of work.
pub const MAX_CLASPS: usize = 1000;
const CLASPS_WHY: &str = "a real cell makes tens; each testbed clasp is about 2 s simulated, 0.1 s of wall time";
/// The most candidates a designed plan may draw from (each is an IK solve and collision checks).
pub const MAX_PLAN_CANDIDATES: usize = 1_000_000;
/// The finest physics step (s): finer only multiplies the work, the contacts converge at 1e-3 s.
pub const MIN_DT_S: f64 = 1e-4;
/// The largest nominal guess error a scene may draw (mm, deg): B aims its first clasp through it.
pub const MAX_APPROACH_ERROR_MM: f64 = 50.0;
/// See [`MAX_APPROACH_ERROR_MM`].
pub const MAX_APPROACH_ERROR_DEG: f64 = 5.0;

fn validate(f: SceneFile, text: &str, path: &Path) -> Result<Scene, SceneError> {
    let c = Checker { path, text };
    let method = match &f.method {
        Some(m) => m.parse::<Method>().map_err(|e| c.err("method", e))?,
        None => Method::Refined,
    };
    let a = c.robot("robots.a", &f.robots.a)?;
    let b = c.robot("robots.b", &f.robots.b)?;
    let bystanders = f
        .bystanders
        .iter()
        .map(|(name, r)| Ok((name.clone(), c.robot(&format!("bystanders.{name}"), r)?)))
        .collect::<Result<Vec<_>, SceneError>>()?;
    let truth = a.world_from_base.inverse() * b.world_from_base;
    let nominal = match &f.approach.nominal_base_a_from_base_b {
        Some(p) => pose(p),
        None => {
            let mm = c.non_negative("approach.approach_error_mm", f.approach.approach_error_mm)?;
            let deg = c.non_negative("approach.approach_error_deg", f.approach.approach_error_deg)?;
            // B aims its first clasp through this guess, and the gripper captures the probe
            // within millimetres: a guess off by more cannot make a first clasp
            if mm > MAX_APPROACH_ERROR_MM {
                return Err(c.err(
                    "approach.approach_error_mm",
                    format!(
                        "{mm} mm: at most {MAX_APPROACH_ERROR_MM} mm (B aims its first clasp through the nominal guess, \
                         and the gripper captures the probe within millimetres of its aim)"
                    ),
                ));
            }
            if deg > MAX_APPROACH_ERROR_DEG {
                return Err(c.err(
                    "approach.approach_error_deg",
                    format!(
                        "{deg} deg: at most {MAX_APPROACH_ERROR_DEG} deg (B aims its first clasp through the guess)"
                    ),
                ));
            }
            // Seeded directions: the same scene and seed give the same nominal guess.
            let mut rng = ChaCha8Rng::seed_from_u64(f.seed ^ 0x0A99_0AC4);
            let mut dir = || loop {
                let v =
                    Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
                if v.norm() > 0.1 && v.norm() <= 1.0 {
                    break Unit::new_normalize(v);
                }
            };
            let dt = dir().into_inner() * mm * 1e-3;
            let dr = UnitQuaternion::from_axis_angle(&dir(), deg.to_radians());
            let mut x = truth;
            x.translation.vector += dt;
            x.rotation = dr * x.rotation;
            x
        }
    };
    let cl = &f.clasps;
    let clasps = match (&cl.targets_m, cl.count) {
        (Some(t), None) => {
            if t.len() < 4 {
                return Err(c.err("clasps.targets_m", format!("{} targets: at least 4 are needed", t.len())));
            }
            if t.len() > MAX_CLASPS {
                return Err(
                    c.err("clasps.targets_m", format!("{} targets: at most {MAX_CLASPS} ({CLASPS_WHY})", t.len()))
                );
            }
            let mut out = Vec::new();
            for (i, p) in t.iter().enumerate() {
                let field = format!("clasps.targets_m[{i}]");
                c.finite(&field, p)?;
                out.push((Point3::new(p[0], p[1], p[2]), locate(text, &field)));
            }
            ClaspTargets::Explicit(out)
        }
        (None, Some(count)) => {
            let need =
                |k: &str, v: Option<[f64; 3]>| v.ok_or_else(|| c.err(&format!("clasps.{k}"), "required with `count`"));
            let (lo, hi) = (need("box_min_m", cl.box_min_m)?, need("box_max_m", cl.box_max_m)?);
            c.finite("clasps.box_min_m", &lo)?;
            c.finite("clasps.box_max_m", &hi)?;
            if (0..3).any(|k| lo[k] >= hi[k]) {
                return Err(c.err("clasps.box_max_m", "every coordinate must exceed box_min_m's"));
            }
            if count < 4 {
                return Err(c.err("clasps.count", format!("{count} clasps: at least 4 are needed")));
            }
            if count > MAX_CLASPS {
                return Err(c.err("clasps.count", format!("{count} clasps: at most {MAX_CLASPS} ({CLASPS_WHY})")));
            }
            ClaspTargets::Generated {
                count,
                min: Point3::from(lo),
                max: Point3::from(hi),
                min_spread_m: c.non_negative("clasps.min_spread_m", cl.min_spread_m.unwrap_or(0.0))?,
            }
        }
        (Some(_), Some(_)) => return Err(c.err("clasps.count", "give either `targets_m` or `count`, not both")),
        (None, None) => return Err(c.err("clasps", "give `targets_m` or `count` (with box_min_m, box_max_m)")),
    };
    use crate::plan::Criterion;
    let choice = match cl.plan {
        None | Some(file::PlanChoice::Random) => ClaspChoice::Random,
        Some(file::PlanChoice::DOptimal) => ClaspChoice::Designed(Criterion::D),
        Some(file::PlanChoice::AOptimal) => ClaspChoice::Designed(Criterion::A),
        Some(file::PlanChoice::EOptimal) => ClaspChoice::Designed(Criterion::E),
        Some(file::PlanChoice::O4) => ClaspChoice::Designed(Criterion::O4),
    };
    let sigma_mm = cl.clasp_sigma_mm.unwrap_or(DEFAULT_CLASP_SIGMA_MM);
    c.finite("clasps.clasp_sigma_mm", &sigma_mm)?;
    if sigma_mm.iter().any(|s| *s < 0.0) || sigma_mm.iter().all(|s| *s == 0.0) {
        return Err(c.err("clasps.clasp_sigma_mm", "every sigma must be non-negative and one positive"));
    }
    let offset_mm = cl.clasp_offset_sigma_mm.unwrap_or(DEFAULT_CLASP_OFFSET_SIGMA_MM);
    c.finite("clasps.clasp_offset_sigma_mm", &offset_mm)?;
    if offset_mm.iter().any(|s| *s < 0.0) {
        return Err(c.err("clasps.clasp_offset_sigma_mm", "every sigma must be non-negative"));
    }
    let candidates = cl.plan_candidates.unwrap_or(DEFAULT_PLAN_CANDIDATES);
    if candidates == 0 || candidates > MAX_PLAN_CANDIDATES {
        return Err(c.err(
            "clasps.plan_candidates",
            format!(
                "{candidates} is not in 1..={MAX_PLAN_CANDIDATES} (each candidate is an IK solve and collision checks)"
            ),
        ));
    }
    let design = DesignSpec {
        choice,
        candidates,
        clasp_sigma_m: Vector3::from(sigma_mm) * 1e-3,
        clasp_offset_sigma_m: Vector3::from(offset_mm) * 1e-3,
        clearance_m: c.non_negative("clasps.clearance_mm", cl.clearance_mm.unwrap_or(DEFAULT_CLEARANCE_MM))? * 1e-3,
    };
    let limits = TargetLimits {
        limit_margin_rad: c.non_negative("clasps.limit_margin_deg", cl.limit_margin_deg)?.to_radians(),
        min_singular_value: c.non_negative("clasps.min_singular_value", cl.min_singular_value)?,
        probe_tilt_rad: c.non_negative("clasps.probe_tilt_deg", cl.probe_tilt_deg)?.to_radians(),
    };
    let p = &f.physics;
    c.finite("physics.gravity_m_s2", &p.gravity_m_s2)?;
    let dt = c.positive("physics.dt_s", p.dt_s)?;
    if dt > 0.02 {
        return Err(c.err("physics.dt_s", format!("{dt} s is too coarse for contact (at most 0.02)")));
    }
    if dt < MIN_DT_S {
        return Err(c.err(
            "physics.dt_s",
            format!(
                "{dt} s is finer than {MIN_DT_S} s: a clasp (about 2 s simulated) would take over {:.0} steps, \
                 hours of wall time, where the contacts converge at 1e-3 s",
                2.0 / dt
            ),
        ));
    }
    if p.solver_iterations == 0 || p.solver_iterations > 64 {
        return Err(c.err("physics.solver_iterations", format!("{} is not in 1..=64", p.solver_iterations)));
    }
    let physics = Physics {
        dt_s: dt,
        solver_iterations: p.solver_iterations,
        pgs_iterations: match p.pgs_iterations {
            Some(n) if n == 0 || n > 64 => {
                return Err(c.err("physics.pgs_iterations", format!("{n} is not in 1..=64")));
            }
            Some(n) => n,
            None => 8,
        },
        stabilization_iterations: match p.stabilization_iterations {
            Some(n) if n > 8 => {
                return Err(c.err("physics.stabilization_iterations", format!("{n} is not in 0..=8")));
            }
            Some(n) => n,
            None => 0,
        },
        friction_projection: p.friction_projection.unwrap_or_default(),
        contact_recycle_mm: match p.contact_recycle_mm {
            Some(d) if !(0.0..=1.0).contains(&d) => {
                return Err(c.err("physics.contact_recycle_mm", format!("{d} is not in 0..=1 mm")));
            }
            Some(d) => d,
            None => 0.1,
        },
        contact_natural_frequency_hz: c
            .positive("physics.contact_natural_frequency_hz", p.contact_natural_frequency_hz)?,
        finger_friction: c.non_negative("physics.finger_friction", p.finger_friction)?,
        probe_friction: c.non_negative("physics.probe_friction", p.probe_friction)?,
        gravity: Vector3::from(p.gravity_m_s2),
    };
    let k = &f.controller;
    let float_of = |kind: file::SoftFloatKind| -> Result<SoftFloat, SceneError> {
        Ok(match kind {
            file::SoftFloatKind::Joint => SoftFloat::Joint,
            file::SoftFloatKind::Cartesian => {
                let stiffness = |key: &str, v: Option<[f64; 3]>| -> Result<Vector3<f64>, SceneError> {
                    let field = format!("controller.{key}");
                    let v = v.ok_or_else(|| c.err(&field, "required with soft_float = \"cartesian\""))?;
                    for x in v {
                        c.non_negative(&field, x)?;
                    }
                    Ok(Vector3::from(v))
                };
                SoftFloat::Cartesian {
                    translation_n_per_m: stiffness("float_stiffness_n_per_m", k.float_stiffness_n_per_m)?,
                    rotation_nm_per_rad: stiffness("float_stiffness_nm_per_rad", k.float_stiffness_nm_per_rad)?,
                }
            }
        })
    };
    let controller = Controller {
        soft_float: float_of(k.soft_float)?,
        seated_float: float_of(k.seated_float.unwrap_or(k.soft_float))?,
        arm_stiffness: c.positive("controller.arm_stiffness", k.arm_stiffness)?,
        arm_damping: c.non_negative("controller.arm_damping", k.arm_damping)?,
        soft_float_scale: c.positive("controller.soft_float_scale", k.soft_float_scale)?,
        soft_float_damping_scale: c.positive("controller.soft_float_damping_scale", k.soft_float_damping_scale)?,
        soft_float_joints: k.soft_float_joints,
        gravity_compensation: k.gravity_compensation,
        finger_stiffness: c.positive("controller.finger_stiffness", k.finger_stiffness)?,
        finger_damping: c.non_negative("controller.finger_damping", k.finger_damping)?,
        grip_force_n: c.positive("controller.grip_force_n", k.grip_force_n)?,
        finger_sync_stiffness: c.positive(
            "controller.finger_sync_stiffness",
            k.finger_sync_stiffness.unwrap_or(5.0 * k.finger_stiffness),
        )?,
        finger_sync_damping: c
            .non_negative("controller.finger_sync_damping", k.finger_sync_damping.unwrap_or(2.5 * k.finger_damping))?,
        finger_open_m: c.non_negative("controller.finger_open_m", k.finger_open_m)?,
        finger_speed_m_s: c.positive("controller.finger_speed_m_s", k.finger_speed_m_s)?,
        seated_stroke_m: k.seated_stroke_m.map(|s| c.positive("controller.seated_stroke_m", s)).transpose()?,
    };
    let m = &f.motion;
    let motion = Motion {
        speed_scale: c.positive("motion.speed_scale", m.speed_scale)?,
        standoff_m: c.positive("motion.standoff_m", m.standoff_m)?,
        approach_s: c.positive("motion.approach_s", m.approach_s)?,
        approach_waypoints: if m.approach_waypoints >= 2 {
            m.approach_waypoints
        } else {
            return Err(c.err("motion.approach_waypoints", "at least 2"));
        },
        settle_threshold: c.positive("motion.settle_threshold", m.settle_threshold)?,
        settle_window_s: c.positive("motion.settle_window_s", m.settle_window_s)?,
        settle_timeout_s: c.positive("motion.settle_timeout_s", m.settle_timeout_s)?,
        on_failure: m.on_failure,
        retries: m.retries,
        concurrent_moves: m.concurrent_moves,
        reject_unseated: m.reject_unseated,
    };
    if f.approach.full_estimate_after < 3 {
        return Err(c.err(
            "approach.full_estimate_after",
            format!("{}: the rotation needs at least 3 clasps", f.approach.full_estimate_after),
        ));
    }
    let aiming =
        Aiming { running_estimate: f.approach.running_estimate, full_estimate_after: f.approach.full_estimate_after };
    let s = &f.sensors;
    let sensors = Sensors {
        encoder_counts_per_rev: c.non_negative("sensors.encoder_counts_per_rev", s.encoder_counts_per_rev)?,
        encoder_noise_counts: c.non_negative("sensors.encoder_noise_counts", s.encoder_noise_counts)?,
        joint_stiffness: c.non_negative("sensors.joint_stiffness", s.joint_stiffness)?,
        kinematic_errors: s.kinematic_errors,
    };
    let disturbance = match &f.disturbance {
        None => Disturbance::default(),
        Some(d) => {
            let (field, direction, frame) = match (d.direction_world, d.direction_gripper) {
                (Some(v), None) => ("disturbance.direction_world", v, LoadFrame::World),
                (None, Some(v)) => ("disturbance.direction_gripper", v, LoadFrame::Gripper),
                (Some(_), Some(_)) => {
                    return Err(
                        c.err("disturbance.direction_gripper", "give direction_world or direction_gripper, not both")
                    );
                }
                (None, None) => {
                    return Err(c.err("disturbance.direction_world", "needs direction_world or direction_gripper"));
                }
            };
            c.finite(field, &direction)?;
            let dir = Vector3::from(direction);
            if dir.norm() < 1e-9 {
                return Err(c.err(field, "must not be the zero vector"));
            }
            let dir = dir.normalize();
            let on = d.on.unwrap_or_default();
            let torque = c.non_negative("disturbance.torque_nm", d.torque_nm.unwrap_or(0.0))?;
            let duration = c.non_negative("disturbance.duration_s", d.duration_s.unwrap_or(0.0))?;
            let shift = c.non_negative("disturbance.a_shift_mm", d.a_shift_mm.unwrap_or(0.0))? * 1e-3;
            let ramp = c.non_negative("disturbance.ramp_s", d.ramp_s.unwrap_or(0.0))?;
            if ramp > 0.0 && duration > 0.0 {
                return Err(c.err("disturbance.ramp_s", "a load is a knock (duration_s) or a ramp (ramp_s), not both"));
            }
            let hold_s = c.non_negative("disturbance.hold_s", d.hold_s.unwrap_or(0.0))?;
            if hold_s > 0.0 && ramp == 0.0 {
                return Err(c.err("disturbance.hold_s", "holds the load after a ramp: set ramp_s too"));
            }
            if shift > 0.0 && frame == LoadFrame::Gripper {
                return Err(c.err("disturbance.a_shift_mm", "A's shift is planned in the world: use direction_world"));
            }
            let force = match d.capacity_fraction {
                None => c.non_negative("disturbance.force_n", d.force_n)?,
                Some(fraction) => {
                    let fraction = c.non_negative("disturbance.capacity_fraction", fraction)?;
                    if d.force_n != 0.0 {
                        return Err(
                            c.err("disturbance.capacity_fraction", "give force_n or capacity_fraction, not both")
                        );
                    }
                    let axis = (0..3).filter(|&i| dir[i].abs() > 1e-9).collect::<Vec<_>>();
                    if frame != LoadFrame::Gripper || axis.len() != 1 {
                        return Err(c.err(
                            "disturbance.capacity_fraction",
                            "needs direction_gripper along one clasp axis ([1, 0, 0], [0, -1, 0], ...)",
                        ));
                    }
                    let mu = f.physics.finger_friction * f.physics.probe_friction;
                    fraction * crate::gripper::clasp_capacity_n(f.controller.grip_force_n, mu)[axis[0]]
                }
            };
            Disturbance {
                ramp_s: (ramp > 0.0).then_some(ramp),
                hold_s,
                frame,
                on,
                force_n: dir * force,
                torque_nm: dir * torque,
                impulse_s: (duration > 0.0).then_some(duration),
                a_shift_m: dir * shift,
            }
        }
    };
    let calibration = {
        let cf = f.calibration.clone().unwrap_or_default();
        let identify = cf
            .identify
            .as_deref()
            .unwrap_or(&[])
            .join(",")
            .parse::<crate::calib::ParamSet>()
            .map_err(|e| c.err("calibration.identify", e))?;
        let prior = match (cf.joint_offset_sigma_deg, cf.link_length_sigma_mm, cf.joint_compliance_sigma_urad_per_nm) {
            (None, None, None) => None,
            (o, l, k) => Some(crate::calib::KinematicPrior {
                zero_offset_sigma_rad: c
                    .non_negative("calibration.joint_offset_sigma_deg", o.unwrap_or(0.0))?
                    .to_radians(),
                link_length_sigma_m: c.non_negative("calibration.link_length_sigma_mm", l.unwrap_or(0.0))? * 1e-3,
                compliance_sigma_rad_per_nm: k
                    .map(|k| c.non_negative("calibration.joint_compliance_sigma_urad_per_nm", k).map(|k| k * 1e-6))
                    .transpose()?,
            }),
        };
        let held_out_points = cf.held_out_points.unwrap_or(DEFAULT_HELD_OUT_POINTS);
        if held_out_points == 0 {
            return Err(c.err("calibration.held_out_points", "must be at least 1"));
        }
        let known_compliance_rad_per_nm = cf
            .joint_stiffness_nm_per_rad
            .map(|k| c.positive("calibration.joint_stiffness_nm_per_rad", k).map(|k| 1.0 / k))
            .transpose()?;
        CalibrationSpec { identify, prior, held_out_points, known_compliance_rad_per_nm }
    };
    if sensors.encoder_noise_counts > 0.0 && sensors.encoder_counts_per_rev == 0.0 {
        return Err(c.err("sensors.encoder_noise_counts", "noise in counts needs encoder_counts_per_rev > 0"));
    }
    let mut package_dirs = Vec::new();
    for (i, d) in f.package_paths.iter().enumerate() {
        let p = path.parent().unwrap_or(Path::new(".")).join(d);
        if !p.is_dir() {
            return Err(c.err(&format!("package_paths[{i}]"), format!("`{}` is not a folder", p.display())));
        }
        package_dirs.push(p);
    }
    Ok(Scene {
        bystanders,
        field_map: Vec::new(),
        disturbance,
        path: path.into(),
        text: text.into(),
        name: f.name.clone(),
        seed: f.seed,
        packages: crate::geometry::PackagePaths::with_env(package_dirs),
        method,
        a,
        b,
        nominal_base_a_from_base_b: nominal,
        aiming,
        clasps,
        limits,
        design,
        physics,
        controller,
        motion,
        sensors,
        tolerance_mm: c.positive("tolerance.translation_mm", f.tolerance.translation_mm)?,
        tolerance_deg: c.positive("tolerance.rotation_deg", f.tolerance.rotation_deg)?,
        stress: f.stress,
        calibration,
        overrides: Vec::new(),
    })
}
