//! The encoders: what a robot's controller reads of its joints.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::cell::{Cell, Which};

impl Cell {
    /// Encoder readings of a robot's chain joints (rad): physical joint value, plus the zero
    /// offset, plus the gearbox wind-up `tau / k_joint` of the torque the joint carries, plus
    /// Gaussian noise in counts, quantised to whole counts. The torque is the Cartesian
    /// float's applied command while B floats (applied exactly, as couples), else the true
    /// robot's gravity holding torque at rest (a stiff joint motor's spring law would count
    /// its solver deficit as torque: 22 N m on A's vertical first joint, which carries none;
    /// Rapier keeps no multibody motor impulses to read instead). The clasp's own load, a few
    /// tenths of a newton, is left out.
    pub fn read_encoders(&self, which: Which, sensors: &crate::scene::Sensors, rng: &mut ChaCha8Rng) -> Vec<f64> {
        let robot = self.robot(which);
        let q = robot.q_phys(&self.world);
        let g_base = robot.sim.world_from_base.rotation.inverse() * self.gravity;
        let holding = robot.true_gravity_torques(&q, &g_base);
        let count = if sensors.encoder_counts_per_rev > 0.0 {
            std::f64::consts::TAU / sensors.encoder_counts_per_rev
        } else {
            0.0
        };
        q.iter()
            .enumerate()
            .map(|(i, qi)| {
                let mut theta = qi + robot.zero_offsets[i];
                if sensors.joint_stiffness_nm_per_rad > 0.0 {
                    let effort = robot.nominal.chain.joints()[i].effort;
                    // at rest the damper adds nothing
                    let mut tau = if robot.cartesian_float() { robot.float_torques[i] } else { holding[i] };
                    if effort > 0.0 {
                        tau = tau.clamp(-effort, effort);
                    }
                    theta += tau / sensors.joint_stiffness_nm_per_rad;
                }
                if count > 0.0 {
                    theta += sensors.encoder_noise_counts * gaussian(rng) * count;
                    theta = (theta / count).round() * count;
                }
                theta
            })
            .collect()
    }
}

/// Draws a standard normal sample (the one place the sensor noise comes from).
pub fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}
