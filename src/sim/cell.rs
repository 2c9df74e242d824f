//! The virtual cell: the Rapier world with both arms (the "true" robots), their joint
//! controllers and fingers, and the sensor model. Everything time-dependent steps here.
//!
//! Controllers are joint-space PD motors (`MotorModel::ForceBased`, N m/rad) in encoder
//! coordinates: the controller commands `theta` and the motor drives the physical joint to
//! `theta - zero_offset`, bounded by the URDF effort. Gravity compensation, when on, is a
//! feed-forward torque applied as a shift of the motor target (`tau / k`), computed from the
//! nominal model's masses as a real controller would.

use nalgebra::{Isometry3, Vector3};

use rapier3d::prelude::*;

use super::convert::{pose_to_na, vec_to_glam};
use super::{SimArm, SimError};
use crate::kinematics::{Chain, GravityModel, RobotModel};
use crate::scene::{GravityCompensation, Pushed, RobotSpec, Scene, SoftFloat, SoftFloatJoints};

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
    gravity_model: GravityModel,
    /// The true robot's, for the torque its joints carry.
    true_gravity: GravityModel,
    /// The Cartesian float while it is on.
    cartesian: Option<CartesianFloat>,
    /// Per chain joint: the bodies of its child and parent links and its axis in the child
    /// body's frame, to apply a joint torque as a couple on the two bodies.
    joint_bodies: Vec<(RigidBodyHandle, RigidBodyHandle, Vector3<f64>)>,
    /// Joint torques (N m) last commanded by the Cartesian float, chain order.
    pub(super) float_torques: Vec<f64>,
    /// Whether user forces were applied to its bodies last step (so they must be reset).
    forced: bool,
}

