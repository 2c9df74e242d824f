//! The Rapier testbed: two URDF arms as multibody chains, compliant clasps, encoders.
//!
//! The only module that knows Rapier (glam `f32`); it talks to the rest of the crate in
//! nalgebra `f64` through [`convert`].

mod arm;
mod cell;
mod contacts;
mod controller;
pub mod convert;
pub mod cross_slip;
mod events;
mod outcome;
pub mod rig;
mod robot;
mod sensors;
mod sequence;
mod settings;
mod timing;
mod truth;
mod vendored;
mod world;

pub use arm::{DofRef, SimArm};
pub use cell::{Cell, Which, bystander_joints};
pub use contacts::{ContactFrame, TOUCH_M};
pub use events::{Event, Judgement, NoObserver, Observer, Phase};
pub use outcome::{ClaspFailure, ClaspRecord, FailureKind};
pub use robot::{Finger, Robot};
pub use sequence::{SimRun, run_clasps, running_estimate};
pub use settings::SimSettings;
pub use timing::StepTimer;
pub use truth::{ClaspTruth, SlipMeter, clasp_frame, probe_centre, probe_in_fingers};
pub use world::{Diverged, DivergedState, world_diverged, world_for};

/// An error of the simulator.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A robot model cannot be simulated.
    #[error("robot {robot}: {message}")]
    Model {
        /// Robot label.
        robot: String,
        /// What is wrong.
        message: String,
    },
    /// A scene field the simulator checks against the models is wrong.
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// A setting the testbed cannot use, by its field ([`SimError::located`] places it on
    /// the scene file's line).
    #[error(transparent)]
    Setting(#[from] crate::plan::SettingError),
    /// The simulation of an experiment diverged: its measurement would be no measurement.
    #[error("{experiment}: the simulation diverged ({message})")]
    Diverged {
        /// The experiment (and axis) whose simulation diverged.
        experiment: String,
        /// What is wrong.
        message: String,
    },
}
