//! One robot in the cell: its nominal and true models, its simulated arm, its TCP body and
//! its fingers, built from the scene's robot (the true robot's kinematic errors, the masses
//! checked before Rapier sees them).

use nalgebra::{Isometry3, Vector3};
use rapier3d::prelude::*;

use super::settings::SimSettings;
use super::{SimArm, SimError};
use crate::kinematics::{Chain, GravityModel, RobotModel};
use crate::scene::RobotSpec;

/// One robot: its nominal model (what the controller and the calibration know), its true
/// model (what the physics simulates), and its simulated body.
pub struct Robot {
    /// How its collision geometry is simulated, when not all primitives from the URDF (meshes
    /// as hulls, or an arm without collisions), for every report.
    pub geometry_note: Option<String>,
    /// Nominal model.
    pub nominal: RobotModel,
    /// True model (nominal plus the scene's kinematic errors).
    pub truth: RobotModel,
    /// Simulated arm.
    pub sim: SimArm,
    /// Encoder zero offsets (rad), 0 when kinematic errors are off.
    pub zero_offsets: Vec<f64>,
    /// Commanded joint values (encoder coordinates) and velocities.
    pub(super) command: Vec<f64>,
    /// Commanded joint velocities.
    pub(super) command_vel: Vec<f64>,
    /// Stiffness and damping scale per joint (1 = stiff).
    pub(super) gain_scale: Vec<(f64, f64)>,
    /// Whether gravity is being compensated now.
    pub(super) gravity_ff: bool,
    /// Finger joints (B only) and their commands.
    pub(super) fingers: Vec<Finger>,
    /// While the gripper is closed: the grip force (N). Each finger is pushed along its closing
    /// axis with it, as a force pair between the finger and the palm (a force-controlled
    /// gripper's drive: an applied force is exact, where a stiff servo's force falls short by
    /// a solver deficit that differs between the fingers), and each finger's servo holds it at
    /// the fingers' mean position, so the two stay synchronised as a parallel gripper's.
    pub(super) grip_force_n: Option<f64>,
    /// URDF link name of the body carrying the TCP, and the fixed TCP offset from it.
    pub tcp_body: (String, Isometry3<f64>),
    /// Per-link masses and chains, for gravity compensation.
    pub(super) gravity_model: GravityModel,
    /// The true robot's, for the torque its joints carry.
    pub(super) true_gravity: GravityModel,
    /// The Cartesian float while it is on.
    pub(super) cartesian: Option<CartesianFloat>,
    /// Per chain joint: the bodies of its child and parent links and its axis in the child
    /// body's frame, to apply a joint torque as a couple on the two bodies.
    pub(super) joint_bodies: Vec<(RigidBodyHandle, RigidBodyHandle, Vector3<f64>)>,
    /// Joint torques (N m) last commanded by the Cartesian float, chain order.
    pub(super) float_torques: Vec<f64>,
    /// Whether user forces were applied to its bodies last step (so they must be reset).
    pub(super) forced: bool,
}

/// A Cartesian spring at the TCP, in the nominal model's base frame (what the controller
/// knows): the reference pose is where B was commanded when the float began.
#[derive(Debug, Clone)]
pub(super) struct CartesianFloat {
    pub(super) base_from_reference: Isometry3<f64>,
    pub(super) translation_n_per_m: Vector3<f64>,
    pub(super) rotation_nm_per_rad: Vector3<f64>,
    pub(super) damping: f64,
}

/// A finger on its spring.
#[derive(Debug, Clone)]
pub struct Finger {
    /// URDF joint name.
    pub name: String,
    /// Where it lives.
    pub dof: super::DofRef,
    /// Position target (m) while the gripper is open or closing.
    pub(super) target: f64,
    /// The target last applied (m): `target`, or the closed grip's.
    pub(super) applied_target: f64,
    /// Target velocity (m/s).
    pub(super) target_vel: f64,
    /// Stiffness (N/m).
    pub stiffness: f64,
    /// Damping (N s/m).
    pub damping: f64,
    /// Stiffness and damping holding the closed fingers at their mean (N/m, N s/m).
    pub sync: (f64, f64),
    /// Force limit (N).
    pub max_force: f64,
    /// URDF link of the finger.
    pub link: String,
    /// Its colliders.
    pub colliders: Vec<ColliderHandle>,
    /// The finger's body, the body it slides on, and its closing axis in the finger body's frame.
    pub bodies: (RigidBodyHandle, RigidBodyHandle, Vector3<f64>),
}

