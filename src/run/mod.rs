//! A scene run end to end: simulate the clasps, calibrate from the readings exactly as a
//! real robot's readings would be, and judge the estimate against the ground truth.
//!
//! The calibration side sees only the readings and the nominal models; the truth meets the
//! estimate here, in the report.

mod bag;
mod cell;
mod coordination;
mod settings;

use std::time::Instant;

use nalgebra::Isometry3;

use crate::calib::{
    CalibOptions, Calibration, ClaspPair, Identification, IdentifyOptions, JointClasp, Method, calibrate, identify,
};
use crate::data::{ClaspReading, JointReadings};
use crate::kinematics::pairs_from_readings;
use crate::plan::plan_all;
use crate::scene::Scene;
use crate::sim::{Cell, Observer, SimRun, run_clasps};

pub use bag::{JOINT_STATE_RATE_HZ, JointStateLog, Tee};
pub use cell::{CellRun, PairObserver, SOLUTIONS, run_cell, run_cell_file};
pub use coordination::{
    CellModel, CoordinationError, OwnedTrueRobot, PairTruth, TrueRobot, WindUp, coordination_error, held_out_points,
};
pub use settings::RunSettings;

/// Errors of one estimate against the truth.
pub type TruthError = crate::calib::TransformError;

/// One method's calibration and its error against the truth, or why it refused.
pub type MethodOutcome = Result<(Calibration, TruthError), crate::calib::CalibError>;

/// What a run produced.
pub struct RunResult {
    /// What the reports say of the robots' collision geometry (meshes as hulls, an arm without
    /// collisions).
    pub geometry_notes: Vec<String>,
    /// The simulation.
    pub sim: SimRun,
    /// The joint readings, in the real-robot format.
    pub readings: JointReadings,
    /// Joint names of A and B (CSV columns).
    pub joints: (Vec<String>, Vec<String>),
    /// The nominal chains of A and B (what the calibration used).
    pub chains: (crate::kinematics::Chain, crate::kinematics::Chain),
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
    /// The identification of the scene's `[calibration]` (base only when it names no
    /// parameters: then it carries the model-error term of the prior and the residual test).
    pub identification: Identification,
    /// The error of each model against the truth: `base-only`, and `identified` when identifying.
    pub error_by_model: Vec<(Model, TruthError)>,
    /// The coordination error of each model on the held-out points.
    pub coordination: Vec<(Model, CoordinationError)>,
    /// Held-out points drawn.
    pub held_out_points: usize,
    /// The pair's truth for coordination errors of other models (a cell's joint ones).
    pub pair_truth: PairTruth,
    /// The design model's prediction for the clasps made ([`crate::plan::predict`]): what
    /// `handclasp plan` would have promised for them.
    pub predicted: Option<crate::plan::Prediction>,
}

/// Why a run did not produce a calibration.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene cannot be run.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// The clasps cannot be planned.
    #[error(transparent)]
    Plan(#[from] crate::plan::PlanError),
    /// The cell cannot be built.
    #[error(transparent)]
    Sim(#[from] crate::sim::SimError),
    /// A clasp failed and the scene says to stop.
    #[error("clasp {}: {}: {}", .0.clasp, .0.kind, .0.message)]
    Clasp(crate::sim::ClaspFailure),
    /// One pair of a cell failed.
    #[error("pair {pair}: {error}")]
    Pair {
        /// The pair (`gripper/probe`).
        pair: String,
        /// Why.
        error: Box<RunError>,
    },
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

impl RunResult {
    /// The model the verdict's coordination error is of: the identified one when the run
    /// identified, else the base alone.
    pub fn verdict_model(&self) -> Model {
        if self.error_by_model.iter().any(|(m, _)| *m == Model::Identified) {
            Model::Identified
        } else {
            Model::BaseOnly
        }
    }
}

impl From<crate::scene::PlanFailure> for RunError {
    fn from(e: crate::scene::PlanFailure) -> RunError {
        match e {
            crate::scene::PlanFailure::Scene(e) => RunError::Scene(e),
            crate::scene::PlanFailure::Plan(e) => RunError::Plan(e),
        }
    }
}

impl RunError {
    /// The kind of failure.
    pub fn kind(&self) -> RunFailure {
        match self {
            RunError::Sim(crate::sim::SimError::Diverged { .. }) => RunFailure::Simulation,
            RunError::Scene(_) | RunError::Plan(_) | RunError::Sim(_) => RunFailure::BadInput,
            RunError::Clasp(f) if f.kind == crate::sim::FailureKind::Diverged => RunFailure::Simulation,
            RunError::Clasp(_) | RunError::Calib { .. } => RunFailure::Outcome,
            RunError::Pair { error, .. } => error.kind(),
        }
    }
}

/// A calibrated model of the robots: what a base error or a coordination error is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Model {
    /// The base transform alone, through the nominal kinematics.
    BaseOnly,
    /// The base with the identified kinematic parameters.
    Identified,
    /// A cell's joint solution of every base (nominal kinematics).
    Joint,
    /// A cell's identification across its pairs (every base and every robot's parameters).
    JointIdentified,
}

impl Model {
    /// Its name in reports and JSON (`base-only`, `identified`, `joint`, `joint-identified`).
    pub fn name(self) -> &'static str {
        match self {
            Model::BaseOnly => "base-only",
            Model::Identified => "identified",
            Model::Joint => "joint",
            Model::JointIdentified => "joint-identified",
        }
    }
}

