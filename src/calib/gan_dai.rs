//! Gan & Dai (2011): difference vectors, a preliminary rotation, Frobenius orthonormalisation.
//!
//! For clasps k = 1..N the same physical point is `p_k^A` in base A and `p_k^B` in base B,
//! with `p_k^A = R p_k^B + T` (eq. 8). Subtracting clasp k from clasp 1 removes `T`:
//! `p_1^A - p_k^A = R (p_1^B - p_k^B)`. Stacking the N - 1 differences as columns gives eq. 13,
//!
//! ```text
//! A = R B,   A = [p_1^A - p_2^A, ..., p_1^A - p_N^A],   B = [p_1^B - p_2^B, ..., p_1^B - p_N^B]   (3 x (N-1))
//! ```
//!
//! * N = 4: `B` is square and invertible when the four points are not coplanar, so `R0 = A B^-1`.
//! * N > 4: the least-squares solution `R0 = A B^T (B B^T)^-1` (B has full row rank for
//!   non-coplanar points).
//!
//! Under noise `R0` is not orthonormal. The paper takes the rotation nearest to `R0` in the
//! Frobenius norm: with a unit quaternion `q`, `min ||R(q) - R0||_F` is `max q^T K(R0) q`
//! subject to `q^T q = 1`; the Lagrange condition `K q = lambda q` makes `q` the eigenvector
//! of the largest eigenvalue of Bar-Itzhack's symmetric 4x4 `K(R0)`
//! ([`quaternion_gain_matrix`](super::quaternion_gain_matrix)). Finally `T = mean_k (p_k^A - R p_k^B)`.
//!
//! The method is not the maximum-likelihood estimator: clasp 1 enters every column of `A`
//! and `B`, so its noise is counted N - 1 times, and the fit of `R0` ignores the noise in
//! `B` (errors in variables). The uncertainty module propagates exactly this estimator's
//! noise, and the tests measure how far it sits above the Cramér–Rao bound.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::rotation::{OrthonormalizeRoute, nearest_rotation};
use super::{CalibError, ClaspPair, Degeneracy};

/// The preliminary, non-orthonormal rotation `R0` of eq. 13 (refused with the reason when `B B^T`
/// is singular: collinear or coplanar clasps).
///
/// Weights are not used: the paper has none.
pub fn preliminary_rotation(pairs: &[ClaspPair]) -> Result<Matrix3<f64>, CalibError> {
    if pairs.len() < 4 {
        return Err(CalibError::TooFewClasps { method: "gan-dai", needed: 4, got: pairs.len() });
    }
    let (a1, b1) = (pairs[0].p_in_a, pairs[0].p_in_b);
    let singular = |bbt: &Matrix3<f64>| {
        let sv = bbt.symmetric_eigenvalues().map(|v| v.max(0.0).sqrt());
        let mut s = [sv[0], sv[1], sv[2]];
        s.sort_by(|a, b| b.total_cmp(a));
        let n = (pairs.len() - 1) as f64;
        CalibError::Degenerate {
            kind: if s[1] <= super::problem::DEGENERATE_RELATIVE * s[0] {
                Degeneracy::Collinear
            } else {
                Degeneracy::Coplanar
            },
            method: "gan-dai",
            singular_values_m: s.map(|v| v / n.sqrt()),
            relative: if s[0] > 0.0 { s[2] / s[0] } else { 0.0 },
        }
    };
    if pairs.len() == 4 {
        let col = |k: usize| (a1 - pairs[k].p_in_a, b1 - pairs[k].p_in_b);
        let (da, db): (Vec<_>, Vec<_>) = (1..4).map(col).unzip();
        let a = Matrix3::from_columns(&da);
        let b = Matrix3::from_columns(&db);
        let bbt = b * b.transpose();
        if !well_conditioned(&bbt) {
            return Err(singular(&bbt));
        }
        let b_inv = b.try_inverse().ok_or_else(|| singular(&bbt))?;
        return Ok(a * b_inv);
    }
    let mut abt = Matrix3::zeros();
    let mut bbt = Matrix3::zeros();
    for p in &pairs[1..] {
        let da: Vector3<f64> = a1 - p.p_in_a;
        let db: Vector3<f64> = b1 - p.p_in_b;
        abt += da * db.transpose();
        bbt += db * db.transpose();
    }
    if !well_conditioned(&bbt) {
        return Err(singular(&bbt));
    }
    let inv = bbt.try_inverse().ok_or_else(|| singular(&bbt))?;
    Ok(abt * inv)
}

/// `B B^T` is positive definite with a usable condition (eigenvalues are squared singular values).
fn well_conditioned(bbt: &Matrix3<f64>) -> bool {
    let ev = bbt.symmetric_eigenvalues();
    let max = ev.max();
    let min = ev.min();
    let rel = super::problem::DEGENERATE_RELATIVE;
    max > 0.0 && min > rel * rel * max
}

/// Gan & Dai's estimate of `base_a_from_base_b`.
///
/// # Example
/// ```
/// use handclasp::calib::{gan_dai, ClaspPair};
/// use nalgebra::{Isometry3, Point3, Vector3};
/// let truth = Isometry3::new(Vector3::new(1.2, -0.1, 0.05), Vector3::new(0.0, 0.02, 2.6));
/// let pts = [[0.5, 0.1, 0.2], [0.7, -0.2, 0.3], [0.4, 0.3, 0.6], [0.6, 0.0, 0.1], [0.5, -0.3, 0.5]];
/// let pairs: Vec<_> = pts.iter().enumerate().map(|(k, p)| {
///     let in_a = Point3::new(p[0], p[1], p[2]);
///     ClaspPair::new(k.to_string(), in_a, truth.inverse_transform_point(&in_a))
/// }).collect();
/// let est = gan_dai(&pairs).unwrap();
/// approx::assert_relative_eq!(est.to_homogeneous(), truth.to_homogeneous(), epsilon = 1e-12);
/// ```
pub fn gan_dai(pairs: &[ClaspPair]) -> Result<Isometry3<f64>, CalibError> {
    let r0 = preliminary_rotation(pairs)?;
    let r = nearest_rotation(&r0, OrthonormalizeRoute::Quaternion);
    let n = pairs.len() as f64;
    let t = pairs.iter().fold(Vector3::zeros(), |s, p| s + (p.p_in_a.coords - r * p.p_in_b.coords)) / n;
    Ok(Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_rotation_matrix(&r)))
}
