//! Horn (1987): closed-form absolute orientation with unit quaternions.
//!
//! With weighted centroids `c_A`, `c_B` and the cross-covariance `H = sum w (a - c_A)(b - c_B)^T`,
//! the rotation maximising `sum w a'^T R b'` is the eigenvector of the largest eigenvalue of
//! Horn's symmetric 4x4 matrix `N(H)`, which is [`quaternion_gain_matrix`](super::quaternion_gain_matrix)
//! of `H` (up to the factor 1/3, which does not move eigenvectors). Then `t = c_A - R c_B`.
//! It is the least-squares (maximum-likelihood for isotropic Gaussian noise) estimate.

use nalgebra::{Isometry3, Matrix3, Translation3, Vector3};

use super::rotation::{dominant_quaternion, quaternion_gain_matrix};
use super::{CalibError, ClaspPair};

/// Weighted centroids of both point sets and their cross-covariance `sum w a' b'^T`.
pub(crate) fn centred_cross_covariance(pairs: &[ClaspPair]) -> (Vector3<f64>, Vector3<f64>, Matrix3<f64>) {
    let w_sum: f64 = pairs.iter().map(|p| p.weight).sum();
    let (sa, sb) = pairs.iter().fold((Vector3::zeros(), Vector3::zeros()), |(sa, sb), p| {
        (sa + p.weight * p.p_in_a.coords, sb + p.weight * p.p_in_b.coords)
    });
    let (ca, cb) = (sa / w_sum, sb / w_sum);
    let h = pairs
        .iter()
        .fold(Matrix3::zeros(), |h, p| h + p.weight * (p.p_in_a.coords - ca) * (p.p_in_b.coords - cb).transpose());
    (ca, cb, h)
}

/// Horn's estimate of `base_a_from_base_b` (weighted by each pair's weight).
pub fn horn(pairs: &[ClaspPair]) -> Result<Isometry3<f64>, CalibError> {
    if pairs.len() < 3 {
        return Err(CalibError::TooFewClasps { method: "horn", needed: 3, got: pairs.len() });
    }
    let (ca, cb, h) = centred_cross_covariance(pairs);
    let (q, _) = dominant_quaternion(&quaternion_gain_matrix(&h));
    let t = ca - q * cb;
    Ok(Isometry3::from_parts(Translation3::from(t), q))
}
