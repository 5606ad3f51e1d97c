//! `tomteach study run`: one team of a study hosted from its protocol, or a dry run of
//! several with bots through the real host and join protocol.
//!
//! The study directory is locked for as long as a `study run` holds it (`run.lock`, an
//! advisory lock the system drops with the process), so two runs never take the same
//! slot of the design; the second is refused with who holds it.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use clap::Args;

use crate::cli::live::host_quit;
use crate::cli::{Exit, Failure};
use crate::live::acceptor::Limits;
use crate::live::access::{lookup_group, Access};
use crate::live::bot;
use crate::live::host::{Host, HostOptions};
use crate::live::record::now_ms;
use crate::live::socket::{default_dir, socket_path, Listening};
use crate::live::study::TeamRun;
use crate::persist::ledger::{Entry, Ledger, Standing, Team};
use crate::persist::protocol::{self, Protocol};
use crate::persist::save;
use crate::sim::session::{Reveal, Session};
use crate::tui::args::ConsoleSetup;
use crate::tui::hosting::{run_host, HostPlan};
use crate::tui::launch;
use crate::tui::options::AppOptions;

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  tomteach study run tom2-table --team next\n  tomteach study run tom2-table --team T03      # resume team T03 where it stopped\n  tomteach study run tom2-table --dry-run --teams 8\nParticipants run `tomteach join NAME` (NAME: --name, by default the protocol's name)."
)]
pub struct RunArgs {
    /// The study directory.
    pub dir: PathBuf,
    /// The team: `next` (the next slot of the design) or a team's code to resume (T03).
    #[arg(long, value_name = "next|CODE", default_value = "next")]
    pub team: String,
    /// Every participant a bot, through the real host, without pacing; the teams are
    /// marked dry_run in the ledger (rehearse on a copy of the study directory).
    #[arg(long)]
    pub dry_run: bool,
    /// With --dry-run: how many teams.
    #[arg(long, value_name = "N", requires = "dry_run", value_parser = clap::value_parser!(u64).range(1..))]
    pub teams: Option<u64>,
    /// The session's name; participants join it by this name [default: the protocol's].
    #[arg(long)]
    pub name: Option<String>,
    /// The socket to listen on [default: NAME.sock in the runtime directory].
    #[arg(long, value_name = "PATH")]
    pub socket: Option<PathBuf>,
    /// Let the members of this group join (their own logins): modes 0770/0660.
    #[arg(long, value_name = "GROUP")]
    pub group: Option<String>,
    /// Seconds a joined terminal may go unheard before its seat is freed (for tests).
    #[arg(long, value_name = "SECS", default_value_t = 30, hide = true, value_parser = clap::value_parser!(u64).range(1..))]
    pub heartbeat_timeout: u64,
}

/// The study directory's lock, held while the run lasts.
struct Lock {
    _file: File,
}

impl Lock {
    /// Takes `dir/run.lock`, writing who holds it; refused with the holder's words.
    fn take(dir: &Path, what: &str) -> Result<Lock, Failure> {
        let path = dir.join("run.lock");
        let cannot = |e: std::io::Error| Failure::input(format!("{}: {e}", path.display()));
        let mut file = (OpenOptions::new().read(true).write(true).create(true))
            .truncate(false)
            .open(&path)
            .map_err(cannot)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                return Err(Failure::input(format!(
                    "{}: another `study run` holds this study ({}); wait for it to end",
                    dir.display(),
                    holder.trim()
                )));
            }
            Err(TryLockError::Error(e)) => return Err(cannot(e)),
        }
        let holder = format!("pid {}, {what}", std::process::id());
        (file.set_len(0))
            .and_then(|()| file.rewind())
            .and_then(|()| file.write_all(holder.as_bytes()))
            .map_err(cannot)?;
        Ok(Lock { _file: file })
    }
}

