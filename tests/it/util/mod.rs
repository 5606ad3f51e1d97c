//! What the tests share: the binary, screens drawn on ratatui's `TestBackend`, a joined
//! client waited on, a host's record, and the modules for tmux, an in-process host, the
//! raw protocol client, sampling, and two records of a session compared decision for decision.

pub mod decisions;
pub mod hosting;
pub mod sampling;
pub mod study;
pub mod tmux;
pub mod wire;

use std::path::Path;
use std::time::{Duration, Instant};

use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::{Frame, Terminal};
use tomteach::tui::app::App;
use tomteach::tui::join::Joined;

/// How long a test waits for something that should come at once.
pub const WAIT: Duration = Duration::from_secs(120);

/// The real binary, as `cargo` built it for the tests.
pub fn tomteach() -> assert_cmd::Command {
    assert_cmd::Command::cargo_bin("tomteach").expect("the binary is built")
}

/// A file's text, or a panic that names it.
pub fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A tiny configuration for `tomteach sim` (two trials at d = 4, seconds a run).
pub const TINY: [&str; 10] = [
    "--trials",
    "2",
    "--dims",
    "4",
    "--particles",
    "150",
    "--rounds",
    "6",
    "--emd-points",
    "40",
];

/// `tomteach sim EXPERIMENT` on [`TINY`] and `extra`, quiet, into `out`.
pub fn sim(experiment: &str, out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    tomteach()
        .arg("sim")
        .arg(experiment)
        .args(TINY)
        .args(extra)
        .arg("--quiet")
        .arg("--out")
        .arg(out)
        .assert()
}

/// A buffer's text, one line per row, trailing blanks trimmed.
pub fn text(buf: &Buffer) -> String {
    let mut out = String::new();
    for y in 0..buf.area.height {
        let line: String = (0..buf.area.width).map(|x| buf[(x, y)].symbol()).collect();
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// What `draw` draws on a `w`×`h` terminal.
pub fn drawn(w: u16, h: u16, draw: impl FnOnce(&mut Frame)) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(draw).unwrap();
    text(t.backend().buffer())
}

/// The console's screen of `app` at `w`×`h`.
pub fn screen(app: &App, w: u16, h: u16) -> String {
    drawn(w, h, |f| tomteach::tui::view::draw(f, app))
}

/// The experimenter's console drawing the session `app` shows, as it stands.
pub fn console_of(app: &App) -> App {
    let mut console = App::new(
        app.scenario().clone(),
        app.config().clone(),
        app.view().clone(),
        tomteach::tui::app::AppOptions::default(),
    );
    console.mirror_host(app.view(), app.shown(), false, false, None);
    console
}

/// Reads `joined`'s socket until its 80×24 screen satisfies `done`; returns that screen.
pub fn wait_for(joined: &mut Joined, done: impl Fn(&str) -> bool) -> String {
    let start = Instant::now();
    loop {
        joined.receive(Duration::from_millis(20)).unwrap();
        let s = screen(&joined.app, 80, 24);
        if done(&s) {
            return s;
        }
        assert!(start.elapsed() < WAIT, "never came:\n{s}");
    }
}

/// The host's record (`*.host.jsonl`) in `saves`, empty while there is none.
pub fn host_record(saves: &Path) -> String {
    std::fs::read_dir(saves)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().ends_with(".host.jsonl"))
        .map(|e| std::fs::read_to_string(e.path()).unwrap_or_default())
        .collect()
}

/// Runs the test `name` (its path in this binary) alone in a process of its own and
/// asserts it passed; `true` inside that process, where the caller does the work. For a
/// test that counts the process's threads, which the tests running beside it would change.
pub fn alone(name: &str) -> bool {
    const ALONE: &str = "TOMTEACH_TEST_ALONE";
    if std::env::var_os(ALONE).is_some() {
        return true;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([name, "--exact", "--include-ignored", "--test-threads=1"])
        .env(ALONE, "1")
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && said.contains("1 passed"),
        "{name} alone: {said}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    false
}
