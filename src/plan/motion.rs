//! Motion plans on the nominal chains only (no physics): the probe pose at a target, A's
//! joint target, B's far stand-off, stand-off and straight approach, the joint-space moves
//! between them and the tour that orders generated clasps. A real cell controller plans the
//! same way: it knows the nominal models and the nominal guess of `base_a_from_base_b`.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::settings::{PlanMotion, PlanSettings, TargetLimits};
use crate::kinematics::{Chain, IkOptions, solve_ik};

/// A planned clasp.
#[derive(Debug, Clone)]
pub struct ClaspPlan {
    /// Clasp id.
    pub id: String,
    /// Probe-centre target in base A (m).
    pub target_in_a: Point3<f64>,
    /// The probe pose A is commanded to (nominal model, base A).
    pub probe_in_a: Isometry3<f64>,
    /// A's joint target.
    pub q_a: Vec<f64>,
    /// B's stand-off configuration.
    pub q_b_standoff: Vec<f64>,
    /// B's far stand-off configuration (three stand-off distances back on the same line).
    pub q_b_far: Vec<f64>,
    /// B's approach waypoints (stand-off to clasp).
    pub approach: Vec<Vec<f64>>,
    /// A's joint target after it shifts while clasped (the scene's `disturbance.a_shift_mm`).
    pub q_a_shifted: Option<Vec<f64>>,
}

impl ClaspPlan {
    /// B's joint target at the clasp: the end of its approach.
    pub fn q_b_clasp(&self) -> &[f64] {
        self.approach.last().unwrap_or(&self.q_b_standoff)
    }
}

/// Smoothstep `3u^2 - 2u^3` on [0, 1] and its derivative.
pub fn smoothstep(u: f64) -> (f64, f64) {
    let u = u.clamp(0.0, 1.0);
    (u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u))
}

/// The smallest singular value of the chain's positional Jacobian at `q`.
pub fn min_singular_value(chain: &Chain, q: &[f64]) -> f64 {
    let j = chain.jacobian(q);
    let lin = j.rows(0, 3).into_owned();
    let s = lin.svd(false, false).singular_values;
    s.iter().copied().fold(f64::INFINITY, f64::min)
}

/// The probe pose at a target: its axis (z) toward B's nominal base, tilted by `tilt`.
pub fn probe_pose(target: &Point3<f64>, b_base_in_a: &Vector3<f64>, tilt: (f64, f64)) -> Isometry3<f64> {
    let mut d = b_base_in_a - target.coords;
    d.z = 0.0;
    let d = if d.norm() < 1e-6 { Vector3::x() } else { d.normalize() };
    let side = Vector3::z().cross(&d).normalize();
    let z = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(side), tilt.0)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), tilt.1)
        * d;
    let rot = UnitQuaternion::face_towards(&z, &Vector3::z());
    Isometry3::from_parts(Translation3::from(target.coords), rot)
}

/// B's moves toward one probe pose: the far stand-off, the stand-off and the straight
/// approach, planned through an estimate of `base_a_from_base_b`.
#[derive(Debug, Clone)]
pub struct BPlan {
    /// Far stand-off configuration (three stand-off distances back on the approach line).
    pub q_far: Vec<f64>,
    /// Stand-off configuration.
    pub q_standoff: Vec<f64>,
    /// Approach waypoints (stand-off to clasp).
    pub approach: Vec<Vec<f64>>,
}

/// Why a robot cannot make a clasp: the robot, the reason (what a tally counts by) and its
/// figures. Displayed as `robot B: <reason> (<figures>)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Unreachable {
    /// `A` or `B`.
    pub robot: &'static str,
    /// What stopped it, without figures.
    pub reason: Reason,
    /// The figures (what IK left, the joint in its margin), if any.
    pub detail: Option<String>,
}

/// What stopped a robot from a clasp pose.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub enum Reason {
    /// IK did not converge for this pose (`None`: A's probe pose).
    NotConverged(Option<&'static str>),
    /// The solution is within the joint-limit margin (`None`: A's probe pose).
    LimitMargin(Option<&'static str>),
    /// An approach waypoint (k of n) is unreachable.
    ApproachWaypoint(usize, usize),
    /// The pose is too close to a singularity (`Some("clasp")`: B's clasp pose).
    Singular(Option<&'static str>),
    /// A's shifted probe pose (a disturbance) is unreachable.
    ShiftedProbe,
}

impl std::fmt::Display for Reason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Reason::NotConverged(None) => f.write_str("IK did not converge"),
            Reason::NotConverged(Some(what)) => write!(f, "no {what} pose: IK did not converge"),
            Reason::LimitMargin(None) => f.write_str("the pose is within the joint-limit margin"),
            Reason::LimitMargin(Some(what)) => write!(f, "the {what} pose is within the joint-limit margin"),
            Reason::ApproachWaypoint(k, n) => write!(f, "approach waypoint {k} of {n} unreachable"),
            Reason::Singular(None) => f.write_str("the pose is too close to a singularity"),
            Reason::Singular(Some(what)) => write!(f, "the {what} pose is too close to a singularity"),
            Reason::ShiftedProbe => f.write_str("the shifted probe pose is unreachable"),
        }
    }
}

