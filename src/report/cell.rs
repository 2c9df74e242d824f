//! A cell's calibration as JSON (`calibrate --cell --json`) and as text: a table per base,
//! per loop and per edge.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use nalgebra::Isometry3;
use serde::Serialize;

use super::{CalibrationJson, TransformJson, calibration_json};
use crate::calib::CellCalibration;

/// One base of the joint solution.
#[derive(Debug, Clone, Serialize)]
pub struct CellBaseJson {
    /// `reference_from_base`.
    pub reference_from_base: TransformJson,
    /// 1-sigma of the translation (mm) and rotation (deg) about the reference's axes.
    pub translation_mm_1sigma: [f64; 3],
    /// See `translation_mm_1sigma`.
    pub rotation_deg_1sigma: [f64; 3],
    /// The 6x6 covariance (`omega` rad, `dt` m; reference frame), row-major.
    pub covariance: Vec<Vec<f64>>,
}

/// One loop check (a stress trial's record too).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct LoopJson {
    /// Robots around the loop.
    pub robots: Vec<String>,
    /// Misclosure translation (mm).
    pub misclosure_mm: f64,
    /// Misclosure rotation (deg).
    pub misclosure_deg: f64,
    /// Chi-square statistic, 6 dof.
    pub chi2: f64,
    /// Its p-value.
    pub p: f64,
    /// Whether the loop closes within its uncertainty.
    pub consistent: bool,
}

/// One edge check.
#[derive(Debug, Clone, Serialize)]
pub struct EdgeJson {
    /// Gripper robot.
    pub gripper: String,
    /// Probe robot.
    pub probe: String,
    /// Clasps.
    pub clasps: usize,
    /// Statistic.
    pub chi2: f64,
    /// Its degrees of freedom.
    pub dof: f64,
    /// Its p-value.
    pub p: f64,
    /// Flagged.
    pub flagged: bool,
    /// RMS residual after the joint fit (mm).
    pub rms_residual_mm: f64,
}

/// A pair of robots, by name.
#[derive(Debug, Clone, Serialize)]
pub struct PairNameJson {
    /// Gripper robot.
    pub gripper: String,
    /// Probe robot.
    pub probe: String,
}

/// The whole cell.
#[derive(Debug, Clone, Serialize)]
pub struct CellJson {
    /// The reference robot.
    pub reference: String,
    /// The joint solution per robot.
    pub bases: BTreeMap<String, CellBaseJson>,
    /// Direct (the pair with the reference) and chained results per robot, where they exist.
    pub direct: BTreeMap<String, TransformJson>,
    /// See `direct`.
    pub chained: BTreeMap<String, TransformJson>,
    /// The joint covariance of all bases but the reference's, in `covariance_robots` order.
    pub joint_covariance: Vec<Vec<f64>>,
    /// Robot order of `joint_covariance` (6 rows each).
    pub covariance_robots: Vec<String>,
    /// Loop checks.
    pub loops: Vec<LoopJson>,
    /// Edge checks.
    pub edges: Vec<EdgeJson>,
    /// The edge most likely wrong: when a check fails and leaving out that pair alone lets the rest agree.
    pub suspect_edge: Option<PairNameJson>,
    /// Every edge whose removal lets the rest agree.
    pub suspect_candidates: Vec<PairNameJson>,
    /// Every pair's own calibration (`probe_from_gripper`), `gripper/probe` keyed.
    pub pairwise: BTreeMap<String, CalibrationJson>,
    /// Whether every check passed.
    pub consistent: bool,
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows()).map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect()).collect()
}

fn pair_name(c: &CellCalibration, edge: usize, grippers: &[(usize, usize)]) -> PairNameJson {
    let (g, p) = grippers[edge];
    PairNameJson { gripper: c.robots[g].clone(), probe: c.robots[p].clone() }
}

