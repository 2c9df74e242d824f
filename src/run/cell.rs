//! A cell of robots in the testbed: its pairs clasp in turn, every base is calibrated at once
//! from all their readings, and the result is judged against the truth.
//!
//! Each pair runs the two-robot phase machine, seat check and retries as a scene does
//! ([`run_scene`] on [`pair_scene`]): the pair's two robots are simulated, and every other
//! robot of the cell stands in the same Rapier world at its home, as its collision shapes
//! fixed there (a robot held on its brakes, which the pair must not touch: a touch fails the
//! clasp). The world is built anew for each pair, the robots back at home. The readings of all
//! pairs then go to [`calibrate_cell`] as a real cell's would, through the nominal models.

use std::path::Path;
use std::time::Instant;

use nalgebra::Isometry3;

use super::{RunError, RunResult, TruthError, run_scene};
use crate::calib::{CellCalibration, CellOptions, KinematicPrior, Method, calibrate_cell};
use crate::cell::{problem, true_bases};
use crate::data::CellReading;
use crate::scene::cell::{Cell, load_cell, pair_scene};
use crate::sim::Observer;

/// What a cell run produced.
pub struct CellRun {
    /// The cell.
    pub cell: Cell,
    /// Each pair's scene and run, in the cell's pair order.
    pub pairs: Vec<(crate::scene::Scene, RunResult)>,
    /// Every pair's readings.
    pub readings: Vec<CellReading>,
    /// The joint calibration, with the direct and chained results and the checks.
    pub calibration: CellCalibration,
    /// The true `reference_from_base` of every robot.
    pub truth: Vec<Isometry3<f64>>,
    /// The kinematic identification across the pairs, when `[calibration] identify` asks.
    pub identification: Option<crate::cell::CellIdentification>,
    /// Per pair, the coordination error of each model on the pair's held-out points: the
    /// pair's own (`base-only`, and `identified` when it identifies), the joint solution's
    /// bases through the nominal chains (`joint`), and the identification across the pairs
    /// (`joint-identified`).
    pub coordination: Vec<Vec<(super::Model, super::CoordinationError)>>,
    /// Wall time of the whole cell (s).
    pub wall_s: f64,
}

/// The three solutions a robot's base has (and `identified` with an identification).
pub const SOLUTIONS: [&str; 3] = ["joint", "direct", "chained"];

impl CellRun {
    /// Each solution's error per robot (but the reference) against the truth, where it exists.
    pub fn errors(&self, solution: &str) -> Vec<(usize, TruthError)> {
        let c = &self.calibration;
        (0..self.truth.len())
            .filter(|&r| r != c.reference)
            .filter_map(|r| {
                let x = match solution {
                    "joint" => Some(c.bases[r].reference_from_base),
                    "direct" => c.direct[r],
                    "identified" => self.identification.as_ref().map(|i| i.bases[r]),
                    _ => c.chained[r],
                }?;
                Some((r, TruthError::of(&x, &self.truth[r])))
            })
            .collect()
    }

    /// The solutions this run has: [`SOLUTIONS`], and `identified` with an identification.
    pub fn solutions(&self) -> Vec<&'static str> {
        let mut s = SOLUTIONS.to_vec();
        if self.identification.is_some() {
            s.push("identified");
        }
        s
    }

    /// Whether every loop and edge check passed (the identification's pair checks too).
    pub fn consistent(&self) -> bool {
        self.calibration.consistent()
            && self.identification.as_ref().is_none_or(|i| i.pair_checks.iter().all(|c| !c.flagged))
    }

    /// The pair named as the likely wrong one: by the joint fit's checks, else by the
    /// identification's pair checks; and which named it.
    pub fn suspect(&self) -> Option<(usize, &'static str)> {
        self.calibration
            .suspect_edge
            .map(|k| (k, "joint fit"))
            .or_else(|| self.identification.as_ref().and_then(|i| i.suspect_pair).map(|k| (k, "identification")))
    }

    /// Whether every robot's joint solution is within the cell's tolerance and every check passed.
    pub fn passed(&self) -> bool {
        let tol = &self.pairs[0].0;
        self.consistent()
            && self
                .errors("joint")
                .iter()
                .all(|(_, e)| e.translation_mm <= tol.tolerance_mm && e.rotation_deg <= tol.tolerance_deg)
    }
}

/// An observer of a cell run: told as each pair begins, then the pair's observer.
pub trait PairObserver: Observer {
    /// Pair `k` of `cell` begins, in the testbed `scene`.
    fn pair(&mut self, _cell: &Cell, _k: usize, _scene: &crate::scene::Scene) {}
    /// The pairs run at once on `threads` threads: this observer hears no pair, step or event.
    fn parallel(&mut self, _cell: &Cell, _threads: usize) {}
}

impl PairObserver for crate::sim::NoObserver {}

/// Runs every pair of the cell file at `path` (on `jobs` threads) and calibrates the cell.
pub fn run_cell_file<O: PairObserver>(
    path: &Path,
    method: Option<Method>,
    observer: &mut O,
    jobs: usize,
) -> Result<CellRun, RunError> {
    run_cell(load_cell(path)?, &[], method, observer, jobs)
}

