//! End-to-end runs of `tomteach sim` on tiny configurations: the files, their schema,
//! independence from --jobs, shards and merge, resume, and refusals of bad input.

use std::fs;
use std::path::Path;

use predicates::prelude::PredicateBooleanExt;
use predicates::str::contains;

use crate::util::{read, sim, tomteach, TINY};

#[test]
fn fig2a_writes_every_output_with_the_documented_schema() {
    let dir = tempfile::tempdir().unwrap();
    sim("fig2a", dir.path(), &["--jobs", "2"]).success();
    let rounds = read(&dir.path().join("rounds.csv"));
    let mut lines = rounds.lines();
    assert_eq!(
        lines.next().unwrap(),
        "experiment,condition,d,particles,budget,trial,round,seat,alignment,model_emd,floor,\
         removed_mass,statements_sent,statements_withheld,resamples,regenerations,rejected"
    );
    // 5 conditions × 2 trials × (6 rounds + round 0).
    assert_eq!(lines.clone().count(), 5 * 2 * 7);
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 17, "{line}");
        let (condition, round) = (f[1], f[6]);
        if condition == "evr" {
            assert_eq!(f[9], "", "EVR has no model error: {line}");
        } else {
            let emd: f64 = f[9].parse().unwrap();
            if condition == "ideal" {
                assert_eq!(emd, 0.0, "{line}");
            }
        }
        if round == "0" {
            assert_eq!(f[7], "", "round 0 has no seat: {line}");
        }
    }
    let summary = read(&dir.path().join("summary.csv"));
    assert!(summary.starts_with(
        "experiment,condition,d,particles,budget,round,n,alignment_mean,alignment_std,\
         model_emd_mean,model_emd_std,floor_mean,floor_std"
    ));
    assert_eq!(summary.lines().count(), 1 + 5 * 7);
    let manifest: serde_json::Value =
        serde_json::from_str(&read(&dir.path().join("manifest.json"))).unwrap();
    assert_eq!(manifest["experiment"], "fig2a");
    assert_eq!(manifest["complete"], true);
    assert_eq!(manifest["runs_done"], 10);
    assert_eq!(manifest["settings"]["seed"], 0);
    for figure in ["fig2a.png", "fig2a.svg"] {
        let len = fs::metadata(dir.path().join(figure)).unwrap().len();
        assert!(len > 10_000, "{figure} is only {len} bytes");
    }
    let claims = read(&dir.path().join("claims.md"));
    check_claims(&claims, &["P1", "Order", "ToM-2 vs Mean", "P3"]);
}

/// Every claim is a `## VERDICT — claim` heading with one of the four verdicts, the named
/// claims are there in order, every averaged comparison carries its 95% interval, and with
/// two trials some comparison cannot be decided and says how many trials it would take.
fn check_claims(claims: &str, names: &[&str]) {
    let headings: Vec<&str> = claims.lines().filter(|l| l.starts_with("## ")).collect();
    assert_eq!(headings.len(), names.len(), "{claims}");
    for (h, name) in headings.iter().zip(names) {
        let rest = ["PASS", "FAIL", "INCONCLUSIVE", "NOT APPLICABLE"]
            .iter()
            .find_map(|v| h.strip_prefix(&format!("## {v} — ")))
            .unwrap_or_else(|| panic!("not a verdict heading: {h}"));
        assert!(rest.starts_with(name), "{h} is not the {name} claim");
    }
    let comparisons: Vec<&str> = claims.lines().filter(|l| l.contains(" → ")).collect();
    assert!(comparisons.len() >= 5, "{claims}");
    for l in &comparisons {
        assert!(l.contains("95% CI ["), "no interval: {l}");
        if l.ends_with("INCONCLUSIVE") || l.contains("→ INCONCLUSIVE;") {
            assert!(l.contains("a decision would take"), "{l}");
        }
    }
    assert!(
        comparisons
            .iter()
            .any(|l| l.contains("→ INCONCLUSIVE; a decision would take about")),
        "two trials decided everything:\n{claims}"
    );
}

#[test]
fn results_do_not_depend_on_the_number_of_jobs() {
    let (one, two) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    sim("fig2b", one.path(), &["--jobs", "1", "--budgets", "0,2"]).success();
    sim("fig2b", two.path(), &["--jobs", "2", "--budgets", "0,2"]).success();
    for file in ["rounds.csv", "summary.csv"] {
        assert_eq!(
            read(&one.path().join(file)),
            read(&two.path().join(file)),
            "{file}"
        );
    }
}

#[test]
fn shards_merge_into_exactly_the_single_run() {
    let root = tempfile::tempdir().unwrap();
    let single = root.path().join("single");
    sim("fig2c", &single, &[]).success();
    let shards: Vec<_> = (1..=3)
        .map(|k| root.path().join(format!("shard{k}")))
        .collect();
    for (k, dir) in shards.iter().enumerate() {
        sim("fig2c", dir, &["--shard", &format!("{}/3", k + 1)]).success();
    }
    let merged = root.path().join("merged");
    tomteach()
        .args(["sim", "merge"])
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    for file in ["rounds.csv", "summary.csv", "claims.md"] {
        assert_eq!(read(&single.join(file)), read(&merged.join(file)), "{file}");
    }
    assert!(merged.join("fig2c.png").exists());
}

