//! Joint readings to clasp point pairs: each robot's nominal forward kinematics to its TCP.

use crate::data::ClaspPair;
use crate::data::JointReadings;

use super::{KinematicsError, RobotModel};
use nalgebra::Point3;

/// The TCP of A and of B at each clasp, in their own base frames.
pub fn pairs_from_readings(
    a: &RobotModel,
    b: &RobotModel,
    readings: &JointReadings,
) -> Result<Vec<ClaspPair>, KinematicsError> {
    readings
        .clasps
        .iter()
        .map(|c| {
            a.chain.check_q(&c.q_a)?;
            b.chain.check_q(&c.q_b)?;
            let p_in_a = Point3::from(a.chain.base_from_tip(&c.q_a).translation.vector);
            let p_in_b = Point3::from(b.chain.base_from_tip(&c.q_b).translation.vector);
            Ok(ClaspPair::new(c.id.clone(), p_in_a, p_in_b))
        })
        .collect()
}
