//! Inverse kinematics by damped least squares (Levenberg–Marquardt on the joint vector),
//! within joint limits.
//!
//! Error of a pose: position `p_target - p` (m) and orientation `log(R_target R^T)` (rad,
//! in the base frame) weighted by `orientation_weight` (m per rad; 0 for position only).
//! Each step solves `(J^T J + lambda^2 I) dq = J^T e`, is clipped to `max_step` and to the
//! joint limits, and is kept only if it lowers the error; `lambda` adapts.
//!
//! A redundant arm (7 joints for a 6-dof pose) has a null space; no secondary objective is
//! added. Its preference is the damped least-squares step's own: of the joint changes that
//! lower the error equally, the smallest, so a solution stays near its seed (the home pose
//! for a clasp's first solve, the previous waypoint along a path) and no null-space motion
//! is made that the task does not need.

use nalgebra::{DMatrix, DVector, Isometry3, Vector3};

use super::Chain;

/// IK settings.
#[derive(Debug, Clone, Copy)]
pub struct IkOptions {
    /// Initial damping `lambda` of the damped least-squares steps (0.05 by default); it adapts
    /// from there as steps succeed or fail.
    pub damping: f64,
    /// Iteration limit.
    pub max_iterations: usize,
    /// Position tolerance (m).
    pub tolerance_m: f64,
    /// Orientation tolerance (rad).
    pub tolerance_rad: f64,
    /// Weight of orientation error (m per rad); 0 solves for position only.
    pub orientation_weight: f64,
    /// Largest change of one joint per iteration (rad or m).
    pub max_step: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            damping: 0.05,
            max_iterations: 300,
            tolerance_m: 1e-10,
            tolerance_rad: 1e-10,
            orientation_weight: 0.5,
            max_step: 0.3,
        }
    }
}

/// A solution, or the best configuration reached.
#[derive(Debug, Clone, PartialEq)]
pub struct IkResult {
    /// Joint values.
    pub q: Vec<f64>,
    /// Remaining position error (m).
    pub position_error_m: f64,
    /// Remaining orientation error (rad); 0 if orientation was not asked for.
    pub orientation_error_rad: f64,
    /// Iterations used.
    pub iterations: usize,
    /// Whether both tolerances were met.
    pub converged: bool,
}

/// The weighted pose error at `q`, its position and orientation norms, and the tip's pose
/// there (for the Jacobian at the same `q`).
fn pose_error(chain: &Chain, q: &[f64], target: &Isometry3<f64>, w: f64) -> (DVector<f64>, f64, f64, Isometry3<f64>) {
    let x = chain.base_from_tip(q);
    let ep: Vector3<f64> = target.translation.vector - x.translation.vector;
    let er: Vector3<f64> = (target.rotation * x.rotation.inverse()).scaled_axis();
    let rows = if w > 0.0 { 6 } else { 3 };
    let mut e = DVector::zeros(rows);
    e.fixed_rows_mut::<3>(0).copy_from(&ep);
    if w > 0.0 {
        e.fixed_rows_mut::<3>(3).copy_from(&(er * w));
    }
    (e, ep.norm(), if w > 0.0 { er.norm() } else { 0.0 }, x)
}

/// Solves for `base_from_tip(q) = target` from `q0`. Never fails: check `converged`.
pub fn solve_ik(chain: &Chain, target: &Isometry3<f64>, q0: &[f64], opt: &IkOptions) -> IkResult {
    let n = chain.dof();
    let w = opt.orientation_weight;
    let clamp = |q: &mut [f64]| {
        for (v, j) in q.iter_mut().zip(chain.joints()) {
            *v = v.clamp(j.lower, j.upper);
        }
    };
    let mut q = q0.to_vec();
    clamp(&mut q);
    let (mut e, mut ep, mut er, mut tip) = pose_error(chain, &q, target, w);
    let mut lambda = opt.damping;
    let done = |ep: f64, er: f64| ep <= opt.tolerance_m && (w == 0.0 || er <= opt.tolerance_rad);
    let mut it = 0;
    while it < opt.max_iterations && !done(ep, er) {
        it += 1;
        let jac = chain.jacobian_with_tip(&q, &tip);
        let rows = e.len();
        let mut j = DMatrix::zeros(rows, n);
        j.view_mut((0, 0), (3, n)).copy_from(&jac.rows(0, 3));
        if w > 0.0 {
            j.view_mut((3, 0), (3, n)).copy_from(&(jac.rows(3, 3) * w));
        }
        let jt = j.transpose();
        let jtj = &jt * &j;
        let g = &jt * &e;
        let f0 = e.norm_squared();
        let mut accepted = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * lambda;
            }
            let Some(dq) = a.cholesky().map(|c| c.solve(&g)) else {
                lambda *= 4.0;
                continue;
            };
            let scale = (opt.max_step / dq.amax().max(1e-300)).min(1.0);
            let mut cand: Vec<f64> = q.iter().zip(dq.iter()).map(|(v, d)| v + scale * d).collect();
            clamp(&mut cand);
            let (ce, cp, cr, ct) = pose_error(chain, &cand, target, w);
            if ce.norm_squared() < f0 {
                q = cand;
                (e, ep, er, tip) = (ce, cp, cr, ct);
                lambda = (lambda * 0.3).max(1e-7);
                accepted = true;
                break;
            }
            lambda *= 4.0;
        }
        if !accepted {
            break;
        }
    }
    IkResult { q, position_error_m: ep, orientation_error_rad: er, iterations: it, converged: done(ep, er) }
}
