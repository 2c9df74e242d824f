//! The one place where Rapier's glam `f32` meets nalgebra `f64`.
//!
//! Rapier 0.36 works in `f32` with glam types (`Vec3`, `Quat`, `Pose3`); kinematics and
//! calibration work in `f64` nalgebra. Conversions widen exactly (`f32 -> f64`) and round to
//! nearest on the way back.

use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion, Vector3};
use rapier3d::math::{Pose, Rotation, Vector};

/// glam vector to nalgebra (exact).
pub fn vec_to_na(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// glam point to nalgebra point (exact).
pub fn point_to_na(v: Vector) -> Point3<f64> {
    Point3::from(vec_to_na(v))
}

/// nalgebra vector to glam (rounded).
pub fn vec_to_glam(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// glam quaternion to nalgebra (renormalised in f64).
pub fn rot_to_na(q: Rotation) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q.w as f64, q.x as f64, q.y as f64, q.z as f64))
}

/// nalgebra rotation to glam (rounded, renormalised in f32).
pub fn rot_to_glam(q: &UnitQuaternion<f64>) -> Rotation {
    Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize()
}

/// glam pose to nalgebra isometry.
pub fn pose_to_na(p: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(vec_to_na(p.translation)), rot_to_na(p.rotation))
}

/// nalgebra isometry to glam pose.
pub fn pose_to_glam(x: &Isometry3<f64>) -> Pose {
    Pose::from_parts(vec_to_glam(&x.translation.vector), rot_to_glam(&x.rotation))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        let x = Isometry3::new(Vector3::new(1.25, -0.5, 0.125), Vector3::new(0.3, -2.0, 1.1));
        let back = pose_to_na(&pose_to_glam(&x));
        // f32 rounding: 1e-7 relative on metre-sized values, ~1e-7 rad
        assert!((back.translation.vector - x.translation.vector).norm() < 3e-7);
        assert!(back.rotation.angle_to(&x.rotation) < 3e-7);
        // f32 -> f64 -> f32 is exact
        let p = Pose::from_parts(Vector::new(0.1, 0.2, 0.3), Rotation::from_xyzw(0.1, 0.2, 0.3, 0.9).normalize());
        let p2 = pose_to_glam(&pose_to_na(&p));
        assert_eq!(p.translation, p2.translation);
        assert!((p.rotation.dot(p2.rotation).abs() - 1.0).abs() < 1e-7);
    }
}
