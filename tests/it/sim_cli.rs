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

/// The schedule of [`probes_csv_has_a_row_per_probe_and_the_figure_its_weights`].
const PROBES: &str = "weights@handoff,ranking@every:3,prediction@end";

/// Each run's `(condition, trial)` and the seat of each of its rounds from 1, from
/// `rounds.csv`.
fn seats_by_run(rounds: &str) -> Vec<((String, String), Vec<String>)> {
    let mut runs: Vec<((String, String), Vec<String>)> = Vec::new();
    for line in rounds.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let key = (f[1].to_string(), f[5].to_string());
        if runs.last().is_none_or(|(k, _)| *k != key) {
            runs.push((key.clone(), Vec::new()));
        }
        if f[6] != "0" {
            runs.last_mut().unwrap().1.push(f[7].to_string());
        }
    }
    runs
}

#[test]
fn probes_csv_has_a_row_per_probe_and_the_figure_its_weights() {
    let root = tempfile::tempdir().unwrap();
    let (probed, plain) = (root.path().join("probed"), root.path().join("plain"));
    sim("fig2a", &probed, &["--jobs", "2", "--probes", PROBES]).success();
    sim("fig2a", &plain, &["--jobs", "2"]).success();
    // Probes change no step: every other output is the one without them.
    for file in ["rounds.csv", "summary.csv"] {
        assert_eq!(read(&probed.join(file)), read(&plain.join(file)), "{file}");
    }
    assert!(!plain.join("probes.csv").exists());
    assert!(!plain.join("probes.png").exists());
    assert!(!read(&plain.join("plan.json")).contains("probes"));
    let runs_plain: Vec<_> = fs::read_dir(plain.join("runs"))
        .unwrap()
        .flatten()
        .collect();
    assert_eq!(runs_plain.len(), 10, "one file a run without probes");
    let manifest: serde_json::Value =
        serde_json::from_str(&read(&probed.join("manifest.json"))).unwrap();
    assert_eq!(manifest["settings"]["probes"], PROBES);
    let seats = manifest["protocol"]["seats"].as_u64().unwrap() as usize;

    let probes = read(&probed.join("probes.csv"));
    let mut lines = probes.lines();
    assert_eq!(
        lines.next().unwrap(),
        "experiment,condition,d,particles,budget,trial,round,seat,moment,kind,answer,\
         measured_emd,measured_angle,measured_tau,measured_accuracy,measured_brier,\
         modelled_emd,modelled_angle,modelled_tau,modelled_accuracy,modelled_brier,simulated"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // Per run: a weights probe at each turn's start (where the seat changes), a ranking
    // in rounds 3 and 6, and every seat's prediction after round 6 (as round 7).
    let runs = seats_by_run(&read(&probed.join("rounds.csv")));
    assert_eq!(runs.len(), 10);
    let mut expected: Vec<(String, String, String, String, String)> = Vec::new();
    for ((condition, trial), seat_of) in &runs {
        let mut row = |round: usize, seat: &str, moment: &str, kind: &str| {
            let at = (round.to_string(), seat.to_string(), moment.to_string());
            expected.push((
                condition.clone(),
                trial.clone(),
                at.0,
                at.1,
                format!("{moment} {kind}"),
            ));
        };
        for (i, seat) in seat_of.iter().enumerate() {
            let round = i + 1;
            if i == 0 || seat_of[i - 1] != *seat {
                row(round, seat, "handoff", "weights");
            }
            if round % 3 == 0 {
                row(round, seat, "every:3", "ranking");
            }
        }
        for seat in 1..=seats {
            row(seat_of.len() + 1, &seat.to_string(), "end", "prediction");
        }
    }
    let found: Vec<(String, String, String, String, String)> = (rows.iter())
        .map(|f| {
            let what = format!("{} {}", f[8], f[9]);
            (f[1].into(), f[5].into(), f[6].into(), f[7].into(), what)
        })
        .collect();
    assert_eq!(found, expected);
    for f in &rows {
        assert_eq!(f.len(), 22, "{f:?}");
        assert_eq!(f[21], "true", "a simulated teacher answered: {f:?}");
        let filled: Vec<bool> = f[11..21].iter().map(|x| !x.is_empty()).collect();
        let evr = f[1] == "evr";
        match f[9] {
            "weights" => {
                let w: Vec<f64> = f[10].split(';').map(|x| x.parse().unwrap()).collect();
                assert_eq!(w.len(), 4, "one value per feature: {f:?}");
                assert!(w.iter().any(|x| x.abs() == 1.0), "{f:?}");
                assert_eq!(filled[..5], [true, true, false, false, false], "{f:?}");
                assert_eq!(filled[5..], [!evr, !evr, false, false, false], "{f:?}");
                // A noiseless teacher answers its model's answer.
                if !evr {
                    let (m, o): (f64, f64) = (f[11].parse().unwrap(), f[16].parse().unwrap());
                    assert!((m - o).abs() < 1e-9, "{f:?}");
                }
            }
            "ranking" => {
                let mut r: Vec<usize> = f[10].split(';').map(|x| x.parse().unwrap()).collect();
                r.sort();
                assert_eq!(r, [1, 2, 3, 4], "{f:?}");
                assert_eq!(filled[3..5], [false, false], "{f:?}");
                assert!(
                    !filled[0] && !filled[1] && !filled[5] && !filled[6],
                    "{f:?}"
                );
            }
            _ => {
                let choices: Vec<&str> = f[10].split(';').collect();
                assert_eq!(choices.len(), 3, "{f:?}");
                for c in choices {
                    let (side, confidence) = c.split_once(':').unwrap();
                    assert!(side == "a" || side == "b", "{f:?}");
                    assert!((50..=100).contains(&confidence.parse::<u8>().unwrap()));
                }
                assert!(filled[4] && filled[9] != evr, "a Brier score: {f:?}");
            }
        }
    }
    for figure in ["probes.png", "probes.svg"] {
        let len = fs::metadata(probed.join(figure)).unwrap().len();
        assert!(len > 10_000, "{figure} is only {len} bytes");
    }
    assert!(read(&probed.join("claims.md")).contains("`probes.csv`"));
    // Without weights probes there is no figure.
    let ranked = root.path().join("ranked");
    sim("fig2c", &ranked, &["--probes", "ranking@end"]).success();
    assert!(ranked.join("probes.csv").exists());
    assert!(!ranked.join("probes.png").exists());
}

/// With probes too, and noisy teachers whose answers draw from generators, the outputs do
/// not depend on `--jobs`; a statement's probes are put where statements are sent.
#[test]
fn probes_do_not_depend_on_the_number_of_jobs() {
    let (one, two) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let args = |jobs: &'static str| {
        [
            "--jobs",
            jobs,
            "--budgets",
            "0,2",
            "--teacher-rationality",
            "5",
            "--probes",
            "weights@statement,prediction@every:2,weights@end",
        ]
    };
    sim("fig2b", one.path(), &args("1")).success();
    sim("fig2b", two.path(), &args("2")).success();
    for file in [
        "rounds.csv",
        "summary.csv",
        "probes.csv",
        "probes.svg",
        "claims.md",
    ] {
        assert_eq!(
            read(&one.path().join(file)),
            read(&two.path().join(file)),
            "{file}"
        );
    }
    let png = |dir: &Path| fs::read(dir.join("probes.png")).unwrap();
    assert_eq!(png(one.path()), png(two.path()));
    let probes = read(&one.path().join("probes.csv"));
    assert!(probes
        .lines()
        .next()
        .unwrap()
        .contains(",teacher_rationality,"));
    let statement = |budget: &str| {
        (probes.lines())
            .filter(|l| l.contains(",statement,") && l.split(',').nth(4) == Some(budget))
            .count()
    };
    assert!(statement("2") > 0, "ToM-2 with u = 2 sends statements");
    assert_eq!(statement("0"), 0, "u = 0 sends none");
}

