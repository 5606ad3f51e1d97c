//! `tomteach study power`: a small study's protocol simulated a few times — `power.csv`
//! with one row per claim and number of teams whose power is a fraction inside its
//! interval, the workload claim NOT APPLICABLE (a simulated study has no TLX), the same
//! bytes for any `--jobs` and for shards merged, a resumed run that plays nothing, and
//! refusals that name the flag or the file.

use std::path::Path;

use predicates::str::contains;

use crate::util::{read, tomteach};

/// The small study (no statement and ToM-2, two rounds a block) in `tmp/study`.
fn study(tmp: &Path) -> std::path::PathBuf {
    crate::util::study::small(tmp, 2, 1, |t| t)
}

fn power(dir: &Path, out: &Path, extra: &[&str]) -> assert_cmd::assert::Assert {
    tomteach()
        .args(["study", "power"])
        .arg(dir)
        .args(["--teams", "2,4", "--sims", "3", "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .assert()
}

/// Every file of a power run's output, by its path inside `out`.
fn files(out: &Path) -> Vec<(String, Vec<u8>)> {
    let mut names = vec![
        "plan.json".to_string(),
        "power.csv".into(),
        "power.png".into(),
        "power.svg".into(),
    ];
    names.extend((1..=3).map(|i| format!("sims/{i}.csv")));
    (names.into_iter())
        .map(|n| {
            let bytes = std::fs::read(out.join(&n)).unwrap_or_else(|e| panic!("{n}: {e}"));
            (n, bytes)
        })
        .collect()
}

#[test]
fn a_small_study_s_power_is_a_fraction_in_its_interval_and_workload_does_not_apply() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path());
    let out = tmp.path().join("power");
    power(&dir, &out, &["--jobs", "2"])
        .success()
        .stdout(contains("wrote"))
        .stdout(contains("position"));
    let csv = read(&out.join("power.csv"));
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("claim,teams,sims,pass,fail,inconclusive,not_applicable,power,lo,hi")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let claims = ["p1", "order", "tom2_vs_mean", "workload", "position"];
    assert_eq!(rows.len(), claims.len() * 2, "{csv}");
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], claims[i / 2], "{csv}");
        assert_eq!(r[1], ["2", "4"][i % 2], "{csv}");
        assert_eq!(r[2], "3");
        let n: Vec<usize> = r[3..7].iter().map(|x| x.parse().unwrap()).collect();
        assert_eq!(n.iter().sum::<usize>(), 3, "{csv}");
        if r[6] == "3" {
            assert_eq!(&r[7..], ["", "", ""], "{csv}");
            continue;
        }
        let [p, lo, hi] = [r[7], r[8], r[9]].map(|x| x.parse::<f64>().unwrap());
        assert_eq!(p, n[0] as f64 / 3.0, "{csv}");
        assert!(0.0 <= lo && lo <= p && p <= hi && hi <= 1.0, "{csv}");
        assert!(hi - lo > 0.3, "three studies decide little: {csv}");
    }
    // The study has no EVR and no Mean block, so P1, the order and ToM-2 vs Mean do not
    // apply; the workload claim would (no statement and ToM-2) but has no TLX.
    for (i, claim) in claims.iter().enumerate() {
        let applies = rows[2 * i][6] != "3";
        assert_eq!(applies, *claim == "position", "{claim}: {csv}");
    }
    for i in 1..=3 {
        let sim = read(&out.join(format!("sims/{i}.csv")));
        assert!(sim.starts_with("claim,teams,verdict\n"), "{sim}");
        assert!(sim.contains("workload,2,NOT APPLICABLE\n"), "{sim}");
        assert!(sim.contains("workload,4,NOT APPLICABLE\n"), "{sim}");
    }
    let png = std::fs::read(out.join("power.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    let svg = read(&out.join("power.svg"));
    assert!(
        svg.contains("Wilson 95% intervals over 3 simulated studies"),
        "the caption"
    );
}

#[test]
fn the_same_bytes_for_any_jobs_and_for_shards_merged() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path());
    let (one, two, split) = (
        tmp.path().join("one"),
        tmp.path().join("two"),
        tmp.path().join("split"),
    );
    power(&dir, &one, &["--jobs", "1"]).success();
    power(&dir, &two, &["--jobs", "2"]).success();
    power(&dir, &split, &["--jobs", "1", "--shard", "1/2"])
        .success()
        .stdout(contains("2 of 3 are in"));
    assert!(!split.join("power.csv").exists());
    // A merge with a simulation missing names it.
    power(&dir, &split, &["--merge"])
        .code(2)
        .stderr(contains("--merge: 1 of the 3 simulated studies are not in"))
        .stderr(contains(": 2 (play them"));
    power(&dir, &split, &["--jobs", "1", "--shard", "2/2"]).success();
    power(&dir, &split, &["--merge"])
        .success()
        .stdout(contains("0 played now"));
    let reference = files(&one);
    assert_eq!(reference, files(&two), "--jobs 1 and --jobs 2");
    assert_eq!(reference, files(&split), "one run and two shards merged");
    // A run that finds every simulation on disk plays none and writes the same.
    power(&dir, &one, &[])
        .success()
        .stdout(contains("0 played now"));
    assert_eq!(reference, files(&one));

    // Another setting into the same directory is refused, naming what differs.
    tomteach()
        .args(["study", "power"])
        .arg(&dir)
        .args(["--teams", "2", "--sims", "4", "--out"])
        .arg(&one)
        .assert()
        .code(2)
        .stderr(contains("plan.json"))
        .stderr(contains("--teams 2,4 there, 2 here"))
        .stderr(contains("--sims 3 there, 4 here"));
    power(&dir, &one, &["--teacher-rationality", "2"])
        .code(2)
        .stderr(contains("--teacher-rationality 10 there, 2 here"));
    assert_eq!(reference, files(&one), "a refused run changes nothing");
}

#[test]
fn bad_settings_are_refused_with_the_flag() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path());
    let out = tmp.path().join("power");
    let run = |args: &[&str]| {
        tomteach()
            .args(["study", "power"])
            .arg(&dir)
            .args(args)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2)
    };
    run(&["--teams", "2,3", "--sims", "3"])
        .stderr(contains("--teams 3"))
        .stderr(contains("williams design of 2 orders"))
        .stderr(contains("e.g. 2, 4, 6"));
    run(&["--teams", "0", "--sims", "3"]).stderr(contains("--teams 0"));
    run(&["--teams", "two", "--sims", "3"]).stderr(contains("--teams"));
    run(&["--teams", "2", "--sims", "0"]).stderr(contains("--sims: at least 1"));
    run(&["--teams", "2", "--sims", "1", "--teacher-skip", "1.5"])
        .stderr(contains("--teacher-skip"));
    run(&["--teams", "2", "--sims", "1", "--teacher-rationality", "-1"])
        .stderr(contains("--teacher-rationality"));
    assert!(!out.join("plan.json").exists(), "nothing written");
    tomteach()
        .args(["study", "power"])
        .arg(tmp.path().join("nowhere"))
        .args(["--teams", "2", "--sims", "1", "--out"])
        .arg(&out)
        .assert()
        .code(2)
        .stderr(contains("protocol.toml"));
}
