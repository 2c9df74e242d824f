//! One robot in the Rapier world: its URDF (arm + tool) as a multibody chain with a fixed
//! root, self-contacts off, and a map from URDF joint and link names to Rapier handles.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::Isometry3;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

use super::SimError;
use super::convert::{pose_to_glam, pose_to_na};
use crate::geometry::LinkShape;
use crate::kinematics::{Chain, RobotModel};

/// Where one URDF joint's coordinate lives in its multibody.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofRef {
    /// The multibody link of the joint's child.
    pub handle: MultibodyJointHandle,
    /// Index of the coordinate in the multibody's generalised vector.
    pub dof: usize,
    /// Index in the joint's spatial coordinates: 0 (linear x) for prismatic, 3 (angular x) for revolute.
    pub axis: usize,
}

impl DofRef {
    /// The motor axis of the joint: linear x for a prismatic joint, angular x for a revolute one.
    pub fn joint_axis(&self) -> JointAxis {
        if self.axis == 0 { JointAxis::LinX } else { JointAxis::AngX }
    }
}

/// A robot inserted in the world.
#[derive(Debug, Clone)]
pub struct SimArm {
    /// Label for messages (`A`, `B`).
    pub label: String,
    /// Pose of the chain's base link in the world (ground truth).
    pub world_from_base: Isometry3<f64>,
    /// The chain's actuated joints, in chain order.
    pub chain_dofs: Vec<DofRef>,
    /// Every movable URDF joint by name (chain joints and tool joints such as fingers).
    pub dofs: HashMap<String, DofRef>,
    /// Rigid body of each URDF link that has one (empty fixed links are merged away by the loader).
    pub bodies: HashMap<String, RigidBodyHandle>,
    /// The multibody's root link handle.
    pub root: MultibodyJointHandle,
}