/// The JSON of a cell calibration; `pairs` are the edges' (gripper, probe) indices.
pub fn cell_json(c: &CellCalibration, pairs: &[(usize, usize)]) -> CellJson {
    let name = |r: usize| c.robots[r].clone();
    let mut bases = BTreeMap::new();
    let (mut direct, mut chained) = (BTreeMap::new(), BTreeMap::new());
    for (r, b) in c.bases.iter().enumerate() {
        let cov = nalgebra::DMatrix::from_fn(6, 6, |i, j| b.covariance[(i, j)]);
        bases.insert(
            name(r),
            CellBaseJson {
                reference_from_base: TransformJson::from(&b.reference_from_base),
                translation_mm_1sigma: std::array::from_fn(|k| b.covariance[(k + 3, k + 3)].max(0.0).sqrt() * 1e3),
                rotation_deg_1sigma: std::array::from_fn(|k| b.covariance[(k, k)].max(0.0).sqrt().to_degrees()),
                covariance: rows(&cov),
            },
        );
        if r != c.reference {
            if let Some(x) = &c.direct[r] {
                direct.insert(name(r), TransformJson::from(x));
            }
            if let Some(x) = &c.chained[r] {
                chained.insert(name(r), TransformJson::from(x));
            }
        }
    }
    let pairwise = c
        .pairwise
        .iter()
        .enumerate()
        .map(|(e, cal)| (format!("{}/{}", name(pairs[e].0), name(pairs[e].1)), calibration_json(cal)))
        .collect();
    CellJson {
        reference: name(c.reference),
        bases,
        direct,
        chained,
        joint_covariance: rows(&c.joint_covariance),
        covariance_robots: (0..c.robots.len()).filter(|&r| r != c.reference).map(name).collect(),
        loops: c
            .loops
            .iter()
            .map(|l| LoopJson {
                robots: l.robots.iter().map(|&r| name(r)).collect(),
                misclosure_mm: l.misclosure_mm,
                misclosure_deg: l.misclosure_deg,
                chi2: l.chi2,
                p: l.p,
                consistent: l.consistent,
            })
            .collect(),
        edges: c
            .edges
            .iter()
            .map(|e| EdgeJson {
                gripper: name(pairs[e.edge].0),
                probe: name(pairs[e.edge].1),
                clasps: e.clasps,
                chi2: e.chi2,
                dof: e.dof,
                p: e.p,
                flagged: e.flagged,
                rms_residual_mm: e.rms_residual_m * 1e3,
            })
            .collect(),
        suspect_edge: c.suspect_edge.map(|e| pair_name(c, e, pairs)),
        suspect_candidates: c.suspect_candidates.iter().map(|&e| pair_name(c, e, pairs)).collect(),
        pairwise,
        consistent: c.consistent(),
    }
}

