//! Small rigs for `validate`'s canonical experiments, and what those experiments read of a
//! cell: the Rapier side of each experiment lives here, so that nothing outside `sim` names
//! Rapier. Every rig is built and stepped exactly as the experiment built it before it moved
//! here (same bodies, same order, same arithmetic): `validate`'s figures do not change.

use nalgebra::{Point3, Vector3};
use rapier3d::prelude::*;

use super::cell::Cell;
use super::contacts::{TOUCH_M, contact_dist_now};
use super::convert::{pose_to_na, vec_to_glam, vec_to_na};
use super::robot::Finger;
use super::truth::clasp_frame;
use super::world::{world_diverged, world_for};
use crate::scene::Physics;

/// A 1 kg block (0.1 m cube) on a fixed plate, friction `mu` with the plate (combined by
/// product, as in the cell), and the horizontal direction it is pushed along.
pub struct BlockRig {
    world: PhysicsWorld,
    block: RigidBodyHandle,
    down: Vector3<f64>,
    push_dir: Vector3<f64>,
}

/// A multibody finger pressing the block onto the plate ([`BlockRig::add_pressing_finger`]).
pub struct PressingFinger {
    root: RigidBodyHandle,
    finger: RigidBodyHandle,
    force: Vec3,
}

impl BlockRig {
    /// The block at rest on the plate at `physics`'s settings.
    pub fn new(physics: &Physics, mu: f64) -> BlockRig {
        let mut world = world_for(physics);
        let plate = world.insert_body(RigidBodyBuilder::fixed());
        world.insert_collider(
            ColliderBuilder::cuboid(2.0, 2.0, 0.05)
                .translation(vec_to_glam(&Vector3::new(0.0, 0.0, -0.05)))
                .friction(1.0)
                .friction_combine_rule(CoefficientCombineRule::Multiply),
            Some(plate),
        );
        let down = physics.gravity.try_normalize(1e-12).unwrap_or(-Vector3::z());
        let (block, _) = world.insert(
            RigidBodyBuilder::dynamic().translation(vec_to_glam(&(-down * 0.05))).can_sleep(false),
            ColliderBuilder::cuboid(0.05, 0.05, 0.05)
                .mass(1.0)
                .friction(mu as f32)
                .friction_combine_rule(CoefficientCombineRule::Multiply),
        );
        // a horizontal direction (perpendicular to gravity)
        let push_dir = down.cross(&Vector3::y()).try_normalize(1e-9).unwrap_or(Vector3::x());
        BlockRig { world, block, down, push_dir }
    }

    /// The direction of gravity (unit).
    pub fn down(&self) -> Vector3<f64> {
        self.down
    }

    /// The horizontal direction the block is pushed along (unit).
    pub fn push_dir(&self) -> Vector3<f64> {
        self.push_dir
    }

    /// A fixed root 0.3 m above the block and a 0.05 kg finger (0.04 m cube, friction 1) on a
    /// prismatic joint along gravity, resting on the block; [`BlockRig::press`] pushes it down
    /// with `press_n` as a force pair between the finger and its root (a gripper's drive).
    pub fn add_pressing_finger(&mut self, press_n: f64) -> PressingFinger {
        let down = self.down;
        let root = self.world.insert_body(RigidBodyBuilder::fixed().translation(vec_to_glam(&(-down * 0.3))));
        let (finger, _) = self.world.insert(
            RigidBodyBuilder::dynamic().translation(vec_to_glam(&(-down * 0.12))).can_sleep(false),
            ColliderBuilder::cuboid(0.02, 0.02, 0.02)
                .mass(0.05)
                .friction(1.0)
                .friction_combine_rule(CoefficientCombineRule::Multiply),
        );
        let joint = PrismaticJointBuilder::new(vec_to_glam(&down)).local_anchor1(vec_to_glam(&(down * 0.18)));
        self.world.multibody_joints.insert(root, finger, joint, true);
        PressingFinger { root, finger, force: vec_to_glam(&(down * press_n)) }
    }

    /// The push on the block for the next step (N along [`BlockRig::push_dir`]; earlier forces
    /// cleared).
    pub fn push(&mut self, f: f64) {
        if let Some(b) = self.world.bodies.get_mut(self.block) {
            b.reset_forces(true);
            b.add_force(vec_to_glam(&(self.push_dir * f)), true);
        }
    }