/// A Cartesian spring at the TCP, in the nominal model's base frame (what the controller
/// knows): the reference pose is where B was commanded when the float began.
#[derive(Debug, Clone)]
struct CartesianFloat {
    base_from_reference: Isometry3<f64>,
    translation_n_per_m: Vector3<f64>,
    rotation_nm_per_rad: Vector3<f64>,
    damping: f64,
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

/// The cell.
pub struct Cell {
    /// The physics.
    pub world: PhysicsWorld,
    /// Where the robots' `package://` meshes are found (for the recordings).
    pub packages: crate::geometry::PackagePaths,
    /// Robot A (probe).
    pub a: Robot,
    /// Robot B (gripper).
    pub b: Robot,
    /// Simulated time (s).
    pub time_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Arm stiffness (N m/rad) and damping.
    stiffness: f64,
    damping: f64,
    /// Gravity in the world.
    pub(super) gravity: Vector3<f64>,
    /// Colliders of A's probe and of B's fingers.
    pub probe_colliders: Vec<ColliderHandle>,
    /// Finger colliders.
    pub finger_colliders: Vec<ColliderHandle>,
    /// Every collider of A, and of B.
    pub colliders_a: Vec<ColliderHandle>,
    /// Every collider of B.
    pub colliders_b: Vec<ColliderHandle>,
    /// The load on a tool now (body, world force, torque).
    load: Option<(Pushed, Vector3<f64>, Vector3<f64>)>,
    /// The fingers' mean stroke on a seated ball (m), from the gripper's and the probe's
    /// collision geometry ([`crate::plan::seated_stroke_m`]): the controller's seat check.
    pub seated_stroke_m: f64,
    /// The cell's other robots, standing still at their home: their collision shapes at that
    /// pose as fixed colliders (a braked robot), by name.
    pub bystanders: Vec<(String, Vec<ColliderHandle>)>,
}

/// The true robot: each chain joint's origin lengthened by its error (along the origin).
fn perturbed(model: &RobotModel, errors_m: &[f64]) -> urdf_rs::Robot {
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

fn body_of(robot: &urdf_rs::Robot, sim: &SimArm, tip: &str) -> Result<(String, Isometry3<f64>), SimError> {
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

fn colliders_of(world: &PhysicsWorld, sim: &SimArm, links: Option<&[String]>) -> Vec<ColliderHandle> {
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
fn check_masses(model: &RobotModel, label: &str) -> Result<(), SimError> {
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
fn geometry_note(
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
    fn new(world: &mut PhysicsWorld, spec: &RobotSpec, scene: &Scene, label: &str) -> Result<Robot, SimError> {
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
        let on = scene.sensors.kinematic_errors;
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
        let shapes = crate::geometry::collision_shapes(&nominal, &scene.packages, spec.collision)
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
                        (scene.controller.finger_stiffness, scene.controller.finger_damping)
                    } else {
                        (scene.controller.arm_stiffness, scene.controller.arm_damping)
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
                    stiffness: scene.controller.finger_stiffness,
                    damping: scene.controller.finger_damping,
                    sync: (scene.controller.finger_sync_stiffness, scene.controller.finger_sync_damping),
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

    /// The Cartesian float's joint torques at encoder-side joint values `q`:
    /// `tau = J^T (K_t (p_ref - p); K_r θ)`, with the stiffness diagonal in the TCP's frame and
    /// `θ` the rotation vector from the current to the reference orientation (base frame).
    fn cartesian_torques(&self, f: &CartesianFloat, q: &[f64]) -> Vec<f64> {
        let chain = &self.nominal.chain;
        let x = chain.base_from_tip(q);
        let r = x.rotation;
        let stiff = |k: &Vector3<f64>, v: Vector3<f64>| r * k.component_mul(&(r.inverse() * v));
        let force = stiff(&f.translation_n_per_m, f.base_from_reference.translation.vector - x.translation.vector);
        let moment = stiff(&f.rotation_nm_per_rad, (f.base_from_reference.rotation * r.inverse()).scaled_axis());
        let wrench = nalgebra::Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
        (chain.jacobian(q).transpose() * wrench).iter().copied().collect()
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

/// Whether a world has left physics after a step: a body the solver quarantined, a
/// non-finite pose or velocity, or a body faster than `max_speed_m_s`; says which and how.
pub fn world_diverged(world: &PhysicsWorld, max_speed_m_s: f64) -> Option<String> {
    if !world.quarantine().bodies().is_empty() {
        return Some(format!("{} bodies with a non-finite state", world.quarantine().bodies().len()));
    }
    for (_, b) in world.bodies.iter() {
        let (p, v) = (b.translation(), b.linvel());
        if !(p.is_finite() && v.is_finite()) || f64::from(v.length()) > max_speed_m_s {
            return Some(format!("a body at {p:?} m moving at {:.3e} m/s", v.length()));
        }
    }
    None
}

/// An empty world with a scene's physics settings: the one place they are set, for the cell
/// and for the `validate` experiments alike.
pub fn world_for(p: &crate::scene::Physics) -> PhysicsWorld {
    let mut world = PhysicsWorld { gravity: vec_to_glam(&p.gravity), ..Default::default() };
    world.integration_parameters.dt = p.dt_s as f32;
    world.integration_parameters.num_solver_iterations = p.solver_iterations;
    world.integration_parameters.contact_softness.natural_frequency = p.contact_natural_frequency_hz as f32;
    // A pair whose relative pose moved less than this since its last full narrow-phase update
    // keeps its contact points, and with them the friction rows' tangential anchor (the
    // points' drift since then): regenerated every step, the anchor restarts each step and a
    // held clasp creeps by what one step leaves (docs/validate.md). The distances read
    // back are computed from the points and the poses now (`contact_dist_now`), not the
    // narrow phase's, which recycling leaves as old as the pair's last full update.
    world.integration_parameters.contact_recycling = p.contact_recycle_mm > 0.0;
    world.integration_parameters.normalized_contact_recycle_distance = (p.contact_recycle_mm * 1e-3) as f32;
    world.integration_parameters.num_internal_pgs_iterations = p.pgs_iterations;
    // Rapier solves friction only in its unbiased relaxation passes when it has any: in the
    // clasp (four contacts between two multibodies) the friction then stays at its seating
    // value while a load grows, and two of the six load senses hold a third to a half of
    // Coulomb's capacity. Without them friction is solved with the contacts' tangential
    // anchor in the biased pass (docs/validate.md).
    world.integration_parameters.num_internal_stabilization_iterations = p.stabilization_iterations;
    // Rapier steps a multibody contact's two friction rows each by its own effective mass,
    // and a sliding contact's friction then points against the slip weighted by those masses,
    // not against the slip (`examples/cross_slip.rs`); the patched solver can step both by one
    // (`vendor/rapier3d/PATCH.md`), a setting of this world's integration parameters.
    world.integration_parameters.coulomb_friction_projection =
        p.friction_projection == crate::scene::FrictionProjection::Coulomb;
    world
}

/// The cell's simulation left the finite or plausible: when, and the state that says so.
#[derive(Debug, Clone, PartialEq)]
pub struct Diverged {
    /// Simulated time (s).
    pub t_s: f64,
    /// What is wrong.
    pub state: DivergedState,
}

/// The state a divergence was seen in.
#[derive(Debug, Clone, PartialEq)]
pub enum DivergedState {
    /// Rapier quarantined these bodies (`A link`, ...): their state is not finite.
    NonFinite(Vec<String>),
    /// A body of robot `robot` is not finite or moves faster than 50 m/s.
    Runaway {
        /// `A` or `B`.
        robot: String,
        /// Its position (m), as Rapier holds it.
        position: [f32; 3],
        /// Its velocity (m/s).
        velocity: [f32; 3],
    },
}

impl std::fmt::Display for Diverged {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the simulation diverged at t = {:.3} s", self.t_s)?;
        match &self.state {
            DivergedState::NonFinite(names) => write!(f, ": non-finite state of {}", names.join(", ")),
            DivergedState::Runaway { robot, position: p, velocity: v } => write!(
                f,
                " (robot {robot}: position Vec3({:?}, {:?}, {:?}), velocity Vec3({:?}, {:?}, {:?}))",
                p[0], p[1], p[2], v[0], v[1], v[2]
            ),
        }
    }
}

impl std::error::Error for Diverged {}

/// A bystander's true joint values at its home (its encoders read `home_rad`).
pub fn bystander_joints(spec: &RobotSpec, scene: &Scene) -> Vec<f64> {
    if scene.sensors.kinematic_errors {
        spec.home.iter().zip(&spec.zero_offsets_rad).map(|(q, o)| q - o).collect()
    } else {
        spec.home.clone()
    }
}

/// A robot standing still at its home: its collision shapes there, fixed in the world.
fn bystander(
    world: &mut PhysicsWorld,
    spec: &RobotSpec,
    scene: &Scene,
    name: &str,
) -> Result<Vec<ColliderHandle>, SimError> {
    let model = spec.model().map_err(|e| SimError::Model { robot: name.into(), message: e.to_string() })?;
    let geometry = crate::plan::RobotGeometry::new(name, &model, &scene.packages, spec.collision)
        .map_err(|e| SimError::Model { robot: name.into(), message: e.to_string() })?;
    let q = bystander_joints(spec, scene);
    Ok(geometry
        .shapes_at(&q, 0.0)
        .into_iter()
        .map(|(x, shape)| {
            let c =
                ColliderBuilder::new(shape).position(super::convert::pose_to_glam(&(spec.world_from_base * x))).build();
            world.insert_collider(c, None)
        })
        .collect())
}

impl Cell {
    /// Builds the cell of a scene.
    pub fn new(scene: &Scene) -> Result<Cell, SimError> {
        let mut world = world_for(&scene.physics);
        let p = &scene.physics;
        let a = Robot::new(&mut world, &scene.a, scene, "A")?;
        let b = Robot::new(&mut world, &scene.b, scene, "B")?;
        if b.fingers.is_empty() {
            return Err(SimError::Model {
                robot: "B".into(),
                message: format!("the tool `{}` has no prismatic finger joint to clasp with", scene.b.tool.display()),
            });
        }
        if let Some(f) = b.fingers.iter().find(|f| scene.controller.grip_force_n > f.max_force) {
            return Err(SimError::Scene(scene.error(
                "controller.grip_force_n",
                format!(
                    "{} N is more than finger joint `{}` of `{}` can push ({} N, its URDF effort limit)",
                    scene.controller.grip_force_n,
                    f.name,
                    scene.b.tool.display(),
                    f.max_force
                ),
            )));
        }
        let seated_stroke_m =
            crate::plan::seated_stroke_m(&a.nominal, &b.nominal, &scene.packages).map_err(|e| match e {
                crate::plan::PlanError::Geometry { robot, link, message } => {
                    SimError::Model { robot, message: format!("the clasp cannot seat: link `{link}`: {message}") }
                }
                e => SimError::Model { robot: "B".into(), message: format!("the clasp cannot seat: {e}") },
            })?;
        if let Some(stated) = scene.controller.seated_stroke_m
            && (stated - seated_stroke_m).abs() > crate::plan::SEATED_STROKE_TOLERANCE_M
        {
            return Err(SimError::Scene(scene.error(
                "controller.seated_stroke_m",
                format!(
                    "{stated} m, but the fingers of `{}` seat the ball of `{}` at {seated_stroke_m:.5} m (from \
                     their collision geometry): leave the key out, or correct it",
                    scene.b.tool.display(),
                    scene.a.tool.display()
                ),
            )));
        }
        let probe_links: Vec<String> =
            a.truth.robot.links.iter().filter(|l| is_tool_link(&a.truth, &l.name)).map(|l| l.name.clone()).collect();
        let finger_links: Vec<String> = b.fingers.iter().map(|f| f.link.clone()).collect();
        let probe_colliders = colliders_of(&world, &a.sim, Some(&probe_links));
        let finger_colliders = colliders_of(&world, &b.sim, Some(&finger_links));
        let colliders_a = colliders_of(&world, &a.sim, None);
        let colliders_b = colliders_of(&world, &b.sim, None);
        for h in &finger_colliders {
            if let Some(c) = world.colliders.get_mut(*h) {
                c.set_friction(p.finger_friction as f32);
                c.set_friction_combine_rule(CoefficientCombineRule::Multiply);
            }
        }
        for h in &probe_colliders {
            if let Some(c) = world.colliders.get_mut(*h) {
                c.set_friction(p.probe_friction as f32);
                c.set_friction_combine_rule(CoefficientCombineRule::Multiply);
            }
        }
        let mut cell = Cell {
            packages: scene.packages.clone(),
            world,
            a,
            b,
            time_s: 0.0,
            steps: 0,
            stiffness: scene.controller.arm_stiffness,
            damping: scene.controller.arm_damping,
            gravity: p.gravity,
            probe_colliders,
            finger_colliders,
            colliders_a,
            colliders_b,
            load: None,
            seated_stroke_m,
            bystanders: Vec::new(),
        };
        for (name, spec) in &scene.bystanders {
            let colliders = bystander(&mut cell.world, spec, scene, name)?;
            cell.bystanders.push((name.clone(), colliders));
        }
        if scene.controller.gravity_compensation == GravityCompensation::Always {
            cell.a.gravity_ff = true;
            cell.b.gravity_ff = true;
        }
        cell.apply_motors();
        Ok(cell)
    }

    /// Sets B's soft-float mode on or off. The Cartesian float holds B's TCP at the pose
    /// its command reaches through the nominal model.
    pub fn set_soft_float(&mut self, ctl: &crate::scene::Controller, on: bool) {
        let n = self.b.command.len();
        let first = match (ctl.soft_float, ctl.soft_float_joints) {
            (SoftFloat::Cartesian { .. }, _) => n,
            (SoftFloat::Joint, SoftFloatJoints::Wrist) => n.saturating_sub(3),
            (SoftFloat::Joint, SoftFloatJoints::All) => 0,
        };
        for (i, s) in self.b.gain_scale.iter_mut().enumerate() {
            *s = if on && i >= first { (ctl.soft_float_scale, ctl.soft_float_damping_scale) } else { (1.0, 1.0) };
        }
        self.b.cartesian = match ctl.soft_float {
            SoftFloat::Cartesian { translation_n_per_m, rotation_nm_per_rad } if on => Some(CartesianFloat {
                base_from_reference: self.b.nominal.chain.base_from_tip(&self.b.command),
                translation_n_per_m,
                rotation_nm_per_rad,
                damping: self.damping * ctl.soft_float_damping_scale,
            }),
            _ => None,
        };
        self.b.gravity_ff = match ctl.gravity_compensation {
            GravityCompensation::Always => true,
            GravityCompensation::SoftFloat => on,
            GravityCompensation::Never => false,
        };
    }

    /// The load acting now (body, world force N, torque N m), if any.
    pub fn load(&self) -> Option<(Pushed, Vector3<f64>, Vector3<f64>)> {
        self.load
    }

    /// Sets the load (world force in N at the tool centre, torque in N m) on B's gripper or
    /// A's probe from the next step on, replacing the last; `None` removes it.
    pub fn set_load(&mut self, load: Option<(Pushed, Vector3<f64>, Vector3<f64>)>) {
        self.load = load;
    }

    /// The external forces of the next step, all set anew (Rapier keeps user forces until
    /// they are reset): the load, and the joint torques of the Cartesian float (gravity
    /// compensation plus the spring), each as a couple on its joint's child and parent
    /// bodies, which is a generalised force on that joint alone.
    fn apply_forces(&mut self) {
        for (which, robot) in [(Pushed::Probe, &self.a), (Pushed::Gripper, &self.b)] {
            let couples = robot.cartesian.as_ref().map(|_| &robot.float_torques);
            let active = couples.is_some() || self.load.is_some_and(|l| l.0 == which) || robot.grip_force_n.is_some();
            if !active && !robot.forced {
                continue;
            }
            for h in robot.sim.bodies.values() {
                if let Some(b) = self.world.bodies.get_mut(*h) {
                    b.reset_forces(false);
                    b.reset_torques(false);
                }
            }
            if let Some(tau) = couples {
                for ((child, parent, axis), t) in robot.joint_bodies.iter().zip(tau) {
                    let Some(rot) = self.world.bodies.get(*child).map(|b| pose_to_na(b.position()).rotation) else {
                        continue;
                    };
                    let torque = vec_to_glam(&(rot * axis * *t));
                    if let Some(b) = self.world.bodies.get_mut(*child) {
                        b.add_torque(torque, true);
                    }
                    if let Some(b) = self.world.bodies.get_mut(*parent) {
                        b.add_torque(-torque, true);
                    }
                }
            }
            if let Some(grip) = robot.grip_force_n {
                for f in &robot.fingers {
                    let (finger, palm, axis) = f.bodies;
                    let Some((rot, com)) =
                        self.world.bodies.get(finger).map(|b| (b.position().rotation, b.center_of_mass()))
                    else {
                        continue;
                    };
                    let force = rot * vec_to_glam(&(axis * grip.min(f.max_force)));
                    if let Some(b) = self.world.bodies.get_mut(finger) {
                        b.add_force_at_point(force, com, true);
                    }
                    if let Some(b) = self.world.bodies.get_mut(palm) {
                        b.add_force_at_point(-force, com, true);
                    }
                }
            }
            if let Some((_, force, torque)) = self.load.filter(|l| l.0 == which) {
                let (link, off) = &robot.tcp_body;
                let Some(&h) = robot.sim.bodies.get(link) else { continue };
                // the tool centre moves: the point of application is looked up every step
                // invariant: the TCP's body exists (`body_of` at construction)
                let tcp = robot.sim.link_pose(&self.world, link).expect("the TCP's body exists") * off;
                if let Some(b) = self.world.bodies.get_mut(h) {
                    b.add_force_at_point(vec_to_glam(&force), vec_to_glam(&tcp.translation.vector), true);
                    b.add_torque(vec_to_glam(&torque), true);
                }
            }
        }
        let forced = |w: Pushed, r: &Robot| {
            r.cartesian.is_some() || self.load.is_some_and(|l| l.0 == w) || r.grip_force_n.is_some()
        };
        self.a.forced = forced(Pushed::Probe, &self.a);
        self.b.forced = forced(Pushed::Gripper, &self.b);
    }

    /// Pushes the commands of both robots into the joint motors. Under the Cartesian float a
    /// joint's motor is a pure damper, and the float's torque plus gravity (at the joint values
    /// the encoders see now, clamped to the joint's effort) is an external couple.
    pub fn apply_motors(&mut self) {
        for which in [Which::A, Which::B] {
            let robot = self.robot(which);
            let g_base = robot.sim.world_from_base.rotation.inverse() * self.gravity;
            let q_now = robot.cartesian.as_ref().map(|_| robot.q_encoder(&self.world));
            let tau = if robot.gravity_ff {
                robot.gravity_torques(q_now.as_deref().unwrap_or(&robot.command), &g_base)
            } else {
                vec![0.0; robot.command.len()]
            };
            let float = match (&robot.cartesian, &q_now) {
                (Some(f), Some(q)) => Some((robot.cartesian_torques(f, q), f.damping)),
                _ => None,
            };
            let mut settings = Vec::new();
            for (i, d) in robot.sim.chain_dofs.iter().enumerate() {
                let effort = robot.nominal.chain.joints()[i].effort;
                let axis = d.joint_axis();
                match &float {
                    Some((_, c)) => {
                        // the torque itself is applied as a couple (`apply_forces`): a target
                        // velocity of tau / c would leave part of it to the solver's iterations
                        settings.push((*d, axis, 0.0, 0.0, 0.0, *c, effort));
                    }
                    None => {
                        let k = self.stiffness * robot.gain_scale[i].0;
                        let c = self.damping * robot.gain_scale[i].1;
                        let target = robot.command[i] - robot.zero_offsets[i] + tau[i] / k;
                        settings.push((*d, axis, target, robot.command_vel[i], k, c, effort));
                    }
                }
            }
            let finger_q: Vec<f64> = robot.fingers.iter().map(|f| robot.sim.coord(&self.world, &f.dof)).collect();
            let closed_at = robot.grip_force_n.map(|_| finger_q.iter().sum::<f64>() / finger_q.len().max(1) as f64);
            for f in &robot.fingers {
                settings.push((
                    f.dof,
                    f.dof.joint_axis(),
                    closed_at.unwrap_or(f.target),
                    if closed_at.is_some() { 0.0 } else { f.target_vel },
                    if closed_at.is_some() { f.sync.0 } else { f.stiffness },
                    if closed_at.is_some() { f.sync.1 } else { f.damping },
                    f.max_force,
                ));
            }
            let efforts: Vec<f64> = robot.nominal.chain.joints().iter().map(|j| j.effort).collect();
            let float_torques = float.map(|(t, _)| {
                t.iter()
                    .zip(&tau)
                    .zip(&efforts)
                    .map(|((a, b), e)| if *e > 0.0 { (a + b).clamp(-e, *e) } else { a + b })
                    .collect()
            });
            for (d, axis, target, vel, k, c, max) in settings {
                if let Some((mb, link)) = self.world.multibody_joints.get_mut(d.handle)
                    && let Some(l) = mb.link_mut(link)
                {
                    let data = &mut l.joint.data;
                    data.set_motor_model(axis, MotorModel::ForceBased);
                    data.set_motor(axis, target as Real, vel as Real, k as Real, c as Real);
                    data.set_motor_max_force(axis, if max > 0.0 { max as Real } else { Real::MAX });
                }
            }
            let robot = self.robot_mut(which);
            if let Some(t) = closed_at {
                robot.fingers.iter_mut().for_each(|f| f.applied_target = t);
            } else {
                robot.fingers.iter_mut().for_each(|f| f.applied_target = f.target);
            }
            robot.float_torques = float_torques.unwrap_or_else(|| vec![0.0; robot.command.len()]);
        }
    }

    /// One of the robots.
    pub fn robot(&self, which: Which) -> &Robot {
        match which {
            Which::A => &self.a,
            Which::B => &self.b,
        }
    }

    /// One of the robots, mutably.
    pub fn robot_mut(&mut self, which: Which) -> &mut Robot {
        match which {
            Which::A => &mut self.a,
            Which::B => &mut self.b,
        }
    }

    /// What must come to rest before the readings are taken, with a name for messages:
    /// both TCPs through the nominal models at the encoder-side joint values (m, base
    /// frames), as the calibration will see them, and the finger coordinates (m). A rotation
    /// of B's gripper about the probe ball leaves all of them unchanged, as it leaves the
    /// clasp point, so a slow wrist drift at the friction limit does not hold up a reading.
    pub fn settle_coords(&self) -> Vec<(String, f64)> {
        let mut v = Vec::with_capacity(8 + self.b.fingers.len());
        for (label, r) in [("A", &self.a), ("B", &self.b)] {
            let p = r.nominal.chain.base_from_tip(&r.q_encoder(&self.world)).translation.vector;
            for (axis, x) in ["x", "y", "z"].iter().zip(p.iter()) {
                v.push((format!("{label}'s TCP {axis}"), *x));
            }
        }
        for f in &self.b.fingers {
            v.push((format!("B {}", f.name), self.b.sim.coord(&self.world, &f.dof)));
        }
        v
    }
}

/// A finger-probe contact pair: both colliders' raw handle parts (index, generation).
pub type ContactKey = (u32, u32, u32, u32);

/// One finger-probe contact: the poses of its two bodies and its point and normal (world).
#[derive(Debug, Clone, Copy)]
pub struct ContactFrame {
    /// The first collider's body.
    pub body1: Isometry3<f64>,
    /// The second collider's body.
    pub body2: Isometry3<f64>,
    /// The deepest contact point.
    pub point: nalgebra::Point3<f64>,
    /// The contact normal.
    pub normal: Vector3<f64>,
}

/// Robot A or B.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// Robot A (probe).
    A,
    /// Robot B (gripper).
    B,
}

impl Cell {
    /// One physics step; refuses a diverging simulation.
    pub fn step(&mut self) -> Result<(), Diverged> {
        self.apply_motors();
        self.apply_forces();
        self.world.step();
        self.time_s += self.world.integration_parameters.dt as f64;
        self.steps += 1;
        let q = self.world.quarantine();
        if !q.bodies().is_empty() {
            let names: Vec<String> = q
                .bodies()
                .iter()
                .filter_map(|h| {
                    [&self.a, &self.b].iter().find_map(|r| {
                        r.sim.bodies.iter().find(|(_, b)| *b == h).map(|(n, _)| format!("{} {n}", r.sim.label))
                    })
                })
                .collect();
            return Err(Diverged { t_s: self.time_s, state: DivergedState::NonFinite(names) });
        }
        for robot in [&self.a, &self.b] {
            for h in robot.sim.bodies.values() {
                if let Some(b) = self.world.bodies.get(*h) {
                    let v = b.linvel();
                    let p = b.translation();
                    if !(p.is_finite() && v.is_finite()) || v.length() > 50.0 {
                        return Err(Diverged {
                            t_s: self.time_s,
                            state: DivergedState::Runaway {
                                robot: robot.sim.label.clone(),
                                position: [p.x, p.y, p.z],
                                velocity: [v.x, v.y, v.z],
                            },
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Whether any finger touches the probe now.
    pub fn fingers_touch_probe(&self) -> bool {
        self.contact_between(&self.finger_colliders, &self.probe_colliders)
    }

    /// Whether any collider of `first` has an active contact with any of `second`.
    pub fn contact_between(&self, first: &[ColliderHandle], second: &[ColliderHandle]) -> bool {
        self.world.narrow_phase.contact_pairs().any(|p| {
            touching(&self.world.colliders, p)
                && ((first.contains(&p.collider1) && second.contains(&p.collider2))
                    || (first.contains(&p.collider2) && second.contains(&p.collider1)))
        })
    }

    /// Contacts between A and B other than finger-probe ones, or of A or B with a bystander
    /// (a collision).
    pub fn arm_collision(&self) -> bool {
        self.bystander_collision().is_some()
            || self.world.narrow_phase.contact_pairs().any(|p| {
                let ab = (self.colliders_a.contains(&p.collider1) && self.colliders_b.contains(&p.collider2))
                    || (self.colliders_a.contains(&p.collider2) && self.colliders_b.contains(&p.collider1));
                let grip = (self.finger_colliders.contains(&p.collider1)
                    || self.finger_colliders.contains(&p.collider2))
                    && (self.probe_colliders.contains(&p.collider1) || self.probe_colliders.contains(&p.collider2));
                ab && !grip && touching(&self.world.colliders, p)
            })
    }

    /// The links of A and B that touch now other than at the grip (`None` when none do), for
    /// a collision's message.
    pub fn touching_links(&self) -> Option<(String, String)> {
        let link_of = |robot: &Robot, h: ColliderHandle| -> Option<String> {
            let body = self.world.colliders.get(h)?.parent()?;
            robot.sim.bodies.iter().find(|(_, b)| **b == body).map(|(n, _)| n.clone())
        };
        self.world.narrow_phase.contact_pairs().find_map(|p| {
            if !touching(&self.world.colliders, p) {
                return None;
            }
            let grip = (self.finger_colliders.contains(&p.collider1) || self.finger_colliders.contains(&p.collider2))
                && (self.probe_colliders.contains(&p.collider1) || self.probe_colliders.contains(&p.collider2));
            if grip {
                return None;
            }
            let (a, b) = if self.colliders_a.contains(&p.collider1) && self.colliders_b.contains(&p.collider2) {
                (p.collider1, p.collider2)
            } else if self.colliders_a.contains(&p.collider2) && self.colliders_b.contains(&p.collider1) {
                (p.collider2, p.collider1)
            } else {
                return None;
            };
            Some((link_of(&self.a, a)?, link_of(&self.b, b)?))
        })
    }

    /// The bystander that A or B touches now, if any.
    pub fn bystander_collision(&self) -> Option<&str> {
        if self.bystanders.is_empty() {
            return None;
        }
        self.world.narrow_phase.contact_pairs().find_map(|p| {
            let ours = |h: &ColliderHandle| self.colliders_a.contains(h) || self.colliders_b.contains(h);
            let (other, mine) = (p.collider1, p.collider2);
            let hit =
                |by: &ColliderHandle| self.bystanders.iter().find(|(_, cs)| cs.contains(by)).map(|(n, _)| n.as_str());
            let name = if ours(&mine) {
                hit(&other)
            } else if ours(&other) {
                hit(&mine)
            } else {
                None
            }?;
            touching(&self.world.colliders, p).then_some(name)
        })
    }

    /// The finger-probe contact pairs that touch now, each with its deepest contact now.
    fn touching_grip_pairs(&self) -> impl Iterator<Item = (&ContactPair, &ContactManifold, &Contact)> {
        self.world.narrow_phase.contact_pairs().filter_map(|p| {
            let f1 = self.finger_colliders.contains(&p.collider1) && self.probe_colliders.contains(&p.collider2);
            let f2 = self.finger_colliders.contains(&p.collider2) && self.probe_colliders.contains(&p.collider1);
            if !(f1 || f2) {
                return None;
            }
            deepest_now(&self.world.colliders, p).filter(|(_, _, d)| *d <= TOUCH_M).map(|(m, c, _)| (p, m, c))
        })
    }

    /// Each touching finger-probe contact now, keyed by the collider pair (raw handle parts,
    /// for a deterministic order): the poses of the two colliders' bodies and the deepest
    /// contact point and normal (world).
    pub fn grip_contact_frames(&self) -> Vec<(ContactKey, ContactFrame)> {
        let mut out = Vec::new();
        for (p, m, contact) in self.touching_grip_pairs() {
            let (Some(c1), Some(c2)) = (self.world.colliders.get(p.collider1), self.world.colliders.get(p.collider2))
            else {
                continue;
            };
            let (Some(b1), Some(b2)) = (
                c1.parent().and_then(|h| self.world.bodies.get(h)),
                c2.parent().and_then(|h| self.world.bodies.get(h)),
            ) else {
                continue;
            };
            let at = pose_to_na(c1.position()) * nalgebra::Point3::from(super::convert::vec_to_na(contact.local_p1));
            let (a1, g1) = p.collider1.into_raw_parts();
            let (a2, g2) = p.collider2.into_raw_parts();
            out.push((
                (a1, g1, a2, g2),
                ContactFrame {
                    body1: pose_to_na(b1.position()),
                    body2: pose_to_na(b2.position()),
                    point: at,
                    normal: super::convert::vec_to_na(m.data.normal),
                },
            ));
        }
        out.sort_by_key(|a| a.0);
        out
    }

    /// Contact points and impulses between fingers and probe (world, m; N s).
    pub fn grip_contacts(&self) -> Vec<(Vector3<f64>, Vector3<f64>)> {
        let mut out = Vec::new();
        for (p, _, contact) in self.touching_grip_pairs() {
            if let Some(c) = self.world.colliders.get(p.collider1) {
                let pose = pose_to_na(c.position());
                let imp = super::convert::vec_to_na(p.total_impulse());
                let local = super::convert::vec_to_na(contact.local_p1);
                out.push(((pose * nalgebra::Point3::from(local)).coords, imp));
            }
        }
        out
    }
}

/// Separation (m) under which two colliders count as touching. Rapier's solver contacts
/// include speculative ones centimetres apart, so "has an active contact" is no touch test.
pub const TOUCH_M: f64 = 2e-4;

fn touching(colliders: &ColliderSet, p: &ContactPair) -> bool {
    deepest_now(colliders, p).is_some_and(|(_, _, d)| d <= TOUCH_M)
}

/// A contact's separation now (m, negative when the shapes overlap): its two points carried
/// by the colliders' poses now, along the manifold's normal. Equal to the narrow phase's
/// `dist` when the pair was updated this step; a recycled pair's `dist` is as old as its
/// last full update.
pub(crate) fn contact_dist_now(
    colliders: &ColliderSet,
    p: &ContactPair,
    m: &ContactManifold,
    c: &Contact,
) -> Option<f64> {
    let (c1, c2) = (colliders.get(p.collider1)?, colliders.get(p.collider2)?);
    let sub = m.subshape_poses.as_deref();
    let pose1 = pose_to_na(c1.position()) * sub.and_then(|s| s.pos1).map_or(Isometry3::identity(), |q| pose_to_na(&q));
    let pose2 = pose_to_na(c2.position()) * sub.and_then(|s| s.pos2).map_or(Isometry3::identity(), |q| pose_to_na(&q));
    let p1 = pose1 * nalgebra::Point3::from(super::convert::vec_to_na(c.local_p1));
    let p2 = pose2 * nalgebra::Point3::from(super::convert::vec_to_na(c.local_p2));
    let n1 = pose1.rotation * super::convert::vec_to_na(m.local_n1);
    Some((p2 - p1).dot(&n1))
}

/// The pair's deepest contact now: its manifold, the contact and its separation now (m).
fn deepest_now<'a>(colliders: &ColliderSet, p: &'a ContactPair) -> Option<(&'a ContactManifold, &'a Contact, f64)> {
    let mut best: Option<(&ContactManifold, &Contact, f64)> = None;
    for m in p.manifolds() {
        for c in &m.points {
            if let Some(d) = contact_dist_now(colliders, p, m, c)
                && best.is_none_or(|b| d < b.2)
            {
                best = Some((m, c, d));
            }
        }
    }
    best
}

fn is_tool_link(model: &RobotModel, link: &str) -> bool {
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
