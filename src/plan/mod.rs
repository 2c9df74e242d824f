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

pub mod design;
pub mod geometry;
pub mod motion;
pub mod settings;

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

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

use crate::calib::{
    JointClasp, KinematicPrior, Param, ParamKind, ParamSet, clasp_jacobian, determinable, determinable_at, parameters,
};
use crate::kinematics::{Chain, GravityModel, RobotModel, clasp_holding_torques};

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

fn tilt_draw(rng: &mut ChaCha8Rng, tilt_max: f64) -> (f64, f64) {
    if tilt_max > 0.0 {
        (rng.random_range(-tilt_max..tilt_max), rng.random_range(-tilt_max..tilt_max))
    } else {
        (0.0, 0.0)
    }
}

fn box_draw(rng: &mut ChaCha8Rng, min: &Point3<f64>, max: &Point3<f64>) -> Point3<f64> {
    Point3::new(rng.random_range(min.x..max.x), rng.random_range(min.y..max.y), rng.random_range(min.z..max.z))
}

fn plan_random(a: &Chain, b: &Chain, setup: &PlanSettings) -> Result<Vec<ClaspPlan>, PlanError> {
    let mut rng = ChaCha8Rng::seed_from_u64(setup.seed ^ 0x07A2_6E75);
    let tilt_max = setup.limits.probe_tilt_rad;
    let mut plans: Vec<ClaspPlan> = Vec::new();
    let mut seed_a = setup.a.home.clone();
    let mut seed_b = setup.b.home.clone();
    match &setup.clasps {
        ClaspTargets::Explicit(targets) => {
            if let ClaspChoice::Designed(c) = setup.design.choice {
                return Err(SettingError::new(
                    "clasps.plan",
                    format!("`{}` chooses among generated clasps: give `count` and a box", c.scene_name()),
                )
                .into());
            }
            for (i, (p, _line)) in targets.iter().enumerate() {
                let t = tilt_draw(&mut rng, tilt_max);
                let plan = plan_clasp(a, b, setup, &format!("{}", i + 1), p, t, (&seed_a, &seed_b)).map_err(|m| {
                    SettingError::new(format!("clasps.targets_m[{i}]"), format!("clasp {}: {m}", i + 1))
                })?;
                seed_a.clone_from(&plan.q_a);
                seed_b.clone_from(&plan.q_b_standoff);
                plans.push(plan);
            }
        }
        ClaspTargets::Generated { count, min, max, min_spread_m } => {
            let mut attempts = 0;
            // why drawn targets were refused, by robot: (count, first reason)
            let mut refused: [(usize, String); 2] = Default::default();
            while plans.len() < *count {
                attempts += 1;
                if attempts > 200 * count {
                    let why: Vec<String> = ["A", "B"]
                        .iter()
                        .zip(&refused)
                        .filter(|(_, (n, _))| *n > 0)
                        .map(|(who, (n, first))| format!("{n} refused for robot {who} (first: {first})"))
                        .collect();
                    // the box is the scene's choice: name it, unless B's aim through the guess is to blame
                    return Err(SettingError::new(
                        "clasps.box_min_m",
                        format!(
                            "only {} of {count} targets drawn in the box [clasps.box_min_m, clasps.box_max_m] are \
                                 reachable by both arms with margin, after {} draws: {}",
                            plans.len(),
                            attempts - 1,
                            if why.is_empty() {
                                "all too close to each other (clasps.min_spread_m)".to_string()
                            } else {
                                why.join("; ")
                            }
                        ),
                    )
                    .into());
                }
                let p = box_draw(&mut rng, min, max);
                let t = tilt_draw(&mut rng, tilt_max);
                if plans.iter().any(|q| (q.target_in_a - p).norm() < *min_spread_m) {
                    continue;
                }
                let id = format!("{}", plans.len() + 1);
                match plan_clasp(a, b, setup, &id, &p, t, (&setup.a.home, &setup.b.home)) {
                    Ok(plan) => plans.push(plan),
                    Err(why) => {
                        let k = usize::from(why.robot == "B");
                        if refused[k].0 == 0 {
                            refused[k].1 = format!("target {:.3?} m: {why}", [p.x, p.y, p.z]);
                        }
                        refused[k].0 += 1;
                    }
                }
            }
            // generated targets have no order of their own: visit them on a short tour
            plans = tour(plans, a, b, setup);
            for (k, p) in plans.iter_mut().enumerate() {
                p.id = format!("{}", k + 1);
            }
        }
    }
    Ok(plans)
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

/// A candidate clasp that both robots reach and B's moves to it keep clear.
#[derive(Debug, Clone)]
pub struct Candidate {
    /// Its motion plan.
    pub plan: ClaspPlan,
    /// The smallest distance between the robots on B's moves to it and back (m).
    pub clearance_m: f64,
}

/// The candidates of a designed plan.
#[derive(Debug, Clone, Default)]
pub struct Pool {
    /// The counts (`replaced` stays 0 here).
    pub counts: PoolStats,
    /// The feasible candidates.
    pub kept: Vec<Candidate>,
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

/// Counts of the candidate pool.
#[derive(Debug, Clone, Default, PartialEq, Eq, serde::Serialize)]
pub struct PoolStats {
    /// Drawn.
    pub drawn: usize,
    /// Unreachable with margins.
    pub unreachable: usize,
    /// The unreachable ones by reason, most frequent first.
    pub unreachable_by: Vec<(String, usize)>,
    /// Rejected for B's moves' clearance.
    pub collision: usize,
    /// Kept.
    pub kept: usize,
    /// Replaced after selection because A's move to them would collide.
    pub replaced: usize,
}

/// Samples of a joint move for collision checks: every 2 cm of the fastest joint's travel at
/// the flange's reach, at least 4.
fn samples(from: &[f64], to: &[f64]) -> usize {
    let travel = from.iter().zip(to).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    ((travel / 0.02).ceil() as usize).clamp(4, 200)
}

/// The least clearance on B's moves to the clasp and back, A at its clasp pose.
fn b_path_clearance(geometry: &CellGeometry, plan: &ClaspPlan, horizon: f64) -> Clearance {
    let n = samples(&plan.q_b_far, &plan.q_b_standoff);
    let mut configs: Vec<Vec<f64>> = (0..=n)
        .map(|k| {
            let u = k as f64 / n as f64;
            plan.q_b_far.iter().zip(&plan.q_b_standoff).map(|(a, b)| a + u * (b - a)).collect()
        })
        .collect();
    configs.extend(plan.approach.iter().cloned());
    geometry.least(configs.iter().map(|qb| (plan.q_a.as_slice(), qb.as_slice())), horizon)
}

/// The least clearance while A moves to `to` and B moves between far stand-offs as the
/// testbed runs them (together, or A first with B at home and then B).
fn transition_clearance(
    geometry: &CellGeometry,
    setup: &PlanSettings,
    chains: (&Chain, &Chain),
    from: (&[f64], &[f64]),
    to: &ClaspPlan,
    horizon: f64,
) -> Clearance {
    let speed = setup.motion.speed_scale;
    let sampled = |ta: &Trajectory, tb: &Trajectory| -> Vec<(Vec<f64>, Vec<f64>)> {
        let duration = ta.duration.max(tb.duration);
        let n = samples(&ta.from, &ta.to).max(samples(&tb.from, &tb.to));
        (0..=n)
            .map(|k| {
                let t = duration * k as f64 / n as f64;
                (ta.at(t.min(ta.duration)).0, tb.at(t.min(tb.duration)).0)
            })
            .collect()
    };
    let configs = if setup.motion.concurrent_moves {
        sampled(&joint_move(from.0, &to.q_a, chains.0, speed), &joint_move(from.1, &to.q_b_far, chains.1, speed))
    } else {
        let home = &setup.b.home;
        let mut c = sampled(&joint_move(from.0, &to.q_a, chains.0, speed), &joint_move(home, home, chains.1, speed));
        c.extend(sampled(
            &joint_move(&to.q_a, &to.q_a, chains.0, speed),
            &joint_move(home, &to.q_b_far, chains.1, speed),
        ));
        c
    };
    geometry.least(configs.iter().map(|(a, b)| (a.as_slice(), b.as_slice())), horizon)
}

/// Draws `settings.candidates` clasps in the scene's box and keeps the feasible ones, on every
/// core; `progress(done, total)` is called from this thread as they finish.
pub fn candidates(
    models: (&RobotModel, &RobotModel),
    setup: &PlanSettings,
    settings: &DesignSettings,
    geometry: &CellGeometry,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Pool, PlanError> {
    let ClaspTargets::Generated { min, max, .. } = &setup.clasps else {
        return Err(SettingError::new(
            "clasps.count",
            "a designed plan chooses among generated clasps: give `count` and a box",
        )
        .into());
    };
    let mut rng = ChaCha8Rng::seed_from_u64(setup.seed ^ 0x9_1A5C);
    let draws: Vec<(Point3<f64>, (f64, f64))> = (0..settings.candidates)
        .map(|_| {
            let p = box_draw(&mut rng, min, max);
            (p, tilt_draw(&mut rng, setup.limits.probe_tilt_rad))
        })
        .collect();
    let (a, b) = (&models.0.chain, &models.1.chain);
    let horizon = settings.clearance_m;
    let done = AtomicUsize::new(0);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 8);
    // Err(Some(why)): unreachable; Err(None): too near A
    type Outcome = Result<Candidate, Option<String>>;
    let judge = |k: usize| -> Outcome {
        let (p, t) = &draws[k];
        let out = match plan_clasp(a, b, setup, &format!("c{}", k + 1), p, *t, (&setup.a.home, &setup.b.home)) {
            // the reason without its figures: "robot B: the far stand-off pose is within the joint-limit margin"
            Err(why) => Err(Some(format!("robot {}: {}", why.robot, why.reason))),
            Ok(plan) => {
                let c = b_path_clearance(geometry, &plan, horizon);
                if c.keeps(settings.clearance_m) {
                    Ok(Candidate { plan, clearance_m: c.distance_m })
                } else {
                    Err(None)
                }
            }
        };
        done.fetch_add(1, Ordering::Relaxed);
        out
    };
    let n = draws.len();
    let mut outcomes: Vec<Option<Outcome>> = vec![None; n];
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let judge = &judge;
                s.spawn(move || (w..n).step_by(threads).map(|k| (k, judge(k))).collect::<Vec<_>>())
            })
            .collect();
        while handles.iter().any(|h| !h.is_finished()) {
            progress(done.load(Ordering::Relaxed), n);
            std::thread::sleep(std::time::Duration::from_millis(100));
        }
        for h in handles {
            // a panic in a worker is a bug: pass it on
            for (k, o) in h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)) {
                outcomes[k] = Some(o);
            }
        }
    });
    progress(n, n);
    let mut pool = Pool { counts: PoolStats { drawn: n, ..PoolStats::default() }, ..Pool::default() };
    for o in outcomes.into_iter().flatten() {
        match o {
            Ok(c) => pool.kept.push(c),
            Err(Some(why)) => {
                let c = &mut pool.counts;
                c.unreachable += 1;
                match c.unreachable_by.iter_mut().find(|(w, _)| *w == why) {
                    Some((_, n)) => *n += 1,
                    None => c.unreachable_by.push((why, 1)),
                }
            }
            Err(None) => pool.counts.collision += 1,
        }
    }
    pool.counts.kept = pool.kept.len();
    pool.counts.unreachable_by.sort_by(|x, y| y.1.cmp(&x.1).then_with(|| x.0.cmp(&y.0)));
    Ok(pool)
}

