//! One entry point: pick a method, solve, and return the estimate with its diagnostics.

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::problem::{MAX_RMS_RESIDUAL_M, NEAR_DEGENERATE_CONDITION, SPREAD_OVER_NOISE};
use super::refine::{RefineOptions, refine, scale_and_outliers};
use super::uncertainty::{Uncertainty, cramer_rao, gan_dai_covariance, m_estimator_covariance};
use super::{CalibError, ClaspPair, Conditioning, Degeneracy, check_spread, gan_dai, horn, svd, validate};

/// A calibration method, selectable by name (its name in files too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Gan & Dai (2011): difference vectors, `R0 = A B^+`, Frobenius-nearest rotation by quaternion.
    GanDai,
    /// Horn (1987) quaternion closed form.
    Horn,
    /// Arun / Umeyama SVD closed form with the reflection guard.
    Svd,
    /// Robust Levenberg–Marquardt on SE(3) from the SVD estimate (the default).
    Refined,
}

impl Method {
    /// Every method, in report order.
    pub const ALL: [Method; 4] = [Method::GanDai, Method::Horn, Method::Svd, Method::Refined];

    /// The method's name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            Method::GanDai => "gan-dai",
            Method::Horn => "horn",
            Method::Svd => "svd",
            Method::Refined => "refined",
        }
    }

    /// Clasps needed at least: four for every method. Three non-collinear points determine a
    /// transform exactly, with nothing left over to check it or to estimate the noise; Gan &
    /// Dai's eq. 13 needs four non-coplanar points in any case.
    pub fn min_clasps(self) -> usize {
        4
    }
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| format!("unknown method `{s}` (expected gan-dai, horn, svd or refined)"))
    }
}

/// How to calibrate.
#[derive(Debug, Clone, Copy)]
pub struct CalibOptions {
    /// The method.
    pub method: Method,
    /// Per-axis noise of each measured point (m); estimated from the residuals when `None`.
    pub sigma_point_m: Option<f64>,
    /// Loss and limits of the `refined` method.
    pub refine: RefineOptions,
    /// The plausibility bound (m) on the rms residual of the clasps the fit keeps
    /// ([`MAX_RMS_RESIDUAL_M`] by default): beyond it the fit is refused as
    /// [`CalibError::Implausible`].
    pub max_rms_residual_m: f64,
}

impl Default for CalibOptions {
    fn default() -> Self {
        CalibOptions {
            method: Method::Refined,
            sigma_point_m: None,
            refine: RefineOptions::default(),
            max_rms_residual_m: MAX_RMS_RESIDUAL_M,
        }
    }
}

impl CalibOptions {
    /// The defaults with another method.
    pub fn with_method(method: Method) -> Self {
        CalibOptions { method, ..Default::default() }
    }
}

/// Something the user should know although the solve succeeded.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// The clasp points barely span the directions the method needs.
    NearDegenerate {
        /// The relevant condition number (largest over smallest needed singular value).
        condition_number: f64,
    },
    /// The method does not use per-clasp weights, but some differ from 1.
    WeightsIgnored,
    /// Too few clasps to estimate the noise from the residuals (no redundancy).
    NoRedundancy,
    /// The residual test finds kinematic error the base-only model does not have: fitting the
    /// joint offsets and link lengths lowers the residuals far beyond what noise explains.
    UnmodelledKinematics {
        /// F statistic of the nested-model test.
        f: f64,
        /// Its p-value.
        p_value: f64,
        /// Residual sum of squares with the parameters over without.
        rss_ratio: f64,
    },
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Warning::NearDegenerate { condition_number } => write!(
                f,
                "clasp points are nearly degenerate (condition number {condition_number:.1}): \
                 spread the clasps over all three directions of the workspace"
            ),
            Warning::WeightsIgnored => write!(f, "gan-dai ignores per-clasp weights (the paper has none)"),
            Warning::NoRedundancy => write!(f, "no redundant clasps: the noise cannot be estimated from residuals"),
            Warning::UnmodelledKinematics { f: stat, p_value, rss_ratio } => write!(
                f,
                "the residuals show kinematic error the base-only model ignores: fitting joint offsets and link \
                 lengths leaves {:.0}% of the residual sum (F = {stat:.1}, p = {p_value:.1e}); the stated uncertainty \
                 does not include it: identify (--identify joint-offsets,link-lengths) or state a kinematic prior",
                rss_ratio * 100.0
            ),
        }
    }
}

