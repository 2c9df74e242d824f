//! What `handclasp plan` prints and writes: the report, the plan CSV an operator teaches
//! from, and the JSON.

use std::path::Path;

use serde::Serialize;

use crate::kinematics::RobotModel;
use crate::plan::{Criterion, Design, PoolStats, Sigma};

/// A designed plan and what it was made from, for its report.
pub struct PlanReport<'a> {
    /// The scene's name.
    pub scene: &'a str,
    /// The criterion.
    pub criterion: Criterion,
    /// The design.
    pub design: &'a Design,
    /// Clasps already made (`--after`).
    pub made: usize,
    /// Where they were read from.
    pub after: Option<&'a Path>,
    /// Wall time of the candidates (s).
    pub elapsed_s: f64,
    /// The `--until` target (translation mm, rotation deg).
    pub until: Option<(f64, f64)>,
}

/// The plan's report: the candidates' tally, the model, the planned clasps and the predicted
/// 1-sigma, and whether an `--until` target was met (`None` without one).
pub fn plan_text(r: &PlanReport) -> (String, Option<bool>) {
    let (design, made) = (r.design, r.made);
    let mut text = String::new();
    let s = &design.pool;
    text += &format!(
        "scene: {}   criterion: {}   candidates: {} drawn, {} unreachable with margins, {} too near A on B's moves, {} kept ({:.1} s)\n",
        r.scene, r.criterion, s.drawn, s.unreachable, s.collision, s.kept, r.elapsed_s
    );
    if !s.unreachable_by.is_empty() {
        let why: Vec<String> = s.unreachable_by.iter().map(|(w, n)| format!("{n} {w}")).collect();
        text += &format!("unreachable: {}\n", why.join("; "));
    }
    if s.replaced > 0 {
        text += &format!("{} chosen clasps replaced: A's move to them came within the clearance\n", s.replaced);
    }
    text += &format!(
        "model: base transform{}{}\n",
        if design.estimated.is_empty() { "" } else { " + " },
        if design.estimated.is_empty() {
            String::new()
        } else {
            format!("{} kinematic parameters", design.estimated.len())
        }
    );
    if made > 0 {
        text += &format!(
            "clasps already made: {} (from {})\n",
            made,
            r.after.map_or(String::new(), |p| p.display().to_string())
        );
    }
    text += &format!("planned clasps: {}\n", design.plans.len());
    text += "  clasp      x_m      y_m      z_m\n";
    for p in &design.plans {
        let t = p.target_in_a;
        text += &format!("  {:>5} {:>8.4} {:>8.4} {:>8.4}\n", p.id, t.x, t.y, t.z);
    }
    text += &format!("predicted 1-sigma of the base transform with {} clasps:\n", made + design.plans.len());
    let noise = design.prediction.noise_1sigma();
    let clasp = design.prediction.clasp_1sigma();
    let total = design.prediction.total_1sigma();
    text += &sigma_line("clasp noise (CRB)", &noise);
    text += &sigma_line("+ clasp offset", &clasp);
    text += &sigma_line("+ kinematic prior", &total);
    text += "  (noise: the random misalignment and the encoders; offset: a constant offset of the clasp centre, clasps.clasp_offset_sigma_mm;\n   kinematic prior: the errors the [calibration] prior states of the parameters not estimated)\n";
    let mut met = None;
    if let Some((t, rot)) = r.until {
        let needed = (design.target_met == Some(true)).then(|| made + design.plans.len());
        text += &format!("target {t} mm, {rot} deg: ");
        match needed {
            Some(n) => text += &format!("met with {n} clasps ({} planned)\n", design.plans.len()),
            None => {
                text += &format!("not met with {} clasps (the most --count allows)\n", made + design.plans.len());
            }
        }
        met = Some(design.target_met == Some(true));
    }
    (text, met)
}

