//! The scene file's structs validated into the typed settings: every value checked, every
//! default named, every error naming the file's line and field.

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::file::{self, PoseFile, RobotFile, SceneFile};
use super::locate::locate;
use super::settings::{
    Aiming, CalibrationSpec, Controller, DEFAULT_HELD_OUT_POINTS, Disturbance, LoadFrame, Motion, Physics, RobotSpec,
    Sensors, SoftFloat,
};
use super::{Scene, SceneError};
use crate::calib::{Method, forms};
use crate::plan::{
    ClaspChoice, ClaspTargets, DEFAULT_CLASP_OFFSET_SIGMA_MM, DEFAULT_CLASP_SIGMA_MM, DEFAULT_CLEARANCE_MM,
    DEFAULT_PLAN_CANDIDATES, DesignSpec, TargetLimits,
};

pub(crate) fn pose(p: &PoseFile) -> Isometry3<f64> {
    forms::from_xyz_rpy(p.xyz_m, p.rpy_deg.map(f64::to_radians))
}

pub(super) struct Checker<'a> {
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

/// The most clasps a scene may ask for: a real cell makes tens; a testbed clasp costs about
/// 2 s of simulated and 0.1 s of wall time, so 1000 is minutes of work.
pub const MAX_CLASPS: usize = 1000;

pub(super) const CLASPS_WHY: &str =
    "a real cell makes tens; each testbed clasp is about 2 s simulated, 0.1 s of wall time";

/// The most candidates a designed plan may draw from (each is an IK solve and collision checks).
pub const MAX_PLAN_CANDIDATES: usize = 1_000_000;

/// The finest physics step (s): finer only multiplies the work, the contacts converge at 1e-3 s.
pub const MIN_DT_S: f64 = 1e-4;

/// The largest nominal guess error a scene may draw (mm, deg): B aims its first clasp through it.
pub const MAX_APPROACH_ERROR_MM: f64 = 50.0;

/// See [`MAX_APPROACH_ERROR_MM`].
pub const MAX_APPROACH_ERROR_DEG: f64 = 5.0;

/// The fingers' synchronising servo's stiffness by default, as a multiple of a finger's own
/// (`controller.finger_sync_stiffness_n_per_m`, N/m).
pub const DEFAULT_SYNC_STIFFNESS_X: f64 = 5.0;
/// Its damping by default, as a multiple of a finger's (`controller.finger_sync_damping_ns_per_m`, N s/m).
pub const DEFAULT_SYNC_DAMPING_X: f64 = 2.5;
/// Salts the scene's seed for the nominal guess's random directions (each seeded draw of a
/// scene has its own salt, so that the draws are independent).
const NOMINAL_GUESS_SALT: u64 = 0x0A99_0AC4;

pub(super) fn validate(f: SceneFile, text: &str, path: &Path) -> Result<Scene, SceneError> {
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
            let mut rng = ChaCha8Rng::seed_from_u64(f.seed ^ NOMINAL_GUESS_SALT);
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
        mass_matrix_update: p.mass_matrix_update.unwrap_or_default(),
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
        arm_stiffness_nm_per_rad: c.positive("controller.arm_stiffness_nm_per_rad", k.arm_stiffness_nm_per_rad)?,
        arm_damping_nms_per_rad: c.non_negative("controller.arm_damping_nms_per_rad", k.arm_damping_nms_per_rad)?,
        soft_float_scale: c.positive("controller.soft_float_scale", k.soft_float_scale)?,
        soft_float_damping_scale: c.positive("controller.soft_float_damping_scale", k.soft_float_damping_scale)?,
        soft_float_joints: k.soft_float_joints,
        gravity_compensation: k.gravity_compensation,
        finger_stiffness_n_per_m: c.positive("controller.finger_stiffness_n_per_m", k.finger_stiffness_n_per_m)?,
        finger_damping_ns_per_m: c.non_negative("controller.finger_damping_ns_per_m", k.finger_damping_ns_per_m)?,
        grip_force_n: c.positive("controller.grip_force_n", k.grip_force_n)?,
        finger_sync_stiffness_n_per_m: c.positive(
            "controller.finger_sync_stiffness_n_per_m",
            k.finger_sync_stiffness_n_per_m.unwrap_or(DEFAULT_SYNC_STIFFNESS_X * k.finger_stiffness_n_per_m),
        )?,
        finger_sync_damping_ns_per_m: c.non_negative(
            "controller.finger_sync_damping_ns_per_m",
            k.finger_sync_damping_ns_per_m.unwrap_or(DEFAULT_SYNC_DAMPING_X * k.finger_damping_ns_per_m),
        )?,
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
        settle_threshold_m: c.positive("motion.settle_threshold_m", m.settle_threshold_m)?,
        settle_window_s: c.positive("motion.settle_window_s", m.settle_window_s)?,
        settle_timeout_s: c.positive("motion.settle_timeout_s", m.settle_timeout_s)?,
        on_failure: m.on_failure,
        retries: m.retries,
        concurrent_moves: m.concurrent_moves,
        reject_unseated: m.reject_unseated,
        standoff_dwell_s: c.non_negative("motion.standoff_dwell_s", m.standoff_dwell_s)?,
        release_open_s: c.non_negative("motion.release_open_s", m.release_open_s)?,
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
        joint_stiffness_nm_per_rad: c
            .non_negative("sensors.joint_stiffness_nm_per_rad", s.joint_stiffness_nm_per_rad)?,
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
        let identify = crate::calib::ParamSet::from_words(cf.identify.as_deref().unwrap_or(&[]))
            .map_err(|e| c.err("calibration.identify", e.to_string()))?;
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
    // a key under its former name (read by its alias): said, not refused
    let notes = super::locate::former_names_used(text);
    Ok(Scene {
        bystanders,
        field_map: Vec::new(),
        notes,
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
