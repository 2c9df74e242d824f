//! Nearest rotation in the Frobenius norm, by two independent routes.
//!
//! Given any 3x3 matrix `M` (a noisy, non-orthonormal rotation estimate, or a
//! cross-covariance), the rotation nearest to it in the Frobenius norm is the `R` in SO(3)
//! that minimises `||R - M||_F`. Since `||R - M||^2 = 3 + ||M||^2 - 2 tr(R^T M)`, it is the
//! rotation that maximises `tr(R^T M)`.
//!
//! * Quaternion route (Gan & Dai §3, after Bar-Itzhack 2000): with a unit quaternion
//!   `q = (w, x, y, z)`, `tr(R(q)^T M) = q^T K q` for the symmetric 4x4 matrix
//!   [`quaternion_gain_matrix`]. Maximising it subject to `q^T q = 1` with a Lagrange
//!   multiplier gives `K q = lambda q`, and the maximum is at the eigenvector of the
//!   largest eigenvalue. For `M` a rotation, that eigenvalue is exactly 1 (Bar-Itzhack's
//!   normalisation: `K` carries the factor 1/3).
//! * Polar route: `M = U S V^T`; `R = U diag(1, 1, det(U V^T)) V^T` (the determinant guard
//!   keeps `R` a proper rotation when `M` would be nearest to a reflection).
//!
//! The two agree whenever the largest eigenvalue is simple (it is, for any `M` with a
//! positive determinant not far from a rotation). Quaternions here are always written
//! `(w, x, y, z)` and normalised to `w >= 0`.

use nalgebra::{Matrix3, Matrix4, Quaternion, Rotation3, SymmetricEigen, UnitQuaternion, Vector4};

/// Which route [`nearest_rotation`] takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OrthonormalizeRoute {
    /// Unit quaternion + Lagrange multiplier: largest eigenvector of the 4x4 `K(M)`.
    Quaternion,
    /// Polar decomposition by SVD with the reflection guard.
    Svd,
}

/// The symmetric 4x4 matrix `K(M)` with `q^T K q = tr(R(q)^T M) / 3` for unit `q = (w, x, y, z)`.
///
/// This is Bar-Itzhack's matrix (2000, "New method for extracting the quaternion from a
/// rotation matrix"), written for a scalar-first quaternion. It is also Horn's (1987) `N`
/// matrix up to the factor 1/3 when `M` is the cross-covariance `sum a b^T`.
pub fn quaternion_gain_matrix(m: &Matrix3<f64>) -> Matrix4<f64> {
    let tr = m.trace();
    let c = [m[(2, 1)] - m[(1, 2)], m[(0, 2)] - m[(2, 0)], m[(1, 0)] - m[(0, 1)]];
    let s = m + m.transpose();
    #[rustfmt::skip]
    let k = Matrix4::new(
        tr,   c[0],            c[1],            c[2],
        c[0], s[(0, 0)] - tr,  s[(0, 1)],       s[(0, 2)],
        c[1], s[(1, 0)],       s[(1, 1)] - tr,  s[(1, 2)],
        c[2], s[(2, 0)],       s[(2, 1)],       s[(2, 2)] - tr,
    );
    k / 3.0
}

/// The unit quaternion (w >= 0) of the largest eigenvalue of a symmetric 4x4 matrix, and that eigenvalue.
pub(crate) fn dominant_quaternion(k: &Matrix4<f64>) -> (UnitQuaternion<f64>, f64) {
    let eig = SymmetricEigen::new(*k);
    let (imax, lambda) = eig
        .eigenvalues
        .iter()
        .copied()
        .enumerate()
        .fold((0, f64::NEG_INFINITY), |best, (i, v)| if v > best.1 { (i, v) } else { best });
    let v: Vector4<f64> = eig.eigenvectors.column(imax).into_owned();
    let v = if v[0] < 0.0 { -v } else { v };
    let q = UnitQuaternion::from_quaternion(Quaternion::new(v[0], v[1], v[2], v[3]));
    (q, lambda)
}

/// The rotation nearest to `m` in the Frobenius norm.
///
/// # Example
/// ```
/// use handclasp::calib::{nearest_rotation, OrthonormalizeRoute};
/// use nalgebra::{Matrix3, Rotation3, Vector3};
/// let r = Rotation3::from_scaled_axis(Vector3::new(0.3, -1.2, 2.0));
/// let noisy = r.matrix() + Matrix3::new(1e-3, 0.0, 2e-3, 0.0, -1e-3, 0.0, 5e-4, 0.0, 0.0);
/// let by_q = nearest_rotation(&noisy, OrthonormalizeRoute::Quaternion);
/// let by_svd = nearest_rotation(&noisy, OrthonormalizeRoute::Svd);
/// approx::assert_relative_eq!(by_q.matrix(), by_svd.matrix(), epsilon = 1e-12);
/// assert!(by_q.angle_to(&r) < 5e-3);
/// ```
pub fn nearest_rotation(m: &Matrix3<f64>, route: OrthonormalizeRoute) -> Rotation3<f64> {
    match route {
        OrthonormalizeRoute::Quaternion => {
            let (q, _) = dominant_quaternion(&quaternion_gain_matrix(m));
            q.to_rotation_matrix()
        }
        OrthonormalizeRoute::Svd => polar_rotation(m),
    }
}

/// `U diag(1, 1, det(U V^T)) V^T` of the SVD `m = U S V^T`.
pub(crate) fn polar_rotation(m: &Matrix3<f64>) -> Rotation3<f64> {
    let svd = m.svd(true, true);
    // invariant: both factors were requested above.
    let u = svd.u.expect("u requested");
    let v_t = svd.v_t.expect("v_t requested");
    let d = (u * v_t).determinant().signum();
    let r = u * Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, d)) * v_t;
    Rotation3::from_matrix_unchecked(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn gain_matrix_of_a_rotation_has_eigenvalue_one_at_its_quaternion() {
        let q = UnitQuaternion::from_scaled_axis(Vector3::new(0.4, 0.1, -2.9));
        let k = quaternion_gain_matrix(q.to_rotation_matrix().matrix());
        let (found, lambda) = dominant_quaternion(&k);
        assert!((lambda - 1.0).abs() < 1e-14, "lambda {lambda}");
        assert!(found.angle_to(&q) < 1e-12);
    }

    #[test]
    fn svd_route_refuses_reflections() {
        let m = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        let r = polar_rotation(&m);
        assert!((r.matrix().determinant() - 1.0).abs() < 1e-12);
    }
}
