//! `handclasp run`: the testbed's main job.

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::load_scene;
use crate::calib::Method;
use crate::report::{run_report, write_outputs};
use crate::sim::{Cell, Event, Observer};

/// Run a scene: simulate the handclasps, calibrate from the readings, compare with the truth.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  handclasp run                               (the default scene, scenes/default.toml)
  handclasp run scenes/slip.toml --out out/slip --method svd --seed 7")]
pub struct RunArgs {
    /// Scene file.
    #[arg(default_value = "scenes/default.toml")]
    pub scene: PathBuf,
    /// Output folder (default: out/<scene name>).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Method for the verdict (all four are reported): gan-dai, horn, svd, refined.
    #[arg(long, value_parser = |s: &str| s.parse::<Method>())]
    pub method: Option<Method>,
    /// Override the scene's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a scene value by its dotted key, e.g. `--set physics.finger_friction=0.2`
    /// (repeatable; the key must exist in the scene).
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = crate::scene::parse_override)]
    pub set: Vec<(String, String)>,
    /// A folder where `package://` mesh URIs are found, before the scene's `package_paths`
    /// and the environment's AMENT_PREFIX_PATH and ROS_PACKAGE_PATH (repeatable).
    #[arg(long, value_name = "DIR")]
    pub package_path: Vec<std::path::PathBuf>,
    /// Write a Rerun recording here (open it with the viewer of the same version: `rerun FILE.rrd`).
    #[arg(long, value_name = "FILE.rrd")]
    pub rrd: Option<PathBuf>,
    /// Stream the recording to a Rerun viewer started now (for a person watching live).
    #[arg(long, conflicts_with = "rrd")]
    pub spawn: bool,
    /// A cell's pairs at once on this many threads (default: all cores; 1 with a recording).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Write both robots' joint states for the whole run as a ROS 2 bag (MCAP):
    /// sensor_msgs/msg/JointState on /robot_a/joint_states and /robot_b/joint_states at 250 Hz,
    /// the encoders' readings with B's fingers (`handclasp readings` finds the clasps in it).
    #[arg(long, value_name = "OUT.mcap")]
    pub bag: Option<PathBuf>,
}

/// Progress on stderr: a line per clasp.
struct Progress {
    terminal: bool,
}

impl Observer for Progress {
    fn event(&mut self, _cell: &Cell, event: &Event) {
        match *event {
            Event::Started { k, n, .. } if self.terminal => eprint!("\rclasp {}/{n} ", k + 1),
            Event::Started { k, n, .. } => eprintln!("clasp {}/{n}", k + 1),
            Event::Retry { clasp, kind, message } => {
                eprintln!("\nclasp {clasp}: {kind}: {message}; trying again from the stand-off");
            }
            Event::Failed(f) => eprintln!("\nclasp {} failed ({}): {}", f.clasp, f.kind, f.message),
            _ => {}
        }
    }
}

pub(crate) fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    if std::fs::read_to_string(&args.scene).is_ok_and(|t| crate::scene::cell::is_cell(&t)) {
        return run_cell(args);
    }
    if args.jobs.is_some() {
        anyhow::bail!("--jobs runs a cell's pairs at once: {} is a two-robot scene", args.scene.display());
    }
    let mut overrides = Vec::new();
    if let Some(seed) = args.seed {
        overrides.push(("seed".to_string(), seed.to_string()));
    }
    overrides.extend(args.set.iter().cloned());
    let mut scene = load_scene(&args.scene, &overrides)?;
    crate::geometry::packages::prepend(&mut scene.packages, &args.package_path).map_err(anyhow::Error::msg)?;
    let method = args.method.unwrap_or(scene.method);
    let mut progress = Progress { terminal: std::io::stderr().is_terminal() };
    let sink = match (&args.rrd, args.spawn) {
        (Some(p), _) => Some(crate::record::Sink::File(p.clone())),
        (None, true) => Some(crate::record::Sink::Spawn),
        (None, false) => None,
    };
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
    // a failed run writes nothing: say what the output folder still holds
    let failed = |e: crate::run::RunError| -> anyhow::Error {
        if out.join("readings.csv").is_file() {
            eprintln!("note: no outputs written; {} keeps the earlier run's files", out.display());
        }
        e.into()
    };
    let mut recorder = match &sink {
        Some(sink) => {
            let live = matches!(sink, crate::record::Sink::Spawn);
            Some(crate::record::Recorder::new(crate::record::open(sink)?, live))
        }
        None => None,
    };
    let settings = crate::run::RunSettings::of(&scene);
    let mut bag = args.bag.as_ref().map(|_| crate::run::JointStateLog::new(&settings));
    let outcome = {
        let mut observers: Vec<&mut dyn Observer> = vec![&mut progress];
        if let Some(r) = recorder.as_mut() {
            observers.push(r);
        }
        if let Some(b) = bag.as_mut() {
            observers.push(b);
        }
        // a setting the testbed or the planner refuses: named on the scene file's line
        crate::run::run(&settings, method, &mut crate::run::Tee(observers)).map_err(|e| e.located(&scene))
    };
    let result = match outcome {
        Ok(r) => r,
        Err(e) => {
            if let Some(sink) = &sink {
                drop(recorder);
                crate::record::discard(sink);
            }
            return Err(failed(e));
        }
    };
    if progress.terminal {
        eprintln!();
    }
    let report = run_report(&settings, &result);
    if let Err(e) = write_outputs(&out, &settings, &result) {
        if let Some(sink) = &sink {
            drop(recorder);
            crate::record::discard(sink);
        }
        return Err(e.into());
    }
    if let (Some(recorder), Some(sink)) = (recorder, &sink) {
        if let Some(e) = recorder.finish(&report) {
            crate::record::discard(sink);
            anyhow::bail!("recording: {e}");
        }
        crate::record::commit(sink)?;
    }
    if let (Some(path), Some(log)) = (&args.bag, &bag) {
        // the true base frames, as a cell's static transforms would give them
        let frames = [
            ("world".to_string(), "base_a".to_string(), scene.a.world_from_base),
            ("world".to_string(), "base_b".to_string(), scene.b.world_from_base),
        ];
        crate::streams::write_bag(path, ("/robot_a/joint_states", "/robot_b/joint_states"), &log.samples, &frames)?;
    }
    out!("{report}");
    if let Some(p) = &args.rrd {
        outln!("wrote {}", p.display());
    }
    if let Some(p) = &args.bag {
        outln!("wrote {} (joint states at {} Hz)", p.display(), crate::run::JOINT_STATE_RATE_HZ);
    }
    outln!("wrote {}/readings.csv, truth.csv, result.json", out.display());
    Ok(if result.within_tolerance { ExitCode::SUCCESS } else { ExitCode::from(super::EXIT_TOLERANCE) })
}

