//! A scene run end to end: simulate the clasps, calibrate from the readings exactly as a
//! real robot's readings would be, and judge the estimate against the ground truth.
//!
//! The calibration side sees only the readings and the nominal models; the truth meets the
//! estimate here, in the report.

mod outputs;

use std::time::Instant;

use nalgebra::Isometry3;

use crate::calib::{CalibOptions, Calibration, ClaspPair, Method, calibrate, forms};
use crate::data::{ClaspReading, JointReadings};
use crate::kinematics::pairs_from_readings;
use crate::scene::Scene;
use crate::sim::{Cell, Observer, SimRun, plan_all, run_clasps};

pub use outputs::{run_json, run_report, truth_csv, write_outputs};

/// Errors of one estimate against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthError {
    /// Translation error (mm).
    pub translation_mm: f64,
    /// Rotation error (deg).
    pub rotation_deg: f64,
}

impl TruthError {
    /// The error of `estimate` against `truth`.
    pub fn of(estimate: &Isometry3<f64>, truth: &Isometry3<f64>) -> TruthError {
        let (rot, trans) = forms::transform_error(estimate, truth);
        TruthError { translation_mm: trans * 1e3, rotation_deg: rot.to_degrees() }
    }
}

/// One method's calibration and its error against the truth, or why it refused.
pub type MethodOutcome = Result<(Calibration, TruthError), String>;

/// What a run produced.
pub struct RunResult {
    /// The simulation.
    pub sim: SimRun,
    /// The joint readings, in the real-robot format.
    pub readings: JointReadings,
    /// Joint names of A and B (CSV columns).
    pub joints: (Vec<String>, Vec<String>),
    /// The calibration of the verdict method.
    pub calibration: Calibration,
    /// All four methods on the same readings, with their errors.
    pub per_method: Vec<(Method, MethodOutcome)>,
    /// The truth.
    pub truth: Isometry3<f64>,
    /// The verdict method's error.
    pub error: TruthError,
    /// Error of the same method from the true clasp points (misalignment only, no model or sensor error).
    pub misalignment_only: Option<TruthError>,
    /// Wall time (s).
    pub wall_s: f64,
    /// Whether the error is within the scene's tolerance.
    pub within_tolerance: bool,
}

/// Why a run did not produce a calibration.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene cannot be run.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// The cell cannot be built.
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// A clasp failed and the scene says to stop.
    #[error("clasp {}: {}: {}", .0.clasp, .0.kind, .0.message)]
    Clasp(crate::sim::ClaspFailure),
    /// The calibration refused the readings (too few or degenerate clasps survived).
    #[error("calibration from the simulated readings: {message}; {}", survivors(*.clasps, .failures))]
    Calib {
        /// Why the calibration refused.
        message: String,
        /// Clasps that produced readings.
        clasps: usize,
        /// The clasps that failed, and why.
        failures: Vec<crate::sim::ClaspFailure>,
    },
}

fn survivors(clasps: usize, failures: &[crate::sim::ClaspFailure]) -> String {
    let mut s = format!("{clasps} of {} clasps survived", clasps + failures.len());
    for f in failures {
        s.push_str(&format!("; clasp {} failed ({}): {}", f.clasp, f.kind, f.message));
    }
    s
}

/// What kind of failure a run error is, for the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunFailure {
    /// The scene or a robot model is bad input.
    BadInput,
    /// The simulation ran but gave no usable calibration (clasps failed, too few survived).
    Outcome,
    /// The simulation itself failed (diverged).
    Simulation,
}

impl RunError {
    /// The kind of failure.
    pub fn kind(&self) -> RunFailure {
        match self {
            RunError::Scene(_) | RunError::Sim(_) => RunFailure::BadInput,
            RunError::Clasp(f) if f.kind == crate::sim::FailureKind::Diverged => RunFailure::Simulation,
            RunError::Clasp(_) | RunError::Calib { .. } => RunFailure::Outcome,
        }
    }
}

/// Runs a scene with `method` for the verdict.
pub fn run_scene<O: Observer>(scene: &Scene, method: Method, observer: &mut O) -> Result<RunResult, RunError> {
    let start = Instant::now();
    let mut cell = Cell::new(scene)?;
    let plans = plan_all(&cell, scene)?;
    let sim = run_clasps(&mut cell, scene, &plans, observer).map_err(RunError::Clasp)?;
    let readings = JointReadings {
        clasps: sim
            .records
            .iter()
            .map(|r| ClaspReading { id: r.id.clone(), line: 0, q_a: r.q_a.clone(), q_b: r.q_b.clone() })
            .collect(),
    };
    let names = |c: &crate::kinematics::Chain| c.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>();
    let joints = (names(&cell.a.nominal.chain), names(&cell.b.nominal.chain));
    let calib_error =
        |message: String| RunError::Calib { message, clasps: sim.records.len(), failures: sim.failures.clone() };
    let pairs =
        pairs_from_readings(&cell.a.nominal, &cell.b.nominal, &readings).map_err(|e| calib_error(e.to_string()))?;
    let truth = scene.truth_base_a_from_base_b();
    let per_method: Vec<_> = Method::ALL
        .iter()
        .map(|m| {
            let r = calibrate(&pairs, &CalibOptions::with_method(*m))
                .map(|c| {
                    let e = TruthError::of(&c.base_a_from_base_b, &truth);
                    (c, e)
                })
                .map_err(|e| e.to_string());
            (*m, r)
        })
        .collect();
    let (calibration, error) = match per_method.iter().find(|(m, _)| *m == method) {
        Some((_, Ok((c, e)))) => (c.clone(), *e),
        Some((_, Err(e))) => return Err(calib_error(e.clone())),
        None => return Err(calib_error(format!("method {method} was not run"))),
    };
    let true_pairs: Vec<ClaspPair> = sim
        .records
        .iter()
        .map(|r| ClaspPair::new(r.id.clone(), r.truth.probe_in_base_a, r.truth.clasp_in_base_b))
        .collect();
    let misalignment_only = calibrate(&true_pairs, &CalibOptions::with_method(method))
        .ok()
        .map(|c| TruthError::of(&c.base_a_from_base_b, &truth));
    let within_tolerance = error.translation_mm <= scene.tolerance_mm && error.rotation_deg <= scene.tolerance_deg;
    Ok(RunResult {
        sim,
        readings,
        joints,
        calibration,
        per_method,
        truth,
        error,
        misalignment_only,
        wall_s: start.elapsed().as_secs_f64(),
        within_tolerance,
    })
}