/// The true robot: each chain joint's origin lengthened by its error (along the origin).
pub(super) fn perturbed(model: &RobotModel, errors_m: &[f64]) -> urdf_rs::Robot {
    let mut robot = model.robot.clone();
    for (cj, e) in model.chain.joints().iter().zip(errors_m) {
        if let Some(j) = robot.joints.iter_mut().find(|j| j.name == cj.name) {
            let v = Vector3::from(j.origin.xyz.0);
            let n = v.norm();
            if n > 1e-9 && *e != 0.0 {
                let w = v * ((n + e) / n);
                j.origin.xyz.0 = [w.x, w.y, w.z];
            }
        }
    }
    robot
}

pub(super) fn body_of(robot: &urdf_rs::Robot, sim: &SimArm, tip: &str) -> Result<(String, Isometry3<f64>), SimError> {
    let mut link = tip.to_string();
    loop {
        if sim.bodies.contains_key(&link) {
            let off = Chain::new(robot, &link, tip)
                .map_err(|e| SimError::Model { robot: sim.label.clone(), message: e.to_string() })?
                .base_from_tip(&[]);
            return Ok((link, off));
        }
        match robot.joints.iter().find(|j| j.child.link == link) {
            Some(j) => link = j.parent.link.clone(),
            None => {
                return Err(SimError::Model { robot: sim.label.clone(), message: format!("no body carries `{tip}`") });
            }
        }
    }
}

pub(super) fn colliders_of(world: &PhysicsWorld, sim: &SimArm, links: Option<&[String]>) -> Vec<ColliderHandle> {
    let mut out = Vec::new();
    let mut names: Vec<&String> = sim.bodies.keys().collect();
    names.sort();
    for name in names {
        if links.is_some_and(|l| !l.contains(name)) {
            continue;
        }
        if let Some(b) = world.bodies.get(sim.bodies[name]) {
            out.extend(b.colliders().iter().copied());
        }
    }
    out
}

/// Refuses a link that a movable joint drives without mass or without rotational inertia: the
/// multibody's mass matrix would be singular (or its motion arbitrary), and a run would pass
/// on physics that is not there.
pub(super) fn check_masses(model: &RobotModel, label: &str) -> Result<(), SimError> {
    use urdf_rs::JointType;
    for j in &model.robot.joints {
        if matches!(j.joint_type, JointType::Fixed | JointType::Floating | JointType::Planar) {
            continue;
        }
        let Some(link) = model.robot.links.iter().find(|l| l.name == j.child.link) else { continue };
        let (m, i) = (link.inertial.mass.value, &link.inertial.inertia);
        let file = if model.chain.joints().iter().any(|c| c.name == j.name) {
            model.arm_path.display().to_string()
        } else {
            model.tool_path.as_ref().map_or_else(|| model.arm_path.display().to_string(), |p| p.display().to_string())
        };
        if !(m.is_finite() && m > 0.0) {
            return Err(SimError::Model {
                robot: label.into(),
                message: format!(
                    "{file}: link `{}` (moved by joint `{}`) has mass {m}: every moving link needs a positive \
                     `<inertial><mass>`",
                    link.name, j.name
                ),
            });
        }
        if ![i.ixx, i.iyy, i.izz].iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(SimError::Model {
                robot: label.into(),
                message: format!(
                    "{file}: link `{}` (moved by joint `{}`) has inertia ixx {}, iyy {}, izz {}: every moving link \
                     needs a positive `<inertial><inertia>` diagonal",
                    link.name, j.name, i.ixx, i.iyy, i.izz
                ),
            });
        }
    }
    Ok(())
}

/// What a report says of a robot's collision geometry: the meshes simulated as convex hulls
/// (how many, and how much volume their hulls add), or an arm simulated without collisions.
pub(super) fn geometry_note(
    label: &str,
    collision: crate::geometry::Collision,
    shapes: &[crate::geometry::LinkShape],
) -> Option<String> {
    if collision == crate::geometry::Collision::None {
        return Some(format!(
            "robot {label}: simulated WITHOUT collision shapes on its arm (collision = \"none\"): only its tool collides"
        ));
    }
    let meshes: Vec<&crate::geometry::MeshInfo> = shapes.iter().filter_map(|s| s.mesh.as_ref()).collect();
    if meshes.is_empty() {
        return None;
    }
    let ratios: Vec<f64> = meshes.iter().map(|m| m.hull_over_mesh).filter(|r| r.is_finite()).collect();
    let range = if ratios.is_empty() {
        "open meshes: no volume to compare".to_string()
    } else {
        let (lo, hi) = ratios.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
        format!("hull / mesh volume {lo:.2} to {hi:.2}")
    };
    Some(format!("robot {label}: {} collision meshes simulated as their convex hulls ({range})", meshes.len()))
}

