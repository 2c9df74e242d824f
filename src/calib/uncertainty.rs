//! First-order uncertainty of each estimator and the Cramér–Rao bound.
//!
//! Noise model: every measured clasp point, in base A and in base B, carries independent
//! isotropic Gaussian noise of standard deviation `sigma` per axis (divided by `sqrt(u_i)`
//! for a user weight `u_i`). The residual of a pair `p^A - R p^B - t` then has covariance
//! `sigma_r^2 I` with `sigma_r^2 = 2 sigma^2`.
//!
//! Parameters are the 6-vector `(omega, dt)`: a rotation error `omega` (rad, about base A's
//! axes; `R_true = Exp(omega) R_est`) and a translation error `dt` (m, in base A).
//!
//! * Cramér–Rao bound: eliminating the unknown true points as nuisance parameters, the
//!   Fisher information is `sum_i u_i J_i^T J_i / sigma_r^2` with `J_i = [[R p_i^B]_x, -I]`,
//!   so `CRB = sigma_r^2 (sum u_i J_i^T J_i)^-1`.
//! * Least-squares and M-estimators (Horn, SVD, refined): to first order their error is
//!   `-A^-1 sum_i u_i w_i J_i^T e_i` with `A` the cost's Hessian, a sandwich covariance
//!   ([`m_estimator_covariance`]) that reduces to the CRB for least squares with unit weights.
//! * Gan & Dai: linearising `R0 = A B^+` around the truth gives `dR0 = sum_j e_j g_j^T` with
//!   `e_j` the residual noise of clasp j and `g_j` built from the rows of `B^+`; the
//!   orthonormalisation keeps the skew part, `omega = 1/2 sum_j [R g_j]_x e_j`; and
//!   `dT = mean(e_j) + [R mean(p^B)]_x omega`.

use nalgebra::{Matrix3, Matrix3x6, Matrix6, Matrix6x3, Vector3};

use super::ClaspPair;
use nalgebra::Isometry3;

/// 1-sigma figures and full covariances of an estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// The per-axis point noise sigma used (m).
    pub sigma_point_m: f64,
    /// Whether `sigma_point_m` was given or estimated from the residuals.
    pub sigma_estimated: bool,
    /// First-order covariance of `(omega rad, dt m)` for the estimator used.
    pub covariance: Matrix6<f64>,
    /// The Cramér–Rao bound on that covariance for the same noise and clasp geometry.
    pub crb: Matrix6<f64>,
    /// The part of `covariance` that the stated kinematic prior contributes (the errors of
    /// kinematic parameters not estimated), if one was given; the rest is the clasp noise's.
    pub model_error: Option<Matrix6<f64>>,
}

impl Uncertainty {
    /// 1-sigma of the rotation about base A's x, y, z axes (deg).
    pub fn rotation_deg_1sigma(&self) -> [f64; 3] {
        std::array::from_fn(|k| self.covariance[(k, k)].max(0.0).sqrt().to_degrees())
    }
    /// 1-sigma of the translation along base A's x, y, z axes (mm).
    pub fn translation_mm_1sigma(&self) -> [f64; 3] {
        std::array::from_fn(|k| self.covariance[(k + 3, k + 3)].max(0.0).sqrt() * 1e3)
    }
    /// The Cramér–Rao 1-sigma of the rotation (deg).
    pub fn crb_rotation_deg_1sigma(&self) -> [f64; 3] {
        std::array::from_fn(|k| self.crb[(k, k)].max(0.0).sqrt().to_degrees())
    }
    /// The Cramér–Rao 1-sigma of the translation (mm).
    pub fn crb_translation_mm_1sigma(&self) -> [f64; 3] {
        std::array::from_fn(|k| self.crb[(k + 3, k + 3)].max(0.0).sqrt() * 1e3)
    }
    /// `sqrt(trace)` of the estimator's noise covariance over the CRB's rotation block: 1 for
    /// an efficient estimator (the kinematic prior's part is left out: no bound covers it).
    pub fn rotation_efficiency_ratio(&self) -> f64 {
        let t = |m: &Matrix6<f64>| (0..3).map(|k| m[(k, k)]).sum::<f64>();
        let noise = self.covariance - self.model_error.unwrap_or_else(Matrix6::zeros);
        (t(&noise) / t(&self.crb)).sqrt()
    }

