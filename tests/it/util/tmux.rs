//! A tmux server of the test's own (`tmux -L`), for the end-to-end tests that run the real
//! binary in terminals (`tests/it/live_tmux.rs`, `tests/it/live_binary.rs`). The server is
//! killed when the value is dropped. Each test file uses what it needs of it.

use std::process::Command;
use std::thread::sleep;
use std::time::{Duration, Instant};

pub struct Tmux {
    socket: String,
}

impl Tmux {
    /// A private server named after `label` and this process; `None` where tmux is not
    /// installed, which fails the test under CI (the `CI` variable set).
    pub fn start(label: &str) -> Option<Self> {
        if Command::new("tmux").arg("-V").output().is_err() {
            assert!(
                std::env::var_os("CI").is_none(),
                "tmux is not installed under CI"
            );
            eprintln!("tmux not installed; skipped");
            return None;
        }
        Some(Tmux {
            socket: format!("tomteach-{label}-{}", std::process::id()),
        })
    }

    pub fn run(&self, args: &[&str]) -> String {
        let out = Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("running tmux");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// A terminal `name` of `w × h` running `cmd`, its pane kept after the process exits.
    /// The commands end with a `sleep`, so that what they print last is read by tmux
    /// before the pane's process is gone.
    pub fn open(&self, name: &str, w: u16, h: u16, cmd: &str) {
        self.new_session(name, w, h, None);
        self.run(&["set-option", "-t", name, "remain-on-exit", "on"]);
        self.run(&["respawn-pane", "-k", "-t", name, cmd]);
    }

    /// A detached session `name` of `w × h` running `cmd` (a shell without one).
    pub fn new_session(&self, name: &str, w: u16, h: u16, cmd: Option<&str>) {
        let (w, h) = (w.to_string(), h.to_string());
        let mut args = vec![
            "-f",
            "/dev/null",
            "new-session",
            "-d",
            "-s",
            name,
            "-x",
            &w,
            "-y",
            &h,
            "-e",
            "TERM=xterm-256color",
        ];
        args.extend(cmd);
        self.run(&args);
    }

    pub fn keys(&self, name: &str, keys: &str) {
        self.run(&["send-keys", "-t", name, keys]);
    }

    /// The pane with its history (what was printed before the screen scrolled).
    pub fn screen(&self, name: &str) -> String {
        self.run(&["capture-pane", "-p", "-S", "-200", "-t", name])
    }

    /// What `name` shows now, without its history.
    pub fn visible(&self, name: &str) -> String {
        self.run(&["capture-pane", "-p", "-t", name])
    }

    /// Waits (up to a minute) until `name`'s screen with its history satisfies `pred`;
    /// returns it.
    pub fn wait_for(&self, name: &str, what: &str, pred: impl Fn(&str) -> bool) -> String {
        until(name, what, || self.screen(name), pred)
    }

    /// Waits (up to a minute) until what `name` shows now satisfies `pred`; returns it.
    pub fn wait_visible(&self, name: &str, what: &str, pred: impl Fn(&str) -> bool) -> String {
        until(name, what, || self.visible(name), pred)
    }

    /// The pid of the process in session `name`'s pane.
    pub fn pid(&self, name: &str) -> i32 {
        self.run(&["display-message", "-p", "-t", name, "#{pane_pid}"])
            .trim()
            .parse()
            .expect("a pane pid")
    }
}

/// Reads `read` every 100 ms until `pred` holds, for up to a minute.
fn until(name: &str, what: &str, read: impl Fn() -> String, pred: impl Fn(&str) -> bool) -> String {
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let s = read();
        if pred(&s) {
            return s;
        }
        assert!(
            Instant::now() < deadline,
            "{name}: timed out waiting for {what}:\n{s}"
        );
        sleep(Duration::from_millis(100));
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        self.run(&["kill-server"]);
    }
}

/// A runtime directory of the test's own under `dir` (for the host's socket), and the
/// command line that runs the binary with it.
pub fn runtime(dir: &std::path::Path) -> (std::path::PathBuf, String) {
    let run = dir.join("run");
    std::fs::create_dir(&run).unwrap();
    let bin = format!(
        "env XDG_RUNTIME_DIR={} {}",
        run.display(),
        env!("CARGO_BIN_EXE_tomteach")
    );
    (run, bin)
}

/// What every test of the real binary in terminals starts from: a tmux server of its own,
/// a directory of its own, a runtime directory in it (for the host's socket) and the
/// command line that runs the binary with that runtime directory.
pub struct Lab {
    pub t: Tmux,
    pub dir: tempfile::TempDir,
    pub run: std::path::PathBuf,
    pub bin: String,
}

impl Lab {
    /// `None` where tmux is not installed (see [`Tmux::start`]).
    pub fn start(label: &str) -> Option<Lab> {
        let t = Tmux::start(label)?;
        let dir = tempfile::tempdir().unwrap();
        let (run, bin) = runtime(dir.path());
        Some(Lab { t, dir, run, bin })
    }
}

/// Quits the host in window `host` the way its experimenter does: `q`, then `y` to the
/// question.
pub fn quit_host(t: &Tmux) {
    t.keys("host", "q");
    t.wait_for("host", "the quit question", |s| {
        s.contains("Quit this session?")
    });
    t.keys("host", "y");
}
