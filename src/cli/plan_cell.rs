//! `handclasp plan CELL`: a cell's clasps designed pair by pair.
//!
//! Each pair's clasps are chosen for that pair's own base transform (its criterion, its box,
//! its candidates, the other robots standing at their homes as obstacles), not jointly over all
//! bases: the joint fit then takes every pair's clasps as they come. The plan CSV is in the
//! cell's readings format (`clasp,pair,<robot>.<joint>...`): the targets to teach, and the
//! readings taken at them come back the same way.

use std::io::IsTerminal as _;
use std::process::ExitCode;

use anyhow::Context as _;

use super::plan::PlanArgs;
use crate::data::{CellReading, write_cell_readings};
use crate::plan::{Criterion, DesignSettings, design_clasps};
use crate::report::{PairPlanReport, cell_plan_header, cell_plan_json, pair_plan_json, pair_plan_text};
use crate::scene::cell::pair_scene;
use crate::scene::{ClaspChoice, ClaspTargets};

pub(crate) fn run(args: &PlanArgs) -> anyhow::Result<ExitCode> {
    if args.after.is_some() {
        anyhow::bail!(
            "{}: --after is not built for cells yet (plan the pair's two-robot scene with the pair's readings)",
            args.scene.display()
        );
    }
    let mut overrides = Vec::new();
    if let Some(seed) = args.seed {
        overrides.push(("seed".to_string(), seed.to_string()));
    }
    overrides.extend(args.set.iter().cloned());
    let cell = super::load_cell(&args.scene, &overrides)?;
    let until = args.until.as_deref().map(super::plan::parse_until).transpose()?;
    let terminal = std::io::stderr().is_terminal();
    let mut text = cell_plan_header(&cell.name, cell.robots.len(), cell.pairs.len());
    let mut readings = vec![];
    let mut pairs_json = vec![];
    let mut code = ExitCode::SUCCESS;
    for k in 0..cell.pairs.len() {
        let mut scene = pair_scene(&cell, k)?;
        crate::geometry::packages::prepend(&mut scene.packages, &args.package_path).map_err(anyhow::Error::msg)?;
        let ClaspTargets::Generated { count: scene_count, .. } = &scene.clasps else {
            anyhow::bail!("{}: pair {}: the plan chooses clasps in a box", args.scene.display(), cell.pair_name(k));
        };
        let criterion = args.criterion.unwrap_or(match scene.design.choice {
            ClaspChoice::Designed(c) => c,
            ClaspChoice::Random => Criterion::D,
        });
        let count = args.count.unwrap_or(if until.is_some() { 40 } else { *scene_count });
        super::plan::check_count(count)?;
        let plan_settings = scene.plan_settings();
        let mut settings = DesignSettings::from_settings(&plan_settings, criterion, count);
        if let Some(m) = args.candidates {
            super::plan::check_candidates(m)?;
            settings.candidates = m;
        }
        if let Some(set) = args.identify {
            settings.identify = set;
        }
        settings.until = until;
        let (a, b) = (scene.a.model()?, scene.b.model()?);
        let pair = cell.pair_name(k);
        let started = std::time::Instant::now();
        let mut progress = |done: usize, total: usize| {
            if terminal {
                eprint!("\rpair {pair}: candidates {done}/{total}");
            }
        };
        let design = design_clasps(&a, &b, &plan_settings, &settings, &[], &mut progress)
            .map_err(|e| scene.plan_error(e))
            .with_context(|| format!("pair {pair}"))?;
        if terminal {
            eprintln!();
        }
        let report = PairPlanReport {
            pair: &pair,
            gripper: &cell.robots[cell.pairs[k].gripper].name,
            probe: &cell.robots[cell.pairs[k].probe].name,
            criterion,
            design: &design,
            seconds: started.elapsed().as_secs_f64(),
            until,
        };
        text += &pair_plan_text(&report);
        if report.target_met() == Some(false) {
            code = ExitCode::from(super::EXIT_TOLERANCE);
        }
        pairs_json.push(pair_plan_json(&report));
        for p in &design.plans {
            readings.push(CellReading {
                id: report.clasp_id(&p.id),
                line: 0,
                pair: k,
                q_gripper: p.q_b_clasp().to_vec(),
                q_probe: p.q_a.clone(),
            });
        }
    }
    let csv = write_cell_readings(&readings, &crate::cell::columns(&cell), &crate::cell::pair_indices(&cell));
    let json_text = match &args.json {
        Some(j) => Some(crate::output::json_text(j, &cell_plan_json(&cell.name, pairs_json))?),
        None => None,
    };
    for p in std::iter::once(&args.out).chain(args.json.as_ref()) {
        if let Some(dir) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
    }
    crate::output::write_atomic(&args.out, csv)?;
    text += &format!("\nwrote {} (the cell's readings format)", args.out.display());
    if let (Some(j), Some(t)) = (&args.json, json_text) {
        crate::output::write_atomic(j, t)?;
        text += &format!(", {}", j.display());
    }
    outln!("{text}");
    Ok(code)
}