#[test]
fn a_rerun_resumes_missing_trials_and_refuses_other_settings() {
    let dir = tempfile::tempdir().unwrap();
    sim("fig2c", dir.path(), &[]).success();
    let before = read(&dir.path().join("rounds.csv"));
    // Lose some runs, as an interrupted sweep would.
    let runs = dir.path().join("runs");
    let mut files: Vec<_> = fs::read_dir(&runs)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    for f in files.iter().take(3) {
        fs::remove_file(f).unwrap();
    }
    sim("fig2c", dir.path(), &[]).success();
    assert_eq!(read(&dir.path().join("rounds.csv")), before);
    // Different settings into the same directory are refused, and nothing is touched.
    tomteach()
        .args([
            "sim",
            "fig2c",
            "--trials",
            "3",
            "--dims",
            "4",
            "--particles",
            "150",
            "--rounds",
            "6",
            "--quiet",
            "--out",
        ])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(contains("holds a different run"));
    assert_eq!(read(&dir.path().join("rounds.csv")), before);
}

#[test]
fn bad_input_names_the_flag_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let cases: [(&[&str], &str); 8] = [
        (
            &["sim", "fig2a", "--dims", "1"],
            "--dims: every d must be at least 2 (got 1)",
        ),
        (
            &["sim", "fig2a", "--particles", "0"],
            "--particles: every N must be at least 1 (got 0)",
        ),
        (&["sim", "fig9"], "unknown experiment 'fig9'"),
        (&["sim", "fig2b", "--budgets", "0,-1"], "--budgets"),
        (
            &["sim", "fig2a", "--trials", "0"],
            "--trials: must be at least 1",
        ),
        (&["sim", "fig2a", "--emd-points", "many"], "--emd-points"),
        (&["sim", "fig2a", "--shard", "4/3"], "--shard"),
        (
            &["sim", "fig2a", "--tom2-candidates", "round"],
            "--tom2-candidates",
        ),
    ];
    for (args, message) in cases {
        tomteach()
            .args(args)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
            .stderr(contains(message));
        assert!(!out.exists(), "{args:?} left output behind");
    }
    // An output path that cannot be a directory.
    let file = dir.path().join("a-file");
    fs::write(&file, "x").unwrap();
    tomteach()
        .args(["sim", "fig2a", "--quiet", "--out"])
        .arg(file.join("sub"))
        .assert()
        .code(2)
        .stderr(contains("a-file"));
}

#[test]
fn help_lists_the_subcommands() {
    tomteach()
        .arg("--help")
        .assert()
        .success()
        .stdout(contains("sim"));
    tomteach()
        .args(["sim", "--help"])
        .assert()
        .success()
        .stdout(contains("--emd-points"));
    tomteach().arg("--bogus").assert().code(2);
}

#[test]
fn the_tom2_candidate_set_changes_only_the_tom2_runs() {
    let root = tempfile::tempdir().unwrap();
    let (tilted, raw) = (root.path().join("tilted"), root.path().join("raw"));
    sim("fig2a", &tilted, &[]).success();
    sim("fig2a", &raw, &["--tom2-candidates", "raw"]).success();
    let rows = |dir: &Path, condition: &str| -> Vec<String> {
        read(&dir.join("rounds.csv"))
            .lines()
            .filter(|l| l.split(',').nth(1) == Some(condition))
            .map(String::from)
            .collect()
    };
    for condition in ["evr", "ideal", "uninformed", "mean"] {
        assert_eq!(
            rows(&tilted, condition),
            rows(&raw, condition),
            "{condition}"
        );
    }
    assert_ne!(rows(&tilted, "tom2"), rows(&raw, "tom2"));
    let manifest: serde_json::Value =
        serde_json::from_str(&read(&raw.join("manifest.json"))).unwrap();
    assert_eq!(manifest["settings"]["tom2_candidates"], "raw");
    // The same directory with the other set is a different run.
    tomteach()
        .args(["sim", "fig2a"])
        .args(TINY)
        .args(["--quiet", "--out"])
        .arg(&raw)
        .assert()
        .code(2)
        .stderr(contains("ToM-2 candidates raw"));
}

/// `--emd-points full` at the paper's size: before any run, the time its exact EMDs will
/// take (the shard here holds none of the five runs, so nothing is solved); not with
/// `--quiet`, and not when each EMD is expected to take under a second.
#[test]
fn a_full_emd_plan_states_its_estimate_before_it_runs() {
    let dir = tempfile::tempdir().unwrap();
    let run = |extra: &[&str], out: &str| {
        tomteach()
            .args(["sim", "fig2a", "--trials", "1", "--emd-points", "full"])
            .args(["--jobs", "2", "--shard", "7/7"])
            .args(extra)
            .arg("--out")
            .arg(dir.path().join(out))
            .assert()
            .success()
    };
    run(&[], "paper")
        .stderr(contains(
            "fig2a: --emd-points full: each exact EMD of up to 5000 × 5000 particles takes about ",
        ))
        .stderr(contains(" a run (40 rounds + 1), about "))
        .stderr(contains(" for the plan's 5 runs, 2 at once"));
    run(&["--quiet"], "quiet").stderr("");
    run(&["--particles", "400", "--dims", "4"], "small")
        .stderr(contains("--emd-points full").not());
}
