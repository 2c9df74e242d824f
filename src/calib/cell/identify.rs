//! Kinematic identification across a cell's pairs: every base and the chosen kinematic
//! parameters of every robot at once, from all clasps of all pairs. A robot that takes part in
//! two pairs has one set of parameters, seen by both.
//!
//! Model: clasp c of edge (probe p, gripper g) has the residual
//! `r_c = X_p (p_c^p + D_c^p theta) - X_g (p_c^g + D_c^g theta)`, linear in the parameters
//! `theta` (the points' derivatives, [`ClaspDerivatives`], at the chains the points were
//! computed through): one Gauss–Newton problem over `6 (R - 1)` base parameters and `theta`,
//! with Huber's loss on `|r_c| / s` and one residual scale `s` for every pair (the scale the
//! identification is to bring down to the clasps' noise; it is re-estimated from the residuals
//! at each iteration). The caller re-linearises: it recomputes the points and derivatives
//! through the corrected chains and solves again ([`crate::cell::identify_cell`]).
//!
//! Determinability: a point contact sees positions only, and each robot's base absorbs any
//! rigid motion of its points (the first joint's offset and origin length of every robot,
//! the reference's included, for one). The two-robot identification's pivoted Gram–Schmidt
//! on the unit-norm Jacobian, the base columns first, chooses (a parameter is kept while its
//! part independent of those kept exceeds [`crate::calib::INDEPENDENT_MIN`] of its whole
//! effect); the rest are held at zero and listed.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Vector3, Vector6};

use super::graph::slot;
use super::se3::perturbed;
use super::{CellError, CellProblem, ClaspDerivatives};
use crate::calib::identify::select_after;
use crate::calib::refine::Loss;

/// One linearised identification over a cell.
#[derive(Debug, Clone)]
pub struct CellIdentifyStep {
    /// Every robot's `reference_from_base`.
    pub bases: Vec<Isometry3<f64>>,
    /// The estimated parameters (global indices, the problem's derivatives') and their values.
    pub estimated: Vec<(usize, f64)>,
    /// The candidates held at zero: the clasps do not determine them beside the bases and the
    /// parameters kept.
    pub held: Vec<usize>,
    /// Covariance of the estimated parameters, in `estimated`'s order.
    pub covariance: DMatrix<f64>,
    /// Covariance of the bases (6 per robot but the reference, robot order).
    pub base_covariance: DMatrix<f64>,
    /// The residual scale after the fit (m, per axis).
    pub scale_m: f64,
    /// RMS residual norm per edge after the fit (m).
    pub edge_rms_m: Vec<f64>,
    /// Per edge, the check of its residuals against the other edges' after the fit.
    pub edges: Vec<IdentifiedEdge>,
    /// Gauss–Newton iterations.
    pub iterations: usize,
}

/// One edge's residuals after the identification, against the other edges'.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifiedEdge {
    /// Clasps of the edge.
    pub clasps: usize,
    /// Its residual sum of squares over its share of the redundancy, over the others' (the F
    /// statistic: one scale for every edge is the hypothesis).
    pub f: f64,
    /// Its share of the redundancy (`3 N_e` of `3 N - parameters`, in proportion).
    pub dof: f64,
    /// The others' share.
    pub dof_others: f64,
    /// The F test's p-value.
    pub p: f64,
    /// `p < alpha` and its residual scale more than [`super::EDGE_SCALE_RATIO`] times the others'.
    pub flagged: bool,
}

/// The residual scale per axis from residual norms: the median norm of an isotropic 3D
/// Gaussian is 1.5382 sigma.
fn robust_scale(norms: &[f64]) -> f64 {
    let mut v = norms.to_vec();
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return 0.0;
    }
    let m = v.len() / 2;
    let median = if v.len() % 2 == 1 { v[m] } else { 0.5 * (v[m - 1] + v[m]) };
    median / 1.538_2
}

