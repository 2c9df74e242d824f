//! The virtual cell: the Rapier world with both arms (the "true" robots), their joint
//! controllers and fingers, and the sensor model. Everything time-dependent steps here.
//! The controllers are in [`super::controller`], the contacts in [`super::contacts`].

use nalgebra::Vector3;
use rapier3d::prelude::*;

use super::SimError;
use super::robot::{Robot, colliders_of, is_tool_link};
use super::settings::SimSettings;
use super::world::{Diverged, DivergedState, world_for};
use crate::plan::SettingError;
use crate::scene::{GravityCompensation, Pushed, RobotSpec, Sensors};

/// The cell.
pub struct Cell {
    /// The physics.
    pub(super) world: PhysicsWorld,
    /// Where the robots' `package://` meshes are found (for the recordings).
    pub(super) packages: crate::geometry::PackagePaths,
    /// Robot A (probe).
    pub(super) a: Robot,
    /// Robot B (gripper).
    pub(super) b: Robot,
    /// Simulated time (s).
    pub(super) time_s: f64,
    /// Steps taken.
    pub(super) steps: u64,
    /// Arm stiffness (N m/rad) and damping.
    pub(super) stiffness: f64,
    pub(super) damping: f64,
    /// Gravity in the world.
    pub(super) gravity: Vector3<f64>,
    /// Colliders of A's probe and of B's fingers.
    pub(super) probe_colliders: Vec<ColliderHandle>,
    /// Finger colliders.
    pub(super) finger_colliders: Vec<ColliderHandle>,
    /// Every collider of A, and of B.
    pub(super) colliders_a: Vec<ColliderHandle>,
    /// Every collider of B.
    pub(super) colliders_b: Vec<ColliderHandle>,
    /// The load on a tool now (body, world force, torque).
    pub(super) load: Option<(Pushed, Vector3<f64>, Vector3<f64>)>,
    /// The fingers' mean stroke on a seated ball (m), from the gripper's and the probe's
    /// collision geometry ([`crate::plan::seated_stroke_m`]): the controller's seat check.
    pub(super) seated_stroke_m: f64,
    /// The cell's other robots, standing still at their home: their collision shapes at that
    /// pose as fixed colliders (a braked robot), by name.
    pub(super) bystanders: Vec<(String, Vec<ColliderHandle>)>,
}

/// A bystander's true joint values at its home (its encoders read `home_rad`).
pub fn bystander_joints(spec: &RobotSpec, sensors: &Sensors) -> Vec<f64> {
    if sensors.kinematic_errors {
        spec.home.iter().zip(&spec.zero_offsets_rad).map(|(q, o)| q - o).collect()
    } else {
        spec.home.clone()
    }
}

/// A robot standing still at its home: its collision shapes there, fixed in the world.
pub(super) fn bystander(
    world: &mut PhysicsWorld,
    spec: &RobotSpec,
    settings: &SimSettings,
    name: &str,
) -> Result<Vec<ColliderHandle>, SimError> {
    let model = spec.model().map_err(|e| SimError::Model { robot: name.into(), message: e.to_string() })?;
    let geometry = crate::plan::RobotGeometry::new(name, &model, &settings.packages, spec.collision)
        .map_err(|e| SimError::Model { robot: name.into(), message: e.to_string() })?;
    let q = bystander_joints(spec, &settings.sensors);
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
    pub fn new(settings: &SimSettings) -> Result<Cell, SimError> {
        let mut world = world_for(&settings.physics);
        let p = &settings.physics;
        let a = Robot::new(&mut world, &settings.a, settings, "A")?;
        let b = Robot::new(&mut world, &settings.b, settings, "B")?;
        if b.fingers.is_empty() {
            return Err(SimError::Model {
                robot: "B".into(),
                message: format!(
                    "the tool `{}` has no prismatic finger joint to clasp with",
                    settings.b.tool.display()
                ),
            });
        }
        if let Some(f) = b.fingers.iter().find(|f| settings.controller.grip_force_n > f.max_force) {
            return Err(SimError::Setting(SettingError::new(
                "controller.grip_force_n",
                format!(
                    "{} N is more than finger joint `{}` of `{}` can push ({} N, its URDF effort limit)",
                    settings.controller.grip_force_n,
                    f.name,
                    settings.b.tool.display(),
                    f.max_force
                ),
            )));
        }
        let seated_stroke_m =
            crate::plan::seated_stroke_m(&a.nominal, &b.nominal, &settings.packages).map_err(|e| match e {
                crate::plan::PlanError::Geometry { robot, link, message } => {
                    SimError::Model { robot, message: format!("the clasp cannot seat: link `{link}`: {message}") }
                }
                e => SimError::Model { robot: "B".into(), message: format!("the clasp cannot seat: {e}") },
            })?;
        if let Some(stated) = settings.controller.seated_stroke_m
            && (stated - seated_stroke_m).abs() > crate::plan::SEATED_STROKE_TOLERANCE_M
        {
            return Err(SimError::Setting(SettingError::new(
                "controller.seated_stroke_m",
                format!(
                    "{stated} m, but the fingers of `{}` seat the ball of `{}` at {seated_stroke_m:.5} m (from \
                     their collision geometry): leave the key out, or correct it",
                    settings.b.tool.display(),
                    settings.a.tool.display()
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
            packages: settings.packages.clone(),
            world,
            a,
            b,
            time_s: 0.0,
            steps: 0,
            stiffness: settings.controller.arm_stiffness_nm_per_rad,
            damping: settings.controller.arm_damping_nms_per_rad,
            gravity: p.gravity,
            probe_colliders,
            finger_colliders,
            colliders_a,
            colliders_b,
            load: None,
            seated_stroke_m,
            bystanders: Vec::new(),
        };
        for (name, spec) in &settings.bystanders {
            let colliders = bystander(&mut cell.world, spec, settings, name)?;
            cell.bystanders.push((name.clone(), colliders));
        }
        if settings.controller.gravity_compensation == GravityCompensation::Always {
            cell.a.gravity_ff = true;
            cell.b.gravity_ff = true;
        }
        cell.apply_motors();
        Ok(cell)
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

/// Robot A or B.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Which {
    /// Robot A (probe).
    A,
    /// Robot B (gripper).
    B,
}

impl Cell {
    /// Robot A (the probe), read only: the cell's state changes only through its methods.
    pub fn a(&self) -> &Robot {
        &self.a
    }

    /// Robot B (the gripper), read only.
    pub fn b(&self) -> &Robot {
        &self.b
    }

    /// The Rapier world, read only (for what a recording or a trace inspects).
    pub fn physics(&self) -> &PhysicsWorld {
        &self.world
    }

    /// Where the robots' `package://` meshes are found.
    pub fn packages(&self) -> &crate::geometry::PackagePaths {
        &self.packages
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The physics step (s).
    pub fn dt_s(&self) -> f64 {
        self.world.integration_parameters.dt as f64
    }

    /// The fingers' mean stroke on a seated ball (m).
    pub fn seated_stroke_m(&self) -> f64 {
        self.seated_stroke_m
    }

    /// Places a robot's arm at joint values `q` (encoder coordinates: the physical joints at
    /// `q` less the zero offsets), at rest, and commands it to hold there.
    pub fn place_arm(&mut self, which: Which, q: &[f64]) {
        let robot = match which {
            Which::A => &mut self.a,
            Which::B => &mut self.b,
        };
        let physical: Vec<f64> = q.iter().zip(&robot.zero_offsets).map(|(q, o)| q - o).collect();
        robot.sim.set_chain_q(&mut self.world, &physical);
        robot.set_command(q);
    }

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
}
