//! The `handclasp` binary: parses flags, runs, maps the outcome to an exit code.

use std::process::ExitCode;

use clap::Parser as _;

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so a closed pipe (`| head`) would make every later print panic;
    // a command-line tool ends quietly instead, as the shell expects.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = match handclasp::cli::Cli::try_parse() {
        Ok(cli) => cli,
        // help, version and usage errors as clap prints them, but a stdout that cannot take
        // them (a full disk) is an error (exit 2), not a silent success
        Err(e) => {
            use std::io::Write as _;
            let printed = e.print().and_then(|()| std::io::stdout().flush());
            if let Err(io) = printed {
                eprintln!("error: stdout: cannot write the output: {io}");
                return ExitCode::from(handclasp::cli::EXIT_BAD_INPUT);
            }
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(handclasp::cli::EXIT_BAD_INPUT));
        }
    };
    match handclasp::cli::run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(handclasp::cli::exit_code(&e))
        }
    }
}