impl SimArm {
    /// Inserts `model` with its base at `world_from_base`.
    ///
    /// `shapes` are the robot's collision shapes ([`crate::geometry::collision_shapes`]): its
    /// primitives are built by rapier3d-urdf from the URDF as written, its meshes (as their
    /// convex hulls) and nothing else are added here; a link without a shape in `shapes` (an
    /// arm declared `collision = "none"`) gets no collider.
    pub fn insert(
        world: &mut PhysicsWorld,
        model: &RobotModel,
        world_from_base: Isometry3<f64>,
        label: &str,
        shapes: &[LinkShape],
    ) -> Result<SimArm, SimError> {
        let root = model
            .robot
            .links
            .iter()
            .find(|l| !model.robot.joints.iter().any(|j| j.child.link == l.name))
            .map(|l| l.name.clone())
            .ok_or_else(|| SimError::Model { robot: label.into(), message: "no root link".into() })?;
        // The scene places the chain's base; the loader places the URDF root.
        let root_from_base = Chain::new(&model.robot, &root, model.chain.base())
            .map_err(|e| SimError::Model { robot: label.into(), message: e.to_string() })?
            .base_from_tip(&[]);
        let world_from_root = world_from_base * root_from_base;
        let options =
            UrdfLoaderOptions { make_roots_fixed: true, shift: pose_to_glam(&world_from_root), ..Default::default() };
        let mesh_dir = model.arm_path.parent().unwrap_or(Path::new("."));
        // rapier3d-urdf 0.36.1 removes an empty root (no geometry, no inertia) and anchors
        // its fixed children at the root's pose, dropping their joint origins (the UR
        // `base_link -> base_link_inertia` Rz(180 deg) was lost). A nominal inertia on the root,
        // which is fixed anyway, keeps it a body and its children where the URDF puts them.
        let mut robot = model.robot.clone();
        if let Some(r) = robot.links.iter_mut().find(|l| l.name == root)
            && r.visual.is_empty()
            && r.collision.is_empty()
            && r.inertial.mass.value == 0.0
        {
            r.inertial.mass.value = 1.0;
            r.inertial.inertia = urdf_rs::Inertia { ixx: 1e-3, iyy: 1e-3, izz: 1e-3, ..Default::default() };
        }
        // what the loader is not to build: meshes (added below as hulls) and the shapes of
        // links left out of `shapes`; each becomes an empty box, which the loader skips while
        // the link keeps its body as written
        for l in &mut robot.links {
            for (k, c) in l.collision.iter_mut().enumerate() {
                let kept = shapes.iter().any(|s| s.link == l.name && s.index == k);
                if !kept || matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }) {
                    c.geometry = urdf_rs::Geometry::Box { size: urdf_rs::Vec3([0.0; 3]) };
                }
            }
        }
        let robot = &robot;
        let mut urdf = UrdfRobot::from_robot(robot, options, mesh_dir);
        for l in &mut urdf.links {
            let name = &robot.links[l.urdf_link_index].name;
            for s in shapes.iter().filter(|s| &s.link == name && s.mesh.is_some()) {
                // as the loader builds a collider: no density (the URDF's inertia is the body's)
                let collider = ColliderBuilder::new(s.shape.clone())
                    .density(0.0)
                    .position(pose_to_glam(&s.link_from_shape))
                    .build();
                l.colliders.push(rapier3d_urdf::UrdfCollider { collider, visual: None });
            }
        }
        let link_names: Vec<String> = urdf.links.iter().map(|l| robot.links[l.urdf_link_index].name.clone()).collect();
        let joint_sources: Vec<usize> = urdf.joints.iter().map(|j| j.source_urdf_joint_index()).collect();
        let handles = urdf.insert_using_multibody_joints(
            &mut world.bodies,
            &mut world.colliders,
            &mut world.multibody_joints,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        // The loader made the root body fixed, but the multibody learns it (and drops the
        // root's 6 free coordinates) only at its next forward kinematics: do it now, so the
        // coordinate indices read below stay valid.
        if let Some(h) = handles.joints.iter().find_map(|j| j.joint)
            && let Some((mb, _)) = world.multibody_joints.get_mut(h)
        {
            mb.forward_kinematics(&world.bodies, true);
        }
        let bodies: HashMap<String, RigidBodyHandle> =
            link_names.into_iter().zip(handles.links.iter().map(|l| l.body)).collect();
        // The loader does not carry `can_sleep` over: set every body awake for good.
        for h in bodies.values() {
            if let Some(b) = world.bodies.get_mut(*h) {
                *b.activation_mut() = RigidBodyActivation::cannot_sleep();
            }
        }
        let mut dofs = HashMap::new();
        let mut any_handle = None;
        for (src, jh) in joint_sources.iter().zip(&handles.joints) {
            let joint = &robot.joints[*src];
            let Some(handle) = jh.joint else {
                return Err(SimError::Model {
                    robot: label.into(),
                    message: format!("joint `{}` could not be added to the multibody", joint.name),
                });
            };
            any_handle.get_or_insert(handle);
            let axis = match joint.joint_type {
                urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => 3,
                urdf_rs::JointType::Prismatic => 0,
                _ => continue,
            };
            let (mb, link_id) = world.multibody_joints.get(handle).ok_or_else(|| SimError::Model {
                robot: label.into(),
                message: format!("joint `{}` has no multibody link", joint.name),
            })?;
            let dof = mb.link(link_id).map(|l| l.assembly_id()).unwrap_or(0);
            dofs.insert(joint.name.clone(), DofRef { handle, dof, axis });
        }
        let chain_dofs = model
            .chain
            .joints()
            .iter()
            .map(|j| {
                dofs.get(&j.name).copied().ok_or_else(|| SimError::Model {
                    robot: label.into(),
                    message: format!("chain joint `{}` is not in the multibody", j.name),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let root = any_handle.ok_or_else(|| SimError::Model { robot: label.into(), message: "no joints".into() })?;
        if let Some((mb, _)) = world.multibody_joints.get_mut(root) {
            mb.set_self_contacts_enabled(false);
        }
        Ok(SimArm { label: label.into(), world_from_base, chain_dofs, dofs, bodies, root })
    }

    /// Current value of a joint coordinate (rad or m, the URDF joint value and sign).
    pub fn coord(&self, world: &PhysicsWorld, d: &DofRef) -> f64 {
        // invariant: a DofRef is made by `insert` from the multibody it built, which the
        // world keeps for good
        world
            .multibody_joints
            .get(d.handle)
            .and_then(|(mb, id)| mb.link(id).map(|l| l.joint().coords()[d.axis] as f64))
            .expect("a joint coordinate of an inserted arm")
    }

    /// The chain's joint values, in chain order.
    pub fn chain_q(&self, world: &PhysicsWorld) -> Vec<f64> {
        self.chain_dofs.iter().map(|d| self.coord(world, d)).collect()
    }

    /// Teleports joints to `values` (no dynamics): for the initial pose and for tests.
    pub fn set_coords(&self, world: &mut PhysicsWorld, values: &[(DofRef, f64)]) {
        let current: Vec<f64> = values.iter().map(|(d, _)| self.coord(world, d)).collect();
        let Some((mb, _)) = world.multibody_joints.get_mut(self.root) else { return };
        let mut disp: Vec<Real> = vec![0.0; mb.ndofs()];
        for ((d, v), c) in values.iter().zip(current) {
            disp[d.dof] = (*v - c) as Real;
        }
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&world.bodies, true);
        mb.update_rigid_bodies(&mut world.bodies, false);
    }

    /// Teleports the chain to `q` (chain order).
    pub fn set_chain_q(&self, world: &mut PhysicsWorld, q: &[f64]) {
        let values: Vec<(DofRef, f64)> = self.chain_dofs.iter().copied().zip(q.iter().copied()).collect();
        self.set_coords(world, &values);
    }

    /// World pose of a URDF link's body.
    pub fn link_pose(&self, world: &PhysicsWorld, link: &str) -> Option<Isometry3<f64>> {
        self.bodies.get(link).and_then(|h| world.bodies.get(*h)).map(|b| pose_to_na(b.position()))
    }
}