/// `tomteach study run`.
pub fn run(args: &RunArgs) -> Result<Exit, Failure> {
    let protocol = Protocol::load(&args.dir).map_err(Failure::input)?;
    let what = if args.dry_run {
        "a dry run".to_string()
    } else {
        format!("team {}", args.team)
    };
    let _lock = Lock::take(&args.dir, &what)?;
    let mut ledger = Ledger::load(&args.dir).map_err(Failure::input)?;
    if args.dry_run {
        if args.team != "next" {
            return Err(Failure::input(
                "--dry-run plays new teams: leave out --team (or give --team next)",
            ));
        }
        return dry_run(args, &protocol, &mut ledger);
    }
    // Every flag is checked before a slot is taken: a mistake loses nothing.
    let group = (args.group.as_deref())
        .map(lookup_group)
        .transpose()
        .map_err(Failure::input)?;
    let name = args.name.clone().unwrap_or_else(|| protocol.name.clone());
    let socket = match &args.socket {
        Some(p) => p.clone(),
        None => socket_path(&default_dir(group.is_some()), &name)
            .map_err(|e| Failure::input(format!("--name: {e}")))?,
    };
    let team = match args.team.as_str() {
        "next" => assign(&args.dir, &protocol, &mut ledger, false)?,
        code => resumed(&ledger, code)?,
    };
    start(&args.dir, &mut ledger, &team)?;
    let run = TeamRun::open(&args.dir, protocol.clone(), team).map_err(Failure::input)?;
    let code = run.code().to_string();
    let (setup, resumed, save) = block_session(&run, AppOptions::default())?;
    let plan = HostPlan {
        name: name.clone(),
        socket,
        access: Access {
            group,
            ..Access::owner_only()
        },
        demo: false,
        max_watchers: 0,
        limits: Limits {
            heartbeat: Duration::from_secs(args.heartbeat_timeout),
            ..Limits::default()
        },
        reveal: Reveal::default(),
        resume: Some(resume_command(args, &code)),
    };
    crate::errln!("tomteach: team {code}: participants join with `tomteach join {name}`");
    if !host_quit(run_host(setup, resumed, Some(&save), plan, Some(run)))? {
        return Ok(Exit::Interrupted);
    }
    let ledger = Ledger::load(&args.dir).map_err(Failure::input)?;
    let standing = (ledger.teams.iter())
        .find(|t| t.code == code)
        .map_or(Standing::Running, |t| t.standing);
    match standing {
        Standing::Done => crate::outln!("team {code} is done"),
        Standing::Aborted => {
            crate::outln!("team {code} was aborted; its slot goes to the next team")
        }
        _ => crate::outln!(
            "team {code} stopped where it was; continue it with: tomteach study run {} --team {code}",
            args.dir.display()
        ),
    }
    Ok(Exit::Success)
}

/// The command that continues team `code` as it is hosted: the study directory, the team,
/// and the flags it was hosted with.
fn resume_command(args: &RunArgs, code: &str) -> String {
    use crate::cli::{path_word, shell_word};
    let mut words = vec![
        "tomteach study run".to_string(),
        path_word(&args.dir),
        "--team".into(),
        code.to_string(),
    ];
    if let Some(name) = &args.name {
        words.extend(["--name".into(), shell_word(name)]);
    }
    if let Some(socket) = &args.socket {
        words.extend(["--socket".into(), path_word(socket)]);
    }
    if let Some(group) = &args.group {
        words.extend(["--group".into(), shell_word(group)]);
    }
    words.join(" ")
}

/// The next team: the next free slot of the design, recorded in the ledger.
fn assign(dir: &Path, p: &Protocol, ledger: &mut Ledger, dry_run: bool) -> Result<Team, Failure> {
    let slot = ledger.next_slot();
    let code = ledger.next_code();
    let order: Vec<_> = (p.design.order(slot).into_iter())
        .map(|i| p.conditions[i])
        .collect();
    let entry = Entry::Assigned {
        at_ms: now_ms(),
        team: code.clone(),
        slot,
        order: order.clone(),
        dry_run,
    };
    ledger.append(dir, entry).map_err(Failure::input)?;
    Ok(Team {
        code,
        slot,
        order,
        dry_run,
        standing: Standing::ToRun,
    })
}

/// A team of the ledger to continue: refused when it is finished or aborted.
fn resumed(ledger: &Ledger, code: &str) -> Result<Team, Failure> {
    let team = (ledger.teams.iter())
        .find(|t| t.code.eq_ignore_ascii_case(code))
        .ok_or_else(|| {
            let codes: Vec<&str> = ledger.teams.iter().map(|t| t.code.as_str()).collect();
            Failure::input(format!(
                "--team {code}: no such team in the ledger (teams: {}); `--team next` starts a new one",
                if codes.is_empty() { "none yet".to_string() } else { codes.join(", ") }
            ))
        })?;
    match team.standing {
        Standing::Done => Err(Failure::input(format!(
            "--team {}: team {} is finished; `--team next` starts a new one",
            code, team.code
        ))),
        Standing::Aborted => Err(Failure::input(format!(
            "--team {}: team {} was aborted and its slot went to the next team; `--team next` starts a new one",
            code, team.code
        ))),
        Standing::ToRun | Standing::Running => Ok(team.clone()),
    }
}

fn start(dir: &Path, ledger: &mut Ledger, team: &Team) -> Result<(), Failure> {
    let hash = protocol::sha256(dir).map_err(Failure::input)?;
    let entry = Entry::Started {
        at_ms: now_ms(),
        team: team.code.clone(),
        protocol_sha256: Some(hash),
    };
    ledger.append(dir, entry).map_err(Failure::input)
}

/// The session of the team's block now: its save if it has one, else a new session;
/// and where it is saved.
fn block_session(
    run: &TeamRun,
    options: AppOptions,
) -> Result<(ConsoleSetup, Option<Session>, PathBuf), Failure> {
    let block = run.block_now();
    let path = run.block_save(block.number);
    let resumed = match path.exists() {
        true => Some(save::load(&path).map_err(Failure::input)?.1),
        false => None,
    };
    let config = run.block_config(&block);
    config.validate_new().map_err(|e| {
        Failure::input(format!(
            "{}: block {} cannot be played: {e}",
            run.protocol().name,
            block.number
        ))
    })?;
    let setup = ConsoleSetup {
        scenario: run.protocol().scenario.clone(),
        config,
        options,
    };
    Ok((setup, resumed, path))
}

