//! A stress campaign's report: `summary.csv`, `summary.md` and the plots of a two-robot
//! campaign (per grid point and solver, the median, 95th percentile and max of the errors,
//! the clasp failure rate, the misalignment and slip; error against each swept key) or of a
//! cell campaign ([`cell`]), and `stress compare`'s table. The statistics are the stress
//! stage's ([`crate::stress::summarize`]); this writes them.

mod cell;
mod plot;

use std::fmt::Write as _;
use std::path::Path;

use crate::output::OutputError;
use crate::stress::{Comparison, Row, TrialResult, percentile, summarize};

pub use cell::{cell_error_series, cell_summary_csv, cell_summary_md};
pub use plot::{compare_cdf, error_cdf, error_vs_key};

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
        crate::output::write_atomic(&dir.join("summary.csv"), cell_summary_csv(trials))?;
        crate::output::write_atomic(&dir.join("summary.md"), cell_summary_md(trials, title))?;
        let path = dir.join("error_cdf.png");
        plot::compare_cdf(&path, &cell_error_series(trials))?;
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
        plot::error_cdf(&path, trials)?;
        plots.push(path);
    }
    for key in keys {
        let path = dir.join(format!("error_vs_{}.png", key.replace('.', "_")));
        plot::error_vs_key(&path, trials, &key)?;
        plots.push(path);
    }
    Ok(plots)
}

/// The `stress compare` table (Markdown).
pub fn comparison_md(rows: &[Comparison]) -> String {
    let mut s = String::from(
        "| campaign | trials | refined translation mm (median / p95 / max) | RMSE mm | predicted 1-sigma mm (clasp / with prior) | coordination rms mm (median / p95) | failed clasps |\n|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let mut v = r.errors_mm.clone();
        v.sort_by(f64::total_cmp);
        let rmse = (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
        let pred = r.predicted_mm.map_or("-".to_string(), |(c, t)| format!("{c:.3} / {t:.3}"));
        let mut c = r.coordination_mm.clone();
        c.sort_by(f64::total_cmp);
        let coord = if c.is_empty() {
            "-".to_string()
        } else {
            format!("{:.3} / {:.3}", percentile(&c, 0.5), percentile(&c, 0.95))
        };
        let of = match r.completeness {
            Some(c) if c.partial() => format!(" (PARTIAL: {} of {} planned)", c.present, c.total),
            Some(_) => String::new(),
            None => " (no campaign.json: completeness unknown)".into(),
        };
        s += &format!(
            "| {} | {} of {}{of} | {:.3} / {:.3} / {:.3} | {:.3} | {} | {coord} | {} of {} |\n",
            r.label,
            r.trials.0,
            r.trials.1,
            percentile(&v, 0.5),
            percentile(&v, 0.95),
            v.last().copied().unwrap_or(f64::NAN),
            rmse,
            pred,
            r.failed.0,
            r.failed.1
        );
    }
    s
}
