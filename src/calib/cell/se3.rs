//! The calibration core's perturbation of a transform and its logarithm, shared by the joint
//! fit, the loop checks and the identification across the pairs.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};

/// `(log R, t)` of a transform.
pub(super) fn log6(x: &Isometry3<f64>) -> Vector6<f64> {
    let w = x.rotation.scaled_axis();
    Vector6::new(w.x, w.y, w.z, x.translation.x, x.translation.y, x.translation.z)
}

/// The calibration core's perturbation: `R <- Exp(omega) R`, `t <- t + dt`.
pub(super) fn perturbed(x: &Isometry3<f64>, d: &Vector6<f64>) -> Isometry3<f64> {
    let w = UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2]));
    Isometry3::from_parts(Translation3::from(x.translation.vector + Vector3::new(d[3], d[4], d[5])), w * x.rotation)
}
