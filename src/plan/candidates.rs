//! A designed plan's candidates: drawn in the box, kept where both robots reach them and B's
//! moves keep the clearance from A (on every core), and the clearance of A's moves between
//! chosen clasps.

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::Point3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::geometry::{CellGeometry, Clearance};
use super::motion::{ClaspPlan, Trajectory, joint_move, plan_clasp};
use super::random::{box_draw, tilt_draw};
use super::settings::{ClaspTargets, PlanSettings, SettingError};
use super::{DesignSettings, PlanError};
use crate::kinematics::{Chain, RobotModel};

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
pub(super) fn samples(from: &[f64], to: &[f64]) -> usize {
    let travel = from.iter().zip(to).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    ((travel / 0.02).ceil() as usize).clamp(4, 200)
}

/// The least clearance on B's moves to the clasp and back, A at its clasp pose.
pub(super) fn b_path_clearance(geometry: &CellGeometry, plan: &ClaspPlan, horizon: f64) -> Clearance {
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
pub(super) fn transition_clearance(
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
