//! The gravity holding torques of a robot from its URDF inertials: what its joints carry at
//! rest, for a controller's gravity compensation and for the gearbox wind-up that joint
//! compliance identification models.

use nalgebra::{Point3, Vector3};

use super::{Chain, JointKind, RobotModel};

/// A link's mass, its centre in the link frame, the chain from the base to the link, and for
/// each of that chain's joints its index in the robot's chain (`None` for a tool joint).
#[derive(Debug, Clone)]
struct MassChain {
    mass: f64,
    com: Vector3<f64>,
    chain: Chain,
    arm_index: Vec<Option<usize>>,
}

/// Every massive link of a robot (arm and tool) on its chain from the base.
#[derive(Debug, Clone)]
pub struct GravityModel {
    masses: Vec<MassChain>,
    dof: usize,
}

impl GravityModel {
    /// The masses of `model`'s links (links the base does not carry, such as those fixed to
    /// the base itself, hold no joint and are left out). A tool's moving joints (a gripper's
    /// fingers) count at zero.
    pub fn new(model: &RobotModel) -> GravityModel {
        let mut masses = Vec::new();
        for l in &model.robot.links {
            let m = l.inertial.mass.value;
            if m <= 0.0 || !m.is_finite() {
                continue;
            }
            if let Ok(chain) = Chain::new(&model.robot, model.chain.base(), &l.name) {
                let arm_index =
                    chain.joints().iter().map(|j| model.chain.joints().iter().position(|a| a.name == j.name)).collect();
                masses.push(MassChain { mass: m, com: Vector3::from(l.inertial.origin.xyz.0), chain, arm_index });
            }
        }
        GravityModel { masses, dof: model.chain.dof() }
    }

    /// The torques (N m, or N for a prismatic joint) that hold the robot still against gravity
    /// at joint values `q` (chain order), with `gravity_in_base` (m/s^2) in its base frame.
    pub fn holding_torques(&self, q: &[f64], gravity_in_base: &Vector3<f64>) -> Vec<f64> {
        assert_eq!(q.len(), self.dof, "joint vector length (invariant: checked by the caller)");
        let mut tau = vec![0.0; q.len()];
        for mc in &self.masses {
            let sub_q: Vec<f64> = mc.arm_index.iter().map(|i| i.map_or(0.0, |i| q[i])).collect();
            let com = mc.chain.base_from_tip(&sub_q) * Point3::from(mc.com);
            let weight = gravity_in_base * mc.mass;
            for ((i, (axis, point)), j) in mc.arm_index.iter().zip(mc.chain.joint_frames(&sub_q)).zip(mc.chain.joints())
            {
                if let Some(i) = i {
                    // the generalised gravity force of this mass on joint i, and the torque that holds it
                    tau[*i] -= match j.kind {
                        JointKind::Prismatic => axis.dot(&weight),
                        _ => axis.cross(&(com.coords - point)).dot(&weight),
                    };
                }
            }
        }
        tau
    }
}

/// Both robots' holding torques at each clasp from their URDF masses, the encoder readings
/// standing in for the link values (the wind-up is 1e-4 rad): robot A with gravity
/// `gravity_in_a` (m/s^2, in its base), robot B with it turned into base B by an estimate of
/// `base_a_from_base_b`'s rotation.
pub fn clasp_holding_torques(
    a: &GravityModel,
    b: &GravityModel,
    clasps: &[(&[f64], &[f64])],
    gravity_in_a: &Vector3<f64>,
    base_a_from_base_b: &nalgebra::UnitQuaternion<f64>,
) -> Vec<(Vec<f64>, Vec<f64>)> {
    let g_b = base_a_from_base_b.inverse() * gravity_in_a;
    clasps.iter().map(|(qa, qb)| (a.holding_torques(qa, gravity_in_a), b.holding_torques(qb, &g_b))).collect()
}
