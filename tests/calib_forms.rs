//! Output forms: round trips (1e-12: a few ulps of conversions through trigonometry) and
//! fixed examples that pin each convention to the controller's definition.

use handclasp::calib::forms::*;
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::FRAC_PI_2;

use crate::common::*;

fn close(a: &nalgebra::Isometry3<f64>, b: &nalgebra::Isometry3<f64>, tol: f64) -> bool {
    (a.to_homogeneous() - b.to_homogeneous()).norm() < tol
}

#[test]
fn every_form_round_trips() {
    let mut rng = rng(99);
    for case in 0..2000 {
        let mut x = random_transform(&mut rng, case % 4 == 0);
        if case % 10 == 1 {
            // gimbal lock: pitch = +-90 deg
            let s = if case % 20 == 1 { 1.0 } else { -1.0 };
            x.rotation = nalgebra::UnitQuaternion::from_euler_angles(0.3, s * FRAC_PI_2, -1.1);
        }
        assert!(close(&from_matrix_rows(&matrix_rows(&x)).unwrap(), &x, 1e-12), "matrix {case}");
        assert!(close(&from_xyz_quaternion(translation_m(&x), quaternion_wxyz(&x)), &x, 1e-12), "quaternion {case}");
        assert!(close(&from_xyz_rpy(translation_m(&x), rpy_rad(&x)), &x, 1e-12), "rpy {case}");
        assert!(close(&from_abb(&abb(&x)), &x, 1e-12), "abb {case}");
        assert!(close(&from_kuka(&kuka(&x)), &x, 1e-12), "kuka {case}");
        assert!(quaternion_wxyz(&x)[0] >= 0.0);
    }
}

#[test]
fn conventions_match_the_controllers() {
    // KUKA A, B, C = rotation about Z, then new Y, then new X.
    let f = KukaFrame { x: 100.0, y: -50.0, z: 25.0, a: 30.0, b: -20.0, c: 10.0 };
    let expect = Rotation3::from_axis_angle(&Vector3::z_axis(), 30f64.to_radians())
        * Rotation3::from_axis_angle(&Vector3::y_axis(), (-20f64).to_radians())
        * Rotation3::from_axis_angle(&Vector3::x_axis(), 10f64.to_radians());
    let x = from_kuka(&f);
    assert!((x.rotation.to_rotation_matrix().matrix() - expect.matrix()).norm() < 1e-14);
    assert_eq!(translation_m(&x), [0.1, -0.05, 0.025]);
    // rpy: the same product, fixed axes x then y then z (URDF / ROS).
    let y = from_xyz_rpy([0.0; 3], [10f64.to_radians(), (-20f64).to_radians(), 30f64.to_radians()]);
    assert!((y.rotation.to_rotation_matrix().matrix() - expect.matrix()).norm() < 1e-14);
    // ABB q1 is the scalar: a 90 deg turn about z is [cos45, 0, 0, sin45].
    let z = from_xyz_rpy([1.0, 2.0, 3.0], [0.0, 0.0, FRAC_PI_2]);
    let a = abb(&z);
    assert_eq!(a.trans_mm, [1000.0, 2000.0, 3000.0]);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (a.rot[0] - h).abs() < 1e-15
            && a.rot[1].abs() < 1e-15
            && a.rot[2].abs() < 1e-15
            && (a.rot[3] - h).abs() < 1e-15
    );
}

#[test]
fn a_non_rigid_matrix_is_refused() {
    let mut m = matrix_rows(&from_xyz_rpy([0.0; 3], [0.1, 0.2, 0.3]));
    m[0][0] *= 1.01;
    assert!(from_matrix_rows(&m).is_none());
    let mut m = matrix_rows(&from_xyz_rpy([0.0; 3], [0.1, 0.2, 0.3]));
    m[3][0] = 1.0;
    assert!(from_matrix_rows(&m).is_none());
}
