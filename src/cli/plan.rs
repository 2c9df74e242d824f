//! `handclasp plan`: choose the clasps before the robots move, and predict the accuracy.

use std::io::{IsTerminal as _, Write as _};
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;

use super::load_scene;
use crate::calib::ParamSet;
use crate::data::read_readings;
use crate::kinematics::RobotModel;
use crate::plan::{Criterion, DesignSettings, design_clasps};
use crate::report::{PlanReport, plan_csv, plan_json, plan_text};
use crate::scene::{ClaspChoice, ClaspTargets};

/// Plan clasps: candidates both robots reach without collision, the best N by a design
/// criterion, the predicted 1-sigma, and a CSV of joint targets an operator can teach from.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  handclasp plan scenes/default.toml --out out/plan.csv
  handclasp plan scenes/default.toml --criterion a --count 8 --out out/plan.csv --json out/plan.json
  handclasp plan scenes/default.toml --until 0.05,0.005 --out out/plan.csv
  handclasp plan scenes/default.toml --after out/default/readings.csv --count 4 --out out/next.csv
  handclasp plan scenes/three_robots.toml --out out/cell_plan.csv      (a cell: each pair designed)")]
pub struct PlanArgs {
    /// Scene file (robots, box, margins, tolerances, prior).
    #[arg(default_value = "scenes/default.toml")]
    pub scene: PathBuf,
    /// Clasps to plan (default: the scene's `clasps.count`; with --until, the most to add).
    #[arg(long)]
    pub count: Option<usize>,
    /// Criterion: d, a, e or o4 (default: the scene's `clasps.plan` if designed, else d).
    #[arg(long, value_parser = |s: &str| s.parse::<Criterion>())]
    pub criterion: Option<Criterion>,
    /// Candidates to draw (default: the scene's `clasps.plan_candidates`).
    #[arg(long)]
    pub candidates: Option<usize>,
    /// Parameters the calibration will estimate beside the base (joint-offsets, link-lengths,
    /// joint-compliance, comma-separated, or none; default: the scene's `calibration.identify`).
    #[arg(long, value_parser = |s: &str| s.parse::<ParamSet>())]
    pub identify: Option<ParamSet>,
    /// Add clasps until the predicted 1-sigma (root sums of squares, with the prior's model
    /// error) is within TRANS_MM and ROT_DEG.
    #[arg(long, value_name = "TRANS_MM,ROT_DEG")]
    pub until: Option<String>,
    /// Clasps already made (readings CSV): plan the next ones given these.
    #[arg(long, value_name = "READINGS.csv")]
    pub after: Option<PathBuf>,
    /// Override the scene's seed (the candidates' draw).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a scene value by its dotted key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = crate::scene::parse_override)]
    pub set: Vec<(String, String)>,
    /// A folder where `package://` mesh URIs are found, before the scene's `package_paths`
    /// and the environment's AMENT_PREFIX_PATH and ROS_PACKAGE_PATH (repeatable).
    #[arg(long, value_name = "DIR")]
    pub package_path: Vec<std::path::PathBuf>,
    /// The plan: one row per clasp, both robots' joint targets and the clasp point in base A.
    #[arg(long, value_name = "PLAN.csv")]
    pub out: PathBuf,
    /// The plan and its prediction as JSON.
    #[arg(long, value_name = "PLAN.json")]
    pub json: Option<PathBuf>,
}

pub(crate) fn parse_until(s: &str) -> anyhow::Result<(f64, f64)> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || anyhow::anyhow!("--until {s}: expected TRANS_MM,ROT_DEG (two positive numbers)");
    if parts.len() != 2 {
        return Err(bad());
    }
    let t: f64 = parts[0].parse().map_err(|_| bad())?;
    let r: f64 = parts[1].parse().map_err(|_| bad())?;
    if !(t.is_finite() && t > 0.0 && r.is_finite() && r > 0.0) {
        return Err(bad());
    }
    Ok((t, r))
}

/// `--count` within bounds.
pub(crate) fn check_count(count: usize) -> anyhow::Result<()> {
    if count == 0 {
        anyhow::bail!("--count 0: plan at least one clasp");
    }
    if count > crate::scene::MAX_CLASPS {
        anyhow::bail!("--count {count}: at most {} clasps (a real cell makes tens)", crate::scene::MAX_CLASPS);
    }
    Ok(())
}

