//! End to end in tmux with three terminals — the host, Ana and Ben — running the real
//! binary: Ana answers and the overview advances, Ben's terminal never shows Ana's answer,
//! Ana's terminal is killed mid-turn and she rejoins where she was, the session finishes,
//! every participant is told it ended, and the save resumes under a new host; and `join`
//! without `--seat`, which offers the free person seats in a picker (or takes the only
//! one); and a double-pressed answer key, which answers one query only. Skipped
//! where tmux is not installed, except under CI (the `CI` variable set).

use crate::util::tmux;
use tmux::{quit_host, Lab};

#[test]
fn three_terminals_play_a_pilot_and_its_save_resumes() {
    let Some(Lab { t, dir, run, bin }) = Lab::start("live") else {
        return;
    };
    let saves = dir.path().join("saves");
    let host = format!(
        "{bin} host --name e2e --seats human:Ana,human:Ben --condition tom2 --rounds 4 --turns-per-seat 1 --particles 300 --emd-points 50 --seed 0 --save-dir {}; echo host exit $?; sleep 120",
        saves.display()
    );
    t.open("host", 120, 40, &host);
    t.wait_for("host", "the overview", |s| {
        s.contains("waiting for Ana — not connected")
    });
    let socket = run.join("tomteach").join("e2e.sock");
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode(socket.parent().unwrap()), 0o700);
        assert_eq!(mode(&socket), 0o600);
    }
    let join = |seat: &str| format!("{bin} join e2e --seat {seat}; echo join exit $?; sleep 120");
    t.open("ana", 80, 24, &join("Ana"));
    t.open("ben", 80, 24, &join("Ben"));
    t.wait_for("ana", "her hand-off", |s| s.contains("Next teacher: Ana"));
    t.wait_for("ben", "Ana's turn", |s| {
        s.contains("Ana is teaching round 1")
    });
    t.keys("ana", "Enter");
    t.wait_for("ana", "the slate", |s| s.contains("pick a query"));
    t.keys("ana", "a");
    t.wait_for("ana", "her answer", |s| s.contains("Ana answered A"));
    t.wait_for("host", "round 2", |s| {
        s.contains("round 2/4") && s.contains("Ana answered A")
    });
    let ben = t.wait_for("ben", "his hand-off", |s| s.contains("Next teacher: Ben"));
    assert!(!ben.contains("Ana answered"), "{ben}");
    t.keys("ben", "Enter");
    t.wait_for("ben", "his slate", |s| s.contains("pick a query"));
    t.keys("ben", "b");
    t.wait_for("ana", "her second turn", |s| {
        s.contains("Next teacher: Ana")
    });
    t.keys("ana", "Enter");
    let mid = t.wait_for("ana", "the slate of round 3", |s| {
        s.contains("pick a query")
    });
    assert!(!mid.contains("Ben answered"), "{mid}");
    // Ana's terminal goes away mid-turn (a dropped SSH connection).
    t.run(&["kill-session", "-t", "ana"]);
    t.wait_for("host", "Ana gone", |s| {
        s.contains("waiting for Ana — not connected")
    });
    t.open("ana2", 80, 24, &join("Ana"));
    t.wait_for("ana2", "her turn restored", |s| {
        s.contains("Round 3") && s.contains("pick a query")
    });
    t.keys("ana2", "a");
    t.wait_for("ben", "his last turn", |s| s.contains("Next teacher: Ben"));
    t.keys("ben", "Enter");
    t.wait_for("ben", "his slate", |s| s.contains("pick a query"));
    t.keys("ben", "a");
    t.wait_for("host", "the end", |s| s.contains("finished"));
    t.keys("host", "q");
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
    for seat in ["ana2", "ben"] {
        t.wait_for(seat, "the end notice", |s| {
            s.contains("the session ended and was saved") && s.contains("join exit 0")
        });
    }
    assert!(!socket.exists(), "the host removes its socket");
    // The save resumes under a new host, by the command the host printed and recorded
    // (issue 21, item 9: it named neither the save directory nor the save).
    let command = recorded_resume(&saves);
    assert!(command.contains("--save-dir"), "{command}");
    let printed = t.run(&["capture-pane", "-p", "-J", "-S", "-200", "-t", "host"]);
    assert!(
        printed.contains(&format!("Resume it with: {command}")),
        "{printed}"
    );
    let as_run = command.replacen("tomteach", &bin, 1);
    t.open(
        "again",
        120,
        40,
        &format!("{as_run}; echo host exit $?; sleep 120"),
    );
    t.wait_for("again", "the resumed session", |s| {
        s.contains("host e2e") && s.contains("finished")
    });
    // SIGTERM prints the same command.
    let shell = t.run(&["display-message", "-p", "-t", "again", "#{pane_pid}"]);
    let shell = shell.trim();
    let children = std::fs::read_to_string(format!("/proc/{shell}/task/{shell}/children"))
        .expect("the pane's shell and its child");
    let host = children
        .split_whitespace()
        .next()
        .expect("the host process");
    let killed = std::process::Command::new("kill")
        .args(["-TERM", host])
        .status()
        .unwrap();
    assert!(killed.success());
    t.wait_for("again", "its exit", |s| s.contains("host exit 130"));
    let printed = t.run(&["capture-pane", "-p", "-J", "-S", "-200", "-t", "again"]);
    assert!(
        printed.contains(&format!("resume it with: {command}")),
        "{printed}"
    );
}