/// A calibration: the estimate and everything needed to judge it.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The method used.
    pub method: Method,
    /// The estimate: a point in base B maps to base A by this.
    pub base_a_from_base_b: Isometry3<f64>,
    /// Clasp ids in input order.
    pub clasp_ids: Vec<String>,
    /// Residual vector `p^A - X p^B` of each clasp (m), in input order.
    pub residuals_m: Vec<Vector3<f64>>,
    /// Residual norm over the per-axis residual scale of [`scale_and_outliers`](super::scale_and_outliers):
    /// for clean Gaussian data it follows (nearly) a chi distribution with 3 degrees of freedom.
    pub normalized_residuals: Vec<f64>,
    /// Indices of clasps flagged as outliers (normalised residual above
    /// [`OUTLIER_THRESHOLD`](super::OUTLIER_THRESHOLD)).
    pub outliers: Vec<usize>,
    /// Final weight of each clasp in the solve: user weight times robust weight.
    pub weights: Vec<f64>,
    /// Spread of the clasp points in base A.
    pub conditioning: Conditioning,
    /// Uncertainty and the Cramér–Rao bound.
    pub uncertainty: Uncertainty,
    /// Warnings.
    pub warnings: Vec<Warning>,
    /// Iterations (0 for closed forms).
    pub iterations: usize,
}

impl Calibration {
    /// RMS of the residual norms (m).
    pub fn rms_residual_m(&self) -> f64 {
        let n = self.residuals_m.len().max(1) as f64;
        (self.residuals_m.iter().map(|r| r.norm_squared()).sum::<f64>() / n).sqrt()
    }
    /// Largest residual norm (m).
    pub fn max_residual_m(&self) -> f64 {
        self.residuals_m.iter().map(|r| r.norm()).fold(0.0, f64::max)
    }
    /// Index of the clasp with the largest normalised residual.
    pub fn worst_clasp(&self) -> usize {
        self.normalized_residuals
            .iter()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |b, (i, &v)| if v > b.1 { (i, v) } else { b })
            .0
    }
}

/// The checks of [`calibrate`] on the plain least-squares (SVD) fit: plausible residuals, and
/// a spread above the noise they show in every direction `method` needs.
pub(crate) fn svd_checks(
    pairs: &[ClaspPair],
    method: Method,
    conditioning: (&Conditioning, &Conditioning),
    options: &CalibOptions,
) -> Result<(), CalibError> {
    let x = svd(pairs)?;
    let res: Vec<Vector3<f64>> = pairs.iter().map(|p| p.p_in_a.coords - x.transform_point(&p.p_in_b).coords).collect();
    let (_, flags) = scale_and_outliers(pairs, &res);
    let outliers: Vec<usize> = (0..pairs.len()).filter(|&i| flags[i]).collect();
    plausible(method, pairs.iter().map(|p| (p.id.as_str(), p.weight)), &res, &outliers, options.max_rms_residual_m)?;
    let kept: Vec<usize> = (0..pairs.len()).filter(|i| pairs[*i].weight > 0.0 && !outliers.contains(i)).collect();
    let dof = (3 * kept.len() as i64 - 6).max(1) as f64;
    let ss: f64 = kept.iter().map(|&i| pairs[i].weight * res[i].norm_squared()).sum();
    let sigma = options.sigma_point_m.unwrap_or((ss / dof).sqrt() / std::f64::consts::SQRT_2);
    spread_above_noise(method, conditioning, sigma)
}

/// Refuses a set whose spread (in either base) across a direction `method` needs (across the
/// line; for Gan & Dai, out of the plane) is not above [`SPREAD_OVER_NOISE`] times `sigma_m`.
fn spread_above_noise(
    method: Method,
    conditioning: (&Conditioning, &Conditioning),
    sigma_m: f64,
) -> Result<(), CalibError> {
    for c in [conditioning.0, conditioning.1] {
        let (spread_m, kind, what) = if method == Method::GanDai {
            (c.singular_values_m[2], Degeneracy::Coplanar, "plane")
        } else {
            (c.singular_values_m[1], Degeneracy::Collinear, "line")
        };
        if spread_m <= SPREAD_OVER_NOISE * sigma_m {
            return Err(CalibError::Undetermined {
                kind,
                what,
                method: method.name(),
                spread_m,
                noise_m: sigma_m,
                singular_values_m: c.singular_values_m,
            });
        }
    }
    Ok(())
}

