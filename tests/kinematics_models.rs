//! The robots in robots/: every file loads; FK agrees with the published DH tables; limits,
//! names, tool masses and TCP offsets are read as the files state them.

use std::f64::consts::PI;
use std::path::Path;

use handclasp::kinematics::{ChainSpec, IkOptions, JointKind, RobotModel, solve_ik};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;

use crate::common::rng;

pub fn load(arm: &str, tool: Option<&str>, base: Option<&str>, tip: Option<&str>) -> RobotModel {
    let spec = ChainSpec { base: base.map(String::from), tip: tip.map(String::from), ..Default::default() };
    RobotModel::load(Path::new(arm), tool.map(Path::new), &spec).unwrap_or_else(|e| panic!("{arm}: {e}"))
}

/// Standard DH: `Rz(theta) Tz(d) Tx(a) Rx(alpha)`.
fn dh(a: f64, d: f64, alpha: f64, theta: f64) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::new(0.0, 0.0, d), UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta))
        * Isometry3::from_parts(
            Translation3::new(a, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), alpha),
        )
}

fn chain_dh(a: &[f64; 6], d: &[f64; 6], alpha_deg: &[f64; 6], theta: &[f64; 6]) -> Isometry3<f64> {
    (0..6).fold(Isometry3::identity(), |t, i| t * dh(a[i], d[i], alpha_deg[i].to_radians(), theta[i]))
}

fn random_q(model: &RobotModel, rng: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    model.chain.joints().iter().map(|j| rng.random_range(j.lower.max(-2.0 * PI)..j.upper.min(2.0 * PI))).collect()
}

fn assert_same(a: &Isometry3<f64>, b: &Isometry3<f64>, what: &str) {
    let dt = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    // 1e-9 m and rad (the bound); both sides are exact products of f64 rotations (~1e-15).
    assert!(dt < 1e-9 && dr < 1e-9, "{what}: {dt:e} m, {dr:e} rad");
}

#[test]
fn ur5e_fk_matches_the_published_dh_table() {
    // DH frame 0 is the controller's base frame, the URDF link `base`; frame 6 is tool0.
    let m = load("robots/ur5e.urdf", None, Some("base"), None);
    assert_eq!(m.chain.tip(), "tool0");
    let (a, d, alpha) = (
        [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0],
        [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996],
        [90.0, 0.0, 0.0, 90.0, -90.0, 0.0],
    );
    let mut rng = rng(500);
    for case in 0..500 {
        let q = random_q(&m, &mut rng);
        let theta: [f64; 6] = std::array::from_fn(|i| q[i]);
        assert_same(&m.chain.base_from_tip(&q), &chain_dh(&a, &d, &alpha, &theta), &format!("ur5e case {case}"));
    }
    // base_link is Rz(180 deg) of the DH base frame
    let from_link = load("robots/ur5e.urdf", None, None, None);
    let q = [0.3, -1.0, 1.2, 0.1, 0.5, -0.7];
    let rz = Isometry3::rotation(Vector3::new(0.0, 0.0, PI));
    assert_same(&from_link.chain.base_from_tip(&q), &(rz * m.chain.base_from_tip(&q)), "ur5e base_link");
}

#[test]
fn kr6_fk_matches_the_equivalent_dh_table() {
    let m = load("robots/kr6r900sixx.urdf", None, None, None);
    assert_eq!((m.chain.base(), m.chain.tip()), ("base_link", "tool0"));
    let (a, d, alpha) = (
        [0.025, 0.455, 0.035, 0.0, 0.0, 0.0],
        [0.400, 0.0, 0.0, 0.420, 0.0, 0.080],
        [-90.0, 0.0, -90.0, 90.0, -90.0, 0.0],
    );
    let mut rng = rng(501);
    for case in 0..500 {
        let q = random_q(&m, &mut rng);
        let theta = [-q[0], q[1], q[2] - PI / 2.0, -q[3], q[4], -q[5] + PI];
        assert_same(&m.chain.base_from_tip(&q), &chain_dh(&a, &d, &alpha, &theta), &format!("kr6 case {case}"));
    }
}

