//! Stress campaigns: many independent scene runs over a grid of swept scene keys, in
//! parallel, resumable after any interruption, shardable over machines, summarised.

mod campaign;
mod cell;
mod stats;

mod store;
mod summary;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::output::OutputError;

pub use campaign::{Campaign, MAX_SWEEP_POINTS, MAX_TRIALS, Sweep, SweepError, TrialSpec};
pub use cell::{CellTrial, LoopTrial, PairTrial, SOLUTIONS};
pub use stats::{SOLVERS, bands, key_values, percentile};
pub use store::{FailedClasp, SolverError, Stat, Store, TrialResult, check_trials, read_manifest, read_trials};
pub use summary::{Row, summarize};

use crate::calib::Method;
use crate::run::run_scene;
use crate::sim::NoObserver;

pub use crate::scene::StressTable;

/// The overrides of one trial: fixed ones, then the swept values, then its seed.
pub fn trial_overrides(c: &Campaign, t: &TrialSpec) -> Vec<(String, String)> {
    let mut o = c.fixed.clone();
    for (k, v) in &t.grid_point {
        o.push((k.clone(), format!("{v:?}")));
    }
    o.push(("seed".into(), t.seed.to_string()));
    o
}

/// Why a campaign stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StressError {
    /// The scene, with the campaign's overrides, is bad (checked before any trial runs).
    #[error(transparent)]
    Scene(#[from] crate::scene::SceneError),
    /// A campaign file could not be written or read.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Nothing to do.
    #[error("{0}")]
    Nothing(&'static str),
    /// An input file changed while the campaign ran: its trials are of two definitions.
    #[error(
        "{}: changed while the campaign ran, so its trials mix two definitions; run it again into another --out",
        .0.display()
    )]
    Changed(PathBuf),
}

/// Runs one trial; a trial that yields no calibration is recorded with its error.
pub fn run_trial(c: &Campaign, t: &TrialSpec) -> TrialResult {
    let grid_point: BTreeMap<String, f64> = t.grid_point.iter().cloned().collect();
    let mut out = TrialResult {
        grid_point,
        grid_index: t.grid_index,
        trial: t.trial,
        seed: t.seed,
        solvers: BTreeMap::new(),
        misalignment_mm: Stat::of(&[]),
        slip_mm: Stat::of(&[]),
        centring_mm: Stat::of(&[]),
        clasps: 0,
        failed_clasps: Vec::new(),
        error: None,
        within_tolerance: false,
        tolerance: None,
        misalignments_mm: Vec::new(),
        predicted_translation_mm: None,
        coordination_mm: None,
        fingerprint: c.fingerprint.clone(),
        cell: None,
    };
    if c.cell {
        return cell::run_cell_trial(c, t, out);
    }
    let scene = match c.load_scene(&trial_overrides(c, t)) {
        Ok(s) => s,
        Err(e) => {
            out.error = Some(e.to_string());
            return out;
        }
    };
    match run_scene(&scene, Method::Refined, &mut NoObserver) {
        Ok(r) => {
            for (m, res) in &r.per_method {
                if let Ok((_, e)) = res {
                    out.solvers.insert(*m, *e);
                }
            }
            let mis: Vec<f64> = r.sim.records.iter().map(|x| x.truth.misalignment_m.norm() * 1e3).collect();
            let slip: Vec<f64> = r.sim.records.iter().map(|x| x.truth.slip_m * 1e3).collect();
            out.misalignment_mm = Stat::of(&mis);
            out.misalignments_mm = mis;
            out.within_tolerance = r.within_tolerance;
            out.tolerance = Some((scene.tolerance_mm, scene.tolerance_deg));
            out.slip_mm = Stat::of(&slip);
            let centring: Vec<f64> = r.sim.records.iter().map(|x| x.truth.centring_m * 1e3).collect();
            out.centring_mm = Stat::of(&centring);
            out.clasps = r.sim.plans.len();
            let model = r.verdict_model();
            out.coordination_mm = r.coordination.iter().find(|(m, _)| *m == model).map(|(_, c)| c.rms_mm);
            out.predicted_translation_mm =
                r.predicted.map(|p| (p.clasp_1sigma().translation_rss_mm, p.total_1sigma().translation_rss_mm));
            out.failed_clasps = r.sim.failures.iter().map(FailedClasp::of).collect();
        }
        Err(e) => out.error = Some(e.to_string()),
    }
    out
}