/// Runs every pair of `cell` (`package_paths` searched first for `package://` meshes) and
/// calibrates the cell. With `jobs` above 1 the pairs run at once on that many threads (the
/// same readings and results: each pair's world and seed are its own), and `observer` hears
/// only [`PairObserver::parallel`].
pub fn run_cell<O: PairObserver>(
    cell: Cell,
    package_paths: &[std::path::PathBuf],
    method: Option<Method>,
    observer: &mut O,
    jobs: usize,
) -> Result<CellRun, RunError> {
    let start = Instant::now();
    let path = &cell.path;
    let truth = true_bases(&cell).map_err(|e| crate::scene::SceneError {
        path: path.clone(),
        line: 1,
        field: "robots".into(),
        message: format!("the testbed needs every robot's truth: {e}"),
    })?;
    let mut scenes = vec![];
    for k in 0..cell.pairs.len() {
        let mut scene = pair_scene(&cell, k)?;
        crate::geometry::packages::prepend(&mut scene.packages, package_paths).map_err(|e| {
            crate::scene::SceneError {
                path: path.clone(),
                line: 1,
                field: "package_paths".into(),
                message: e.to_string(),
            }
        })?;
        scenes.push(scene);
    }
    let pair_error = |k: usize, e: RunError| RunError::Pair { pair: cell.pair_name(k), error: Box::new(e) };
    let runs: Vec<RunResult> = if jobs <= 1 || scenes.len() == 1 {
        let mut runs = vec![];
        for (k, scene) in scenes.iter().enumerate() {
            observer.pair(&cell, k, scene);
            runs.push(run_scene(scene, method.unwrap_or(scene.method), observer).map_err(|e| pair_error(k, e))?);
        }
        runs
    } else {
        // Each pair's world is its own and its seed fixed: the pairs may run at once, with the
        // same results in any order. The observer hears only that they start.
        observer.parallel(&cell, jobs.min(scenes.len()));
        let next = std::sync::atomic::AtomicUsize::new(0);
        let results: std::sync::Mutex<Vec<Option<Result<RunResult, RunError>>>> =
            std::sync::Mutex::new((0..scenes.len()).map(|_| None).collect());
        // the longest first: a designed pair plans from its candidates before it clasps
        let mut order: Vec<usize> = (0..scenes.len()).collect();
        order.sort_by_key(|&k| matches!(scenes[k].design.choice, crate::scene::ClaspChoice::Random));
        std::thread::scope(|s| {
            for _ in 0..jobs.min(scenes.len()) {
                s.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(&k) = order.get(i) else { break };
                        let scene = &scenes[k];
                        let r = run_scene(scene, method.unwrap_or(scene.method), &mut crate::sim::NoObserver);
                        results.lock().unwrap_or_else(|p| p.into_inner())[k] = Some(r);
                    }
                });
            }
        });
        let mut runs = vec![];
        for (k, r) in results.into_inner().unwrap_or_else(|p| p.into_inner()).into_iter().enumerate() {
            match r {
                Some(r) => runs.push(r.map_err(|e| pair_error(k, e))?),
                None => unreachable!("every pair ran"),
            }
        }
        runs
    };
    let mut pairs = vec![];
    let mut readings = vec![];
    for (k, (scene, r)) in scenes.into_iter().zip(runs).enumerate() {
        let name = cell.pair_name(k).replace('/', "-");
        readings.extend(r.readings.clasps.iter().map(|c| CellReading {
            id: format!("{name}-{}", c.id),
            line: 0,
            pair: k,
            q_gripper: c.q_b.clone(),
            q_probe: c.q_a.clone(),
        }));
        pairs.push((scene, r));
    }
    let prior = cell.prior.map(|(offset, link)| KinematicPrior {
        zero_offset_sigma_rad: offset,
        link_length_sigma_m: link,
        compliance_sigma_rad_per_nm: None,
    });
    let calib_error = |message: String| RunError::Calib { message, clasps: readings.len(), failures: vec![] };
    let problem = problem(&cell, &readings, prior.as_ref()).map_err(|e| calib_error(e.to_string()))?;
    let calibration = calibrate_cell(&problem, &CellOptions::default()).map_err(|e| calib_error(e.to_string()))?;
    let bases: Vec<Isometry3<f64>> = calibration.bases.iter().map(|b| b.reference_from_base).collect();
    let identification = if cell.identify.is_empty() {
        None
    } else {
        Some(
            crate::cell::identify_cell(&cell, &readings, cell.identify, &bases)
                .map_err(|e| calib_error(format!("identification across the pairs: {e}")))?,
        )
    };
    let coordination = pairs
        .iter()
        .enumerate()
        .map(|(k, (_, run))| {
            let pair = &cell.pairs[k];
            let (p, g) = (pair.probe, pair.gripper);
            let mut out: Vec<(super::Model, super::CoordinationError)> = run.coordination.clone();
            let (pm, gm) = (cell.robots[p].probe.as_ref(), cell.robots[g].gripper.as_ref());
            if let (Some(pm), Some(gm)) = (pm, gm) {
                let x = bases[p].inverse() * bases[g];
                out.push((super::Model::Joint, run.pair_truth.coordination(&pm.chain, &gm.chain, &x)));
                if let Some(id) = &identification {
                    let x = id.bases[p].inverse() * id.bases[g];
                    let (cp, cg) = (id.chain(&cell, p, pm), id.chain(&cell, g, gm));
                    out.push((super::Model::JointIdentified, run.pair_truth.coordination(&cp, &cg, &x)));
                }
            }
            out
        })
        .collect();
    Ok(CellRun {
        cell,
        pairs,
        readings,
        calibration,
        truth,
        identification,
        coordination,
        wall_s: start.elapsed().as_secs_f64(),
    })
}