/// The text report of a cell calibration.
pub fn cell_text(c: &CellCalibration, pairs: &[(usize, usize)]) -> String {
    let name = |r: usize| c.robots[r].as_str();
    let mut s = String::new();
    let _ = writeln!(
        s,
        "cell of {} robots, {} pairs, reference `{}`: joint solution over all bases ({} iterations)",
        c.robots.len(),
        pairs.len(),
        name(c.reference),
        c.iterations
    );
    let _ = writeln!(s, "\nbases (reference_from_base; 1-sigma from the joint covariance):");
    let _ = writeln!(
        s,
        "  {:<12} {:>10} {:>10} {:>10}   {:>9} {:>9} {:>9}   {:>8} {:>8}",
        "robot", "x mm", "y mm", "z mm", "roll deg", "pitch deg", "yaw deg", "1s mm", "1s deg"
    );
    for (r, b) in c.bases.iter().enumerate() {
        let t = b.reference_from_base.translation.vector * 1e3;
        let rpy = crate::calib::forms::rpy_rad(&b.reference_from_base).map(f64::to_degrees);
        let st = (3..6).map(|k| b.covariance[(k, k)].max(0.0)).sum::<f64>().sqrt() * 1e3;
        let sr = (0..3).map(|k| b.covariance[(k, k)].max(0.0)).sum::<f64>().sqrt().to_degrees();
        let _ = writeln!(
            s,
            "  {:<12} {:>10.3} {:>10.3} {:>10.3}   {:>9.4} {:>9.4} {:>9.4}   {:>8.4} {:>8.5}",
            name(r),
            t.x,
            t.y,
            t.z,
            rpy[0],
            rpy[1],
            rpy[2],
            st,
            sr
        );
    }
    let _ = writeln!(s, "\nagainst the joint solution (translation mm, rotation deg):");
    for r in (0..c.robots.len()).filter(|&r| r != c.reference) {
        let d = |x: &Option<Isometry3<f64>>| match x {
            Some(x) => {
                let e = c.bases[r].reference_from_base.inverse() * x;
                format!("{:.4} mm {:.5} deg", e.translation.vector.norm() * 1e3, e.rotation.angle().to_degrees())
            }
            None => "-".into(),
        };
        let _ = writeln!(s, "  {:<12} direct {:<26} chained {}", name(r), d(&c.direct[r]), d(&c.chained[r]));
    }
    let _ = writeln!(s, "\nloops (pairwise results composed around each loop of the cycle basis):");
    if c.loops.is_empty() {
        let _ = writeln!(s, "  none: the clasp graph is a tree, and nothing checks one pair against another");
    }
    for l in &c.loops {
        let robots: Vec<&str> = l.robots.iter().map(|&r| name(r)).collect();
        let _ = writeln!(
            s,
            "  {:<30} misclosure {:.4} mm {:.5} deg  chi2 {:>9.2} (6 dof)  p {:.3e}  {}",
            robots.join(" > "),
            l.misclosure_mm,
            l.misclosure_deg,
            l.chi2,
            l.p,
            if l.consistent { "consistent" } else { "INCONSISTENT" }
        );
    }
    let _ = writeln!(s, "\nedges (residuals after the joint fit, each against the others):");
    for e in &c.edges {
        let (g, p) = pairs[e.edge];
        let _ = writeln!(
            s,
            "  {:<24} {:>3} clasps  rms {:.4} mm  chi2 {:>9.2} on {:>6.2} dof  p {:.3e}  {}",
            format!("{} grips {}", name(g), name(p)),
            e.clasps,
            e.rms_residual_m * 1e3,
            e.chi2,
            e.dof,
            e.p,
            if e.flagged { "FLAGGED" } else { "ok" }
        );
    }
    let pair = |k: usize| format!("{} grips {}", name(pairs[k].0), name(pairs[k].1));
    match (c.suspect_edge, c.suspect_candidates.as_slice()) {
        (Some(e), _) => {
            let _ = writeln!(
                s,
                "\nsuspect: {} (leaving it out, and no other pair, lets the rest agree); check that pair's TCPs and readings",
                pair(e)
            );
        }
        (None, []) if !c.consistent() => {
            let _ = writeln!(
                s,
                "\nsuspect: none: leaving out any one pair does not let the rest agree (more than one is wrong, or \
                 the robots' kinematic errors exceed the clasp noise)"
            );
        }
        (None, many) if !many.is_empty() => {
            let list: Vec<String> = many.iter().map(|&k| pair(k)).collect();
            let _ = writeln!(
                s,
                "\nsuspect: cannot tell: leaving out any of {} lets the rest agree, and their residuals do not single \
                 one out (a wrong TCP shows in its pair's residuals; the robots' kinematic errors beyond the stated prior \
                 (or without one) show in every loop)",
                list.join(", ")
            );
        }
        _ => {
            let _ = writeln!(s, "\nevery loop closes and every edge fits: no pair is suspect");
        }
    }
    s
}

