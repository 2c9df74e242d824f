//! The command line: flags are parsed and validated here into ready-to-run configurations;
//! the work itself lives in the library stages.

/// `print!` that returns an error instead of panicking when stdout cannot be written (a full
/// disk behind `> file`, `> /dev/full`).
macro_rules! out {
    ($($t:tt)*) => { $crate::cli::write_stdout(format_args!($($t)*))? };
}

/// `println!` that returns an error instead of panicking when stdout cannot be written.
macro_rules! outln {
    () => { $crate::cli::write_stdout(format_args!("\n"))? };
    ($($t:tt)*) => {{ $crate::cli::write_stdout(format_args!($($t)*))?; $crate::cli::write_stdout(format_args!("\n"))? }};
}

mod calibrate;
mod cell;
mod fk;
mod plan;
mod plan_cell;
mod readings;
#[cfg(feature = "sim")]
mod run;
#[cfg(feature = "sim")]
mod stress;
#[cfg(feature = "sim")]
mod validate;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub use calibrate::CalibrateArgs;
pub use fk::FkArgs;
pub use plan::PlanArgs;
#[cfg(feature = "sim")]
pub use run::RunArgs;
#[cfg(feature = "sim")]
pub use stress::{StressArgs, StressSub};
#[cfg(feature = "sim")]
pub use validate::ValidateArgs;

/// Exit code for bad input (the file, line or field is named in the message).
pub const EXIT_BAD_INPUT: u8 = 2;
/// Exit code when a calibration misses its tolerance, or too few clasps survived to calibrate.
pub const EXIT_TOLERANCE: u8 = 1;
/// Exit code when the simulation itself failed (it diverged).
pub const EXIT_SIM_FAILED: u8 = 3;

/// The exit code of an error: 1 for a simulation outcome that gave no calibration, 3 for a
/// diverging simulation, 2 (bad input) for everything else.
pub fn exit_code(e: &anyhow::Error) -> u8 {
    #[cfg(feature = "sim")]
    if let Some(r) = e.chain().find_map(|c| c.downcast_ref::<crate::run::RunError>()) {
        return match r.kind() {
            crate::run::RunFailure::BadInput => EXIT_BAD_INPUT,
            crate::run::RunFailure::Outcome => EXIT_TOLERANCE,
            crate::run::RunFailure::Simulation => EXIT_SIM_FAILED,
        };
    }
    #[cfg(feature = "sim")]
    if let Some(crate::sim::SimError::Diverged { .. }) =
        e.chain().find_map(|c| c.downcast_ref::<crate::sim::SimError>())
    {
        return EXIT_SIM_FAILED;
    }
    #[cfg(not(feature = "sim"))]
    let _ = e; // without the testbed every error is bad input
    EXIT_BAD_INPUT
}

/// handclasp: base-frame calibration of coordinated robots by handclasps.
#[derive(Debug, Parser)]
#[command(name = "handclasp", version, about, long_about = None)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Calibrate base_a_from_base_b from clasp point pairs or joint readings.
    Calibrate(Box<CalibrateArgs>),
    /// A cell's clasp readings without physics (inverse kinematics on the true chains).
    CellReadings(Box<cell::CellReadingsArgs>),
    /// Forward kinematics of one robot (check a URDF against the pendant).
    Fk(FkArgs),
    /// Plan clasps for accuracy before the robots move (candidates, collisions, design criteria).
    Plan(Box<PlanArgs>),
    /// Find the clasps in joint streams (a ROS 2 bag or a timestamped log) and write readings.
    Readings(Box<readings::ReadingsArgs>),
    /// Run a scene in the physics testbed and calibrate from its readings.
    #[cfg(feature = "sim")]
    Run(RunArgs),
    /// Stress campaigns: seeded scene runs over swept scene keys.
    #[cfg(feature = "sim")]
    Stress(StressArgs),
    /// Canonical contact and compliance experiments at a scene's physics, against mechanics.
    #[cfg(feature = "sim")]
    Validate(ValidateArgs),
}

/// Why stdout could not be written.
#[derive(Debug, thiserror::Error)]
#[error("stdout: cannot write the output")]
pub struct StdoutError(#[source] std::io::Error);

/// Writes to stdout, an error (not a panic) when it cannot be written.
pub fn write_stdout(args: std::fmt::Arguments<'_>) -> Result<(), StdoutError> {
    use std::io::Write as _;
    std::io::stdout().lock().write_fmt(args).map_err(StdoutError)
}

/// Runs a parsed command line. Errors are bad input (exit code 2); a missed tolerance is `Ok(1)`.
/// Stdout is flushed before the command counts as done: a full disk is an error (exit 2).
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let code = run_command(cli)?;
    use std::io::Write as _;
    std::io::stdout().flush().map_err(StdoutError)?;
    Ok(code)
}

/// Whether a scene argument names a cell file (robots by name) rather than a two-robot scene.
/// [`crate::scene::load_scene`], saying the reader's notes (a key under its former name).
fn load_scene(
    path: &std::path::Path,
    overrides: &[(String, String)],
) -> Result<crate::scene::Scene, crate::scene::SceneError> {
    let scene = crate::scene::load_scene(path, overrides)?;
    say_notes(path, &scene.notes);
    Ok(scene)
}

/// [`crate::scene::cell::load_cell_with`], saying the reader's notes likewise.
fn load_cell(
    path: &std::path::Path,
    overrides: &[(String, String)],
) -> Result<crate::scene::cell::Cell, crate::scene::SceneError> {
    let cell = crate::scene::cell::load_cell_with(path, overrides)?;
    say_notes(path, &cell.notes);
    Ok(cell)
}

/// The reader's notes on a scene or cell file, on stderr.
fn say_notes(path: &std::path::Path, notes: &[String]) {
    for n in notes {
        eprintln!("note: {}: {n}", path.display());
    }
}

fn is_cell_file(path: &std::path::Path) -> bool {
    std::fs::read_to_string(path).is_ok_and(|t| crate::scene::cell::is_cell(&t))
}

fn run_command(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Calibrate(args) => match &args.cell {
            Some(file) => cell::run_cell(&args, file),
            None => calibrate::run(&args),
        },
        Command::CellReadings(args) => cell::run_cell_readings(&args),
        Command::Fk(args) => fk::run(&args),
        Command::Plan(args) if is_cell_file(&args.scene) => plan_cell::run(&args),
        Command::Plan(args) => plan::run(&args),
        Command::Readings(args) => readings::run(&args),
        #[cfg(feature = "sim")]
        Command::Run(args) => run::run(&args),
        #[cfg(feature = "sim")]
        Command::Stress(args) => stress::run(&args),
        #[cfg(feature = "sim")]
        Command::Validate(args) => validate::run(&args),
    }
}