impl std::fmt::Display for Model {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// Runs a scene with `method` for the verdict ([`run`] of its settings, a setting's error
/// placed on the file's line).
pub fn run_scene<O: Observer>(scene: &Scene, method: Method, observer: &mut O) -> Result<RunResult, RunError> {
    run(&RunSettings::of(scene), method, observer).map_err(|e| e.located(scene))
}

/// Runs the clasps of `settings` in the testbed with `method` for the verdict: simulate,
/// read, calibrate, judge against the truth.
pub fn run<O: Observer>(settings: &RunSettings, method: Method, observer: &mut O) -> Result<RunResult, RunError> {
    let start = Instant::now();
    let sim_settings = &settings.sim;
    let mut cell = Cell::new(sim_settings)?;
    let plan_settings = &settings.plan;
    let plans = plan_all(&cell.a().nominal, &cell.b().nominal, plan_settings)?;
    let planned: Vec<(Vec<f64>, Vec<f64>)> = plans.iter().map(|p| (p.q_a.clone(), p.q_b_clasp().to_vec())).collect();
    let prediction = crate::plan::predict(&cell.a().nominal, &cell.b().nominal, plan_settings, &planned);
    observer.event(
        &cell,
        &crate::sim::Event::Planned {
            plans: &plans,
            nominal: &settings.sim.nominal_base_a_from_base_b,
            prediction: prediction.as_ref(),
        },
    );
    let truth_now = settings.sim.truth_base_a_from_base_b();
    let mut judge = Judge { inner: observer, truth: truth_now, clasps: Vec::new() };
    let sim = run_clasps(&mut cell, sim_settings, &plans, &mut judge).map_err(RunError::Clasp)?;
    let readings = JointReadings {
        clasps: sim
            .records
            .iter()
            .map(|r| ClaspReading { id: r.id.clone(), line: 0, q_a: r.q_a.clone(), q_b: r.q_b.clone() })
            .collect(),
    };
    let names = |c: &crate::kinematics::Chain| c.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>();
    let joints = (names(&cell.a().nominal.chain), names(&cell.b().nominal.chain));
    let calib_error =
        |message: String| RunError::Calib { message, clasps: sim.records.len(), failures: sim.failures.clone() };
    let pairs =
        pairs_from_readings(&cell.a().nominal, &cell.b().nominal, &readings).map_err(|e| calib_error(e.to_string()))?;
    let truth = settings.sim.truth_base_a_from_base_b();
    let per_method: Vec<_> = Method::ALL
        .iter()
        .map(|m| {
            let r = calibrate(&pairs, &CalibOptions::with_method(*m)).map(|c| {
                let e = TruthError::of(&c.base_a_from_base_b, &truth);
                (c, e)
            });
            (*m, r)
        })
        .collect();
    let mut clasps: Vec<JointClasp> = readings
        .clasps
        .iter()
        .map(|c| JointClasp { id: c.id.clone(), q_a: c.q_a.clone(), q_b: c.q_b.clone(), torques: None })
        .collect();
    let g_a = cell.a().sim.world_from_base.rotation.inverse() * settings.sim.physics.gravity;
    let wind_up =
        settings.calibration.identify.compliance || settings.calibration.known_compliance_rad_per_nm.is_some();
    // the holding torques also carry a compliance prior into the uncertainty
    let compliance_prior = settings.calibration.prior.is_some_and(|p| p.compliance_sigma_rad_per_nm.is_some());
    if wind_up || compliance_prior {
        // as a user would: the holding torques from the URDF masses, B's gravity through the
        // base-only estimate (A's mounting is known: it is the reference)
        let first = per_method
            .iter()
            .find_map(|(m, r)| (*m == Method::Svd).then_some(r))
            .and_then(|r| r.as_ref().ok())
            .map(|(c, _)| c.base_a_from_base_b.rotation)
            .ok_or_else(|| calib_error("no base-only estimate to turn gravity into base B".into()))?;
        let q: Vec<(&[f64], &[f64])> = clasps.iter().map(|c| (c.q_a.as_slice(), c.q_b.as_slice())).collect();
        let ga = crate::kinematics::GravityModel::new(&cell.a().nominal);
        let gb = crate::kinematics::GravityModel::new(&cell.b().nominal);
        let tau = crate::kinematics::clasp_holding_torques(&ga, &gb, &q, &g_a, &first);
        for (c, t) in clasps.iter_mut().zip(tau) {
            c.torques = Some(t);
        }
    }
    let id_options = IdentifyOptions {
        params: settings.calibration.identify,
        prior: settings.calibration.prior,
        known_compliance_rad_per_nm: settings.calibration.known_compliance_rad_per_nm,
        ..IdentifyOptions::default()
    };
    let identification = identify(&clasps, &cell.a().nominal.chain, &cell.b().nominal.chain, &id_options)
        .map_err(|e| calib_error(format!("identification: {e}")))?;
    let (calibration, error) = match per_method.iter().find(|(m, _)| *m == method) {
        // the refined verdict is the identification's (the same base-only estimate when it
        // identifies nothing, with the prior's model-error term in its uncertainty)
        Some((_, Ok(_))) if method == Method::Refined => {
            let c = identification.calibration.clone();
            let e = TruthError::of(&c.base_a_from_base_b, &truth);
            (c, e)
        }
        Some((_, Ok((c, e)))) => (c.clone(), *e),
        Some((_, Err(e))) => return Err(calib_error(e.to_string())),
        None => return Err(calib_error(format!("method {method} was not run"))),
    };
    // Coordination error on held-out points: base-only (nominal chains) and identified.
    let points = held_out_points(settings);
    let g_b = cell.b().sim.world_from_base.rotation.inverse() * settings.sim.physics.gravity;
    // the truth winds the gearboxes up as the encoder model does (true masses, physical joints)
    let true_hold_a = |q: &[f64]| cell.a().true_gravity_torques(q, &g_a);
    let true_hold_b = |q: &[f64]| cell.b().true_gravity_torques(q, &g_b);
    let k_joint = settings.sim.sensors.joint_stiffness_nm_per_rad;
    fn true_robot<'a>(
        robot: &'a crate::sim::Robot,
        home: &'a [f64],
        holding_torque: &'a dyn Fn(&[f64]) -> Vec<f64>,
        joint_stiffness: f64,
    ) -> TrueRobot<'a> {
        TrueRobot {
            chain: &robot.truth.chain,
            zero_offsets: &robot.zero_offsets,
            home,
            holding_torque,
            joint_stiffness,
        }
    }
    let true_a = true_robot(cell.a(), &settings.sim.a.home, &true_hold_a, k_joint);
    let true_b = true_robot(cell.b(), &settings.sim.b.home, &true_hold_b, k_joint);
    let mut error_by_model = Vec::new();
    let mut coordination = Vec::new();
    if let Some((_, Ok((c, e)))) = per_method.iter().find(|(m, _)| *m == Method::Refined) {
        error_by_model.push((Model::BaseOnly, *e));
        let model = CellModel {
            a: &cell.a().nominal.chain,
            b: &cell.b().nominal.chain,
            base_a_from_base_b: &c.base_a_from_base_b,
            wind_a: None,
            wind_b: None,
        };
        coordination.push((Model::BaseOnly, coordination_error(model, true_a, true_b, &truth, &points)));
    }
    if !settings.calibration.identify.is_empty() || wind_up {
        let x = identification.calibration.base_a_from_base_b;
        error_by_model.push((Model::Identified, TruthError::of(&x, &truth)));
        let ca = cell.a().nominal.chain.corrected(&identification.corrections_a);
        let cb = cell.b().nominal.chain.corrected(&identification.corrections_b);
        // the identified compliance times the URDF masses' holding torques (B's gravity
        // through the identified base), as the program would predict the wind-up
        let g_b_est = x.rotation.inverse() * g_a;
        let (ka, kb) =
            (&identification.corrections_a.compliance_rad_per_nm, &identification.corrections_b.compliance_rad_per_nm);
        let wind_a =
            |q: &[f64]| -> Vec<f64> { cell.a().gravity_torques(q, &g_a).iter().zip(ka).map(|(t, c)| t * c).collect() };
        let wind_b = |q: &[f64]| -> Vec<f64> {
            cell.b().gravity_torques(q, &g_b_est).iter().zip(kb).map(|(t, c)| t * c).collect()
        };
        let model = CellModel {
            a: &ca,
            b: &cb,
            base_a_from_base_b: &x,
            wind_a: wind_up.then_some(&wind_a as WindUp<'_>),
            wind_b: wind_up.then_some(&wind_b as WindUp<'_>),
        };
        coordination.push((Model::Identified, coordination_error(model, true_a, true_b, &truth, &points)));
    }
    let true_pairs: Vec<ClaspPair> = sim
        .records
        .iter()
        .map(|r| ClaspPair::new(r.id.clone(), r.truth.probe_in_base_a, r.truth.clasp_in_base_b))
        .collect();
    let misalignment_only = calibrate(&true_pairs, &CalibOptions::with_method(method))
        .ok()
        .map(|c| TruthError::of(&c.base_a_from_base_b, &truth));
    let within_tolerance =
        error.translation_mm <= settings.tolerance_mm && error.rotation_deg <= settings.tolerance_deg;
    let owned = |robot: &crate::sim::Robot, home: &[f64], g: &nalgebra::Vector3<f64>| OwnedTrueRobot {
        chain: robot.truth.chain.clone(),
        zero_offsets: robot.zero_offsets.clone(),
        home: home.to_vec(),
        gravity: robot.true_gravity().clone(),
        gravity_in_base: *g,
        joint_stiffness: k_joint,
    };
    let pair_truth = PairTruth {
        a: owned(cell.a(), &settings.sim.a.home, &g_a),
        b: owned(cell.b(), &settings.sim.b.home, &g_b),
        base_a_from_base_b: truth,
        poses: points.clone(),
    };
    let made: Vec<(Vec<f64>, Vec<f64>)> = sim.records.iter().map(|r| (r.q_a.clone(), r.q_b.clone())).collect();
    let predicted = crate::plan::predict(&cell.a().nominal, &cell.b().nominal, plan_settings, &made);
    Ok(RunResult {
        geometry_notes: cell
            .a()
            .nominal
            .notes
            .iter()
            .chain(&cell.b().nominal.notes)
            .chain([&cell.a().geometry_note, &cell.b().geometry_note].into_iter().flatten())
            .cloned()
            .collect(),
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
        chains: (cell.a().nominal.chain.clone(), cell.b().nominal.chain.clone()),
        identification,
        error_by_model,
        coordination,
        held_out_points: points.len(),
        pair_truth,
        predicted,
    })
}

/// Passes every step and event on, and after each clasp's readings (for an observer that asks)
/// judges the calibration
/// from the clasps so far (every method, through the nominal models) against the truth: the
/// one place the running estimate meets the truth ([`Event::Judged`]).
struct Judge<'a, O: Observer> {
    inner: &'a mut O,
    truth: Isometry3<f64>,
    clasps: Vec<(String, Vec<f64>, Vec<f64>)>,
}

