//! The `grip-force` row: the fingers' contact force at the first clasp.

use nalgebra::Vector3;

use super::ValidateSettings;
use super::protocol::{clasp_ran, first_clasp};
use super::{Experiment, ExperimentId, ToleranceKind, Unit};
use crate::sim::rig::finger_contact_forces;
use crate::sim::{Cell, Event, Observer, SimError, run_clasps};

/// Records the finger forces along the closing axis at the first clasp's readings.
pub(super) struct GripProbe {
    measured: Option<f64>,
}

/// The contact force of each finger on the probe along the gripper's closing axis (y, N), from
/// [`contact_forces`].
pub(super) fn finger_closing_forces(cell: &Cell) -> Vec<f64> {
    cell.b()
        .fingers()
        .iter()
        .map(|f| finger_contact_forces(cell, f).iter().map(|(_, force)| force).sum::<Vector3<f64>>().y.abs())
        .collect()
}

impl Observer for GripProbe {
    fn event(&mut self, cell: &Cell, event: &Event) {
        if !matches!(event, Event::Read(_)) || self.measured.is_some() {
            return;
        }
        let per_finger = finger_closing_forces(cell);
        if !per_finger.is_empty() {
            self.measured = Some(per_finger.iter().sum::<f64>() / per_finger.len() as f64);
        }
    }
}

/// `grip-force`: the scene's gripper closed on the probe at its first clasp; the mean contact
/// force of a finger along the closing axis against the commanded grip force; 5%.
pub(super) fn grip_force(s: &ValidateSettings) -> Result<Experiment, SimError> {
    let (one, mut cell, plan) = first_clasp(s, |s| s.motion.retries = 1)?;
    let mut probe = GripProbe { measured: None };
    clasp_ran(run_clasps(&mut cell, &one, std::slice::from_ref(&plan), &mut probe), "grip-force")?;
    let measured = probe.measured.unwrap_or(f64::NAN);
    Ok(Experiment::new(
        ExperimentId::GripForce,
        None,
        measured,
        s.sim.controller.grip_force_n,
        Unit::Newton,
        0.05,
        ToleranceKind::Relative,
    ))
}
