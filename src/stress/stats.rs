//! The statistics the summaries and the plots share.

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