impl<O: Observer> Observer for Judge<'_, O> {
    fn step(&mut self, cell: &Cell) {
        self.inner.step(cell);
    }

    fn wants_judgement(&self) -> bool {
        self.inner.wants_judgement()
    }

    fn event(&mut self, cell: &Cell, event: &crate::sim::Event) {
        self.inner.event(cell, event);
        let crate::sim::Event::Read(record) = event else { return };
        if !self.inner.wants_judgement() {
            return;
        }
        self.clasps.push((record.id.clone(), record.q_a.clone(), record.q_b.clone()));
        let (a, b) = (cell.a(), cell.b());
        let fk = |chain: &crate::kinematics::Chain, q: &[f64]| {
            nalgebra::Point3::from(chain.base_from_tip(q).translation.vector)
        };
        let pairs: Vec<ClaspPair> = self
            .clasps
            .iter()
            .map(|(id, qa, qb)| ClaspPair::new(id.clone(), fk(&a.nominal.chain, qa), fk(&b.nominal.chain, qb)))
            .collect();
        let estimates = if pairs.len() >= 4 {
            Method::ALL
                .iter()
                .filter_map(|m| {
                    calibrate(&pairs, &CalibOptions::with_method(*m)).ok().map(|c| (*m, c.base_a_from_base_b))
                })
                .map(|(m, x)| (m, a.sim.world_from_base * x, TruthError::of(&x, &self.truth)))
                .collect()
        } else {
            Vec::new()
        };
        let judgement = crate::sim::Judgement {
            clasps: pairs.len(),
            nominal_points_world: pairs
                .iter()
                .map(|p| (a.sim.world_from_base * p.p_in_a, b.sim.world_from_base * p.p_in_b))
                .collect(),
            estimates,
        };
        self.inner.event(cell, &crate::sim::Event::Judged(&judgement));
    }
}
