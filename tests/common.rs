//! Shared helpers: seeded random transforms, point sets and noise.

use handclasp::calib::ClaspPair;
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn gauss3(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    Vector3::new(StandardNormal.sample(rng), StandardNormal.sample(rng), StandardNormal.sample(rng))
}

/// A uniformly random rotation (normalised Gaussian quaternion).
pub fn random_rotation(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    let v: [f64; 4] = std::array::from_fn(|_| StandardNormal.sample(rng));
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(v[0], v[1], v[2], v[3]))
}

/// A random rotation whose angle is within `1e-3 .. 1e-9` rad of 180 degrees.
pub fn near_half_turn(rng: &mut ChaCha8Rng) -> UnitQuaternion<f64> {
    let axis = nalgebra::Unit::new_normalize(gauss3(rng));
    let gap = 10f64.powf(rng.random_range(-9.0..-3.0));
    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    UnitQuaternion::from_axis_angle(&axis, sign * (std::f64::consts::PI - gap))
}

pub fn random_transform(rng: &mut ChaCha8Rng, half_turn: bool) -> Isometry3<f64> {
    let q = if half_turn { near_half_turn(rng) } else { random_rotation(rng) };
    let t = Vector3::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(-0.5..0.5));
    Isometry3::from_parts(Translation3::from(t), q)
}

/// `n` points uniform in a cube of side `side` centred at (0.5, 0, 0.4) m (a robot's workspace),
/// redrawn until the set spans volume (smallest spread at least 15% of the largest).
pub fn workspace_points(rng: &mut ChaCha8Rng, n: usize, side: f64) -> Vec<Point3<f64>> {
    loop {
        let pts: Vec<Point3<f64>> = (0..n)
            .map(|_| {
                Point3::new(
                    0.5 + side * (rng.random::<f64>() - 0.5),
                    side * (rng.random::<f64>() - 0.5),
                    0.4 + side * (rng.random::<f64>() - 0.5),
                )
            })
            .collect();
        let c = handclasp::calib::Conditioning::of_points(pts.iter());
        if c.relative().1 > 0.15 {
            return pts;
        }
    }
}

/// Exact pairs: points given in base A, mapped into base B by the inverse of `truth`.
pub fn exact_pairs(truth: &Isometry3<f64>, in_a: &[Point3<f64>]) -> Vec<ClaspPair> {
    in_a.iter()
        .enumerate()
        .map(|(k, a)| ClaspPair::new(format!("{}", k + 1), *a, truth.inverse_transform_point(a)))
        .collect()
}

/// Adds independent isotropic Gaussian noise `sigma` (m, per axis) to both points of every pair.
pub fn noisy(pairs: &[ClaspPair], sigma: f64, rng: &mut ChaCha8Rng) -> Vec<ClaspPair> {
    pairs
        .iter()
        .map(|p| ClaspPair {
            p_in_a: p.p_in_a + sigma * gauss3(rng),
            p_in_b: p.p_in_b + sigma * gauss3(rng),
            ..p.clone()
        })
        .collect()
}

/// The error `(omega, dt)` of an estimate in the uncertainty module's convention:
/// `R_true = Exp(omega) R_est`, `t_true = t_est + dt`.
pub fn error6(est: &Isometry3<f64>, truth: &Isometry3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let omega = (truth.rotation * est.rotation.inverse()).scaled_axis();
    (omega, truth.translation.vector - est.translation.vector)
}
