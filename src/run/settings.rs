//! What a scene run reads: the testbed's settings, the planner's, the calibration's and the
//! tolerance, typed, without the file. A setting the testbed or the planner refuses comes back
//! naming its field; [`RunError::located`] places it on the scene file's line.

use crate::plan::PlanSettings;
use crate::scene::{CalibrationSpec, Scene};
use crate::sim::SimSettings;

use super::RunError;

/// Everything a run reads.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// The scene's name (the report's and the output folder's).
    pub name: String,
    /// The testbed's (its seed is the scene's).
    pub sim: SimSettings,
    /// The planner's (the clasps, and the prediction for the clasps made).
    pub plan: PlanSettings,
    /// Identification, the kinematic prior and the held-out points.
    pub calibration: CalibrationSpec,
    /// The verdict's tolerance: translation (mm).
    pub tolerance_mm: f64,
    /// The verdict's tolerance: rotation (deg).
    pub tolerance_deg: f64,
}

impl RunSettings {
    /// A scene's.
    pub fn of(scene: &Scene) -> RunSettings {
        RunSettings {
            name: scene.name.clone(),
            sim: SimSettings::of(scene),
            plan: scene.plan_settings(),
            calibration: scene.calibration.clone(),
            tolerance_mm: scene.tolerance_mm,
            tolerance_deg: scene.tolerance_deg,
        }
    }
}

impl RunError {
    /// This error with a setting's field placed on its line of `scene`'s file.
    pub fn located(self, scene: &Scene) -> RunError {
        match self {
            RunError::Sim(e) => RunError::Sim(e.located(scene)),
            RunError::Plan(e) => scene.plan_error(e).into(),
            other => other,
        }
    }
}