/// The design's model: the parameters estimated and those whose prior enters as model error,
/// with their yardsticks.
struct DesignModel {
    estimated: Vec<Param>,
    unestimated: Vec<Param>,
    /// Yardstick of each estimated column (base six first).
    scale: Vec<f64>,
    /// Prior sigma of each unestimated column.
    prior_sigma: Vec<f64>,
    with_torques: bool,
    gravity: (GravityModel, GravityModel, Vector3<f64>),
    x: Isometry3<f64>,
}

/// Clasps at joint values `qs`, with both robots' holding torques when `gravity` is given.
fn joint_clasps(
    qs: &[(Vec<f64>, Vec<f64>)],
    gravity: Option<&(GravityModel, GravityModel, Vector3<f64>)>,
    x: &Isometry3<f64>,
) -> Vec<JointClasp> {
    let torques: Vec<Option<(Vec<f64>, Vec<f64>)>> = match gravity {
        Some((ga, gb, g)) => {
            let q: Vec<(&[f64], &[f64])> = qs.iter().map(|(a, b)| (a.as_slice(), b.as_slice())).collect();
            clasp_holding_torques(ga, gb, &q, g, &x.rotation).into_iter().map(Some).collect()
        }
        None => vec![None; qs.len()],
    };
    qs.iter()
        .zip(torques)
        .enumerate()
        .map(|(i, ((qa, qb), t))| JointClasp { id: format!("{i}"), q_a: qa.clone(), q_b: qb.clone(), torques: t })
        .collect()
}

