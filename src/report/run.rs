//! The files a run writes: `readings.csv` (the real-robot format), `truth.csv`, `result.json`,
//! and the terminal report (the report stage of `run`).

use std::fmt::Write as _;
use std::path::Path;

use crate::output::{OutputError, json_text};
use serde_json::{Value, json};

use super::{TransformJson, calibration_json, format_transform, text_report};
use crate::data::write_readings;
use crate::run::RunResult;
use crate::run::RunSettings;

/// `truth.csv`: per clasp ground truth (mm, N, s; world frame).
pub fn truth_csv(r: &RunResult) -> String {
    let mut s = String::from(
        "clasp,misalignment_mm,misalignment_x_mm,misalignment_y_mm,misalignment_z_mm,\
         misalignment_clasp_x_mm,misalignment_clasp_y_mm,misalignment_clasp_z_mm,centring_mm,slip_mm,grip_force_n,\
         settle_s,probe_x_m,probe_y_m,probe_z_m,clasp_x_m,clasp_y_m,clasp_z_m\n",
    );
    for rec in &r.sim.records {
        let t = &rec.truth;
        let m = t.misalignment_m * 1e3;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            rec.id,
            m.norm(),
            m.x,
            m.y,
            m.z,
            t.misalignment_in_clasp_m.x * 1e3,
            t.misalignment_in_clasp_m.y * 1e3,
            t.misalignment_in_clasp_m.z * 1e3,
            t.centring_m * 1e3,
            t.slip_m * 1e3,
            t.grip_force_n,
            t.settle_s,
            t.probe_world.x,
            t.probe_world.y,
            t.probe_world.z,
            t.clasp_world.x,
            t.clasp_world.y,
            t.clasp_world.z
        );
    }
    s
}

