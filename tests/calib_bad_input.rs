//! Degenerate and bad input: a typed error, never a panic or a number.

use handclasp::calib::{CalibError, CalibOptions, ClaspPair, Degeneracy, Method, Warning, calibrate};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use crate::common::*;

fn truth() -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(1.2, 0.0, 0.0), UnitQuaternion::from_euler_angles(0.0, 0.1, 2.0))
}

fn solve(pairs: &[ClaspPair], m: Method) -> Result<handclasp::calib::Calibration, CalibError> {
    calibrate(pairs, &CalibOptions::with_method(m))
}

#[test]
fn too_few_clasps() {
    let pts: Vec<_> = (0..3).map(|k| Point3::new(k as f64, (k * k) as f64, 0.5)).collect();
    let pairs = exact_pairs(&truth(), &pts);
    match solve(&pairs, Method::GanDai) {
        Err(CalibError::TooFewClasps { method: "gan-dai", needed: 4, got: 3 }) => {}
        other => panic!("{other:?}"),
    }
    // three points determine a transform exactly, with nothing left to check it: four for all
    for m in [Method::Horn, Method::Svd, Method::Refined] {
        assert!(matches!(solve(&pairs, m), Err(CalibError::TooFewClasps { needed: 4, got: 3, .. })), "{m}");
    }
}

#[test]
fn collinear_points_are_refused_by_every_method() {
    let pts: Vec<_> = (0..8).map(|k| Point3::new(0.3 + 0.05 * k as f64, 0.1 - 0.02 * k as f64, 0.4)).collect();
    let pairs = exact_pairs(&truth(), &pts);
    for m in Method::ALL {
        match solve(&pairs, m) {
            Err(CalibError::Degenerate { kind: Degeneracy::Collinear, .. }) => {}
            other => panic!("{m}: {other:?}"),
        }
    }
}

#[test]
fn a_rotated_collinear_set_in_floating_point_is_refused_not_solved() {
    // Regression: points on a line through random rotations were accepted by horn, svd and
    // refined with zero residuals and a zero uncertainty, because the spread came from the
    // scatter matrix's eigenvalues, whose square roots leave rounding near 1e-8 of the
    // largest spread (above the 1e-9 threshold). The SVD of the centred points sees 1e-16.
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for trial in 0..200 {
        let axis = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let rot = UnitQuaternion::from_scaled_axis(axis * 3.0);
        let dir = rot * Vector3::x();
        let origin = Point3::new(0.5, -0.1, 0.3);
        let pts: Vec<_> = (0..12).map(|k| origin + dir * (0.04 * k as f64 - 0.2)).collect();
        let pairs = exact_pairs(&truth(), &pts);
        for m in Method::ALL {
            match solve(&pairs, m) {
                Err(CalibError::Degenerate { kind: Degeneracy::Collinear, .. }) => {}
                other => panic!("trial {trial}, {m}: {other:?}"),
            }
        }
    }
}

#[test]
fn a_spread_below_the_noise_is_refused_as_undetermined() {
    // Points 0.5 mm off a line, measured with 1 mm noise: the rotation about the line is not
    // determined by the data; the methods refuse it instead of returning a number.
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let noise = Normal::new(0.0, 1e-3).unwrap();
    let pts: Vec<_> = (0..12)
        .map(|k| Point3::new(0.3 + 0.04 * k as f64, 0.1 + 5e-4 * (k % 2) as f64, 0.4 + 5e-4 * ((k / 2) % 2) as f64))
        .collect();
    let mut pairs = exact_pairs(&truth(), &pts);
    for p in &mut pairs {
        p.p_in_a += Vector3::new(noise.sample(&mut rng), noise.sample(&mut rng), noise.sample(&mut rng));
    }
    for m in [Method::Horn, Method::Svd, Method::Refined] {
        match solve(&pairs, m) {
            Err(CalibError::Undetermined { kind: Degeneracy::Collinear, spread_m, noise_m, .. }) => {
                assert!(spread_m <= handclasp::calib::SPREAD_OVER_NOISE * noise_m, "{m}: {spread_m} vs {noise_m}");
            }
            other => panic!("{m}: {other:?}"),
        }
    }
}

