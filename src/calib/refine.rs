//! Robust nonlinear least squares on SE(3), started from a closed form.
//!
//! Parameterisation (minimal, 6 values): a left rotation increment `omega` (rad, about the
//! axes of base A) and a translation increment `dt` (m, in base A):
//! `R <- Exp(omega) R`, `t <- t + dt`. The residual of clasp i is
//! `r_i = p_i^A - (R p_i^B + t)`, with Jacobian `[ [R p_i^B]_x , -I ]`.
//!
//! Cost: `sum_i u_i s^2 rho(|r_i| / s)`, with `u_i` the user's weight, `s` the robust scale and
//! `rho` the loss ([`Loss`]). Each Levenberg–Marquardt step solves the iteratively
//! re-weighted normal equations (weights `u_i rho'(e)/e`); a step is kept only if it lowers
//! the cost. The scale and the outlier flags come from [`scale_and_outliers`] (MAD first,
//! then the RMS of the clasps it does not suspect) and are re-estimated after each
//! converged solve; flagged clasps are left out of the next solve, until both settle.

use nalgebra::{Isometry3, Matrix3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};

use super::{CalibError, ClaspPair};

/// `sqrt(chi^2_3(0.999))`: a clean residual norm exceeds this many scales one time in a thousand.
pub const OUTLIER_THRESHOLD: f64 = 4.0331;
/// Huber's default threshold, `sqrt(chi^2_3(0.95))`: 5% of clean clasps are down-weighted, mildly.
pub const HUBER_DEFAULT: f64 = 2.7955;
/// Cauchy's default scale: weight 1/2 at the outlier threshold.
pub const CAUCHY_DEFAULT: f64 = OUTLIER_THRESHOLD;

/// The loss applied to each clasp's normalised residual norm `e = |r| / s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Loss {
    /// Plain least squares, `e^2 / 2`.
    Squared,
    /// Huber: quadratic up to `c`, linear beyond.
    Huber(f64),
    /// Cauchy (Lorentzian): `c^2/2 ln(1 + (e/c)^2)`; redescending, so gross outliers lose nearly all weight.
    Cauchy(f64),
}

impl Loss {
    pub(crate) fn rho(&self, e: f64) -> f64 {
        match *self {
            Loss::Squared => 0.5 * e * e,
            Loss::Huber(c) => {
                if e <= c {
                    0.5 * e * e
                } else {
                    c * (e - 0.5 * c)
                }
            }
            Loss::Cauchy(c) => 0.5 * c * c * (1.0 + (e / c).powi(2)).ln(),
        }
    }

    /// IRLS weight `rho'(e) / e`.
    pub fn weight(&self, e: f64) -> f64 {
        match *self {
            Loss::Squared => 1.0,
            Loss::Huber(c) => {
                if e <= c {
                    1.0
                } else {
                    c / e
                }
            }
            Loss::Cauchy(c) => 1.0 / (1.0 + (e / c).powi(2)),
        }
    }

    /// `rho''(e)`, clamped at 0 (Cauchy's is negative past `c`: no stiffness, not negative stiffness).
    pub fn curvature(&self, e: f64) -> f64 {
        match *self {
            Loss::Squared => 1.0,
            Loss::Huber(c) => {
                if e <= c {
                    1.0
                } else {
                    0.0
                }
            }
            Loss::Cauchy(c) => {
                let u = (e / c).powi(2);
                ((1.0 - u) / (1.0 + u).powi(2)).max(0.0)
            }
        }
    }

    /// The 3x3 Hessian of the clasp cost `s^2 rho(|r| / s)` with respect to `r`: `rho''` along
    /// the residual, `rho'(e)/e` across it.
    pub fn residual_hessian(&self, r: &Vector3<f64>, scale: f64) -> Matrix3<f64> {
        let n = r.norm();
        if n == 0.0 {
            return Matrix3::identity() * self.curvature(0.0);
        }
        let e = n / scale;
        let u = r / n;
        let radial = u * u.transpose();
        radial * self.curvature(e) + (Matrix3::identity() - radial) * self.weight(e)
    }

    /// Whether the loss is robust (needs a scale).
    pub fn is_robust(&self) -> bool {
        !matches!(self, Loss::Squared)
    }
}

/// What the refinement found.
#[derive(Debug, Clone)]
pub struct Refined {
    /// The estimate of `base_a_from_base_b`.
    pub base_a_from_base_b: Isometry3<f64>,
    /// Final robust weight of each clasp (1 for the squared loss, 0 for an excluded
    /// outlier), not including the user weight.
    pub robust_weights: Vec<f64>,
    /// Robust per-axis scale of the residuals at the end (m).
    pub scale_m: f64,
    /// Clasps whose normalised residual exceeds [`OUTLIER_THRESHOLD`].
    pub outliers: Vec<usize>,
    /// Hessian of each clasp's cost with respect to its residual (zero for an excluded outlier):
    /// the M-estimator's sensitivity, used by its covariance.
    pub residual_hessians: Vec<Matrix3<f64>>,
    /// Levenberg–Marquardt iterations in all.
    pub iterations: usize,
}

