//! The figure a coordinated cell lives with: command both robots to the same point through
//! their calibrated models and measure how far apart their true TCPs are.
//!
//! The points are held out (drawn in the clasp region, never used to calibrate), each with a
//! pose as a clasp has (A's probe toward B, tilted at random within the scene's probe tilt; B's
//! tool facing it). Each model (nominal chains with the base-only estimate, or corrected chains
//! with the identified one) gives both robots' encoder targets by IK from their home
//! configurations. Each robot's servo brings its encoders there; its links then sit at the
//! encoder value minus the true zero offset minus the gearbox wind-up under the gravity
//! holding torque (the encoder model of the readings, `tau / k_joint`), and the true TCPs are
//! the true chains there.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::kinematics::{Chain, IkOptions, solve_ik};
use crate::scene::ClaspTargets;

/// The wind-up a model predicts at (unwound) joint values: encoder minus link value.
pub type WindUp<'a> = &'a dyn Fn(&[f64]) -> Vec<f64>;

/// A calibrated model of the cell: what a coordinated program would command through.
#[derive(Clone, Copy)]
pub struct CellModel<'a> {
    /// Robot A's chain (nominal, or corrected).
    pub a: &'a Chain,
    /// Robot B's chain.
    pub b: &'a Chain,
    /// `base_a_from_base_b`.
    pub base_a_from_base_b: &'a Isometry3<f64>,
    /// Robot A's modelled wind-up (identified compliance times holding torque), if any: the
    /// program commands the IK solution plus it.
    pub wind_a: Option<WindUp<'a>>,
    /// Robot B's.
    pub wind_b: Option<WindUp<'a>>,
}

/// One robot's truth: its true geometry, the encoder's true zero offsets and its joints'
/// wind-up under gravity.
#[derive(Clone, Copy)]
pub struct TrueRobot<'a> {
    /// The true chain (true link lengths) in physical joint values.
    pub chain: &'a Chain,
    /// Encoder reading minus physical joint value.
    pub zero_offsets: &'a [f64],
    /// Home configuration (encoder values), where IK starts.
    pub home: &'a [f64],
    /// The gravity holding torque of each joint at physical joint values (N m).
    pub holding_torque: &'a dyn Fn(&[f64]) -> Vec<f64>,
    /// Joint (gearbox) stiffness of the encoder model (N m/rad; 0: rigid).
    pub joint_stiffness: f64,
}

impl TrueRobot<'_> {
    fn tcp(&self, q_encoder: &[f64]) -> Point3<f64> {
        let mut q: Vec<f64> = q_encoder.iter().zip(self.zero_offsets).map(|(q, o)| q - o).collect();
        if self.joint_stiffness > 0.0 {
            // one fixed-point step: the wind-up (1e-4 rad) changes the torque by far less
            let tau = (self.holding_torque)(&q);
            for (v, t) in q.iter_mut().zip(tau) {
                *v -= t / self.joint_stiffness;
            }
        }
        Point3::from(self.chain.base_from_tip(&q).translation.vector)
    }
}

/// The coordination error of one model over the held-out points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoordinationError {
    /// RMS distance between the true TCPs (mm).
    pub rms_mm: f64,
    /// Largest distance (mm).
    pub max_mm: f64,
    /// Poses both robots reached through the model.
    pub points: usize,
}

