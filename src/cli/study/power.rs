//! `tomteach study power`: the power of the study's claims at a number of teams, from
//! simulated studies of the whole protocol ([`crate::persist::study_power`]).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use clap::Args;

use crate::cli::sim::Bar;
use crate::cli::{Exit, Failure};
use crate::persist::study_power::{run, PowerOptions, PowerSettings};
use crate::sim::batch::Shard;
use crate::sim::power::PowerRow;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  tomteach study power tom2-table --teams 4,8,12,16,24 --sims 200 --out tom2-power\n  tomteach study power tom2-table --teams 4,8 --sims 200 --shard 1/4 --out tom2-power   (… then, once the 4 shards are done: the same with --merge)"
)]
pub struct PowerArgs {
    /// The study directory.
    pub dir: PathBuf,
    /// The numbers of teams to judge the claims at, each a whole number of the design's
    /// orders; a study of n teams is the first n teams of the largest.
    #[arg(long, value_name = "N,..", value_delimiter = ',', required = true)]
    pub teams: Vec<usize>,
    /// Simulated studies (each of as many teams as the largest of --teams).
    #[arg(long, value_name = "S")]
    pub sims: usize,
    /// The output directory (made if missing; a run with other settings into it is
    /// refused, the same settings resume it).
    #[arg(long)]
    pub out: PathBuf,
    /// The simulated teachers' rationality β, or inf for noiseless ones [default: what the
    /// learner assumes of people, the protocol's human rationality].
    #[arg(long, value_name = "β|inf", value_parser = parse_beta, allow_negative_numbers = true)]
    pub teacher_rationality: Option<Beta>,
    /// The probability a simulated teacher skips a query (no answer), from 0 to below 1.
    #[arg(
        long,
        value_name = "P",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub teacher_skip: f64,
    /// Worker threads [default: all cores]; results do not depend on it.
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..))]
    pub jobs: Option<u64>,
    /// Play only simulations i with (i − 1) mod N = K − 1, into the same --out as the
    /// other shards.
    #[arg(long, value_name = "K/N", value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// Play nothing: write power.csv and the figure from the simulations in --out (every
    /// one must be there).
    #[arg(long, conflicts_with = "shard")]
    pub merge: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// A rationality β; `None` is noiseless (`inf`).
#[derive(Debug, Clone, Copy)]
pub struct Beta(Option<f64>);

fn parse_beta(s: &str) -> Result<Beta, String> {
    if s == "inf" {
        return Ok(Beta(None));
    }
    match s.parse::<f64>() {
        Ok(b) if b.is_finite() && b > 0.0 => Ok(Beta(Some(b))),
        _ => Err(format!(
            "'{s}' is not a rationality: a number above 0, or inf"
        )),
    }
}

/// `tomteach study power`.
pub fn power(args: &PowerArgs) -> Result<Exit, Failure> {
    let settings = PowerSettings {
        teams: args.teams.clone(),
        sims: args.sims,
        rationality: args.teacher_rationality.map(|b| b.0),
        skip: args.teacher_skip,
    };
    let interrupt = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Registration fails only for forbidden signals, which these are not.
        let _ = signal_hook::flag::register(signal, Arc::clone(&interrupt));
    }
    let progress = Bar::new(args.quiet, "power", "simulated studies");
    let jobs = args.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let options = PowerOptions {
        jobs,
        shard: args.shard,
        merge: args.merge,
        interrupt: &interrupt,
        progress: &progress,
    };
    let outcome = run(&args.dir, &args.out, &settings, &options).map_err(Failure::input)?;
    if outcome.interrupted {
        crate::errln!(
            "tomteach: interrupted; {} of {} simulated studies are in {} (run the same command again to resume)",
            outcome.on_disk,
            outcome.sims,
            args.out.join("sims").display()
        );
        return Ok(Exit::Interrupted);
    }
    match &outcome.rows {
        Some(rows) => {
            crate::out!("{}", table(rows));
            crate::outln!(
                "wrote {}, power.png and power.svg ({} simulated studies; {} played now)",
                args.out.join("power.csv").display(),
                outcome.sims,
                outcome.played
            );
        }
        None => crate::outln!(
            "played {} of this shard's {} simulated studies; {} of {} are in {}: power.csv is written when all are (then run with --merge)",
            outcome.played,
            outcome.mine,
            outcome.on_disk,
            outcome.sims,
            args.out.join("sims").display()
        ),
    }
    Ok(Exit::Success)
}

/// The power table as printed: a line per claim, each number of teams with its interval.
fn table(rows: &[PowerRow]) -> String {
    let mut out = String::from("power: the share of simulated studies in which the claim PASSes, with its Wilson 95% interval\n");
    let mut claims: Vec<&str> = Vec::new();
    for r in rows {
        if !claims.contains(&r.claim.as_str()) {
            claims.push(&r.claim);
        }
    }
    let width = claims.iter().map(|c| c.len()).max().unwrap_or(0);
    for c in claims {
        let of: Vec<&PowerRow> = rows.iter().filter(|r| r.claim == c).collect();
        if of.iter().all(|r| r.power.is_none()) {
            out.push_str(&format!("  {c:width$}  not applicable\n"));
            continue;
        }
        let cells: Vec<String> = (of.iter())
            .map(|r| match r.power {
                Some((p, lo, hi)) => format!("{} teams {p:.2} [{lo:.2}, {hi:.2}]", r.teams),
                None => format!("{} teams not applicable", r.teams),
            })
            .collect();
        out.push_str(&format!("  {c:width$}  {}\n", cells.join(" · ")));
    }
    out
}
