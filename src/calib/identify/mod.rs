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

mod ftest;
mod identifiability;
mod model;
mod params;

use nalgebra::{DMatrix, DVector, Isometry3, Matrix6, Point3};

use super::refine::Loss;
use super::{CalibError, Calibration, ClaspPair, Method, RefineOptions, Uncertainty, Warning, calibrate};
use crate::kinematics::{Chain, JointCorrections};
pub use ftest::{chi_square_tail, f_distribution_tail};
pub use identifiability::INDEPENDENT_MIN;
pub(crate) use identifiability::select_after;
use identifiability::{Held, combination, generic_clasps, normalised, reason, select};
use model::{Problem, State, check_clasps, linearise, robust_scale, solve_lm};
use params::universe;
pub use params::{
    Identification, IdentifyOptions, JointClasp, KinematicPrior, Param, ParamEstimate, ParamKind, ParamSet,
    ResidualTest, Side, Unidentifiable, UnknownParamSet, param_name,
};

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
    // the base-only fit is a start: the plausibility bound applies to the identified residuals
    let base_options = super::CalibOptions {
        method: Method::Refined,
        sigma_point_m: options.sigma_point_m,
        refine: options.refine,
        max_rms_residual_m: f64::INFINITY,
    };
    let base_only = match calibrate(&nominal_pairs, &base_options) {
        Ok(c) => c,
        // a spread "below the noise" may be data that are no clasp points at all (readings in
        // degrees): say which, with the plausibility bound the identification keeps
        Err(e @ CalibError::Undetermined { .. }) => {
            let checked = super::CalibOptions { max_rms_residual_m: options.max_rms_residual_m, ..base_options };
            let (ca, cb) = super::check_spread(&nominal_pairs, "refined", false)?;
            super::solve::svd_checks(&nominal_pairs, Method::Refined, (&ca, &cb), &checked)?;
            return Err(e);
        }
        Err(e) => return Err(e),
    };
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
    let min_clasps = Method::Refined.min_clasps().max((6 + g_kept.len() + 1).div_ceil(3));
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
    super::solve::plausible(
        Method::Refined,
        clasps.iter().map(|c| c.id.as_str()).zip(calibration.weights.iter().copied()),
        &calibration.residuals_m,
        &calibration.outliers,
        options.max_rms_residual_m,
    )?;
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

/// For planning clasps: each clasp's residual Jacobian at the nominal models (no
/// corrections) and the base estimate `x`, 3 rows a clasp; columns the base (rotation, then
/// translation) and then `params` (a compliance column needs the clasp's torques).
pub fn clasp_jacobian(
    clasps: &[JointClasp],
    a: &Chain,
    b: &Chain,
    x: &Isometry3<f64>,
    params: &[Param],
) -> DMatrix<f64> {
    let s = State { x: *x, ca: JointCorrections::zero(a.dof()), cb: JointCorrections::zero(b.dof()) };
    linearise(clasps, a, b, &s, params).1
}

/// Every parameter of `set` the chains have (a link length needs an origin with a length).
pub fn parameters(a: &Chain, b: &Chain, set: ParamSet) -> Vec<Param> {
    universe(a, b, set)
}

/// The parameters of `set` that clasps can determine at all: the structural test of
/// [`identify`] at generic clasps near `near`, through the base estimate `x`.
pub fn determinable(near: &[JointClasp], a: &Chain, b: &Chain, x: &Isometry3<f64>, set: ParamSet) -> Vec<Param> {
    let cands = universe(a, b, set);
    if cands.is_empty() || near.is_empty() {
        return Vec::new();
    }
    let idx: Vec<usize> = (6..6 + cands.len()).collect();
    let generic = generic_clasps(near, a, b, x, (6 + cands.len()).div_ceil(3) * 4 + 8);
    let zero = State { x: *x, ca: JointCorrections::zero(a.dof()), cb: JointCorrections::zero(b.dof()) };
    let (_, gjac) = linearise(&generic, a, b, &zero, &cands);
    let (kept, _) = select(&gjac, &idx);
    kept.iter().map(|&k| cands[k - 6]).collect()
}

/// Of `params`, those that `clasps` themselves determine beside the base (the same pivoted
/// test as [`identify`]'s at the user's clasps), in their order.
pub fn determinable_at(
    clasps: &[JointClasp],
    a: &Chain,
    b: &Chain,
    x: &Isometry3<f64>,
    params: &[Param],
) -> Vec<Param> {
    if params.is_empty() || clasps.is_empty() {
        return Vec::new();
    }
    let zero = State { x: *x, ca: JointCorrections::zero(a.dof()), cb: JointCorrections::zero(b.dof()) };
    let (_, jac) = linearise(clasps, a, b, &zero, params);
    let idx: Vec<usize> = (6..6 + params.len()).collect();
    let (kept, _) = select(&jac, &idx);
    let mut kept: Vec<usize> = kept;
    kept.sort_unstable();
    kept.iter().map(|&k| params[k - 6]).collect()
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
