//! The parameters of an identification, its options and its result.

use super::super::{Calibration, RefineOptions};
use crate::kinematics::{Chain, JointCorrections};

/// Which robot a parameter belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// Robot A (the one whose base frame the result is in).
    A,
    /// Robot B.
    B,
}

impl Side {
    pub(super) fn letter(self) -> &'static str {
        match self {
            Side::A => "a",
            Side::B => "b",
        }
    }
}

/// The kind of a kinematic parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ParamKind {
    /// The joint's zero offset (rad, or m for a prismatic joint).
    ZeroOffset,
    /// The lengthening of the joint's origin along itself (m).
    LinkLength,
    /// The joint's compliance (rad per N m): its gearbox winds up by this times its holding
    /// torque, which the clasps must carry ([`JointClasp::torques`]).
    Compliance,
}

/// One kinematic parameter: a robot, a joint (chain index) and a kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Param {
    /// Which robot.
    pub side: Side,
    /// Index of the actuated joint in that robot's chain.
    pub joint: usize,
    /// Offset or length.
    pub kind: ParamKind,
}

/// Which kinematic parameters to identify beside the base transform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ParamSet {
    /// Joint zero offsets of both robots.
    pub zero_offsets: bool,
    /// Link-length corrections of both robots.
    pub link_lengths: bool,
    /// Joint compliances of both robots (needs each clasp's holding torques).
    pub compliance: bool,
}

impl ParamSet {
    /// Nothing beyond the base transform.
    pub fn is_empty(&self) -> bool {
        !self.zero_offsets && !self.link_lengths && !self.compliance
    }
    /// Whether parameters of this kind are in the set.
    pub fn contains(&self, kind: ParamKind) -> bool {
        match kind {
            ParamKind::ZeroOffset => self.zero_offsets,
            ParamKind::LinkLength => self.link_lengths,
            ParamKind::Compliance => self.compliance,
        }
    }

    /// Every kind.
    pub const ALL: ParamSet = ParamSet { zero_offsets: true, link_lengths: true, compliance: true };
}

/// A name that is no parameter set.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown parameter set `{0}` (expected joint-offsets, link-lengths, joint-compliance or none, comma-separated)"
)]
pub struct UnknownParamSet(pub String);

impl std::str::FromStr for ParamSet {
    type Err = UnknownParamSet;
    /// A comma-separated list of `joint-offsets`, `link-lengths` and `joint-compliance`; `none`
    /// (or nothing) is base only.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ParamSet::from_words(&[s])
    }
}

impl ParamSet {
    /// The set a list of names makes (a scene's `identify = ["joint-offsets", ...]`; a name
    /// may itself be a comma-separated list, as on the command line).
    pub fn from_words<S: AsRef<str>>(words: &[S]) -> Result<ParamSet, UnknownParamSet> {
        let mut set = ParamSet::default();
        for word in words.iter().flat_map(|w| w.as_ref().split(',')).map(str::trim).filter(|w| !w.is_empty()) {
            match word {
                "joint-offsets" => set.zero_offsets = true,
                "link-lengths" => set.link_lengths = true,
                "joint-compliance" => set.compliance = true,
                "none" => {}
                other => return Err(UnknownParamSet(other.to_string())),
            }
        }
        Ok(set)
    }
}

impl std::fmt::Display for ParamSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let words: Vec<&str> = [
            (self.zero_offsets, "joint-offsets"),
            (self.link_lengths, "link-lengths"),
            (self.compliance, "joint-compliance"),
        ]
        .iter()
        .filter(|(on, _)| *on)
        .map(|(_, w)| *w)
        .collect();
        f.write_str(if words.is_empty() { "none" } else { "" })?;
        f.write_str(&words.join(","))
    }
}

/// What the user knows of the robots' kinematic errors before calibrating (1-sigma, per
/// parameter, independent): a manufacturer's figure or a previous identification's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicPrior {
    /// Joint zero offsets (rad).
    pub zero_offset_sigma_rad: f64,
    /// Link-length errors (m).
    pub link_length_sigma_m: f64,
    /// Joint compliances (rad per N m, about a mean of zero), when known: then compliances
    /// the clasps determine no better are held, and their spread enters the uncertainty.
    pub compliance_sigma_rad_per_nm: Option<f64>,
}

impl KinematicPrior {
    /// The prior sigma of a kind; `None` where the prior says nothing (joint compliance).
    pub fn sigma(&self, kind: ParamKind) -> Option<f64> {
        match kind {
            ParamKind::ZeroOffset => Some(self.zero_offset_sigma_rad),
            ParamKind::LinkLength => Some(self.link_length_sigma_m),
            ParamKind::Compliance => self.compliance_sigma_rad_per_nm,
        }
    }
}

/// How to identify.
#[derive(Debug, Clone, Copy)]
pub struct IdentifyOptions {
    /// Parameters to estimate beside the base transform (empty: base only, with the model-error
    /// term of the prior when one is given).
    pub params: ParamSet,
    /// Per-axis noise of each clasp point (m); estimated from the residuals when `None`.
    pub sigma_point_m: Option<f64>,
    /// The prior of the parameters not estimated, for the model-error term.
    pub prior: Option<KinematicPrior>,
    /// A known compliance of every joint of both robots (rad per N m: one over a datasheet's
    /// gearbox stiffness): the wind-up it gives under the clasps' holding torques is taken
    /// out of the readings, and with `joint-compliance` in the set the estimate starts there.
    pub known_compliance_rad_per_nm: Option<f64>,
    /// Loss and limits (as the `refined` method).
    pub refine: RefineOptions,
    /// The plausibility bound (m) on the identified fit's rms residual over the clasps kept
    /// ([`MAX_RMS_RESIDUAL_M`](crate::calib::MAX_RMS_RESIDUAL_M) by default).
    pub max_rms_residual_m: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            params: ParamSet { zero_offsets: true, link_lengths: false, compliance: false },
            sigma_point_m: None,
            prior: None,
            known_compliance_rad_per_nm: None,
            refine: RefineOptions::default(),
            max_rms_residual_m: crate::calib::MAX_RMS_RESIDUAL_M,
        }
    }
}

