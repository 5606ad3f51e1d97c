//! The `tomteach` binary: parse, run, map errors to the exit codes of DESIGN §4.

use std::process::ExitCode;

use clap::Parser;
use tomteach::cli::{run_sim, Cli, Command};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let result = match &cli.command {
        None => {
            println!(
                "tomteach {}: the teaching console is not built yet.\n\
                 The headless study runs today: `tomteach sim fig2a --out results` (see --help).",
                env!("CARGO_PKG_VERSION")
            );
            return ExitCode::SUCCESS;
        }
        Some(Command::Sim(args)) => run_sim(args),
    };
    match result {
        Ok(exit) => ExitCode::from(exit as u8),
        Err(failure) => {
            eprintln!("tomteach: error: {}", failure.message);
            ExitCode::from(failure.code)
        }
    }
}