/// Hears a campaign's progress (the CLI draws it; the library prints nothing).
pub trait CampaignProgress {
    /// `done` of `total` trials are recorded, `done_before` of them by an earlier run.
    fn trials(&mut self, done: usize, total: usize, done_before: usize);
    /// The campaign's trials have all run (or it stopped).
    fn finished(&mut self) {}
}

/// Hears nothing.
pub struct NoProgress;

impl CampaignProgress for NoProgress {
    fn trials(&mut self, _: usize, _: usize, _: usize) {}
}

/// Runs (or resumes) a campaign, or one shard of it, into `dir` with `jobs` threads, telling
/// `progress` as each trial is recorded.
/// Returns the trials recorded in `dir` after the run.
pub fn run_campaign(
    c: &Campaign,
    dir: &Path,
    jobs: usize,
    shard: Option<(usize, usize)>,
    progress: &mut dyn CampaignProgress,
) -> Result<Vec<TrialResult>, StressError> {
    let all = c.trials(shard);
    // a bad key or value must stop the campaign before it starts, not fail every trial:
    // the first trial's overrides, then every value of every sweep
    if let Some(first) = all.first()
        && c.cell
    {
        let check = |o: &[(String, String)]| -> Result<(), StressError> {
            let cell = c.load_cell(o)?;
            for k in 0..cell.pairs.len() {
                crate::scene::cell::pair_scene(&cell, k)?;
            }
            Ok(())
        };
        check(&trial_overrides(c, first))?;
        for s in &c.sweeps {
            for v in &s.values {
                let mut o = c.fixed.clone();
                o.push((s.key.clone(), format!("{v:?}")));
                check(&o)?;
            }
        }
    } else if let Some(first) = all.first() {
        c.load_scene(&trial_overrides(c, first))?;
        for s in &c.sweeps {
            for v in &s.values {
                let mut o = c.fixed.clone();
                o.push((s.key.clone(), format!("{v:?}")));
                c.load_scene(&o)?;
            }
        }
    }
    let mut store = Store::open(dir, c)?;
    let todo: Vec<TrialSpec> = all.iter().filter(|t| !store.is_done(t.grid_index, t.trial)).cloned().collect();
    let (total, done_before) = (all.len(), all.len() - todo.len());
    let next = AtomicUsize::new(0);
    let (tx, rx) = std::sync::mpsc::channel::<TrialResult>();
    let write_error: Mutex<Option<OutputError>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(todo.len().max(1)) {
            let tx = tx.clone();
            let (todo, next) = (&todo, &next);
            s.spawn(move || {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(t) = todo.get(i) else { break };
                    if tx.send(run_trial(c, t)).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        let mut done = all.len() - todo.len();
        for r in rx {
            if let Err(e) = store.append(&r) {
                *write_error.lock().unwrap_or_else(|p| p.into_inner()) = Some(e);
                break;
            }
            done += 1;
            progress.trials(done, total, done_before);
        }
    });
    progress.finished();
    if let Some(e) = write_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e.into());
    }
    // the trials read the scene and its files as they ran: an edit meanwhile mixed them
    for (field, path) in &c.input_files {
        if campaign::file_digest(path).ok().as_ref() != c.inputs.get(field) {
            return Err(StressError::Changed(path.clone()));
        }
    }
    let (trials, _) = read_trials(&dir.join("trials.jsonl"))?;
    Ok(trials)
}

/// How many of a campaign's trials a folder holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Completeness {
    /// Distinct trials present.
    pub present: usize,
    /// Trials of the whole campaign (every shard).
    pub total: usize,
}

impl Completeness {
    /// Whether trials are missing.
    pub fn partial(&self) -> bool {
        self.present < self.total
    }
}

impl std::fmt::Display for Completeness {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.partial() {
            write!(f, "PARTIAL: {} of {} trials", self.present, self.total)
        } else {
            write!(f, "all {} trials", self.total)
        }
    }
}

