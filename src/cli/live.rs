//! `tomteach host` and `tomteach join`: a session with every teacher at their own
//! terminal (see `live` and `tui::hosting`).

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::{open_session, Exit, Failure, PlayArgs};
use crate::live::acceptor::Limits;
use crate::live::access::{lookup_group, Access};
use crate::live::protocol::ToClient;
use crate::live::socket::{
    default_dir, discover, find_session, join_dirs, not_for_this_user, socket_path, Found,
};
use crate::sim::session::Reveal;
use crate::tui::args::SessionArgs;
use crate::tui::hosting::{
    run_host as host_terminal, run_join as join_terminal, run_picker as pick_terminal, HostPlan,
};
use crate::tui::join::{list, JoinError, Joined, SeatPicker};
use crate::tui::terminal::Opened;
use crate::tui::{ConsoleError, Ending};

/// What join clients see.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Clients {
    /// Each seat sees only its own turns, statements and model error.
    Study,
    /// Every client sees everything (a classroom).
    Demo,
}

#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  tomteach host --name pilot-3 --seats human:Ana,human:Ben,sim,sim --condition tom2 --scenario table\nParticipants then run `tomteach join pilot-3 --seat Ana` (over `ssh -t`)."
)]
pub struct HostArgs {
    /// The session's name; participants join it by this name.
    #[arg(long, default_value = "tomteach")]
    pub name: String,
    /// The socket to listen on [default: NAME.sock in the runtime directory].
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
    /// Let the members of this group join (their own logins): modes 0770/0660.
    #[arg(long, value_name = "GROUP")]
    pub group: Option<String>,
    /// What join clients see.
    #[arg(long, value_enum, default_value = "study")]
    pub clients: Clients,
    /// With --clients demo: how many read-only viewers (`tomteach join NAME --watch`).
    #[arg(long, value_name = "N", default_value_t = 64)]
    pub max_watchers: usize,
    /// Seconds a joined terminal may go unheard before its seat is freed (for tests).
    #[arg(long, value_name = "SECS", default_value_t = 30, hide = true, value_parser = clap::value_parser!(u64).range(1..))]
    pub heartbeat_timeout: u64,
    /// With --clients study: what a participant is shown of the learner, comma-separated:
    /// alignment (the learner's alignment over rounds, which moves in every seat's turn),
    /// learner-state (how the learner took the participant's own answers) [default: neither].
    #[arg(long, value_name = "ITEMS", value_parser = parse_show)]
    pub show: Option<Reveal>,
    #[command(flatten)]
    pub session: SessionArgs,
}

#[derive(Debug, Args)]
#[command(after_help = "Examples:\n  tomteach join pilot-3 --seat Ana\n  tomteach join --list")]
pub struct JoinArgs {
    /// The session to join (may be left out while one session runs).
    pub name: Option<String>,
    /// The seat: a name or a number from 1.
    #[arg(long, value_name = "NAME|N")]
    pub seat: Option<String>,
    /// The host's socket [default: found by NAME].
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
    /// In a study: the name the others' screens call you by ("waiting for Ana …"),
    /// kept only in the study's key of names, never in its data.
    #[arg(long = "as", value_name = "NAME", conflicts_with_all = ["list", "watch"])]
    pub shown_as: Option<String>,
    /// Replace a terminal that holds the seat.
    #[arg(long)]
    pub take_over: bool,
    /// List the sessions on this machine, their seats and who is attached.
    #[arg(long)]
    pub list: bool,
    /// Watch a classroom session (a host started with --clients demo): no seat, read-only.
    #[arg(long, conflicts_with_all = ["seat", "take_over"])]
    pub watch: bool,
    /// Also look in this directory: where a host another user started with --group
    /// listens (/tmp/tomteach-UID).
    #[arg(long, value_name = "DIR")]
    pub dir: Option<PathBuf>,
}