/// The identification across the pairs as JSON: per robot its estimated and held parameters.
pub fn cell_identification_json(
    cell: &crate::scene::cell::Cell,
    id: &crate::cell::CellIdentification,
) -> serde_json::Value {
    let mut robots = serde_json::Map::new();
    for (r, robot) in cell.robots.iter().enumerate() {
        let est: Vec<serde_json::Value> = id
            .estimated
            .iter()
            .filter(|p| p.robot == r)
            .map(|p| {
                let (v, s, unit) = param_value(p);
                serde_json::json!({"joint": p.joint, "kind": kind_name(p.kind), "value": v, "sigma": s, "unit": unit})
            })
            .collect();
        let held: Vec<serde_json::Value> = id
            .held
            .iter()
            .filter(|p| p.robot == r)
            .map(|p| serde_json::json!({"joint": p.joint, "kind": kind_name(p.kind)}))
            .collect();
        robots.insert(robot.name.clone(), serde_json::json!({"estimated": est, "held": held}));
    }
    let pairs: Vec<serde_json::Value> = id
        .pair_checks
        .iter()
        .enumerate()
        .map(|(k, c)| {
            serde_json::json!({"pair": cell.pair_name(k), "clasps": c.clasps, "rms_mm": id.pair_rms_m[k] * 1e3, "f": c.f,
                   "dof": c.dof, "dof_others": c.dof_others, "p": c.p, "flagged": c.flagged})
        })
        .collect();
    serde_json::json!({
        "robots": robots,
        "pairs": pairs,
        "suspect_edge": id.suspect_pair.map(|k| cell.pair_name(k)),
        "residual_scale_mm": id.scale_m * 1e3,
        "pair_rms_mm": id.pair_rms_m.iter().map(|v| v * 1e3).collect::<Vec<_>>(),
        "passes": id.passes,
    })
}

fn kind_name(k: crate::calib::ParamKind) -> &'static str {
    match k {
        crate::calib::ParamKind::ZeroOffset => "joint-offset",
        crate::calib::ParamKind::LinkLength => "link-length",
        crate::calib::ParamKind::Compliance => "joint-compliance",
    }
}

/// A parameter's value and 1-sigma in the units a report shows (deg, mm).
fn param_value(p: &crate::cell::CellParam) -> (f64, f64, &'static str) {
    match p.kind {
        crate::calib::ParamKind::ZeroOffset => (p.value.to_degrees(), p.sigma.to_degrees(), "deg"),
        _ => (p.value * 1e3, p.sigma * 1e3, "mm"),
    }
}

/// The identification across the pairs as text: a table per robot.
pub fn cell_identification_text(cell: &crate::scene::cell::Cell, id: &crate::cell::CellIdentification) -> String {
    use std::fmt::Write as _;
    let mut s = format!(
        "identification across the pairs: {} parameters estimated, {} held; residual scale {:.4} mm (per axis), {} passes\n",
        id.estimated.len(),
        id.held.len(),
        id.scale_m * 1e3,
        id.passes
    );
    for (r, robot) in cell.robots.iter().enumerate() {
        let est: Vec<String> = id
            .estimated
            .iter()
            .filter(|p| p.robot == r)
            .map(|p| {
                let (v, sg, unit) = param_value(p);
                format!("{} {} {v:+.4} +- {sg:.4} {unit}", p.joint, kind_name(p.kind))
            })
            .collect();
        let held: Vec<String> =
            id.held.iter().filter(|p| p.robot == r).map(|p| format!("{} {}", p.joint, kind_name(p.kind))).collect();
        let _ = writeln!(s, "  {}:", robot.name);
        for e in est {
            let _ = writeln!(s, "    {e}");
        }
        if !held.is_empty() {
            let _ = writeln!(
                s,
                "    held (the bases absorb them, or these clasps do not tell them apart): {}",
                held.join(", ")
            );
        }
    }
    let _ = writeln!(s, "  pairs after the identification (each against the others, one scale for all):");
    for (k, c) in id.pair_checks.iter().enumerate() {
        let _ = writeln!(
            s,
            "    {:<16} {:>3} clasps  rms {:.4} mm  F {:>8.2} on {:.1} / {:.1} dof  p {:.3e}  {}",
            cell.pair_name(k),
            c.clasps,
            id.pair_rms_m[k] * 1e3,
            c.f,
            c.dof,
            c.dof_others,
            c.p,
            if c.flagged { "FLAGGED" } else { "ok" }
        );
    }
    match id.suspect_pair {
        Some(k) => {
            let _ = writeln!(
                s,
                "  suspect: pair {} (its residuals alone stand out once the kinematics are identified)",
                cell.pair_name(k)
            );
        }
        None if id.pair_checks.iter().any(|c| c.flagged) => {
            let _ = writeln!(s, "  suspect: cannot tell: more than one pair stands out");
        }
        None => {}
    }
    s
}
