//! The clasp's grasp without the cell: its two fingers (finger 1's V groove along z at +y,
//! finger 2's along x at -y, walls as in `robots/gripper.urdf`), each on a prismatic joint
//! pushed onto a fixed ball with the grip force, on a carriage that slides in x and z (no
//! rotation, no arms, no gravity); the carriage pushed along a signed axis with a ramp to 1.5
//! times the clasp's capacity over 12 s. Prints the push at which the fingers have opened by
//! 50 um, against `handclasp::gripper`'s capacity across a groove (the diagnostic behind the
//! docs/validate.md: it separates the grasp's mechanics from the cell's).
//!
//! `cargo run --release --example two_finger -- AXIS SIGN [sync|-] [held]` (AXIS 0 = x, 2 = z;
//! SIGN 1 or -1; `sync` adds a 40000 N/m synchroniser holding both fingers at the same opening;
//! `held` holds the ball on three stiff servoed slides, as an arm holds it, instead of fixed).
use handclasp::scene::load_scene;
use handclasp::sim::convert::{vec_to_glam, vec_to_na};
use handclasp::sim::world_for;
use nalgebra::Vector3;
use rapier3d::prelude::*;
use std::path::Path;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let axis: usize = args.first().map_or(0, |a| a.parse().unwrap());
    let sign: f64 = args.get(1).map_or(1.0, |a| a.parse().unwrap());
    let sync: bool = args.get(2).is_some_and(|a| a == "sync");
    let mut scene = load_scene(Path::new("scenes/default.toml"), &[]).unwrap();
    scene.physics.gravity = Vector3::zeros();
    let mu = scene.physics.finger_friction * scene.physics.probe_friction;
    let grip = scene.controller.grip_force_n;
    let mut w = world_for(&scene.physics);
    let held = args.get(3).is_some_and(|a| a == "held");
    let ball = if held {
        w.insert_body(RigidBodyBuilder::dynamic().can_sleep(false))
    } else {
        w.insert_body(RigidBodyBuilder::fixed())
    };
    w.insert_collider(
        ColliderBuilder::ball(0.015)
            .density(7850.0)
            .friction(0.3)
            .friction_combine_rule(CoefficientCombineRule::Multiply),
        Some(ball),
    );
    let root = w.insert_body(RigidBodyBuilder::fixed());
    let mass = |m: f32| MassProperties::new(Vec3::ZERO, m, Vec3::splat(1e-3));
    let cx = w.insert_body(RigidBodyBuilder::dynamic().additional_mass_properties(mass(1.0)).can_sleep(false));
    let cz = w.insert_body(RigidBodyBuilder::dynamic().additional_mass_properties(mass(1.0)).can_sleep(false));
    let o = (0.018 / std::f64::consts::SQRT_2) as f32;
    let f1 = w.insert_body(RigidBodyBuilder::dynamic().translation(Vec3::new(0.0, 0.001, 0.0)).can_sleep(false));
    for (x, a) in [(o, -std::f32::consts::FRAC_PI_4), (-o, std::f32::consts::FRAC_PI_4)] {
        w.insert_collider(
            ColliderBuilder::cuboid(0.018, 0.003, 0.02)
                .position(Pose::from_parts(Vec3::new(x, o, 0.0), Rotation::from_rotation_z(a)))
                .mass(0.025)
                .friction(0.5)
                .friction_combine_rule(CoefficientCombineRule::Multiply),
            Some(f1),
        );
    }
    let f2 = w.insert_body(RigidBodyBuilder::dynamic().translation(Vec3::new(0.0, -0.001, 0.0)).can_sleep(false));
    for (z, a) in [(o, -std::f32::consts::FRAC_PI_4), (-o, std::f32::consts::FRAC_PI_4)] {
        w.insert_collider(
            ColliderBuilder::cuboid(0.02, 0.003, 0.018)
                .position(Pose::from_parts(Vec3::new(0.0, -o, z), Rotation::from_rotation_x(a)))
                .mass(0.025)
                .friction(0.5)
                .friction_combine_rule(CoefficientCombineRule::Multiply),
            Some(f2),
        );
    }
    if held {
        // the ball held as an arm holds it: three stiff servoed slides (x, y, z), 2e5 N/m
        let ground = w.insert_body(RigidBodyBuilder::fixed());
        let sx = w.insert_body(RigidBodyBuilder::dynamic().additional_mass_properties(mass(5.0)).can_sleep(false));
        let sy = w.insert_body(RigidBodyBuilder::dynamic().additional_mass_properties(mass(5.0)).can_sleep(false));
        for (parent, child, ax) in [(ground, sx, Vec3::X), (sx, sy, Vec3::Y), (sy, ball, Vec3::Z)] {
            w.multibody_joints.insert(
                parent,
                child,
                PrismaticJointBuilder::new(ax).motor_position(0.0, 2.0e5, 4.0e3),
                true,
            );
        }
    }
    w.multibody_joints.insert(root, cx, PrismaticJointBuilder::new(Vec3::X), true);
    w.multibody_joints.insert(cx, cz, PrismaticJointBuilder::new(Vec3::Z), true);
    w.multibody_joints.insert(
        cz,
        f1,
        PrismaticJointBuilder::new(Vec3::Y).local_anchor2(Vec3::new(0.0, -0.001, 0.0)),
        true,
    );
    w.multibody_joints.insert(
        cz,
        f2,
        PrismaticJointBuilder::new(Vec3::Y).local_anchor2(Vec3::new(0.0, 0.001, 0.0)),
        true,
    );
    let dt = scene.physics.dt_s;
    let capacity = handclasp::gripper::clasp_capacity_n(grip, mu)[axis];
    let settle = (1.0 / dt) as usize;
    let ramp = (12.0 / dt) as usize;
    let mut gap0 = 0.0;
    let gap = |w: &PhysicsWorld| {
        vec_to_na(w.bodies.get(f1).unwrap().translation()).y - vec_to_na(w.bodies.get(f2).unwrap().translation()).y
    };
    for k in 0..settle + ramp {
        let load = if k < settle { 0.0 } else { 1.5 * capacity * (k - settle) as f64 / ramp as f64 };
        // the grip: each finger pushed onto the ball against the carriage
        let y1 = vec_to_na(w.bodies.get(f1).unwrap().translation()).y;
        let y2 = vec_to_na(w.bodies.get(f2).unwrap().translation()).y;
        let mut sync_f = 0.0;
        if sync {
            // a synchroniser: holds y1 = -y2 (both fingers at the same opening), 40000 N/m
            sync_f = 40000.0 * 0.5 * (y1 + y2);
        }
        let load_v = Vector3::ith(axis, sign * load);
        let f1v = Vector3::new(0.0, -grip - sync_f, 0.0);
        let f2v = Vector3::new(0.0, grip - sync_f, 0.0);
        for (b, f) in [(f1, f1v), (f2, f2v), (cz, -f1v - f2v + load_v)] {
            if let Some(b) = w.bodies.get_mut(b) {
                b.reset_forces(true);
                b.add_force(vec_to_glam(&f), true);
            }
        }
        w.step();
        if k == settle {
            gap0 = gap(&w);
        }
        if k > settle && gap(&w) - gap0 > 50e-6 {
            println!("axis {axis} sign {sign}: fingers opened 50 um at {load:.3} N; model capacity {capacity:.3} N");
            return;
        }
    }
    println!("axis {axis} sign {sign}: held to {:.3} N; model capacity {capacity:.3} N", 1.5 * capacity);
}
