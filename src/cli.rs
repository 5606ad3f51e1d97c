//! Command-line interface: raw arguments become validated plans here, and errors become
//! the exit codes of docs/contracts.md (0 success, 1 a failed check, 2 bad usage or input).

use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand};

use crate::core::reduction::{emd_memory, EmdPoints};
use crate::persist::paths;
use crate::persist::save;
use crate::persist::store::Store;
use crate::persist::study as data;
use crate::script::{parse, run};
use crate::sim::session::{Session, SessionConfig};
use crate::tui::args::{parse_emd_points, ConsoleSetup, SessionArgs};

pub mod demo;
pub mod live;
pub mod sim;
pub mod study;

/// Exit status of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Exit {
    Success = 0,
    /// Stopped by Ctrl-C or SIGTERM before finishing (the Unix convention 128 + SIGINT).
    Interrupted = 130,
}

/// A failure with its exit code and a message naming the file, line or flag.
#[derive(Debug)]
pub struct Failure {
    pub code: u8,
    pub message: String,
}

impl Failure {
    /// Bad usage or input (exit 2): the message is the error's own (a typed error from the
    /// library, or prose written here at the edge).
    pub fn input(message: impl std::fmt::Display) -> Self {
        Failure {
            code: 2,
            message: message.to_string(),
        }
    }
}

#[derive(Debug, Parser)]
#[command(
    name = "tomteach",
    version,
    about = "A terminal teaching console for preference-based reward learning in human–autonomy teams",
    long_about = None,
    args_conflicts_with_subcommands = true,
    after_help = "With no subcommand, opens the teaching console (keys: ? for help, q to quit).\nExamples:\n  tomteach\n  tomteach --seats human:Ana,human:Ben,sim,sim --condition tom2 --theme high-contrast\n  tomteach --scenario abstract --dims 20 --particles 5000 --condition evr"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Console session flags (used when no subcommand is given).
    #[command(flatten)]
    pub session: SessionArgs,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the paper's simulation study headless: fig2a, fig2b, fig2c, gap, all, or merge;
    /// fig3 draws the paper's Fig. 3 from a real d = 3 run.
    Sim(sim::SimArgs),
    /// Play a session headless from a script, through the console's own keys and screens.
    Play(PlayArgs),
    /// Summarise a save: settings, rounds, alignment and model EMDs recomputed from it.
    Inspect(InspectArgs),
    /// Write a save's events as CSV, one row per event (columns in the README).
    Export(ExportArgs),
    /// The console for a class: every seat simulated, playing on launch, with the belief
    /// map and a narration line; `--compare A,B` plays two conditions side by side.
    Demo(demo::DemoArgs),
    /// Run a session for several terminals: participants attach with `tomteach join`.
    Host(live::HostArgs),
    /// Attach this terminal to a person seat of a running host.
    Join(live::JoinArgs),
    /// A study of many teams: its protocol and its ledger (init, check, status).
    Study(study::StudyArgs),
}

#[derive(Debug, Args)]
#[command(
    after_help = "Example:\n  tomteach inspect ~/.local/share/tomteach/saves/session-1765670000.json --json"
)]
pub struct InspectArgs {
    /// The save file.
    pub save: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Points per belief for the recomputed EMD, or 'full' [default: the session's].
    #[arg(long, value_name = "N|full", allow_negative_numbers = true, value_parser = parse_emd_points)]
    pub emd_points: Option<EmdPoints>,
}

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  tomteach export session.json --csv session.csv\n  tomteach export session.json --probes probes.csv"
)]
#[command(group(clap::ArgGroup::new("out").required(true).multiple(true).args(["csv", "probes"])))]
pub struct ExportArgs {
    /// The save file.
    pub save: PathBuf,
    /// The CSV of every event to write, or `-` for standard output.
    #[arg(long, value_name = "OUT|-")]
    pub csv: Option<PathBuf>,
    /// The CSV of every probe answered to write, or `-` for standard output.
    #[arg(long, value_name = "OUT|-")]
    pub probes: Option<PathBuf>,
}

/// `tomteach inspect`.
pub fn run_inspect(args: &InspectArgs) -> Result<Exit, Failure> {
    let (file, session) = save::load(&args.save).map_err(|e| Failure::input(e.to_string()))?;
    let c = session.config();
    let points = args.emd_points.unwrap_or(c.emd_points);
    memory_check(
        emd_memory(points, c.particles, c.d),
        machine_memory(),
        &memory_settings(&c.particles.to_string(), points),
    )
    .map_err(Failure::input)?;
    let summary =
        data::summarize(&args.save, &file, &session, args.emd_points).map_err(Failure::input)?;
    if args.json {
        let json =
            serde_json::to_string_pretty(&summary).map_err(|e| Failure::input(e.to_string()))?;
        crate::outln!("{json}");
    } else {
        crate::out!("{}", data::summary_text(&summary));
    }
    Ok(Exit::Success)
}

