//! The calibrated transform in the forms people paste into controllers, and back.
//!
//! Conventions (written once, here):
//! * 4x4 homogeneous matrix, row-major, metres.
//! * Quaternion `(w, x, y, z)`, normalised with `w >= 0`.
//! * Roll/pitch/yaw (rad): `R = Rz(yaw) Ry(pitch) Rx(roll)`, the URDF / ROS convention.
//!   ROS `static_transform_publisher` takes them as `x y z yaw pitch roll parent child`.
//! * ABB (RAPID `pose`): `[[x, y, z], [q1, q2, q3, q4]]`, mm, `q1` the scalar part.
//! * KUKA (KRL `FRAME`): `X, Y, Z` mm and `A, B, C` deg with `R = Rz(A) Ry(B) Rx(C)`
//!   (Z-Y'-X'' intrinsic), so `A = yaw`, `B = pitch`, `C = roll`.

use nalgebra::{Isometry3, Matrix3, Matrix4, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};

/// KUKA KRL `FRAME`: mm and deg.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KukaFrame {
    /// X (mm).
    pub x: f64,
    /// Y (mm).
    pub y: f64,
    /// Z (mm).
    pub z: f64,
    /// A: rotation about Z (deg).
    pub a: f64,
    /// B: rotation about the new Y (deg).
    pub b: f64,
    /// C: rotation about the new X (deg).
    pub c: f64,
}

/// ABB RAPID `pose`: translation in mm and quaternion `q1..q4` (scalar first).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AbbPose {
    /// `[x, y, z]` in mm.
    pub trans_mm: [f64; 3],
    /// `[q1, q2, q3, q4]`, `q1` scalar.
    pub rot: [f64; 4],
}

/// Row-major 4x4 homogeneous matrix.
pub fn matrix_rows(x: &Isometry3<f64>) -> [[f64; 4]; 4] {
    let m = x.to_homogeneous();
    std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]))
}

/// Translation (m).
pub fn translation_m(x: &Isometry3<f64>) -> [f64; 3] {
    let t = x.translation.vector;
    [t.x, t.y, t.z]
}

/// Quaternion `(w, x, y, z)` with `w >= 0`.
pub fn quaternion_wxyz(x: &Isometry3<f64>) -> [f64; 4] {
    let q = x.rotation.quaternion();
    let s = if q.w < 0.0 { -1.0 } else { 1.0 };
    [s * q.w, s * q.i, s * q.j, s * q.k]
}

/// `(roll, pitch, yaw)` in rad with `R = Rz(yaw) Ry(pitch) Rx(roll)`, pitch in [-90, 90] deg.
///
/// Pitch comes from `atan2` (not `asin`, which loses half the digits near +-90 deg); roll
/// is then read from `Ry(pitch)^T Rz(yaw)^T R`, so the three angles reproduce `R` to rounding
/// even at and near gimbal lock, where roll is set to 0.
pub fn rpy_rad(x: &Isometry3<f64>) -> [f64; 3] {
    let r = x.rotation.to_rotation_matrix().into_inner();
    let cp = r[(0, 0)].hypot(r[(1, 0)]);
    let pitch = (-r[(2, 0)]).atan2(cp);
    let yaw = if cp < 1e-12 { (-r[(0, 1)]).atan2(r[(1, 1)]) } else { r[(1, 0)].atan2(r[(0, 0)]) };
    let m = Rotation3::from_axis_angle(&Vector3::y_axis(), pitch).inverse()
        * Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).inverse()
        * Rotation3::from_matrix_unchecked(r);
    let roll = m[(2, 1)].atan2(m[(1, 1)]);
    [roll, pitch, yaw]
}

/// The ABB form.
pub fn abb(x: &Isometry3<f64>) -> AbbPose {
    AbbPose { trans_mm: translation_m(x).map(|v| v * 1e3), rot: quaternion_wxyz(x) }
}

/// The KUKA form.
pub fn kuka(x: &Isometry3<f64>) -> KukaFrame {
    let [tx, ty, tz] = translation_m(x).map(|v| v * 1e3);
    let [roll, pitch, yaw] = rpy_rad(x).map(f64::to_degrees);
    KukaFrame { x: tx, y: ty, z: tz, a: yaw, b: pitch, c: roll }
}

/// From translation (m) and roll/pitch/yaw (rad).
pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    )
}

/// From translation (m) and a quaternion `(w, x, y, z)` (normalised here).
pub fn from_xyz_quaternion(xyz: [f64; 3], q: [f64; 4]) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
    )
}

/// From the ABB form.
pub fn from_abb(p: &AbbPose) -> Isometry3<f64> {
    from_xyz_quaternion(p.trans_mm.map(|v| v * 1e-3), p.rot)
}

/// From the KUKA form.
pub fn from_kuka(f: &KukaFrame) -> Isometry3<f64> {
    from_xyz_rpy([f.x * 1e-3, f.y * 1e-3, f.z * 1e-3], [f.c.to_radians(), f.b.to_radians(), f.a.to_radians()])
}

/// From a row-major 4x4 matrix; `None` unless its rotation block is orthonormal (1e-6) with
/// determinant +1 and its last row is `[0, 0, 0, 1]`.
pub fn from_matrix_rows(rows: &[[f64; 4]; 4]) -> Option<Isometry3<f64>> {
    let m = Matrix4::from_fn(|i, j| rows[i][j]);
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let ortho = (r.transpose() * r - Matrix3::identity()).norm() < 1e-6 && (r.determinant() - 1.0).abs() < 1e-6;
    let last = (rows[3][0], rows[3][1], rows[3][2], rows[3][3]) == (0.0, 0.0, 0.0, 1.0);
    if !ortho || !last {
        return None;
    }
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r));
    Some(Isometry3::from_parts(Translation3::from(Vector3::new(rows[0][3], rows[1][3], rows[2][3])), rot))
}

/// The rotation angle (rad) and translation distance (m) between two transforms.
pub fn transform_error(estimate: &Isometry3<f64>, truth: &Isometry3<f64>) -> (f64, f64) {
    let d = truth.inverse() * estimate;
    (d.rotation.angle(), (estimate.translation.vector - truth.translation.vector).norm())
}

/// How far an estimate of a transform is from the truth, in the units people read.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TransformError {
    /// Translation error (mm).
    pub translation_mm: f64,
    /// Rotation error (deg).
    pub rotation_deg: f64,
}

impl TransformError {
    /// The error of `estimate` against `truth` ([`transform_error`]).
    pub fn of(estimate: &Isometry3<f64>, truth: &Isometry3<f64>) -> TransformError {
        let (rot, trans) = transform_error(estimate, truth);
        TransformError { translation_mm: trans * 1e3, rotation_deg: rot.to_degrees() }
    }
}