impl DesignModel {
    /// The model for clasps like `pool` (joint values): the parameters of the set that the model
    /// can determine (the structural test near the pool's first clasps) and that the pool
    /// itself determines (a parameter no candidate excites would be held by the
    /// identification, and its prior then enters as model error).
    fn new(
        models: (&RobotModel, &RobotModel),
        setup: &PlanSettings,
        settings: &DesignSettings,
        pool: &[(Vec<f64>, Vec<f64>)],
    ) -> DesignModel {
        let (a, b) = (&models.0.chain, &models.1.chain);
        let x = setup.nominal_base_a_from_base_b;
        let prior = settings.prior;
        let with_torques =
            settings.identify.compliance || prior.is_some_and(|p| p.compliance_sigma_rad_per_nm.is_some());
        let g_a = setup.a.world_rotation.inverse() * setup.gravity;
        let gravity = (GravityModel::new(models.0), GravityModel::new(models.1), g_a);
        let estimated = if settings.identify.is_empty() || pool.is_empty() {
            Vec::new()
        } else {
            let clasps = joint_clasps(pool, with_torques.then_some(&gravity), &x);
            let structural = determinable(&clasps[..clasps.len().min(24)], a, b, &x, settings.identify);
            determinable_at(&clasps, a, b, &x, &structural)
        };
        let unestimated: Vec<Param> = match prior {
            None => Vec::new(),
            Some(p) => parameters(a, b, ParamSet { zero_offsets: true, link_lengths: true, compliance: with_torques })
                .into_iter()
                .filter(|q| !estimated.contains(q) && p.sigma(q.kind).is_some_and(|s| s > 0.0))
                .collect(),
        };
        let prior_sigma = unestimated.iter().map(|q| prior.and_then(|p| p.sigma(q.kind)).unwrap_or(0.0)).collect();
        let (rot, trans) = settings.tolerance;
        let mut scale = vec![rot, rot, rot, trans, trans, trans];
        for q in &estimated {
            // a parameter's yardstick: its prior sigma, else a typical magnitude
            let typical = match q.kind {
                ParamKind::ZeroOffset => 1e-4,
                ParamKind::LinkLength => 1e-4,
                ParamKind::Compliance => 1e-5,
            };
            scale.push(prior.and_then(|p| p.sigma(q.kind)).filter(|s| *s > 0.0).unwrap_or(typical));
        }
        DesignModel { estimated, unestimated, scale, prior_sigma, with_torques, gravity, x }
    }