fn parse_show(list: &str) -> Result<Reveal, crate::sim::session::UnknownItem> {
    Reveal::parse(list)
}

/// `tomteach host`.
pub fn run_host(args: &HostArgs) -> Result<Exit, Failure> {
    if args.show.is_some() && args.clients == Clients::Demo {
        return Err(Failure::input(
            "--show: only with --clients study (demo clients are shown everything)",
        ));
    }
    let group = args
        .group
        .as_deref()
        .map(lookup_group)
        .transpose()
        .map_err(Failure::input)?;
    let access = Access {
        group,
        ..Access::owner_only()
    };
    let socket = match &args.socket {
        Some(p) => p.clone(),
        None => socket_path(&default_dir(group.is_some()), &args.name)
            .map_err(|e| Failure::input(format!("--name: {e}")))?,
    };
    let (setup, resumed, save) = open_session(&args.session.with_fresh_seed(), true)?;
    let seed = resumed
        .as_ref()
        .map_or(setup.config.seed, |s| s.config().seed);
    let resume = save.as_deref().map(|path| host_resume_command(args, path));
    let plan = HostPlan {
        name: args.name.clone(),
        socket,
        access,
        demo: args.clients == Clients::Demo,
        max_watchers: args.max_watchers,
        limits: Limits {
            heartbeat: std::time::Duration::from_secs(args.heartbeat_timeout),
            ..Limits::default()
        },
        reveal: args.show.unwrap_or_default(),
        resume: resume.clone(),
    };
    if !host_quit(host_terminal(setup, resumed, save.as_deref(), plan, None))? {
        return Ok(Exit::Interrupted);
    }
    if let (Some(path), Some(resume)) = (&save, &resume) {
        crate::outln!(
            "The session (seed {seed}) is saved in {}. Resume it with: {resume}",
            path.display(),
        );
    }
    Ok(Exit::Success)
}

/// How a host's terminal ended: `true` when the experimenter quit, `false` after a signal
/// or a hang-up (exit 130); a failure otherwise.
pub(super) fn host_quit(result: Result<Ending, ConsoleError>) -> Result<bool, Failure> {
    match result {
        Ok(Ending::Quit) => Ok(true),
        Ok(Ending::Signal | Ending::HungUp) => Ok(false),
        Ok(Ending::Failed) => Err(Failure {
            code: 1,
            message: "the session stopped".into(),
        }),
        Err(e) => Err(console_failure(e)),
    }
}

/// What `join` finds where it looks (its own directories and `--dir`).
fn sessions(args: &JoinArgs) -> (Vec<PathBuf>, Found) {
    let dirs = join_dirs(args.dir.as_deref());
    let found = discover(&dirs);
    (dirs, found)
}

/// The command that resumes, as it was hosted, the session `args` host and save at `save`:
/// every flag it needs (the name, the socket, the group, what clients see, the save
/// directory — `--resume latest` alone would look in the default one — and the display
/// flags), with the save named by its path.
pub fn host_resume_command(args: &HostArgs, save: &std::path::Path) -> String {
    use super::{path_word, shell_word};
    let mut words = vec!["tomteach host --name".to_string(), shell_word(&args.name)];
    if let Some(socket) = &args.socket {
        words.extend(["--socket".into(), path_word(socket)]);
    }
    if let Some(group) = &args.group {
        words.extend(["--group".into(), shell_word(group)]);
    }
    if args.clients == Clients::Demo {
        words.extend(["--clients".into(), "demo".into()]);
    }
    // What participants are shown is the protocol's choice: a resumed session keeps it.
    if let Some(show) = args.show {
        let items: Vec<&str> = [show.alignment, show.learner_state]
            .iter()
            .zip(Reveal::ITEMS)
            .filter_map(|(&on, item)| on.then_some(item))
            .collect();
        words.extend(["--show".into(), shell_word(&items.join(","))]);
    }
    if args.max_watchers != 64 {
        words.extend(["--max-watchers".into(), args.max_watchers.to_string()]);
    }
    let s = &args.session;
    if let Some(theme) = &s.theme {
        words.extend(["--theme".into(), shell_word(theme)]);
    }
    if let Some(keys) = &s.keys {
        words.extend(["--keys".into(), path_word(keys)]);
    }
    if let Some(dir) = &s.save_dir {
        words.extend(["--save-dir".into(), path_word(dir)]);
    }
    words.extend(["--resume".into(), path_word(save)]);
    words.join(" ")
}

