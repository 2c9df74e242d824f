//! The Rapier world at a scene's physics settings, and what counts as a diverged one.

use rapier3d::prelude::*;

use super::convert::vec_to_glam;

/// Whether a world has left physics after a step: a body the solver quarantined, a
/// non-finite pose or velocity, or a body faster than `max_speed_m_s`; says which and how.
pub fn world_diverged(world: &PhysicsWorld, max_speed_m_s: f64) -> Option<String> {
    if !world.quarantine().bodies().is_empty() {
        return Some(format!("{} bodies with a non-finite state", world.quarantine().bodies().len()));
    }
    for (_, b) in world.bodies.iter() {
        let (p, v) = (b.translation(), b.linvel());
        if !(p.is_finite() && v.is_finite()) || f64::from(v.length()) > max_speed_m_s {
            return Some(format!("a body at {p:?} m moving at {:.3e} m/s", v.length()));
        }
    }
    None
}

/// An empty world with a scene's physics settings: the one place they are set, for the cell
/// and for the `validate` experiments alike.
pub fn world_for(p: &crate::scene::Physics) -> PhysicsWorld {
    let mut world = PhysicsWorld { gravity: vec_to_glam(&p.gravity), ..Default::default() };
    world.integration_parameters.dt = p.dt_s as f32;
    world.integration_parameters.num_solver_iterations = p.solver_iterations;
    world.integration_parameters.contact_softness.natural_frequency = p.contact_natural_frequency_hz as f32;
    // A pair whose relative pose moved less than this since its last full narrow-phase update
    // keeps its contact points, and with them the friction rows' tangential anchor (the
    // points' drift since then): regenerated every step, the anchor restarts each step and a
    // held clasp creeps by what one step leaves (docs/validate.md). The distances read
    // back are computed from the points and the poses now (`contact_dist_now`), not the
    // narrow phase's, which recycling leaves as old as the pair's last full update.
    world.integration_parameters.contact_recycling = p.contact_recycle_mm > 0.0;
    world.integration_parameters.normalized_contact_recycle_distance = (p.contact_recycle_mm * 1e-3) as f32;
    world.integration_parameters.num_internal_pgs_iterations = p.pgs_iterations;
    // The arms' mass matrices formed once per step (patch 6) unless the scene asks Rapier's
    // per-substep update: the 100-seed campaign and `validate` are unchanged by it
    // (docs/benchmarks.md), and it saves about 30 % of a step's time.
    world.integration_parameters.multibody_mass_matrix_per_step =
        p.mass_matrix_update == crate::scene::MassMatrixUpdate::Step;
    // Rapier solves friction only in its unbiased relaxation passes when it has any: in the
    // clasp (four contacts between two multibodies) the friction then stays at its seating
    // value while a load grows, and two of the six load senses hold a third to a half of
    // Coulomb's capacity. Without them friction is solved with the contacts' tangential
    // anchor in the biased pass (docs/validate.md).
    world.integration_parameters.num_internal_stabilization_iterations = p.stabilization_iterations;
    // Rapier steps a multibody contact's two friction rows each by its own effective mass,
    // and a sliding contact's friction then points against the slip weighted by those masses,
    // not against the slip (`examples/cross_slip.rs`); the patched solver can step both by one
    // (`vendor/rapier3d/PATCH.md`), a setting of this world's integration parameters.
    world.integration_parameters.coulomb_friction_projection =
        p.friction_projection == crate::scene::FrictionProjection::Coulomb;
    world
}

/// The cell's simulation left the finite or plausible: when, and the state that says so.
#[derive(Debug, Clone, PartialEq)]
pub struct Diverged {
    /// Simulated time (s).
    pub t_s: f64,
    /// What is wrong.
    pub state: DivergedState,
}

/// The state a divergence was seen in.
#[derive(Debug, Clone, PartialEq)]
pub enum DivergedState {
    /// Rapier quarantined these bodies (`A link`, ...): their state is not finite.
    NonFinite(Vec<String>),
    /// A body of robot `robot` is not finite or moves faster than 50 m/s.
    Runaway {
        /// `A` or `B`.
        robot: String,
        /// Its position (m), as Rapier holds it.
        position: [f32; 3],
        /// Its velocity (m/s).
        velocity: [f32; 3],
    },
}

impl std::fmt::Display for Diverged {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the simulation diverged at t = {:.3} s", self.t_s)?;
        match &self.state {
            DivergedState::NonFinite(names) => write!(f, ": non-finite state of {}", names.join(", ")),
            DivergedState::Runaway { robot, position: p, velocity: v } => write!(
                f,
                " (robot {robot}: position Vec3({:?}, {:?}, {:?}), velocity Vec3({:?}, {:?}, {:?}))",
                p[0], p[1], p[2], v[0], v[1], v[2]
            ),
        }
    }
}

impl std::error::Error for Diverged {}
