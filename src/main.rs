//! The `tomteach` binary: parse, run, map errors to the exit codes of docs/contracts.md.

use std::process::ExitCode;

use clap::Parser;
use tomteach::cli::demo::run_demo;
use tomteach::cli::live::{run_host, run_join, run_play_joined};
use tomteach::cli::sim::run_sim;
use tomteach::cli::study::run_study;
use tomteach::cli::{run_console, run_export, run_inspect, run_play, Cli, Command};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { 2 } else { 0 });
        }
    };
    let result = match &cli.command {
        None => run_console(&cli.session),
        Some(Command::Sim(args)) => run_sim(args),
        Some(Command::Play(args)) if args.join.is_some() => run_play_joined(args),
        Some(Command::Play(args)) => run_play(args),
        Some(Command::Inspect(args)) => run_inspect(args),
        Some(Command::Export(args)) => run_export(args),
        Some(Command::Demo(args)) => run_demo(args),
        Some(Command::Host(args)) => run_host(args),
        Some(Command::Join(args)) => run_join(args),
        Some(Command::Study(args)) => run_study(args),
    };
    match result {
        Ok(exit) => ExitCode::from(exit as u8),
        Err(failure) => {
            tomteach::errln!("tomteach: error: {}", failure.message);
            ExitCode::from(failure.code)
        }
    }
}
