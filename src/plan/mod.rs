//! Clasp planning on the nominal models only, without physics: the motion plan of each clasp
//! ([`motion`]), the cell's collision geometry ([`geometry`]) and the choice of the clasps
//! themselves, at random in the scene's box or designed for accuracy ([`design`]).
//!
//! A designed plan draws candidates in the box (uniform, the scene's probe tilt), keeps those
//! both robots reach with the scene's margins from joint limits and singularities and whose
//! B moves (far stand-off, stand-off, approach, and back) keep `clasps.clearance_mm` from A
//! with the probe in place, then selects N by the criterion, orders them on a short tour and
//! checks A's moves between them (with B's concurrent move between far stand-offs, as the
//! testbed runs them); a clasp whose arrival collides is replaced.

mod candidates;
pub mod design;
pub mod geometry;
mod model;
pub mod motion;
mod random;
pub mod settings;

use nalgebra::Vector3;

pub use design::{Criterion, Prediction, Sigma};
pub use geometry::{CellGeometry, Clearance, RobotGeometry, SEATED_STROKE_TOLERANCE_M, seated_stroke_m};
pub use motion::{
    BPlan, ClaspPlan, Reason, Trajectory, Unreachable, joint_move, min_singular_value, plan_b, plan_clasp, probe_pose,
    smoothstep, tour,
};
pub use settings::{
    ClaspChoice, ClaspTargets, DEFAULT_CLASP_OFFSET_SIGMA_MM, DEFAULT_CLASP_SIGMA_MM, DEFAULT_CLEARANCE_MM,
    DEFAULT_PLAN_CANDIDATES, DesignSpec, PlanMotion, PlanRobot, PlanSettings, SettingError, TargetLimits,
};

use crate::calib::{KinematicPrior, ParamSet};
use crate::kinematics::RobotModel;
use candidates::transition_clearance;
pub use candidates::{Candidate, Pool, PoolStats, candidates};
use model::DesignModel;
use random::plan_random;

/// Why no plan.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The settings ask for what cannot be planned (the error names the field).
    #[error(transparent)]
    Setting(#[from] SettingError),
    /// A robot's collision shapes cannot be loaded.
    #[error("robot {robot}: {source}")]
    Shapes {
        /// Robot label.
        robot: String,
        /// The shape, and why.
        source: crate::geometry::GeometryError,
    },
    /// A robot's collision geometry cannot be checked.
    #[error("robot {robot}: link `{link}`: {message}")]
    Geometry {
        /// Robot label.
        robot: String,
        /// Link.
        link: String,
        /// What is wrong.
        message: String,
    },
    /// Clasps already made (`plan --after`) that do not fit the models.
    #[error("{0}")]
    Made(String),
    /// Fewer clasps than the calibration needs.
    #[error("{planned} planned and {made} made: the calibration needs at least {needed} clasps")]
    TooFew {
        /// Asked to plan.
        planned: usize,
        /// Already made.
        made: usize,
        /// Needed.
        needed: usize,
    },
}

/// Plans every clasp of the scene: explicit targets (an unreachable one is an error naming
/// its line), generated at random in the box (an unreachable draw is redrawn), or designed
/// (`clasps.plan`).
pub fn plan_all(a: &RobotModel, b: &RobotModel, setup: &PlanSettings) -> Result<Vec<ClaspPlan>, PlanError> {
    match (&setup.clasps, setup.design.choice) {
        (ClaspTargets::Generated { count, .. }, ClaspChoice::Designed(criterion)) => {
            let settings = DesignSettings::from_settings(setup, criterion, *count);
            Ok(design_clasps(a, b, setup, &settings, &[], &mut |_, _| {})?.plans)
        }
        _ => plan_random(&a.chain, &b.chain, setup),
    }
}

/// What a designed plan needs, from the scene and the command line.
#[derive(Debug, Clone)]
pub struct DesignSettings {
    /// The criterion.
    pub criterion: Criterion,
    /// Clasps to choose (with `until`: the most to add).
    pub count: usize,
    /// Candidates to draw.
    pub candidates: usize,
    /// Kinematic parameters the calibration will estimate beside the base (the design's model).
    pub identify: ParamSet,
    /// The prior of the parameters not estimated (the model-error term).
    pub prior: Option<KinematicPrior>,
    /// Misalignment 1-sigma along B's clasp axes (m), random from clasp to clasp.
    pub clasp_sigma_m: Vector3<f64>,
    /// 1-sigma of a constant offset of the clasp centre along B's clasp axes (m).
    pub clasp_offset_sigma_m: Vector3<f64>,
    /// Encoder 1-sigma (rad), noise and quantisation.
    pub encoder_sigma_rad: f64,
    /// Clearance kept between the robots on every move (m).
    pub clearance_m: f64,
    /// The yardsticks of the base: rotation (rad) and translation (m) tolerances.
    pub tolerance: (f64, f64),
    /// Add clasps one at a time until the predicted 1-sigma (translation mm, rotation deg,
    /// root sums of squares with the model error) meets this.
    pub until: Option<(f64, f64)>,
}

