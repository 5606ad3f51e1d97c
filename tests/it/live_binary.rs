//! The real host binary in tmux (a tmux socket of its own), prodded from this process.
//!
//! * Ended from outside — SIGTERM, or its terminal gone (tmux's session killed, which hangs
//!   the tty up and sends SIGHUP) — it still tells every attached client that the session
//!   ended and was saved, exits, leaves a save that loads, and records its end and why.
//! * Garbage on its socket (random bytes, an oversized frame, a wrong version, half a
//!   message then silence) gets each sender an error and a hang-up, is in the host's
//!   record, and leaves the host and an attached client as they were.
//!
//! Skipped where tmux is not installed, except under CI (the `CI` variable set).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::thread::sleep;
use std::time::{Duration, Instant};

use tomteach::live::conn::{Connection, Received};
use tomteach::live::protocol::{Action, ToClient, ToHost, Want, VERSION};

use crate::util::tmux;
use tmux::Tmux;

const WAIT: Duration = Duration::from_secs(60);

fn alive(pid: i32) -> bool {
    Command::new("kill")
        .args(["-0", &pid.to_string()])
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Waits (at most [`WAIT`]) for `pred`.
fn wait_until(what: &str, pred: impl Fn() -> bool) {
    let deadline = Instant::now() + WAIT;
    while !pred() {
        assert!(Instant::now() < deadline, "timed out waiting for {what}");
        sleep(Duration::from_millis(50));
    }
}

/// A host in tmux session `host` (its process is the pane's: `exec`), with Ana attached
/// from this process; returns the host's pid, Ana's connection and the save directory.
fn host_with_ana(t: &Tmux, dir: &Path) -> (i32, Connection, PathBuf) {
    let run = dir.join("run");
    std::fs::create_dir(&run).unwrap();
    let saves = dir.join("saves");
    let cmd = format!(
        "exec env XDG_RUNTIME_DIR={} {} host --name sig --seats human:Ana,human:Ben --condition tom2 --rounds 4 --particles 300 --emd-points 50 --seed 0 --save-dir {}",
        run.display(),
        env!("CARGO_BIN_EXE_tomteach"),
        saves.display()
    );
    t.new_session("host", 120, 40, Some(&cmd));
    let pid = t.pid("host");
    let socket = run.join("tomteach").join("sig.sock");
    wait_until("the host's socket", || socket.exists());
    let mut conn = Connection::connect(&socket).unwrap();
    conn.send(&ToHost::Hello {
        version: VERSION,
        want: Want::Seat {
            seat: "Ana".into(),
            take_over: false,
        },
    })
    .unwrap();
    let welcome = next(&mut conn);
    assert!(
        matches!(welcome, Some(ToClient::Welcome { seat: 0, .. })),
        "{welcome:?}"
    );
    (pid, conn, saves)
}

/// The next message from the host (`None` once it has hung up).
fn next(conn: &mut Connection) -> Option<ToClient> {
    let deadline = Instant::now() + WAIT;
    loop {
        match conn.recv(Duration::from_millis(200)).unwrap() {
            Received::Message(m) => return Some(m),
            Received::Closed => return None,
            Received::Nothing => assert!(Instant::now() < deadline, "the host said nothing"),
        }
    }
}

/// Reads until the host hangs up; returns the last `Ended` message it sent.
fn last_word(conn: &mut Connection) -> Option<String> {
    let mut ended = None;
    while let Some(m) = next(conn) {
        if let ToClient::Ended { message } = m {
            ended = Some(message);
        }
    }
    ended
}

/// The host's record (`*.host.jsonl` in `saves`), a JSON value a line.
fn host_record(saves: &Path) -> Vec<serde_json::Value> {
    let record = std::fs::read_dir(saves)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().ends_with(".host.jsonl"))
        .expect("the host's record");
    std::fs::read_to_string(&record)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// The client was told the session was saved, the host is gone, its save loads, and the
/// last line of its record is the end, for one of the reasons `why` (a killed terminal is
/// both a SIGHUP and a hang-up, whichever comes first).
fn assert_told_exited_and_saved(pid: i32, conn: &mut Connection, saves: &Path, why: &[&str]) {
    assert_eq!(
        last_word(conn).as_deref(),
        Some("the session ended and was saved; the experimenter can resume it")
    );
    wait_until("the host's exit", || !alive(pid));
    let save = std::fs::read_dir(saves)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "json"))
        .expect("a save");
    let (_, session) = tomteach::persist::save::load(&save).unwrap();
    assert_eq!(session.config().seats.len(), 2);
    let record = host_record(saves);
    let last = record.last().expect("a record");
    assert_eq!(last["event"], "ended", "{record:?}");
    assert!(why.contains(&last["why"].as_str().unwrap()), "{last}");
}