/// Refuses a fit whose rms residual over the clasps it kept (weight above zero, not an
/// outlier) exceeds `bound_m`: no clasp leaves residuals of centimetres.
pub(crate) fn plausible<'a>(
    method: Method,
    clasps: impl Iterator<Item = (&'a str, f64)>,
    residuals_m: &[Vector3<f64>],
    outliers: &[usize],
    bound_m: f64,
) -> Result<(), CalibError> {
    let clasps: Vec<(&str, f64)> = clasps.collect();
    let kept: Vec<usize> = (0..clasps.len()).filter(|i| clasps[*i].1 > 0.0 && !outliers.contains(i)).collect();
    if kept.is_empty() {
        return Ok(());
    }
    let rms_m = (kept.iter().map(|&i| residuals_m[i].norm_squared()).sum::<f64>() / kept.len() as f64).sqrt();
    if rms_m <= bound_m {
        return Ok(());
    }
    let worst = kept.iter().copied().max_by(|&i, &j| residuals_m[i].norm().total_cmp(&residuals_m[j].norm()));
    let worst = worst.unwrap_or(kept[0]);
    Err(CalibError::Implausible {
        method: method.name(),
        rms_m,
        kept: kept.len(),
        worst_clasp: clasps[worst].0.to_string(),
        worst_m: residuals_m[worst].norm(),
        bound_m,
    })
}

/// The bare estimate of one method, without diagnostics (what the benchmarks time).
pub fn estimate(pairs: &[ClaspPair], options: &CalibOptions) -> Result<Isometry3<f64>, CalibError> {
    match options.method {
        Method::GanDai => gan_dai(pairs),
        Method::Horn => horn(pairs),
        Method::Svd => svd(pairs),
        Method::Refined => Ok(refine(pairs, svd(pairs)?, &options.refine)?.base_a_from_base_b),
    }
}

