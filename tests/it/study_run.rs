//! `tomteach study run` on the real binary: a dry run's teams played by bots through the
//! real host and join protocol, every page's data present for every participant, the
//! ledger balanced; a finished or unknown team refused; a study held by another run
//! refused with who holds it.

use std::fs::File;
use std::path::{Path, PathBuf};

use predicates::prelude::PredicateBooleanExt;
use predicates::str::contains;
use serde_json::Value;
use tomteach::persist::ledger::{Ledger, Standing};
use tomteach::sim::Condition;

use crate::util::study::{jsonl, EFFORT};
use crate::util::tomteach;

/// The paper's design, made small: two conditions, two rounds a block, a one-round
/// practice, 100 particles, two teams; an instrument of its own after each block.
fn small_study(tmp: &Path) -> PathBuf {
    crate::util::study::small(tmp, 2, 1, |t| {
        t.replace(r#"after = ["tlx"]"#, r#"after = ["tlx", "effort"]"#) + EFFORT
    })
}

/// Every participant of team `code` consented, answered every item of every
/// questionnaire once per page, and left every page; every answer in the blocks was a
/// simulated teacher's (the bots' seats are stood in).
fn check_team(dir: &Path, code: &str, blocks: usize, questionnaire_items: usize) {
    let team = dir.join("teams").join(code);
    let pages = jsonl(&team.join("pages.jsonl"));
    for seat in 0..2 {
        let of = |event: &str| {
            pages
                .iter()
                .filter(|l| l["event"] == event && l["seat"] == seat)
                .count()
        };
        assert_eq!(of("consented"), 1, "{code} seat {seat}");
        assert_eq!(of("responded"), questionnaire_items, "{code} seat {seat}");
        assert_eq!(of("entered"), of("left"), "{code} seat {seat}");
    }
    let begun = pages
        .iter()
        .filter(|l| l["event"] == "block_begins")
        .count();
    assert_eq!(begun, blocks);
    assert_eq!(pages.last().unwrap()["event"], "finished");
    for b in 1..=blocks {
        let save = team.join(format!("block-{b}.json"));
        assert!(save.is_file(), "{}", save.display());
        let log = jsonl(&team.join(format!("block-{b}.events.jsonl")));
        let answers: Vec<&Value> = log.iter().filter(|l| l["event"] == "answered").collect();
        assert!(!answers.is_empty());
        assert!(answers.iter().all(|a| a["kind"] == "simulated"));
        // The protocol's probes, answered by the stand-ins and flagged so: a hand-off's
        // for every turn of the block, and the end's for each seat.
        let probed: Vec<&Value> = log.iter().filter(|l| l["event"] == "probed").collect();
        let turns = log.iter().filter(|l| l["event"] == "turn_started").count();
        assert_eq!(probed.len(), turns + 2, "block {b}");
        assert!(probed.iter().all(|p| p["simulated"] == true));
    }
}

#[test]
fn a_dry_run_plays_every_team_through_the_real_host_and_keeps_the_design_balanced() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = small_study(tmp.path());
    let run = tmp.path().join("run");
    tomteach()
        .env("XDG_RUNTIME_DIR", &run)
        .args(["study", "run"])
        .arg(&dir)
        .args(["--dry-run", "--teams", "2"])
        .assert()
        .success()
        .stdout(contains("T01: done").and(contains("T02: done")));
    let ledger = Ledger::load(&dir).unwrap();
    assert_eq!(ledger.teams.len(), 2);
    assert!(ledger
        .teams
        .iter()
        .all(|t| t.standing == Standing::Done && t.dry_run));
    // A Williams square of two: each condition once in each position.
    let firsts: Vec<Condition> = ledger.teams.iter().map(|t| t.order[0]).collect();
    assert!(firsts.contains(&Condition::Uninformed) && firsts.contains(&Condition::Tom2));
    // TLX (6 items) and the protocol's own instrument (4) after each of 2 blocks, trust
    // (12) and SUS (10); a practice block and two condition blocks.
    for code in ["T01", "T02"] {
        check_team(&dir, code, 3, 2 * (6 + 4) + 12 + 10);
        // The choice recorded as its option's number, the free text as written.
        let pages = jsonl(&dir.join("teams").join(code).join("pages.jsonl"));
        let answers = pages.iter().filter(|l| l["event"] == "responded");
        let words: Vec<&str> = answers.filter_map(|l| l["value"].as_str()).collect();
        assert_eq!(
            words.len(),
            2 * 2,
            "{code}: one written answer a block a seat"
        );
        assert!(
            words.iter().all(|w| w.starts_with("a dry run's answer")),
            "{words:?}"
        );
    }
    tomteach()
        .args(["study", "status"])
        .arg(&dir)
        .assert()
        .success()
        .stdout(contains("done 2 · running 0 · to run 0"));
    // A finished team is not played again; an unknown one is named.
    tomteach()
        .args(["study", "run"])
        .arg(&dir)
        .args(["--team", "T01"])
        .assert()
        .code(2)
        .stderr(contains("team T01 is finished"));
    tomteach()
        .args(["study", "run"])
        .arg(&dir)
        .args(["--team", "T09"])
        .assert()
        .code(2)
        .stderr(contains("no such team").and(contains("T01, T02")));
}

#[test]
fn a_study_held_by_another_run_is_refused_with_who_holds_it() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = small_study(tmp.path());
    let lock = File::create(dir.join("run.lock")).unwrap();
    lock.try_lock().unwrap();
    std::fs::write(dir.join("run.lock"), "pid 4242, team T01").unwrap();
    tomteach()
        .args(["study", "run"])
        .arg(&dir)
        .args(["--dry-run"])
        .assert()
        .code(2)
        .stderr(contains(
            "another `study run` holds this study (pid 4242, team T01)",
        ));
    assert!(!dir.join("ledger.jsonl").exists(), "nothing was assigned");
    drop(lock);
    // A mistake in a flag takes no slot either.
    tomteach()
        .args(["study", "run"])
        .arg(&dir)
        .args(["--group", "no-such-group-here"])
        .assert()
        .code(2)
        .stderr(contains("no-such-group-here"));
    assert!(!dir.join("ledger.jsonl").exists(), "a slot was taken");
}

/// The paper's own protocol, as `study init` writes it, for 8 teams (two Williams
/// squares of four): every condition once in every position per square, every page's data
/// for every participant.
#[test]
#[ignore = "slow (a few seconds a team in release); run in release with --ignored"]
fn the_papers_protocol_dry_runs_for_eight_teams_balanced_in_every_position() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("tom2-table");
    tomteach()
        .args(["study", "init"])
        .arg(&dir)
        .assert()
        .success();
    tomteach()
        .env("XDG_RUNTIME_DIR", tmp.path().join("run"))
        .args(["study", "run"])
        .arg(&dir)
        .args(["--dry-run", "--teams", "8"])
        .assert()
        .success();
    let ledger = Ledger::load(&dir).unwrap();
    assert_eq!(ledger.teams.len(), 8);
    for square in ledger.teams.chunks(4) {
        for position in 0..4 {
            let mut at: Vec<Condition> = square.iter().map(|t| t.order[position]).collect();
            at.sort_by_key(|c| c.name());
            at.dedup();
            assert_eq!(at.len(), 4, "position {} of a square: {at:?}", position + 1);
        }
    }
    for t in &ledger.teams {
        assert_eq!(t.standing, Standing::Done);
        // A practice block and four condition blocks; TLX after each of the four (6
        // items), trust (12) and SUS (10).
        check_team(&dir, &t.code, 5, 4 * 6 + 12 + 10);
    }
}
