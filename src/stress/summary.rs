//! Campaign summaries: per grid point and solver, the median, 95th percentile and max of the
//! translation and rotation errors, the clasp failure rate and the median misalignment and
//! slip; as CSV, Markdown, and PNG plots of error against each swept key.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::output::OutputError;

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

/// The swept keys of the rows.
fn keys(rows: &[Row]) -> Vec<String> {
    rows.first().map(|r| r.grid_point.keys().cloned().collect()).unwrap_or_default()
}

/// `summary.csv`.
pub fn summary_csv(rows: &[Row]) -> String {
    let keys = keys(rows);
    let mut s = String::from("grid_index");
    for k in &keys {
        let _ = write!(s, ",{k}");
    }
    s.push_str(",solver,trials,translation_mm_median,translation_mm_p95,translation_mm_max,rotation_deg_median,rotation_deg_p95,rotation_deg_max,clasp_failure_rate,within_tolerance,misalignment_mm_median,misalignment_mm_p95,centring_mm_median,slip_mm_median,translation_rmse_mm,predicted_clasp_mm,predicted_mm\n");
    for r in rows {
        let _ = write!(s, "{}", r.grid_index);
        for k in &keys {
            let _ = write!(s, ",{}", r.grid_point[k]);
        }
        let _ = writeln!(
            s,
            ",{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.4},{:.4},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6},{:.6}",
            r.solver,
            r.trials,
            r.translation_mm[0],
            r.translation_mm[1],
            r.translation_mm[2],
            r.rotation_deg[0],
            r.rotation_deg[1],
            r.rotation_deg[2],
            r.failure_rate,
            r.within_tolerance,
            r.misalignment_mm[0],
            r.misalignment_mm[1],
            r.centring_mm,
            r.slip_mm,
            r.translation_rmse_mm,
            r.predicted_mm[0],
            r.predicted_mm[1]
        );
    }
    s
}

/// `summary.md`: a readable table.
pub fn summary_md(rows: &[Row], title: &str) -> String {
    let keys = keys(rows);
    let mut s = format!("# {title}\n\n");
    let _ = write!(s, "|");
    for k in &keys {
        let _ = write!(s, " {k} |");
    }
    s.push_str(" solver | trials | translation mm (median / p95 / max) | rotation deg (median / p95 / max) | failed clasps | within tolerance | misalignment mm (median / p95) | centring mm | slip mm | translation RMSE mm | predicted 1-sigma mm (clasp / with prior) |\n|");
    for _ in 0..keys.len() + 11 {
        s.push_str("---|");
    }
    s.push('\n');
    for r in rows {
        let _ = write!(s, "|");
        for k in &keys {
            let _ = write!(s, " {:.4} |", r.grid_point[k]);
        }
        let _ = writeln!(
            s,
            " {} | {} | {:.3} / {:.3} / {:.3} | {:.4} / {:.4} / {:.4} | {:.1}% | {:.0}% | {:.3} / {:.3} | {:.3} | {:.4} | {:.3} | {:.3} / {:.3} |",
            r.solver,
            r.trials,
            r.translation_mm[0],
            r.translation_mm[1],
            r.translation_mm[2],
            r.rotation_deg[0],
            r.rotation_deg[1],
            r.rotation_deg[2],
            100.0 * r.failure_rate,
            100.0 * r.within_tolerance,
            r.misalignment_mm[0],
            r.misalignment_mm[1],
            r.centring_mm,
            r.slip_mm,
            r.translation_rmse_mm,
            r.predicted_mm[0],
            r.predicted_mm[1]
        );
    }
    s
}

/// Writes `summary.csv`, `summary.md` and one plot per swept key into `dir`.
pub fn write_summary(dir: &Path, trials: &[TrialResult], title: &str) -> Result<Vec<std::path::PathBuf>, OutputError> {
    if trials.iter().any(|t| t.cell.is_some()) {
        crate::output::write_atomic(&dir.join("summary.csv"), super::cell_summary_csv(trials))?;
        crate::output::write_atomic(&dir.join("summary.md"), super::cell_summary_md(trials, title))?;
        let path = dir.join("error_cdf.png");
        super::plot::compare_cdf(&path, &super::cell_error_series(trials))?;
        return Ok(vec![path]);
    }
    let rows = summarize(trials);
    let w = |name: &str, text: String| {
        let p = dir.join(name);
        crate::output::write_atomic(&p, text)
    };
    w("summary.csv", summary_csv(&rows))?;
    w("summary.md", summary_md(&rows, title))?;
    let keys: Vec<String> = trials.first().map(|t| t.grid_point.keys().cloned().collect()).unwrap_or_default();
    let mut plots = Vec::new();
    if keys.is_empty() && !trials.is_empty() {
        // a campaign over seeds alone: the distribution of the error over the trials
        let path = dir.join("error_cdf.png");
        super::plot::error_cdf(&path, trials)?;
        plots.push(path);
    }
    for key in keys {
        let path = dir.join(format!("error_vs_{}.png", key.replace('.', "_")));
        super::plot::error_vs_key(&path, trials, &key)?;
        plots.push(path);
    }
    Ok(plots)
}
