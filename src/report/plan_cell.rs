//! `handclasp plan CELL`'s report: the header, each pair's designed clasps and predicted
//! 1-sigma (text), and the plan's JSON.

use serde_json::{Value, json};

use super::sigma_line;
use crate::plan::{Criterion, Design};

/// One pair's designed plan, as the report shows it.
pub struct PairPlanReport<'a> {
    /// `gripper/probe`.
    pub pair: &'a str,
    /// The gripper robot's name.
    pub gripper: &'a str,
    /// The probe robot's name.
    pub probe: &'a str,
    /// The design criterion.
    pub criterion: Criterion,
    /// The design.
    pub design: &'a Design,
    /// Wall time of the design (s).
    pub seconds: f64,
    /// The `--until` target (mm, deg), if any.
    pub until: Option<(f64, f64)>,
}

impl PairPlanReport<'_> {
    /// A clasp's id in the cell's readings (`gripper-probe-ID`).
    pub fn clasp_id(&self, id: &str) -> String {
        format!("{}-{id}", self.pair.replace('/', "-"))
    }

    /// Whether the `--until` target was met (`None` without one).
    pub fn target_met(&self) -> Option<bool> {
        self.until.map(|_| self.design.target_met == Some(true))
    }
}

/// The report's first line.
pub fn cell_plan_header(cell: &str, robots: usize, pairs: usize) -> String {
    format!("cell: {cell}   {robots} robots, {pairs} pairs; each pair's clasps designed for its own base transform\n")
}

/// One pair's part of the report.
pub fn pair_plan_text(p: &PairPlanReport) -> String {
    let (design, s) = (p.design, &p.design.pool);
    let mut text = format!(
        "\npair {} ({} grips {}): criterion {}; candidates {} drawn, {} unreachable with margins, {} too near on the \
         moves, {} kept ({:.1} s)\n",
        p.pair, p.gripper, p.probe, p.criterion, s.drawn, s.unreachable, s.collision, s.kept, p.seconds
    );
    text += &format!("planned clasps: {} (points in {}'s base, m)\n", design.plans.len(), p.probe);
    let prefix = p.pair.replace('/', "-");
    for c in &design.plans {
        let t = c.target_in_a;
        text += &format!("  {prefix}-{:<5} {:>8.4} {:>8.4} {:>8.4}\n", c.id, t.x, t.y, t.z);
    }
    let pr = &design.prediction;
    text += &format!("predicted 1-sigma of the pair's base transform with {} clasps:\n", design.plans.len());
    text += &sigma_line("clasp noise (CRB)", &pr.noise_1sigma());
    text += &sigma_line("+ clasp offset", &pr.clasp_1sigma());
    text += &sigma_line("+ kinematic prior", &pr.total_1sigma());
    if let (Some((t, r)), Some(met)) = (p.until, p.target_met()) {
        text += &format!(
            "target {t} mm, {r} deg: {}\n",
            if met { format!("met with {} clasps", design.plans.len()) } else { "not met".into() }
        );
    }
    text
}

/// One pair's entry of the plan's JSON.
pub fn pair_plan_json(p: &PairPlanReport) -> Value {
    let (design, pr) = (p.design, &p.design.prediction);
    json!({
        "pair": p.pair,
        "criterion": p.criterion,
        "estimated": design.estimated,
        "candidates": design.pool,
        "clasps": design.plans.iter().map(|c| json!({
            "clasp": p.clasp_id(&c.id),
            "point_in_probe_base_m": [c.target_in_a.x, c.target_in_a.y, c.target_in_a.z],
            "q_probe": c.q_a,
            "q_gripper": c.q_b_clasp(),
        })).collect::<Vec<_>>(),
        "predicted_noise_1sigma": pr.noise_1sigma(),
        "predicted_clasp_1sigma": pr.clasp_1sigma(),
        "predicted_1sigma": pr.total_1sigma(),
        "until_met": p.target_met(),
    })
}

/// The plan's JSON: the cell and its pairs' entries.
pub fn cell_plan_json(cell: &str, pairs: Vec<Value>) -> Value {
    json!({"cell": cell, "design": "per pair", "pairs": pairs})
}
