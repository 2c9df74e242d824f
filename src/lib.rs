//! handclasp: base-frame calibration of coordinated industrial robots by "handclasps"
//! (Gan & Dai, Robotics and Autonomous Systems, 2011), beside the optimal estimators, with
//! a Rapier physics testbed.
//!
//! Stages, in the order data flows: [`data`] (CSV in) → [`kinematics`] (URDF, FK) →
//! [`calib`] (pure math) → [`report`].
#![warn(missing_docs)]

pub mod calib;
pub mod cell;
pub mod cli;
pub mod data;
pub mod geometry;
pub mod gripper;
pub mod kinematics;
pub mod output;
pub mod plan;
#[cfg(feature = "record")]
pub mod record;
pub mod report;
#[cfg(feature = "sim")]
pub mod run;
pub mod scene;
#[cfg(feature = "sim")]
pub mod sim;
pub mod streams;
#[cfg(feature = "sim")]
pub mod stress;
#[cfg(feature = "sim")]
pub mod validate;
