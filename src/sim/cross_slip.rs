//! Does a sliding contact's friction point against its slip? A rig for what `validate`'s
//! clasp rows found at high friction (docs/validate.md): a 1 kg block on a fixed plate,
//! friction `mu`, pressed by its weight, pushed with 1.3 `mu m g` at 30 degrees to x against
//! equal viscous damping along x and y. Coulomb's maximum dissipation puts the friction
//! against the slip, so with isotropic damping the block slides along the push.
//!
//! On a multibody whose effective mass at the contact differs along x and y, Rapier's
//! friction instead points against the slip weighted by those masses, `(m_x v_x, m_y v_y)`:
//! each step it projects the impulse that would stop the contact, row by row (each tangent
//! row scaled by its own effective mass, `generic_contact_constraint_element.rs`), onto the
//! friction disc (`cap_magnitude`). A free rigid body, whose effective mass is the same
//! along both, slides as Coulomb says.

use nalgebra::Vector2;
use rapier3d::prelude::*;

use super::world_for;
use crate::scene::Physics;

/// The damping along x and along y (N s/m): the block slides at a few mm/s.
const DAMPING: f64 = 88.0;
/// The block's mass (kg), the heavy stage's and the light stage's.
const BLOCK_KG: f64 = 1.0;
const HEAVY_KG: f64 = 9.0;
const LIGHT_KG: f64 = 0.01;

/// Which body slides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rig {
    /// A free rigid body (its damping: a force against its velocity, applied each step).
    Rigid,
    /// A multibody: a 9 kg stage on a prismatic x joint carries a light y stage, which
    /// carries the block on a prismatic z joint (its weight presses it); the x and y joints
    /// are dampers (force-based joint motors, velocity target 0).
    XHeavy,
    /// The same with the stages swapped: the heavy stage moves along y.
    YHeavy,
}

impl Rig {
    /// Every rig, in the order `cross_slip` prints them.
    pub const ALL: [Rig; 3] = [Rig::Rigid, Rig::XHeavy, Rig::YHeavy];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Rig::Rigid => "rigid",
            Rig::XHeavy => "x-heavy",
            Rig::YHeavy => "y-heavy",
        }
    }
}

/// What a slide measured (directions in degrees from x).
#[derive(Clone, Copy, Debug)]
pub struct CrossSlip {
    /// The push's direction.
    pub push_deg: f64,
    /// The push's size (N).
    pub push_n: f64,
    /// The slip's direction over the 2 s after 2 s of sliding.
    pub slip_deg: f64,
    /// The slip's speed then (m/s).
    pub speed_m_s: f64,
    /// The friction's direction: the push less the damping, the block no longer
    /// accelerating.
    pub friction_deg: f64,
    /// The friction's size (N).
    pub friction_n: f64,
    /// Where Coulomb puts the friction: against the slip.
    pub coulomb_deg: f64,
    /// Where the mass-weighted projection puts it: against `(m_x v_x, m_y v_y)`, with the
    /// contact's effective masses along x and y (the bodies each direction moves).
    pub weighted_deg: f64,
}

/// The difference `a - b` of two angles (deg), in -180..180.
pub fn angle_between(a: f64, b: f64) -> f64 {
    (a - b + 540.0).rem_euclid(360.0) - 180.0
}

