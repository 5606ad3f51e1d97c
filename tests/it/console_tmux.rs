//! End to end: the real binary in tmux (a private socket, a fixed size): start, answer,
//! see the round advance and the charts change, resize, quit, check the exit status and
//! that the terminal was handed back; and a hang-up (SIGHUP) mid-session, after which the
//! autosave resumes; the tmux session killed mid-turn (the pty closes, as on a dropped SSH
//! connection) and SIGTERM while a seat computes, after which the process is gone within
//! 2 s and the autosave resumes; SIGTERM during `demo --compare`, which writes both
//! sessions' final saves; a burst of keys in one write. Skipped where tmux is not
//! installed, except under CI (the `CI` variable set), where that fails.

use crate::util::tmux;
use std::process::Command;
use std::thread::sleep;
use std::time::{Duration, Instant};

/// One terminal, `t`, on a tmux server of the test's own, kept after its process exits.
struct Tmux(tmux::Tmux);

impl Tmux {
    /// `t` at `w × h`, a shell in it; `None` where tmux is not installed.
    fn start(label: &str, w: u16, h: u16) -> Option<Self> {
        let t = tmux::Tmux::start(label)?;
        t.new_session("t", w, h, None);
        t.run(&["set-option", "-t", "t", "remain-on-exit", "on"]);
        Some(Tmux(t))
    }

    fn run(&self, args: &[&str]) -> String {
        self.0.run(args)
    }

    /// What the terminal shows now, without its history.
    fn screen(&self) -> String {
        self.0.visible("t")
    }

    /// Waits (bounded) until the screen, without its history, satisfies `pred`.
    fn wait_for(&self, what: &str, pred: impl Fn(&str) -> bool) -> String {
        self.0.wait_visible("t", what, pred)
    }
}
#[test]
fn the_console_plays_resizes_and_quits_cleanly_in_tmux() {
    let Some(t) = Tmux::start("e2e", 80, 24) else {
        return;
    };
    // The shell records the exit status itself: tmux may report a pane dead before it has
    // reaped the process, and then shows no status at all.
    let status_dir = tempfile::tempdir().expect("a temporary directory");
    let status_file = status_dir.path().join("status");
    let cmd = format!(
        "{} --seats human:Ana,sim,sim,sim --condition tom2 --particles 300 --rounds 8 --emd-points 50 --seed 0 --save-dir {}; echo $? > {}",
        env!("CARGO_BIN_EXE_tomteach"),
        status_dir.path().join("saves").display(),
        status_file.display()
    );
    t.run(&["respawn-pane", "-k", "-t", "t", &cmd]);
    // Each wait is for all it checks: a screen read mid-redraw may hold one part and not
    // yet another.
    t.wait_for("the hand-off of round 1", |s| {
        s.contains("Next teacher: Ana") && s.contains("round 1/8")
    });
    t.run(&["send-keys", "-t", "t", "Enter"]);
    let before = t.wait_for("the slate beside the charts", |s| {
        s.contains("pick a query") && s.contains("Learner alignment")
    });
    t.run(&["send-keys", "-t", "t", "a"]);
    let after = t.wait_for("round 2 and the answer", |s| {
        s.contains("round 2/8") && s.contains("answered A")
    });
    assert_ne!(
        chart_rows(&before),
        chart_rows(&after),
        "the charts change after an answer"
    );
    t.run(&["resize-window", "-t", "t", "-x", "120", "-y", "40"]);
    t.wait_for("a wide redraw", |s| {
        s.lines().count() >= 40 && s.contains("Inbox: understanding")
    });
    t.run(&["resize-window", "-t", "t", "-x", "50", "-y", "15"]);
    t.wait_for("the too-small notice", |s| s.contains("Terminal too small"));
    t.run(&["resize-window", "-t", "t", "-x", "80", "-y", "24"]);
    t.wait_for("the normal layout", |s| s.contains("Learner alignment"));
    t.run(&["send-keys", "-t", "t", "q"]);
    t.wait_for("the quit question", |s| s.contains("Quit this session?"));
    t.run(&["send-keys", "-t", "t", "y"]);
    assert_eq!(exit_status(&status_file), "0", "exit status");
    // The alternate screen was left: the console's panes are gone from the pane.
    let s = t.screen();
    assert!(!s.contains("Learner alignment"), "{s}");
    // On exit the console says where the session was saved and how to resume it.
    assert!(s.contains("resume it with: tomteach --resume"), "{s}");
}