/// The command in the host's record that resumes its session (the `resume` line).
fn recorded_resume(saves: &std::path::Path) -> String {
    let record = std::fs::read_dir(saves)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.to_string_lossy().ends_with(".host.jsonl"))
        .expect("the host's record");
    let text = std::fs::read_to_string(&record).unwrap();
    text.lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .find(|v| v["event"] == "resume")
        .and_then(|v| v["command"].as_str().map(String::from))
        .unwrap_or_else(|| panic!("no resume line in {}:\n{text}", record.display()))
}

#[test]
fn join_without_a_seat_picks_one_in_a_real_terminal() {
    let Some(Lab {
        t,
        dir,
        run: _,
        bin,
    }) = Lab::start("picker")
    else {
        return;
    };
    let host = format!(
        "{bin} host --name pick --seats human:Ana,sim,human:Cleo,human:Dan --condition evr --rounds 4 --particles 300 --emd-points 50 --seed 0 --save-dir {}; echo host exit $?; sleep 120",
        dir.path().join("saves").display()
    );
    t.open("host", 120, 40, &host);
    t.wait_for("host", "the overview", |s| {
        s.contains("waiting for Ana — not connected")
    });
    // Ana takes her seat by name; the picker then offers the two free person seats.
    let join = |seat: &str| format!("{bin} join pick{seat}; echo join exit $?; sleep 120");
    t.open("ana", 80, 24, &join(" --seat Ana"));
    t.wait_for("ana", "her hand-off", |s| s.contains("Next teacher: Ana"));
    t.open("p", 80, 24, &join(""));
    let picker = t.wait_for("p", "the picker", |s| s.contains("pick: choose your seat"));
    assert!(
        picker.contains("3 Cleo") && picker.contains("4 Dan") && !picker.contains("1 Ana"),
        "{picker}"
    );
    t.keys("p", "Down");
    t.wait_for("p", "Dan chosen", |s| s.contains("› 4 Dan"));
    t.keys("p", "Enter");
    t.wait_for("p", "Dan's seat", |s| s.contains("Ana is teaching round 1"));
    t.wait_for("host", "Dan attached", |s| {
        s.contains("Dan") && !s.contains("Dan      not connected")
    });
    // With one person seat left, a join without a seat takes it: no picker.
    t.open("cleo", 80, 24, &join(""));
    let cleo = t.wait_for("cleo", "Cleo's seat", |s| {
        s.contains("Ana is teaching round 1")
    });
    assert!(!cleo.contains("choose your seat"), "{cleo}");
    quit_host(&t);
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
    for seat in ["ana", "p", "cleo"] {
        t.wait_for(seat, "the end notice", |s| {
            s.contains("the session ended and was saved") && s.contains("join exit 0")
        });
    }
}

#[test]
fn a_double_pressed_answer_key_in_a_real_terminal_answers_one_query() {
    let Some(Lab {
        t,
        dir,
        run: _,
        bin,
    }) = Lab::start("double")
    else {
        return;
    };
    let saves = dir.path().join("saves");
    let host = format!(
        "{bin} host --name dbl --seats human:Ana,sim --condition evr --rounds 6 --turns-per-seat 3 --particles 300 --emd-points 50 --save-dir {}; echo host exit $?; sleep 120",
        saves.display()
    );
    t.open("host", 120, 40, &host);
    t.wait_for("host", "the overview", |s| {
        s.contains("waiting for Ana — not connected")
    });
    t.open(
        "ana",
        100,
        30,
        &format!("{bin} join dbl --seat Ana; echo join exit $?; sleep 120"),
    );
    t.wait_for("ana", "her hand-off", |s| s.contains("Next teacher: Ana"));
    t.keys("ana", "Enter");
    t.wait_for("ana", "round 1's query", |s| {
        s.contains("Round 1 · the learner asks Ana")
    });
    // Both keys in one write, as a double press over SSH arrives.
    t.run(&["send-keys", "-t", "ana", "-l", "aa"]);
    let ana = t.wait_for("ana", "round 2 and the dropped key", |s| {
        s.contains("Round 2 · the learner asks Ana") && s.contains("1 answer key")
    });
    assert!(!ana.contains("computing"), "{ana}");
    // The next query waits for a fresh key: nothing more is answered.
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let ana = t.screen("ana");
    assert!(ana.contains("Round 2 · the learner asks Ana"), "{ana}");
    assert!(!ana.contains("computing"), "{ana}");
    t.wait_for("host", "round 2 on the overview", |s| {
        s.contains("round 2/6")
    });
    quit_host(&t);
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
    let save = std::fs::read_dir(&saves)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "json"))
        .expect("a save");
    let (_, session) = tomteach::persist::save::load(&save).unwrap();
    let answered: Vec<usize> = session
        .history()
        .iter()
        .filter_map(|e| match e {
            tomteach::sim::session::Event::Answered { round, .. } => Some(*round),
            _ => None,
        })
        .collect();
    assert_eq!(answered, [1], "exactly one answer");
}
