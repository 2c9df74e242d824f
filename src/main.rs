//! The `handclasp` binary: parses flags, runs, maps the outcome to an exit code.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so a closed pipe (`| head`) would make every later print panic;
    // a command-line tool ends quietly instead, as the shell expects.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = handclasp::cli::Cli::parse();
    match handclasp::cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(handclasp::cli::exit_code(&e))
        }
    }
}
