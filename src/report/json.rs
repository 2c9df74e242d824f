//! The calibration JSON (`--json OUT.json`).

use nalgebra::Isometry3;
use serde::Serialize;

use crate::calib::{Calibration, forms};

/// A transform in every form.
#[derive(Debug, Clone, Serialize)]
pub struct TransformJson {
    /// Row-major 4x4, metres.
    pub matrix: [[f64; 4]; 4],
    /// Translation (m).
    pub translation_m: [f64; 3],
    /// Quaternion (w, x, y, z), w >= 0.
    pub quaternion_wxyz: [f64; 4],
    /// Roll, pitch, yaw (rad), `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub rpy_rad: [f64; 3],
    /// Roll, pitch, yaw (deg).
    pub rpy_deg: [f64; 3],
    /// ABB: `[[x, y, z] mm, [q1, q2, q3, q4]]`.
    pub abb: ([f64; 3], [f64; 4]),
    /// KUKA: X, Y, Z (mm), A, B, C (deg).
    pub kuka_xyzabc: [f64; 6],
}

impl From<&Isometry3<f64>> for TransformJson {
    fn from(x: &Isometry3<f64>) -> Self {
        let abb = forms::abb(x);
        let k = forms::kuka(x);
        let rpy = forms::rpy_rad(x);
        TransformJson {
            matrix: forms::matrix_rows(x),
            translation_m: forms::translation_m(x),
            quaternion_wxyz: forms::quaternion_wxyz(x),
            rpy_rad: rpy,
            rpy_deg: rpy.map(f64::to_degrees),
            abb: (abb.trans_mm, abb.rot),
            kuka_xyzabc: [k.x, k.y, k.z, k.a, k.b, k.c],
        }
    }
}

/// Uncertainty block.
#[derive(Debug, Clone, Serialize)]
pub struct UncertaintyJson {
    /// Per-axis point noise used (mm).
    pub sigma_point_mm: f64,
    /// Whether it was estimated from the residuals (else given).
    pub sigma_estimated: bool,
    /// 1-sigma rotation about base A's x, y, z (deg).
    pub rotation_deg_1sigma: [f64; 3],
    /// 1-sigma translation along base A's x, y, z (mm).
    pub translation_mm_1sigma: [f64; 3],
    /// Cramér–Rao 1-sigma rotation (deg).
    pub crb_rotation_deg_1sigma: [f64; 3],
    /// Cramér–Rao 1-sigma translation (mm).
    pub crb_translation_mm_1sigma: [f64; 3],
    /// Full 6x6 covariance of (omega rad, dt m), row-major.
    pub covariance: [[f64; 6]; 6],
}

/// The JSON written by `calibrate --json`.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationJson {
    /// Method name.
    pub method: String,
    /// Clasps with a positive weight.
    pub clasps_used: usize,
    /// Clasp ids in input order.
    pub clasp_ids: Vec<String>,
    /// The estimate.
    pub base_a_from_base_b: TransformJson,
    /// Residual norm per clasp (m), input order.
    pub residuals_m: Vec<f64>,
    /// Residual vectors per clasp (m) in base A.
    pub residual_vectors_m: Vec<[f64; 3]>,
    /// Residual norm over the robust per-axis scale.
    pub normalized_residuals: Vec<f64>,
    /// RMS residual (m).
    pub rms_residual_m: f64,
    /// Max residual (m).
    pub max_residual_m: f64,
    /// Clasp with the largest normalised residual.
    pub worst_clasp: String,
    /// Clasp ids flagged as outliers.
    pub outliers: Vec<String>,
    /// Final weight per clasp (user times robust).
    pub weights: Vec<f64>,
    /// Uncertainty.
    pub uncertainty: UncertaintyJson,
    /// Largest over smallest principal spread of the clasp points.
    pub condition_number: f64,
    /// Principal RMS spreads (m).
    pub singular_values_m: [f64; 3],
    /// Warnings, as sentences.
    pub warnings: Vec<String>,
    /// Solver iterations (0 for closed forms).
    pub iterations: usize,
}

/// Builds the JSON document of a calibration.
pub fn calibration_json(c: &Calibration) -> CalibrationJson {
    let u = &c.uncertainty;
    CalibrationJson {
        method: c.method.name().to_string(),
        clasps_used: c.weights.iter().zip(&c.clasp_ids).filter(|(w, _)| **w > 0.0).count(),
        clasp_ids: c.clasp_ids.clone(),
        base_a_from_base_b: TransformJson::from(&c.base_a_from_base_b),
        residuals_m: c.residuals_m.iter().map(|r| r.norm()).collect(),
        residual_vectors_m: c.residuals_m.iter().map(|r| [r.x, r.y, r.z]).collect(),
        normalized_residuals: c.normalized_residuals.clone(),
        rms_residual_m: c.rms_residual_m(),
        max_residual_m: c.max_residual_m(),
        worst_clasp: c.clasp_ids[c.worst_clasp()].clone(),
        outliers: c.outliers.iter().map(|&i| c.clasp_ids[i].clone()).collect(),
        weights: c.weights.clone(),
        uncertainty: UncertaintyJson {
            sigma_point_mm: u.sigma_point_m * 1e3,
            sigma_estimated: u.sigma_estimated,
            rotation_deg_1sigma: u.rotation_deg_1sigma(),
            translation_mm_1sigma: u.translation_mm_1sigma(),
            crb_rotation_deg_1sigma: u.crb_rotation_deg_1sigma(),
            crb_translation_mm_1sigma: u.crb_translation_mm_1sigma(),
            covariance: std::array::from_fn(|i| std::array::from_fn(|j| u.covariance[(i, j)])),
        },
        condition_number: c.conditioning.condition_number,
        singular_values_m: c.conditioning.singular_values_m,
        warnings: c.warnings.iter().map(|w| w.to_string()).collect(),
        iterations: c.iterations,
    }
}
