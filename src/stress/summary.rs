//! A campaign's statistics: per grid point and solver, the median, 95th percentile and max of
//! the translation and rotation errors, the clasp failure rate and the median misalignment and
//! slip (written as CSV, Markdown and plots by `report::stress`).

use std::collections::BTreeMap;

use super::stats::{SOLVERS, percentile};
use super::store::TrialResult;
use crate::calib::Method;

fn sorted(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(f64::total_cmp);
    v
}

/// One row of the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Grid point index.
    pub grid_index: usize,
    /// Swept values.
    pub grid_point: BTreeMap<String, f64>,
    /// Solver.
    pub solver: String,
    /// Trials with a calibration from this solver.
    pub trials: usize,
    /// Translation error median, p95, max (mm).
    pub translation_mm: [f64; 3],
    /// Rotation error median, p95, max (deg).
    pub rotation_deg: [f64; 3],
    /// Failed clasps over attempted clasps.
    pub failure_rate: f64,
    /// Trials whose verdict calibration met the scene's tolerance, over all trials.
    pub within_tolerance: f64,
    /// Misalignment of the successful clasps, median and p95 over all of them (mm).
    pub misalignment_mm: [f64; 2],
    /// Median of the trials' mean slip (mm): the contacts' sliding during the float.
    pub slip_mm: f64,
    /// Median of the trials' mean centring (mm): the probe's motion in the clasp frame.
    pub centring_mm: f64,
    /// Root mean square of the translation error (mm).
    pub translation_rmse_mm: f64,
    /// Root mean square over the trials of the design model's predicted translation 1-sigma
    /// (mm; root sums of squares): the clasps' misalignment, and with the prior's kinematic
    /// errors (NaN without a prediction).
    pub predicted_mm: [f64; 2],
}

/// Summarises trials (any order; duplicates must already be removed).
pub fn summarize(trials: &[TrialResult]) -> Vec<Row> {
    let mut by_point: BTreeMap<usize, Vec<&TrialResult>> = BTreeMap::new();
    for t in trials {
        by_point.entry(t.grid_index).or_default().push(t);
    }
    let mut rows = Vec::new();
    for (g, ts) in by_point {
        let attempted: usize = ts.iter().map(|t| t.clasps).sum();
        let failed: usize = ts.iter().map(|t| t.failed_clasps.len()).sum();
        let mis =
            sorted(ts.iter().filter(|t| t.error.is_none()).flat_map(|t| t.misalignments_mm.iter().copied()).collect());
        // each solver's share of trials within the scene's tolerance (records from before the
        // tolerance was stored: the verdict method's flag, for every solver)
        let within = |solver: Method| {
            ts.iter()
                .filter(|t| match (t.tolerance, t.solvers.get(&solver)) {
                    (Some((mm, deg)), Some(e)) => e.translation_mm <= mm && e.rotation_deg <= deg,
                    (Some(_), None) => false,
                    (None, _) => t.within_tolerance,
                })
                .count() as f64
                / ts.len() as f64
        };
        let slip = sorted(ts.iter().filter(|t| t.error.is_none()).map(|t| t.slip_mm.mean).collect());
        let centring = sorted(ts.iter().filter(|t| t.error.is_none()).map(|t| t.centring_mm.mean).collect());
        for solver in SOLVERS {
            let tr = sorted(ts.iter().filter_map(|t| t.solvers.get(&solver)).map(|e| e.translation_mm).collect());
            let rot = sorted(ts.iter().filter_map(|t| t.solvers.get(&solver)).map(|e| e.rotation_deg).collect());
            let three = |v: &[f64]| [percentile(v, 0.5), percentile(v, 0.95), v.last().copied().unwrap_or(f64::NAN)];
            let rms = |v: &[f64]| {
                if v.is_empty() { f64::NAN } else { (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt() }
            };
            let with_calibration: Vec<&&TrialResult> = ts.iter().filter(|t| t.solvers.contains_key(&solver)).collect();
            let predicted = |k: usize| -> f64 {
                let v: Vec<f64> = with_calibration
                    .iter()
                    .filter_map(|t| t.predicted_translation_mm.map(|p| if k == 0 { p.0 } else { p.1 }))
                    .collect();
                if v.len() == with_calibration.len() { rms(&v) } else { f64::NAN }
            };
            rows.push(Row {
                grid_index: g,
                grid_point: ts[0].grid_point.clone(),
                solver: solver.name().to_string(),
                trials: tr.len(),
                translation_mm: three(&tr),
                rotation_deg: three(&rot),
                failure_rate: if attempted > 0 { failed as f64 / attempted as f64 } else { 0.0 },
                within_tolerance: within(solver),
                misalignment_mm: [percentile(&mis, 0.5), percentile(&mis, 0.95)],
                slip_mm: percentile(&slip, 0.5),
                centring_mm: percentile(&centring, 0.5),
                translation_rmse_mm: rms(&tr),
                predicted_mm: [predicted(0), predicted(1)],
            });
        }
    }
    rows
}
