//! The loop and edge checks.

use nalgebra::{Isometry3, Matrix6, Vector6};

use super::graph::step;
use super::joint::Joint;
use super::se3::{log6, perturbed};
use super::{CellEdge, CellProblem, EDGE_SCALE_RATIO, EdgeCheck, LoopCheck};
use crate::calib::{chi_square_tail, f_distribution_tail};

/// The loop's misclosure from the estimates of its edges.
pub(super) fn misclosure(
    edges: &[CellEdge],
    robots: &[usize],
    loop_edges: &[usize],
    estimates: &[Isometry3<f64>],
) -> Isometry3<f64> {
    let mut x = Isometry3::identity();
    for (k, &e) in loop_edges.iter().enumerate() {
        x *= step(&edges[e], &estimates[e], robots[k]);
    }
    x
}

/// The pairwise estimates with one kinematic parameter moved by +1 and -1 sigma.
pub(super) type Swing = (Vec<Isometry3<f64>>, Vec<Isometry3<f64>>);

pub(super) fn check_loop(
    edges: &[CellEdge],
    robots: Vec<usize>,
    loop_edges: Vec<usize>,
    estimates: &[Isometry3<f64>],
    covariances: &[Matrix6<f64>],
    swings: &[Swing],
    alpha: f64,
) -> LoopCheck {
    let m = misclosure(edges, &robots, &loop_edges, estimates);
    let m0 = log6(&m);
    let mut c = Matrix6::zeros();
    // The kinematic prior's share: each parameter's 1-sigma swing of the misclosure.
    for (plus, minus) in swings {
        let d = (log6(&misclosure(edges, &robots, &loop_edges, plus))
            - log6(&misclosure(edges, &robots, &loop_edges, minus)))
            / 2.0;
        c += d * d.transpose();
    }
    const H: f64 = 1e-6;
    for &e in &loop_edges {
        let mut j = Matrix6::zeros();
        for k in 0..6 {
            let mut d = Vector6::zeros();
            d[k] = H;
            let mut plus = estimates.to_vec();
            plus[e] = perturbed(&estimates[e], &d);
            let mut minus = estimates.to_vec();
            minus[e] = perturbed(&estimates[e], &(-d));
            let col = (log6(&misclosure(edges, &robots, &loop_edges, &plus))
                - log6(&misclosure(edges, &robots, &loop_edges, &minus)))
                / (2.0 * H);
            j.set_column(k, &col);
        }
        c += j * covariances[e] * j.transpose();
    }
    let chi2 = c.cholesky().map(|ch| m0.dot(&ch.solve(&m0))).unwrap_or(f64::INFINITY);
    let p = chi_square_tail(chi2, 6.0);
    LoopCheck {
        robots,
        edges: loop_edges,
        misclosure: m,
        misclosure_mm: m.translation.vector.norm() * 1e3,
        misclosure_deg: m.rotation.angle().to_degrees(),
        covariance: c,
        chi2,
        p,
        consistent: p >= alpha,
    }
}

/// Each usable edge's weighted residual sum `sum_c u_c |r_c|^2` (m^2) and redundancy share.
pub(super) fn edge_sums(
    problem: &CellProblem,
    joint: &Joint,
    usable: &dyn Fn(usize) -> bool,
) -> Vec<Option<(f64, f64)>> {
    (0..problem.edges.len())
        .map(|e| {
            usable(e).then(|| {
                let pairs = &problem.edges[e].pairs;
                let ss: f64 = pairs.iter().zip(&joint.residuals[e]).map(|(c, r)| c.weight * r.norm_squared()).sum();
                let kept = pairs.iter().filter(|c| c.weight > 0.0).count();
                (ss, (3 * kept) as f64 - joint.leverage[e].iter().sum::<f64>())
            })
        })
        .collect()
}

/// The residual scale (per axis, m) over every usable edge: `sqrt(sum ss / sum dof)`.
pub(super) fn overall_scale(sums: &[Option<(f64, f64)>]) -> f64 {
    let (ss, dof) = sums.iter().flatten().fold((0.0, 0.0), |(a, b), (s, d)| (a + s, b + d));
    if dof > 0.0 { (ss / dof).sqrt() } else { 0.0 }
}

/// Each edge against the rest: with a stated residual sigma, `chi2 = ss / sigma^2` on its
/// `dof`; without, its scale against the other edges' pooled scale, `F = (ss_e / dof_e) /
/// (ss_rest / dof_rest)` on `(dof_e, dof_rest)`, so that one bad edge cannot hide in the
/// scale it is judged by (a single edge has nothing to be judged against: p = 1).
pub(super) fn edge_checks(
    problem: &CellProblem,
    joint: &Joint,
    usable: &dyn Fn(usize) -> bool,
    stated: Option<f64>,
    alpha: f64,
) -> Vec<EdgeCheck> {
    let sums = edge_sums(problem, joint, usable);
    (0..problem.edges.len())
        .filter_map(|e| {
            let (ss, dof) = sums[e]?;
            let (rest_ss, rest_dof) = sums
                .iter()
                .enumerate()
                .filter(|(f, _)| *f != e)
                .filter_map(|(_, s)| *s)
                .fold((0.0, 0.0), |(a, b), (s, d)| (a + s, b + d));
            let (chi2, p) = match stated {
                Some(sigma) => (ss / (sigma * sigma), chi_square_tail(ss / (sigma * sigma), dof.max(1e-9))),
                None if rest_dof > 0.0 && rest_ss > 0.0 => {
                    let s2 = rest_ss / rest_dof;
                    (ss / s2, f_distribution_tail((ss / dof.max(1e-9)) / s2, dof.max(1e-9), rest_dof))
                }
                None => (dof, 1.0),
            };
            let pairs = &problem.edges[e].pairs;
            let rms =
                (joint.residuals[e].iter().map(|r| r.norm_squared()).sum::<f64>() / pairs.len().max(1) as f64).sqrt();
            // judged against the other edges, an edge is flagged only when its residual scale is
            // also EDGE_SCALE_RATIO times theirs: pairs of robots with kinematic errors differ
            // by less, a wrong TCP leaves far more (see the constant)
            let ratio = if stated.is_none() && dof > 0.0 { (chi2 / dof).max(0.0).sqrt() } else { f64::INFINITY };
            let flagged = p < alpha && ratio >= EDGE_SCALE_RATIO;
            Some(EdgeCheck { edge: e, clasps: pairs.len(), chi2, dof, p, flagged, rms_residual_m: rms })
        })
        .collect()
}
