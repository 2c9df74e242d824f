//! The `handclasp` binary: parses flags, runs, maps the outcome to an exit code.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = handclasp::cli::Cli::parse();
    match handclasp::cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(handclasp::cli::exit_code(&e))
        }
    }
}