    /// The finger's press for the next step.
    pub fn press(&mut self, finger: &PressingFinger) {
        for (body, f) in [(finger.finger, finger.force), (finger.root, -finger.force)] {
            if let Some(b) = self.world.bodies.get_mut(body) {
                b.reset_forces(true);
                b.add_force(f, true);
            }
        }
    }

    /// The block's centre (m).
    pub fn position(&self) -> Vector3<f64> {
        self.world.bodies.get(self.block).map(|b| vec_to_na(b.translation())).unwrap_or_default()
    }

    /// One step; what left physics (a body faster than `max_speed_m_s`, a NaN), if anything.
    pub fn step(&mut self, max_speed_m_s: f64) -> Option<String> {
        self.world.step();
        world_diverged(&self.world, max_speed_m_s)
    }
}

/// One of the clasp's V-groove fingers (finger 1's two walls at 45 degrees, as in
/// `robots/gripper.urdf`) on a prismatic joint, 1 mm open from a fixed 30 mm ball; its
/// carriage, on a prismatic joint across the groove (a multibody chain: fixed root, 1 kg
/// carriage, 0.05 kg finger).
pub struct WedgeRig {
    world: PhysicsWorld,
    carriage: RigidBodyHandle,
    finger: RigidBodyHandle,
}

impl WedgeRig {
    /// The rig at `physics`'s settings and frictions.
    pub fn new(physics: &Physics) -> WedgeRig {
        let mut w = world_for(physics);
        let ball = w.insert_body(RigidBodyBuilder::fixed());
        w.insert_collider(
            ColliderBuilder::ball(0.015)
                .friction(physics.probe_friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Multiply),
            Some(ball),
        );
        let root = w.insert_body(RigidBodyBuilder::fixed());
        let carriage = w.insert_body(
            RigidBodyBuilder::dynamic()
                .additional_mass_properties(MassProperties::new(Vec3::ZERO, 1.0, Vec3::splat(1e-3)))
                .can_sleep(false),
        );
        // the finger 1 mm open; its walls touch the centred ball at y = 0
        let finger =
            w.insert_body(RigidBodyBuilder::dynamic().translation(Vec3::new(0.0, 0.001, 0.0)).can_sleep(false));
        // the walls 18 mm from the groove's axis at 45 degrees: 0.018 / sqrt 2 along x and y
        let offset = (0.018 / std::f64::consts::SQRT_2) as f32;
        for (x, angle) in [(offset, -std::f32::consts::FRAC_PI_4), (-offset, std::f32::consts::FRAC_PI_4)] {
            w.insert_collider(
                ColliderBuilder::cuboid(0.018, 0.003, 0.02)
                    .position(Pose::from_parts(Vec3::new(x, offset, 0.0), Rotation::from_rotation_z(angle)))
                    .mass(0.025)
                    .friction(physics.finger_friction as f32)
                    .friction_combine_rule(CoefficientCombineRule::Multiply),
                Some(finger),
            );
        }
        w.multibody_joints.insert(root, carriage, PrismaticJointBuilder::new(Vec3::X), true);
        w.multibody_joints.insert(
            carriage,
            finger,
            PrismaticJointBuilder::new(Vec3::Y).local_anchor2(Vec3::new(0.0, -0.001, 0.0)),
            true,
        );
        WedgeRig { world: w, carriage, finger }
    }

    /// The forces for the next step: the finger pressed onto the ball with `grip_n` (a force
    /// pair with its carriage), the carriage pushed across the groove with `load_n`.
    pub fn load(&mut self, grip_n: f64, load_n: f64) {
        let press = Vector3::new(0.0, -grip_n, 0.0);
        for (b, f) in [(self.finger, press), (self.carriage, -press + Vector3::new(load_n, 0.0, 0.0))] {
            if let Some(b) = self.world.bodies.get_mut(b) {
                b.reset_forces(true);
                b.add_force(vec_to_glam(&f), true);
            }
        }
    }

    /// One step; what left physics, if anything.
    pub fn step(&mut self, max_speed_m_s: f64) -> Option<String> {
        self.world.step();
        world_diverged(&self.world, max_speed_m_s)
    }

    /// How far the finger stands open along its joint (m).
    pub fn finger_opening_m(&self) -> f64 {
        self.world.bodies.get(self.finger).map_or(0.0, |b| b.translation().y as f64)
    }
}

/// Each touching finger-probe contact point and the force on the probe there (normal and
/// friction), both in the clasp frame (m, N).
pub fn grip_contact_forces(cell: &Cell) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    contact_forces(cell, &cell.finger_colliders)
}

