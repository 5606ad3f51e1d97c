//! `tomteach study init`, `check` and `status` on the real binary: the paper's design
//! written, checked, refused where it is wrong (exit 2, file and line), and a ledger's
//! teams counted and balanced by position.

use std::path::Path;

use predicates::str::contains;
use tomteach::persist::ledger::{Entry, Ledger};
use tomteach::persist::protocol::Protocol;

use crate::util::tomteach;

/// Assigns `n` teams their slots in the ledger, as `study run` does, the first `done` of
/// them completed.
fn assign(dir: &Path, n: usize, done: usize) {
    let p = Protocol::load(dir).unwrap();
    let mut ledger = Ledger::load(dir).unwrap();
    for i in 0..n {
        let (team, slot) = (ledger.next_code(), ledger.next_slot());
        let order = p
            .design
            .order(slot)
            .iter()
            .map(|&c| p.conditions[c])
            .collect();
        let at_ms = i as u64;
        ledger
            .append(
                dir,
                Entry::Assigned {
                    at_ms,
                    team: team.clone(),
                    slot,
                    order,
                    dry_run: false,
                },
            )
            .unwrap();
        ledger
            .append(
                dir,
                Entry::Started {
                    at_ms,
                    team: team.clone(),
                    protocol_sha256: None,
                },
            )
            .unwrap();
        if i < done {
            ledger
                .append(dir, Entry::Completed { at_ms, team })
                .unwrap();
        }
    }
}

#[test]
fn a_study_is_initialised_checked_and_its_teams_counted_by_position() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("tom2-table");
    tomteach()
        .args(["study", "init"])
        .arg(&dir)
        .assert()
        .success();
    tomteach()
        .args(["study", "check"])
        .arg(&dir)
        .assert()
        .success()
        .stdout(contains("tom2-table: ok — 4 conditions (evr, uninformed, mean, tom2), williams design of 4 orders, 8 teams of 2"));
    assign(&dir, 4, 3);
    let out = tomteach()
        .args(["study", "status"])
        .arg(&dir)
        .assert()
        .success();
    let s = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(
        s.starts_with("tom2-table: done 3 · running 1 · to run 4 "),
        "{s}"
    );
    assert!(
        s.contains("T01  slot  1  done      evr, uninformed, tom2, mean"),
        "{s}"
    );
    assert!(
        s.contains("T04  slot  4  running   tom2, evr, mean, uninformed"),
        "{s}"
    );
    // One whole Williams square: every condition once in every position.
    for c in ["evr", "uninformed", "mean", "tom2"] {
        let row = s
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{c} ")))
            .unwrap();
        let counts: Vec<&str> = row.split_whitespace().skip(1).collect();
        assert_eq!(counts, ["1", "1", "1", "1"], "{s}");
    }
}

#[test]
fn a_wrong_protocol_or_a_damaged_ledger_is_refused_with_file_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    tomteach()
        .args(["study", "init"])
        .arg(&dir)
        .assert()
        .success();
    let protocol = dir.join("protocol.toml");
    let text = std::fs::read_to_string(&protocol).unwrap();
    std::fs::write(
        &protocol,
        text.replace("kind = \"break\"", "kind = \"pause\""),
    )
    .unwrap();
    tomteach()
        .args(["study", "check"])
        .arg(&dir)
        .assert()
        .code(2)
        .stderr(contains(
            "protocol.toml, line 49: page kind `pause` is not one of",
        ));
    std::fs::write(&protocol, &text).unwrap();
    assign(&dir, 1, 0);
    let ledger = dir.join("ledger.jsonl");
    let kept = std::fs::read_to_string(&ledger).unwrap();
    std::fs::write(&ledger, format!("{kept}{{\"event\":\"compl")).unwrap();
    tomteach()
        .args(["study", "status"])
        .arg(&dir)
        .assert()
        .code(2)
        .stderr(contains("ledger.jsonl, line 3: the last line is torn"));
    assert!(std::fs::read_to_string(&ledger)
        .unwrap()
        .ends_with("\"compl"));
    // A study directory is made once.
    tomteach()
        .args(["study", "init"])
        .arg(&dir)
        .assert()
        .code(2)
        .stderr(contains("already exists"));
}

#[test]
fn the_readme_shows_the_protocol_study_init_writes_whole() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let protocol = tomteach::persist::protocol::PAPER_STUDY[0].1;
    assert!(
        readme.contains(&format!("```toml\n{protocol}```")),
        "README, Running a study"
    );
}
