//! Noisy data judged against the statistics it should follow.
//!
//! Setup (issue 2): isotropic Gaussian noise sigma = 0.1 mm per axis on both point sets,
//! 12 clasps spread over a 0.6 m cube, 2000 Monte Carlo trials, fixed seed.
//! * svd, horn, refined: RMSE of rotation and translation within 5% of the Cramér–Rao bound.
//!   With 2000 trials the RMSE itself is known to about 1% (its relative standard error is
//!   ~ 1/sqrt(2 * 2000 * 3)), so 5% leaves room for that and the first-order nature of the bound.
//! * reported 1-sigma intervals (sigma estimated from the residuals, the default) cover the
//!   truth 68% +- 3% per axis; the binomial standard error of a coverage is 1.04% here.
//! * gan-dai: its own first-order covariance predicts its RMSE within 5%, and it sits above
//!   the bound; the ratio is printed (README, "How good is Gan & Dai").

use handclasp::calib::{CalibOptions, Method, calibrate, cramer_rao};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::common::*;

const TRIALS: usize = 2000;
const SIGMA: f64 = 1e-4;

struct Tally {
    sq_rot: f64,
    sq_trans: f64,
    covered: [usize; 6],
    predicted_rot: f64,
    predicted_trans: f64,
}

#[test]
fn optimal_solvers_reach_the_cramer_rao_bound_and_intervals_cover() {
    let mut rng = rng(68);
    let truth = Isometry3::from_parts(
        Translation3::new(1.15, -0.32, 0.04),
        UnitQuaternion::from_euler_angles(0.02, -0.035, 2.7),
    );
    let clean = exact_pairs(&truth, &workspace_points(&mut rng, 12, 0.6));
    let crb = cramer_rao(&clean, &truth, SIGMA * std::f64::consts::SQRT_2);
    let crb_rot = (0..3).map(|k| crb[(k, k)]).sum::<f64>().sqrt();
    let crb_trans = (3..6).map(|k| crb[(k, k)]).sum::<f64>().sqrt();

    let mut tallies: Vec<Tally> = Method::ALL
        .iter()
        .map(|_| Tally { sq_rot: 0.0, sq_trans: 0.0, covered: [0; 6], predicted_rot: 0.0, predicted_trans: 0.0 })
        .collect();
    for _ in 0..TRIALS {
        let pairs = noisy(&clean, SIGMA, &mut rng);
        for (m, tally) in Method::ALL.iter().zip(&mut tallies) {
            let cal = calibrate(&pairs, &CalibOptions::with_method(*m)).unwrap();
            let (w, t) = error6(&cal.base_a_from_base_b, &truth);
            tally.sq_rot += w.norm_squared();
            tally.sq_trans += t.norm_squared();
            let cov = &cal.uncertainty.covariance;
            let err = [w.x, w.y, w.z, t.x, t.y, t.z];
            for k in 0..6 {
                if err[k].abs() <= cov[(k, k)].sqrt() {
                    tally.covered[k] += 1;
                }
            }
            tally.predicted_rot += (0..3).map(|k| cov[(k, k)]).sum::<f64>();
            tally.predicted_trans += (3..6).map(|k| cov[(k, k)]).sum::<f64>();
        }
    }
    eprintln!(
        "CRB: rotation {:.5} deg, translation {:.4} mm (rms over axes x sqrt 3)",
        crb_rot.to_degrees(),
        crb_trans * 1e3
    );
    for (m, t) in Method::ALL.iter().zip(&tallies) {
        let n = TRIALS as f64;
        let rmse_rot = (t.sq_rot / n).sqrt();
        let rmse_trans = (t.sq_trans / n).sqrt();
        let pred_rot = (t.predicted_rot / n).sqrt();
        let pred_trans = (t.predicted_trans / n).sqrt();
        let cover: Vec<f64> = t.covered.iter().map(|&c| c as f64 / n).collect();
        eprintln!(
            "{m:>8}: RMSE rot {:.5} deg ({:.3} x CRB), trans {:.4} mm ({:.3} x CRB); predicted {:.3} / {:.3} of RMSE; coverage {:?}",
            rmse_rot.to_degrees(),
            rmse_rot / crb_rot,
            rmse_trans * 1e3,
            rmse_trans / crb_trans,
            pred_rot / rmse_rot,
            pred_trans / rmse_trans,
            cover.iter().map(|c| (c * 1000.0).round() / 10.0).collect::<Vec<_>>()
        );
        for (k, c) in cover.iter().enumerate() {
            assert!((c - 0.6827).abs() < 0.03, "{m}: coverage of parameter {k} is {c:.3}");
        }
        if *m == Method::GanDai {
            assert!(rmse_rot > crb_rot && rmse_trans > crb_trans, "gan-dai cannot beat the bound");
            assert!(
                (pred_rot / rmse_rot - 1.0).abs() < 0.05,
                "gan-dai predicted rotation sigma off: {}",
                pred_rot / rmse_rot
            );
            assert!((pred_trans / rmse_trans - 1.0).abs() < 0.05, "gan-dai predicted translation sigma off");
        } else {
            assert!((rmse_rot / crb_rot - 1.0).abs() < 0.05, "{m}: rotation RMSE / CRB = {}", rmse_rot / crb_rot);
            assert!(
                (rmse_trans / crb_trans - 1.0).abs() < 0.05,
                "{m}: translation RMSE / CRB = {}",
                rmse_trans / crb_trans
            );
        }
    }
}

#[test]
fn given_sigma_is_used_and_scales_the_uncertainty() {
    let mut rng = rng(7);
    let truth =
        Isometry3::from_parts(Translation3::new(1.0, 0.2, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0));
    let pairs = noisy(&exact_pairs(&truth, &workspace_points(&mut rng, 12, 0.6)), SIGMA, &mut rng);
    let one = calibrate(&pairs, &CalibOptions { sigma_point_m: Some(1e-4), ..CalibOptions::with_method(Method::Svd) })
        .unwrap();
    let two = calibrate(&pairs, &CalibOptions { sigma_point_m: Some(2e-4), ..CalibOptions::with_method(Method::Svd) })
        .unwrap();
    assert!(!one.uncertainty.sigma_estimated);
    for k in 0..3 {
        let r = two.uncertainty.translation_mm_1sigma()[k] / one.uncertainty.translation_mm_1sigma()[k];
        assert!((r - 2.0).abs() < 1e-12, "1-sigma must scale with the given sigma: {r}");
    }
    // for the least-squares estimators with unit weights the covariance is the bound itself
    let d = (one.uncertainty.covariance - one.uncertainty.crb).norm() / one.uncertainty.crb.norm();
    assert!(d < 1e-9, "svd covariance differs from the CRB by {d:e}");
    let _ = Vector3::<f64>::zeros();
}
