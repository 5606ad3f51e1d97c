//! `tomteach study`: a study's directory — its protocol checked whole and its ledger of
//! teams (README, *Running a study*).

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

use super::{Exit, Failure};
use crate::live::record::now_ms;
use crate::persist::ledger::{Ledger, Standing};
use crate::persist::protocol::{self, Protocol};
use crate::persist::{package, study_report};
use crate::sim::design::positions;

mod power;
mod run;

#[derive(Debug, Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub command: StudyCommand,
}

#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// Write the paper's four-condition design (its protocol and texts) into a new study
    /// directory, to edit.
    #[command(after_help = "Example:\n  tomteach study init tom2-table")]
    Init {
        /// The study directory to make (it must not exist yet).
        dir: PathBuf,
    },
    /// Check a study's protocol and texts: every problem with its file and line (exit 2).
    #[command(after_help = "Example:\n  tomteach study check tom2-table")]
    Check {
        /// The study directory.
        dir: PathBuf,
    },
    /// The study's teams: done, running and to run, each team's order and state, and how
    /// often each condition has been in each position.
    #[command(after_help = "Example:\n  tomteach study status tom2-table")]
    Status {
        /// The study directory.
        dir: PathBuf,
    },
    /// Host a team of the study: the next slot of the design, or a team to continue;
    /// participants `tomteach join` and are walked through the protocol's pages and blocks.
    Run(run::RunArgs),
    /// Write the study's data as a data package: one CSV per table with its schema in
    /// `datapackage.json` (Frictionless Tabular Data Package) and a README.md codebook.
    #[command(after_help = "Example:\n  tomteach study export tom2-table --out tom2-table-data")]
    Export {
        /// The study directory.
        dir: PathBuf,
        /// The package's directory (made if missing; its files are replaced).
        #[arg(long)]
        out: PathBuf,
    },
    /// The study's answer from its data: Fig. 2a from people's data, questionnaires and
    /// response times by condition, and claims.md paired within teams.
    #[command(after_help = "Example:\n  tomteach study report tom2-table --out tom2-table-report")]
    Report {
        /// The study directory.
        dir: PathBuf,
        /// The report's directory (made if missing; its files are replaced).
        #[arg(long)]
        out: PathBuf,
    },
    /// The power of the study's claims at each number of teams: the share of simulated
    /// studies of the whole protocol, noisy simulated teachers in every seat, in which
    /// each claim PASSes (power.csv, power.png, power.svg).
    Power(power::PowerArgs),
}

/// `tomteach study`.
pub fn run_study(args: &StudyArgs) -> Result<Exit, Failure> {
    match &args.command {
        StudyCommand::Init { dir } => {
            protocol::init(dir).map_err(Failure::input)?;
            crate::outln!(
                "wrote the paper's four-condition design to {}: edit {} and the texts, then `tomteach study check {}`",
                dir.display(),
                dir.join(protocol::PROTOCOL).display(),
                dir.display()
            );
        }
        StudyCommand::Check { dir } => {
            let p = Protocol::load(dir).map_err(Failure::input)?;
            crate::outln!("{}", checked(&p));
        }
        StudyCommand::Status { dir } => {
            let (p, ledger) = open(dir)?;
            crate::out!("{}", status(&p, &ledger));
        }
        StudyCommand::Run(args) => return run::run(args),
        StudyCommand::Power(args) => return power::power(args),
        StudyCommand::Export { dir, out } => {
            let package = package::tables::build(dir, now_ms()).map_err(Failure::input)?;
            package.write(out).map_err(Failure::input)?;
            let rows: Vec<String> = (package.tables.iter())
                .map(|t| format!("{} {}", t.rows.len(), t.name))
                .collect();
            crate::outln!(
                "wrote {}: {} (validate with `frictionless validate {}`)",
                out.display(),
                rows.join(", "),
                out.join("datapackage.json").display()
            );
        }
        StudyCommand::Report { dir, out } => {
            let package = package::tables::build(dir, now_ms()).map_err(Failure::input)?;
            let written = study_report::write(&package, out).map_err(Failure::input)?;
            for c in &written.claims {
                crate::outln!("{:<14} {}", c.claim.verdict.label(), c.claim.name);
            }
            let names: Vec<String> = (written.files.iter())
                .filter_map(|f| f.file_name().map(|n| n.to_string_lossy().into_owned()))
                .collect();
            crate::outln!(
                "wrote {} from {} of {} teams (completed): {}",
                out.display(),
                written.teams.0,
                written.teams.1,
                names.join(", ")
            );
        }
    }
    Ok(Exit::Success)
}

/// The protocol and the ledger of the study in `dir`.
fn open(dir: &Path) -> Result<(Protocol, Ledger), Failure> {
    let p = Protocol::load(dir).map_err(Failure::input)?;
    let ledger = Ledger::load(dir).map_err(Failure::input)?;
    Ok((p, ledger))
}

/// What `study check` says of a protocol that can run.
fn checked(p: &Protocol) -> String {
    let people = p.seats.iter().filter(|s| **s).count();
    format!(
        "{}: ok — {} conditions ({}), {} design of {} orders, {} teams of {} ({} {}), {} pages",
        p.name,
        p.conditions.len(),
        names(&p.conditions),
        p.order.name(),
        p.design.len(),
        p.teams,
        p.seats.len(),
        people,
        if people == 1 { "person" } else { "people" },
        p.pages.len()
    )
}

fn names(conditions: &[crate::sim::Condition]) -> String {
    let n: Vec<&str> = conditions.iter().map(|c| c.name()).collect();
    n.join(", ")
}

/// `study status`: the counts, each team, and each condition's positions over the teams
/// not aborted.
fn status(p: &Protocol, ledger: &Ledger) -> String {
    let (done, running) = (
        ledger.count(Standing::Done),
        ledger.count(Standing::Running),
    );
    let to_run = p.teams.saturating_sub(done + running);
    let mut out = format!(
        "{}: done {done} · running {running} · to run {to_run} ({} teams planned, {} design of {} orders)\n",
        p.name,
        p.teams,
        p.order.name(),
        p.design.len()
    );
    if ledger.teams.is_empty() {
        out.push_str("no team yet\n");
    }
    for t in &ledger.teams {
        out.push_str(&format!(
            "{}  slot {:>2}  {:<8}{}  {}\n",
            t.code,
            t.slot + 1,
            t.standing.name(),
            if t.dry_run { "  dry run" } else { "" },
            names(&t.order)
        ));
    }
    let k = p.conditions.len();
    let orders: Vec<Vec<usize>> = (ledger.teams.iter())
        .filter(|t| t.standing != Standing::Aborted)
        .map(|t| {
            (t.order.iter())
                .filter_map(|c| p.conditions.iter().position(|x| x == c))
                .collect()
        })
        .collect();
    out.push_str("position of each condition, over the teams not aborted:\n");
    let width = p
        .conditions
        .iter()
        .map(|c| c.name().len())
        .max()
        .unwrap_or(0);
    out.push_str(&format!("  {:width$}", ""));
    for position in 1..=k {
        out.push_str(&format!(" {position:>3}"));
    }
    out.push('\n');
    for (c, row) in p.conditions.iter().zip(positions(&orders, k)) {
        out.push_str(&format!("  {:width$}", c.name()));
        for n in row {
            out.push_str(&format!(" {n:>3}"));
        }
        out.push('\n');
    }
    out
}