/// Waits (bounded) for the shell's record of the exit status.
fn exit_status(file: &std::path::Path) -> String {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        if let Ok(status) = std::fs::read_to_string(file) {
            if status.ends_with('\n') {
                return status.trim().to_string();
            }
        }
        assert!(Instant::now() < deadline, "the console did not exit");
        sleep(Duration::from_millis(100));
    }
}

#[test]
fn a_hang_up_autosaves_and_the_session_resumes() {
    let Some(t) = Tmux::start("hup", 100, 30) else {
        return;
    };
    let dir = tempfile::tempdir().expect("a temporary directory");
    let saves = dir.path().join("saves");
    let status_file = dir.path().join("status");
    let cmd = format!(
        "{} --seats human:Ana,sim,sim,sim --condition tom2 --particles 300 --rounds 8 --emd-points 50 --seed 0 --save-dir {}; echo $? > {}",
        env!("CARGO_BIN_EXE_tomteach"),
        saves.display(),
        status_file.display()
    );
    t.run(&["respawn-pane", "-k", "-t", "t", &cmd]);
    t.wait_for("the hand-off", |s| s.contains("Next teacher: Ana"));
    t.run(&["send-keys", "-t", "t", "Enter"]);
    t.wait_for("the slate", |s| s.contains("pick a query"));
    t.run(&["send-keys", "-t", "t", "a"]);
    t.wait_for("round 2", |s| s.contains("round 2/8"));
    // The shell in the pane runs the console as its child: hang up on that process.
    let shell = t.run(&["display-message", "-p", "-t", "t", "#{pane_pid}"]);
    let shell = shell.trim();
    let children = std::fs::read_to_string(format!("/proc/{shell}/task/{shell}/children"))
        .expect("the pane's shell and its child");
    let console = children
        .split_whitespace()
        .next()
        .expect("the console process");
    let killed = Command::new("kill")
        .args(["-HUP", console])
        .status()
        .expect("running kill");
    assert!(killed.success());
    assert_eq!(exit_status(&status_file), "130", "exit status after SIGHUP");

    let save = std::fs::read_dir(&saves)
        .expect("the save directory")
        .map(|e| e.expect("an entry").path())
        .find(|p| p.extension().is_some_and(|e| e == "json"))
        .expect("an autosave");
    let script = dir.path().join("resume.script");
    std::fs::write(
        &script,
        "expect-round 2\nexpect \"Next teacher: Ana\"\nkey Enter\nexpect \"pick a query\"\nkey a\nexpect-round 3\n",
    )
    .expect("writing the script");
    let out = Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .arg("play")
        .arg(&script)
        .arg("--resume")
        .arg(&save)
        .output()
        .expect("running play");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The right-hand column (seats and charts) of an 80-column screen.
fn chart_rows(s: &str) -> Vec<String> {
    s.lines()
        .map(|l| l.chars().skip(46).collect::<String>())
        .collect()
}

/// The console's pid: the only child of the pane's shell.
fn console_pid(t: &Tmux) -> u32 {
    let shell = t.run(&["display-message", "-p", "-t", "t", "#{pane_pid}"]);
    let shell = shell.trim();
    let children = std::fs::read_to_string(format!("/proc/{shell}/task/{shell}/children"))
        .expect("the pane's shell and its child");
    children
        .split_whitespace()
        .next()
        .expect("the console process")
        .parse()
        .expect("a pid")
}

/// Whether `pid` still runs: `kill -0` succeeds and it is not a zombie waiting to be reaped
/// (an exited process whose parent has not collected its status yet).
fn running(pid: u32) -> bool {
    let alive = Command::new("kill")
        .args(["-0", &pid.to_string()])
        .stderr(std::process::Stdio::null())
        .status()
        .expect("running kill")
        .success();
    let zombie = std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| {
            s.rsplit_once(')')
                .is_some_and(|(_, rest)| rest.trim_start().starts_with('Z'))
        })
        .unwrap_or(true);
    alive && !zombie
}