/// `handclasp run CELL.toml`: every pair of a cell in the testbed, then every base at once.
fn run_cell(args: &RunArgs) -> anyhow::Result<ExitCode> {
    if args.bag.is_some() {
        anyhow::bail!(
            "{}: --bag is not built for cells yet (a bag of every robot's joint states; run a pair's two-robot \
             scene for one)",
            args.scene.display()
        );
    }
    let mut overrides = Vec::new();
    if let Some(seed) = args.seed {
        overrides.push(("seed".to_string(), seed.to_string()));
    }
    overrides.extend(args.set.iter().cloned());
    let cell = super::load_cell(&args.scene, &overrides)?;
    if let Some(d) = args.package_path.iter().find(|d| !d.is_dir()) {
        anyhow::bail!("--package-path {}: not a folder", d.display());
    }
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&cell.name));
    let sink = match (&args.rrd, args.spawn) {
        (Some(p), _) => Some(crate::record::Sink::File(p.clone())),
        (None, true) => Some(crate::record::Sink::Spawn),
        (None, false) => None,
    };
    let recorder = match &sink {
        Some(sink) => Some(crate::record::CellRecorder::new(
            crate::record::open(sink)?,
            matches!(sink, crate::record::Sink::Spawn),
            &cell,
        )),
        None => None,
    };
    let mut observers = CellObservers { progress: Progress { terminal: std::io::stderr().is_terminal() }, recorder };
    let discard = |observers: CellObservers| {
        if let Some(sink) = &sink {
            drop(observers);
            crate::record::discard(sink);
        }
    };
    // the pairs run at once unless a recording must hear them in turn
    let jobs = match (&observers.recorder, args.jobs) {
        (Some(_), _) => 1,
        (None, Some(j)) => j.max(1),
        (None, None) => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let r = match crate::run::run_cell(cell, &args.package_path, args.method, &mut observers, jobs) {
        Ok(r) => r,
        Err(e) => {
            discard(observers);
            return Err(e.into());
        }
    };
    if observers.progress.terminal {
        eprintln!();
    }
    let report = crate::report::cell_run_report(&r);
    if let Err(e) = crate::report::write_cell_outputs(&out, &r) {
        discard(observers);
        return Err(e.into());
    }
    if let (Some(recorder), Some(sink)) = (observers.recorder, &sink) {
        if let Some(e) = recorder.finish(&r.cell, &r.calibration, &r.truth, &report) {
            crate::record::discard(sink);
            anyhow::bail!("recording: {e}");
        }
        crate::record::commit(sink)?;
    }
    out!("{report}");
    if let Some(p) = &args.rrd {
        outln!("wrote {}", p.display());
    }
    outln!("wrote {}/readings.csv, truth.csv, result.json", out.display());
    Ok(if r.passed() { ExitCode::SUCCESS } else { ExitCode::from(super::EXIT_TOLERANCE) })
}

/// A cell run's observers: progress lines, and the recording when one is asked for.
struct CellObservers {
    progress: Progress,
    recorder: Option<crate::record::CellRecorder>,
}

impl Observer for CellObservers {
    fn step(&mut self, cell: &Cell) {
        if let Some(r) = self.recorder.as_mut() {
            r.step(cell);
        }
    }
    fn event(&mut self, cell: &Cell, event: &Event) {
        self.progress.event(cell, event);
        if let Some(r) = self.recorder.as_mut() {
            r.event(cell, event);
        }
    }
    fn wants_judgement(&self) -> bool {
        self.recorder.as_ref().is_some_and(|r| r.wants_judgement())
    }
}

impl crate::run::PairObserver for CellObservers {
    fn parallel(&mut self, cell: &crate::scene::cell::Cell, threads: usize) {
        eprintln!("{} pairs on {threads} threads", cell.pairs.len());
    }
    fn pair(&mut self, cell: &crate::scene::cell::Cell, k: usize, scene: &crate::scene::Scene) {
        eprintln!("{}pair {}", if self.progress.terminal { "\r" } else { "" }, cell.pair_name(k));
        if let Some(r) = self.recorder.as_mut() {
            r.pair(cell, k, scene);
        }
    }
}
