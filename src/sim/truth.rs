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
    /// How far the contacts slid along the finger surfaces while B floated (m): at each
    /// finger-probe contact the probe's tangential motion relative to the finger, from the
    /// bodies' poses ([`SlipMeter`]), averaged over the contacts.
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

/// Steps over which [`SlipMeter`] takes each contact's displacement: 12 steps (50 ms at the
/// default 240 Hz), so that the positions' last-bit noise (a few hundredths of a micrometre a
/// step) is not summed step by step into a distance.
const SLIP_WINDOW_STEPS: usize = 12;

/// How far the finger-probe contacts slid along the fingers: at each contact, the motion of
/// the probe's material point there relative to the finger, less its part along the normal,
/// taken from the bodies' poses every [`SLIP_WINDOW_STEPS`] steps and summed, averaged over the
/// contacts. The bodies' poses, not the solver's velocities: those read tens of um/s of sliding
/// at a clasp whose bodies do not move from one step to the next.
#[derive(Debug, Default)]
pub struct SlipMeter {
    contacts: Vec<(super::contacts::ContactKey, SlipAnchor)>,
    steps: usize,
}

#[derive(Debug)]
struct SlipAnchor {
    /// The second body in the first's frame when the window began, and now.
    start: Isometry3<f64>,
    now: Isometry3<f64>,
    /// The contact point in the second body's frame and the normal in the first's.
    point_in_2: Point3<f64>,
    normal_in_1: Vector3<f64>,
    slid_m: f64,
}

impl SlipAnchor {
    fn new(f: &super::contacts::ContactFrame) -> SlipAnchor {
        let rel = f.body1.inverse() * f.body2;
        SlipAnchor {
            start: rel,
            now: rel,
            point_in_2: f.body2.inverse() * f.point,
            normal_in_1: f.body1.rotation.inverse() * f.normal,
            slid_m: 0.0,
        }
    }

    /// The tangential displacement of the window so far (m).
    fn open_m(&self) -> f64 {
        let d = self.now * self.point_in_2 - self.start * self.point_in_2;
        (d - self.normal_in_1 * d.dot(&self.normal_in_1)).norm()
    }
}

impl SlipMeter {
    /// Takes the cell's contacts after a step.
    pub fn step(&mut self, cell: &Cell) {
        self.steps += 1;
        let close = self.steps.is_multiple_of(SLIP_WINDOW_STEPS);
        for (key, f) in cell.grip_contact_frames() {
            match self.contacts.iter_mut().find(|(k, _)| *k == key) {
                Some((_, a)) => {
                    a.now = f.body1.inverse() * f.body2;
                    if close {
                        let slid = a.slid_m + a.open_m();
                        *a = SlipAnchor { slid_m: slid, ..SlipAnchor::new(&f) };
                    }
                }
                None => self.contacts.push((key, SlipAnchor::new(&f))),
            }
        }
    }

    /// The distance slid so far, averaged over the contacts seen (m).
    pub fn mean_m(&self) -> f64 {
        let total: f64 = self.contacts.iter().map(|(_, a)| a.slid_m + a.open_m()).sum();
        total / self.contacts.len().max(1) as f64
    }
}