    /// The kinematic prior's share of the 1-sigma: rotation (deg) and translation (mm) per axis.
    pub fn model_error_1sigma(&self) -> Option<([f64; 3], [f64; 3])> {
        self.model_error.map(|m| {
            (
                std::array::from_fn(|k| m[(k, k)].max(0.0).sqrt().to_degrees()),
                std::array::from_fn(|k| m[(k + 3, k + 3)].max(0.0).sqrt() * 1e3),
            )
        })
    }
}

fn jacobian(x: &Isometry3<f64>, p: &ClaspPair) -> Matrix3x6<f64> {
    let rb = x.rotation * p.p_in_b.coords;
    let mut j = Matrix3x6::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&rb.cross_matrix());
    j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-Matrix3::identity()));
    j
}

/// Inverse of a symmetric positive semi-definite 6x6 (pseudo-inverse if singular).
fn spd_inverse(m: &Matrix6<f64>) -> Matrix6<f64> {
    match m.cholesky() {
        Some(c) => c.inverse(),
        None => m.pseudo_inverse(1e-300).unwrap_or_else(|_| Matrix6::from_element(f64::INFINITY)),
    }
}

/// `sigma_r^2 (sum u_i J_i^T J_i)^-1`, the Cramér–Rao bound for residual noise `sigma_r`.
pub fn cramer_rao(pairs: &[ClaspPair], x: &Isometry3<f64>, sigma_r: f64) -> Matrix6<f64> {
    let info = pairs.iter().fold(Matrix6::zeros(), |s, p| {
        let j = jacobian(x, p);
        s + p.weight * j.transpose() * j
    });
    spd_inverse(&info) * sigma_r * sigma_r
}

/// First-order (sandwich) covariance of an M-estimate: `A^-1 B A^-1 sigma_r^2` with
/// `A = sum u_i J_i^T H_i J_i` and `B = sum u_i w_i^2 J_i^T J_i`, where `H_i` is the Hessian of
/// clasp i's cost in its residual, `w_i` its IRLS weight and `u_i` its user weight (its noise
/// variance is `sigma_r^2 / u_i`). For least squares (`H = I`, `w = 1`) this is the CRB.
pub fn m_estimator_covariance(
    pairs: &[ClaspPair],
    x: &Isometry3<f64>,
    hessians: &[Matrix3<f64>],
    weights: &[f64],
    sigma_r: f64,
) -> Matrix6<f64> {
    let mut a = Matrix6::zeros();
    let mut b = Matrix6::zeros();
    for ((p, h), w) in pairs.iter().zip(hessians).zip(weights) {
        if p.weight == 0.0 || *w == 0.0 {
            continue;
        }
        let j = jacobian(x, p);
        a += p.weight * j.transpose() * h * j;
        b += (p.weight * w * w) * j.transpose() * j;
    }
    let ai = spd_inverse(&a);
    ai * b * ai * sigma_r * sigma_r
}

/// First-order covariance of Gan & Dai's estimator (unweighted, as the paper).
pub fn gan_dai_covariance(pairs: &[ClaspPair], x: &Isometry3<f64>, sigma_r: f64) -> Matrix6<f64> {
    let n = pairs.len();
    let r = x.rotation.to_rotation_matrix().into_inner();
    let b1 = pairs[0].p_in_b;
    let bbt = pairs[1..].iter().fold(Matrix3::zeros(), |s, p| {
        let d: Vector3<f64> = b1 - p.p_in_b;
        s + d * d.transpose()
    });
    let Some(bbt_inv) = bbt.try_inverse() else {
        return Matrix6::from_element(f64::INFINITY);
    };
    // c_k = row k of B^+ = (B B^T)^-1 d_k, for the difference column d_k = b_1 - b_{k+1}.
    let c: Vec<Vector3<f64>> = pairs[1..].iter().map(|p| bbt_inv * (b1 - p.p_in_b)).collect();
    let g1: Vector3<f64> = c.iter().sum();
    let mean_b = pairs.iter().fold(Vector3::zeros(), |s, p| s + p.p_in_b.coords) / n as f64;
    let m_cross = (r * mean_b).cross_matrix();
    let mut cov = Matrix6::zeros();
    for j in 0..n {
        let g = if j == 0 { g1 } else { -c[j - 1] };
        let l_omega = 0.5 * (r * g).cross_matrix();
        let l_t = Matrix3::identity() / n as f64 + m_cross * l_omega;
        let mut l = Matrix6x3::zeros();
        l.fixed_view_mut::<3, 3>(0, 0).copy_from(&l_omega);
        l.fixed_view_mut::<3, 3>(3, 0).copy_from(&l_t);
        cov += l * l.transpose();
    }
    cov * sigma_r * sigma_r
}
