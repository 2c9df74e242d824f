//! The design's model: the parameters the calibration estimates beside the base and those
//! whose prior enters as model error, with their yardsticks, and the predicted covariance of
//! any clasp set through it.

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::DesignSettings;
use super::settings::PlanSettings;
use crate::calib::{JointClasp, Param, ParamKind, ParamSet, clasp_jacobian, determinable, determinable_at, parameters};
use crate::kinematics::{GravityModel, RobotModel, clasp_holding_torques};

/// The design's model: the parameters estimated and those whose prior enters as model error,
/// with their yardsticks.
pub(super) struct DesignModel {
    pub(super) estimated: Vec<Param>,
    pub(super) unestimated: Vec<Param>,
    /// Yardstick of each estimated column (base six first).
    pub(super) scale: Vec<f64>,
    /// Prior sigma of each unestimated column.
    pub(super) prior_sigma: Vec<f64>,
    pub(super) with_torques: bool,
    pub(super) gravity: (GravityModel, GravityModel, Vector3<f64>),
    pub(super) x: Isometry3<f64>,
}

/// Clasps at joint values `qs`, with both robots' holding torques when `gravity` is given.
pub(super) fn joint_clasps(
    qs: &[(Vec<f64>, Vec<f64>)],
    gravity: Option<&(GravityModel, GravityModel, Vector3<f64>)>,
    x: &Isometry3<f64>,
) -> Vec<JointClasp> {
    let torques: Vec<Option<(Vec<f64>, Vec<f64>)>> = match gravity {
        Some((ga, gb, g)) => {
            let q: Vec<(&[f64], &[f64])> = qs.iter().map(|(a, b)| (a.as_slice(), b.as_slice())).collect();
            clasp_holding_torques(ga, gb, &q, g, &x.rotation).into_iter().map(Some).collect()
        }
        None => vec![None; qs.len()],
    };
    qs.iter()
        .zip(torques)
        .enumerate()
        .map(|(i, ((qa, qb), t))| JointClasp { id: format!("{i}"), q_a: qa.clone(), q_b: qb.clone(), torques: t })
        .collect()
}

impl DesignModel {
    /// The model for clasps like `pool` (joint values): the parameters of the set that the model
    /// can determine (the structural test near the pool's first clasps) and that the pool
    /// itself determines (a parameter no candidate excites would be held by the
    /// identification, and its prior then enters as model error).
    pub(super) fn new(
        models: (&RobotModel, &RobotModel),
        setup: &PlanSettings,
        settings: &DesignSettings,
        pool: &[(Vec<f64>, Vec<f64>)],
    ) -> DesignModel {
        let (a, b) = (&models.0.chain, &models.1.chain);
        let x = setup.nominal_base_a_from_base_b;
        let prior = settings.prior;
        let with_torques =
            settings.identify.compliance || prior.is_some_and(|p| p.compliance_sigma_rad_per_nm.is_some());
        let g_a = setup.a.world_rotation.inverse() * setup.gravity;
        let gravity = (GravityModel::new(models.0), GravityModel::new(models.1), g_a);
        let estimated = if settings.identify.is_empty() || pool.is_empty() {
            Vec::new()
        } else {
            let clasps = joint_clasps(pool, with_torques.then_some(&gravity), &x);
            let structural = determinable(&clasps[..clasps.len().min(24)], a, b, &x, settings.identify);
            determinable_at(&clasps, a, b, &x, &structural)
        };
        let unestimated: Vec<Param> = match prior {
            None => Vec::new(),
            Some(p) => parameters(a, b, ParamSet { zero_offsets: true, link_lengths: true, compliance: with_torques })
                .into_iter()
                .filter(|q| !estimated.contains(q) && p.sigma(q.kind).is_some_and(|s| s > 0.0))
                .collect(),
        };
        let prior_sigma = unestimated.iter().map(|q| prior.and_then(|p| p.sigma(q.kind)).unwrap_or(0.0)).collect();
        let (rot, trans) = settings.tolerance;
        let mut scale = vec![rot, rot, rot, trans, trans, trans];
        for q in &estimated {
            // a parameter's yardstick: its prior sigma, else a typical magnitude
            let typical = match q.kind {
                ParamKind::ZeroOffset => 1e-4,
                ParamKind::LinkLength => 1e-4,
                ParamKind::Compliance => 1e-5,
            };
            scale.push(prior.and_then(|p| p.sigma(q.kind)).filter(|s| *s > 0.0).unwrap_or(typical));
        }
        DesignModel { estimated, unestimated, scale, prior_sigma, with_torques, gravity, x }
    }

    /// The rows of clasps at joint values `(q_a, q_b)`.
    pub(super) fn rows(
        &self,
        models: (&RobotModel, &RobotModel),
        settings: &DesignSettings,
        qs: &[(Vec<f64>, Vec<f64>)],
    ) -> Vec<super::design::Rows> {
        let (a, b) = (&models.0.chain, &models.1.chain);
        let clasps = joint_clasps(qs, self.with_torques.then_some(&self.gravity), &self.x);
        let mut params = self.estimated.clone();
        params.extend(self.unestimated.iter().copied());
        let jac = clasp_jacobian(&clasps, a, b, &self.x, &params);
        let (p, u) = (6 + self.estimated.len(), self.unestimated.len());
        let r = self.x.rotation.to_rotation_matrix().into_inner();
        let sq = settings.encoder_sigma_rad * settings.encoder_sigma_rad;
        let s2 = Matrix3::from_diagonal(&settings.clasp_sigma_m.component_mul(&settings.clasp_sigma_m));
        clasps
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let j = nalgebra::DMatrix::from_fn(3, p, |row, col| jac[(3 * i + row, col)] * self.scale[col]);
                let ju =
                    nalgebra::DMatrix::from_fn(3, u, |row, col| jac[(3 * i + row, p + col)] * self.prior_sigma[col]);
                let ja = a.jacobian(&c.q_a).rows(0, 3).into_owned();
                let jb = b.jacobian(&c.q_b).rows(0, 3).into_owned();
                let q = r * b.base_from_tip(&c.q_b).rotation.to_rotation_matrix().into_inner();
                let noise = q * s2 * q.transpose()
                    + (&ja * ja.transpose()) * sq
                    + r * (&jb * jb.transpose()) * r.transpose() * sq;
                let jc =
                    nalgebra::DMatrix::from_fn(3, 3, |row, col| q[(row, col)] * settings.clasp_offset_sigma_m[col]);
                super::design::Rows { j, ju, jc, noise }
            })
            .collect()
    }
}
