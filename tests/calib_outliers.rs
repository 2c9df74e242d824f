//! Outliers: 2 of 12 clasps displaced by 5 mm (50 sigma at sigma = 0.1 mm).
//! `refined` must flag both and land within 3 reported sigma (per axis) of the estimate it
//! makes on the same data without the displacement; the closed forms, which have no
//! defence, are measurably worse. Judged over 100 seeded trials.

use handclasp::calib::{CAUCHY_DEFAULT, CalibOptions, Loss, Method, RefineOptions, calibrate};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::common::*;

fn run(loss: Loss) {
    let mut rng = rng(5005);
    let truth =
        Isometry3::from_parts(Translation3::new(1.2, 0.1, -0.05), UnitQuaternion::from_euler_angles(0.03, 0.01, -2.2));
    let refined = CalibOptions { refine: RefineOptions { loss, ..Default::default() }, ..CalibOptions::default() };
    let mut dev_refined = Vec::new();
    let mut dev_closed = Vec::new();
    let mut false_flags = 0;
    for trial in 0..100 {
        let clean = noisy(&exact_pairs(&truth, &workspace_points(&mut rng, 12, 0.6)), 1e-4, &mut rng);
        let mut dirty = clean.clone();
        let bad = [trial % 12, (trial + 5) % 12];
        for &i in &bad {
            let dir = gauss3(&mut rng).normalize();
            dirty[i].p_in_a += 5e-3 * dir;
        }
        let reference = calibrate(&clean, &refined).unwrap();
        let robust = calibrate(&dirty, &refined).unwrap();
        for i in bad {
            assert!(
                robust.outliers.contains(&i),
                "trial {trial}: displaced clasp {i} not flagged ({:?})",
                robust.outliers
            );
        }
        false_flags += robust.outliers.iter().filter(|i| !bad.contains(i)).count();
        let (w, t) = error6(&robust.base_a_from_base_b, &reference.base_a_from_base_b);
        let cov = &reference.uncertainty.covariance;
        let err = [w.x, w.y, w.z, t.x, t.y, t.z];
        let worst = (0..6).map(|k| err[k].abs() / cov[(k, k)].sqrt()).fold(0.0, f64::max);
        assert!(worst < 3.0, "trial {trial}: refined is {worst:.2} sigma from the clean estimate");
        dev_refined.push(worst);
        for m in [Method::GanDai, Method::Horn, Method::Svd] {
            let c = calibrate(&dirty, &CalibOptions::with_method(m)).unwrap();
            let (w, t) = error6(&c.base_a_from_base_b, &reference.base_a_from_base_b);
            let err = [w.x, w.y, w.z, t.x, t.y, t.z];
            dev_closed.push((0..6).map(|k| err[k].abs() / cov[(k, k)].sqrt()).fold(0.0, f64::max));
        }
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (r, c) = (med(&mut dev_refined), med(&mut dev_closed));
    eprintln!("{loss:?}: median worst-axis deviation from clean, in sigmas: refined {r:.2}, closed forms {c:.2}");
    // A clean clasp passes the 99.9% threshold by chance, more often with the scale itself
    // estimated from 10 clasps: allow 1% of the 1000 clean clasps.
    eprintln!("{loss:?}: {false_flags} of 1000 clean clasps flagged");
    assert!(false_flags <= 10, "{false_flags} clean clasps flagged");
    assert!(c > 3.0 * r, "closed forms ({c:.2} sigma) should be clearly worse than refined ({r:.2} sigma)");
}

#[test]
fn huber_refinement_flags_displaced_clasps_and_stays_with_the_clean_estimate() {
    run(Loss::Huber(handclasp::calib::HUBER_DEFAULT));
}

#[test]
fn cauchy_refinement_flags_displaced_clasps_and_stays_with_the_clean_estimate() {
    run(Loss::Cauchy(CAUCHY_DEFAULT));
}

#[test]
fn squared_loss_is_plain_least_squares() {
    // The squared loss must land exactly on the SVD closed form (both are the LS optimum).
    let mut rng = rng(3);
    let truth =
        Isometry3::from_parts(Translation3::new(0.9, 0.0, 0.1), UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3));
    let pairs = noisy(&exact_pairs(&truth, &workspace_points(&mut rng, 12, 0.6)), 1e-3, &mut rng);
    let ls =
        CalibOptions { refine: RefineOptions { loss: Loss::Squared, ..Default::default() }, ..CalibOptions::default() };
    let a = calibrate(&pairs, &ls).unwrap().base_a_from_base_b;
    let b = calibrate(&pairs, &CalibOptions::with_method(Method::Svd)).unwrap().base_a_from_base_b;
    let (rot, trans) = handclasp::calib::forms::transform_error(&a, &b);
    assert!(rot < 1e-12 && trans < 1e-12, "{rot:e} {trans:e}");
}
