//! A cell campaign's summary: per grid point, each base's and solution's errors, the loops'
//! and the pairs' checks (Markdown and CSV), and each robot's errors for the CDF plot.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::stress::{CellTrial, LoopTrial, PairTrial, SOLUTIONS, SolverError, TrialResult, percentile};

fn stats(v: &mut [f64]) -> [f64; 3] {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return [f64::NAN; 3];
    }
    [percentile(v, 0.5), percentile(v, 0.95), v[v.len() - 1]]
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

/// `summary.md` of a cell campaign: per grid point, a table per base and solution, per loop
/// and per pair.
pub fn cell_summary_md(trials: &[TrialResult], title: &str) -> String {
    let mut s = format!("# {title}\n\n");
    for (point, group) in by_grid_point(trials) {
        let cells: Vec<&CellTrial> = group.iter().filter_map(|t| t.cell.as_ref()).collect();
        let failed = group.len() - cells.len();
        if !point.is_empty() {
            let _ = writeln!(s, "## {point}\n");
        }
        let _ = writeln!(
            s,
            "{} trials, {failed} without a calibration; {} passed (every base within tolerance and every check consistent)\n",
            group.len(),
            group.iter().filter(|t| t.within_tolerance).count()
        );
        let _ = writeln!(
            s,
            "| robot | solution | translation mm (rms / median / p95 / max) | rotation deg (median / p95 / max) |"
        );
        let _ = writeln!(s, "|---|---|---|---|");
        for b in base_rows(&cells) {
            let ([t50, t95, tmax], [r50, r95, rmax]) = (b.translation_mm, b.rotation_deg);
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} / {t50:.3} / {t95:.3} / {tmax:.3} | {r50:.4} / {r95:.4} / {rmax:.4} |",
                b.robot, b.solution, b.translation_rms_mm
            );
        }
        // every base's rms error over robots and trials, per solution, and the ratios the
        // joint fit is judged by
        let pooled = |sol: &str| {
            let v: Vec<f64> = cells
                .iter()
                .flat_map(|c| c.bases.values().filter_map(move |b| b.get(sol)))
                .map(|e| e.translation_mm)
                .collect();
            rms(&v)
        };
        let (j, d, ch) = (pooled("joint"), pooled("direct"), pooled("chained"));
        let _ = writeln!(
            s,
            "\nbase-frame rms over robots and trials: joint {j:.3} mm, direct {d:.3} mm, chained {ch:.3} mm \
             (joint/direct {:.3}, joint/chained {:.3})\n",
            j / d,
            j / ch
        );
        let _ = writeln!(
            s,
            "| loop | failed | misclosure mm (median / p95) | misclosure deg (median / p95) | chi2 median |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        let loops: Vec<String> =
            cells.first().map(|c| c.loops.iter().map(|l| l.robots.join("-")).collect()).unwrap_or_default();
        for (i, name) in loops.iter().enumerate() {
            let l: Vec<&LoopTrial> = cells.iter().filter_map(|c| c.loops.get(i)).collect();
            let mut mm: Vec<f64> = l.iter().map(|l| l.misclosure_mm).collect();
            let mut deg: Vec<f64> = l.iter().map(|l| l.misclosure_deg).collect();
            let mut chi: Vec<f64> = l.iter().map(|l| l.chi2).collect();
            let [m50, m95, _] = stats(&mut mm);
            let [d50, d95, _] = stats(&mut deg);
            let [c50, _, _] = stats(&mut chi);
            let _ = writeln!(
                s,
                "| {name} | {} of {} | {m50:.3} / {m95:.3} | {d50:.4} / {d95:.4} | {c50:.2} |",
                l.iter().filter(|l| !l.consistent).count(),
                l.len()
            );
        }
        let _ = writeln!(
            s,
            "\n| pair | flagged | named suspect | failed clasps | coordination rms mm (median / max), per model |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        let pairs: Vec<String> =
            cells.first().map(|c| c.pairs.iter().map(|p| p.pair.clone()).collect()).unwrap_or_default();
        for (k, pair) in pairs.iter().enumerate() {
            let p: Vec<&PairTrial> = cells.iter().filter_map(|c| c.pairs.get(k)).collect();
            let models: Vec<String> =
                p.first().map(|p| p.coordination_mm.keys().cloned().collect()).unwrap_or_default();
            let coordination: Vec<String> = models
                .iter()
                .map(|m| {
                    let mut v: Vec<f64> = p.iter().filter_map(|p| p.coordination_mm.get(m).copied()).collect();
                    let [m50, _, max] = stats(&mut v);
                    format!("{m} {m50:.3} / {max:.3}")
                })
                .collect();
            let _ = writeln!(
                s,
                "| {pair} | {} | {} | {} | {} |",
                p.iter().filter(|p| p.flagged).count(),
                cells.iter().filter(|c| c.suspect_edge.as_deref() == Some(pair.as_str())).count(),
                p.iter().map(|p| p.failed_clasps.len()).sum::<usize>(),
                coordination.join(", ")
            );
        }
        let _ = writeln!(
            s,
            "\nany check failed in {} of {} trials; a pair named in {}\n",
            cells.iter().filter(|c| !c.consistent).count(),
            cells.len(),
            cells.iter().filter(|c| c.suspect_edge.is_some()).count()
        );
    }
    s
}

