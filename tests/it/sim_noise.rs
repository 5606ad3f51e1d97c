//! `tomteach sim noise` and the `--teacher-*` flags: the sweep's files and their schema,
//! and refusals of bad teachers.

use predicates::str::contains;

use crate::util::{read, tomteach};

const TINY: [&str; 10] = [
    "--trials",
    "3",
    "--dims",
    "4",
    "--particles",
    "80",
    "--rounds",
    "3",
    "--emd-points",
    "30",
];

#[test]
fn the_noise_sweep_names_each_rows_teacher() {
    let dir = tempfile::tempdir().unwrap();
    tomteach()
        .args(["sim", "noise"])
        .args(TINY)
        .args(["--teacher-rationality", "inf,4", "--teacher-tie", "0,0.1"])
        .args(["--teacher-skip", "0.2", "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let rounds = read(&dir.path().join("rounds.csv"));
    let mut lines = rounds.lines();
    assert_eq!(
        lines.next().unwrap(),
        "experiment,condition,d,particles,budget,trial,round,seat,alignment,model_emd,floor,\
         removed_mass,statements_sent,statements_withheld,resamples,regenerations,rejected,\
         teacher_rationality,teacher_tie,teacher_skip"
    );
    // β = inf takes no tie band, so the sweep's teachers are (inf, 0), (4, 0) and (4, 0.1).
    let mut teachers = std::collections::BTreeSet::new();
    let mut n = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 20, "{line}");
        assert_eq!(f[0], "noise");
        teachers.insert((f[17].to_string(), f[18].to_string(), f[19].to_string()));
        n += 1;
    }
    assert_eq!(
        n,
        5 * 3 * 4 * teachers.len(),
        "5 conditions × 3 trials × 4 rows"
    );
    assert!(
        teachers.contains(&("4.0".into(), "0.1".into(), "0.2".into())),
        "{teachers:?}"
    );
    let summary = read(&dir.path().join("summary.csv"));
    assert!(summary
        .lines()
        .next()
        .unwrap()
        .ends_with("floor_std,teacher_rationality,teacher_tie,teacher_skip"));
    let claims = read(&dir.path().join("claims.md"));
    assert!(claims.contains("Simulated teachers: "), "{claims}");
    for c in ["evr", "ideal", "uninformed", "mean", "tom2"] {
        assert!(
            claims.contains(&format!("— Noise ({c}): alignment degrades")),
            "{c}\n{claims}"
        );
    }
    assert!(claims.contains("— P1 under noise"));
    assert!(claims
        .lines()
        .filter(|l| l.contains(" → "))
        .all(|l| l.contains("95% CI [")));
    for file in ["noise.png", "noise.svg", "manifest.json"] {
        assert!(dir.path().join(file).exists(), "{file}");
    }
    // A rerun resumes: nothing left to do, the same files.
    tomteach()
        .args(["sim", "noise"])
        .args(TINY)
        .args(["--teacher-rationality", "inf,4", "--teacher-tie", "0,0.1"])
        .args(["--teacher-skip", "0.2", "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    assert_eq!(read(&dir.path().join("rounds.csv")), rounds);
}

#[test]
fn one_teacher_for_another_experiment_adds_its_columns() {
    let dir = tempfile::tempdir().unwrap();
    tomteach()
        .args(["sim", "fig2c"])
        .args(TINY)
        .args(["--teacher-rationality", "8", "--quiet", "--out"])
        .arg(dir.path())
        .assert()
        .success();
    let rounds = read(&dir.path().join("rounds.csv"));
    assert!(rounds.lines().next().unwrap().ends_with(",teacher_skip"));
    assert!(rounds.lines().skip(1).all(|l| l.ends_with(",8.0,0.0,0.0")));
}

#[test]
fn bad_teachers_name_the_flag_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    for (args, message) in [
        (
            vec![
                "noise",
                "--teacher-tie",
                "0.1",
                "--teacher-rationality",
                "inf",
            ],
            "--teacher-tie: a tie band needs a finite rationality",
        ),
        (
            vec!["noise", "--teacher-rationality", "0"],
            "'0' is neither a positive number nor 'inf'",
        ),
        (
            vec!["noise", "--teacher-skip", "1"],
            "--teacher-skip: a skip probability is from 0 to below 1",
        ),
        (
            vec![
                "noise",
                "--teacher-tie",
                "-0.1",
                "--teacher-rationality",
                "5",
            ],
            "--teacher-tie: a tie band is from 0",
        ),
        (
            vec!["fig2a", "--teacher-rationality", "5,2"],
            "--teacher-rationality: only the noise experiment sweeps teachers",
        ),
    ] {
        // Tiny settings, so a wrongly accepted flag fails fast.
        tomteach()
            .arg("sim")
            .args(args)
            .args([
                "--trials",
                "1",
                "--dims",
                "3",
                "--particles",
                "30",
                "--rounds",
                "1",
            ])
            .arg("--out")
            .arg(dir.path())
            .assert()
            .code(2)
            .stderr(contains(message));
    }
}
