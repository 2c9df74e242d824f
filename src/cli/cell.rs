//! `handclasp calibrate --cell` (every base of a cell at once) and `handclasp cell-readings`
//! (a cell's clasps without physics).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context as _;
use clap::Args;

use super::CalibrateArgs;
use crate::calib::{CellOptions, KinematicPrior, calibrate_cell};
use crate::cell::{SyntheticNoise, columns, pair_indices, problem, synthetic};
use crate::data::{parse_cell_readings, write_cell_readings};

/// `calibrate --cell CELL --readings CSV`.
pub(crate) fn run_cell(args: &CalibrateArgs, cell_path: &Path) -> anyhow::Result<ExitCode> {
    let readings_path = args.readings.as_ref().context("--cell needs --readings (the cell's readings CSV)")?;
    let cell = super::load_cell(cell_path, &[])?;
    // what to identify across the pairs: the flag, else the cell file's [calibration] identify
    let identify = args.identify.unwrap_or(cell.identify);
    if identify.compliance {
        anyhow::bail!(
            "--identify joint-compliance with --cell: compliances are not identified across a cell's pairs \
             (joint-offsets and link-lengths are)"
        );
    }
    let text =
        std::fs::read_to_string(readings_path).with_context(|| format!("{}: cannot read", readings_path.display()))?;
    let readings = parse_cell_readings(&text, readings_path, &columns(&cell), &pair_indices(&cell))?;
    let mut readings = readings;
    if args.units == super::calibrate::UnitsArg::Deg {
        for c in &mut readings {
            let pair = &cell.pairs[c.pair];
            for (r, q) in [(pair.gripper, &mut c.q_gripper), (pair.probe, &mut c.q_probe)] {
                let robot = &cell.robots[r];
                let model = robot.probe.as_ref().or(robot.gripper.as_ref()).context("robot without a model")?;
                super::calibrate::to_si(q, model, args.units);
            }
        }
    }
    // The kinematic prior: the flags, else the cell file's [calibration] sigmas.
    let prior = match args.prior()? {
        Some(p) => Some(p),
        None => cell.prior.map(|(offset, link)| KinematicPrior {
            zero_offset_sigma_rad: offset,
            link_length_sigma_m: link,
            compliance_sigma_rad_per_nm: None,
        }),
    };
    if let Some(p) = &prior {
        outln!(
            "kinematic prior: zero offsets {:.4} deg, link lengths {:.3} mm (1-sigma, every joint): its share enters \
             the bases' and the loops' covariances",
            p.zero_offset_sigma_rad.to_degrees(),
            p.link_length_sigma_m * 1e3
        );
    }
    let problem = problem(&cell, &readings, prior.as_ref())?;
    let mut options = CellOptions::default();
    options.pairwise = args.options()?;
    let cal = calibrate_cell(&problem, &options).with_context(|| format!("{}", readings_path.display()))?;
    let pairs = pair_indices(&cell);
    out!("{}", crate::report::cell_text(&cal, &pairs));
    let identification = if identify.is_empty() {
        None
    } else {
        let x0: Vec<_> = cal.bases.iter().map(|b| b.reference_from_base).collect();
        let id = crate::cell::identify_cell(&cell, &readings, identify, &x0)
            .with_context(|| format!("{}: identification across the pairs", readings_path.display()))?;
        out!("\n{}", crate::report::cell_identification_text(&cell, &id));
        Some(id)
    };
    if let Some(path) = &args.json {
        let mut json = serde_json::to_value(crate::report::cell_json(&cal, &pairs))?;
        if let (Some(id), Some(map)) = (&identification, json.as_object_mut()) {
            map.insert("identification".into(), crate::report::cell_identification_json(&cell, id));
            let bases: serde_json::Map<String, serde_json::Value> = cell
                .robots
                .iter()
                .zip(&id.bases)
                .map(|(r, x)| {
                    (r.name.clone(), serde_json::to_value(crate::report::TransformJson::from(x)).unwrap_or_default())
                })
                .collect();
            map.insert("identified_bases".into(), serde_json::Value::Object(bases));
        }
        crate::report::write_json(path, &json)?;
        outln!("wrote {}", path.display());
    }
    let pairs_ok = identification.as_ref().is_none_or(|i| i.pair_checks.iter().all(|c| !c.flagged));
    if cal.consistent() && pairs_ok {
        Ok(ExitCode::SUCCESS)
    } else {
        outln!("exit 1: a loop or an edge check failed (the bases are written, but a pair disagrees with the rest)");
        Ok(ExitCode::from(super::EXIT_TOLERANCE))
    }
}

/// Write a cell's clasp readings without physics (inverse kinematics on the true chains).
#[derive(Debug, Args)]
#[command(after_help = "Example:
  handclasp cell-readings scenes/three_robots.toml --seed 1 --out out/three_robots/readings.csv
  handclasp calibrate --cell scenes/three_robots.toml --readings out/three_robots/readings.csv")]
pub struct CellReadingsArgs {
    /// The cell file (robots with their truth keys, `[[clasps.pairs]]` with count and box).
    pub cell: PathBuf,
    /// Seed of the clasp points and the noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where to write the readings CSV (`clasp,pair,<robot>.<joint>...`).
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    /// A clasp's misalignment, the gripper's TCP off the probe's (um, 1-sigma per axis).
    #[arg(long, default_value_t = 10.0)]
    pub misalignment_um: f64,
    /// Encoder noise (urad, 1-sigma per joint; the default is half a count of 2^20 per turn).
    #[arg(long, default_value_t = 0.5 / 1_048_576.0 * std::f64::consts::TAU * 1e6)]
    pub encoder_noise_urad: f64,
    /// Leave out the robots' stated kinematic errors (zero offsets, link lengths).
    #[arg(long)]
    pub no_kinematic_errors: bool,
}

/// `handclasp cell-readings`.
pub(crate) fn run_cell_readings(args: &CellReadingsArgs) -> anyhow::Result<ExitCode> {
    for (name, v) in [("--misalignment-um", args.misalignment_um), ("--encoder-noise-urad", args.encoder_noise_urad)] {
        if !(v.is_finite() && v >= 0.0) {
            anyhow::bail!("{name} {v}: must be a finite number >= 0");
        }
    }
    let cell = super::load_cell(&args.cell, &[])?;
    let noise = SyntheticNoise {
        misalignment_m: args.misalignment_um * 1e-6,
        encoder_rad: args.encoder_noise_urad * 1e-6,
        kinematic_errors: !args.no_kinematic_errors,
    };
    let readings = synthetic(&cell, args.seed, &noise).with_context(|| args.cell.display().to_string())?;
    let text = write_cell_readings(&readings, &columns(&cell), &pair_indices(&cell));
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    }
    crate::output::write_atomic(&args.out, text)?;
    outln!(
        "wrote {} ({} clasps of {} pairs, no physics: inverse kinematics on the true chains)",
        args.out.display(),
        readings.len(),
        cell.pairs.len()
    );
    Ok(ExitCode::SUCCESS)
}
