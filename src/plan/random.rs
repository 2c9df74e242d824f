//! Clasps at random: explicit targets planned in order, or targets drawn uniformly in the
//! box (the scene's probe tilt), an unreachable draw redrawn, visited on a short tour.

use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::PlanError;
use super::motion::{ClaspPlan, plan_clasp, tour};
use super::settings::{ClaspChoice, ClaspTargets, PlanSettings, SettingError};
use crate::kinematics::Chain;

pub(super) fn tilt_draw(rng: &mut ChaCha8Rng, tilt_max: f64) -> (f64, f64) {
    if tilt_max > 0.0 {
        (rng.random_range(-tilt_max..tilt_max), rng.random_range(-tilt_max..tilt_max))
    } else {
        (0.0, 0.0)
    }
}

pub(super) fn box_draw(rng: &mut ChaCha8Rng, min: &Point3<f64>, max: &Point3<f64>) -> Point3<f64> {
    Point3::new(rng.random_range(min.x..max.x), rng.random_range(min.y..max.y), rng.random_range(min.z..max.z))
}

pub(super) fn plan_random(a: &Chain, b: &Chain, setup: &PlanSettings) -> Result<Vec<ClaspPlan>, PlanError> {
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