#[test]
fn coplanar_points_are_refused_by_gan_dai_only() {
    let mut rng = rng(1);
    let pts: Vec<_> = workspace_points(&mut rng, 10, 0.6).iter().map(|p| Point3::new(p.x, p.y, 0.25)).collect();
    let pairs = exact_pairs(&truth(), &pts);
    match solve(&pairs, Method::GanDai) {
        Err(CalibError::Degenerate { kind: Degeneracy::Coplanar, method: "gan-dai", .. }) => {}
        other => panic!("{other:?}"),
    }
    // Four coplanar clasps: B of eq. 13 is singular.
    assert!(matches!(
        solve(&pairs[..4], Method::GanDai),
        Err(CalibError::Degenerate { kind: Degeneracy::Coplanar, .. })
    ));
    for m in [Method::Horn, Method::Svd, Method::Refined] {
        let cal = solve(&pairs, m).unwrap();
        let (rot, trans) = handclasp::calib::forms::transform_error(&cal.base_a_from_base_b, &truth());
        assert!(rot < 1e-9 && trans < 1e-9, "{m}: a plane determines the transform ({rot:e}, {trans:e})");
    }
}

#[test]
fn coincident_points_are_refused() {
    let pairs = exact_pairs(&truth(), &[Point3::new(0.5, 0.0, 0.4); 6]);
    for m in Method::ALL {
        assert!(matches!(solve(&pairs, m), Err(CalibError::Degenerate { kind: Degeneracy::Coincident, .. })), "{m}");
    }
}

#[test]
fn nearly_flat_sets_warn_with_the_condition_number() {
    let mut rng = rng(2);
    let pts: Vec<_> = workspace_points(&mut rng, 10, 0.6)
        .iter()
        .enumerate()
        .map(|(k, p)| Point3::new(p.x, p.y, 0.25 + if k % 2 == 0 { 1e-3 } else { -1e-3 }))
        .collect();
    let cal = solve(&exact_pairs(&truth(), &pts), Method::GanDai).unwrap();
    let warned = cal
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::NearDegenerate { condition_number } if *condition_number > 100.0));
    assert!(warned, "{:?}", cal.warnings);
}

#[test]
fn nan_and_infinity_name_the_clasp_and_field() {
    let mut rng = rng(3);
    let mut pairs = exact_pairs(&truth(), &workspace_points(&mut rng, 6, 0.6));
    pairs[4].p_in_b.y = f64::NAN;
    let e = solve(&pairs, Method::Refined).unwrap_err();
    assert!(matches!(&e, CalibError::NonFinite { clasp, field: "b_y_m", .. } if clasp == "5"), "{e:?}");
    assert_eq!(e.to_string(), "clasp `5`: b_y_m is not a finite number (NaN)");
    pairs[4].p_in_b.y = 0.0;
    pairs[1].p_in_a.x = f64::INFINITY;
    assert!(matches!(solve(&pairs, Method::GanDai), Err(CalibError::NonFinite { field: "a_x_m", .. })));
}

#[test]
fn bad_weights_and_sigma_are_refused() {
    let mut rng = rng(4);
    let mut pairs = exact_pairs(&truth(), &workspace_points(&mut rng, 6, 0.6));
    pairs[2].weight = -1.0;
    assert!(matches!(solve(&pairs, Method::Svd), Err(CalibError::BadWeight { .. })));
    for p in &mut pairs {
        p.weight = 0.0;
    }
    assert!(matches!(solve(&pairs, Method::Svd), Err(CalibError::BadWeight { .. })));
    for p in &mut pairs {
        p.weight = 1.0;
    }
    let opt = CalibOptions { sigma_point_m: Some(-1.0), ..CalibOptions::default() };
    assert!(matches!(calibrate(&pairs, &opt), Err(CalibError::BadSigma(_))));
    let _ = Vector3::<f64>::zeros();
}

#[test]
fn zero_weight_clasps_are_left_out() {
    let mut rng = rng(5);
    let t = truth();
    let mut pairs = exact_pairs(&t, &workspace_points(&mut rng, 8, 0.6));
    pairs[3].p_in_a.x += 0.5; // a gross error, but its weight is zero
    pairs[3].weight = 0.0;
    for m in [Method::Horn, Method::Svd, Method::Refined] {
        let cal = solve(&pairs, m).unwrap();
        let (rot, trans) = handclasp::calib::forms::transform_error(&cal.base_a_from_base_b, &t);
        assert!(rot < 1e-9 && trans < 1e-9, "{m}: {rot:e} {trans:e}");
    }
}
