//! The files and the report of a cell's run: `readings.csv` with its `pair` column,
//! `truth.csv` of every base, `result.json`, and the terminal report.

use std::path::Path;

use serde_json::{Value, json};

use crate::cell::{columns, pair_indices};
use crate::data::write_cell_readings;
use crate::run::CellRun;

/// `result.json` of a cell run.
pub fn cell_run_json(r: &CellRun) -> Value {
    let c = &r.calibration;
    let pairs = pair_indices(&r.cell);
    let name = |i: usize| r.cell.robots[i].name.clone();
    let mut by_solution = serde_json::Map::new();
    for s in r.solutions() {
        let mut m = serde_json::Map::new();
        for (robot, e) in r.errors(s) {
            m.insert(name(robot), json!({"translation_mm": e.translation_mm, "rotation_deg": e.rotation_deg}));
        }
        by_solution.insert(s.into(), Value::Object(m));
    }
    let report = super::cell_json(c, &pairs);
    let per_pair: Vec<Value> = r
        .pairs
        .iter()
        .enumerate()
        .map(|(k, (_, run))| {
            let coordination: serde_json::Map<String, Value> =
                r.coordination[k].iter().map(|(m, e)| (m.to_string(), json!(e.rms_mm))).collect();
            json!({
                "gripper": name(pairs[k].0),
                "probe": name(pairs[k].1),
                "clasps": run.readings.clasps.len(),
                "failed_clasps": run.sim.failures.len(),
                "pairwise_error": {"translation_mm": run.error.translation_mm, "rotation_deg": run.error.rotation_deg},
                "coordination_error_mm": coordination,
                "wall_time_s": run.wall_s,
                "sim_time_s": run.sim.sim_time_s,
            })
        })
        .collect();
    json!({
        "cell": r.cell.path.display().to_string(),
        "reference": name(c.reference),
        "errors_by_solution": by_solution,
        "bases": report.bases,
        "loops": report.loops,
        "edges": report.edges,
        "suspect_edge": r.suspect().map(|(k, _)| json!({"gripper": name(pairs[k].0), "probe": name(pairs[k].1)})),
        "suspect_by": r.suspect().map(|(_, by)| by),
        "suspect_candidates": report.suspect_candidates,
        "consistent": r.consistent(),
        "pairs": per_pair,
        "identification": r.identification.as_ref().map(|id| super::cell_identification_json(&r.cell, id)),
        "joint_fit_consistent": report.consistent,
        "passed": r.passed(),
        "wall_time_s": r.wall_s,
    })
}

/// The truth per clasp of every pair (each pair's `truth.csv` with a `pair` column first).
pub fn cell_truth_csv(r: &CellRun) -> String {
    let mut out = String::new();
    for (k, (_, run)) in r.pairs.iter().enumerate() {
        let text = super::truth_csv(run);
        let mut lines = text.lines();
        let header = lines.next().unwrap_or_default();
        if k == 0 {
            out.push_str(&format!("pair,{header}\n"));
        }
        for l in lines {
            out.push_str(&format!("{},{l}\n", r.cell.pair_name(k)));
        }
    }
    out
}

/// Writes `readings.csv` (the cell format), `truth.csv` and `result.json` into `dir`.
pub fn write_cell_outputs(dir: &Path, r: &CellRun) -> Result<(), crate::output::OutputError> {
    let readings = write_cell_readings(&r.readings, &columns(&r.cell), &pair_indices(&r.cell));
    let truth = cell_truth_csv(r);
    let result = crate::output::json_text(&dir.join("result.json"), &cell_run_json(r))?;
    crate::output::write_set(
        dir,
        &[("readings.csv", readings.as_bytes()), ("truth.csv", truth.as_bytes()), ("result.json", result.as_bytes())],
    )
}

/// The terminal report of a cell run.
pub fn cell_run_report(r: &CellRun) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let pairs = pair_indices(&r.cell);
    for (k, (_, run)) in r.pairs.iter().enumerate() {
        let _ = writeln!(
            s,
            "pair {}: {} clasps, {} failed; its own calibration {:.4} mm / {:.5} deg; coordination {}; {:.1} s simulated, {:.2} s wall",
            r.cell.pair_name(k),
            run.readings.clasps.len(),
            run.sim.failures.len(),
            run.error.translation_mm,
            run.error.rotation_deg,
            r.coordination[k].iter().map(|(m, e)| format!("{m} rms {:.4} mm", e.rms_mm)).collect::<Vec<_>>().join(", "),
            run.sim.sim_time_s,
            run.wall_s
        );
    }
    let _ = writeln!(s);
    s.push_str(&super::cell_text(&r.calibration, &pairs));
    if let Some(id) = &r.identification {
        s.push('\n');
        s.push_str(&super::cell_identification_text(&r.cell, id));
    }
    let _ = writeln!(s, "\nerrors against the truth (translation mm, rotation deg):");
    for solution in r.solutions() {
        let e: Vec<String> = r
            .errors(solution)
            .iter()
            .map(|(robot, e)| format!("{} {:.4} / {:.5}", r.cell.robots[*robot].name, e.translation_mm, e.rotation_deg))
            .collect();
        let _ = writeln!(s, "  {solution:<8} {}", e.join("   "));
    }
    let tol = &r.pairs[0].0;
    let _ = writeln!(
        s,
        "{}: joint solution {} (tolerance {} mm / {} deg){}",
        if r.passed() { "PASS" } else { "FAIL" },
        r.errors("joint")
            .iter()
            .map(|(robot, e)| format!(
                "{} {:.4} mm / {:.5} deg",
                r.cell.robots[*robot].name, e.translation_mm, e.rotation_deg
            ))
            .collect::<Vec<_>>()
            .join(", "),
        tol.tolerance_mm,
        tol.tolerance_deg,
        if r.consistent() { "" } else { "; a loop or an edge check failed" }
    );
    let _ = writeln!(s, "wall time {:.2} s for {} clasps", r.wall_s, r.readings.len());
    s
}
