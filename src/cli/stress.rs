//! `handclasp stress`: Monte Carlo campaigns over scene parameters.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Context as _;
use clap::{Args, Subcommand};

use super::load_scene;
use crate::report::stress::write_summary;
use crate::stress::{Campaign, StressTable, Sweep, merge, run_campaign};

/// Stress-test the calibration: many seeded scene runs over a grid of swept scene keys.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
#[command(after_help = "Examples:
  handclasp stress scenes/slip_stress.toml --out out/slip_stress            (the scene's [stress] campaign)
  handclasp stress scenes/default.toml --sweep physics.finger_friction=0.1:0.5:3 \\
      --sweep controller.grip_force_n=4:8:2 --trials 10 --jobs 2 --out out/grid
  handclasp stress scenes/default.toml --sweep ... --shard 2/4 --out out/part2    (one of 4 shards)
  handclasp stress scenes/default.toml --trials 100 --out out/seeds                (seeds alone)
  handclasp stress merge out/part1 out/part2 out/part3 out/part4 --out out/all")]
pub struct StressArgs {
    /// `merge`: join shard outputs; `compare`: compare finished campaigns.
    #[command(subcommand)]
    pub merge: Option<StressSub>,
    /// Scene file.
    #[arg(required = true)]
    pub scene: Option<PathBuf>,
    /// A swept scene key, KEY=START:STOP:COUNT (repeatable: several form a grid).
    /// Replaces the scene's [stress] sweeps.
    #[arg(long, value_name = "KEY=START:STOP:COUNT")]
    pub sweep: Vec<String>,
    /// Trials per grid point (default: the scene's [stress] trials).
    #[arg(long)]
    pub trials: Option<usize>,
    /// Parallel trials (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only the K-th of M disjoint parts of the campaign (K in 1..=M).
    #[arg(long, value_name = "K/M")]
    pub shard: Option<String>,
    /// Fixed override for every trial, KEY=VALUE (repeatable; added to the scene's [stress] set).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = crate::scene::parse_override)]
    pub set: Vec<(String, String)>,
    /// Output folder: trials.jsonl (appended as trials finish), summary.csv, summary.md, plots.
    #[arg(long, value_name = "DIR", required = true)]
    pub out: Option<PathBuf>,
    /// Also write the errors as Rerun time series (per trial, and per swept key as the plots).
    #[cfg(feature = "record")]
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<PathBuf>,
}

/// Subcommands of `stress`.
#[derive(Debug, Subcommand)]
pub enum StressSub {
    /// Join shard folders into one summary.
    Merge {
        /// Shard output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Merged output folder.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
    /// Compare finished campaigns: a table of each one's refined error, RMSE, predicted
    /// 1-sigma and clasp failures, and their error distributions in one plot.
    Compare {
        /// Campaign folders (labelled by their names).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// The plot (PNG).
        #[arg(long, value_name = "PLOT.png")]
        out: PathBuf,
    },
}

fn parse_shard(s: &str) -> anyhow::Result<(usize, usize)> {
    let (k, m) = s.split_once('/').with_context(|| format!("--shard {s}: expected K/M"))?;
    let number = |x: &str, what: &str| {
        x.trim()
            .parse::<usize>()
            .map_err(|e| anyhow::anyhow!("--shard {s}: {what} `{}` is not a whole number: {e}", x.trim()))
    };
    let (k, m) = (number(k, "K")?, number(m, "M")?);
    if m == 0 || k == 0 || k > m {
        anyhow::bail!("--shard {s}: K must be in 1..=M");
    }
    Ok((k, m))
}

/// The campaign the flags and the scene's [stress] table describe.
pub fn campaign(args: &StressArgs) -> anyhow::Result<Campaign> {
    let scene_path = args.scene.clone().context("a scene file is required")?;
    if std::fs::read_to_string(&scene_path).is_ok_and(|t| crate::scene::cell::is_cell(&t)) {
        return cell_campaign(args, &scene_path);
    }
    let scene = load_scene(&scene_path, &[])?;
    let table: StressTable = scene.stress.clone().unwrap_or_default();
    // no sweep at all is a campaign over seeds alone: one grid point
    let sweeps_text = if args.sweep.is_empty() { table.sweeps.clone() } else { args.sweep.clone() };
    let sweeps = sweeps_text
        .iter()
        .map(|s| Sweep::parse(s).map_err(|e| anyhow::anyhow!("--sweep {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    let trials = args
        .trials
        .or(table.trials)
        .with_context(|| format!("{}: give --trials N or [stress] trials", scene_path.display()))?;
    if trials == 0 {
        anyhow::bail!("--trials must be at least 1");
    }
    let grid: usize =
        sweeps.iter().map(|s| s.values.len()).try_fold(1usize, |a, n| a.checked_mul(n)).unwrap_or(usize::MAX);
    if trials > crate::stress::MAX_TRIALS || grid.saturating_mul(trials) > crate::stress::MAX_TRIALS {
        anyhow::bail!(
            "--trials {trials} x {grid} grid points: at most {} trials in a campaign (each is a whole scene run, \
             about a second; shard a larger study into campaigns)",
            crate::stress::MAX_TRIALS
        );
    }
    let mut fixed = table
        .set
        .iter()
        .map(|s| crate::scene::parse_override(s).map_err(|e| scene.error("stress.set", e.to_string())))
        .collect::<Result<Vec<_>, _>>()?;
    fixed.extend(args.set.iter().cloned());
    let files = scene.files();
    Campaign::define(&scene_path, scene.name, scene.seed, &files, fixed, sweeps, trials)
        .with_context(|| format!("{}: cannot read the scene's files", scene_path.display()))
}

/// A cell's campaign: trials over seeds (`--trials`) and `--sweep` grids of the cell file's
/// keys; a cell file has no `[stress]` table.
fn cell_campaign(args: &StressArgs, path: &std::path::Path) -> anyhow::Result<Campaign> {
    let cell = super::load_cell(path, &[])?;
    let sweeps = args
        .sweep
        .iter()
        .map(|s| Sweep::parse(s).map_err(|e| anyhow::anyhow!("--sweep {e}")))
        .collect::<Result<Vec<_>, _>>()?;
    let trials = args.trials.with_context(|| format!("{}: a cell campaign needs --trials N", path.display()))?;
    if trials == 0 {
        anyhow::bail!("--trials must be at least 1");
    }
    let grid: usize =
        sweeps.iter().map(|s| s.values.len()).try_fold(1usize, |a, n| a.checked_mul(n)).unwrap_or(usize::MAX);
    if grid.saturating_mul(trials) > crate::stress::MAX_TRIALS {
        anyhow::bail!(
            "--trials {trials} x {grid} grid points: at most {} trials in a campaign",
            crate::stress::MAX_TRIALS
        );
    }
    let mut c =
        Campaign::define(path, cell.name.clone(), cell.file_seed, &cell.files(), args.set.clone(), sweeps, trials)
            .with_context(|| format!("{}: cannot read the cell's files", path.display()))?;
    c.cell = true;
    Ok(c)
}

pub(crate) fn run(args: &StressArgs) -> anyhow::Result<ExitCode> {
    if let Some(StressSub::Merge { dirs, out }) = &args.merge {
        let (trials, done) = merge(dirs, out)?;
        let title = if done.partial() {
            format!("Stress campaign (merged; {done})")
        } else {
            "Stress campaign (merged)".to_string()
        };
        let plots = write_summary(out, &trials, &title)?;
        outln!("merged {} trials from {} folders into {} ({done})", trials.len(), dirs.len(), out.display());
        if done.partial() {
            eprintln!("note: the merged campaign is partial ({done}): shards are missing or unfinished");
        }
        for p in plots {
            outln!("wrote {}", p.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    if let Some(StressSub::Compare { dirs, out }) = &args.merge {
        let rows = dirs.iter().map(|d| crate::stress::Comparison::of(d)).collect::<Result<Vec<_>, _>>()?;
        out!("{}", crate::report::stress::comparison_md(&rows));
        let series: Vec<(String, Vec<f64>)> = rows.iter().map(|r| (r.label.clone(), r.errors_mm.clone())).collect();
        crate::report::stress::compare_cdf(out, &series).with_context(|| format!("{}: cannot draw", out.display()))?;
        outln!("wrote {}", out.display());
        return Ok(ExitCode::SUCCESS);
    }
    let c = campaign(args)?;
    let out = args.out.clone().context("--out is required")?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let total = c.trials(shard).len();
    eprintln!(
        "campaign: {} grid points x {} trials = {total} trials{}, {jobs} jobs",
        c.grid_len(),
        c.trials,
        shard.map_or(String::new(), |(k, m)| format!(" (shard {k}/{m})"))
    );
    let trials = run_campaign(&c, &out, jobs, shard, &mut Progress::new())?;
    let done = crate::stress::Completeness { present: trials.len(), total: c.total_trials() };
    let title = if done.partial() {
        format!(
            "Stress campaign: {} ({done}{})",
            c.scene_name,
            shard.map_or(String::new(), |(k, m)| format!(", shard {k}/{m}"))
        )
    } else {
        format!("Stress campaign: {}", c.scene_name)
    };
    let plots = write_summary(&out, &trials, &title)?;
    let failed = trials.iter().filter(|t| t.error.is_some()).count();
    outln!("{} trials in {} ({failed} without a calibration)", trials.len(), out.display());
    out!("{}", std::fs::read_to_string(out.join("summary.md")).unwrap_or_default());
    for p in plots {
        outln!("wrote {}", p.display());
    }
    #[cfg(feature = "record")]
    if let Some(rrd) = &args.rrd {
        crate::record::record_campaign(&crate::record::Sink::File(rrd.clone()), &trials)?;
        outln!("wrote {}", rrd.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// A campaign's progress on stderr: a bar on a terminal, plain lines every few seconds otherwise.
struct Progress {
    terminal: bool,
    start: Instant,
    last_line: Instant,
    total: usize,
    done_before: usize,
}

impl Progress {
    fn new() -> Progress {
        use std::io::IsTerminal as _;
        Progress {
            terminal: std::io::stderr().is_terminal(),
            start: Instant::now(),
            last_line: Instant::now(),
            total: 0,
            done_before: 0,
        }
    }
}

impl crate::stress::CampaignProgress for Progress {
    fn trials(&mut self, done: usize, total: usize, done_before: usize) {
        (self.total, self.done_before) = (total, done_before);
        let fresh = done - self.done_before;
        let secs = self.start.elapsed().as_secs_f64().max(1e-9);
        let rate = fresh as f64 / secs * 60.0;
        let left = self.total - done;
        let eta = if fresh > 0 { left as f64 * secs / fresh as f64 } else { f64::NAN };
        if self.terminal {
            let width = 30;
            let filled = (width * done).checked_div(self.total).unwrap_or(width);
            eprint!(
                "\r[{}{}] {done}/{} trials, {rate:.1}/min, ETA {eta:.0} s   ",
                "#".repeat(filled),
                ".".repeat(width - filled),
                self.total
            );
        } else if self.last_line.elapsed().as_secs_f64() >= 5.0 || done == self.total {
            eprintln!("{done}/{} trials, {rate:.1}/min, ETA {eta:.0} s", self.total);
            self.last_line = Instant::now();
        }
    }

    fn finished(&mut self) {
        if self.terminal {
            eprintln!();
        }
    }
}