    /// The rows of clasps at joint values `(q_a, q_b)`.
    fn rows(
        &self,
        models: (&RobotModel, &RobotModel),
        settings: &DesignSettings,
        qs: &[(Vec<f64>, Vec<f64>)],
    ) -> Vec<design::Rows> {
        let (a, b) = (&models.0.chain, &models.1.chain);
        let clasps = joint_clasps(qs, self.with_torques.then_some(&self.gravity), &self.x);
        let mut params = self.estimated.clone();
        params.extend(self.unestimated.iter().copied());
        let jac = clasp_jacobian(&clasps, a, b, &self.x, &params);
        let (p, u) = (6 + self.estimated.len(), self.unestimated.len());
        let r = self.x.rotation.to_rotation_matrix().into_inner();
        let sq = settings.encoder_sigma_rad * settings.encoder_sigma_rad;
        let s2 = Matrix3::from_diagonal(&settings.clasp_sigma_m.component_mul(&settings.clasp_sigma_m));
        clasps
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let j = nalgebra::DMatrix::from_fn(3, p, |row, col| jac[(3 * i + row, col)] * self.scale[col]);
                let ju =
                    nalgebra::DMatrix::from_fn(3, u, |row, col| jac[(3 * i + row, p + col)] * self.prior_sigma[col]);
                let ja = a.jacobian(&c.q_a).rows(0, 3).into_owned();
                let jb = b.jacobian(&c.q_b).rows(0, 3).into_owned();
                let q = r * b.base_from_tip(&c.q_b).rotation.to_rotation_matrix().into_inner();
                let noise = q * s2 * q.transpose()
                    + (&ja * ja.transpose()) * sq
                    + r * (&jb * jb.transpose()) * r.transpose() * sq;
                let jc =
                    nalgebra::DMatrix::from_fn(3, 3, |row, col| q[(row, col)] * settings.clasp_offset_sigma_m[col]);
                design::Rows { j, ju, jc, noise }
            })
            .collect()
    }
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