/// Shards with probes merge into exactly the single run's `probes.csv` and figure; a run
/// that lost its probes file is played again; the same directory without the schedule is a
/// different run.
#[test]
fn probed_shards_merge_and_resume() {
    let root = tempfile::tempdir().unwrap();
    let probes = ["--probes", "weights@handoff,prediction@end"];
    let single = root.path().join("single");
    sim("fig2c", &single, &probes).success();
    let shards: Vec<_> = (1..=2)
        .map(|k| root.path().join(format!("shard{k}")))
        .collect();
    for (k, dir) in shards.iter().enumerate() {
        let shard = format!("{}/2", k + 1);
        sim("fig2c", dir, &[&probes[..], &["--shard", &shard]].concat()).success();
    }
    let merged = root.path().join("merged");
    tomteach()
        .args(["sim", "merge"])
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    for file in ["rounds.csv", "probes.csv", "probes.svg", "claims.md"] {
        assert_eq!(read(&single.join(file)), read(&merged.join(file)), "{file}");
    }
    let before = read(&single.join("probes.csv"));
    let lost = fs::read_dir(single.join("runs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.to_string_lossy().ends_with(".probes.csv"))
        .unwrap();
    fs::remove_file(&lost).unwrap();
    sim("fig2c", &single, &probes).success();
    assert!(lost.exists());
    assert_eq!(read(&single.join("probes.csv")), before);
    sim("fig2c", &single, &[])
        .code(2)
        .stderr(contains("holds a different run"))
        .stderr(contains("probes weights@handoff,prediction@end"));
}

#[test]
fn a_bad_probe_schedule_names_probes_and_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let cases = [
        ("weights@never", "'never' is not a moment"),
        ("guess@end", "'guess' is not a probe"),
        ("weights@end,weights@end", "'weights@end' is listed twice"),
        ("weights@every:0", "'every:0' is not a moment"),
    ];
    for (schedule, message) in cases {
        tomteach()
            .args(["sim", "fig2a", "--probes", schedule, "--out"])
            .arg(&out)
            .assert()
            .code(2)
            .stderr(contains("--probes").and(contains(message)));
        assert!(!out.exists(), "{schedule} left output behind");
    }
    tomteach()
        .args(["sim", "fig3", "--probes", "weights@end", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(contains("--probes: `sim fig3`"));
}