/// The socket `args` names.
fn find(args: &JoinArgs) -> Result<PathBuf, Failure> {
    if let Some(p) = &args.socket {
        return Ok(p.clone());
    }
    let (dirs, found) = sessions(args);
    match &args.name {
        Some(name) => find_session(&found, &dirs, name).map_err(Failure::input),
        None => match &found.running[..] {
            [(_, p)] => Ok(p.clone()),
            [] => Err(Failure::input(
                match (&found.denied[..], &found.unreadable[..]) {
                    ([(name, p), ..], _) => format!(
                        "a session \"{name}\" is running at {}, but this user may not join it",
                        p.display()
                    ),
                    (_, [(dir, _), ..]) => format!(
                        "no session found: {} cannot be read by this user{}",
                        dir.display(),
                        not_for_this_user(dir)
                    ),
                    _ => "no session is running on this machine".to_string(),
                },
            )),
            many => Err(Failure::input(format!(
                "several sessions are running ({}): name one",
                many.iter()
                    .map(|(n, _)| n.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ))),
        },
    }
}

/// `tomteach join`.
pub fn run_join(args: &JoinArgs) -> Result<Exit, Failure> {
    if args.list {
        let (_, found) = sessions(args);
        for (dir, why) in &found.unreadable {
            crate::outln!(
                "{}: cannot be read by this user ({why}){}",
                dir.display(),
                not_for_this_user(dir)
            );
        }
        for (name, path) in &found.denied {
            crate::outln!(
                "{name}  ({}): a session this user may not join",
                path.display()
            );
        }
        for (name, path) in &found.running {
            crate::outln!("{name}  ({})", path.display());
            if let Ok(ToClient::Roster { seats, .. }) = list(path) {
                for (i, s) in seats.iter().enumerate() {
                    let who = match (&s.attached, s.kind) {
                        (_, crate::sim::session::SeatKind::Simulated) => "simulated".to_string(),
                        (None, _) => "free".to_string(),
                        (Some(a), _) => format!(
                            "attached (uid {}) since {}",
                            a.uid,
                            crate::live::record::clock(a.since_ms)
                        ),
                    };
                    crate::outln!("  {} {}: {who}", i + 1, s.name);
                }
            }
        }
        return Ok(Exit::Success);
    }
    let path = find(args)?;
    let options = SessionArgs::default()
        .resolve()
        .map_err(Failure::input)?
        .options;
    if args.watch {
        let joined = Joined::watch(&path, options).map_err(|e| match e {
            JoinError::Refused { reason, .. } => Failure::input(format!("--watch: {reason}")),
            other => Failure {
                code: 1,
                message: other.to_string(),
            },
        })?;
        let message = join_terminal(&mut open_terminal()?, joined).map_err(console_failure)?;
        crate::outln!("tomteach: {message}");
        return Ok(Exit::Success);
    }
    let seat = match &args.seat {
        Some(s) => s.clone(),
        None => {
            let picker = match list(&path) {
                Ok(ToClient::Roster { session, seats }) => SeatPicker::new(&session, &seats),
                _ => SeatPicker::new("", &[]),
            };
            match &picker.free[..] {
                [(_, one)] => one.clone(),
                [] => return Err(Failure::input("no free person seat in this session")),
                many if !std::io::stdin().is_terminal() => {
                    return Err(Failure::input(format!(
                        "choose a seat with --seat: free person seats are {}",
                        many.iter()
                            .map(|(_, n)| n.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )))
                }
                _ => {
                    let roster = || match list(&path) {
                        Ok(ToClient::Roster { seats, .. }) => Some(seats),
                        _ => None,
                    };
                    let take = |seat: &str| {
                        let mut joined = Joined::attach(&path, seat, false, options.clone())?;
                        if let Some(name) = &args.shown_as {
                            joined.call_me(name)?;
                        }
                        Ok(joined)
                    };
                    let mut opened = open_terminal()?;
                    let picked = pick_terminal(&mut opened, picker, &options, roster, take)
                        .map_err(console_failure)?;
                    match picked {
                        Some(joined) => {
                            let message =
                                join_terminal(&mut opened, joined).map_err(console_failure)?;
                            crate::outln!("tomteach: {message}");
                            return Ok(Exit::Success);
                        }
                        None => {
                            drop(opened);
                            crate::outln!("tomteach: you left without taking a seat");
                            return Ok(Exit::Success);
                        }
                    }
                }
            }
        }
    };
    let mut joined =
        Joined::attach(&path, &seat, args.take_over, options).map_err(refused(&seat))?;
    if let Some(name) = &args.shown_as {
        joined.call_me(name).map_err(refused(&seat))?;
    }
    let message = join_terminal(&mut open_terminal()?, joined).map_err(console_failure)?;
    crate::outln!("tomteach: {message}");
    Ok(Exit::Success)
}

/// A join to seat `seat` that failed.
fn refused(seat: &str) -> impl Fn(JoinError) -> Failure + '_ {
    move |e| match e {
        JoinError::Refused { reason, .. } => Failure::input(format!("--seat {seat}: {reason}")),
        other => Failure {
            code: 1,
            message: other.to_string(),
        },
    }
}

/// This terminal, opened for a joined seat's screens (the picker's, then the seat's).
fn open_terminal() -> Result<Opened, Failure> {
    Opened::open(None).map_err(|e| console_failure(ConsoleError::Io(e)))
}

fn console_failure(e: ConsoleError) -> Failure {
    match e {
        ConsoleError::Input(m) => Failure::input(m),
        ConsoleError::Io(e) => Failure {
            code: 1,
            message: format!("terminal: {e}"),
        },
        ConsoleError::Failed(m) => Failure {
            code: 1,
            message: m,
        },
    }
}

/// `tomteach play --join NAME --seat S SCRIPT`: the script played as a participant.
pub fn run_play_joined(args: &PlayArgs) -> Result<Exit, Failure> {
    let (Some(name), Some(seat)) = (&args.join, &args.seat) else {
        return Err(Failure::input("--join needs --seat NAME|N"));
    };
    let text = std::fs::read_to_string(&args.script).map_err(|e| {
        Failure::input(format!(
            "cannot read the script {}: {e}",
            args.script.display()
        ))
    })?;
    let script = crate::script::parse::parse(&args.script, &text).map_err(Failure::input)?;
    let path = find(&JoinArgs {
        name: Some(name.clone()),
        seat: None,
        socket: None,
        shown_as: None,
        take_over: false,
        list: false,
        watch: false,
        dir: args.dir.clone(),
    })?;
    let options = SessionArgs::default()
        .resolve()
        .map_err(Failure::input)?
        .options;
    let mut joined = Joined::attach(&path, seat, false, options).map_err(|e| match e {
        JoinError::Refused { reason, .. } => Failure::input(format!("--seat {seat}: {reason}")),
        other => Failure {
            code: 1,
            message: other.to_string(),
        },
    })?;
    let result = crate::script::run::play(&script, &mut joined);
    joined.leave();
    result.map(|()| Exit::Success).map_err(|e| Failure {
        code: e.code(),
        message: e.to_string(),
    })
}
