//! The clasp model: the estimate's state, the residuals and their Jacobian, and the robust
//! Levenberg–Marquardt on them.

use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use super::super::CalibError;
use super::super::RefineOptions;
use super::super::refine::{Loss, weighted_scale_and_outliers};
use super::params::{JointClasp, Param, ParamKind, Side};
use crate::kinematics::{Chain, JointCorrections};

/// The current estimate: base transform and both robots' corrections.
#[derive(Debug, Clone)]
pub(super) struct State {
    pub(super) x: Isometry3<f64>,
    pub(super) ca: JointCorrections,
    pub(super) cb: JointCorrections,
}

impl State {
    pub(super) fn get(&self, p: &Param) -> f64 {
        let c = if p.side == Side::A { &self.ca } else { &self.cb };
        match p.kind {
            ParamKind::ZeroOffset => c.zero_offsets[p.joint],
            ParamKind::LinkLength => c.link_lengths_m[p.joint],
            ParamKind::Compliance => c.compliance_rad_per_nm[p.joint],
        }
    }
    pub(super) fn add(&mut self, p: &Param, v: f64) {
        let c = if p.side == Side::A { &mut self.ca } else { &mut self.cb };
        match p.kind {
            ParamKind::ZeroOffset => c.zero_offsets[p.joint] += v,
            ParamKind::LinkLength => c.link_lengths_m[p.joint] += v,
            ParamKind::Compliance => c.compliance_rad_per_nm[p.joint] += v,
        }
    }
    /// Applies a step `(omega, dt, d params)`.
    pub(super) fn stepped(&self, delta: &DVector<f64>, params: &[Param]) -> State {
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
pub(super) fn linearise(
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

/// The residual scale and outlier flags of the clasps in `kept`, with `n_params` fitted (as
/// the base-only solver's, [`weighted_scale_and_outliers`]).
pub(super) fn robust_scale(res: &[Vector3<f64>], kept: &[bool], n_params: usize) -> (f64, Vec<bool>) {
    let weights: Vec<f64> = kept.iter().map(|k| if *k { 1.0 } else { 0.0 }).collect();
    weighted_scale_and_outliers(&weights, res, n_params)
}

pub(super) fn cost(res: &[Vector3<f64>], use_: &[bool], loss: Loss, scale: f64) -> f64 {
    res.iter().zip(use_).filter(|(_, u)| **u).map(|(r, _)| scale * scale * loss.rho(r.norm() / scale)).sum()
}

/// The readings and the two nominal chains.
#[derive(Clone, Copy)]
pub(super) struct Problem<'a> {
    pub(super) clasps: &'a [JointClasp],
    pub(super) a: &'a Chain,
    pub(super) b: &'a Chain,
}

/// Robust LM at a fixed scale on the clasps in `use_`: returns the state and the iterations.
pub(super) fn solve_lm(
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
pub(super) fn check_clasps(clasps: &[JointClasp], a: &Chain, b: &Chain) -> Result<(), CalibError> {
    for c in clasps {
        for (who, chain, q) in [("A", a, &c.q_a), ("B", b, &c.q_b)] {
            chain
                .check_q(q)
                .map_err(|e| CalibError::BadReadings { clasp: c.id.clone(), message: format!("robot {who}: {e}") })?;
        }
    }
    Ok(())
}
