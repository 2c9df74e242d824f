//! Kinematic identification from clasps: the base transform together with both robots'
//! joint zero offsets and link-length corrections, by robust Levenberg–Marquardt on the
//! joint readings, with an identifiability report.
//!
//! Model (the conventions of [`JointCorrections`]): at clasp i the true tool points coincide,
//! `FK_A(q_i^A; c_A) = R FK_B(q_i^B; c_B) + t`, where `FK(q; c)` is the nominal chain with
//! corrections `c` (encoder reads true joint + zero offset; joint origins lengthened along
//! themselves). The residual `r_i = FK_A - (R FK_B + t)` is linear to first order in a left
//! rotation increment `omega`, a translation increment `dt` and the corrections:
//! `J_i = [ [R p_B]_x, -I, dFK_A/dc_A, -R dFK_B/dc_B ]`.
//!
//! Identifiability. A point contact sees only positions, and the base transform absorbs any
//! rigid motion of one robot's points, so some parameters can never be determined: the first
//! joint's zero offset (a turn of all of that robot's points about its axis, the same as
//! turning the base transform), the first joint's origin length (a shift), the offset of a
//! joint whose axis passes through the TCP (it moves no clasp point). Which parameters are
//! determinable is decided on the Jacobian with unit-norm columns: the six base columns come
//! first, then QR with column pivoting (Gram–Schmidt, largest remaining column first) keeps a
//! parameter only while its part independent of those kept exceeds [`INDEPENDENT_MIN`] of its
//! whole effect. The structural answer comes from the same test at generic configurations
//! (random joint values within the limits), so "the model cannot" and "these clasps do not"
//! are told apart. Held parameters stay at zero and are listed with the reason in words and
//! with what the estimate absorbs of them (their least-squares combination of the kept columns).
//!
//! Uncertainty. The sandwich covariance of the M-estimate as in [`super::refine`], plus, when
//! a [`KinematicPrior`] is given, the model-error term of every parameter not estimated (held,
//! or outside the chosen set): `A^-1 G Sigma_u G^T A^-1` with `G = sum_i w_i J_i^T J_u,i`. The
//! residuals already carry the part of that error the fit cannot absorb, so the expected
//! share `tr(Sigma_u J_u^T P_perp J_u)` is taken out of the residual sum before the point
//! noise is estimated from it.

use nalgebra::{
    DMatrix, DVector, Isometry3, Matrix3, Matrix6, Point3, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::refine::{Loss, OUTLIER_THRESHOLD, median};
use super::{CalibError, Calibration, ClaspPair, Method, RefineOptions, Uncertainty, Warning, calibrate};
use crate::kinematics::{Chain, JointCorrections, JointKind};

/// A parameter is kept while its part independent of the kept columns exceeds this share of
/// its whole effect (unit-norm columns): below it, the clasps determine it to no better than
/// a thousand times the noise of a well-determined one.
pub const INDEPENDENT_MIN: f64 = 1e-3;
/// A column whose RMS effect per clasp is below this (m per rad or per m) moves no clasp point.
const NO_EFFECT_M: f64 = 1e-9;

/// Which robot a parameter belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// Robot A (the one whose base frame the result is in).
    A,
    /// Robot B.
    B,
}

