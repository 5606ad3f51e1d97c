//! `tomteach sim gap --rules`: every belief-only rule against Ideal on the same seeds and
//! targets, named in `rounds.csv`, drawn in the gap figure and judged in `claims.md`.

use std::collections::BTreeMap;
use std::fs;

use predicates::str::contains;

use crate::util::{read, tomteach};

const RULES: [&str; 5] = ["evr", "info-gain", "volume-removal", "thompson", "random"];

#[test]
fn gap_puts_every_rule_against_ideal_on_the_same_targets() {
    let dir = tempfile::tempdir().unwrap();
    tomteach()
        .args(["sim", "gap", "--rules", &RULES.join(","), "--trials", "3"])
        .args(["--dims", "4,8", "--particles", "80,160", "--rounds", "2"])
        .args(["--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let rounds = read(&dir.path().join("rounds.csv"));
    let mut lines = rounds.lines();
    assert_eq!(
        lines.next().unwrap(),
        "experiment,condition,d,particles,budget,trial,round,seat,alignment,model_emd,floor,\
         removed_mass,statements_sent,statements_withheld,resamples,regenerations,rejected"
    );
    // (rules + Ideal) × 2 dimensions × 3 trials × (2 rounds + round 0).
    assert_eq!(lines.clone().count(), 6 * 2 * 3 * 3);
    let mut start: BTreeMap<(String, String), Vec<(String, String)>> = BTreeMap::new();
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 17, "{line}");
        assert!(RULES.contains(&f[1]) || f[1] == "ideal", "{line}");
        if f[1] != "ideal" {
            assert_eq!(f[9], "", "a learner-guided rule has no model error: {line}");
        }
        if f[6] == "0" {
            start
                .entry((f[2].into(), f[5].into()))
                .or_default()
                .push((f[1].into(), f[8].into()));
        }
    }
    // Every condition of a trial starts from the same prior towards the same target.
    for (key, conditions) in &start {
        assert_eq!(conditions.len(), 6, "{key:?}");
        assert!(
            conditions.iter().all(|c| c.1 == conditions[0].1),
            "{key:?}: {conditions:?}"
        );
    }
    let claims = read(&dir.path().join("claims.md"));
    assert!(claims.contains("— Gap: first-round teacher/EVR gain ratio grows with d"));
    for rule in &RULES[1..] {
        let heading = format!("— Gap ({rule}): first-round teacher/rule gain ratio grows with d");
        let at = claims
            .find(&heading)
            .unwrap_or_else(|| panic!("{heading}\n{claims}"));
        let section = &claims[at..];
        let slope = section
            .lines()
            .find(|l| l.contains("log–log slope"))
            .unwrap();
        assert!(slope.contains("95% CI ["), "{slope}");
    }
    for file in ["gap.png", "gap.svg", "summary.csv", "manifest.json"] {
        assert!(dir.path().join(file).exists(), "{file}");
    }
    let plan: serde_json::Value =
        serde_json::from_str(&read(&dir.path().join("plan.json"))).unwrap();
    assert_eq!(plan["settings"]["rules"], serde_json::json!(RULES));
}

#[test]
fn bad_rules_name_the_flag_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for (args, message) in [
        (vec!["gap", "--rules", "evr,bald"], "unknown rule 'bald'"),
        (
            vec!["gap", "--rules", "evr,evr"],
            "--rules: 'evr' is given twice",
        ),
        (
            vec!["fig2a", "--rules", "info-gain"],
            "--rules: only the gap experiment takes rules",
        ),
    ] {
        tomteach()
            .arg("sim")
            .args(args)
            .arg("--out")
            .arg(dir.path())
            .assert()
            .code(2)
            .stderr(contains(message));
    }
}

#[test]
fn the_console_and_play_take_a_rule_as_their_condition() {
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("rule.script");
    fs::write(&script, "wait-round 5\nexpect-round 5\nquit\n").unwrap();
    for rule in RULES {
        tomteach()
            .args([
                "play",
                "--seats",
                "sim,sim",
                "--condition",
                rule,
                "--rounds",
                "6",
            ])
            .args(["--dims", "4", "--particles", "60"])
            .arg(&script)
            .assert()
            .success();
    }
    tomteach()
        .args(["play", "--condition", "bald"])
        .arg(&script)
        .assert()
        .code(2)
        .stderr(contains("info-gain"));
}