/// One clasp's joint readings (encoder values, each chain's joint order).
#[derive(Debug, Clone, PartialEq)]
pub struct JointClasp {
    /// Clasp id.
    pub id: String,
    /// Robot A's readings.
    pub q_a: Vec<f64>,
    /// Robot B's readings.
    pub q_b: Vec<f64>,
    /// Each robot's joint holding torques at the clasp (N m, chain order), A's then B's: the
    /// load its gearboxes carry (from the controller's log, or its gravity model); needed only
    /// to identify joint compliance.
    pub torques: Option<(Vec<f64>, Vec<f64>)>,
}

impl JointClasp {
    pub(super) fn tau(&self, side: Side) -> &[f64] {
        match (&self.torques, side) {
            (Some((a, _)), Side::A) => a,
            (Some((_, b)), Side::B) => b,
            (None, _) => &[],
        }
    }
}

/// One parameter's estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamEstimate {
    /// The parameter.
    pub param: Param,
    /// URDF joint name.
    pub joint_name: String,
    /// Estimate (rad or m); 0 when held.
    pub value: f64,
    /// 1-sigma (rad or m); `None` when held.
    pub sigma: Option<f64>,
    /// Whether the clasps determine it (else it is held at zero and listed in `unidentifiable`).
    pub identifiable: bool,
}

/// A parameter the clasps cannot determine, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Unidentifiable {
    /// The parameter, named `a.<joint>.zero_offset` or `b.<joint>.link_length`.
    pub parameter: String,
    /// Whether no clasp set could determine it (else: these clasps do not).
    pub structural: bool,
    /// Why, in words, with what the estimate absorbs of it.
    pub reason: String,
    /// What the estimate absorbs per unit of the parameter: base rotation (rad, about base A's
    /// axes) and translation (m) increments.
    pub absorbed_by_base: [f64; 6],
}

/// The nested-model residual test: do the clasps show kinematic error the base-only model ignores?
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualTest {
    /// Residual sum of squares of the base-only fit (m^2).
    pub rss_base_only: f64,
    /// Residual sum of squares with every identifiable offset and length fitted (m^2).
    pub rss_identified: f64,
    /// Parameters added.
    pub added: usize,
    /// F statistic.
    pub f: f64,
    /// Its p-value under "no kinematic error" (Gaussian residuals).
    pub p_value: f64,
}

/// The result of an identification.
#[derive(Debug, Clone)]
pub struct Identification {
    /// The base transform with its diagnostics (residuals of the identified model; the
    /// uncertainty is the base block of the joint covariance, with the model-error term).
    pub calibration: Calibration,
    /// The parameter set asked for.
    pub params_asked: ParamSet,
    /// Every parameter of the set, estimated or held, A's then B's, joint order.
    pub params: Vec<ParamEstimate>,
    /// Robot A's identified corrections (held parameters are 0).
    pub corrections_a: JointCorrections,
    /// Robot B's identified corrections.
    pub corrections_b: JointCorrections,
    /// Singular values of the identification Jacobian (base and every parameter of the set,
    /// unit-norm columns), largest first.
    pub singular_values: Vec<f64>,
    /// Parameters held at zero, with reasons.
    pub unidentifiable: Vec<Unidentifiable>,
    /// Clasps needed at least for the parameters the model can determine (one more than the
    /// unknowns over three, so the noise can be estimated).
    pub min_clasps: usize,
    /// The prior used for the model-error term, if any.
    pub prior: Option<KinematicPrior>,
    /// The residual test (base only, without a prior): whether the readings show unmodelled kinematic error.
    pub residual_test: Option<ResidualTest>,
}

impl Identification {
    /// The corrections of one robot.
    pub fn corrections(&self, side: Side) -> &JointCorrections {
        match side {
            Side::A => &self.corrections_a,
            Side::B => &self.corrections_b,
        }
    }
}

/// A parameter's name in files: `a.<joint>.zero_offset` or `b.<joint>.link_length`.
pub fn param_name(p: &Param, a: &Chain, b: &Chain) -> String {
    let chain = match p.side {
        Side::A => a,
        Side::B => b,
    };
    let kind = match p.kind {
        ParamKind::ZeroOffset => "zero_offset",
        ParamKind::LinkLength => "link_length",
        ParamKind::Compliance => "compliance",
    };
    format!("{}.{}.{kind}", p.side.letter(), chain.joints()[p.joint].name)
}

/// Every parameter of a set that exists (a link length needs an origin with a length).
pub(super) fn universe(a: &Chain, b: &Chain, set: ParamSet) -> Vec<Param> {
    let mut out = Vec::new();
    for (side, chain) in [(Side::A, a), (Side::B, b)] {
        for kind in [ParamKind::ZeroOffset, ParamKind::LinkLength, ParamKind::Compliance] {
            if !set.contains(kind) {
                continue;
            }
            for j in 0..chain.dof() {
                if kind == ParamKind::LinkLength && chain.link_direction(j).is_none() {
                    continue;
                }
                out.push(Param { side, joint: j, kind });
            }
        }
    }
    out
}