/// Iteration limits and tolerances.
#[derive(Debug, Clone, Copy)]
pub struct RefineOptions {
    /// The loss.
    pub loss: Loss,
    /// Levenberg–Marquardt iterations per scale estimate.
    pub max_iterations: usize,
    /// Stop when the step norm (rad and m) falls below this.
    pub step_tolerance: f64,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions { loss: Loss::Huber(HUBER_DEFAULT), max_iterations: 100, step_tolerance: 1e-13 }
    }
}

fn residuals(pairs: &[ClaspPair], x: &Isometry3<f64>) -> Vec<Vector3<f64>> {
    pairs.iter().map(|p| p.p_in_a.coords - x.transform_point(&p.p_in_b).coords).collect()
}

/// `1.4826 MAD` of the residual components of the clasps with positive weight,
/// scaled by `sqrt(3n / (3n - 6))` for the six fitted parameters.
pub fn robust_scale(pairs: &[ClaspPair], res: &[Vector3<f64>]) -> f64 {
    let weights: Vec<f64> = pairs.iter().map(|p| p.weight).collect();
    mad_scale(&weights, res, 6)
}

/// `1.4826 MAD` of the residual components of the clasps with positive weight, scaled by
/// `sqrt(m / (m - n_params))` for `m` components and `n_params` fitted parameters.
fn mad_scale(weights: &[f64], res: &[Vector3<f64>], n_params: usize) -> f64 {
    let mut comps: Vec<f64> =
        weights.iter().zip(res).filter(|(w, _)| **w > 0.0).flat_map(|(_, r)| [r.x, r.y, r.z]).collect();
    let m = comps.len();
    if m == 0 {
        return f64::MIN_POSITIVE;
    }
    let med = median(&mut comps);
    let mut dev: Vec<f64> = comps.iter().map(|c| (c - med).abs()).collect();
    let mad = median(&mut dev);
    let dof = if m > n_params { (m as f64 / (m - n_params) as f64).sqrt() } else { 1.0 };
    // Noise-free data gives a zero MAD: keep the scale positive so normalised residuals stay finite.
    (1.4826 * mad * dof).max(1e-15)
}

/// The residual scale and outlier flags, in two stages: `1.4826 MAD` (which outliers cannot
/// move) picks the candidate outliers; the scale is then re-estimated efficiently as the
/// RMS residual of the other clasps (user-weighted, `3n - 6` degrees of freedom), and a
/// clasp is flagged when its residual norm exceeds [`OUTLIER_THRESHOLD`] such scales.
/// The MAD alone, from a dozen clasps, varies by about 20% and would flag clean clasps
/// several times too often.
pub fn scale_and_outliers(pairs: &[ClaspPair], res: &[Vector3<f64>]) -> (f64, Vec<bool>) {
    let weights: Vec<f64> = pairs.iter().map(|p| p.weight).collect();
    weighted_scale_and_outliers(&weights, res, 6)
}

/// [`scale_and_outliers`] for clasps of weights `weights` (0: left out) and `n_params` fitted
/// parameters.
pub(crate) fn weighted_scale_and_outliers(weights: &[f64], res: &[Vector3<f64>], n_params: usize) -> (f64, Vec<bool>) {
    let mad = mad_scale(weights, res, n_params);
    let candidate: Vec<bool> =
        weights.iter().zip(res).map(|(w, r)| *w > 0.0 && r.norm() / mad > OUTLIER_THRESHOLD).collect();
    let (mut ss, mut n) = (0.0, 0usize);
    for ((w, r), c) in weights.iter().zip(res).zip(&candidate) {
        if *w > 0.0 && !c {
            ss += w * r.norm_squared();
            n += 1;
        }
    }
    let dof = 3 * n as i64 - n_params as i64;
    // ss / dof estimates the variance of one residual component (per-axis scale).
    let scale = if dof > 0 { (ss / dof as f64).sqrt().max(1e-15) } else { mad };
    let flags = weights.iter().zip(res).map(|(w, r)| *w > 0.0 && r.norm() / scale > OUTLIER_THRESHOLD).collect();
    (scale, flags)
}

/// The median of a slice (reorders it).
pub(crate) fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) }
}

