//! The simulator and the calibration see the same robot: the f64 chain FK and the Rapier
//! multibody (built by rapier3d-urdf from the same combined URDF, f32) agree within 1e-5 m
//! and 1e-5 rad at random configurations, for arm links, tool TCP bodies and fingers.
//! f32 carries ~7 digits; a metre-scale chain of 8 products accumulates a few 1e-7.

use std::path::Path;

use handclasp::kinematics::{Chain, ChainSpec, RobotModel};
use handclasp::sim::SimArm;
use nalgebra::{Isometry3, Vector3};
use rand::Rng;
use rapier3d::prelude::PhysicsWorld;

use crate::common::rng;

fn check(arm: &str, tool: &str, links: &[&str], seed: u64) {
    let model = RobotModel::load(Path::new(arm), Some(Path::new(tool)), &ChainSpec::default()).unwrap();
    let world_from_base = Isometry3::new(Vector3::new(1.2, 0.3, 0.05), Vector3::new(0.02, -0.03, 2.5));
    let mut world = PhysicsWorld::default();
    let shapes = handclasp::geometry::collision_shapes(&model, &Default::default(), Default::default()).unwrap();
    let sim = SimArm::insert(&mut world, &model, world_from_base, "A", &shapes).unwrap();
    let mut rng = rng(seed);
    for case in 0..100 {
        // random values of every movable joint (chain and fingers)
        let mut values = Vec::new();
        let mut by_name = std::collections::HashMap::new();
        for j in model.robot.joints.iter().filter(|j| j.joint_type != urdf_rs::JointType::Fixed) {
            let (lo, hi) = (j.limit.lower.max(-3.0), j.limit.upper.min(3.0));
            let v = rng.random_range(lo..hi);
            values.push((sim.dofs[&j.name], v));
            by_name.insert(j.name.clone(), v);
        }
        sim.set_coords(&mut world, &values);
        // read back: the coordinate equals the URDF joint value
        for (d, v) in &values {
            assert!((sim.coord(&world, d) - v).abs() < 1e-6, "case {case}: coordinate read back");
        }
        for link in links {
            let chain = Chain::new(&model.robot, model.chain.base(), link).unwrap();
            let q: Vec<f64> = chain.joints().iter().map(|j| by_name[&j.name]).collect();
            let want = world_from_base * chain.base_from_tip(&q);
            let got = sim.link_pose(&world, link).unwrap_or_else(|| panic!("{link} has no body"));
            let dt = (got.translation.vector - want.translation.vector).norm();
            let dr = got.rotation.angle_to(&want.rotation);
            assert!(dt < 1e-5 && dr < 1e-5, "{arm} {link} case {case}: {dt:e} m {dr:e} rad");
        }
    }
}

#[test]
fn ur5e_with_probe() {
    check("robots/ur5e.urdf", "robots/probe.urdf", &["shoulder_link", "forearm_link", "wrist_3_link", "probe_tcp"], 1);
}

#[test]
fn kr6_with_gripper() {
    check(
        "robots/kr6r900sixx.urdf",
        "robots/gripper.urdf",
        &["link_2", "link_6", "gripper_mount", "finger_1", "finger_2"],
        2,
    );
}
