//! Noise-free recovery: every solver returns the true transform to 1e-9 (rad and m) on
//! 1000+ random cases each, with sets of 4, 5, 12 and 1000 clasps and rotations near 180 deg.
//! 1e-9 leaves room for the rounding of f64 (1e-16) amplified by the set's conditioning
//! (drawn sets have condition numbers below ~10); a wrong formula misses it by orders.

use handclasp::calib::{
    CalibOptions, Method, OrthonormalizeRoute, calibrate, forms, nearest_rotation, preliminary_rotation,
};
use nalgebra::{Matrix3, Rotation3};

use crate::common::*;

const SIZES: [usize; 4] = [4, 5, 12, 1000];

#[test]
fn every_solver_recovers_random_transforms_exactly() {
    let mut rng = rng(20110420);
    for method in Method::ALL {
        let mut worst = (0.0f64, 0.0f64);
        for case in 0..1000 {
            let n = SIZES[case % 4];
            let truth = random_transform(&mut rng, case % 3 == 0);
            let pairs = exact_pairs(&truth, &workspace_points(&mut rng, n, 0.6));
            let cal = calibrate(&pairs, &CalibOptions::with_method(method))
                .unwrap_or_else(|e| panic!("{method} case {case} (n = {n}): {e}"));
            let (rot, trans) = forms::transform_error(&cal.base_a_from_base_b, &truth);
            worst = (worst.0.max(rot), worst.1.max(trans));
            assert!(rot < 1e-9 && trans < 1e-9, "{method} case {case} (n = {n}): rot {rot:e} rad, trans {trans:e} m");
        }
        eprintln!("{method}: worst noise-free error {:.2e} rad, {:.2e} m", worst.0, worst.1);
    }
}

#[test]
fn gan_dai_preliminary_rotation_is_exact_without_noise() {
    // Eq. 13 itself: A B^-1 (n = 4) and A B^T (B B^T)^-1 (n > 4) return the rotation unchanged.
    let mut rng = rng(13);
    for n in [4, 5, 12] {
        let truth = random_transform(&mut rng, false);
        let pairs = exact_pairs(&truth, &workspace_points(&mut rng, n, 0.6));
        let r0 = preliminary_rotation(&pairs).unwrap();
        let err = (r0 - truth.rotation.to_rotation_matrix().into_inner()).norm();
        assert!(err < 1e-12, "n = {n}: |R0 - R| = {err:e}");
    }
}

#[test]
fn nearest_rotation_routes_agree_on_perturbed_rotations() {
    // 1e-12: both routes are backward stable to ~1e-15 on a matrix within 1e-2 of a rotation.
    let mut rng = rng(2000);
    for case in 0..2000 {
        let r = if case % 5 == 0 { near_half_turn(&mut rng) } else { random_rotation(&mut rng) };
        let scale = 10f64.powf(-2.0 - 4.0 * (case as f64 / 2000.0));
        let noise = Matrix3::from_fn(|_, _| {
            scale * rand_distr::Distribution::<f64>::sample(&rand_distr::StandardNormal, &mut rng)
        });
        let m = r.to_rotation_matrix().into_inner() + noise;
        let a = nearest_rotation(&m, OrthonormalizeRoute::Quaternion);
        let b = nearest_rotation(&m, OrthonormalizeRoute::Svd);
        let d = (a.matrix() - b.matrix()).norm();
        assert!(d < 1e-12, "case {case}: routes differ by {d:e}");
        // and it is the nearest: no small rotation of it comes closer to m
        let f = (a.matrix() - m).norm();
        for axis in [nalgebra::Vector3::x(), nalgebra::Vector3::y(), nalgebra::Vector3::z()] {
            for s in [-1e-4, 1e-4] {
                let nudged = Rotation3::new(axis * s) * a;
                assert!((nudged.matrix() - m).norm() >= f - 1e-15, "case {case}: not the nearest");
            }
        }
    }
}