/// The plan as `plan --json` writes it.
pub fn plan_json<'a>(r: &PlanReport<'a>) -> PlanJson<'a> {
    let design = r.design;
    let until = r.until.map(|(t, rot)| {
        let met = design.target_met == Some(true);
        UntilJson {
            translation_mm: t,
            rotation_deg: rot,
            met,
            clasps_needed: met.then(|| r.made + design.plans.len()),
            progression: design.progression.clone(),
        }
    });
    PlanJson {
        scene: r.scene,
        criterion: r.criterion,
        estimated: &design.estimated,
        candidates: design.pool.clone(),
        clasps_made: r.made,
        clasps: design
            .plans
            .iter()
            .map(|p| ClaspJson {
                clasp: p.id.clone(),
                point_in_a_m: [p.target_in_a.x, p.target_in_a.y, p.target_in_a.z],
                q_a: p.q_a.clone(),
                q_b: p.q_b_clasp().to_vec(),
            })
            .collect(),
        predicted_noise_1sigma: design.prediction.noise_1sigma(),
        predicted_clasp_1sigma: design.prediction.clasp_1sigma(),
        predicted_1sigma: design.prediction.total_1sigma(),
        until,
    }
}

/// `plan --json`.
#[derive(Serialize)]
pub struct PlanJson<'a> {
    /// `scene`.
    pub scene: &'a str,
    /// `criterion`.
    pub criterion: Criterion,
    /// `estimated`.
    pub estimated: &'a [String],
    /// `candidates`.
    pub candidates: PoolStats,
    /// `clasps_made`.
    pub clasps_made: usize,
    /// `clasps`.
    pub clasps: Vec<ClaspJson>,
    /// `predicted_noise_1sigma`.
    pub predicted_noise_1sigma: Sigma,
    /// `predicted_clasp_1sigma`.
    pub predicted_clasp_1sigma: Sigma,
    /// `predicted_1sigma`.
    pub predicted_1sigma: Sigma,
    /// `until`.
    pub until: Option<UntilJson>,
}

/// The `--until` target and how it went.
#[derive(Serialize)]
pub struct UntilJson {
    /// `translation_mm`.
    pub translation_mm: f64,
    /// `rotation_deg`.
    pub rotation_deg: f64,
    /// `met`.
    pub met: bool,
    /// `clasps_needed`.
    pub clasps_needed: Option<usize>,
    /// `progression`.
    pub progression: Vec<(usize, Sigma)>,
}

/// One planned clasp.
#[derive(Serialize)]
pub struct ClaspJson {
    /// `clasp`.
    pub clasp: String,
    /// `point_in_a_m`.
    pub point_in_a_m: [f64; 3],
    /// `q_a`.
    pub q_a: Vec<f64>,
    /// `q_b`.
    pub q_b: Vec<f64>,
}

/// One line of a predicted 1-sigma: its root sum of squares and per axis.
pub fn sigma_line(label: &str, s: &Sigma) -> String {
    format!(
        "  {label:<20} translation {:.4} mm (x {:.4}, y {:.4}, z {:.4})   rotation {:.5} deg (x {:.5}, y {:.5}, z {:.5})\n",
        s.translation_rss_mm,
        s.translation_mm[0],
        s.translation_mm[1],
        s.translation_mm[2],
        s.rotation_rss_deg,
        s.rotation_deg[0],
        s.rotation_deg[1],
        s.rotation_deg[2]
    )
}

/// The plan CSV: `clasp, a.<joint>..., b.<joint>..., x_m, y_m, z_m`; B's joints at the clasp
/// (the end of its approach).
pub fn plan_csv(design: &Design, a: &RobotModel, b: &RobotModel) -> String {
    let mut out = String::from("clasp");
    for j in a.chain.joints() {
        out += &format!(",a.{}", j.name);
    }
    for j in b.chain.joints() {
        out += &format!(",b.{}", j.name);
    }
    out += ",x_m,y_m,z_m\n";
    for p in &design.plans {
        out += &p.id;
        let qb = p.q_b_clasp();
        for v in p.q_a.iter().chain(qb) {
            out += &format!(",{v}");
        }
        let t = p.target_in_a;
        out += &format!(",{},{},{}\n", t.x, t.y, t.z);
    }
    out
}