impl Robot {
    pub(super) fn new(
        world: &mut PhysicsWorld,
        spec: &RobotSpec,
        settings: &SimSettings,
        label: &str,
    ) -> Result<Robot, SimError> {
        let model_err =
            |e: crate::kinematics::KinematicsError| SimError::Model { robot: label.into(), message: e.to_string() };
        let nominal = spec.model().map_err(model_err)?;
        if spec.home.len() != nominal.chain.dof() {
            return Err(SimError::Model {
                robot: label.into(),
                message: format!("home_rad has {} values, the arm has {} joints", spec.home.len(), nominal.chain.dof()),
            });
        }
        check_masses(&nominal, label)?;
        let on = settings.sensors.kinematic_errors;
        let errors: Vec<f64> = if on { spec.link_length_errors_m.clone() } else { vec![0.0; spec.home.len()] };
        let zero_offsets = if on { spec.zero_offsets_rad.clone() } else { vec![0.0; spec.home.len()] };
        let mut true_robot = perturbed(&nominal, &errors);
        if spec.tcp_error_m != Vector3::zeros() {
            // a wrongly taught TCP: the real tool's centre is off the nominal one, in the TCP frame
            let tip = nominal.chain.tip();
            let Some(j) = true_robot.joints.iter_mut().find(|j| j.child.link == tip) else {
                return Err(SimError::Model {
                    robot: label.into(),
                    message: format!("tcp_error_mm: the TCP `{tip}` has no parent joint to move"),
                });
            };
            if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                return Err(SimError::Model {
                    robot: label.into(),
                    message: format!("tcp_error_mm: the TCP `{tip}` hangs on a moving joint `{}`", j.name),
                });
            }
            let origin = crate::kinematics::origin_isometry(j.origin.xyz.0, j.origin.rpy.0);
            let moved = origin.translation.vector + origin.rotation * spec.tcp_error_m;
            j.origin.xyz.0 = [moved.x, moved.y, moved.z];
        }
        let true_robot = true_robot;
        let truth = RobotModel {
            chain: Chain::new(&true_robot, nominal.chain.base(), nominal.chain.tip()).map_err(model_err)?,
            robot: true_robot,
            ..nominal.clone()
        };
        let shapes = crate::geometry::collision_shapes(&nominal, &settings.packages, spec.collision)
            .map_err(|e| SimError::Model { robot: label.into(), message: e.to_string() })?;
        let sim = SimArm::insert(world, &truth, spec.world_from_base, label, &shapes)?;
        let tcp_body = body_of(&truth.robot, &sim, truth.chain.tip())?;
        // masses of the nominal model, for the controller's gravity compensation; of the true
        // one, for what the gearboxes carry (the encoders' wind-up)
        let gravity_model = GravityModel::new(&nominal);
        let true_gravity = GravityModel::new(&truth);
        let n = spec.home.len();
        let mut fingers = Vec::new();
        let tool_links = crate::geometry::tool_links(&nominal);
        for j in &nominal.robot.joints {
            let is_chain = nominal.chain.joints().iter().any(|c| c.name == j.name);
            let movable = !matches!(j.joint_type, urdf_rs::JointType::Fixed);
            // the arm's own movable joints off the chain (a Panda's hand fingers behind the
            // flange named): held where they are, at 0 within their limits, by a stiff servo
            if movable && !is_chain && !tool_links.contains(&j.child.link) {
                if let Some(d) = sim.dofs.get(&j.name)
                    && let Some((mb, link)) = world.multibody_joints.get_mut(d.handle)
                    && let Some(l) = mb.link_mut(link)
                {
                    let (k, c) = if j.joint_type == urdf_rs::JointType::Prismatic {
                        (settings.controller.finger_stiffness_n_per_m, settings.controller.finger_damping_ns_per_m)
                    } else {
                        (settings.controller.arm_stiffness_nm_per_rad, settings.controller.arm_damping_nms_per_rad)
                    };
                    let hold = 0f64.clamp(j.limit.lower.min(j.limit.upper), j.limit.upper.max(j.limit.lower));
                    let data = &mut l.joint.data;
                    data.set_motor_model(d.joint_axis(), MotorModel::ForceBased);
                    data.set_motor(d.joint_axis(), hold as Real, 0.0, k as Real, c as Real);
                }
                continue;
            }
            if j.joint_type == urdf_rs::JointType::Prismatic && !is_chain {
                let missing =
                    || SimError::Model { robot: label.into(), message: format!("finger `{}` has no bodies", j.name) };
                let (child, child_off) = body_of(&truth.robot, &sim, &j.child.link)?;
                let (parent, _) = body_of(&truth.robot, &sim, &j.parent.link)?;
                let handle = |l: &str| sim.bodies.get(l).copied().ok_or_else(missing);
                let axis = child_off.rotation * Vector3::from(j.axis.xyz.0).normalize();
                fingers.push(Finger {
                    bodies: (handle(&child)?, handle(&parent)?, axis),
                    name: j.name.clone(),
                    dof: sim.dofs[&j.name],
                    target: j.limit.lower,
                    applied_target: j.limit.lower,
                    target_vel: 0.0,
                    stiffness: settings.controller.finger_stiffness_n_per_m,
                    damping: settings.controller.finger_damping_ns_per_m,
                    sync: (
                        settings.controller.finger_sync_stiffness_n_per_m,
                        settings.controller.finger_sync_damping_ns_per_m,
                    ),
                    max_force: if j.limit.effort > 0.0 { j.limit.effort } else { 40.0 },
                    link: j.child.link.clone(),
                    colliders: colliders_of(world, &sim, Some(std::slice::from_ref(&j.child.link))),
                });
            }
        }
        let mut joint_bodies = Vec::with_capacity(n);
        for cj in nominal.chain.joints() {
            let missing =
                || SimError::Model { robot: label.into(), message: format!("joint `{}` has no bodies", cj.name) };
            let j = truth.robot.joints.iter().find(|j| j.name == cj.name).ok_or_else(missing)?;
            let (child, child_off) = body_of(&truth.robot, &sim, &j.child.link)?;
            let (parent, _) = body_of(&truth.robot, &sim, &j.parent.link)?;
            let handle = |l: &str| sim.bodies.get(l).copied().ok_or_else(missing);
            joint_bodies.push((handle(&child)?, handle(&parent)?, child_off.rotation * Vector3::from(j.axis.xyz.0)));
        }
        let home_phys: Vec<f64> = spec.home.iter().zip(&zero_offsets).map(|(q, o)| q - o).collect();
        sim.set_chain_q(world, &home_phys);
        Ok(Robot {
            geometry_note: geometry_note(label, spec.collision, &shapes),
            nominal,
            truth,
            sim,
            zero_offsets,
            command: spec.home.clone(),
            command_vel: vec![0.0; n],
            gain_scale: vec![(1.0, 1.0); n],
            gravity_ff: false,
            fingers,
            tcp_body,
            gravity_model,
            true_gravity,
            grip_force_n: None,
            cartesian: None,
            joint_bodies,
            float_torques: vec![0.0; n],
            forced: false,
        })
    }

    /// Whether the Cartesian float is on (its torques are then the joints' load).
    pub fn cartesian_float(&self) -> bool {
        self.cartesian.is_some()
    }

    /// Whether the robot floats now (joint or Cartesian soft float).
    pub fn floating(&self) -> bool {
        self.cartesian.is_some() || self.gain_scale.iter().any(|g| g.0 < 1.0)
    }

    /// Encoder-side joint values the controller sees (physical plus zero offset), chain order.
    pub fn q_encoder(&self, world: &PhysicsWorld) -> Vec<f64> {
        self.q_phys(world).iter().zip(&self.zero_offsets).map(|(q, o)| q + o).collect()
    }

    /// Physical joint values (rad), chain order.
    pub fn q_phys(&self, world: &PhysicsWorld) -> Vec<f64> {
        self.sim.chain_q(world)
    }

    /// True TCP pose in the world (from the simulated bodies).
    pub fn tcp_world(&self, world: &PhysicsWorld) -> Isometry3<f64> {
        let (link, off) = &self.tcp_body;
        // invariant: `body_of` found the body at construction, and bodies are never removed
        self.sim.link_pose(world, link).expect("the TCP's body exists") * off
    }

    /// Gravity holding torques of the nominal model at nominal joint values `q` (N m), chain order.
    pub fn gravity_torques(&self, q: &[f64], gravity_in_base: &Vector3<f64>) -> Vec<f64> {
        self.gravity_model.holding_torques(q, gravity_in_base)
    }

    /// The true robot's masses (its holding torques wind the gearboxes up).
    pub fn true_gravity(&self) -> &GravityModel {
        &self.true_gravity
    }

    /// Gravity holding torques of the true robot at physical joint values `q` (N m): what its
    /// joints carry at rest, which winds their gearboxes up (the encoders' model).
    pub fn true_gravity_torques(&self, q: &[f64], gravity_in_base: &Vector3<f64>) -> Vec<f64> {
        self.true_gravity.holding_torques(q, gravity_in_base)
    }
}

/// Whether `link` belongs to the tool (the flange's descendants).
pub(super) fn is_tool_link(model: &RobotModel, link: &str) -> bool {
    // a link of the tool: below the flange
    let Some(flange) = &model.flange else { return false };
    let mut cur = link.to_string();
    loop {
        if cur == *flange {
            return link != flange;
        }
        match model.robot.joints.iter().find(|j| j.child.link == cur) {
            Some(j) => cur = j.parent.link.clone(),
            None => return false,
        }
    }
}