/// How long `pid` takes to end after `from`, asserting it ends within `bound`; a console
/// still running at the bound is killed.
fn gone_within(pid: u32, from: Instant, bound: Duration) -> Duration {
    while running(pid) {
        if from.elapsed() > bound + Duration::from_secs(3) {
            let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
            panic!("the console (pid {pid}) was still running {bound:?} after the end");
        }
        sleep(Duration::from_millis(20));
    }
    let took = from.elapsed();
    assert!(
        took <= bound,
        "the console took {took:?} to end (bound {bound:?})"
    );
    took
}

/// Sends `pid` SIGTERM; returns when.
fn sigterm(pid: u32) -> Instant {
    let sent = Instant::now();
    let killed = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .expect("running kill");
    assert!(killed.success());
    sent
}

/// The one save in `dir`, parsed.
fn the_save(dir: &std::path::Path) -> (std::path::PathBuf, serde_json::Value) {
    let path = std::fs::read_dir(dir)
        .expect("the save directory")
        .map(|e| e.expect("an entry").path())
        .find(|p| {
            p.extension().is_some_and(|e| e == "json")
                && !p.file_name().unwrap().to_string_lossy().starts_with('.')
        })
        .expect("an autosave");
    let json = serde_json::from_str(&std::fs::read_to_string(&path).expect("reading the save"))
        .expect("the save is JSON");
    (path, json)
}