impl std::fmt::Display for Unreachable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "robot {}: {}", self.robot, self.reason)?;
        match &self.detail {
            Some(d) => write!(f, " ({d})"),
            None => Ok(()),
        }
    }
}

impl Unreachable {
    fn new(robot: &'static str, reason: Reason, detail: Option<String>) -> Unreachable {
        Unreachable { robot, reason, detail }
    }
}

/// Why B's IK solution `r` for its `what` pose is no pose to go to: not converged (with what
/// is left of position and orientation), or within the limit margin (naming the joint).
fn unreached(
    chain: &Chain,
    r: &crate::kinematics::IkResult,
    margin: f64,
    what: &'static str,
) -> Result<(), Unreachable> {
    if !r.converged {
        return Err(Unreachable::new(
            "B",
            Reason::NotConverged(Some(what)),
            Some(format!("{:.2} mm, {:.3} deg left", r.position_error_m * 1e3, r.orientation_error_rad.to_degrees())),
        ));
    }
    if let Some((j, q)) =
        chain.joints().iter().zip(&r.q).find(|(j, q)| **q < j.lower + margin || **q > j.upper - margin)
    {
        return Err(Unreachable::new(
            "B",
            Reason::LimitMargin(Some(what)),
            Some(format!("{} at {:.3} rad, limits {:.3} to {:.3}, margin {:.3}", j.name, q, j.lower, j.upper, margin)),
        ));
    }
    Ok(())
}

/// Plans B's moves toward `probe_in_a` (A's probe pose in base A) as predicted through
/// `base_a_from_base_b`, seeding the IK at `seed`, keeping `margin` (rad) from the limits.
pub fn plan_b(
    chain: &Chain,
    (motion, limits): (&PlanMotion, &TargetLimits),
    probe_in_a: &Isometry3<f64>,
    base_a_from_base_b: &Isometry3<f64>,
    seed: &[f64],
    margin: f64,
) -> Result<BPlan, Unreachable> {
    let full = IkOptions { orientation_weight: 0.5, tolerance_m: 1e-9, tolerance_rad: 1e-8, ..Default::default() };
    // B's gripper faces the probe: z opposite, as predicted through the estimate.
    let flip = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let grip_in_b = base_a_from_base_b.inverse() * probe_in_a * Isometry3::from_parts(Translation3::identity(), flip);
    let back = |s: f64| grip_in_b * Translation3::new(0.0, 0.0, -s);
    // A far stand-off on the same line: B's joint-space moves end there, well clear of A, so
    // the last stretch to the stand-off is short and stays near the approach line.
    let far = back(3.0 * motion.standoff_m);
    let rf = solve_ik(chain, &far, seed, &full);
    unreached(chain, &rf, margin, "far stand-off")?;
    let standoff = back(motion.standoff_m);
    let rs = solve_ik(chain, &standoff, &rf.q, &full);
    unreached(chain, &rs, margin, "stand-off")?;
    let n = motion.approach_waypoints;
    let mut approach = Vec::with_capacity(n);
    let mut q = rs.q.clone();
    for k in 1..=n {
        let pose = back(motion.standoff_m * (1.0 - k as f64 / n as f64));
        let r = solve_ik(chain, &pose, &q, &full);
        if !r.converged || !chain.within_limits(&r.q, margin * 0.5) {
            return Err(Unreachable::new("B", Reason::ApproachWaypoint(k, n), None));
        }
        q = r.q;
        approach.push(q.clone());
    }
    if min_singular_value(chain, &q) < limits.min_singular_value {
        return Err(Unreachable::new("B", Reason::Singular(Some("clasp")), None));
    }
    Ok(BPlan { q_far: rf.q, q_standoff: rs.q, approach })
}

