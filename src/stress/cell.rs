//! Campaigns over a cell of robots: each trial runs every pair in the testbed and calibrates
//! all bases at once ([`crate::run::run_cell`]); its record keeps every robot's error per
//! solution (joint, direct, chained), every loop check and every edge flag, and the summary
//! gives per-base and per-loop columns.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use super::FailedClasp;
use super::{Campaign, SolverError, TrialResult, TrialSpec};
use crate::run::run_cell;

/// Every solution a cell trial may hold, in the order the tables show them.
/// A cell trial's solutions, in report order.
pub const SOLUTIONS: [&str; 4] = ["joint", "direct", "chained", "identified"];
use crate::sim::NoObserver;

/// One loop check of a trial, as `trials.jsonl` stores it: the same fields as the cell report's
/// `LoopJson` today, kept apart because a stored trial must stay readable when the report's
/// JSON changes (and the report is built without the testbed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopTrial {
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

/// One pair of a trial.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PairTrial {
    /// `gripper/probe`.
    pub pair: String,
    /// Clasps read.
    pub clasps: usize,
    /// Clasps that failed, with the reason.
    pub failed_clasps: Vec<FailedClasp>,
    /// The pair's coordination error on held-out points (rms, mm), per model.
    pub coordination_mm: BTreeMap<String, f64>,
    /// Whether its edge check flagged it.
    pub flagged: bool,
}

/// What a cell trial adds to a [`TrialResult`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CellTrial {
    /// The reference robot.
    pub reference: String,
    /// Per robot (but the reference), per solution, the error against the truth.
    pub bases: BTreeMap<String, BTreeMap<String, SolverError>>,
    /// The loops of the cycle basis.
    pub loops: Vec<LoopTrial>,
    /// The pairs, in the cell's order.
    pub pairs: Vec<PairTrial>,
    /// The pair named as the likely wrong one, if any.
    pub suspect_edge: Option<String>,
    /// Every loop and edge check passed.
    pub consistent: bool,
}

/// Runs one trial of a cell campaign.
pub fn run_cell_trial(c: &Campaign, t: &TrialSpec, mut out: TrialResult) -> TrialResult {
    let cell = match c.load_cell(&super::trial_overrides(c, t)) {
        Ok(cell) => cell,
        Err(e) => {
            out.error = Some(e.to_string());
            return out;
        }
    };
    // one thread: the campaign runs its trials at once
    let r = match run_cell(cell, &[], None, &mut NoObserver, 1) {
        Ok(r) => r,
        Err(e) => {
            out.error = Some(e.to_string());
            return out;
        }
    };
    let name = |i: usize| r.cell.robots[i].name.clone();
    let mut bases: BTreeMap<String, BTreeMap<String, SolverError>> = BTreeMap::new();
    for s in r.solutions() {
        for (robot, e) in r.errors(s) {
            bases.entry(name(robot)).or_default().insert(s.to_string(), e);
        }
    }
    let c_ = &r.calibration;
    let loops = c_
        .loops
        .iter()
        .map(|l| LoopTrial {
            robots: l.robots.iter().map(|&i| name(i)).collect(),
            misclosure_mm: l.misclosure_mm,
            misclosure_deg: l.misclosure_deg,
            chi2: l.chi2,
            p: l.p,
            consistent: l.consistent,
        })
        .collect();
    let pairs: Vec<PairTrial> = r
        .pairs
        .iter()
        .enumerate()
        .map(|(k, (_, run))| PairTrial {
            pair: r.cell.pair_name(k),
            clasps: run.readings.clasps.len(),
            failed_clasps: run.sim.failures.iter().map(FailedClasp::of).collect(),
            coordination_mm: r.coordination[k].iter().map(|(m, e)| (m.to_string(), e.rms_mm)).collect(),
            flagged: c_.edges.iter().any(|e| e.edge == k && e.flagged)
                || r.identification.as_ref().is_some_and(|i| i.pair_checks[k].flagged),
        })
        .collect();
    out.clasps = r.pairs.iter().map(|(_, run)| run.sim.plans.len()).sum();
    out.failed_clasps = pairs
        .iter()
        .flat_map(|p| p.failed_clasps.iter().map(move |f| FailedClasp { pair: Some(p.pair.clone()), ..f.clone() }))
        .collect();
    out.within_tolerance = r.passed();
    let tol = &r.pairs[0].0;
    out.tolerance = Some((tol.tolerance_mm, tol.tolerance_deg));
    out.cell = Some(CellTrial {
        reference: name(c_.reference),
        bases,
        loops,
        suspect_edge: r.suspect().map(|(k, _)| r.cell.pair_name(k)),
        consistent: r.consistent(),
        pairs,
    });
    out
}