fn stats(v: &[f64]) -> Value {
    if v.is_empty() {
        return json!(null);
    }
    let n = v.len() as f64;
    let rms = (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    let max = v.iter().copied().fold(0.0, f64::max);
    let mean = v.iter().sum::<f64>() / n;
    json!({ "mean": mean, "rms": rms, "max": max })
}

/// `result.json`: the calibration JSON plus the truth, the errors and the run's statistics.
pub fn run_json(scene: &RunSettings, r: &RunResult) -> Value {
    let mut doc = serde_json::to_value(calibration_json(&r.calibration)).unwrap_or(Value::Null);
    let mis: Vec<f64> = r.sim.records.iter().map(|x| x.truth.misalignment_m.norm() * 1e3).collect();
    let slip: Vec<f64> = r.sim.records.iter().map(|x| x.truth.slip_m * 1e3).collect();
    let centring: Vec<f64> = r.sim.records.iter().map(|x| x.truth.centring_m * 1e3).collect();
    let methods: serde_json::Map<String, Value> = r
        .per_method
        .iter()
        .map(|(m, res)| {
            let v = match res {
                Ok((_, e)) => json!({ "translation_mm": e.translation_mm, "rotation_deg": e.rotation_deg }),
                Err(e) => json!({ "error": e.to_string() }),
            };
            (m.name().to_string(), v)
        })
        .collect();
    if let Value::Object(o) = &mut doc {
        o.insert("scene".into(), json!(scene.name));
        o.insert("seed".into(), json!(scene.sim.seed));
        if !r.geometry_notes.is_empty() {
            o.insert("geometry".into(), json!(r.geometry_notes));
        }
        o.insert("truth".into(), json!({ "base_a_from_base_b": TransformJson::from(&r.truth) }));
        o.insert(
            "nominal_base_a_from_base_b".into(),
            json!(TransformJson::from(&scene.sim.nominal_base_a_from_base_b)),
        );
        o.insert(
            "error".into(),
            json!({ "translation_mm": r.error.translation_mm, "rotation_deg": r.error.rotation_deg }),
        );
        o.insert(
            "error_from_misalignment_only".into(),
            match r.misalignment_only {
                Some(e) => json!({ "translation_mm": e.translation_mm, "rotation_deg": e.rotation_deg }),
                None => Value::Null,
            },
        );
        o.insert("errors_by_method".into(), Value::Object(methods));
        let by_model: serde_json::Map<String, Value> = r
            .error_by_model
            .iter()
            .map(|(m, e)| {
                (m.to_string(), json!({ "translation_mm": e.translation_mm, "rotation_deg": e.rotation_deg }))
            })
            .collect();
        o.insert("errors_by_model".into(), Value::Object(by_model));
        let coord = |c: &crate::run::CoordinationError| json!({ "rms": c.rms_mm, "max": c.max_mm, "points": c.points });
        let verdict_model = r.verdict_model();
        o.insert(
            "coordination_error_mm".into(),
            r.coordination.iter().find(|(m, _)| *m == verdict_model).map_or(Value::Null, |(_, c)| coord(c)),
        );
        o.insert(
            "coordination_error_mm_by_model".into(),
            Value::Object(r.coordination.iter().map(|(m, c)| (m.to_string(), coord(c))).collect()),
        );
        o.insert("held_out_points".into(), json!(r.held_out_points));
        let plan = match scene.plan.design.choice {
            crate::scene::ClaspChoice::Random => "random",
            crate::scene::ClaspChoice::Designed(c) => c.scene_name(),
        };
        o.insert("clasp_plan".into(), json!(plan));
        o.insert(
            "predicted_1sigma".into(),
            match &r.predicted {
                Some(p) => json!({
                    "noise": p.noise_1sigma(),
                    "clasp": p.clasp_1sigma(),
                    "with_kinematic_prior": p.total_1sigma()
                }),
                None => Value::Null,
            },
        );
        o.insert(
            "identified".into(),
            serde_json::to_value(super::identified_json(&r.identification, &r.chains.0, &r.chains.1))
                .unwrap_or(Value::Null),
        );
        o.insert(
            "tolerance".into(),
            json!({ "translation_mm": scene.tolerance_mm, "rotation_deg": scene.tolerance_deg }),
        );
        o.insert("within_tolerance".into(), json!(r.within_tolerance));
        o.insert("misalignment_mm".into(), stats(&mis));
        o.insert("centring_mm".into(), stats(&centring));
        o.insert("slip_mm".into(), stats(&slip));
        o.insert("failed_clasps".into(), serde_json::to_value(&r.sim.failures).unwrap_or(Value::Null));
        o.insert("sim_time_s".into(), json!(r.sim.sim_time_s));
        o.insert("steps".into(), json!(r.sim.steps));
        // simulated time per phase over the whole run (s): where a clasp's time goes
        let phases: serde_json::Map<String, serde_json::Value> =
            r.sim.phase_time_s.iter().map(|(p, t)| (p.name().to_string(), json!(t))).collect();
        o.insert("phase_time_s".into(), serde_json::Value::Object(phases));
        o.insert("wall_time_s".into(), json!(r.wall_s));
    }
    doc
}

/// Writes the three files into `dir`.
pub fn write_outputs(dir: &Path, scene: &RunSettings, r: &RunResult) -> Result<(), OutputError> {
    let readings = write_readings(&r.readings, &r.joints.0, &r.joints.1);
    let truth = truth_csv(r);
    let result = json_text(&dir.join("result.json"), &run_json(scene, r))?;
    crate::output::write_set(
        dir,
        &[("readings.csv", readings.as_bytes()), ("truth.csv", truth.as_bytes()), ("result.json", result.as_bytes())],
    )
}

/// The short terminal report of a run.
pub fn run_report(scene: &RunSettings, r: &RunResult) -> String {
    let mut s = String::new();
    for n in &r.geometry_notes {
        let _ = writeln!(s, "{n}");
    }
    let _ = writeln!(
        s,
        "scene {} (seed {}): {} clasps, {} failed",
        scene.name,
        scene.sim.seed,
        r.sim.records.len(),
        r.sim.failures.len()
    );
    let _ = writeln!(
        s,
        "  {:<6} {:>16} {:>13} {:>12} {:>9} {:>9} {:>9}",
        "clasp", "misalignment mm", "residual mm", "centring mm", "slip mm", "grip N", "settle s"
    );
    for (i, rec) in r.sim.records.iter().enumerate() {
        let t = &rec.truth;
        let _ = writeln!(
            s,
            "  {:<6} {:>16.4} {:>13.4} {:>12.4} {:>9.4} {:>9.2} {:>9.3}",
            rec.id,
            t.misalignment_m.norm() * 1e3,
            r.calibration.residuals_m[i].norm() * 1e3,
            t.centring_m * 1e3,
            t.slip_m * 1e3,
            t.grip_force_n,
            t.settle_s
        );
    }
    for f in &r.sim.failures {
        let _ = writeln!(s, "  clasp {} FAILED ({}): {}", f.clasp, f.kind, f.message);
    }
    s.push('\n');
    s.push_str(&text_report(&r.calibration));
    s.push_str(&super::identification_text(&r.identification, &r.chains.0, &r.chains.1));
    let _ = writeln!(s, "\ntruth base_a_from_base_b:");
    s.push_str(&format_transform(&r.truth, "base_a", "base_b", "  "));
    let _ = writeln!(s, "errors against the truth:");
    for (m, res) in &r.per_method {
        match res {
            Ok((_, e)) => {
                let _ = writeln!(
                    s,
                    "  {:<8} translation {:>8.4} mm   rotation {:>8.5} deg",
                    m.name(),
                    e.translation_mm,
                    e.rotation_deg
                );
            }
            Err(e) => {
                let _ = writeln!(s, "  {:<8} refused: {e}", m.name());
            }
        }
    }
    if let Some(e) = r.misalignment_only {
        let _ = writeln!(
            s,
            "  from the true clasp points ({}; misalignment only, no model or sensor error): {:.4} mm, {:.5} deg",
            r.calibration.method, e.translation_mm, e.rotation_deg
        );
    }
    for (m, e) in &r.error_by_model {
        let _ = writeln!(
            s,
            "  model {m:<10} translation {:>8.4} mm   rotation {:>8.5} deg",
            e.translation_mm, e.rotation_deg
        );
    }
    if let Some(p) = &r.predicted {
        let (c, t) = (p.clasp_1sigma(), p.total_1sigma());
        let plan = match scene.plan.design.choice {
            crate::scene::ClaspChoice::Random => "random",
            crate::scene::ClaspChoice::Designed(c) => c.scene_name(),
        };
        let _ = writeln!(
            s,
            "  predicted for these {} clasps ({plan}; the plan's design model, 1-sigma rss): {:.4} mm, {:.5} deg from the clasps; {:.4} mm, {:.5} deg with the kinematic prior",
            r.sim.records.len(),
            c.translation_rss_mm,
            c.rotation_rss_deg,
            t.translation_rss_mm,
            t.rotation_rss_deg
        );
    }
    for (m, c) in &r.coordination {
        let _ = writeln!(
            s,
            "coordination error ({m}): both robots sent to {} held-out points, true TCPs apart by rms {:.4} mm, max {:.4} mm",
            c.points, c.rms_mm, c.max_mm
        );
    }
    let verdict = if r.within_tolerance { "PASS" } else { "FAIL" };
    let _ = writeln!(
        s,
        "{verdict}: {} error {:.4} mm / {:.5} deg (tolerance {} mm / {} deg)",
        r.calibration.method, r.error.translation_mm, r.error.rotation_deg, scene.tolerance_mm, scene.tolerance_deg
    );
    let _ = writeln!(
        s,
        "simulated {:.2} s in {} steps; wall time {:.2} s ({:.0} steps/s)",
        r.sim.sim_time_s,
        r.sim.steps,
        r.wall_s,
        r.sim.steps as f64 / r.wall_s.max(1e-9)
    );
    let n = r.sim.plans.len().max(1) as f64;
    let phases: Vec<String> = r
        .sim
        .phase_time_s
        .iter()
        .filter(|(_, t)| *t > 0.0)
        .map(|(p, t)| format!("{} {:.3}", p.name(), t / n))
        .collect();
    let _ = writeln!(s, "simulated s per clasp by phase: {}", phases.join(", "));
    s
}