/// [`grip_contact_forces`] of one finger.
pub fn finger_contact_forces(cell: &Cell, finger: &Finger) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    contact_forces(cell, &finger.colliders)
}

/// The contacts between the probe and the colliders `fingers`: each point and the force on the
/// probe, in the clasp frame (m, N). Each contact's impulses act on the pair's first collider:
/// the normal one against the manifold normal (which points from the first collider to the
/// second), the friction one along the world-space vector Rapier keeps for the warm start. On
/// these multibody contacts the normal impulse is summed over the step's substeps and the
/// friction vector is the last substep's, so it is scaled by their number (measured: the
/// normal impulse is 4.00 times its warm-start value at 4 substeps, and the forces then
/// balance the load on the gripper to 0.1 N). A rigid-body pair's friction vector is already
/// the whole step's: this reading is for the clasp's multibody contacts only.
fn contact_forces(cell: &Cell, fingers: &[ColliderHandle]) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let dt = cell.world.integration_parameters.dt as f64;
    let substeps = cell.world.integration_parameters.num_solver_iterations as f64;
    let frame = clasp_frame(cell);
    let mut out = Vec::new();
    for p in cell.world.narrow_phase.contact_pairs() {
        let probe_first = cell.probe_colliders.contains(&p.collider1) && fingers.contains(&p.collider2);
        let probe_second = cell.probe_colliders.contains(&p.collider2) && fingers.contains(&p.collider1);
        if !(probe_first || probe_second) {
            continue;
        }
        let Some(c1) = cell.world.colliders.get(p.collider1) else { continue };
        let pose1 = pose_to_na(c1.position());
        for m in p.solver_manifolds() {
            let n = vec_to_na(m.data.normal);
            for c in &m.points {
                if contact_dist_now(&cell.world.colliders, p, m, c).is_none_or(|d| d > TOUCH_M) {
                    continue;
                }
                // the impulses act on the first collider
                let on_first = -n * c.data.impulse as f64 + vec_to_na(c.data.warmstart_tangent_world) * substeps;
                let on_probe = if probe_first { on_first } else { -on_first } / dt;
                let at = pose1 * Point3::from(vec_to_na(c.local_p1));
                out.push(((frame.inverse() * at).coords, frame.rotation.inverse() * on_probe));
            }
        }
    }
    out
}

/// B's joint-space mass matrix over its arm joints (kg m^2, chain order): its URDF links'
/// masses and inertias (the fingers' riding on the last link) as Rapier assembled them for the
/// last step; `None` before the first step.
pub fn arm_mass_matrix(cell: &Cell) -> Option<nalgebra::DMatrix<f64>> {
    let dofs = &cell.b.sim.chain_dofs;
    let (mb, _) = cell.world.multibody_joints.get(dofs.first()?.handle)?;
    let n = mb.ndofs();
    let lu = mb.inv_augmented_mass();
    if lu.dim() != n {
        return None;
    }
    // Rapier keeps the LU factors of the mass matrix (plus its 0.1 N m s/rad default joint
    // damping times the step, and no armature here): invert them back
    let inverse = lu.solve(&nalgebra::DMatrix::<Real>::identity(n, n))?;
    let full = inverse.cast::<f64>().try_inverse()?;
    Some(nalgebra::DMatrix::from_fn(dofs.len(), dofs.len(), |r, c| full[(dofs[r].dof, dofs[c].dof)]))
}

/// The sign of y in the clasp frame of B's finger `k`'s colliders (the side it stands on);
/// `NaN` if B has no such finger.
pub fn finger_side(cell: &Cell, k: usize) -> f64 {
    let frame = clasp_frame(cell);
    let Some(finger) = cell.b.fingers().get(k) else { return f64::NAN };
    let y: f64 = cell
        .finger_colliders
        .iter()
        .filter_map(|h| cell.world.colliders.get(*h))
        .filter(|c| c.parent() == Some(finger.bodies.0))
        .map(|c| (frame.inverse() * Point3::from(pose_to_na(c.position()).translation.vector)).y)
        .sum();
    y.signum()
}

/// The mass of B's first finger (kg); `None` if B has no finger.
pub fn finger_mass_kg(cell: &Cell) -> Option<f64> {
    let finger = cell.b.fingers().first()?;
    let body = cell.world.bodies.get(finger.bodies.0)?;
    Some(f64::from(body.mass()))
}
