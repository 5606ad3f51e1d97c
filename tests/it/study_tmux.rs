//! A study session on the real binary in tmux at 80×24, the host's overview and one
//! participant's joined terminal: the overview fits 80×24 and a smaller terminal is told
//! its own size (issue 21, item 10); a burst of ←/→ on a composed query leaves on screen
//! the value of the query on screen, and the host records nothing refused of the
//! participant for it (item 2); and the participant's screens, through the session, use
//! none of a researcher's words and do not say how an answer compared with the target
//! (item 14). Skipped where tmux is not installed, except under CI (the `CI` variable set).

use crate::util::{host_record, tmux};

use tmux::Lab;

/// A researcher's words and the experimenter's controls, none of which a participant's
/// screen may show (`tests/it/live_words.rs` has the longer list, on a drawn screen).
const FORBIDDEN: [&str; 10] = [
    "counterfactual",
    "eigenvector",
    "Model error",
    "EMD",
    "x̄·x*",
    "β",
    "silence",
    "switch seat",
    "Press S",
    "against the target",
];

/// The composed query's predicted value on screen (`None` while it is being computed).
fn predicted(screen: &str) -> Option<u32> {
    let (_, after) = screen.split_once("this rules out ")?;
    after.split_once('%')?.0.trim().parse().ok()
}

/// The difference of the feature under the compose cursor (the `▸` row's A−B column).
fn at_cursor(screen: &str) -> Option<f64> {
    let row = screen
        .lines()
        .find(|l| l.contains('▸') && l.contains('┃'))?;
    row.split_whitespace().find_map(|w| w.parse::<f64>().ok())
}

/// One ←/→ on a composed difference: ±0.1, on the 0.1 grid, within [−1, 1].
fn step(v: f64, key: &str) -> f64 {
    let d = if key == "Right" { 0.1 } else { -0.1 };
    (((v + d) * 10.0).round() / 10.0).clamp(-1.0, 1.0)
}

#[test]
fn a_study_session_at_80x24_fits_keeps_its_preview_and_speaks_plainly() {
    let Some(Lab {
        t,
        dir,
        run: _,
        bin,
    }) = Lab::start("study")
    else {
        return;
    };
    let saves = dir.path().join("saves");
    let host = format!(
        "{bin} host --name plain --clients study --seats human:Ana,sim --condition tom2 --rounds 4 --turns-per-seat 1 --particles 300 --emd-points 50 --seed 0 --save-dir {}; echo host exit $?; sleep 120",
        saves.display()
    );
    // Item 10: the overview at 80×24.
    t.open("host", 80, 24, &host);
    let overview = t.wait_for("host", "the overview", |s| s.contains("not connected"));
    assert!(!overview.contains("too small"), "{overview}");
    t.open(
        "ana",
        80,
        24,
        &format!("{bin} join plain --seat Ana; echo join exit $?; sleep 120"),
    );
    let mut screens = Vec::new();
    screens.push(t.wait_for("ana", "her hand-off", |s| s.contains("Next teacher: Ana")));
    t.keys("ana", "Enter");
    screens.push(t.wait_for("ana", "the slate", |s| s.contains("pick a query")));

    // Item 2: the keys one at a time, each value awaited, then the same keys in one burst
    // from the same start; the value on screen must be the one for the same query.
    let keys = [
        "Right", "Right", "Left", "Right", "Left", "Left", "Right", "Right", "Right", "Left",
    ];
    let compose = |what: &str| {
        t.keys("ana", "e");
        t.wait_for("ana", what, |s| {
            s.contains("compose your own") && predicted(s).is_some()
        })
    };
    let start = compose("the composed query");
    let mut v = at_cursor(&start).expect("the cursor's difference");
    let first = v;
    let mut one_by_one = None;
    for key in keys {
        v = step(v, key);
        t.keys("ana", key);
        let s = t.wait_for("ana", "the value after one key", |s| {
            at_cursor(s) == Some(v) && predicted(s).is_some()
        });
        one_by_one = predicted(&s);
    }
    let (target, expected) = (v, one_by_one.unwrap());
    t.keys("ana", "Escape");
    t.wait_for("ana", "the slate again", |s| s.contains("pick a query"));
    let again = compose("the composed query again");
    assert_eq!(at_cursor(&again), Some(first), "{again}");
    let mut burst = vec!["send-keys", "-t", "ana"];
    burst.extend(keys);
    t.run(&burst);
    screens.push(t.wait_for("ana", "the value of the query on screen", |s| {
        at_cursor(s) == Some(target) && predicted(s) == Some(expected)
    }));
    t.keys("ana", "b");
    screens.push(t.wait_for("ana", "her answer", |s| s.contains("Ana answered B")));
    let record = host_record(&saves);
    assert!(record.contains("\"event\""), "no host record: {record}");
    assert!(!record.contains("\"refused\""), "{record}");

    // Item 14: her inbox, her second turn and the end.
    screens.push(t.wait_for("ana", "her second turn", |s| {
        s.contains("Next teacher: Ana")
    }));
    t.keys("ana", "Enter");
    screens.push(t.wait_for("ana", "her second slate", |s| s.contains("pick a query")));
    t.keys("ana", "Tab");
    screens.push(t.wait_for("ana", "her inbox", |s| {
        s.contains("The learner already prefers") || s.contains("nothing new")
    }));
    t.keys("ana", "Tab");
    t.keys("ana", "Tab");
    t.keys("ana", "Tab");
    screens.push(t.wait_for("ana", "the slate once more", |s| s.contains("pick a query")));
    t.keys("ana", "a");
    screens.push(t.wait_for("ana", "the end", |s| s.contains("The session is over")));
    for (i, s) in screens.iter().enumerate() {
        for word in FORBIDDEN {
            assert!(!s.contains(word), "screen {i}: {word:?} on\n{s}");
        }
    }
    t.wait_for("host", "the end", |s| s.contains("finished"));

    // Item 10: a smaller terminal is told its own size.
    t.run(&["resize-window", "-t", "host", "-x", "70", "-y", "20"]);
    t.wait_for("host", "the notice", |s| {
        s.contains("Terminal too small") && s.contains("70×20")
    });
    t.run(&["resize-window", "-t", "host", "-x", "80", "-y", "24"]);
    t.wait_for("host", "the overview again", |s| !s.contains("too small"));
    t.keys("host", "q");
    t.wait_for("host", "the host's exit", |s| s.contains("host exit 0"));
}
