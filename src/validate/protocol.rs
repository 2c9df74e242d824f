//! What every experiment shares: the named constants of its protocol, the step watch that
//! refuses a diverged rig, and the scene's first clasp as the clasp rows run it.

use super::ValidateSettings;
use crate::plan::{ClaspPlan, plan_all};
use crate::sim::{Cell, SimError, SimSettings};

/// Steps a rig's world and refuses a step that leaves physics, naming the experiment and the
/// simulated time: a diverged rig's numbers are no measurement.
pub(super) struct Watch<'a> {
    row: &'a str,
    dt: f64,
    t_s: f64,
}

impl<'a> Watch<'a> {
    /// No rig body moves faster than this (m/s): the blocks and fingers creep at um/s.
    pub(super) const MAX_SPEED_M_S: f64 = 5.0;

    pub(super) fn new(row: &'a str, dt: f64) -> Self {
        Watch { row, dt, t_s: 0.0 }
    }

    /// After a step: `diverged` is what left physics in it, if anything.
    pub(super) fn check(&mut self, diverged: Option<String>) -> Result<(), SimError> {
        self.t_s += self.dt;
        match diverged {
            Some(m) => Err(SimError::Diverged {
                experiment: self.row.into(),
                message: format!("at t = {:.3} s: {m}", self.t_s),
            }),
            None => Ok(()),
        }
    }
}

/// A clasp of an experiment: a diverged simulation is an error naming the experiment; any
/// other failure leaves the experiment's measurement missing (NaN, a failed row).
pub(super) fn clasp_ran(r: Result<crate::sim::SimRun, crate::sim::ClaspFailure>, row: &str) -> Result<(), SimError> {
    match r {
        Err(f) if f.kind == crate::sim::FailureKind::Diverged => {
            Err(SimError::Diverged { experiment: row.into(), message: f.message })
        }
        _ => Ok(()),
    }
}

/// A cell step of an experiment, refused with the experiment's name if it diverges.
pub(super) fn cell_step(cell: &mut Cell, row: &str) -> Result<(), SimError> {
    cell.step().map_err(|d| SimError::Diverged { experiment: row.into(), message: d.to_string() })
}

/// The settings as one clasp experiment runs them (`edit` applied to a copy of the testbed's,
/// and the planner's made to agree with them), its cell, and its first planned clasp.
pub(super) fn first_clasp(
    s: &ValidateSettings,
    edit: impl FnOnce(&mut SimSettings),
) -> Result<(SimSettings, Cell, ClaspPlan), SimError> {
    let mut one = s.sim.clone();
    edit(&mut one);
    let plan_settings = s.plan_for(&one);
    let cell = Cell::new(&one)?;
    let model_err = |message: String| SimError::Model { robot: "B".into(), message };
    let plans = plan_all(&cell.a().nominal, &cell.b().nominal, &plan_settings).map_err(|e| match e {
        crate::plan::PlanError::Setting(e) => SimError::Setting(e),
        other => model_err(other.to_string()),
    })?;
    let plan = plans.into_iter().next().ok_or_else(|| model_err("the scene plans no clasp".into()))?;
    Ok((one, cell, plan))
}

/// How far the probe must leave its elastic line to count as slipping (m).
pub(super) const SLIP_ONSET_M: f64 = 50e-6;

/// The centring model's step (s): a hundredth of the synchronising servo's time constant.
pub(super) const CENTRING_MODEL_STEP_S: f64 = 2e-5;

/// Within this distance of the clasp centre the probe counts as centred (m).
pub(super) const CENTRED_M: f64 = 0.1e-3;

/// The offset the probe starts at in the open gripper in `clasp-centring` (m).
pub(super) const CENTRING_OFFSET_M: f64 = 3e-3;

/// How far from the clasp centre a centred probe may rest at least (mm): what the contacts'
/// softness and the fingers' weight leave at a seated clasp (the default cell's misalignment
/// median is 0.021 mm).
pub(super) const CENTRED_REST_MM: f64 = 0.05;

/// The settling time `clasp-centring` allows at least (s): a probe that centres slowly is
/// timed, not cut off at the scene's settling time (3 s in every scene).
pub(super) const CENTRING_TIMEOUT_S: f64 = 12.0;