impl DesignSettings {
    /// The plan settings' design for `count` clasps by `criterion`.
    pub fn from_settings(setup: &PlanSettings, criterion: Criterion, count: usize) -> DesignSettings {
        DesignSettings {
            criterion,
            count,
            candidates: setup.design.candidates,
            identify: setup.identify,
            prior: setup.prior,
            clasp_sigma_m: setup.design.clasp_sigma_m,
            clasp_offset_sigma_m: setup.design.clasp_offset_sigma_m,
            encoder_sigma_rad: setup.encoder_sigma_rad,
            clearance_m: setup.design.clearance_m,
            tolerance: setup.tolerance,
            until: None,
        }
    }
}

/// A designed plan and what it predicts.
#[derive(Debug, Clone)]
pub struct Design {
    /// The clasps, in the order to make them.
    pub plans: Vec<ClaspPlan>,
    /// Predicted covariance of the base transform with all of them (and those already made).
    pub prediction: Prediction,
    /// The prediction after each added clasp (in the order chosen, with `until`).
    pub progression: Vec<(usize, Sigma)>,
    /// The criterion's value in yardsticks.
    pub score: f64,
    /// The parameters estimated beside the base.
    pub estimated: Vec<String>,
    /// Candidate statistics.
    pub pool: PoolStats,
    /// Whether `until`'s target was met (`None` without one).
    pub target_met: Option<bool>,
}

/// The predicted covariance of the base transform from clasps at joint values `qs` (a plan's
/// targets, or readings), by the design's model of the scene: what `plan` prints, for any set.
pub fn predict(
    a: &RobotModel,
    b: &RobotModel,
    setup: &PlanSettings,
    qs: &[(Vec<f64>, Vec<f64>)],
) -> Option<Prediction> {
    let settings = DesignSettings::from_settings(setup, Criterion::D, qs.len());
    let model = DesignModel::new((a, b), setup, &settings, qs);
    let mut sums = design::Sums::new(6 + model.estimated.len(), model.unestimated.len());
    for r in model.rows((a, b), &settings, qs) {
        sums.add(&r);
    }
    let parts = sums.covariance(0.0)?;
    Some(Prediction::from_design(&parts, &model.scale))
}