/// One robot and solution over a grid point's trials.
struct BaseRow {
    robot: String,
    solution: &'static str,
    trials: usize,
    translation_rms_mm: f64,
    /// Median, p95, max.
    translation_mm: [f64; 3],
    /// Median, p95, max.
    rotation_deg: [f64; 3],
}

/// Every robot's and solution's errors over the trials `cells`, robots in name order.
fn base_rows(cells: &[&CellTrial]) -> Vec<BaseRow> {
    let robots: Vec<String> = cells.first().map(|c| c.bases.keys().cloned().collect()).unwrap_or_default();
    let mut out = vec![];
    for robot in robots {
        for solution in SOLUTIONS {
            let e: Vec<&SolverError> = cells.iter().filter_map(|c| c.bases.get(&robot)?.get(solution)).collect();
            if e.is_empty() {
                continue;
            }
            let mut tr: Vec<f64> = e.iter().map(|e| e.translation_mm).collect();
            let mut rot: Vec<f64> = e.iter().map(|e| e.rotation_deg).collect();
            out.push(BaseRow {
                robot: robot.clone(),
                solution,
                trials: e.len(),
                translation_rms_mm: rms(&tr),
                translation_mm: stats(&mut tr),
                rotation_deg: stats(&mut rot),
            });
        }
    }
    out
}

/// `summary.csv` of a cell campaign: a row per grid point, robot and solution.
pub fn cell_summary_csv(trials: &[TrialResult]) -> String {
    let mut s = String::from(
        "grid_point,robot,solution,trials,translation_rms_mm,translation_median_mm,translation_p95_mm,translation_max_mm,\
         rotation_median_deg,rotation_p95_deg,loops_failed,checks_failed,suspect_named\n",
    );
    for (point, group) in by_grid_point(trials) {
        let cells: Vec<&CellTrial> = group.iter().filter_map(|t| t.cell.as_ref()).collect();
        let loops_failed = cells.iter().filter(|c| c.loops.iter().any(|l| !l.consistent)).count();
        let checks_failed = cells.iter().filter(|c| !c.consistent).count();
        let named = cells.iter().filter(|c| c.suspect_edge.is_some()).count();
        for b in base_rows(&cells) {
            let ([t50, t95, tmax], [r50, r95, _]) = (b.translation_mm, b.rotation_deg);
            let _ = writeln!(
                s,
                "\"{point}\",{},{},{},{:.6},{t50:.6},{t95:.6},{tmax:.6},{r50:.6},{r95:.6},{loops_failed},{checks_failed},{named}",
                b.robot, b.solution, b.trials, b.translation_rms_mm
            );
        }
    }
    s
}

/// The trials grouped by grid point (in grid order), each labelled `key=value, ...`.
fn by_grid_point(trials: &[TrialResult]) -> Vec<(String, Vec<&TrialResult>)> {
    let mut groups: BTreeMap<usize, Vec<&TrialResult>> = BTreeMap::new();
    for t in trials {
        groups.entry(t.grid_index).or_default().push(t);
    }
    groups
        .into_values()
        .map(|g| {
            let label = g[0].grid_point.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(", ");
            (label, g)
        })
        .collect()
}

/// Each robot's joint-solution translation errors (mm) over the trials, for the CDF plot.
pub fn cell_error_series(trials: &[TrialResult]) -> Vec<(String, Vec<f64>)> {
    let mut series: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for c in trials.iter().filter_map(|t| t.cell.as_ref()) {
        for (robot, by) in &c.bases {
            for sol in SOLUTIONS {
                if let Some(e) = by.get(sol) {
                    series.entry(format!("{robot} {sol}")).or_default().push(e.translation_mm);
                }
            }
        }
    }
    series.into_iter().collect()
}