/// `tomteach export`.
pub fn run_export(args: &ExportArgs) -> Result<Exit, Failure> {
    let (file, _) = save::load(&args.save).map_err(|e| Failure::input(e.to_string()))?;
    let tables = [
        ("--csv", &args.csv, data::events_csv as fn(&Path, &_) -> _),
        ("--probes", &args.probes, data::probes_csv),
    ];
    for (flag, out, table) in tables {
        let Some(out) = out else {
            continue;
        };
        let csv = table(&args.save, &file).map_err(|e| Failure::input(e.to_string()))?;
        if out.as_os_str() == "-" {
            crate::stdio::write_out(&csv)
                .map_err(|e| Failure::input(format!("{flag} -: standard output: {e}")))?;
        } else {
            crate::atomic::write_atomic(out, &csv)
                .map_err(|e| Failure::input(format!("{flag} {}: {e}", out.display())))?;
        }
    }
    Ok(Exit::Success)
}

#[derive(Debug, Args)]
#[command(
    after_help = "Exit status: 0 the script ran (to `quit` or its end), 1 an `expect` failed, 2 bad usage or a malformed script.\nExamples:\n  tomteach play tests/scripts/evr_human.script --seats human:Ana,sim --condition evr\n  tomteach play --seats sim,sim,sim,sim --rounds 12 demo.script"
)]
pub struct PlayArgs {
    /// The script (see the README for the language).
    pub script: PathBuf,
    /// Play as a participant of this running host (`tomteach host --name NAME`).
    #[arg(long, value_name = "NAME")]
    pub join: Option<String>,
    /// With --join: the seat to play (a name or a number from 1).
    #[arg(long, value_name = "NAME|N", requires = "join")]
    pub seat: Option<String>,
    /// With --join: also look in this directory for the host's socket, as `join --dir`
    /// does (/tmp/tomteach-UID, where a host another user started with --group listens).
    #[arg(long, value_name = "DIR", requires = "join")]
    pub dir: Option<PathBuf>,
    /// Session flags, as for the console.
    #[command(flatten)]
    pub session: SessionArgs,
}

/// The session the flags name: a new one, or `--resume PATH|latest` (whose scenario and
/// settings come from the save; the session flags it ignores are named in a warning); and
/// its autosave, in `--save-dir` or, when `default_dir`, the platform data directory (the
/// path of the save to write, claimed). A resumed save in the save directory is continued
/// in place; one from elsewhere (a sample, a colleague's file) continues into a new save
/// in the save directory and is never written. Settings whose memory need exceeds the
/// machine's are refused before anything is allocated. A refused save exits 2 and is left
/// alone.
pub fn open_session(
    args: &SessionArgs,
    default_dir: bool,
) -> Result<(ConsoleSetup, Option<Session>, Option<PathBuf>), Failure> {
    let dir = args
        .save_dir
        .clone()
        .or_else(|| default_dir.then(paths::default_dir).flatten());
    let Some(which) = &args.resume else {
        let setup = args.resolve().map_err(Failure::input)?;
        check_memory(&setup.config, "")?;
        let save = dir.map(|d| paths::new_save_path(&d));
        return Ok((setup, None, save));
    };
    let ignored = args.ignored_by_resume();
    if !ignored.is_empty() {
        crate::errln!(
            "tomteach: warning: --resume continues with the save's own settings; ignoring {}",
            ignored.join(", ")
        );
    }
    let mut setup = args
        .without_session_settings()
        .resolve()
        .map_err(Failure::input)?;
    let path = if which == "latest" {
        let dir = dir.clone().ok_or_else(|| {
            Failure::input("--resume latest: no save directory (give --save-dir)")
        })?;
        paths::latest(&dir).map_err(Failure::input)?
    } else {
        PathBuf::from(which)
    };
    let (file, session) =
        save::load(&path).map_err(|e| Failure::input(format!("--resume: {e}")))?;
    check_memory(session.config(), " (the resumed session's settings)")?;
    setup.scenario = file.scenario;
    let save = match dir {
        Some(d) if in_dir(&path, &d) => Some(path),
        Some(d) => {
            let new = paths::new_save_path(&d);
            let copied = Store::open(&new)
                .and_then(|mut st| st.record(&session, &setup.scenario, session.history()));
            if let Err(e) = copied {
                paths::release(&new);
                return Err(Failure::input(format!("--save-dir: {e}")));
            }
            crate::errln!(
                "tomteach: {} is outside the save directory: the session continues in {} and the file read is left as it is",
                path.display(),
                new.display()
            );
            Some(new)
        }
        None => None,
    };
    Ok((setup, Some(session), save))
}

