//! Arun, Huang & Blostein (1987) / Umeyama (1991): least-squares rotation by SVD.
//!
//! With the weighted cross-covariance `H = sum w (a - c_A)(b - c_B)^T = U S V^T`, the rotation is
//! `R = U diag(1, 1, det(U V^T)) V^T` (Umeyama's guard: without it a flat or very noisy set
//! can return a reflection), and `t = c_A - R c_B`.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use super::horn::centred_cross_covariance;
use super::rotation::polar_rotation;
use super::{CalibError, ClaspPair};

/// The SVD estimate of `base_a_from_base_b` (weighted by each pair's weight).
pub fn svd(pairs: &[ClaspPair]) -> Result<Isometry3<f64>, CalibError> {
    if pairs.len() < 3 {
        return Err(CalibError::TooFewClasps { method: "svd", needed: 3, got: pairs.len() });
    }
    let (ca, cb, h) = centred_cross_covariance(pairs);
    let r = polar_rotation(&h);
    let t = ca - r * cb;
    Ok(Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_rotation_matrix(&r)))
}
