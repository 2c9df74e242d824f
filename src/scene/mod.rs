//! Scene files: parsed with `deny_unknown_fields`, then validated into domain types.
//! Every error names the file, the line and the field.

pub mod cell;
mod check;
mod document;
mod file;
mod locate;
mod overrides;
mod renamed;
mod settings;

pub(crate) use check::pose;
use check::validate;
pub use check::{MAX_APPROACH_ERROR_DEG, MAX_APPROACH_ERROR_MM, MAX_CLASPS, MAX_PLAN_CANDIDATES, MIN_DT_S};
pub use locate::locate;
pub(crate) use locate::with_override_note;
use locate::{field_at, unclosed_array_start};
pub(crate) use overrides::{Merged, merge_overrides};
pub use overrides::{OverrideError, parse_override, set_dotted};
pub use renamed::RENAMED_KEYS;
pub use settings::{
    Aiming, CalibrationSpec, Controller, DEFAULT_HELD_OUT_POINTS, Disturbance, FrictionProjection, GravityCompensation,
    LoadFrame, MassMatrixUpdate, Motion, OnFailure, Physics, Pushed, RobotSpec, Sensors, SoftFloat, SoftFloatJoints,
};

use std::path::{Path, PathBuf};

use nalgebra::Isometry3;

pub use document::SceneDocument;
pub use file::{SceneFile, StressTable};

use crate::calib::Method;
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
    /// What the reader noticed and accepted (a key under its former name), for the CLI to say.
    pub notes: Vec<String>,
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
        self.motion.plan_motion()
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

/// Parses and validates scene text; `path` locates relative files and labels messages.
pub fn parse_scene(text: &str, path: &Path) -> Result<Scene, SceneError> {
    let file: SceneFile = toml::from_str(text).map_err(|e| {
        let line = e.span().map_or(1, |s| text[..s.start.min(text.len())].matches('\n').count() + 1);
        let line = unclosed_array_start(text, line).unwrap_or(line);
        let field = field_at(text, line);
        SceneError { path: path.into(), line, message: with_hint(&field, e.message().trim()), field }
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
    load_scene_from(path, text, overrides)
}

/// [`load_scene`] of a scene file's text already read (a campaign reads its scene once, the
/// bytes its fingerprint is of, and gives every trial its overrides on that text).
pub fn load_scene_from(path: &Path, text: String, overrides: &[(String, String)]) -> Result<Scene, SceneError> {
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
        let field = field_at(&merged, line);
        relocated(SceneError { path: path.into(), line, message: with_hint(&field, e.message().trim()), field })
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

/// The reader's message, with what to write instead where a common mistake is plain: a third
/// robot in a two-robot scene.
fn with_hint(field: &str, message: &str) -> String {
    match field.strip_prefix("robots.") {
        Some(name) if !name.contains('.') && message.starts_with("unknown field") => format!(
            "{message}: a two-robot scene has robot `a` (the probe) and robot `b` (the gripper); a robot that only \
             stands in the cell is `[bystanders.{name}]`, and robots that clasp in pairs are a cell file (robots by \
             name, `[[clasps.pairs]]`: docs/cells.md)"
        ),
        _ => message.to_string(),
    }
}