#[test]
fn limits_names_and_tools_are_read_as_written() {
    let ur = load("robots/ur5e.urdf", Some("robots/probe.urdf"), None, None);
    let names: Vec<&str> = ur.chain.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(
        names,
        ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    );
    let elbow = &ur.chain.joints()[2];
    assert_eq!((elbow.lower, elbow.upper, elbow.effort), (-PI, PI, 150.0));
    assert!((ur.chain.joints()[5].effort - 28.0).abs() < 1e-12);
    assert_eq!(ur.chain.tip(), "probe_tcp");
    assert!((ur.tool_mass_kg - 0.156).abs() < 1e-9, "probe mass {}", ur.tool_mass_kg);
    // the probe's TCP is 0.12 m out of the flange along tool0's z
    let q = [0.1, -1.2, 1.1, -0.4, 0.9, 0.3];
    let flange = load("robots/ur5e.urdf", None, None, None).chain.base_from_tip(&q);
    let tcp = ur.chain.base_from_tip(&q);
    let off = flange.inverse() * tcp;
    assert!((off.translation.vector - Vector3::new(0.0, 0.0, 0.12)).norm() < 1e-12);

    let kr = load("robots/kr6r900sixx.urdf", Some("robots/gripper.urdf"), None, None);
    assert_eq!(kr.chain.tip(), "clasp_tcp");
    assert_eq!(kr.flange.as_deref(), Some("tool0"));
    let a2 = &kr.chain.joints()[1];
    assert!((a2.lower.to_degrees() + 190.0).abs() < 1e-9 && (a2.upper.to_degrees() - 45.0).abs() < 1e-9);
    assert!((kr.chain.joints()[5].velocity.to_degrees() - 615.0).abs() < 1e-9);
    assert!(kr.chain.joints().iter().all(|j| j.kind == JointKind::Revolute));
    assert!((kr.tool_mass_kg - 0.45).abs() < 1e-9, "gripper mass {}", kr.tool_mass_kg);
    // the fingers are prismatic joints of the combined robot, outside the arm chain
    let fingers = kr.robot.joints.iter().filter(|j| j.joint_type == urdf_rs::JointType::Prismatic).count();
    assert_eq!(fingers, 2);
}

#[test]
fn every_file_in_robots_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir("robots").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("urdf") {
            continue;
        }
        let robot = handclasp::kinematics::read_urdf(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(!robot.links.is_empty());
        // every link with geometry has a positive mass (the simulator needs it)
        for l in &robot.links {
            if !l.collision.is_empty() {
                assert!(l.inertial.mass.value > 0.0, "{}: link {} has geometry but no mass", path.display(), l.name);
            }
        }
        n += 1;
    }
    assert!(n >= 4, "expected the two arms and two tools, found {n} URDFs");
}

#[test]
fn jacobian_matches_finite_differences() {
    // Central differences with h = 1e-6 are accurate to ~h^2 = 1e-12 times the curvature; 1e-7 is safe.
    let m = load("robots/kr6r900sixx.urdf", Some("robots/gripper.urdf"), None, None);
    let mut rng = rng(77);
    for _ in 0..50 {
        let q = random_q(&m, &mut rng);
        let j = m.chain.jacobian(&q);
        let x0 = m.chain.base_from_tip(&q);
        for i in 0..6 {
            let h = 1e-6;
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let (xp, xm) = (m.chain.base_from_tip(&qp), m.chain.base_from_tip(&qm));
            let v = (xp.translation.vector - xm.translation.vector) / (2.0 * h);
            let w = (xp.rotation * xm.rotation.inverse()).scaled_axis() / (2.0 * h);
            assert!((v - j.fixed_view::<3, 1>(0, i)).norm() < 1e-7, "linear column {i}");
            assert!((w - j.fixed_view::<3, 1>(3, i)).norm() < 1e-7, "angular column {i}");
        }
        let _ = x0;
    }
}

#[test]
fn ik_reaches_poses_of_the_arm() {
    let m = load("robots/ur5e.urdf", Some("robots/probe.urdf"), None, None);
    let mut rng = rng(78);
    let mut solved = 0;
    for _ in 0..50 {
        let q_true = random_q(&m, &mut rng);
        let target = m.chain.base_from_tip(&q_true);
        let q0: Vec<f64> = q_true.iter().map(|v| v + rng.random_range(-0.3..0.3)).collect();
        let r = solve_ik(&m.chain, &target, &q0, &IkOptions::default());
        if r.converged {
            solved += 1;
            let x = m.chain.base_from_tip(&r.q);
            assert!((x.translation.vector - target.translation.vector).norm() < 1e-9);
        }
    }
    // From within 0.3 rad of a solution, DLS converges except near singularities or limits.
    assert!(solved >= 45, "IK converged in {solved} of 50");
}