/// Calibrates `base_a_from_base_b` from clasp pairs, with diagnostics and uncertainty.
///
/// # Example
/// ```
/// use handclasp::calib::{calibrate, CalibOptions, ClaspPair, Method};
/// use nalgebra::{Isometry3, Point3, Vector3};
/// let truth = Isometry3::new(Vector3::new(1.2, 0.0, 0.0), Vector3::new(0.0, 0.0, 3.0));
/// let pairs: Vec<_> = [[0.4, 0.1, 0.2], [0.6, -0.2, 0.3], [0.5, 0.3, 0.6], [0.3, 0.0, 0.4], [0.5, -0.1, 0.1]]
///     .iter().enumerate()
///     .map(|(k, p)| {
///         let a = Point3::new(p[0], p[1], p[2]);
///         ClaspPair::new(format!("c{k}"), a, truth.inverse_transform_point(&a))
///     })
///     .collect();
/// let cal = calibrate(&pairs, &CalibOptions::with_method(Method::Horn)).unwrap();
/// assert!(cal.rms_residual_m() < 1e-12);
/// assert!(cal.outliers.is_empty());
/// ```
pub fn calibrate(pairs: &[ClaspPair], options: &CalibOptions) -> Result<Calibration, CalibError> {
    let method = options.method;
    if pairs.len() < method.min_clasps() {
        return Err(CalibError::TooFewClasps { method: method.name(), needed: method.min_clasps(), got: pairs.len() });
    }
    validate(pairs)?;
    if let Some(s) = options.sigma_point_m
        && !(s.is_finite() && s > 0.0)
    {
        return Err(CalibError::BadSigma(s));
    }
    let need_volume = method == Method::GanDai;
    let (conditioning, conditioning_b) = check_spread(pairs, method.name(), need_volume)?;
    let mut warnings = Vec::new();
    let relevant = if need_volume {
        conditioning.condition_number
    } else {
        conditioning.singular_values_m[0] / conditioning.singular_values_m[1]
    };
    if relevant > NEAR_DEGENERATE_CONDITION {
        warnings.push(Warning::NearDegenerate { condition_number: relevant });
    }
    if method == Method::GanDai && pairs.iter().any(|p| p.weight != 1.0) {
        warnings.push(Warning::WeightsIgnored);
    }

    let residuals_of = |x: &Isometry3<f64>| -> Vec<Vector3<f64>> {
        pairs.iter().map(|p| p.p_in_a.coords - x.transform_point(&p.p_in_b).coords).collect()
    };
    let closed = |x: Isometry3<f64>| {
        let res = residuals_of(&x);
        let (scale, flags) = scale_and_outliers(pairs, &res);
        let outliers = (0..pairs.len()).filter(|&i| flags[i]).collect::<Vec<_>>();
        (x, vec![1.0; pairs.len()], vec![Matrix3::identity(); pairs.len()], 0, scale, outliers)
    };
    let (x, robust, hessians, iterations, scale, outliers) = match method {
        Method::GanDai => closed(gan_dai(pairs)?),
        Method::Horn => closed(horn(pairs)?),
        Method::Svd => closed(svd(pairs)?),
        Method::Refined => {
            let r = match refine(pairs, svd(pairs)?, &options.refine) {
                Ok(r) => r,
                // an iteration that wanders is what a set without a determined rotation does:
                // say that, where the least-squares fit shows it
                Err(e @ CalibError::NotConverged { .. }) => {
                    svd_checks(pairs, method, (&conditioning, &conditioning_b), options)?;
                    return Err(e);
                }
                Err(e) => return Err(e),
            };
            (r.base_a_from_base_b, r.robust_weights, r.residual_hessians, r.iterations, r.scale_m, r.outliers)
        }
    };
    let residuals_m = residuals_of(&x);
    let normalized_residuals: Vec<f64> = residuals_m.iter().map(|r| r.norm() / scale).collect();
    // The noise is a property of the data, not of the estimator: estimate it from the
    // least-squares residuals of the clasps kept (a suboptimal estimator's larger residuals
    // would inflate it), user-weighted, with 6 parameters fitted. The same residuals judge
    // whether the data are clasp points at all: no clasp leaves centimetres (a poor estimate
    // on a near-degenerate set is refused below as undetermined, not as implausible data).
    // (Gan & Dai's residuals are not least squares: its clasps are judged by the SVD fit's own
    // residuals and outlier flags)
    let (ls_res, ls_outliers) = match method {
        Method::Refined | Method::Svd | Method::Horn => (residuals_m.clone(), outliers.clone()),
        Method::GanDai => {
            let res = residuals_of(&svd(pairs)?);
            let (_, flags) = scale_and_outliers(pairs, &res);
            (res, (0..pairs.len()).filter(|&i| flags[i]).collect())
        }
    };
    plausible(
        method,
        pairs.iter().map(|p| (p.id.as_str(), p.weight)),
        &ls_res,
        &ls_outliers,
        options.max_rms_residual_m,
    )?;
    let (sigma_point_m, sigma_estimated) = match options.sigma_point_m {
        Some(s) => (s, false),
        None => {
            let mut kept: Vec<usize> =
                (0..pairs.len()).filter(|i| pairs[*i].weight > 0.0 && !ls_outliers.contains(i)).collect();
            if kept.is_empty() {
                // every clasp flagged (residuals of rounding only, on exact data): judge the
                // noise by all of them rather than by none
                kept = (0..pairs.len()).filter(|i| pairs[*i].weight > 0.0).collect();
            }
            let dof = 3 * kept.len() as i64 - 6;
            if dof <= 0 {
                warnings.push(Warning::NoRedundancy);
            }
            let ss: f64 = kept.iter().map(|&i| pairs[i].weight * ls_res[i].norm_squared()).sum();
            ((ss / dof.max(1) as f64).sqrt() / std::f64::consts::SQRT_2, true)
        }
    };
    // A direction spread by not clearly more than the noise is not determined, whatever the
    // algebra returns: refuse it rather than report a rotation (and an uncertainty) it cannot have.
    spread_above_noise(method, (&conditioning, &conditioning_b), sigma_point_m)?;
    let sigma_r = sigma_point_m * std::f64::consts::SQRT_2;
    let covariance = match method {
        Method::GanDai => gan_dai_covariance(pairs, &x, sigma_r),
        _ => m_estimator_covariance(pairs, &x, &hessians, &robust, sigma_r),
    };
    let crb = cramer_rao(pairs, &x, sigma_r);
    let weights = pairs.iter().zip(&robust).map(|(p, r)| p.weight * r).collect();
    Ok(Calibration {
        method,
        base_a_from_base_b: x,
        clasp_ids: pairs.iter().map(|p| p.id.clone()).collect(),
        residuals_m,
        normalized_residuals,
        outliers,
        weights,
        conditioning,
        uncertainty: Uncertainty { sigma_point_m, sigma_estimated, covariance, crb, model_error: None },
        warnings,
        iterations,
    })
}