/// Designs the clasps: candidates, selection by the criterion from those already `made`
/// (joint values of clasps done, for `--after`), the tour, and A's moves between them checked.
/// `settings.until` adds clasps one at a time until the prediction meets it (at most
/// `settings.count`).
pub fn design_clasps(
    a: &RobotModel,
    b: &RobotModel,
    setup: &PlanSettings,
    settings: &DesignSettings,
    made: &[(Vec<f64>, Vec<f64>)],
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Design, PlanError> {
    for (i, (qa, qb)) in made.iter().enumerate() {
        a.chain
            .check_q(qa)
            .and_then(|_| b.chain.check_q(qb))
            .map_err(|e| PlanError::Made(format!("clasp {}: {e}", i + 1)))?;
    }
    let geometry = CellGeometry::new(
        RobotGeometry::new("A", a, &setup.packages, setup.a.collision)?,
        RobotGeometry::new("B", b, &setup.packages, setup.b.collision)?,
        setup.nominal_base_a_from_base_b,
        setup.finger_open_m,
    );
    let pool = candidates((a, b), setup, settings, &geometry, progress)?;
    let min_spread = match &setup.clasps {
        ClaspTargets::Generated { min_spread_m, .. } => *min_spread_m,
        ClaspTargets::Explicit(_) => 0.0,
    };
    let needed = if settings.until.is_some() { 1 } else { settings.count };
    if pool.kept.len() < needed {
        return Err(SettingError::new(
                "clasps.count",
                format!(
                    "only {} of {} candidate clasps in the box are feasible ({} unreachable with the margins, {} too near A on B's moves): {needed} needed",
                    pool.counts.kept,
                    pool.counts.drawn,
                    pool.counts.unreachable,
                    pool.counts.collision
                ),
            )
            .into());
    }
    let qs: Vec<(Vec<f64>, Vec<f64>)> =
        pool.kept.iter().map(|c| (c.plan.q_a.clone(), c.plan.q_b_clasp().to_vec())).collect();
    let model = DesignModel::new((a, b), setup, settings, &qs);
    let rows = model.rows((a, b), settings, &qs);
    let made_rows = model.rows((a, b), settings, made);
    let (p, u) = (6 + model.estimated.len(), model.unestimated.len());
    let mut made_sums = design::Sums::new(p, u);
    for r in &made_rows {
        made_sums.add(r);
    }
    // what the calibration will need: 4 clasps for the base, more to identify parameters
    let min_clasps = 4.max((6 + model.estimated.len() + 1).div_ceil(3));
    if settings.until.is_none() && made.len() + settings.count < min_clasps {
        return Err(PlanError::TooFew { planned: settings.count, made: made.len(), needed: min_clasps });
    }
    let apart =
        |i: usize, j: usize| (pool.kept[i].plan.target_in_a - pool.kept[j].plan.target_in_a).norm() >= min_spread;
    let mut excluded: Vec<usize> = Vec::new();
    let mut replaced = 0;
    let chains = (&a.chain, &b.chain);
    let ridge = design::ridge_for(&rows);
    loop {
        let allowed = |i: usize, j: usize| apart(i, j) && !excluded.contains(&i) && !excluded.contains(&j);
        let n_max = settings.count;
        // (i, i): whether i may be chosen at all
        let usable = |i: usize, j: usize| if i == j { !excluded.contains(&i) } else { allowed(i, j) };
        let mut chosen = design::select(&rows, &made_sums, n_max, settings.criterion, &usable);
        chosen.retain(|k| !excluded.contains(k));
        // with a target: the shortest prefix of the greedy order that meets it
        let mut progression = Vec::new();
        let mut target_met = None;
        if let Some((t_mm, r_deg)) = settings.until {
            let mut sums = made_sums.clone();
            let mut greedy = Vec::new();
            target_met = Some(false);
            // a greedy order of the chosen set: each next clasp the best addition
            let mut left = chosen.clone();
            while !left.is_empty() {
                let (m, _) = left
                    .iter()
                    .enumerate()
                    .map(|(m, &k)| {
                        let mut s = sums.clone();
                        s.add(&rows[k]);
                        (m, s.score(settings.criterion, ridge))
                    })
                    .min_by(|x, y| x.1.total_cmp(&y.1))
                    .unwrap_or((0, 0.0));
                let k = left.remove(m);
                sums.add(&rows[k]);
                greedy.push(k);
                if let Some(parts) = sums.covariance(0.0) {
                    let s = Prediction::from_design(&parts, &model.scale).total_1sigma();
                    progression.push((made.len() + greedy.len(), s));
                    if made.len() + greedy.len() >= min_clasps
                        && s.translation_rss_mm <= t_mm
                        && s.rotation_rss_deg <= r_deg
                    {
                        target_met = Some(true);
                        break;
                    }
                }
            }
            chosen = greedy;
        }
        if chosen.len() < settings.count.min(pool.kept.len()) && settings.until.is_none() {
            return Err(SettingError::new(
                "clasps.count",
                format!(
                    "only {} feasible candidates keep clasps.min_spread_m = {} m apart: {} needed",
                    chosen.len(),
                    min_spread,
                    settings.count
                ),
            )
            .into());
        }
        let picked: Vec<ClaspPlan> = chosen.iter().map(|&k| pool.kept[k].plan.clone()).collect();
        let mut ordered = tour(picked, chains.0, chains.1, setup);
        // A's moves between them, from home
        let mut bad: Option<usize> = None;
        let (mut qa, mut qb) = (setup.a.home.clone(), setup.b.home.clone());
        for p in &ordered {
            let c = transition_clearance(&geometry, setup, chains, (&qa, &qb), p, settings.clearance_m);
            if !c.keeps(settings.clearance_m) {
                bad = pool.kept.iter().position(|k| k.plan.id == p.id);
                break;
            }
            qa.clone_from(&p.q_a);
            qb.clone_from(&p.q_b_far);
        }
        if let Some(k) = bad {
            excluded.push(k);
            replaced += 1;
            if replaced > 50 {
                return Err(SettingError::new(
                    "clasps.clearance_mm",
                    "A's moves between the chosen clasps keep colliding: 50 replaced",
                )
                .into());
            }
            continue;
        }
        for (k, p) in ordered.iter_mut().enumerate() {
            p.id = format!("{}", made.len() + k + 1);
        }
        let mut sums = made_sums.clone();
        for &k in &chosen {
            sums.add(&rows[k]);
        }
        let score = sums.score(settings.criterion, 0.0);
        let prediction = match sums.covariance(0.0) {
            Some(parts) => Prediction::from_design(&parts, &model.scale),
            None => {
                return Err(SettingError::new(
                    "clasps.count",
                    format!("{} clasps do not determine the calibration", sums.len()),
                )
                .into());
            }
        };
        let estimated = model.estimated.iter().map(|q| crate::calib::param_name(q, &a.chain, &b.chain)).collect();
        return Ok(Design {
            plans: ordered,
            prediction,
            progression,
            score,
            estimated,
            pool: PoolStats { replaced, ..pool.counts.clone() },
            target_met,
        });
    }
}