/// Held-out poses of A's TCP (base A): points uniform in the clasp box (generated clasps) or
/// in the targets' bounding box (explicit ones), oriented as clasps are, from their own
/// seeded stream.
pub fn held_out_points(settings: &super::RunSettings) -> Vec<Isometry3<f64>> {
    let (min, max) = match &settings.plan.clasps {
        ClaspTargets::Generated { min, max, .. } => (*min, *max),
        ClaspTargets::Explicit(targets) => targets
            .iter()
            .fold((Point3::from([f64::INFINITY; 3]), Point3::from([f64::NEG_INFINITY; 3])), |(lo, hi), (p, _)| {
                (lo.inf(p), hi.sup(p))
            }),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(settings.sim.seed ^ 0x4845_4c44_4f55_5453);
    let tilt_max = settings.sim.limits.probe_tilt_rad;
    let b_base = settings.sim.nominal_base_a_from_base_b.translation.vector;
    (0..settings.calibration.held_out_points)
        .map(|_| {
            let p =
                Point3::from(Vector3::from_fn(
                    |k, _| {
                        if max[k] > min[k] { rng.random_range(min[k]..max[k]) } else { min[k] }
                    },
                ));
            let tilt = if tilt_max > 0.0 {
                (rng.random_range(-tilt_max..tilt_max), rng.random_range(-tilt_max..tilt_max))
            } else {
                (0.0, 0.0)
            };
            crate::plan::probe_pose(&p, &b_base, tilt)
        })
        .collect()
}

/// The distance between the true TCPs when both robots are sent to each pose through `model`
/// (B's tool facing A's: z opposite).
pub fn coordination_error(
    model: CellModel<'_>,
    a: TrueRobot<'_>,
    b: TrueRobot<'_>,
    truth_base_a_from_base_b: &Isometry3<f64>,
    poses: &[Isometry3<f64>],
) -> CoordinationError {
    let full = IkOptions { orientation_weight: 0.5, tolerance_m: 1e-10, tolerance_rad: 1e-9, ..Default::default() };
    let flip = Isometry3::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI),
    );
    let mut d = Vec::with_capacity(poses.len());
    for pose in poses {
        let ra = solve_ik(model.a, pose, a.home, &full);
        let rb = solve_ik(model.b, &(model.base_a_from_base_b.inverse() * pose * flip), b.home, &full);
        if !ra.converged || !rb.converged {
            continue;
        }
        let wound = |q: Vec<f64>, wind: Option<WindUp<'_>>| match wind {
            Some(w) => q.iter().zip(w(&q)).map(|(q, d)| q + d).collect(),
            None => q,
        };
        let (qa, qb) = (wound(ra.q, model.wind_a), wound(rb.q, model.wind_b));
        let gap = a.tcp(&qa) - truth_base_a_from_base_b.transform_point(&b.tcp(&qb));
        d.push(gap.norm() * 1e3);
    }
    let n = d.len().max(1) as f64;
    CoordinationError {
        rms_mm: (d.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
        max_mm: d.iter().copied().fold(0.0, f64::max),
        points: d.len(),
    }
}

/// One robot's truth, owned: what [`TrueRobot`] borrows, kept past the run.
#[derive(Debug, Clone)]
pub struct OwnedTrueRobot {
    /// The true chain (true link lengths) in physical joint values.
    pub chain: Chain,
    /// Encoder reading minus physical joint value.
    pub zero_offsets: Vec<f64>,
    /// Home configuration (encoder values).
    pub home: Vec<f64>,
    /// The true masses.
    pub gravity: crate::kinematics::GravityModel,
    /// Gravity in its base.
    pub gravity_in_base: Vector3<f64>,
    /// Joint (gearbox) stiffness (N m/rad; 0: rigid).
    pub joint_stiffness: f64,
}

/// A pair's truth for coordination errors after the run: both robots, the true
/// `base_a_from_base_b` and the held-out poses (base A).
#[derive(Debug, Clone)]
pub struct PairTruth {
    /// Robot A's truth.
    pub a: OwnedTrueRobot,
    /// Robot B's.
    pub b: OwnedTrueRobot,
    /// The true `base_a_from_base_b`.
    pub base_a_from_base_b: Isometry3<f64>,
    /// The held-out poses.
    pub poses: Vec<Isometry3<f64>>,
}

impl PairTruth {
    /// The coordination error of a model without wind-up compensation: chains and
    /// `base_a_from_base_b`.
    pub fn coordination(&self, a: &Chain, b: &Chain, base_a_from_base_b: &Isometry3<f64>) -> CoordinationError {
        let hold_a = |q: &[f64]| self.a.gravity.holding_torques(q, &self.a.gravity_in_base);
        let hold_b = |q: &[f64]| self.b.gravity.holding_torques(q, &self.b.gravity_in_base);
        let ta = TrueRobot {
            chain: &self.a.chain,
            zero_offsets: &self.a.zero_offsets,
            home: &self.a.home,
            holding_torque: &hold_a,
            joint_stiffness: self.a.joint_stiffness,
        };
        let tb = TrueRobot {
            chain: &self.b.chain,
            zero_offsets: &self.b.zero_offsets,
            home: &self.b.home,
            holding_torque: &hold_b,
            joint_stiffness: self.b.joint_stiffness,
        };
        let model = CellModel { a, b, base_a_from_base_b, wind_a: None, wind_b: None };
        coordination_error(model, ta, tb, &self.base_a_from_base_b, &self.poses)
    }
}
