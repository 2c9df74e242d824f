//! The ground truth of a clasp, measured on the simulated bodies (never seen by the
//! calibration: `run` compares them).

use nalgebra::{Isometry3, Point3, Vector3};

use super::cell::Cell;

/// Ground truth of one clasp, from the simulated bodies.
#[derive(Debug, Clone, PartialEq)]
pub struct ClaspTruth {
    /// True probe centre (world, m).
    pub probe_world: Point3<f64>,
    /// True clasp centre of B's gripper (world, m).
    pub clasp_world: Point3<f64>,
    /// True probe centre in A's true base frame.
    pub probe_in_base_a: Point3<f64>,
    /// True clasp centre in B's true base frame.
    pub clasp_in_base_b: Point3<f64>,
    /// Clasp centre minus probe centre (world, m).
    pub misalignment_m: Vector3<f64>,
    /// The same in B's clasp frame (its TCP: x, y closing, z along the tool), m.
    pub misalignment_in_clasp_m: Vector3<f64>,
    /// How far the probe centre moved in the clasp frame (B's TCP) between the fingers'
    /// first grip and the reading (m): mostly the grooves centring it.
    pub centring_m: f64,
    /// How far the contacts slid along the finger surfaces while B floated (m): the
    /// tangential relative speed at each finger-probe contact integrated over the float,
    /// averaged over the contacts.
    pub slip_m: f64,
    /// Mean finger force at the reading (N): the applied grip force plus the servo's.
    pub grip_force_n: f64,
    /// Time from floating to settled (s).
    pub settle_s: f64,
}

/// The probe centre (A's true TCP) in the world.
pub fn probe_centre(cell: &Cell) -> Point3<f64> {
    Point3::from(cell.a.tcp_world(&cell.world).translation.vector)
}

/// B's clasp frame (its true TCP) in the world.
pub fn clasp_frame(cell: &Cell) -> Isometry3<f64> {
    cell.b.tcp_world(&cell.world)
}

/// The mean finger force now (N): the applied grip force plus each finger's servo force,
/// capped at its effort.
pub fn grip_force(cell: &Cell) -> f64 {
    cell.b
        .fingers
        .iter()
        .map(|f| {
            let servo = f.sync.0 * (f.applied_target - cell.b.sim.coord(&cell.world, &f.dof));
            (servo + cell.b.grip_force_n.unwrap_or(0.0)).min(f.max_force)
        })
        .sum::<f64>()
        / cell.b.fingers.len().max(1) as f64
}

/// The probe centre in each finger body's frame (m): what moves when the probe slides on
/// the fingers, unlike the clasp frame, which the fingers move in along their joints.
pub fn probe_in_fingers(cell: &Cell) -> Vec<Point3<f64>> {
    let probe = probe_centre(cell);
    cell.b
        .fingers
        .iter()
        .filter_map(|f| cell.world.bodies.get(f.bodies.0))
        .map(|b| super::convert::pose_to_na(b.position()).inverse() * probe)
        .collect()
}