/// Whether `file` is directly in the directory `dir`.
fn in_dir(file: &Path, dir: &Path) -> bool {
    let parent = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (parent.canonicalize(), dir.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    }
}

/// The machine's memory, from `/proc/meminfo` (Linux; elsewhere unknown, and unchecked).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Memory {
    pub total: u64,
    pub available: u64,
}

/// Parses `/proc/meminfo` (`MemTotal`, and `MemAvailable` or, on old kernels, `MemFree`).
pub fn parse_meminfo(text: &str) -> Option<Memory> {
    let field = |name: &str| {
        text.lines().find_map(|l| {
            let rest = l.strip_prefix(name)?.strip_prefix(':')?;
            let kb: u64 = rest.trim().trim_end_matches("kB").trim().parse().ok()?;
            Some(kb.saturating_mul(1024))
        })
    };
    let total = field("MemTotal")?;
    let available = field("MemAvailable").or_else(|| field("MemFree"))?;
    Some(Memory { total, available })
}

pub fn machine_memory() -> Option<Memory> {
    parse_meminfo(&std::fs::read_to_string("/proc/meminfo").ok()?)
}

/// Settings (`what`, as flags) that need more memory (`need` bytes) than the machine has.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "{what} asks for about {:.1} GB of memory, but this machine has {:.1} GB available (of {:.1} GB)",
    gb(*need),
    gb(memory.available),
    gb(memory.total)
)]
pub struct TooLittleMemory {
    pub what: String,
    pub need: u64,
    pub memory: Memory,
}

fn gb(bytes: u64) -> f64 {
    bytes as f64 / 1e9
}

/// Refuses `need` bytes for `what` when the machine has less memory available.
pub fn memory_check(need: u64, memory: Option<Memory>, what: &str) -> Result<(), TooLittleMemory> {
    let Some(m) = memory else {
        return Ok(());
    };
    if need <= m.available {
        return Ok(());
    }
    Err(TooLittleMemory {
        what: what.to_string(),
        need,
        memory: m,
    })
}

/// The settings behind a memory estimate, as flags.
pub(crate) fn memory_settings(particles: &str, points: EmdPoints) -> String {
    let points = match points {
        EmdPoints::Full => "full".to_string(),
        EmdPoints::Reduced(n) => n.to_string(),
    };
    format!("--particles {particles} with --emd-points {points}")
}

fn check_memory(config: &SessionConfig, whose: &str) -> Result<(), Failure> {
    let what = format!(
        "{}{whose}",
        memory_settings(&config.particles.to_string(), config.emd_points)
    );
    memory_check(config.memory_estimate(), machine_memory(), &what).map_err(Failure::input)
}

/// Plays a script: the whole script is checked first (exit 2 at a malformed line), then
/// run (exit 1 at a failed `expect`).
pub fn run_play(args: &PlayArgs) -> Result<Exit, Failure> {
    let text = std::fs::read_to_string(&args.script).map_err(|e| {
        Failure::input(format!(
            "cannot read the script {}: {e}",
            args.script.display()
        ))
    })?;
    let script = parse::parse(&args.script, &text).map_err(Failure::input)?;
    let (setup, resumed, save) = open_session(&args.session, false)?;
    let (mut app, mut worker) =
        crate::tui::launch(setup, resumed, save.as_deref()).map_err(|e| {
            save.as_deref().map(paths::release);
            Failure::input(e)
        })?;
    crate::tui::settle(&mut app, &mut worker);
    let result = run::play(
        &script,
        &mut crate::tui::Console {
            app: &mut app,
            worker: &mut worker,
        },
    );
    if save.is_some() {
        app.request_save(None);
        crate::tui::settle(&mut app, &mut worker);
    }
    result.map(|()| Exit::Success).map_err(|e| Failure {
        code: e.code(),
        message: e.to_string(),
    })
}

