//! End to end: the real binary in tmux (a private socket, a fixed size): start, answer,
//! see the round advance and the charts change, resize, quit, check the exit status and
//! that the terminal was handed back; and a hang-up (SIGHUP) mid-session, after which the
//! autosave resumes. Skipped where tmux is not installed.

use std::process::Command;
use std::thread::sleep;
use std::time::{Duration, Instant};

struct Tmux {
    socket: String,
}

impl Tmux {
    /// A detached session `t` of `w × h` on a private socket that keeps a pane after its
    /// process exits; `None` where tmux is not installed.
    fn start(label: &str, w: u16, h: u16) -> Option<Self> {
        if Command::new("tmux").arg("-V").output().is_err() {
            eprintln!("tmux not installed; skipped");
            return None;
        }
        let t = Tmux {
            socket: format!("tomteach-{label}-{}", std::process::id()),
        };
        let (w, h) = (w.to_string(), h.to_string());
        t.run(&[
            "-f",
            "/dev/null",
            "new-session",
            "-d",
            "-s",
            "t",
            "-x",
            &w,
            "-y",
            &h,
            "-e",
            "TERM=xterm-256color",
        ]);
        t.run(&["set-option", "-t", "t", "remain-on-exit", "on"]);
        Some(t)
    }

    fn run(&self, args: &[&str]) -> String {
        let out = Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("running tmux");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn screen(&self) -> String {
        self.run(&["capture-pane", "-p", "-t", "t"])
    }

    /// Waits (bounded) until the screen satisfies `pred`; returns the screen.
    fn wait_for(&self, what: &str, pred: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let s = self.screen();
            if pred(&s) {
                return s;
            }
            assert!(
                Instant::now() < deadline,
                "timed out waiting for {what}:\n{s}"
            );
            sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        self.run(&["kill-server"]);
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
        "{} --seats human:Ana,sim,sim,sim --condition tom2 --particles 300 --rounds 8 --emd-points 50 --save-dir {}; echo $? > {}",
        env!("CARGO_BIN_EXE_tomteach"),
        status_dir.path().join("saves").display(),
        status_file.display()
    );
    t.run(&["respawn-pane", "-k", "-t", "t", &cmd]);
    let s = t.wait_for("the hand-off", |s| s.contains("Next teacher: Ana"));
    assert!(s.contains("round 1/8"), "{s}");
    t.run(&["send-keys", "-t", "t", "Enter"]);
    let before = t.wait_for("the slate", |s| s.contains("pick a query"));
    assert!(before.contains("Learner alignment"), "{before}");
    t.run(&["send-keys", "-t", "t", "a"]);
    let after = t.wait_for("round 2", |s| s.contains("round 2/8"));
    assert!(after.contains("answered A"), "{after}");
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
    let deadline = Instant::now() + Duration::from_secs(20);
    let status = loop {
        if let Ok(status) = std::fs::read_to_string(&status_file) {
            if status.ends_with('\n') {
                break status;
            }
        }
        assert!(
            Instant::now() < deadline,
            "the console did not exit after q"
        );
        sleep(Duration::from_millis(100));
    };
    assert_eq!(status.trim(), "0", "exit status");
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
        "{} --seats human:Ana,sim,sim,sim --condition tom2 --particles 300 --rounds 8 --emd-points 50 --save-dir {}; echo $? > {}",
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