/// Joins shard folders into `out`: trials deduplicated, one campaign, summary and plots.
/// Returns the merged trials and how many of the campaign's trials they are.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(Vec<TrialResult>, Completeness), StressError> {
    let mut campaign: Option<Campaign> = None;
    let mut trials: BTreeMap<(usize, usize), TrialResult> = BTreeMap::new();
    for d in dirs {
        let m = d.join("campaign.json");
        let c = read_manifest(d)?;
        match &campaign {
            Some(first) => {
                let diff = first.differences(&c);
                if !diff.is_empty() {
                    return Err(OutputError::Content {
                        path: m.clone(),
                        line: None,
                        message: format!("another campaign than {}'s ({})", dirs[0].display(), diff.join("; ")),
                    }
                    .into());
                }
            }
            None => campaign = Some(c.clone()),
        }
        let path = d.join("trials.jsonl");
        let (found, _) = read_trials(&path)?;
        check_trials(&path, &found, &c)?;
        for t in found {
            trials.entry((t.grid_index, t.trial)).or_insert(t);
        }
    }
    let campaign = campaign.ok_or(StressError::Nothing("no folders to merge"))?;
    let mut store = Store::open(out, &campaign)?;
    for t in trials.values() {
        store.append(t)?;
    }
    let (all, _) = read_trials(&out.join("trials.jsonl"))?;
    let done = Completeness { present: all.len(), total: campaign.total_trials() };
    Ok((all, done))
}

/// One campaign's line of `stress compare`: the refined solver's translation error over its
/// trials, the clasp failures and the design model's predictions.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// The campaign folder's name.
    pub label: String,
    /// Trials with a refined calibration, of all trials.
    pub trials: (usize, usize),
    /// Refined translation errors (mm), trial order.
    pub errors_mm: Vec<f64>,
    /// Failed clasps, of attempted.
    pub failed: (usize, usize),
    /// RMS over the trials of the predicted translation 1-sigma (clasp, with the prior), mm.
    pub predicted_mm: Option<(f64, f64)>,
    /// The coordination errors (rms over the held-out points, mm), trial order.
    pub coordination_mm: Vec<f64>,
    /// How many of its campaign's trials the folder holds (`None` without a manifest).
    pub completeness: Option<Completeness>,
}

impl Comparison {
    /// From a campaign folder.
    pub fn of(dir: &Path) -> Result<Comparison, OutputError> {
        let path = dir.join("trials.jsonl");
        let (trials, _) = read_trials(&path)?;
        if trials.is_empty() {
            return Err(OutputError::Content {
                path,
                line: None,
                message: "no trials (is it a campaign folder?)".into(),
            });
        }
        if trials.iter().any(|t| t.cell.is_some()) {
            return Err(OutputError::Content {
                path,
                line: None,
                message: "a cell campaign: `stress compare` takes two-robot campaigns (a cell's summary.md has its \
                          per-base, loop and pair tables)"
                    .into(),
            });
        }
        let errors_mm: Vec<f64> =
            trials.iter().filter_map(|t| t.solvers.get(&Method::Refined).map(|e| e.translation_mm)).collect();
        let with: Vec<&TrialResult> = trials.iter().filter(|t| t.solvers.contains_key(&Method::Refined)).collect();
        let p: Vec<(f64, f64)> = with.iter().filter_map(|t| t.predicted_translation_mm).collect();
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
        let predicted_mm = (!p.is_empty() && p.len() == with.len()).then(|| {
            (rms(&p.iter().map(|x| x.0).collect::<Vec<_>>()), rms(&p.iter().map(|x| x.1).collect::<Vec<_>>()))
        });
        let completeness = match read_manifest(dir) {
            Ok(c) => {
                check_trials(&path, &trials, &c)?;
                Some(Completeness { present: trials.len(), total: c.total_trials() })
            }
            Err(OutputError::Io { source, .. }) if source.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => return Err(e),
        };
        Ok(Comparison {
            completeness,
            label: dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned()),
            trials: (errors_mm.len(), trials.len()),
            failed: (trials.iter().map(|t| t.failed_clasps.len()).sum(), trials.iter().map(|t| t.clasps).sum()),
            errors_mm,
            predicted_mm,
            coordination_mm: trials.iter().filter_map(|t| t.coordination_mm).collect(),
        })
    }
}
