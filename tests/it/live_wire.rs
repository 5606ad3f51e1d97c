//! The real `tomteach host` binary (in a tmux terminal, as a host needs one) and its socket:
//!
//! * study mode over the wire: two participants, raw clients speaking the protocol (hello,
//!   welcome, screens, patches, the heartbeat's ping and pong), play a session through
//!   with a simulated seat, and everything each was sent is walked for any value of the
//!   other seat or of the learner (`tests/it/util/wire.rs`), the values the host held read from its
//!   autosave after every step;
//! * `play --join NAME --dir DIR` finds a host that listens in another runtime directory.
//!
//! Skipped where tmux is not installed, except under CI (the `CI` variable set).

use crate::util::tmux;
use crate::util::wire;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use tmux::Lab;
use tomteach::sim::session::Reveal;
use tomteach::sim::Session;
use wire::{assert_pending_is_own, assert_private, play_out, Held};

/// Waits (at most a minute) until `path` exists.
fn wait_for_file(path: &Path) {
    let deadline = Instant::now() + Duration::from_secs(60);
    while !path.exists() {
        assert!(Instant::now() < deadline, "no {}", path.display());
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The session's autosave in `saves` (`session-N.json`), once there is one.
fn autosave(saves: &Path) -> Option<PathBuf> {
    std::fs::read_dir(saves)
        .ok()?
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "json"))
}

#[test]
fn a_study_seat_on_the_binarys_socket_is_sent_nothing_of_another_seat_or_the_learner() {
    let Some(Lab { t, dir, run, bin }) = Lab::start("wire") else {
        return;
    };
    let saves = dir.path().join("saves");
    // A heartbeat of 3 s: the clients are pinged about every second, and answer.
    let host = format!(
        "{bin} host --name wire --clients study --seats human:Ana,human:Ben,sim --condition tom2 --dims 3 --rounds 6 --turns-per-seat 1 --particles 300 --emd-points 50 --seed 0 --heartbeat-timeout 3 --save-dir {}; echo host exit $?; sleep 120",
        saves.display()
    );
    t.open("host", 120, 40, &host);
    let socket = run.join("tomteach").join("wire.sock");
    wait_for_file(&socket);
    let mut held = Held::default();
    let mut keep = || {
        // The autosave is renamed into place after every step; a step read late is kept
        // at the next.
        let Some(Ok((_, session))) = autosave(&saves).map(|p| tomteach::persist::save::load(&p))
        else {
            return;
        };
        if held.views.is_empty() {
            // The session as it began, before any save: its settings and seed draw the
            // same beliefs again.
            held.keep_session(&Session::new(session.config().clone()).unwrap());
        }
        held.keep_session(&session);
    };
    let seats = play_out(&socket, &["Ana", "Ben"], true, true, &mut keep);
    keep();
    t.wait_for("host", "the end", |s| s.contains("finished"));
    assert!(
        held.views.len() > 6,
        "the autosave was read {} times",
        held.views.len()
    );
    assert!(
        held.inbox.iter().any(|i| i.emd_before.is_some()),
        "no statement was scored"
    );
    for s in &seats {
        assert!(
            s.lines.iter().any(|l| l.starts_with(r#"{"type":"ping""#)),
            "seat {} was never pinged",
            s.seat
        );
        let last = s.last_screen().unwrap();
        assert!(last.view.finished());
        // The map was on screen, so sent: its own model is there to be found.
        assert!(last.view.map.models[s.seat].is_some(), "no map was sent");
        assert_private(s, &held, &["Ana", "Ben", "T3"], Reveal::default());
        assert!(
            assert_pending_is_own(s, &held) > 0,
            "seat {} was sent no step of its own",
            s.seat
        );
    }
    t.keys("host", "q");
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
}

#[test]
fn play_join_finds_a_host_in_the_directory_it_is_given() {
    let Some(Lab { t, dir, run, bin }) = Lab::start("playdir") else {
        return;
    };
    let host = format!(
        "{bin} host --name lab --seats human:Ana,sim --condition tom2 --rounds 2 --particles 300 --emd-points 50 --seed 0 --save-dir {}; echo host exit $?; sleep 120",
        dir.path().join("saves").display()
    );
    t.open("host", 120, 40, &host);
    let sockets = run.join("tomteach");
    wait_for_file(&sockets.join("lab.sock"));
    let script = dir.path().join("ana.script");
    std::fs::write(
        &script,
        "expect \"Next teacher: Ana\"\nkey Enter\nexpect \"pick a query\"\nkey a\nexpect \"Ana answered A\"\n",
    )
    .unwrap();
    // The player's own runtime directory is elsewhere: only --dir finds the host.
    let elsewhere = dir.path().join("elsewhere");
    std::fs::create_dir(&elsewhere).unwrap();
    let play = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_tomteach"))
            .args(["play", "--join", "lab", "--seat", "Ana"])
            .args(extra)
            .arg(&script)
            .env("XDG_RUNTIME_DIR", &elsewhere)
            .output()
            .unwrap()
    };
    let lost = play(&[]);
    let err = String::from_utf8_lossy(&lost.stderr);
    assert_eq!(lost.status.code(), Some(2), "{err}");
    assert!(err.contains("no session \"lab\" is running in"), "{err}");
    let found = play(&["--dir", sockets.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&found.stderr);
    assert!(found.status.success(), "{err}");
    t.wait_for("host", "Ana's answer", |s| s.contains("Ana answered A"));
    t.keys("host", "q");
    t.wait_for("host", "the quit question or the exit", |s| {
        s.contains("Quit this session?") || s.contains("host exit 0")
    });
    t.keys("host", "y");
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
}