/// Slides `rig`'s block at `physics`'s settings with friction `mu` (the combined value).
pub fn cross_slip(physics: &Physics, mu: f64, rig: Rig) -> CrossSlip {
    let g = physics.gravity.norm();
    let push_n = 1.3 * mu * BLOCK_KG * g;
    let push_deg = 30.0_f64;
    let mut w = world_for(physics);
    let plate = w.insert_body(RigidBodyBuilder::fixed());
    w.insert_collider(
        ColliderBuilder::cuboid(2.0, 2.0, 0.05)
            .translation(Vec3::new(0.0, 0.0, -0.05))
            .friction(1.0)
            .friction_combine_rule(CoefficientCombineRule::Multiply),
        Some(plate),
    );
    let collider = ColliderBuilder::cuboid(0.05, 0.05, 0.05)
        .mass(BLOCK_KG as Real)
        .friction(mu as Real)
        .friction_combine_rule(CoefficientCombineRule::Multiply);
    let damper = |axis: Vec3| {
        PrismaticJointBuilder::new(axis)
            .motor_model(MotorModel::ForceBased)
            .motor_velocity(0.0, DAMPING as Real)
            .build()
    };
    let block = match rig {
        Rig::Rigid => {
            let body = RigidBodyBuilder::dynamic().translation(Vec3::new(0.0, 0.0, 0.05)).can_sleep(false);
            w.insert(body, collider).0
        }
        Rig::XHeavy | Rig::YHeavy => {
            let (first, second) = if rig == Rig::XHeavy { (Vec3::X, Vec3::Y) } else { (Vec3::Y, Vec3::X) };
            let stage = |kg: f64| {
                RigidBodyBuilder::dynamic()
                    .translation(Vec3::new(0.0, 0.0, 0.5))
                    .additional_mass_properties(MassProperties::new(Vec3::ZERO, kg as Real, Vec3::splat(1e-3)))
                    .can_sleep(false)
            };
            let root = w.insert_body(RigidBodyBuilder::fixed().translation(Vec3::new(0.0, 0.0, 0.5)));
            let heavy = w.insert_body(stage(HEAVY_KG));
            let light = w.insert_body(stage(LIGHT_KG));
            let block = w
                .insert(RigidBodyBuilder::dynamic().translation(Vec3::new(0.0, 0.0, 0.05)).can_sleep(false), collider)
                .0;
            w.multibody_joints.insert(root, heavy, damper(first), true);
            w.multibody_joints.insert(heavy, light, damper(second), true);
            let press = PrismaticJointBuilder::new(Vec3::Z).local_anchor1(Vec3::new(0.0, 0.0, -0.45)).build();
            w.multibody_joints.insert(light, block, press, true);
            block
        }
    };
    let dt = physics.dt_s;
    let (sin, cos) = push_deg.to_radians().sin_cos();
    let push = Vector2::new(push_n * cos, push_n * sin);
    let at = |w: &PhysicsWorld| {
        let t = w.bodies.get(block).map_or(Vec3::ZERO, |b| b.translation());
        Vector2::new(f64::from(t.x), f64::from(t.y))
    };
    let steps = (4.0 / dt).round() as usize;
    let mut from = Vector2::zeros();
    for k in 0..steps {
        if let Some(b) = w.bodies.get_mut(block) {
            // the rigid block's damping is a force from its velocity at the step's start
            let drag = if rig == Rig::Rigid { -b.linvel() * DAMPING as Real } else { Vec3::ZERO };
            b.reset_forces(true);
            b.add_force(Vec3::new(push.x as Real + drag.x, push.y as Real + drag.y, 0.0), true);
        }
        w.step();
        if k + 1 == steps / 2 {
            from = at(&w);
        }
    }
    let v = (at(&w) - from) / (dt * (steps - steps / 2) as f64);
    let friction = v * DAMPING - push;
    let deg = |u: Vector2<f64>| u.y.atan2(u.x).to_degrees();
    // the contact's effective masses: along a stage's axis, every body that axis carries
    // (the dampers are constraint rows of their own, not in the multibody's mass matrix)
    let (m_x, m_y) = match rig {
        Rig::Rigid => (BLOCK_KG, BLOCK_KG),
        Rig::XHeavy => (HEAVY_KG + LIGHT_KG + BLOCK_KG, LIGHT_KG + BLOCK_KG),
        Rig::YHeavy => (LIGHT_KG + BLOCK_KG, HEAVY_KG + LIGHT_KG + BLOCK_KG),
    };
    CrossSlip {
        push_deg,
        push_n,
        slip_deg: deg(v),
        speed_m_s: v.norm(),
        friction_deg: deg(friction),
        friction_n: friction.norm(),
        coulomb_deg: deg(-v),
        weighted_deg: deg(-Vector2::new(m_x * v.x, m_y * v.y)),
    }
}

#[cfg(test)]
mod tests {
    use super::{CrossSlip, Rig, angle_between, cross_slip};

    /// Each rig slid at the default scene's physics and friction with `projection`, and the
    /// friction's size over mu m g.
    fn slides(projection: &str) -> Vec<(Rig, CrossSlip, f64)> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/default.toml");
        let overrides = [("physics.friction_projection".to_string(), format!("\"{projection}\""))];
        let scene = crate::scene::load_scene(&path, &overrides).unwrap();
        let mu = scene.physics.clasp_mu();
        let weight = mu * scene.physics.gravity.norm();
        Rig::ALL
            .iter()
            .map(|&rig| {
                let s = cross_slip(&scene.physics, mu, rig);
                (rig, s, s.friction_n / weight)
            })
            .collect()
    }

    #[test]
    fn with_one_step_size_the_friction_points_against_the_slip_on_every_rig() {
        // the patched projection (vendor/rapier3d/PATCH.md): every rig slides along the push,
        // its friction its full mu N against the slip
        for (rig, s, size) in slides("coulomb") {
            assert!((size - 1.0).abs() < 0.01, "{rig:?}: {size} mu N");
            assert!((s.slip_deg - s.push_deg).abs() < 0.5, "{rig:?} slid at {} deg", s.slip_deg);
            let off = angle_between(s.friction_deg, s.coulomb_deg);
            assert!(off.abs() < 0.5, "{rig:?}: {off} deg off Coulomb");
        }
    }

    #[test]
    fn rapiers_sliding_friction_points_against_the_mass_weighted_slip_not_the_slip() {
        // Rapier's own projection: the free block slides as Coulomb says; on the multibodies
        // the friction is its full mu N but turned off the slip, exactly as the projection
        // weighted by the effective masses says. This pins the engine's behaviour: if a
        // Rapier upgrade makes it Coulomb's, this fails, and the README's account of the clasp
        // at high friction must be looked at again.
        for (rig, s, size) in slides("rapier") {
            let off_coulomb = angle_between(s.friction_deg, s.coulomb_deg);
            let off_weighted = angle_between(s.friction_deg, s.weighted_deg);
            assert!((size - 1.0).abs() < 0.01, "{rig:?}: {size} mu N");
            assert!(off_weighted.abs() < 0.5, "{rig:?}: {off_weighted} deg off the weighted projection");
            if rig == Rig::Rigid {
                assert!((s.slip_deg - s.push_deg).abs() < 0.5, "the rigid block slid at {} deg", s.slip_deg);
            } else {
                assert!(off_coulomb.abs() > 30.0, "{rig:?}: {off_coulomb} deg off Coulomb");
            }
        }
    }
}