impl Side {
    fn letter(self) -> &'static str {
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

impl std::str::FromStr for ParamSet {
    type Err = String;
    /// A comma-separated list of `joint-offsets`, `link-lengths` and `joint-compliance`; `none`
    /// (or nothing) is base only.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut set = ParamSet::default();
        for word in s.split(',').map(str::trim).filter(|w| !w.is_empty()) {
            match word {
                "joint-offsets" => set.zero_offsets = true,
                "link-lengths" => set.link_lengths = true,
                "joint-compliance" => set.compliance = true,
                "none" => {}
                other => {
                    return Err(format!(
                        "unknown parameter set `{other}` (expected joint-offsets, link-lengths, joint-compliance or none, comma-separated)"
                    ));
                }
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
    fn sigma(&self, kind: ParamKind) -> Option<f64> {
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
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            params: ParamSet { zero_offsets: true, link_lengths: false, compliance: false },
            sigma_point_m: None,
            prior: None,
            known_compliance_rad_per_nm: None,
            refine: RefineOptions::default(),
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
    fn tau(&self, side: Side) -> &[f64] {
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
fn universe(a: &Chain, b: &Chain, set: ParamSet) -> Vec<Param> {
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

/// The current estimate: base transform and both robots' corrections.
#[derive(Debug, Clone)]
struct State {
    x: Isometry3<f64>,
    ca: JointCorrections,
    cb: JointCorrections,
}

impl State {
    fn get(&self, p: &Param) -> f64 {
        let c = if p.side == Side::A { &self.ca } else { &self.cb };
        match p.kind {
            ParamKind::ZeroOffset => c.zero_offsets[p.joint],
            ParamKind::LinkLength => c.link_lengths_m[p.joint],
            ParamKind::Compliance => c.compliance_rad_per_nm[p.joint],
        }
    }
    fn add(&mut self, p: &Param, v: f64) {
        let c = if p.side == Side::A { &mut self.ca } else { &mut self.cb };
        match p.kind {
            ParamKind::ZeroOffset => c.zero_offsets[p.joint] += v,
            ParamKind::LinkLength => c.link_lengths_m[p.joint] += v,
            ParamKind::Compliance => c.compliance_rad_per_nm[p.joint] += v,
        }
    }
    /// Applies a step `(omega, dt, d params)`.
    fn stepped(&self, delta: &DVector<f64>, params: &[Param]) -> State {
        let omega = Vector3::new(delta[0], delta[1], delta[2]);
        let dt = Vector3::new(delta[3], delta[4], delta[5]);
        let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::new(omega)) * self.x.rotation;
        let mut s =
            State { x: Isometry3::from_parts(Translation3::from(self.x.translation.vector + dt), rot), ..self.clone() };
        for (k, p) in params.iter().enumerate() {
            s.add(p, delta[6 + k]);
        }
        s
    }
}

/// Residuals and the Jacobian (3 rows a clasp; columns: base 6, then `params`) at `s`.
fn linearise(
    clasps: &[JointClasp],
    a: &Chain,
    b: &Chain,
    s: &State,
    params: &[Param],
) -> (Vec<Vector3<f64>>, DMatrix<f64>) {
    let ca = a.corrected(&s.ca);
    let cb = b.corrected(&s.cb);
    let r = s.x.rotation.to_rotation_matrix().into_inner();
    let mut res = Vec::with_capacity(clasps.len());
    let mut jac = DMatrix::zeros(3 * clasps.len(), 6 + params.len());
    for (i, c) in clasps.iter().enumerate() {
        let (ta, tb) = (c.tau(Side::A), c.tau(Side::B));
        let (pa, da_off, da_len) = ca.tip_parameter_derivatives(&s.ca.unwound(&c.q_a, ta));
        let (pb, db_off, db_len) = cb.tip_parameter_derivatives(&s.cb.unwound(&c.q_b, tb));
        let torque = |t: &[f64], j: usize| t.get(j).copied().unwrap_or(0.0);
        let rb = r * pb;
        res.push(pa - rb - s.x.translation.vector);
        jac.fixed_view_mut::<3, 3>(3 * i, 0).copy_from(&rb.cross_matrix());
        jac.fixed_view_mut::<3, 3>(3 * i, 3).copy_from(&(-Matrix3::identity()));
        for (k, p) in params.iter().enumerate() {
            let col = match (p.side, p.kind) {
                (Side::A, ParamKind::ZeroOffset) => da_off[p.joint],
                (Side::A, ParamKind::LinkLength) => da_len[p.joint],
                (Side::B, ParamKind::ZeroOffset) => -(r * db_off[p.joint]),
                (Side::B, ParamKind::LinkLength) => -(r * db_len[p.joint]),
                // the wind-up acts as an offset of compliance times torque
                (Side::A, ParamKind::Compliance) => da_off[p.joint] * torque(ta, p.joint),
                (Side::B, ParamKind::Compliance) => -(r * db_off[p.joint]) * torque(tb, p.joint),
            };
            jac.fixed_view_mut::<3, 1>(3 * i, 6 + k).copy_from(&col);
        }
    }
    (res, jac)
}

/// Unit-norm columns (a zero column stays zero) and the norms.
fn normalised(jac: &DMatrix<f64>) -> (DMatrix<f64>, Vec<f64>) {
    let mut out = jac.clone();
    let norms: Vec<f64> = (0..jac.ncols()).map(|k| jac.column(k).norm()).collect();
    for (k, n) in norms.iter().enumerate() {
        if *n > 0.0 {
            out.column_mut(k).scale_mut(1.0 / n);
        }
    }
    (out, norms)
}

/// Pivoted Gram–Schmidt after the six base columns: the candidate columns (indices into
/// `jac`'s columns past 6) kept, in pivot order, and the rest.
fn select(jac: &DMatrix<f64>, candidates: &[usize]) -> (Vec<usize>, Vec<usize>) {
    let rows = jac.nrows();
    let per_clasp = (rows as f64 / 3.0).sqrt().max(1.0);
    let (unit, norms) = normalised(jac);
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let orth = |v: &DVector<f64>, basis: &[DVector<f64>]| {
        let mut w = v.clone();
        for _ in 0..2 {
            for q in basis {
                let d = q.dot(&w);
                w.axpy(-d, q, 1.0);
            }
        }
        w
    };
    for k in 0..6 {
        let w = orth(&unit.column(k).into_owned(), &basis);
        let n = w.norm();
        if n > 1e-12 {
            basis.push(w / n);
        }
    }
    let mut left: Vec<usize> = candidates.iter().copied().filter(|&k| norms[k] / per_clasp > NO_EFFECT_M).collect();
    let mut held: Vec<usize> = candidates.iter().copied().filter(|k| !left.contains(k)).collect();
    let mut kept = Vec::new();
    while !left.is_empty() {
        let (pos, w, n) = left
            .iter()
            .enumerate()
            .map(|(pos, &k)| {
                let w = orth(&unit.column(k).into_owned(), &basis);
                let n = w.norm();
                (pos, w, n)
            })
            .fold((0, DVector::zeros(rows), -1.0), |best, c| if c.2 > best.2 { c } else { best });
        if n <= INDEPENDENT_MIN {
            break;
        }
        kept.push(left.remove(pos));
        basis.push(w / n);
    }
    held.extend(left);
    held.sort_unstable();
    (kept, held)
}

/// Least-squares coefficients of column `k` over columns `over` (physical units).
fn combination(jac: &DMatrix<f64>, k: usize, over: &[usize]) -> DVector<f64> {
    let m = DMatrix::from_fn(jac.nrows(), over.len(), |i, j| jac[(i, over[j])]);
    let y = jac.column(k).into_owned();
    m.svd(true, true).solve(&y, 1e-12).unwrap_or_else(|_| DVector::zeros(over.len()))
}

fn robust_scale(res: &[Vector3<f64>], kept: &[bool], n_params: usize) -> (f64, Vec<bool>) {
    let mut comps: Vec<f64> = res.iter().zip(kept).filter(|(_, k)| **k).flat_map(|(r, _)| [r.x, r.y, r.z]).collect();
    let m = comps.len();
    if m == 0 {
        return (f64::MIN_POSITIVE, vec![false; res.len()]);
    }
    let med = median(&mut comps);
    let mut dev: Vec<f64> = comps.iter().map(|c| (c - med).abs()).collect();
    let mad = (1.4826 * median(&mut dev)).max(1e-15);
    let cand: Vec<bool> = res.iter().zip(kept).map(|(r, k)| *k && r.norm() / mad > OUTLIER_THRESHOLD).collect();
    let (mut ss, mut n) = (0.0, 0usize);
    for ((r, k), c) in res.iter().zip(kept).zip(&cand) {
        if *k && !c {
            ss += r.norm_squared();
            n += 1;
        }
    }
    let dof = 3 * n as i64 - n_params as i64;
    let scale = if dof > 0 { (ss / dof as f64).sqrt().max(1e-15) } else { mad };
    let flags = res.iter().zip(kept).map(|(r, k)| *k && r.norm() / scale > OUTLIER_THRESHOLD).collect();
    (scale, flags)
}

fn cost(res: &[Vector3<f64>], use_: &[bool], loss: Loss, scale: f64) -> f64 {
    res.iter().zip(use_).filter(|(_, u)| **u).map(|(r, _)| scale * scale * loss.rho(r.norm() / scale)).sum()
}

/// The readings and the two nominal chains.
#[derive(Clone, Copy)]
struct Problem<'a> {
    clasps: &'a [JointClasp],
    a: &'a Chain,
    b: &'a Chain,
}

/// Robust LM at a fixed scale on the clasps in `use_`: returns the state and the iterations.
fn solve_lm(
    pb: Problem<'_>,
    mut s: State,
    params: &[Param],
    use_: &[bool],
    scale: f64,
    options: &RefineOptions,
) -> Result<(State, usize), CalibError> {
    let Problem { clasps, a, b } = pb;
    let loss = options.loss;
    let mut lambda = 1e-6;
    let (mut res, mut jac) = linearise(clasps, a, b, &s, params);
    let mut f = cost(&res, use_, loss, scale);
    let np = 6 + params.len();
    for it in 1..=options.max_iterations {
        let mut h = DMatrix::zeros(np, np);
        let mut g = DVector::zeros(np);
        for (i, r) in res.iter().enumerate() {
            if !use_[i] {
                continue;
            }
            let w = loss.weight(r.norm() / scale);
            let ji = jac.rows(3 * i, 3);
            h += w * ji.transpose() * ji;
            g += w * ji.transpose() * r;
        }
        let mut step;
        loop {
            let mut damped = h.clone();
            for k in 0..np {
                damped[(k, k)] += lambda * h[(k, k)].max(1e-18);
            }
            let Some(chol) = damped.cholesky() else {
                lambda *= 10.0;
                if lambda > 1e12 {
                    return Ok((s, it));
                }
                continue;
            };
            let delta = -chol.solve(&g);
            step = delta.norm();
            let cand = s.stepped(&delta, params);
            let (cres, cjac) = linearise(clasps, a, b, &cand, params);
            let fc = cost(&cres, use_, loss, scale);
            if fc <= f {
                s = cand;
                res = cres;
                jac = cjac;
                f = fc;
                lambda = (lambda * 0.1).max(1e-12);
                break;
            }
            lambda *= 10.0;
            if lambda > 1e12 {
                return Ok((s, it));
            }
        }
        if step < options.step_tolerance {
            return Ok((s, it));
        }
    }
    Err(CalibError::NotConverged { iterations: options.max_iterations, last_step: f64::NAN, last: Box::new(s.x) })
}

/// Checks the readings: joint counts and finite values, naming the clasp.
fn check_clasps(clasps: &[JointClasp], a: &Chain, b: &Chain) -> Result<(), CalibError> {
    for c in clasps {
        for (who, chain, q) in [("A", a, &c.q_a), ("B", b, &c.q_b)] {
            chain
                .check_q(q)
                .map_err(|e| CalibError::BadReadings { clasp: c.id.clone(), message: format!("robot {who}: {e}") })?;
        }
    }
    Ok(())
}

/// Generic clasps near the user's: each clasp's B joints turned at random (up to 0.3 rad),
/// and A's joints found by position-only IK (from a wrist turned at random) to meet B's TCP
/// through the current base estimate, so the pairs are consistent as real clasps are. The
/// structural identifiability is judged on these; the user's clasps are used where IK fails.
fn generic_clasps(clasps: &[JointClasp], a: &Chain, b: &Chain, x: &Isometry3<f64>, n: usize) -> Vec<JointClasp> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x1d3_7f1f);
    let mut out = Vec::with_capacity(n);
    for k in 0..4 * n {
        if out.len() == n {
            break;
        }
        let c = &clasps[k % clasps.len()];
        let q_b: Vec<f64> = c
            .q_b
            .iter()
            .zip(b.joints())
            .map(|(q, j)| (q + rng.random_range(-0.3..0.3)).clamp(j.lower, j.upper))
            .collect();
        let p = x.transform_point(&Point3::from(b.base_from_tip(&q_b).translation.vector));
        let start: Vec<f64> = c
            .q_a
            .iter()
            .zip(a.joints())
            .enumerate()
            .map(
                |(i, (q, j))| {
                    if i + 3 >= a.dof() { (q + rng.random_range(-0.5..0.5)).clamp(j.lower, j.upper) } else { *q }
                },
            )
            .collect();
        if let Some(q_a) = crate::kinematics::reach(a, &p, &start) {
            // the load of the clasp it was drawn near: close enough to judge what is determinable
            out.push(JointClasp { id: format!("generic{k}"), q_a, q_b, torques: c.torques.clone() });
        }
    }
    if out.len() < n {
        out.extend(clasps.iter().cloned());
    }
    out
}

/// Why a parameter is held.
enum Held {
    /// Its column is (all but) a combination of the base and kept columns.
    Dependent {
        /// At generic clasps too.
        structural: bool,
    },
    /// Determined by these clasps, but to no better than the prior: `(sigma, prior sigma)`.
    PriorBetter(f64, f64),
}

/// The words for why parameter `p` (column `k` of `jac`: base 6, then `cands`) is held, with
/// what the estimate absorbs of it (`coef`: its combination of the base and kept columns).
#[allow(clippy::too_many_arguments)]
fn reason(
    p: &Param,
    a: &Chain,
    b: &Chain,
    x: &Isometry3<f64>,
    why: &Held,
    jac: &DMatrix<f64>,
    k: usize,
    kept: &[(usize, Param)],
    coef: &DVector<f64>,
) -> String {
    let chain = if p.side == Side::A { a } else { b };
    let robot = if p.side == Side::A { "A" } else { "B" };
    let joint = &chain.joints()[p.joint];
    let (what, unit, per_unit) = match (p.kind, joint.kind) {
        (ParamKind::ZeroOffset, JointKind::Prismatic) => ("offset", "mm", 1e-3),
        (ParamKind::ZeroOffset, _) => ("offset", "deg", 1f64.to_radians()),
        (ParamKind::LinkLength, _) => ("length", "mm", 1e-3),
        (ParamKind::Compliance, _) => ("compliance", "urad/(N m)", 1e-6),
    };
    let col = jac.column(k);
    let per_clasp = (jac.nrows() as f64 / 3.0).sqrt();
    if let Held::PriorBetter(sigma, prior) = why {
        return format!(
            "these clasps determine it to ±{:.4} {unit}, no better than the prior's ±{:.4} {unit}: it stays at \
             zero and the prior's spread is in the uncertainty",
            sigma / per_unit,
            prior / per_unit
        );
    }
    let structural = matches!(why, Held::Dependent { structural: true });
    if col.norm() / per_clasp <= NO_EFFECT_M {
        return match p.kind {
            ParamKind::ZeroOffset => format!(
                "robot {robot}'s joint `{}` turns about an axis through the TCP at every clasp: its {what} moves no clasp point",
                joint.name
            ),
            ParamKind::LinkLength => format!("lengthening joint `{}`'s origin moves no clasp point", joint.name),
            ParamKind::Compliance => format!(
                "robot {robot}'s joint `{}` carries no holding torque at these clasps (or turns about an axis \
                 through the TCP): its compliance moves no clasp point",
                joint.name
            ),
        };
    }
    let head = if structural { "no clasp set can determine it" } else { "these clasps do not determine it" };
    let base_cols: Vec<usize> = (0..6).collect();
    let on_base = combination(jac, k, &base_cols);
    let base_fit = (DMatrix::from_fn(jac.nrows(), 6, |i, j| jac[(i, j)]) * &on_base - col).norm() / col.norm();
    if base_fit <= INDEPENDENT_MIN {
        let first = if p.joint == 0 {
            format!(": robot {robot}'s first joint carries all its points rigidly")
        } else {
            String::new()
        };
        let omega = Vector3::new(on_base[0], on_base[1], on_base[2]) * per_unit;
        let shift = Vector3::new(on_base[3], on_base[4], on_base[5]) * per_unit;
        return if omega.norm() > 1e-12 {
            // Turning every point of base A about the line through c is X' = M X with
            // dt = omega x (t - c), so c (across the line) = t + omega x dt / |omega|^2.
            let axis = omega.normalize();
            let t = x.translation.vector;
            let c = (t - axis * axis.dot(&t) + omega.cross(&shift) / omega.norm_squared()) * 1e3;
            let pitch = shift.dot(&axis) * 1e3;
            format!(
                "{head}{first}; it is the same as turning the base transform about the line through \
                 ({:.1}, {:.1}, {:.1}) mm along ({:.3}, {:.3}, {:.3}) of base A, {:.4} deg per {unit}{}, which the \
                 estimate absorbs",
                c.x,
                c.y,
                c.z,
                axis.x,
                axis.y,
                axis.z,
                omega.norm().to_degrees(),
                if pitch.abs() > 1e-6 { format!(" with {pitch:.4} mm along it") } else { String::new() }
            )
        } else {
            let dir = shift.normalize();
            format!(
                "{head}{first}; 1 {unit} of it is the same as shifting the base transform by {:.4} mm along \
                 ({:.3}, {:.3}, {:.3}) of base A, which the estimate absorbs",
                shift.norm() * 1e3,
                dir.x,
                dir.y,
                dir.z
            )
        };
    }
    let mut parts: Vec<(f64, String)> = kept
        .iter()
        .enumerate()
        .map(|(m, (col_k, q))| ((jac.column(*col_k) * coef[6 + m]).norm() / col.norm(), param_name(q, a, b)))
        .collect();
    parts.sort_by(|x, y| y.0.total_cmp(&x.0));
    let names: Vec<String> = parts.iter().take(4).map(|(w, n)| format!("{n} ({:.0}%)", w * 100.0)).collect();
    format!(
        "{head}: its effect on the clasp points is a combination of the base transform and {} (each term's size \
         relative to its own)",
        names.join(", ")
    )
}

/// Regularised incomplete beta `I_x(a, b)` (continued fraction, Numerical Recipes' `betacf`).
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_gamma = |z: f64| -> f64 {
        // Lanczos (g = 7, n = 9)
        const C: [f64; 9] = [
            0.999_999_999_999_809_9,
            676.520_368_121_885_1,
            -1_259.139_216_722_402_8,
            771.323_428_777_653_1,
            -176.615_029_162_140_6,
            12.507_343_278_686_905,
            -0.138_571_095_265_720_12,
            9.984_369_578_019_572e-6,
            1.505_632_735_149_311_6e-7,
        ];
        let z = z - 1.0;
        let mut s = C[0];
        for (i, c) in C.iter().enumerate().skip(1) {
            s += c / (z + i as f64);
        }
        let t = z + 7.5;
        0.5 * (2.0 * std::f64::consts::PI).ln() + (z + 0.5) * t.ln() - t + s.ln()
    };
    let front = (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    let cf = |x: f64, a: f64, b: f64| -> f64 {
        let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
        let mut c = 1.0;
        let mut d = 1.0 - qab * x / qap;
        if d.abs() < 1e-300 {
            d = 1e-300;
        }
        d = 1.0 / d;
        let mut h = d;
        for m in 1..300 {
            let m = m as f64;
            let m2 = 2.0 * m;
            let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
            d = 1.0 + aa * d;
            d = if d.abs() < 1e-300 { 1e-300 } else { d };
            c = 1.0 + aa / c;
            c = if c.abs() < 1e-300 { 1e-300 } else { c };
            d = 1.0 / d;
            h *= d * c;
            let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
            d = 1.0 + aa * d;
            d = if d.abs() < 1e-300 { 1e-300 } else { d };
            c = 1.0 + aa / c;
            c = if c.abs() < 1e-300 { 1e-300 } else { c };
            d = 1.0 / d;
            let del = d * c;
            h *= del;
            if (del - 1.0).abs() < 1e-14 {
                break;
            }
        }
        h
    };
    if x < (a + 1.0) / (a + b + 2.0) { front * cf(x, a, b) / a } else { 1.0 - front * cf(1.0 - x, b, a) / b }
}

/// Upper tail `P(F > f)` of the F distribution with `d1`, `d2` degrees of freedom.
pub fn f_distribution_tail(f: f64, d1: f64, d2: f64) -> f64 {
    if f.is_nan() || f <= 0.0 {
        return 1.0;
    }
    incomplete_beta(d2 / (d2 + d1 * f), d2 / 2.0, d1 / 2.0)
}

/// The p-value below which the residual test reports unmodelled kinematic error.
pub const RESIDUAL_TEST_P: f64 = 1e-3;

/// Identifies the base transform and the chosen kinematic parameters from joint readings.
///
/// Starts from the base-only refined solution on the nominal models; holds at zero (and
/// reports) every parameter the clasps cannot determine; refuses too few clasps for the
/// parameters the model can determine.
pub fn identify(
    clasps: &[JointClasp],
    a: &Chain,
    b: &Chain,
    options: &IdentifyOptions,
) -> Result<Identification, CalibError> {
    check_clasps(clasps, a, b)?;
    if let Some(c) = options.known_compliance_rad_per_nm
        && !(c.is_finite() && c >= 0.0)
    {
        return Err(CalibError::BadPrior(format!("known joint compliance {c} rad/(N m)")));
    }
    if options.params.compliance || options.known_compliance_rad_per_nm.is_some() {
        for c in clasps {
            match &c.torques {
                Some((ta, tb)) if ta.len() == a.dof() && tb.len() == b.dof() => {
                    if let Some(v) = ta.iter().chain(tb).find(|v| !v.is_finite()) {
                        return Err(CalibError::BadReadings {
                            clasp: c.id.clone(),
                            message: format!("joint torque {v} is not finite"),
                        });
                    }
                }
                _ => {
                    return Err(CalibError::BadReadings {
                        clasp: c.id.clone(),
                        message: "joint compliance needs both robots' joint torques at every clasp".into(),
                    });
                }
            }
        }
    }
    if let Some(s) = options.sigma_point_m
        && !(s.is_finite() && s > 0.0)
    {
        return Err(CalibError::BadSigma(s));
    }
    if let Some(p) = options.prior
        && !(p.zero_offset_sigma_rad.is_finite()
            && p.zero_offset_sigma_rad >= 0.0
            && p.link_length_sigma_m.is_finite()
            && p.link_length_sigma_m >= 0.0
            && p.compliance_sigma_rad_per_nm.is_none_or(|c| c.is_finite() && c >= 0.0))
    {
        return Err(CalibError::BadPrior(format!("{p:?}")));
    }
    let nominal_pairs: Vec<ClaspPair> = clasps
        .iter()
        .map(|c| {
            ClaspPair::new(
                c.id.clone(),
                Point3::from(a.base_from_tip(&c.q_a).translation.vector),
                Point3::from(b.base_from_tip(&c.q_b).translation.vector),
            )
        })
        .collect();
    let base_options =
        super::CalibOptions { method: Method::Refined, sigma_point_m: options.sigma_point_m, refine: options.refine };
    let base_only = calibrate(&nominal_pairs, &base_options)?;
    let n = clasps.len();
    let start = |dof: usize| JointCorrections {
        compliance_rad_per_nm: vec![options.known_compliance_rad_per_nm.unwrap_or(0.0); dof],
        ..JointCorrections::zero(dof)
    };
    let zero = State { x: base_only.base_a_from_base_b, ca: start(a.dof()), cb: start(b.dof()) };

    // Structural identifiability at generic configurations, then at these clasps.
    let cands = universe(a, b, options.params);
    let idx: Vec<usize> = (6..6 + cands.len()).collect();
    let generic = generic_clasps(clasps, a, b, &zero.x, (6 + cands.len()).div_ceil(3) * 4 + 8);
    let (_, gjac) = linearise(&generic, a, b, &zero, &cands);
    let (g_kept, _) = select(&gjac, &idx);
    let (_, jac0) = linearise(clasps, a, b, &zero, &cands);
    let (kept_cols, held_cols) = select(&jac0, &g_kept);
    let structural_held: Vec<usize> = idx.iter().copied().filter(|k| !g_kept.contains(k)).collect();
    let min_clasps = (6 + g_kept.len() + 1).div_ceil(3);
    if n < min_clasps {
        return Err(CalibError::TooFewClasps { method: "identify", needed: min_clasps, got: n });
    }
    let mut held_all: Vec<usize> = held_cols.iter().chain(&structural_held).copied().collect();
    held_all.sort_unstable();
    held_all.dedup();
    // With a prior, a parameter these clasps determine no better than the prior is better left
    // at zero (its spread then enters the model-error term): drop the worst, one at a time.
    let mut kept_cols = kept_cols;
    let mut prior_better: Vec<(usize, f64, f64)> = Vec::new();
    if let Some(prior) = options.prior {
        // The noise from a least-squares fit of every determinable parameter (the base-only
        // residuals would count the kinematic error as noise).
        let all_kept: Vec<Param> = kept_cols.iter().map(|&k| cands[k - 6]).collect();
        let sq = RefineOptions { loss: Loss::Squared, ..options.refine };
        let sigma_r = match options.sigma_point_m {
            Some(sp) => sp * std::f64::consts::SQRT_2,
            None => match solve_lm(Problem { clasps, a, b }, zero.clone(), &all_kept, &vec![true; n], 1.0, &sq) {
                Ok((fit, _)) => {
                    let (res, _) = linearise(clasps, a, b, &fit, &[]);
                    let dof = (3 * n) as f64 - (6 + all_kept.len()) as f64;
                    (res.iter().map(|r| r.norm_squared()).sum::<f64>() / dof.max(1.0)).sqrt()
                }
                Err(_) => base_only.uncertainty.sigma_point_m * std::f64::consts::SQRT_2,
            },
        };
        loop {
            let cols: Vec<usize> = (0..6).chain(kept_cols.iter().copied()).collect();
            let js = DMatrix::from_fn(jac0.nrows(), cols.len(), |i, j| jac0[(i, cols[j])]);
            let Some(inv) = (js.transpose() * &js).try_inverse() else { break };
            let worst = kept_cols
                .iter()
                .enumerate()
                .map(|(m, &k)| {
                    let sigma = sigma_r * inv[(6 + m, 6 + m)].max(0.0).sqrt();
                    (m, k, sigma, prior.sigma(cands[k - 6].kind).unwrap_or(f64::INFINITY))
                })
                .filter(|(.., sigma, p)| sigma > p)
                .max_by(|x, y| (x.2 / x.3).total_cmp(&(y.2 / y.3)));
            let Some((m, k, sigma, p)) = worst else { break };
            kept_cols.remove(m);
            prior_better.push((k, sigma, p));
            held_all.push(k);
        }
        held_all.sort_unstable();
    }
    let kept: Vec<Param> = kept_cols.iter().map(|&k| cands[k - 6]).collect();

    // Robust LM with scale and outlier rounds, on the kept parameters.
    let np = 6 + kept.len();
    let mut s = zero.clone();
    let mut use_ = vec![true; n];
    let (res0, _) = linearise(clasps, a, b, &s, &kept);
    let (mut scale, _) = robust_scale(&res0, &use_, np);
    let mut flags = vec![false; n];
    let mut iterations = 0;
    // Base only without a known wind-up: the refined solution as it is (the model-error term
    // and the test come below).
    let as_refined = kept.is_empty() && options.known_compliance_rad_per_nm.is_none();
    if as_refined {
        flags = (0..n).map(|i| base_only.outliers.contains(&i)).collect();
        use_ = flags.iter().map(|f| !f).collect();
        iterations = base_only.iterations;
    }
    for _round in 0..if as_refined { 0 } else { 20 } {
        let (next, it) = solve_lm(Problem { clasps, a, b }, s.clone(), &kept, &use_, scale, &options.refine)?;
        iterations += it;
        s = next;
        let (res, _) = linearise(clasps, a, b, &s, &kept);
        let (new_scale, new_flags) = robust_scale(&res, &vec![true; n], np);
        let settled = new_flags == flags && (new_scale - scale).abs() <= 1e-6 * scale;
        scale = new_scale;
        flags = new_flags;
        if !options.refine.loss.is_robust() || settled || flags.iter().filter(|f| !**f).count() * 3 <= np {
            break;
        }
        use_ = flags.iter().map(|f| !f).collect();
    }

    // Final linearisation over the kept parameters and every parameter not estimated.
    let with_torques = clasps.iter().all(|c| c.torques.is_some());
    let all = universe(a, b, ParamSet { zero_offsets: true, link_lengths: true, compliance: with_torques });
    let unestimated: Vec<Param> = all.iter().copied().filter(|p| !kept.contains(p)).collect();
    let mut lin_params = kept.clone();
    lin_params.extend(unestimated.iter().copied());
    let (res, jac_all) = linearise(clasps, a, b, &s, &lin_params);
    let loss = options.refine.loss;
    let mut a_mat = DMatrix::zeros(np, np);
    let mut b_mat = DMatrix::zeros(np, np);
    let mut g_mat = DMatrix::zeros(np, unestimated.len());
    let mut robust = vec![0.0; n];
    let mut rows_used = Vec::new();
    for i in 0..n {
        if !use_[i] || flags[i] {
            continue;
        }
        let e = res[i].norm() / scale;
        let w = if loss.is_robust() { loss.weight(e) } else { 1.0 };
        let hi = loss.residual_hessian(&res[i], scale);
        robust[i] = w;
        rows_used.push(i);
        let js = jac_all.view((3 * i, 0), (3, np));
        let ju = jac_all.view((3 * i, np), (3, unestimated.len()));
        a_mat += js.transpose() * hi * js;
        b_mat += (w * w) * js.transpose() * js;
        g_mat += w * js.transpose() * ju;
    }
    let a_inv = a_mat.clone().pseudo_inverse(1e-300).unwrap_or_else(|_| DMatrix::zeros(np, np));
    let prior_var: Vec<f64> =
        unestimated.iter().map(|p| options.prior.and_then(|pr| pr.sigma(p.kind)).map_or(0.0, |s| s * s)).collect();
    // Point noise from the residuals, without the model error's expected share.
    let dof = 3 * rows_used.len() as i64 - np as i64;
    let rss: f64 = rows_used.iter().map(|&i| res[i].norm_squared()).sum();
    let model_share: f64 = if options.prior.is_some() && !unestimated.is_empty() {
        // tr(Sigma_u J_u^T P_perp J_u) over the rows used (unit weights).
        let rows: Vec<usize> = rows_used.iter().flat_map(|&i| [3 * i, 3 * i + 1, 3 * i + 2]).collect();
        let js = DMatrix::from_fn(rows.len(), np, |r, c| jac_all[(rows[r], c)]);
        let ju = DMatrix::from_fn(rows.len(), unestimated.len(), |r, c| jac_all[(rows[r], np + c)]);
        let h = (js.transpose() * &js).pseudo_inverse(1e-300).unwrap_or_else(|_| DMatrix::zeros(np, np));
        let perp = &ju - &js * (h * js.transpose() * &ju);
        (0..unestimated.len()).map(|k| prior_var[k] * perp.column(k).norm_squared()).sum()
    } else {
        0.0
    };
    let mut warnings = base_only.warnings.clone();
    let (sigma_point_m, sigma_estimated) = match options.sigma_point_m {
        Some(sp) => (sp, false),
        None => {
            if dof <= 0 {
                warnings.push(Warning::NoRedundancy);
            }
            let noise_ss = (rss - model_share).max(0.1 * rss);
            ((noise_ss / dof.max(1) as f64).sqrt() / std::f64::consts::SQRT_2, true)
        }
    };
    let sigma_r2 = 2.0 * sigma_point_m * sigma_point_m;
    let model_cov = options.prior.map(|_| {
        &a_inv * (&g_mat * DMatrix::from_diagonal(&DVector::from_vec(prior_var.clone())) * g_mat.transpose()) * &a_inv
    });
    let mut cov = &a_inv * (&b_mat * sigma_r2) * &a_inv;
    if let Some(m) = &model_cov {
        cov += m;
    }
    let info_inv = a_mat.pseudo_inverse(1e-300).unwrap_or_else(|_| DMatrix::zeros(np, np));
    let base_block = |m: &DMatrix<f64>| Matrix6::from_fn(|i, j| m[(i, j)]);

    // Residual test (base only, no prior): does fitting every identifiable parameter lower
    // the residuals beyond what the noise explains?
    let residual_test = if options.params.is_empty() && options.prior.is_none() {
        residual_test(clasps, a, b, &zero, options)
    } else {
        None
    };
    if let Some(t) = residual_test
        && t.p_value < RESIDUAL_TEST_P
    {
        warnings.push(Warning::UnmodelledKinematics {
            f: t.f,
            p_value: t.p_value,
            rss_ratio: t.rss_identified / t.rss_base_only,
        });
    }

    // Reasons for the held parameters.
    let (_, jac_reason) = linearise(clasps, a, b, &s, &cands);
    let over: Vec<usize> = (0..6).chain(kept_cols.iter().copied()).collect();
    let kept_pairs: Vec<(usize, Param)> = kept_cols.iter().copied().zip(kept.iter().copied()).collect();
    let unidentifiable: Vec<Unidentifiable> = held_all
        .iter()
        .map(|&k| {
            let p = cands[k - 6];
            let coef = combination(&jac_reason, k, &over);
            let structural = structural_held.contains(&k);
            let why = match prior_better.iter().find(|(c, ..)| *c == k) {
                Some(&(_, sigma, prior)) => Held::PriorBetter(sigma, prior),
                None => Held::Dependent { structural },
            };
            Unidentifiable {
                parameter: param_name(&p, a, b),
                structural,
                reason: reason(&p, a, b, &s.x, &why, &jac_reason, k, &kept_pairs, &coef),
                absorbed_by_base: std::array::from_fn(|i| coef[i]),
            }
        })
        .collect();

    let params: Vec<ParamEstimate> = cands
        .iter()
        .map(|p| {
            let chain = if p.side == Side::A { a } else { b };
            let pos = kept.iter().position(|q| q == p);
            ParamEstimate {
                param: *p,
                joint_name: chain.joints()[p.joint].name.clone(),
                value: s.get(p),
                sigma: pos.map(|k| cov[(6 + k, 6 + k)].max(0.0).sqrt()),
                identifiable: pos.is_some(),
            }
        })
        .collect();
    let (scaled, _) = normalised(&jac0);
    let mut singular_values: Vec<f64> = scaled.svd(false, false).singular_values.iter().copied().collect();
    singular_values.sort_by(|x, y| y.total_cmp(x));

    let calibration = if as_refined && options.prior.is_none() {
        // base only, nothing to add: the refined calibration as `calibrate` gives it
        Calibration { warnings, ..base_only }
    } else {
        let (res_final, _) = linearise(clasps, a, b, &s, &[]);
        let normalized_residuals = res_final.iter().map(|r| r.norm() / scale).collect();
        let outliers = (0..n).filter(|&i| flags[i]).collect();
        Calibration {
            method: Method::Refined,
            base_a_from_base_b: s.x,
            clasp_ids: clasps.iter().map(|c| c.id.clone()).collect(),
            residuals_m: res_final,
            normalized_residuals,
            outliers,
            weights: robust,
            conditioning: base_only.conditioning,
            uncertainty: Uncertainty {
                sigma_point_m,
                sigma_estimated,
                covariance: base_block(&cov),
                crb: base_block(&info_inv) * sigma_r2,
                model_error: model_cov.as_ref().map(base_block),
            },
            warnings,
            iterations,
        }
    };
    Ok(Identification {
        calibration,
        params_asked: options.params,
        params,
        corrections_a: s.ca,
        corrections_b: s.cb,
        singular_values,
        unidentifiable,
        min_clasps,
        prior: options.prior,
        residual_test,
    })
}

/// The nested-model F test: base only against every identifiable offset and length.
fn residual_test(
    clasps: &[JointClasp],
    a: &Chain,
    b: &Chain,
    zero: &State,
    options: &IdentifyOptions,
) -> Option<ResidualTest> {
    let cands = universe(a, b, ParamSet { zero_offsets: true, link_lengths: true, compliance: false });
    let idx: Vec<usize> = (6..6 + cands.len()).collect();
    let (res0, jac0) = linearise(clasps, a, b, zero, &cands);
    let (kept_cols, _) = select(&jac0, &idx);
    let kept: Vec<Param> = kept_cols.iter().map(|&k| cands[k - 6]).collect();
    let n = clasps.len();
    let dof1 = 3 * n as i64 - 6 - kept.len() as i64;
    if kept.is_empty() || dof1 <= 0 {
        return None;
    }
    let opts = RefineOptions { loss: Loss::Squared, ..options.refine };
    let (s1, _) = solve_lm(Problem { clasps, a, b }, zero.clone(), &kept, &vec![true; n], 1.0, &opts).ok()?;
    let (res1, _) = linearise(clasps, a, b, &s1, &[]);
    let rss0: f64 = res0.iter().map(|r| r.norm_squared()).sum();
    let rss1: f64 = res1.iter().map(|r| r.norm_squared()).sum();
    let d1 = kept.len() as f64;
    let d2 = dof1 as f64;
    let f = ((rss0 - rss1).max(0.0) / d1) / (rss1 / d2).max(1e-300);
    Some(ResidualTest {
        rss_base_only: rss0,
        rss_identified: rss1,
        added: kept.len(),
        f,
        p_value: f_distribution_tail(f, d1, d2),
    })
}