/// One identification step from the bases `x0`, with the candidate parameters `candidates`
/// (global indices into the derivatives) and the clasps' derivatives per edge and clasp; an
/// edge is flagged at the F test's p below `alpha`.
pub fn identify_step(
    problem: &CellProblem,
    derivatives: &[Vec<ClaspDerivatives>],
    candidates: &[usize],
    x0: &[Isometry3<f64>],
    loss: Loss,
    max_iterations: usize,
    alpha: f64,
) -> Result<CellIdentifyStep, CellError> {
    let n = problem.robots.len();
    let reference = problem.reference;
    let nb = 6 * (n - 1);
    let edges = &problem.edges;
    let col_of: std::collections::HashMap<usize, usize> = candidates.iter().enumerate().map(|(i, &j)| (j, i)).collect();
    // the clasp's rows: residual and Jacobian over [bases, candidates]
    let rows =
        |x: &[Isometry3<f64>], theta: &DVector<f64>, cols: &std::collections::HashMap<usize, usize>, np: usize| {
            let mut out: Vec<(usize, f64, Vector3<f64>, DMatrix<f64>)> = vec![];
            for (ei, e) in edges.iter().enumerate() {
                for (c, d) in e.pairs.iter().zip(&derivatives[ei]) {
                    let mut pa = c.p_in_a.coords;
                    let mut pb = c.p_in_b.coords;
                    for (k, v) in &d.probe {
                        if let Some(&i) = cols.get(k) {
                            pa += v * theta[i];
                        }
                    }
                    for (k, v) in &d.gripper {
                        if let Some(&i) = cols.get(k) {
                            pb += v * theta[i];
                        }
                    }
                    let (xp, xg) = (&x[e.probe], &x[e.gripper]);
                    let r = (xp.rotation * pa + xp.translation.vector) - (xg.rotation * pb + xg.translation.vector);
                    let mut j = DMatrix::zeros(3, nb + np);
                    for (k, p, sign) in [(e.probe, pa, 1.0), (e.gripper, pb, -1.0)] {
                        if let Some(s) = slot(reference, k) {
                            let q = x[k].rotation * p;
                            j.view_mut((0, 6 * s), (3, 3)).copy_from(&(-q.cross_matrix() * sign));
                            j.view_mut((0, 6 * s + 3), (3, 3)).copy_from(&(Matrix3::identity() * sign));
                        }
                    }
                    for (k, v) in &d.probe {
                        if let Some(&i) = cols.get(k) {
                            let col = xp.rotation * v;
                            for a in 0..3 {
                                j[(a, nb + i)] += col[a];
                            }
                        }
                    }
                    for (k, v) in &d.gripper {
                        if let Some(&i) = cols.get(k) {
                            let col = -(xg.rotation * v);
                            for a in 0..3 {
                                j[(a, nb + i)] += col[a];
                            }
                        }
                    }
                    out.push((ei, c.weight, r, j));
                }
            }
            out
        };
    // Determinability at the start: base columns, then the candidates, pivoted.
    let all = rows(x0, &DVector::zeros(candidates.len()), &col_of, candidates.len());
    let m = 3 * all.len();
    let mut jac = DMatrix::zeros(m, nb + candidates.len());
    for (i, (_, w, _, j)) in all.iter().enumerate() {
        jac.view_mut((3 * i, 0), (3, nb + candidates.len())).copy_from(&(j * w.sqrt()));
    }
    // candidate i is column nb + i
    let (mut kept, held) = select_after(&jac, nb, &(nb..nb + candidates.len()).collect::<Vec<_>>());
    kept.sort_unstable();
    let held: Vec<usize> = held.iter().map(|&k| candidates[k - nb]).collect();
    let estimated_params: Vec<usize> = kept.iter().map(|&k| candidates[k - nb]).collect();
    let cols: std::collections::HashMap<usize, usize> =
        estimated_params.iter().enumerate().map(|(i, &j)| (j, i)).collect();
    let np = estimated_params.len();
    let dim = nb + np;
    let mut x = x0.to_vec();
    let mut theta = DVector::zeros(np);
    let mut scale = {
        let r = rows(&x, &theta, &cols, np);
        robust_scale(&r.iter().map(|(_, _, r, _)| r.norm()).collect::<Vec<_>>()).max(1e-12)
    };
    let mut iterations = 0;
    let mut a_last = DMatrix::zeros(dim, dim);
    for _ in 0..max_iterations {
        iterations += 1;
        let r = rows(&x, &theta, &cols, np);
        let mut a = DMatrix::zeros(dim, dim);
        let mut g = DVector::zeros(dim);
        for (_, w, res, j) in &r {
            let u = w * loss.weight(res.norm() / scale);
            a += j.transpose() * j * u;
            g += j.transpose() * res * u;
        }
        let Some(ch) = a.clone().cholesky() else {
            return Err(CellError::Singular(format!("{dim} parameters of the identification")));
        };
        let d = ch.solve(&(-&g));
        for (k, xk) in x.iter_mut().enumerate() {
            if let Some(s) = slot(reference, k) {
                let dk = Vector6::from_iterator(d.rows(6 * s, 6).iter().copied());
                *xk = perturbed(xk, &dk);
            }
        }
        for i in 0..np {
            theta[i] += d[nb + i];
        }
        let r = rows(&x, &theta, &cols, np);
        scale = robust_scale(&r.iter().map(|(_, _, r, _)| r.norm()).collect::<Vec<_>>()).max(1e-12);
        a_last = a;
        if d.norm() < 1e-12 {
            break;
        }
    }
    // the covariance: the plain one at the final weights, times the scale squared
    let inv = a_last
        .clone()
        .cholesky()
        .map(|c| c.inverse())
        .ok_or_else(|| CellError::Singular(format!("{dim} parameters of the identification")))?;
    let cov = inv * (scale * scale);
    let r = rows(&x, &theta, &cols, np);
    let mut sums = vec![(0.0, 0usize); edges.len()];
    for (ei, _, res, _) in &r {
        sums[*ei].0 += res.norm_squared();
        sums[*ei].1 += 1;
    }
    let (total_ss, total_n): (f64, usize) = sums.iter().fold((0.0, 0), |a, s| (a.0 + s.0, a.1 + s.1));
    let redundancy = (3 * total_n) as f64 - dim as f64;
    let checks = sums
        .iter()
        .map(|&(ss, k)| {
            let dof = redundancy * (3 * k) as f64 / (3 * total_n).max(1) as f64;
            let dof_others = redundancy - dof;
            let others = total_ss - ss;
            let f = if others > 0.0 && dof > 0.0 && dof_others > 0.0 {
                (ss / dof) / (others / dof_others)
            } else {
                f64::NAN
            };
            let p = if f.is_finite() { crate::calib::f_distribution_tail(f, dof, dof_others) } else { 1.0 };
            let flagged = p < alpha && f.sqrt() > super::EDGE_SCALE_RATIO;
            IdentifiedEdge { clasps: k, f, dof, dof_others, p, flagged }
        })
        .collect();
    Ok(CellIdentifyStep {
        bases: x,
        estimated: estimated_params.iter().enumerate().map(|(i, &j)| (j, theta[i])).collect(),
        held,
        covariance: cov.view((nb, nb), (np, np)).into_owned(),
        base_covariance: cov.view((0, 0), (nb, nb)).into_owned(),
        scale_m: scale,
        edge_rms_m: sums.iter().map(|(s, k)| (s / (*k).max(1) as f64).sqrt()).collect(),
        edges: checks,
        iterations,
    })
}
