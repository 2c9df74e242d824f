//! `handclasp calibrate`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context as _;
use clap::{Args, ValueEnum};

use crate::calib::{CAUCHY_DEFAULT, CalibOptions, HUBER_DEFAULT, Loss, Method, RefineOptions, calibrate};
use crate::report::{calibration_json, text_report};

/// Robust loss of the `refined` method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LossArg {
    /// Huber (default), threshold 2.80 robust sigmas.
    Huber,
    /// Cauchy, scale 4.03 robust sigmas: gross outliers lose nearly all weight.
    Cauchy,
    /// Plain least squares.
    Squared,
}

/// Calibrate base_a_from_base_b from clasp point pairs.
#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  handclasp calibrate --points tests/data/example_points.csv --method refined --json out/result.json"
)]
pub struct CalibrateArgs {
    /// Point-pair CSV with header `clasp,a_x_m,a_y_m,a_z_m,b_x_m,b_y_m,b_z_m` (optional `,weight`):
    /// each row is one clasp point in base A and in base B, metres.
    #[arg(long, value_name = "FILE.csv")]
    pub points: PathBuf,
    /// Solver: gan-dai (the paper), horn, svd, or refined (robust Levenberg–Marquardt, default).
    #[arg(long, default_value = "refined", value_parser = parse_method)]
    pub method: Method,
    /// Per-axis noise of each measured point (mm), in A and B alike; estimated from the residuals if omitted.
    #[arg(long, value_name = "S")]
    pub sigma_mm: Option<f64>,
    /// Robust loss of the refined method.
    #[arg(long, value_enum, default_value_t = LossArg::Huber)]
    pub loss: LossArg,
    /// Write the result as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
}

fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

impl CalibrateArgs {
    /// The calibration options these flags ask for.
    pub fn options(&self) -> anyhow::Result<CalibOptions> {
        let sigma_point_m = match self.sigma_mm {
            Some(s) if !(s.is_finite() && s > 0.0) => {
                anyhow::bail!("--sigma-mm must be a positive number of millimetres, got {s}")
            }
            Some(s) => Some(s * 1e-3),
            None => None,
        };
        let loss = match self.loss {
            LossArg::Huber => Loss::Huber(HUBER_DEFAULT),
            LossArg::Cauchy => Loss::Cauchy(CAUCHY_DEFAULT),
            LossArg::Squared => Loss::Squared,
        };
        Ok(CalibOptions { method: self.method, sigma_point_m, refine: RefineOptions { loss, ..Default::default() } })
    }
}

pub(crate) fn run(args: &CalibrateArgs) -> anyhow::Result<ExitCode> {
    let options = args.options()?;
    let pairs = crate::data::read_points(&args.points)?;
    let cal = calibrate(&pairs, &options).with_context(|| format!("{}: calibration refused", args.points.display()))?;
    print!("{}", text_report(&cal));
    if let Some(path) = &args.json {
        crate::report::write_json(path, &calibration_json(&cal))?;
        println!("wrote {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
