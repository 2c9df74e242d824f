//! The statistics the summaries and the plots share.

use super::store::TrialResult;
use crate::calib::Method;

/// Percentile by linear interpolation between order statistics (`p` in 0..=1).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = p * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    if i + 1 < sorted.len() { sorted[i] * (1.0 - f) + sorted[i + 1] * f } else { sorted[i] }
}

/// Solvers in report order.
pub const SOLVERS: [Method; 4] = Method::ALL;

/// The distinct values of a swept key, ascending.
pub fn key_values(trials: &[TrialResult], key: &str) -> Vec<f64> {
    let mut xs: Vec<f64> = trials.iter().filter_map(|t| t.grid_point.get(key).copied()).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    xs
}

/// A solver's translation error (mm) against `key`: (value, p5, median, p95) for every value
/// with a calibration, trials of grid points that share the value pooled.
pub fn bands(trials: &[TrialResult], key: &str, solver: Method) -> Vec<(f64, f64, f64, f64)> {
    key_values(trials, key)
        .iter()
        .filter_map(|x| {
            let mut v: Vec<f64> = trials
                .iter()
                .filter(|t| t.grid_point.get(key) == Some(x))
                .filter_map(|t| t.solvers.get(&solver).map(|e| e.translation_mm))
                .collect();
            v.sort_by(f64::total_cmp);
            (!v.is_empty()).then(|| (*x, percentile(&v, 0.05), percentile(&v, 0.5), percentile(&v, 0.95)))
        })
        .collect()
}