/// Refines `start` by robust Levenberg–Marquardt.
///
/// With a robust loss, rounds alternate a converged solve, a new scale, and new outlier
/// flags; flagged clasps get weight 0 in the next round, so a gross error keeps no
/// influence at all (Huber alone would leave it a bounded one). Rounds stop when the
/// flags and the scale settle. With the squared loss there is one plain least-squares solve.
pub fn refine(pairs: &[ClaspPair], start: Isometry3<f64>, options: &RefineOptions) -> Result<Refined, CalibError> {
    if pairs.len() < 3 {
        return Err(CalibError::TooFewClasps { method: "refined", needed: 3, got: pairs.len() });
    }
    let loss = options.loss;
    let mut x = start;
    let mut total_iterations = 0;
    let mut excluded = vec![false; pairs.len()];
    let mut work = pairs.to_vec();
    let (mut scale, _) = scale_and_outliers(&work, &residuals(&work, &x));
    let mut flags = vec![false; pairs.len()];
    for _round in 0..20 {
        let (next, iterations, step) = levenberg_marquardt(&work, x, loss, scale, options);
        total_iterations += iterations;
        if iterations >= options.max_iterations && step > options.step_tolerance {
            return Err(CalibError::NotConverged {
                iterations: total_iterations,
                last_step: step,
                last: Box::new(next),
            });
        }
        x = next;
        let res = residuals(pairs, &x);
        let (new_scale, new_flags) = scale_and_outliers(pairs, &res);
        let settled = new_flags == flags && (new_scale - scale).abs() <= 1e-6 * scale;
        scale = new_scale;
        flags = new_flags;
        if !loss.is_robust() || settled {
            break;
        }
        let kept = pairs.iter().zip(&flags).filter(|(p, f)| p.weight > 0.0 && !**f).count();
        if kept < 3 {
            break;
        }
        excluded.clone_from(&flags);
        for ((w, p), &e) in work.iter_mut().zip(pairs).zip(&excluded) {
            w.weight = if e { 0.0 } else { p.weight };
        }
    }
    let res = residuals(pairs, &x);
    let outliers: Vec<usize> = (0..pairs.len()).filter(|&i| flags[i]).collect();
    let robust_weights = res
        .iter()
        .zip(&work)
        .map(|(r, w)| {
            if w.weight == 0.0 {
                0.0
            } else if loss.is_robust() {
                loss.weight(r.norm() / scale)
            } else {
                1.0
            }
        })
        .collect();
    let residual_hessians = res
        .iter()
        .zip(&work)
        .map(|(r, w)| if w.weight == 0.0 { Matrix3::zeros() } else { loss.residual_hessian(r, scale) })
        .collect();
    Ok(Refined {
        base_a_from_base_b: x,
        robust_weights,
        scale_m: scale,
        outliers,
        residual_hessians,
        iterations: total_iterations,
    })
}

fn cost(pairs: &[ClaspPair], x: &Isometry3<f64>, loss: Loss, scale: f64) -> f64 {
    residuals(pairs, x).iter().zip(pairs).map(|(r, p)| p.weight * scale * scale * loss.rho(r.norm() / scale)).sum()
}

/// Returns the estimate, the iterations used and the last step norm.
fn levenberg_marquardt(
    pairs: &[ClaspPair],
    mut x: Isometry3<f64>,
    loss: Loss,
    scale: f64,
    options: &RefineOptions,
) -> (Isometry3<f64>, usize, f64) {
    let mut lambda = 1e-6;
    let mut f = cost(pairs, &x, loss, scale);
    let mut last_step = f64::INFINITY;
    for it in 1..=options.max_iterations {
        let mut h = Matrix6::zeros();
        let mut g = Vector6::zeros();
        for p in pairs {
            if p.weight == 0.0 {
                continue;
            }
            let rb = x.rotation * p.p_in_b.coords;
            let r = p.p_in_a.coords - rb - x.translation.vector;
            let w = p.weight * loss.weight(r.norm() / scale);
            let mut j = nalgebra::Matrix3x6::zeros();
            j.fixed_view_mut::<3, 3>(0, 0).copy_from(&rb.cross_matrix());
            j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-Matrix3::identity()));
            h += w * j.transpose() * j;
            g += w * j.transpose() * r;
        }
        loop {
            let mut damped = h;
            for k in 0..6 {
                damped[(k, k)] += lambda * h[(k, k)].max(1e-12);
            }
            let Some(chol) = damped.cholesky() else {
                lambda *= 10.0;
                if lambda > 1e12 {
                    return (x, it, last_step);
                }
                continue;
            };
            let delta = -chol.solve(&g);
            let omega = Vector3::new(delta[0], delta[1], delta[2]);
            let dt = Vector3::new(delta[3], delta[4], delta[5]);
            let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::new(omega)) * x.rotation;
            let cand = Isometry3::from_parts(Translation3::from(x.translation.vector + dt), rot);
            let fc = cost(pairs, &cand, loss, scale);
            last_step = delta.norm();
            if fc <= f {
                x = cand;
                f = fc;
                lambda = (lambda * 0.1).max(1e-12);
                break;
            }
            lambda *= 10.0;
            if lambda > 1e12 {
                // No descent at any damping: we sit at the minimum to rounding.
                return (x, it, 0.0);
            }
        }
        if last_step < options.step_tolerance {
            return (x, it, last_step);
        }
    }
    (x, options.max_iterations, last_step)
}