#[test]
fn sigterm_tells_every_client_the_session_was_saved() {
    let Some(t) = Tmux::start("signals-term") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (pid, mut ana, saves) = host_with_ana(&t, dir.path());
    let killed = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    assert_told_exited_and_saved(pid, &mut ana, &saves, &["stopped by SIGTERM"]);
}

#[test]
fn a_killed_terminal_tells_every_client_the_session_was_saved() {
    let Some(t) = Tmux::start("signals-hup") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (pid, mut ana, saves) = host_with_ana(&t, dir.path());
    t.run(&["kill-session", "-t", "host"]);
    let why = ["stopped by SIGHUP", "the terminal hung up"];
    assert_told_exited_and_saved(pid, &mut ana, &saves, &why);
}

/// What the host said to a connection before hanging up on it.
fn all_said(conn: &mut Connection) -> Vec<ToClient> {
    let mut said = Vec::new();
    while let Some(m) = next(conn) {
        said.push(m);
    }
    said
}

#[test]
fn garbage_on_a_live_hosts_socket_harms_neither_the_host_nor_a_client() {
    let Some(t) = Tmux::start("signals-garbage") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let (pid, mut ana, saves) = host_with_ana(&t, dir.path());
    let socket = dir.path().join("run").join("tomteach").join("sig.sock");
    // xorshift64 from a fixed seed: the same bytes every run.
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let random: Vec<u8> = (0..4096)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .chain([b'\n'])
        .collect();
    let mut wrong_version = Connection::connect(&socket).unwrap();
    wrong_version
        .send(&ToHost::Hello {
            version: VERSION + 1,
            want: Want::List,
        })
        .unwrap();
    let mut sent = vec![("protocol version", wrong_version)];
    for (why, bytes) in [
        ("not a message", random),
        ("longer than", vec![b'x'; (1 << 20) + 10]),
        ("half a message, then silence", b"{\"type\":\"hel".to_vec()),
    ] {
        let mut c = Connection::connect(&socket).unwrap();
        // The host may hang up before all of an oversized frame is written.
        let _ = c.stream().write_all(&bytes);
        sent.push((why, c));
    }
    for (why, mut c) in sent {
        let said = all_said(&mut c);
        assert!(
            matches!(&said[..], [ToClient::Error { message }] if message.contains(why)),
            "{why}: {said:?}"
        );
    }
    // The host is there, and Ana's terminal plays on.
    assert!(alive(pid));
    ana.send(&ToHost::Act {
        action: Action::Ready,
    })
    .unwrap();
    loop {
        match next(&mut ana) {
            Some(ToClient::Screen { screen }) if !screen.handoff => break,
            Some(_) => {}
            None => panic!("the host hung up on Ana"),
        }
    }
    // Each refusal is in the host's record.
    let dropped: Vec<String> = host_record(&saves)
        .into_iter()
        .filter(|v| v["event"] == "dropped")
        .map(|v| v["why"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(dropped.len(), 4, "{dropped:?}");
    for why in [
        "protocol version",
        "not a message",
        "longer than",
        "half a message, then silence",
    ] {
        assert!(
            dropped.iter().any(|d| d.contains(why)),
            "{why}: {dropped:?}"
        );
    }
    // And it still ends as it should.
    let killed = Command::new("kill")
        .args(["-TERM", &pid.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    assert_told_exited_and_saved(pid, &mut ana, &saves, &["stopped by SIGTERM"]);
}