/// `--candidates` within bounds.
pub(crate) fn check_candidates(m: usize) -> anyhow::Result<()> {
    if m == 0 {
        anyhow::bail!("--candidates 0: draw at least one");
    }
    if m > crate::scene::MAX_PLAN_CANDIDATES {
        anyhow::bail!(
            "--candidates {m}: at most {} (each candidate is an IK solve and collision checks; the designs \
             converge from a few thousand)",
            crate::scene::MAX_PLAN_CANDIDATES
        );
    }
    Ok(())
}

pub(crate) fn run(args: &PlanArgs) -> anyhow::Result<ExitCode> {
    let mut overrides = Vec::new();
    if let Some(seed) = args.seed {
        overrides.push(("seed".to_string(), seed.to_string()));
    }
    overrides.extend(args.set.iter().cloned());
    let mut scene = load_scene(&args.scene, &overrides)?;
    crate::geometry::packages::prepend(&mut scene.packages, &args.package_path).map_err(anyhow::Error::msg)?;
    let ClaspTargets::Generated { count: scene_count, .. } = &scene.clasps else {
        anyhow::bail!("{}: the plan chooses clasps in a box: the scene gives `clasps.targets_m`", args.scene.display());
    };
    let until = args.until.as_deref().map(parse_until).transpose()?;
    let criterion = args.criterion.unwrap_or(match scene.design.choice {
        ClaspChoice::Designed(c) => c,
        ClaspChoice::Random => Criterion::D,
    });
    let count = args.count.unwrap_or(if until.is_some() { 40 } else { *scene_count });
    check_count(count)?;
    let plan_settings = scene.plan_settings();
    let mut settings = DesignSettings::from_settings(&plan_settings, criterion, count);
    if let Some(m) = args.candidates {
        check_candidates(m)?;
        settings.candidates = m;
    }
    if let Some(set) = args.identify {
        settings.identify = set;
    }
    settings.until = until;
    let load = |spec: &crate::scene::RobotSpec| spec.model();
    let a = load(&scene.a)?;
    let b = load(&scene.b)?;
    let made: Vec<(Vec<f64>, Vec<f64>)> = match &args.after {
        None => Vec::new(),
        Some(p) => {
            let names = |m: &RobotModel| m.chain.joints().iter().map(|j| j.name.clone()).collect::<Vec<_>>();
            let r = read_readings(p, &names(&a), &names(&b)).with_context(|| format!("--after {}", p.display()))?;
            r.clasps.into_iter().map(|c| (c.q_a, c.q_b)).collect()
        }
    };
    let terminal = std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    // a bar on a terminal; otherwise a line every 5 s and at the end (a log shows the stage)
    let mut last_line = std::time::Instant::now();
    let mut progress = |done: usize, total: usize| {
        if terminal {
            let width = 30;
            let filled = done * width / total.max(1);
            eprint!("\rcandidates [{}{}] {done}/{total}", "#".repeat(filled), " ".repeat(width - filled));
            let _ = std::io::stderr().flush();
        } else if done == total || last_line.elapsed().as_secs_f64() >= 5.0 {
            eprintln!("candidates {done}/{total}");
            last_line = std::time::Instant::now();
        }
    };
    let design =
        design_clasps(&a, &b, &plan_settings, &settings, &made, &mut progress).map_err(|e| scene.plan_error(e))?;
    if terminal {
        eprintln!();
    }
    let elapsed = started.elapsed().as_secs_f64();

    let report = PlanReport {
        scene: &scene.name,
        criterion,
        design: &design,
        made: made.len(),
        after: args.after.as_deref(),
        elapsed_s: elapsed,
        until,
    };
    let (mut text, target_met) = plan_text(&report);
    let code = if target_met == Some(false) { ExitCode::from(super::EXIT_TOLERANCE) } else { ExitCode::SUCCESS };
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    crate::output::write_atomic(&args.out, plan_csv(&design, &a, &b))?;
    text += &format!("wrote {}", args.out.display());
    if let Some(j) = &args.json {
        let json = plan_json(&report);
        if let Some(dir) = j.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        crate::output::write_atomic(j, serde_json::to_string_pretty(&json)? + "\n")?;
        text += &format!(", {}", j.display());
    }
    outln!("{text}");
    Ok(code)
}
