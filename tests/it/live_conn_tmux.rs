//! The real binary in tmux, for what a host's connections do in real terminals: a joined
//! terminal that is stopped (`SIGSTOP`: it neither reads nor closes, as when a laptop's
//! Wi-Fi drops) loses its seat after the heartbeat timeout and its participant rejoins; a
//! class watches a demo session (and a study refuses watchers); and the seat picker is
//! kept fresh while several people join at once. Skipped where tmux is not installed,
//! except under CI (the `CI` variable set).

use crate::util::{host_record, tmux};
use std::process::Command;

use tmux::{quit_host, Lab, Tmux};

/// The `tomteach` process running in session `name`'s pane (a child of its shell).
fn tomteach_in(t: &Tmux, name: &str) -> i32 {
    let shell = t.pid(name);
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
    loop {
        for e in std::fs::read_dir("/proc").unwrap().flatten() {
            let Ok(pid) = e.file_name().to_string_lossy().parse::<i32>() else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else {
                continue;
            };
            // pid (comm) state ppid ...
            let Some(rest) = stat.rsplit_once(") ").map(|(_, r)| r.to_string()) else {
                continue;
            };
            let ppid: i32 = rest.split(' ').nth(1).unwrap_or("0").parse().unwrap_or(0);
            if ppid == shell && stat.contains("(tomteach)") {
                return pid;
            }
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no tomteach in {name}"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

fn signal(pid: i32, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .unwrap()
        .success();
    assert!(ok, "kill {sig} {pid}");
}

#[test]
fn a_stopped_terminal_loses_its_seat_and_its_participant_rejoins() {
    let Some(Lab {
        t,
        dir,
        run: _,
        bin,
    }) = Lab::start("silent")
    else {
        return;
    };
    let saves = dir.path().join("saves");
    let host = format!(
        "{bin} host --name quiet --seats human:Ana,human:Ben --condition tom2 --rounds 4 --particles 300 --emd-points 50 --heartbeat-timeout 3 --save-dir {}; echo host exit $?; sleep 120",
        saves.display()
    );
    t.open("host", 120, 40, &host);
    t.wait_for("host", "the overview", |s| {
        s.contains("waiting for Ana — not connected")
    });
    let join = |seat: &str| format!("{bin} join quiet --seat {seat}; echo join exit $?; sleep 120");
    t.open("ana", 80, 24, &join("Ana"));
    t.wait_for("ana", "her hand-off", |s| s.contains("Next teacher: Ana"));
    t.wait_for("host", "Ana attached", |s| {
        s.contains("waiting for Ana — hand-off card")
    });
    // Her terminal stops: no FIN, no RST, no more reading.
    let ana = tomteach_in(&t, "ana");
    signal(ana, "-STOP");
    t.wait_for("host", "Ana timed out", |s| {
        s.contains("waiting for Ana — not connected")
    });
    let record = host_record(&saves);
    assert!(
        record.contains(r#""event":"detached","seat":0,"seat_name":"Ana","why":"timed out""#),
        "{record}"
    );
    // She comes back on another terminal: the seat is hers without --take-over.
    t.open("ana2", 80, 24, &join("Ana"));
    t.wait_for("ana2", "her hand-off again", |s| {
        s.contains("Next teacher: Ana")
    });
    // The stopped terminal, continued, finds itself disconnected.
    signal(ana, "-CONT");
    t.wait_for("ana", "the old terminal's end", |s| {
        s.contains("join exit 0") && s.contains("the host closed the connection")
    });
    quit_host(&t);
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
}

#[test]
fn a_class_watches_a_demo_session_and_a_study_refuses_watchers() {
    let Some(Lab { t, dir, run, bin }) = Lab::start("watch") else {
        return;
    };
    let host = format!(
        "{bin} host --name lecture --clients demo --max-watchers 1 --seats human:Ana,sim --condition tom2 --rounds 4 --particles 300 --emd-points 50 --save-dir {}; echo host exit $?; sleep 120",
        dir.path().join("saves").display()
    );
    t.open("host", 120, 40, &host);
    t.wait_for("host", "the overview", |s| {
        s.contains("waiting for Ana — not connected")
    });
    t.open(
        "watcher",
        80,
        24,
        &format!("{bin} join lecture --watch; echo join exit $?; sleep 120"),
    );
    let watching = t.wait_for("watcher", "the session", |s| s.contains("Round 1"));
    assert!(!watching.contains("Next teacher"), "{watching}");
    // A watcher is not a participant: Ana's seat is still free, and she takes it.
    t.open(
        "ana",
        80,
        24,
        &format!("{bin} join lecture; echo join exit $?; sleep 120"),
    );
    t.wait_for("ana", "her hand-off", |s| s.contains("Next teacher: Ana"));
    t.keys("ana", "Enter");
    t.wait_for("ana", "her slate", |s| s.contains("pick a query"));
    t.keys("ana", "a");
    t.wait_for("watcher", "Ana's answer", |s| s.contains("Ana answered A"));
    // A key that would act only says so.
    t.keys("watcher", "a");
    t.wait_for("watcher", "the notice", |s| s.contains("you are watching"));
    // The second watcher is one too many.
    let env = ("XDG_RUNTIME_DIR", run.as_os_str());
    let out = Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .args(["join", "lecture", "--watch"])
        .env(env.0, env.1)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("already has its 1 watchers"), "{err}");
    quit_host(&t);
    t.wait_for("watcher", "the end notice", |s| {
        s.contains("the session ended") && s.contains("join exit 0")
    });

    // A study refuses watchers.
    let host = format!(
        "{bin} host --name study --seats human:Ana,sim --condition tom2 --rounds 4 --particles 300 --emd-points 50 --save-dir {}; echo host exit $?; sleep 120",
        dir.path().join("saves").display()
    );
    t.open("study", 120, 40, &host);
    t.wait_for("study", "the overview", |s| {
        s.contains("waiting for Ana — not connected")
    });
    let out = Command::new(env!("CARGO_BIN_EXE_tomteach"))
        .args(["join", "study", "--watch"])
        .env(env.0, env.1)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--watch") && err.contains("--clients demo"),
        "{err}"
    );
    t.keys("study", "q");
    t.wait_for("study", "the quit question", |s| {
        s.contains("Quit this session?")
    });
    t.keys("study", "y");
    t.wait_for("study", "the host's exit", |s| s.contains("host exit 0"));
}

#[test]
fn the_picker_follows_seats_taken_meanwhile_and_says_so() {
    let Some(Lab {
        t,
        dir,
        run: _,
        bin,
    }) = Lab::start("fresh")
    else {
        return;
    };
    let host = format!(
        "{bin} host --name rush --seats human:Ana,human:Ben,human:Cleo --condition evr --rounds 4 --particles 300 --emd-points 50 --save-dir {}; echo host exit $?; sleep 120",
        dir.path().join("saves").display()
    );
    t.open("host", 120, 40, &host);
    t.wait_for("host", "the overview", |s| {
        s.contains("waiting for Ana — not connected")
    });
    let join = |seat: &str| format!("{bin} join rush{seat}; echo join exit $?; sleep 120");
    t.open("p", 80, 24, &join(""));
    t.wait_for("p", "the picker", |s| {
        s.contains("1 Ana") && s.contains("2 Ben") && s.contains("3 Cleo")
    });
    // Ben takes his seat elsewhere: the picker drops it within a second or so.
    t.open("ben", 80, 24, &join(" --seat Ben"));
    t.wait_for("ben", "Ben's seat", |s| s.contains("Ana is"));
    t.wait_for("p", "Ben gone from the picker", |s| {
        !s.contains("2 Ben") && s.contains("1 Ana") && s.contains("3 Cleo")
    });
    // Ana is taken while the picker cannot look (stopped), and Enter was already typed.
    let picker = tomteach_in(&t, "p");
    signal(picker, "-STOP");
    t.open("ana", 80, 24, &join(" --seat Ana"));
    t.wait_for("ana", "Ana's seat", |s| s.contains("Next teacher: Ana"));
    t.keys("p", "Enter");
    signal(picker, "-CONT");
    let refused = t.wait_for("p", "the refusal", |s| {
        s.contains("Ana was taken a moment ago; free seats: Cleo")
    });
    assert!(!refused.contains("take-over"), "{refused}");
    // The picker goes on: Cleo's seat is taken from it.
    t.keys("p", "Enter");
    t.wait_for("p", "Cleo's seat", |s| s.contains("Ana is"));
    quit_host(&t);
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
}
