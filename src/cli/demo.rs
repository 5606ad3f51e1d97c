//! `tomteach demo`: the console for a class. Every seat is simulated and play starts on
//! launch at the console's pace; `C` cycles the five conditions and `R` restarts with a
//! new seed; `--compare A,B` plays two conditions side by side on the same seed, target and
//! prior; `--big` is the projector layout. Autosaved only with `--save-dir` (two files with
//! `--compare`, one per condition).

use clap::Args;

use super::{open_session, Exit, Failure};
use crate::persist::paths;
use crate::sim::session::SeatKind;
use crate::sim::Condition;
use crate::tui::args::{parse_condition, parse_seats, ConsoleSetup, SessionArgs};
use crate::tui::options::Mode;
use crate::tui::Ending;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  tomteach demo --dims 3\n  tomteach demo --compare mean,tom2 --big"
)]
pub struct DemoArgs {
    /// Two conditions side by side on the same seed, target and prior (e.g. mean,tom2).
    #[arg(long, value_name = "A,B", value_delimiter = ',', value_parser = parse_condition)]
    pub compare: Option<Vec<Condition>>,
    /// The projector layout: the belief map and the charts large, fewer and bigger labels.
    #[arg(long)]
    pub big: bool,
    /// Session flags, as for the console (every seat plays simulated).
    #[command(flatten)]
    pub session: SessionArgs,
}

/// The demo's setup from its flags: four simulated seats unless `--seats` says otherwise
/// (each seat then simulated, keeping its name), demo mode, playing.
pub fn demo_setup(args: &DemoArgs) -> Result<(ConsoleSetup, Option<std::path::PathBuf>), Failure> {
    if args.session.resume.is_some() {
        return Err(Failure::input("--resume: a demo starts a fresh session"));
    }
    if args.session.mode == Some(Mode::Study) {
        return Err(Failure::input(
            "--mode: a demo shows everything (demo mode)",
        ));
    }
    let mut session = args.session.clone();
    if session.seats.is_none() {
        session.seats = Some(parse_seats("sim,sim,sim,sim").map_err(Failure::input)?);
    }
    let (mut setup, _, save) = open_session(&session, false)?;
    for seat in &mut setup.config.seats {
        seat.kind = SeatKind::Simulated;
        seat.rationality = None;
    }
    setup.options.mode = Mode::Demo;
    setup.options.demo = true;
    setup.options.big = args.big;
    setup.options.paused = false;
    Ok((setup, save))
}

/// The two setups of `--compare A,B`: the demo's setup with each condition, the same seed,
/// target and prior (the prior and a drawn target depend on the seed, never on the
/// condition), each with its own save when autosaving.
pub fn compare_setups(
    args: &DemoArgs,
    pair: &[Condition],
) -> Result<[(ConsoleSetup, Option<std::path::PathBuf>); 2], Failure> {
    let [a, b] = pair else {
        return Err(Failure::input(format!(
            "--compare: two conditions, e.g. mean,tom2 (got {})",
            pair.len()
        )));
    };
    if a == b {
        return Err(Failure::input(format!(
            "--compare: two different conditions (got {a} twice)"
        )));
    }
    let (mut first, save) = demo_setup(args)?;
    let mut second = first.clone();
    first.config.condition = *a;
    second.config.condition = *b;
    let second_save = save
        .as_ref()
        .and_then(|p| p.parent())
        .map(paths::new_save_path);
    Ok([(first, save), (second, second_save)])
}

/// Runs `tomteach demo`.
pub fn run_demo(args: &DemoArgs) -> Result<Exit, Failure> {
    let result = match &args.compare {
        None => {
            let (setup, save) = demo_setup(args)?;
            crate::tui::run(setup, None, save.as_deref(), None)
        }
        Some(pair) => {
            let [(a, sa), (b, sb)] = compare_setups(args, pair)?;
            crate::tui::compare::run_compare([a, b], [sa.as_deref(), sb.as_deref()])
        }
    };
    match result {
        Ok(Ending::Quit) => Ok(Exit::Success),
        Ok(Ending::Signal | Ending::HungUp) => Ok(Exit::Interrupted),
        Ok(Ending::Failed) => Err(Failure {
            code: 1,
            message: "the demo stopped".into(),
        }),
        Err(crate::tui::ConsoleError::Failed(m)) => Err(Failure {
            code: 1,
            message: format!("the demo stopped: {m}"),
        }),
        Err(crate::tui::ConsoleError::Input(m)) => Err(Failure::input(m)),
        Err(crate::tui::ConsoleError::Io(e)) => Err(Failure {
            code: 1,
            message: format!("terminal: {e}"),
        }),
    }
}
