//! The testbed's own settings: what the simulator reads of a scene, typed, without the file
//! (its path, text and overrides stay with the scene reader). A setting the cell cannot use
//! is a [`SettingError`] naming its field; [`SimError::located`] places it on the scene
//! file's line.

use nalgebra::Isometry3;

use super::SimError;
use crate::geometry::PackagePaths;
use crate::plan::{PlanMotion, SettingError, TargetLimits};
use crate::scene::{Aiming, Controller, Disturbance, Motion, Physics, RobotSpec, Scene, Sensors};

/// Everything the testbed reads.
#[derive(Debug, Clone, PartialEq)]
pub struct SimSettings {
    /// The scene's seed (the encoders' noise and the guess are salted from it).
    pub seed: u64,
    /// Robot A (the probe).
    pub a: RobotSpec,
    /// Robot B (the gripper).
    pub b: RobotSpec,
    /// A cell's other robots, standing still at home, by name.
    pub bystanders: Vec<(String, RobotSpec)>,
    /// Where `package://` meshes are found.
    pub packages: PackagePaths,
    /// The nominal guess of base A from base B (B's first aim).
    pub nominal_base_a_from_base_b: Isometry3<f64>,
    /// The physics.
    pub physics: Physics,
    /// The controllers.
    pub controller: Controller,
    /// The motion.
    pub motion: Motion,
    /// The encoders.
    pub sensors: Sensors,
    /// How B aims through the clasps so far.
    pub aiming: Aiming,
    /// The load during a clasp.
    pub disturbance: Disturbance,
    /// Joint-limit and singularity margins (B's re-planned approach keeps them).
    pub limits: TargetLimits,
}

impl SimSettings {
    /// A scene's testbed settings.
    pub fn of(scene: &Scene) -> SimSettings {
        SimSettings {
            seed: scene.seed,
            a: scene.a.clone(),
            b: scene.b.clone(),
            bystanders: scene.bystanders.clone(),
            packages: scene.packages.clone(),
            nominal_base_a_from_base_b: scene.nominal_base_a_from_base_b,
            physics: scene.physics.clone(),
            controller: scene.controller.clone(),
            motion: scene.motion.clone(),
            sensors: scene.sensors.clone(),
            aiming: scene.aiming,
            disturbance: scene.disturbance.clone(),
            limits: scene.limits.clone(),
        }
    }

    /// The true `base_a_from_base_b` (the bases' poses in the world).
    pub fn truth_base_a_from_base_b(&self) -> Isometry3<f64> {
        self.a.world_from_base.inverse() * self.b.world_from_base
    }

    /// The parts of the motion B's re-planned approach takes.
    pub fn plan_motion(&self) -> PlanMotion {
        self.motion.plan_motion()
    }
}

impl SimError {
    /// This error with a setting's field placed on its line of `scene`'s file.
    pub fn located(self, scene: &Scene) -> SimError {
        match self {
            SimError::Setting(SettingError { field, message }) => SimError::Scene(scene.error(&field, message)),
            other => other,
        }
    }
}