/// `--dry-run --teams N`: each team played by bots through a real host on a socket of its
/// own, one team after another.
fn dry_run(args: &RunArgs, protocol: &Protocol, ledger: &mut Ledger) -> Result<Exit, Failure> {
    let teams = args.teams.unwrap_or(1);
    let started = Instant::now();
    for _ in 0..teams {
        let t0 = Instant::now();
        let team = assign(&args.dir, protocol, ledger, true)?;
        start(&args.dir, ledger, &team)?;
        let code = team.code.clone();
        let actions = dry_run_team(&args.dir, protocol, team)?;
        crate::outln!(
            "{code}: done in {:.1} s ({actions} page actions by bots)",
            t0.elapsed().as_secs_f64()
        );
    }
    *ledger = Ledger::load(&args.dir).map_err(Failure::input)?;
    crate::outln!(
        "dry run: {teams} teams in {:.1} s; `tomteach study status {}` shows the balance",
        started.elapsed().as_secs_f64(),
        args.dir.display()
    );
    Ok(Exit::Success)
}

/// How long a dry run's team may take before it is given up.
const DRY_RUN_LIMIT: Duration = Duration::from_secs(600);

fn dry_run_team(dir: &Path, protocol: &Protocol, team: Team) -> Result<usize, Failure> {
    let slot = team.slot;
    let run = TeamRun::open(dir, protocol.clone(), team).map_err(Failure::input)?;
    let code = run.code().to_string();
    let options = AppOptions {
        pace: 0,
        ..AppOptions::default()
    };
    let (setup, resumed, save) = block_session(&run, options)?;
    let (app, worker) = launch(setup, resumed, Some(&save)).map_err(Failure::input)?;
    let socket = socket_path(
        &default_dir(false),
        &format!("dry-run-{}-{code}", std::process::id()),
    )
    .map_err(Failure::input)?;
    let listening = Listening::bind(&socket, &Access::owner_only()).map_err(Failure::input)?;
    let options = HostOptions {
        name: format!("{}-{code}", protocol.name),
        demo: false,
        access: Access::owner_only(),
        pace_ms: 0,
        log: Some(run.dir().join("host.jsonl")),
        max_watchers: 0,
        limits: Limits::default(),
    };
    let (view, shown) = (app.view().clone(), app.shown().clone());
    let scenario = app.scenario().clone();
    let mut host = Host::start(options, listening, worker, scenario, view, shown)
        .map_err(|e| Failure::input(format!("{}: {e}", socket.display())))?;
    host.run_team(run);
    let bots: Vec<_> = (protocol.seat_names().into_iter().zip(&protocol.seats))
        .enumerate()
        .filter(|(_, (_, person))| **person)
        .map(|(s, (name, _))| {
            let (socket, seed) = (socket.clone(), bot_seed(protocol.seed, slot, s));
            std::thread::spawn(move || bot::play(&socket, &name, seed))
        })
        .collect();
    // The host's loop waits for its bell (a message, a reply) or its next due time.
    let (ring, rung) = std::sync::mpsc::channel();
    host.ring_with(move || {
        let _ = ring.send(());
    });
    let deadline = Instant::now() + DRY_RUN_LIMIT;
    while !host.team_over() && Instant::now() < deadline {
        if !host.pump(Duration::ZERO) {
            break;
        }
        let wait = host.wake_in().unwrap_or(Duration::from_secs(1));
        if rung.recv_timeout(wait).is_ok() {
            while rung.try_recv().is_ok() {}
        }
    }
    let over = host.team_over();
    let broken = host.team().and_then(|t| t.broken()).map(String::from);
    host.end("the dry run's team is over");
    let mut actions = 0;
    for b in bots {
        match b.join() {
            Ok(Ok(played)) if played.refusals.is_empty() => actions += played.actions,
            Ok(Ok(played)) => {
                return Err(Failure::input(format!(
                    "{code}: a bot was refused: {}",
                    played.refusals.join("; ")
                )))
            }
            Ok(Err(e)) => return Err(Failure::input(format!("{code}: a bot failed: {e}"))),
            Err(_) => return Err(Failure::input(format!("{code}: a bot panicked"))),
        }
    }
    if let Some(why) = broken {
        return Err(Failure::input(format!("{code}: {why}")));
    }
    if !over {
        return Err(Failure::input(format!(
            "{code}: not over after {} s",
            DRY_RUN_LIMIT.as_secs()
        )));
    }
    Ok(actions)
}

/// Seat `seat`'s bot's seed in the team of slot `slot`.
fn bot_seed(seed: u64, slot: usize, seat: usize) -> u64 {
    use crate::core::rng::mix;
    mix(mix(mix(seed, 0x626f74), slot as u64), seat as u64)
}
