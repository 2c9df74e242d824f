//! What `validate` reads of a scene: the testbed's settings and the planner's (a clasp row's
//! first clasp is planned as a run plans it), typed, without the file. A bad setting comes
//! back as [`crate::sim::SimError::Setting`] naming its field, which the caller places on the
//! file's line ([`crate::sim::SimError::located`]).

use crate::plan::PlanSettings;
use crate::scene::Scene;
use crate::sim::SimSettings;

/// Everything the experiments read.
#[derive(Debug, Clone, PartialEq)]
pub struct ValidateSettings {
    /// The scene's name (the report's title).
    pub name: String,
    /// The testbed's settings: the physics, controllers and motion the rows are run at.
    pub sim: SimSettings,
    /// The planner's: the first clasp of the clasp rows.
    pub plan: PlanSettings,
}

impl ValidateSettings {
    /// A scene's.
    pub fn of(scene: &Scene) -> ValidateSettings {
        ValidateSettings { name: scene.name.clone(), sim: SimSettings::of(scene), plan: scene.plan_settings() }
    }

    /// The planner's settings agreeing with testbed settings an experiment edited (its aim,
    /// its load, its motion).
    pub(super) fn plan_for(&self, sim: &SimSettings) -> PlanSettings {
        let mut plan = self.plan.clone();
        plan.nominal_base_a_from_base_b = sim.nominal_base_a_from_base_b;
        plan.a_shift_m = sim.disturbance.a_shift_m;
        plan.motion = sim.motion.plan_motion();
        plan.limits = sim.limits.clone();
        plan.finger_open_m = sim.controller.finger_open_m;
        plan.gravity = sim.physics.gravity;
        plan
    }
}