/// Plans one clasp at `target` (probe centre in base A) or says why it cannot be done.
/// B's part is planned through the nominal guess; a running estimate may replan it.
pub fn plan_clasp(
    a_chain: &Chain,
    b_chain: &Chain,
    setup: &PlanSettings,
    id: &str,
    target: &Point3<f64>,
    tilt: (f64, f64),
    seeds: (&[f64], &[f64]),
) -> Result<ClaspPlan, Unreachable> {
    let nominal = &setup.nominal_base_a_from_base_b;
    let margin = setup.limits.limit_margin_rad;
    let probe = probe_pose(target, &nominal.translation.vector, tilt);
    let full = IkOptions { orientation_weight: 0.5, tolerance_m: 1e-9, tolerance_rad: 1e-8, ..Default::default() };
    let ra = solve_ik(a_chain, &probe, seeds.0, &full);
    if !ra.converged {
        let left = format!("{:.2} mm left", ra.position_error_m * 1e3);
        return Err(Unreachable::new("A", Reason::NotConverged(None), Some(left)));
    }
    if !a_chain.within_limits(&ra.q, margin) {
        return Err(Unreachable::new("A", Reason::LimitMargin(None), None));
    }
    if min_singular_value(a_chain, &ra.q) < setup.limits.min_singular_value {
        return Err(Unreachable::new("A", Reason::Singular(None), None));
    }
    let shift = setup.a.world_rotation.inverse() * setup.a_shift_m;
    let q_a_shifted = if shift.norm() > 0.0 {
        let shifted = Translation3::from(shift) * probe;
        let r = solve_ik(a_chain, &shifted, &ra.q, &full);
        if !r.converged || !a_chain.within_limits(&r.q, margin) {
            let left = format!("{:.2} mm left", r.position_error_m * 1e3);
            return Err(Unreachable::new("A", Reason::ShiftedProbe, Some(left)));
        }
        Some(r.q)
    } else {
        None
    };
    let b = plan_b(b_chain, (&setup.motion, &setup.limits), &probe, nominal, seeds.1, margin)?;
    Ok(ClaspPlan {
        id: id.into(),
        target_in_a: *target,
        probe_in_a: probe,
        q_a: ra.q,
        q_b_far: b.q_far,
        q_b_standoff: b.q_standoff,
        approach: b.approach,
        q_a_shifted,
    })
}

/// Orders clasps greedily by the next one that is quickest to reach (the longer of A's move
/// and B's move between far stand-offs), starting from the one nearest home: a handful of
/// joint-space moves instead of a random walk through the box.
pub fn tour(mut left: Vec<ClaspPlan>, a: &Chain, b: &Chain, setup: &PlanSettings) -> Vec<ClaspPlan> {
    let speed = setup.motion.speed_scale;
    let cost = |qa: &[f64], qb: &[f64], p: &ClaspPlan| {
        joint_move(qa, &p.q_a, a, speed).duration.max(joint_move(qb, &p.q_b_far, b, speed).duration)
    };
    let mut out: Vec<ClaspPlan> = Vec::with_capacity(left.len());
    let (mut qa, mut qb) = (setup.a.home.clone(), setup.b.home.clone());
    while !left.is_empty() {
        let next =
            (0..left.len()).min_by(|&i, &j| cost(&qa, &qb, &left[i]).total_cmp(&cost(&qa, &qb, &left[j]))).unwrap_or(0);
        let p = left.swap_remove(next);
        qa.clone_from(&p.q_a);
        qb.clone_from(&p.q_b_far);
        out.push(p);
    }
    out
}

/// A joint-space move: smoothstep timing from `from` to `to`.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Start (rad or m).
    pub from: Vec<f64>,
    /// End.
    pub to: Vec<f64>,
    /// Duration (s).
    pub duration: f64,
}

/// The move from `from` to `to` within the joints' velocity limits scaled by `speed_scale`.
pub fn joint_move(from: &[f64], to: &[f64], chain: &Chain, speed_scale: f64) -> Trajectory {
    // smoothstep peaks at 1.5x the mean speed
    let duration = from
        .iter()
        .zip(to)
        .zip(chain.joints())
        .map(|((a, b), j)| {
            let v = if j.velocity > 0.0 { j.velocity } else { 1.0 } * speed_scale;
            1.5 * (b - a).abs() / v
        })
        .fold(0.2, f64::max);
    Trajectory { from: from.to_vec(), to: to.to_vec(), duration }
}

impl Trajectory {
    /// Joint values and velocities at `t` (s).
    pub fn at(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        let (s, ds) = smoothstep(t / self.duration);
        let q = self.from.iter().zip(&self.to).map(|(a, b)| a + s * (b - a)).collect();
        let v = self.from.iter().zip(&self.to).map(|(a, b)| ds * (b - a) / self.duration).collect();
        (q, v)
    }
}

#[cfg(test)]
mod unreachable_tests {
    use super::{Reason, Unreachable};

    #[test]
    fn a_refusal_reads_as_robot_reason_and_figures_and_tallies_by_reason() {
        let far = Unreachable::new("B", Reason::LimitMargin(Some("far stand-off")), Some("joint_a2 at 1.2 rad".into()));
        assert_eq!(
            far.to_string(),
            "robot B: the far stand-off pose is within the joint-limit margin (joint_a2 at 1.2 rad)"
        );
        let a = Unreachable::new("A", Reason::NotConverged(None), Some("3.00 mm left".into()));
        assert_eq!(a.to_string(), "robot A: IK did not converge (3.00 mm left)");
        assert_eq!(
            Unreachable::new("B", Reason::Singular(Some("clasp")), None).to_string(),
            "robot B: the clasp pose is too close to a singularity"
        );
        assert_eq!(
            Unreachable::new("B", Reason::ApproachWaypoint(3, 30), None).to_string(),
            "robot B: approach waypoint 3 of 30 unreachable"
        );
        // the tally's key: the reason, whatever its figures
        let other = Unreachable { detail: Some("joint_a3 at 2.0 rad".into()), ..far.clone() };
        assert_eq!(far.reason, other.reason);
    }
}
