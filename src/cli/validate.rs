//! `handclasp validate`: the scene's contact and compliance physics against mechanics.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::load_scene;
use crate::validate::validate_with_progress;

/// Run canonical experiments (a block's slip onset and hold drift, the grip force, B's float
/// compliance and A's stiffness per axis, the clasp's pull-out, hold drift and centring) with
/// the scene's physics, each against its closed-form prediction. Exit 0 when all pass, 1 when
/// one fails.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  handclasp validate                                     (the default scene's physics)
  handclasp validate scenes/slip.toml --set physics.finger_friction=1.0 --json out/validate.json")]
pub struct ValidateArgs {
    /// Scene file whose physics, controller and gripper settings are used.
    #[arg(default_value = "scenes/default.toml")]
    pub scene: PathBuf,
    /// Override a scene value by its dotted key (repeatable), as for `run`.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = crate::scene::parse_override)]
    pub set: Vec<(String, String)>,
    /// Also write the results as JSON here.
    #[arg(long, value_name = "OUT.json")]
    pub json: Option<PathBuf>,
}

pub(crate) fn run(args: &ValidateArgs) -> anyhow::Result<ExitCode> {
    let scene = load_scene(&args.scene, &args.set)?;
    use std::io::IsTerminal as _;
    let terminal = std::io::stderr().is_terminal();
    let settings = crate::validate::ValidateSettings::of(&scene);
    let report = validate_with_progress(&settings, &mut |stage, k, n| {
        if terminal {
            eprint!("\r\x1b[2Kvalidate {}/{n}: {stage}", k + 1);
        } else {
            eprintln!("validate {}/{n}: {stage}", k + 1);
        }
    });
    if terminal {
        eprintln!();
    }
    // a setting the testbed refuses: named on the scene file's line
    let report = report.map_err(|e| e.located(&scene))?;
    out!("{}", crate::report::validate_table(&report));
    if let Some(path) = &args.json {
        crate::output::write_atomic(path, crate::report::validate_json(&report)?)?;
        outln!("wrote {}", path.display());
    }
    Ok(if report.pass() { ExitCode::SUCCESS } else { ExitCode::from(super::EXIT_TOLERANCE) })
}
