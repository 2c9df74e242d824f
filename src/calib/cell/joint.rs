//! The joint fit over all bases.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Point3, Vector3, Vector6};

use super::graph::slot;
use super::se3::perturbed;
use super::{CellEdge, CellError, CellOptions, CellProblem};
use crate::calib::ClaspPair;

pub(super) fn spd_inverse(a: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    a.clone().cholesky().map(|c| c.inverse())
}

/// The joint fit over the edges `usable` from the start `x0` (per robot).
pub(super) struct Joint {
    pub(super) x: Vec<Isometry3<f64>>,
    pub(super) covariance: DMatrix<f64>,
    pub(super) residuals: Vec<Vec<Vector3<f64>>>,
    /// `tr H_cc` per clasp.
    pub(super) leverage: Vec<Vec<f64>>,
    pub(super) iterations: usize,
}

pub(super) fn joint_fit(
    problem: &CellProblem,
    usable: &dyn Fn(usize) -> bool,
    scales: &[f64],
    x0: Vec<Isometry3<f64>>,
    options: &CellOptions,
) -> Result<Joint, CellError> {
    let n = problem.robots.len();
    let reference = problem.reference;
    let np = 6 * (n - 1);
    let edges = &problem.edges;
    let residual = |x: &[Isometry3<f64>], e: &CellEdge, c: &ClaspPair| -> Vector3<f64> {
        x[e.probe].transform_point(&c.p_in_a).coords - x[e.gripper].transform_point(&c.p_in_b).coords
    };
    // d r / d (omega, dt) of robot k, whose point in its base is `p`, sign +1 for the probe side.
    let block = |x: &[Isometry3<f64>], k: usize, p: &Point3<f64>, sign: f64| -> nalgebra::Matrix3x6<f64> {
        let q = x[k].rotation * p.coords;
        let mut j = nalgebra::Matrix3x6::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-q.cross_matrix() * sign));
        j.fixed_view_mut::<3, 3>(0, 3).copy_from(&(Matrix3::identity() * sign));
        j
    };
    let cost = |x: &[Isometry3<f64>]| -> f64 {
        let mut s = 0.0;
        for (ei, e) in edges.iter().enumerate().filter(|(i, _)| usable(*i)) {
            for c in &e.pairs {
                s += c.weight * options.loss.rho(residual(x, e, c).norm() / scales[ei]);
            }
        }
        s
    };
    // Normal equations: `hessian_of(r, sigma)` is the clasp's 3x3 weight.
    let normal = |x: &[Isometry3<f64>], irls: bool| -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>) {
        let mut a = DMatrix::zeros(np, np);
        let mut b = DMatrix::zeros(np, np);
        let mut g = DVector::zeros(np);
        for (ei, e) in edges.iter().enumerate().filter(|(i, _)| usable(*i)) {
            let s2 = scales[ei] * scales[ei];
            for c in &e.pairs {
                if c.weight == 0.0 {
                    continue;
                }
                let r = residual(x, e, c);
                let en = r.norm() / scales[ei];
                let (w, h) = if irls {
                    let w = options.loss.weight(en);
                    (w, Matrix3::identity() * w)
                } else {
                    (options.loss.weight(en), options.loss.residual_hessian(&r, scales[ei]))
                };
                let parts = [(e.probe, &c.p_in_a, 1.0), (e.gripper, &c.p_in_b, -1.0)];
                for &(ka, pa, sa) in &parts {
                    let Some(ia) = slot(reference, ka) else { continue };
                    let ja = block(x, ka, pa, sa);
                    let gi = ja.transpose() * (r * (c.weight * w / s2));
                    for k in 0..6 {
                        g[6 * ia + k] += gi[k];
                    }
                    for &(kb, pb, sb) in &parts {
                        let Some(ib) = slot(reference, kb) else { continue };
                        let jb = block(x, kb, pb, sb);
                        let ab = ja.transpose() * h * jb * (c.weight / s2);
                        let mut va = a.view_mut((6 * ia, 6 * ib), (6, 6));
                        va += ab;
                        // the sandwich's middle, for the covariance only (not the IRLS steps)
                        if !irls {
                            let bb = ja.transpose() * jb * (c.weight * c.weight * w * w / s2);
                            let mut vb = b.view_mut((6 * ia, 6 * ib), (6, 6));
                            vb += bb;
                        }
                    }
                }
            }
        }
        (a, g, b)
    };
    let mut x = x0;
    let mut lambda = 1e-9;
    let mut current = cost(&x);
    let mut iterations = 0;
    for _ in 0..options.max_iterations {
        iterations += 1;
        let (a, g, _) = normal(&x, true);
        let mut accepted = false;
        let mut step_norm = 0.0;
        for _ in 0..30 {
            let mut damped = a.clone();
            for k in 0..np {
                damped[(k, k)] += lambda * a[(k, k)].max(1e-12);
            }
            let Some(ch) = damped.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            // r = X_p p - X_g p; the step d solves A d = -g with J the derivative of r.
            let d = ch.solve(&(-&g));
            let mut trial = x.clone();
            for k in 0..n {
                if let Some(i) = slot(reference, k) {
                    let dk = Vector6::from_iterator(d.rows(6 * i, 6).iter().copied());
                    trial[k] = perturbed(&x[k], &dk);
                }
            }
            let c = cost(&trial);
            if c <= current {
                x = trial;
                current = c;
                lambda = (lambda / 10.0).max(1e-15);
                accepted = true;
                step_norm = d.norm();
                break;
            }
            lambda *= 10.0;
        }
        if !accepted || step_norm < 1e-13 {
            break;
        }
    }
    let (a, _, b) = normal(&x, false);
    let ai = spd_inverse(&a).ok_or_else(|| CellError::Singular(format!("{np} parameters")))?;
    let covariance = &ai * b * &ai;
    // Leverage: tr(W^1/2 J A^-1 J^T W^1/2) per clasp, with the plain weights u / sigma^2.
    let plain = {
        let mut a = DMatrix::zeros(np, np);
        for (ei, e) in edges.iter().enumerate().filter(|(i, _)| usable(*i)) {
            let s2 = scales[ei] * scales[ei];
            for c in e.pairs.iter().filter(|c| c.weight > 0.0) {
                let parts = [(e.probe, &c.p_in_a, 1.0), (e.gripper, &c.p_in_b, -1.0)];
                for &(ka, pa, sa) in &parts {
                    let Some(ia) = slot(reference, ka) else { continue };
                    for &(kb, pb, sb) in &parts {
                        let Some(ib) = slot(reference, kb) else { continue };
                        let ab = block(&x, ka, pa, sa).transpose() * block(&x, kb, pb, sb) * (c.weight / s2);
                        let mut v = a.view_mut((6 * ia, 6 * ib), (6, 6));
                        v += ab;
                    }
                }
            }
        }
        a
    };
    let plain_inv = spd_inverse(&plain).ok_or_else(|| CellError::Singular(format!("{np} parameters")))?;
    let mut residuals = vec![vec![]; edges.len()];
    let mut leverage = vec![vec![]; edges.len()];
    for (ei, e) in edges.iter().enumerate().filter(|(i, _)| usable(*i)) {
        let s2 = scales[ei] * scales[ei];
        for c in &e.pairs {
            residuals[ei].push(residual(&x, e, c));
            let mut j = DMatrix::zeros(3, np);
            for (k, p, s) in [(e.probe, &c.p_in_a, 1.0), (e.gripper, &c.p_in_b, -1.0)] {
                if let Some(i) = slot(reference, k) {
                    j.view_mut((0, 6 * i), (3, 6)).copy_from(&block(&x, k, p, s));
                }
            }
            let h = &j * &plain_inv * j.transpose() * (c.weight / s2);
            leverage[ei].push(h.trace());
        }
    }
    Ok(Joint { x, covariance, residuals, leverage, iterations })
}
