//! Robot kinematics from URDF, in nalgebra f64: serial chains, forward kinematics, the
//! geometric Jacobian, inverse kinematics, and joint readings to clasp points.
//!
//! Knows nothing of the simulator: the same chains serve a user's real robots.

mod chain;
mod error;
mod ik;
mod model;
mod pairs;

pub use chain::{Chain, ChainJoint, JointCorrections, JointKind, NO_LINK_LENGTH_M, corrected_urdf, origin_isometry};
pub use error::KinematicsError;
pub use ik::{IkOptions, IkResult, solve_ik};
pub use model::{ChainSpec, RobotModel, attach_tool, parse_urdf, read_urdf};
pub use pairs::pairs_from_readings;
mod synthetic;
pub use synthetic::{SyntheticRobot, clasp_readings, reach};
mod gravity;
pub use gravity::{GravityModel, clasp_holding_torques};
