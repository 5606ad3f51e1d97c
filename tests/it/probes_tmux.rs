//! Probes in real terminals (`tomteach host --probes`, two participants who `join`): Ana's
//! probe takes her whole screen once her hand-off card is read — the learner's panes
//! hidden — while Ben's terminal shows only that Ana is up; Ana's terminal killed with
//! the probe up (the pty closed under it) comes back to the same probe, which she
//! answers; and at the end Ben waits while Ana answers hers. Skipped where tmux is not
//! installed, except under CI.

use crate::util::tmux::Lab;

#[test]
fn a_probe_hides_the_learner_from_its_person_and_survives_a_dropped_terminal() {
    let Some(Lab {
        t,
        dir,
        run: _run,
        bin,
    }) = Lab::start("probes")
    else {
        return;
    };
    let saves = dir.path().join("saves");
    let host = format!(
        "{bin} host --name e2e --seats human:Ana,human:Ben --condition tom2 --rounds 2 --turns-per-seat 1 --particles 300 --emd-points 50 --seed 0 --probes weights@handoff,ranking@end --save-dir {}; echo host exit $?; sleep 120",
        saves.display()
    );
    t.open("host", 120, 40, &host);
    t.wait_for("host", "the overview", |s| {
        s.contains("Ana — not connected")
    });
    let join = |seat: &str| format!("{bin} join e2e --seat {seat}; echo join exit $?; sleep 120");
    t.open("ana", 80, 24, &join("Ana"));
    t.open("ben", 80, 24, &join("Ben"));
    t.wait_for("ana", "her hand-off", |s| s.contains("Next teacher: Ana"));
    t.keys("ana", "Enter");
    let probe = t.wait_for("ana", "her probe", |s| {
        s.contains("What does the learner think matters, and which way?")
    });
    // SAGAT: nothing of the learner on her screen while the probe is up.
    for hidden in [
        "alignment",
        "Model error",
        "Belief map",
        "pick a query",
        "Inbox",
    ] {
        assert!(!probe.contains(hidden), "{hidden:?} on\n{probe}");
    }
    let ben = t.wait_for("ben", "Ana's turn", |s| {
        s.contains("Ana is teaching round 1")
    });
    assert!(!ben.contains("What does the learner think"), "{ben}");
    // Her terminal goes away with the probe up, and comes back to the same probe.
    t.keys("ana", "Right");
    t.run(&["kill-session", "-t", "ana"]);
    t.wait_for("host", "Ana gone", |s| s.contains("Ana — not connected"));
    t.open("ana2", 80, 24, &join("Ana"));
    t.wait_for("ana2", "her probe again", |s| {
        s.contains("What does the learner think matters, and which way?")
    });
    for k in ["Right", "Right", "Down", "Left", "Enter"] {
        t.keys("ana2", k);
    }
    t.wait_for("ana2", "her slate", |s| s.contains("pick a query"));
    t.keys("ana2", "a");
    // Ben's turn: his own probe, then his step.
    t.wait_for("ben", "his hand-off", |s| s.contains("Next teacher: Ben"));
    t.keys("ben", "Enter");
    t.wait_for("ben", "his probe", |s| {
        s.contains("What does the learner think matters, and which way?")
    });
    for k in ["Left", "Enter"] {
        t.keys("ben", k);
    }
    t.wait_for("ben", "his slate", |s| s.contains("pick a query"));
    t.keys("ben", "b");
    // The end: Ana's ranking first; Ben waits on her, and is not told the session is over.
    t.wait_for("ana2", "her end probe", |s| {
        s.contains("Which features does the learner think matter most?")
    });
    let waiting = t.wait_for("ben", "waiting on Ana", |s| {
        s.contains("The rounds are over: waiting for Ana.")
    });
    assert!(!waiting.contains("session is over"), "{waiting}");
    assert!(!waiting.contains("Which features"), "{waiting}");
    for k in ["1", "2", "3", "4", "5", "6", "7", "Enter"] {
        t.keys("ana2", k);
    }
    t.wait_for("ben", "his end probe", |s| {
        s.contains("Which features does the learner think matter most?")
    });
    for k in ["7", "6", "5", "4", "3", "2", "1", "Enter"] {
        t.keys("ben", k);
    }
    t.wait_for("host", "the end", |s| s.contains("finished"));
    t.keys("host", "q");
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
    // Every answer is in the save, the dropped terminal's too.
    let save = std::fs::read_dir(&saves)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "json"))
        .unwrap();
    let save: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(save).unwrap()).unwrap();
    let probed: Vec<&serde_json::Value> = (save["history"].as_array().unwrap().iter())
        .filter(|e| e["event"] == "probed")
        .collect();
    assert_eq!(probed.len(), 4, "{probed:?}");
    // The draft typed before the drop stayed on the terminal that went: only what was
    // handed in counts.
    assert_eq!(
        probed[0]["answer"]["weights"],
        serde_json::json!([0.2, -0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    );
    assert!(probed.iter().all(|p| p.get("simulated").is_none()));
    // Ana's came after her terminal re-attached: flagged, and timed from its first showing
    // (before the drop), not from the new terminal's own clock.
    assert_eq!(probed[0]["after_reconnect"], true);
    assert!(probed[1].get("after_reconnect").is_none());
}