/// A word as a shell reads it back: as it is when it needs no quoting, else in single
/// quotes.
pub fn shell_word(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,@%".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// A path as a shell word, made absolute, so that the command works from any directory.
pub(crate) fn path_word(p: &Path) -> String {
    let p = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    shell_word(&p.display().to_string())
}

/// The command that resumes the console's session saved at `save`.
pub fn console_resume_command(save: &Path, save_dir: Option<&Path>) -> String {
    let mut command = format!("tomteach --resume {}", path_word(save));
    if let Some(dir) = save_dir {
        command.push_str(&format!(" --save-dir {}", path_word(dir)));
    }
    command
}

/// What the console prints on exit (after the terminal is restored): where the session
/// was saved, its seed, and the exact command that resumes it.
pub fn resume_note(save: &Path, save_dir: Option<&Path>, seed: u64) -> String {
    format!(
        "tomteach: session saved to {} (seed {seed})\nresume it with: {}\n",
        save.display(),
        console_resume_command(save, save_dir)
    )
}

/// Opens the console with the session flags.
pub fn run_console(args: &SessionArgs) -> Result<Exit, Failure> {
    let (setup, resumed, save) = open_session(&args.with_fresh_seed(), true)?;
    let seed = resumed
        .as_ref()
        .map_or(setup.config.seed, |s| s.config().seed);
    let started = std::time::SystemTime::now();
    let dir = args.save_dir.clone();
    let resume_with: crate::tui::terminal::ResumeWith =
        Box::new(move |path| console_resume_command(path, dir.as_deref()));
    let result = crate::tui::run(setup, resumed, save.as_deref(), Some(resume_with));
    if result.is_err() {
        // A console that never started leaves no empty save behind.
        save.as_deref().map(paths::release);
    }
    // A new session from the setup screen saves to a new file in the same directory: the
    // one written last, on exit, is this console's.
    let written = save.as_ref().map(|path| {
        path.parent()
            .and_then(|dir| paths::latest(dir).ok())
            .filter(|p| {
                std::fs::metadata(p)
                    .and_then(|m| m.modified())
                    .is_ok_and(|t| t >= started)
            })
            .unwrap_or_else(|| path.clone())
    });
    if let (Some(path), Ok(_)) = (&written, &result) {
        if path.exists() {
            // The terminal may be gone (a hang-up): a failed write is not an error.
            use std::io::Write;
            let note = resume_note(path, args.save_dir.as_deref(), seed);
            let _ = std::io::stdout().write_all(note.as_bytes());
        }
    }
    match result {
        Ok(crate::tui::Ending::Quit) => Ok(Exit::Success),
        Ok(crate::tui::Ending::Signal | crate::tui::Ending::HungUp) => Ok(Exit::Interrupted),
        Ok(crate::tui::Ending::Failed) => Err(Failure {
            code: 1,
            message: "the session stopped".into(),
        }),
        Err(crate::tui::ConsoleError::Failed(m)) => Err(Failure {
            code: 1,
            message: format!(
                "the session stopped: {m}; the autosave holds the last completed step"
            ),
        }),
        Err(crate::tui::ConsoleError::Input(m)) => Err(Failure::input(m)),
        Err(crate::tui::ConsoleError::Io(e)) => Err(Failure {
            code: 1,
            message: format!("terminal: {e} (the console needs an interactive terminal)"),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meminfo_parses_and_the_check_compares_with_the_available_memory() {
        let text = "MemTotal:       24683536 kB\nMemFree:         1000000 kB\nMemAvailable:   23800520 kB\n";
        let m = parse_meminfo(text).unwrap();
        assert_eq!(m.total, 24_683_536 * 1024);
        assert_eq!(m.available, 23_800_520 * 1024);
        let old = parse_meminfo("MemTotal: 2048 kB\nMemFree: 1024 kB\n").unwrap();
        assert_eq!(old.available, 1024 * 1024);
        assert_eq!(parse_meminfo("nothing here"), None);
        let ten = emd_memory(EmdPoints::Full, 50_000, 20);
        // 10 GB fits in 24.4 GB available.
        assert_eq!(memory_check(ten, Some(m), "x"), Ok(()));
        let small = Memory {
            total: 8_000_000_000,
            available: 4_000_000_000,
        };
        let e =
            memory_check(ten, Some(small), "--particles 50000 with --emd-points full").unwrap_err();
        assert_eq!((e.need, e.memory), (ten, small));
        assert_eq!(
            e.to_string(),
            "--particles 50000 with --emd-points full asks for about 10.1 GB of memory, \
             but this machine has 4.0 GB available (of 8.0 GB)"
        );
        assert_eq!(memory_check(ten, None, "x"), Ok(()), "no figure, no check");
        assert_eq!(memory_check(1_000_000, Some(small), "x"), Ok(()));
    }
}
