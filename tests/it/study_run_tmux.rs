//! `tomteach study run` in real terminals: a host and two participants who join over the
//! socket go through consent, the instructions, the practice block, a condition block and
//! its TLX into the next block; a participant whose terminal goes away mid-questionnaire
//! (the pty closed under it) rejoins at the same item; the host stopped by SIGTERM
//! mid-block prints the command that continues the team, and that command continues it at
//! the round it had reached.

use crate::util::read;
use crate::util::tmux::{quit_host, Lab};

#[test]
fn a_team_is_walked_through_its_pages_and_blocks_and_continues_after_sigterm() {
    let Some(Lab {
        t,
        dir,
        run: _run,
        bin,
    }) = Lab::start("study-run")
    else {
        return;
    };
    // Probes are another test's (`probes_tmux`): none here.
    let study = crate::util::study::small(dir.path(), 2, 2, |t| {
        t.replace("turns_per_seat = 2", "turns_per_seat = 1")
            .replace("probes = \"weights@handoff,prediction@end\"", "")
    });
    let host = |name: &str, team: &str| {
        let cmd = format!(
            "{bin} study run {} --team {team} --name e2e; echo host exit $?; sleep 120",
            study.display()
        );
        t.open(name, 100, 30, &cmd);
    };
    let join_as = |window: &str, seat: &str| {
        let cmd = format!("{bin} join e2e --seat {seat}; echo join exit $?; sleep 120");
        t.open(window, 80, 24, &cmd);
    };
    let join = |seat: &str| join_as(seat, seat);
    host("host", "next");
    t.wait_for("host", "the overview", |s| {
        s.contains("team T01 · pages before block 1 of 3")
    });
    join("P1");
    // P2 gives a name for the others' screens; the data keeps their code.
    join_as("P2", "P2 --as Ann");
    for p in ["P1", "P2"] {
        t.wait_visible(p, "the consent form", |s| s.contains("I do not agree"));
        t.keys(p, "y");
        t.keys(p, "Enter");
    }
    t.wait_visible("P1", "the instructions", |s| s.contains("How it works"));
    t.keys("P1", "Enter");
    let waiting = t.wait_visible("P1", "waiting for P2", |s| {
        s.contains("Waiting for Ann to finish the instructions.")
    });
    assert!(!waiting.contains("Round"), "{waiting}");
    // The experimenter moves P2 on from the instructions (`n`).
    t.wait_visible("P2", "the instructions", |s| s.contains("How it works"));
    t.keys("host", "n");
    // The practice block, then the first condition block: a round each a block.
    for _block in 0..2 {
        for p in ["P1", "P2"] {
            t.wait_visible(p, "the hand-off", |s| {
                s.contains(&format!("Next teacher: {p}"))
            });
            t.keys(p, "Enter");
            t.wait_visible(p, "the step", |s| {
                s.contains("pick a query") || s.contains("which do you prefer")
            });
            t.keys(p, "a");
        }
    }
    t.wait_visible("P1", "the TLX", |s| s.contains("Question 1 of 6"));
    t.wait_for("host", "the TLX on the overview", |s| s.contains("tlx"));
    for keys in [["Right", "Enter"], ["Right", "Enter"], ["Left", "Enter"]] {
        for k in keys {
            t.keys("P1", k);
        }
    }
    t.wait_visible("P1", "three answers", |s| s.contains("Question 4 of 6"));
    // P1's terminal goes away mid-questionnaire, and comes back at the same item.
    t.run(&["kill-session", "-t", "P1"]);
    t.wait_for("host", "P1 gone", |s| s.contains("P1: not connected"));
    join("P1");
    let back = t.wait_visible("P1", "the same item", |s| s.contains("Question 4 of 6"));
    assert!(back.contains("● ● ● ○ ○ ○"), "{back}");
    for p in ["P1", "P2"] {
        let items = if p == "P1" { 3 } else { 6 };
        for _ in 0..items {
            t.keys(p, "Right");
            t.keys(p, "Enter");
        }
        t.wait_visible(p, "every item answered", |s| s.contains("● ● ● ● ● ●"));
        t.keys(p, "Enter");
    }
    // The second condition block: P1 plays its round, then the host is stopped.
    t.wait_visible("P1", "the next block", |s| s.contains("Next teacher: P1"));
    t.keys("P1", "Enter");
    t.wait_visible("P1", "the step", |s| {
        s.contains("pick a query") || s.contains("which do you prefer")
    });
    t.keys("P1", "a");
    t.wait_for("host", "round 2 of block 3", |s| {
        s.contains("block 3 of 3") && s.contains("round 2/2")
    });
    let shell = t.pid("host");
    let children = std::fs::read_to_string(format!("/proc/{shell}/task/{shell}/children")).unwrap();
    let pid = children.split_whitespace().next().unwrap();
    assert!(std::process::Command::new("kill")
        .args(["-TERM", pid])
        .status()
        .unwrap()
        .success());
    t.wait_for("host", "its exit", |s| s.contains("host exit 130"));
    let printed = t.run(&["capture-pane", "-p", "-J", "-S", "-200", "-t", "host"]);
    let resume = format!(
        "resume it with: tomteach study run {} --team T01 --name e2e",
        study.display()
    );
    assert!(printed.contains(&resume), "{printed}");
    for p in ["P1", "P2"] {
        t.wait_for(p, "the host's end", |s| s.contains("join exit 0"));
    }
    // The printed command continues the team at the round it had reached.
    t.run(&["kill-session", "-t", "host"]);
    host("host", "T01");
    t.wait_for("host", "block 3 again", |s| {
        s.contains("block 3 of 3") && s.contains("round 2/2")
    });
    join_as("P2b", "P2");
    t.wait_visible("P2b", "P2's turn", |s| {
        s.contains("Round 2 of 2") && s.contains("Next teacher: P2")
    });
    let ledger = read(&study.join("ledger.jsonl"));
    assert!(read(&study.join("names.json")).contains(r#""T01-P2": "Ann""#));
    assert!(!read(&study.join("teams/T01/pages.jsonl")).contains("Ann"));
    assert_eq!(
        ledger.matches(r#""event":"started""#).count(),
        2,
        "{ledger}"
    );
    assert!(read(&study.join("teams/T01/pages.jsonl")).contains(r#""event":"advanced","seat":1"#));
    // The experimenter ends the team (`E`, twice): aborted, its slot free for the next.
    t.keys("host", "E");
    t.wait_for("host", "the question", |s| s.contains("end team T01?"));
    t.keys("host", "E");
    t.wait_visible("P2b", "the end", |s| s.contains("The session has ended."));
    t.wait_for("host", "the team ended", |s| {
        s.contains("ended: the experimenter ended the team")
    });
    assert!(read(&study.join("ledger.jsonl")).contains(r#""event":"aborted""#));
    quit_host(&t);
    t.wait_for("host", "the host's word", |s| {
        s.contains("team T01 was aborted") && s.contains("host exit 0")
    });
    // The people's data exports: P1's own answers, timed from the keys pressed; the name
    // given stays out; the report counts no completed team and says so; the power of the
    // protocol's claims comes beside them.
    let pkg = dir.path().join("pkg");
    let run = |args: &[&str]| {
        let out = crate::util::tomteach().args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let study_arg = study.to_str().unwrap();
    run(&["study", "export", study_arg, "--out", pkg.to_str().unwrap()]);
    let answers = read(&pkg.join("answers.csv"));
    let header: Vec<&str> = answers.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let own: Vec<Vec<&str>> = (answers.lines().skip(1))
        .map(|l| l.split(',').collect::<Vec<&str>>())
        .filter(|r| r[col("participant")] == "T01-P1" && r[col("simulated")] == "false")
        .collect();
    assert!(!own.is_empty(), "{answers}");
    assert!(
        own.iter()
            .all(|r| r[col("response_ms")].parse::<u64>().is_ok()),
        "{answers}"
    );
    assert!(read(&pkg.join("teams.csv")).contains("aborted"));
    assert!(!read(&pkg.join("participants.csv")).contains("Ann"));
    let report = dir.path().join("report");
    let said = run(&[
        "study",
        "report",
        study_arg,
        "--out",
        report.to_str().unwrap(),
    ]);
    assert!(said.contains("from 0 of 1 teams"), "{said}");
    assert!(read(&report.join("claims.md")).contains("no team has both"));
    // And the power of its claims, from its protocol, beside the people's data.
    let power = dir.path().join("power");
    let out = power.to_str().unwrap();
    run(&[
        "study", "power", study_arg, "--teams", "2", "--sims", "1", "--quiet", "--out", out,
    ]);
    assert!(read(&power.join("power.csv")).contains("tom2_vs_mean,2,1,"));
}
