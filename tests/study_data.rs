//! `tomteach inspect` and `tomteach export` on the committed sample save.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("saves/v1-tom2-table.json")
}

fn tomteach() -> Command {
    Command::cargo_bin("tomteach").unwrap()
}

#[test]
fn inspect_recomputes_the_metrics_from_the_saved_beliefs() {
    let out = tomteach()
        .args(["inspect", "--json"])
        .arg(sample())
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let s: Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(s["condition"], "tom2");
    assert_eq!(s["rounds_played"], 6);
    assert_eq!(
        s["alignment"], s["saved_alignment"],
        "the same belief, the same x̄·x*"
    );
    let emd = s["model_emd"].as_array().unwrap();
    assert_eq!(emd.len(), 4);
    assert!(emd.iter().all(|e| e.as_f64().is_some_and(|x| x > 0.0)));
    let full = tomteach()
        .args(["inspect", "--json", "--emd-points", "full"])
        .arg(sample())
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let f: Value = serde_json::from_slice(&full).unwrap();
    assert_eq!(f["emd_points"], "full");
    let text = tomteach()
        .arg("inspect")
        .arg(sample())
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let text = String::from_utf8(text).unwrap();
    assert!(text.contains("rounds played: 6 of 8"), "{text}");
    assert!(text.contains("4 Ana"), "{text}");
}

#[test]
fn export_writes_one_row_per_event() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("events.csv");
    tomteach()
        .arg("export")
        .arg(sample())
        .arg("--csv")
        .arg(&out)
        .assert()
        .success();
    let save: Value = serde_json::from_slice(&std::fs::read(sample()).unwrap()).unwrap();
    let mut r = csv::Reader::from_path(&out).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "index",
            "event",
            "round",
            "seat",
            "player",
            "source",
            "direction",
            "answer",
            "agrees_with_target",
            "response_ms",
            "outcome",
            "recipient",
            "alignment",
            "model_emd_1",
            "model_emd_2",
            "model_emd_3",
            "model_emd_4"
        ]
    );
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), save["history"].as_array().unwrap().len());
    let answered: Vec<_> = rows.iter().filter(|r| &r[1] == "answered").collect();
    assert_eq!(answered.len(), 6);
    assert!(answered
        .iter()
        .all(|r| &r[4] == "simulated" && &r[7] == "a"));
    assert_eq!(
        answered[0][6].split(' ').count(),
        7,
        "a 7-dimensional direction"
    );
}

#[test]
fn inspect_and_export_refuse_a_bad_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"format\": \"tomteach-save\", \"version\": 1").unwrap();
    for args in [vec!["inspect"], vec!["export", "--csv", "out.csv"]] {
        let err = tomteach()
            .current_dir(dir.path())
            .args(&args)
            .arg(&bad)
            .assert()
            .code(2)
            .get_output()
            .stderr
            .clone();
        assert!(
            String::from_utf8_lossy(&err).contains("bad.json: truncated save"),
            "{}",
            String::from_utf8_lossy(&err)
        );
    }
    assert!(!dir.path().join("out.csv").exists());
}
