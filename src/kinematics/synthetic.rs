//! Clasp readings without physics: the encoder values at which both robots' true TCPs meet
//! at given points, for tests, benchmarks, coverage studies and planning.
//!
//! A robot's truth is its nominal chain with [`JointCorrections`] (the corrected chain's
//! forward kinematics at encoder readings is the true pose, see [`Chain::corrected`]), so the
//! readings come from position-only IK on the true chains.

use nalgebra::{Isometry3, Point3, Translation3};

use super::{Chain, IkOptions, JointCorrections, solve_ik};

/// Encoder readings that put the chain's TCP at `p` (its base frame), by position-only IK on
/// `chain` from `q0`; `None` when the point is not reached to a nanometre within the limits.
pub fn reach(chain: &Chain, p: &Point3<f64>, q0: &[f64]) -> Option<Vec<f64>> {
    let target = Isometry3::from_parts(Translation3::from(p.coords), nalgebra::UnitQuaternion::identity());
    let opts = IkOptions { orientation_weight: 0.0, tolerance_m: 1e-12, max_iterations: 500, ..Default::default() };
    let r = solve_ik(chain, &target, q0, &opts);
    (r.position_error_m <= 1e-9).then_some(r.q)
}

/// One robot as the synthetic clasps see it.
#[derive(Debug, Clone, Copy)]
pub struct SyntheticRobot<'a> {
    /// The nominal chain (what the calibration uses).
    pub nominal: &'a Chain,
    /// The true robot's corrections from nominal.
    pub truth: &'a JointCorrections,
}

/// For each point (base A) and start configurations, the encoder readings of A and of B at
/// which their true TCPs coincide there (`None` where either cannot reach it).
pub fn clasp_readings(
    a: SyntheticRobot<'_>,
    b: SyntheticRobot<'_>,
    base_a_from_base_b: &Isometry3<f64>,
    points_in_a: &[Point3<f64>],
    starts: &[(Vec<f64>, Vec<f64>)],
) -> Vec<Option<(Vec<f64>, Vec<f64>)>> {
    let ta = a.nominal.corrected(a.truth);
    let tb = b.nominal.corrected(b.truth);
    points_in_a
        .iter()
        .zip(starts)
        .map(|(p, (qa0, qb0))| {
            let qa = reach(&ta, p, qa0)?;
            let qb = reach(&tb, &base_a_from_base_b.inverse_transform_point(p), qb0)?;
            Some((qa, qb))
        })
        .collect()
}