/// Runs `script` through `play --resume save`; asserts it passes.
fn resume_plays(dir: &std::path::Path, save: &std::path::Path, script: &str) {
    let file = dir.join("resume.script");
    std::fs::write(&file, script).expect("writing the script");
    let out = Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .arg("play")
        .arg(&file)
        .arg("--resume")
        .arg(save)
        .output()
        .expect("running play");
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The pane's command: the console under a shell that survives the hang-up (its `trap` is
/// not inherited by the console) to record the exit status.
fn under_shell(args: &str, saves: &std::path::Path, status: &std::path::Path) -> String {
    format!(
        "trap 'true' HUP; {} {args} --save-dir {}; echo $? > {}",
        env!("CARGO_BIN_EXE_tomteach"),
        saves.display(),
        status.display()
    )
}

/// A console started in the pane under [`under_shell`], autosaving into a temporary
/// directory that also receives its exit status.
struct Console {
    dir: tempfile::TempDir,
    saves: std::path::PathBuf,
    status_file: std::path::PathBuf,
}

impl Tmux {
    /// Starts the console with `args` in the pane.
    fn launch(&self, args: &str) -> Console {
        let dir = tempfile::tempdir().expect("a temporary directory");
        let saves = dir.path().join("saves");
        let status_file = dir.path().join("status");
        let cmd = under_shell(args, &saves, &status_file);
        self.run(&["respawn-pane", "-k", "-t", "t", &cmd]);
        Console {
            dir,
            saves,
            status_file,
        }
    }

    /// Confirms Ana's hand-off card and waits for her slate.
    fn start_anas_turn(&self) {
        self.wait_for("the hand-off", |s| s.contains("Next teacher: Ana"));
        self.run(&["send-keys", "-t", "t", "Enter"]);
        self.wait_for("the slate", |s| s.contains("pick a query"));
    }
}

#[test]
fn killing_the_tmux_session_mid_turn_ends_the_console_and_keeps_the_turn() {
    let Some(t) = Tmux::start("kill", 100, 30) else {
        return;
    };
    let Console {
        dir,
        saves,
        status_file,
    } = t.launch(
        "--seats human:Ana,sim,sim,sim --condition tom2 --particles 300 --rounds 8 --emd-points 50 --seed 0",
    );
    t.start_anas_turn();
    t.run(&["send-keys", "-t", "t", "a"]);
    t.wait_for("round 2", |s| {
        s.contains("round 2/8") && s.contains("answered A")
    });
    // Mid-turn: composing a query of round 2.
    t.run(&["send-keys", "-t", "t", "e", "Right"]);
    t.wait_for("composing", |s| {
        s.contains("prefer B") && s.contains("cancel")
    });
    let console = console_pid(&t);
    let killed = Instant::now();
    t.run(&["kill-session", "-t", "t"]);
    let took = gone_within(console, killed, Duration::from_secs(2));
    eprintln!("the console ended {took:?} after kill-session");
    assert_eq!(
        exit_status(&status_file),
        "130",
        "exit status after the hang-up"
    );

    let (save, json) = the_save(&saves);
    assert_eq!(json["round"], 2, "the last completed round is 1");
    assert_eq!(json["pending"]["step"], "teach", "{}", json["pending"]);
    assert_eq!(json["pending"]["seat"], 0, "{}", json["pending"]);
    resume_plays(
        dir.path(),
        &save,
        "expect-round 2\nexpect \"Next teacher: Ana\"\nkey Enter\nexpect \"pick a query\"\nkey a\nexpect-round 3\n",
    );
}

#[test]
fn sigterm_while_a_seat_computes_ends_the_console_within_two_seconds() {
    let Some(t) = Tmux::start("term", 100, 30) else {
        return;
    };
    // d = 20, N = 5000: a simulated round takes a second or more in a debug build.
    let Console {
        dir,
        saves,
        status_file,
    } = t.launch(
        "--scenario abstract --dims 20 --particles 5000 --seats sim,sim,sim,sim --rounds 40 --seed 0",
    );
    t.wait_for("round 2", |s| s.contains("round 2/40"));
    let console = console_pid(&t);
    // Wait until the session is computing (running, not waiting for a command): its thread,
    // or the pool's threads it hands a round's solves to while it waits for them — any
    // thread but the main one, which draws the screen.
    let computing = || {
        let tasks = std::fs::read_dir(format!("/proc/{console}/task")).expect("the tasks");
        tasks.flatten().any(|task| {
            let main = task.file_name().to_str() == Some(console.to_string().as_str());
            let stat = std::fs::read_to_string(task.path().join("stat")).unwrap_or_default();
            !main && stat.contains(") R ")
        })
    };
    // Running in ten samples in a row over 100 ms: computing, not a wake-up.
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut in_a_row = 0;
    while in_a_row < 10 {
        assert!(Instant::now() < deadline, "the seat never computed");
        in_a_row = if computing() { in_a_row + 1 } else { 0 };
        sleep(Duration::from_millis(10));
    }
    let sent = sigterm(console);
    let took = gone_within(console, sent, Duration::from_secs(2));
    eprintln!("the console ended {took:?} after SIGTERM while computing");
    assert_eq!(
        exit_status(&status_file),
        "130",
        "exit status after SIGTERM"
    );
    // The terminal was handed back: the console's panes are gone from the pane.
    let s = t.screen();
    assert!(!s.contains("Learner alignment"), "{s}");

    let (save, json) = the_save(&saves);
    // The note on the way out names the command that resumes it (issue 21, item 9).
    let note = t.run(&["capture-pane", "-p", "-J", "-t", "t"]);
    let command = format!(
        "resume it with: tomteach --resume {} --save-dir {}",
        save.display(),
        saves.display()
    );
    assert!(note.contains(&command), "no {command:?} in:\n{note}");
    let round = json["round"].as_u64().expect("a round");
    assert!(round >= 2, "the save holds the completed rounds: {round}");
    assert_eq!(json["pending"]["step"], "teach", "{}", json["pending"]);
    resume_plays(
        dir.path(),
        &save,
        &format!("expect-round {round}\nwait-round {}\n", round + 1),
    );
}

#[test]
fn a_burst_of_keys_in_one_write_counts_every_key() {
    let Some(t) = Tmux::start("burst", 100, 30) else {
        return;
    };
    // The directory lives as long as the test: the console autosaves into it.
    let Console {
        dir: _dir,
        status_file,
        ..
    } = t.launch(
        "--seats human:Ana,sim,sim,sim --condition tom2 --particles 300 --rounds 8 --emd-points 50 --seed 0",
    );
    t.start_anas_turn();
    // Compose; twenty Left in one write take the first feature to −1.0 whatever it was.
    t.run(&["send-keys", "-t", "t", "e"]);
    t.wait_for("composing", |s| s.contains("cancel"));
    let lefts = vec!["Left"; 20];
    let mut args = vec!["send-keys", "-t", "t"];
    args.extend(&lefts);
    t.run(&args);
    let first = |s: &str| -> Option<f64> { compose_value(s, 0) };
    t.wait_for("the first feature at −1.0", |s| first(s) == Some(-1.0));
    let mut args = vec!["send-keys", "-t", "t"];
    args.extend(["Right"; 8]);
    t.run(&args);
    // Eight steps of +0.1 and no key lost: the value comes to −0.2 exactly (it cannot pass
    // it, and a key lost would leave it short until the wait's bound).
    let s = t.wait_for("eight Right moving +0.80", |s| first(s) == Some(-0.2));
    assert!(!s.contains("still computing"), "{s}");
    t.run(&["send-keys", "-t", "t", "Right", "a"]);
    t.wait_for("the answer", |s| {
        s.contains("round 2/8") && s.contains("answered A")
    });
    let console = console_pid(&t);
    t.run(&["send-keys", "-t", "t", "q"]);
    t.wait_for("the quit question", |s| s.contains("Quit this session?"));
    t.run(&["send-keys", "-t", "t", "y"]);
    exit_status(&status_file);
    assert!(!running(console));
}

/// The value of feature `i` (from 0) in the compose pane: its A−B column.
fn compose_value(screen: &str, i: usize) -> Option<f64> {
    let lines: Vec<&str> = screen.lines().collect();
    let header = lines
        .iter()
        .position(|l| l.contains("A−B") && l.contains("want"))?;
    let row = lines.get(header + 1 + i)?;
    // The turn pane is the first box on the line.
    let pane = row.split('│').nth(1)?;
    let numbers: Vec<f64> = pane
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    // … A−B, want.
    numbers.len().checked_sub(2).map(|k| numbers[k])
}

#[test]
fn sigterm_during_a_comparison_writes_both_final_saves() {
    let Some(t) = Tmux::start("compare", 120, 40) else {
        return;
    };
    // The directory is kept to the end (`..` would drop it, and remove it, at once).
    let Console {
        dir: _dir,
        saves,
        status_file,
    } = t.launch("demo --compare mean,tom2 --dims 3 --particles 300 --rounds 30");
    t.wait_for("round 2", |s| s.contains("round 2/30"));
    let demo = console_pid(&t);
    let sent = sigterm(demo);
    gone_within(demo, sent, Duration::from_secs(2));
    assert_eq!(
        exit_status(&status_file),
        "130",
        "exit status after SIGTERM"
    );
    // Both sessions' final saves were written, and the note names them both (read with
    // the pane's history, wrapped lines joined: the note is longer than a line).
    let deadline = Instant::now() + Duration::from_secs(20);
    let s = loop {
        let s = t.run(&["capture-pane", "-p", "-J", "-S", "-", "-t", "t"]);
        if s.contains("stopped by SIGTERM") || Instant::now() > deadline {
            break s;
        }
        sleep(Duration::from_millis(100));
    };
    let note: String = s.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(
        note.contains("stopped by SIGTERM; the sessions are saved in"),
        "{s}"
    );
    let mut files: Vec<_> = std::fs::read_dir(&saves)
        .expect("the save directory")
        .map(|e| e.expect("an entry").path())
        .filter(|p| {
            p.extension().is_some_and(|e| e == "json")
                && !p.file_name().unwrap().to_string_lossy().starts_with('.')
        })
        .collect();
    files.sort();
    assert_eq!(files.len(), 2, "{files:?}");
    for file in &files {
        let name = file.file_name().unwrap().to_string_lossy().into_owned();
        assert!(note.contains(&name), "{name} in the note: {s}");
        tomteach::persist::save::load(file).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
