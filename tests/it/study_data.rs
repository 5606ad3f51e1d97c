//! `tomteach inspect` and `tomteach export` on the committed sample save.

use std::path::{Path, PathBuf};

use serde_json::Value;
use tomteach::core::belief::Belief;
use tomteach::core::reduction::{reduce, EmdPoints};
use tomteach::core::transport::{CostMatrix, TransportSolver};
use tomteach::persist::save;
use tomteach::sim::Event;

use crate::util::tomteach;

fn sample() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("saves/v1-tom2-table.json")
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
    let numbers = |v: &Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|e| e.as_f64().unwrap())
            .collect()
    };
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

    // The recomputed EMD (40-point reductions at offset 0.5) against the full-belief EMD:
    // the EMD is a metric, so the two differ by at most the distances of each reduction
    // from its full belief, W(m₄₀, m) + W(l₄₀, l), computed here from the saved particles.
    let (file, _) = save::load(&sample()).unwrap();
    let (reduced, exact) = (numbers(&s["model_emd"]), numbers(&f["model_emd"]));
    let mut solver = TransportSolver::new();
    let mut to_full = |b: &Belief| {
        let (r, all) = (
            reduce(b, EmdPoints::Reduced(40), 0.5),
            reduce(b, EmdPoints::Full, 0.5),
        );
        let cost = CostMatrix::geodesic(&r.points, &all.points);
        solver.emd(&cost, &r.weights, &all.weights).unwrap()
    };
    let learner_gap = to_full(&file.state.learner);
    for (k, seat) in file.state.seats.iter().enumerate() {
        let bound = to_full(seat.model.as_ref().unwrap()) + learner_gap;
        assert!(
            (reduced[k] - exact[k]).abs() <= bound + 1e-12,
            "seat {}: reduced {} vs full {}, bound {bound}",
            k + 1,
            reduced[k],
            exact[k]
        );
    }
    // The saved per-round values (40-point reductions at the offsets the session drew)
    // against the full-belief EMD, within the sampling floor saved with them — for the
    // seats whose model has not changed since that round. A statement sent at the start of
    // the next turn changes the receiving seat's model after the last saved metric.
    let last = file.state.metrics.last().unwrap();
    let changed: Vec<usize> = file
        .state
        .history
        .iter()
        .filter_map(|e| match e {
            Event::StatementSent { round, seat, .. } if *round > last.round => Some(*seat),
            _ => None,
        })
        .collect();
    assert!(changed.len() < 4, "every seat changed: {changed:?}");
    let saved = numbers(&s["saved_model_emd"]);
    assert!(last.floor > 0.0);
    for k in (0..4).filter(|k| !changed.contains(k)) {
        assert_eq!(Some(saved[k]), last.model_emd[k]);
        assert!(
            (saved[k] - exact[k]).abs() <= last.floor,
            "seat {}: saved {} vs full {} (floor {})",
            k + 1,
            saved[k],
            exact[k],
            last.floor
        );
    }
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

/// Issue 21, item 16: every row says which session, condition, seed and seat (by number
/// from 0, as the event log and the host's record, and by name) it is, and a statement
/// row carries its model error before and after.
#[test]
fn export_writes_one_row_per_event_with_what_concatenating_sessions_needs() {
    let (file, _) = tomteach::persist::save::load(&sample()).unwrap();
    let csv = tomteach::persist::study::events_csv(&sample(), &file).unwrap();
    let save: Value = serde_json::from_slice(&std::fs::read(sample()).unwrap()).unwrap();
    let mut r = csv::Reader::from_reader(&csv[..]);
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(
        header,
        [
            "session",
            "scenario",
            "condition",
            "seed",
            "index",
            "event",
            "round",
            "seat",
            "seat_name",
            "player",
            "source",
            "direction",
            "answer",
            "agrees_with_target",
            "response_ms",
            "outcome",
            "recipient",
            "model_emd_before",
            "model_emd_after",
            "reported_emd_before",
            "reported_emd_after",
            "alignment",
            "model_emd_0",
            "model_emd_1",
            "model_emd_2",
            "model_emd_3"
        ]
    );
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    let history = save["history"].as_array().unwrap();
    assert_eq!(rows.len(), history.len());
    let names: Vec<&str> = save["seats"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    for (row, event) in rows.iter().zip(history) {
        assert_eq!(&row[col("session")], "v1-tom2-table");
        assert_eq!(&row[col("scenario")], "table");
        assert_eq!(&row[col("condition")], "tom2");
        assert_eq!(
            row[col("seed")],
            save["settings"]["seed"].to_string(),
            "the session's seed"
        );
        // The seat as the save and the event log number it, and its name.
        let seat = event["seat"]
            .as_u64()
            .or_else(|| event["recipient"]["seat"].as_u64());
        match seat {
            Some(s) => {
                assert_eq!(row[col("seat")], s.to_string(), "{event}");
                assert_eq!(&row[col("seat_name")], names[s as usize], "{event}");
            }
            None => assert_eq!(&row[col("seat")], "", "{event}"),
        }
    }
    let answered: Vec<_> = rows
        .iter()
        .filter(|r| &r[col("event")] == "answered")
        .collect();
    assert_eq!(answered.len(), 6);
    assert!(answered
        .iter()
        .all(|r| &r[col("player")] == "simulated" && &r[col("answer")] == "a"));
    assert_eq!(
        answered[0][col("direction")].split(' ').count(),
        7,
        "a 7-dimensional direction"
    );
    let sent: Vec<(&csv::StringRecord, &Value)> = rows
        .iter()
        .zip(history)
        .filter(|(r, _)| &r[col("event")] == "statement_sent")
        .collect();
    assert!(!sent.is_empty());
    for (row, event) in sent {
        let value = |c: &str| row[col(c)].parse::<f64>().unwrap();
        assert_eq!(
            value("model_emd_before"),
            event["model_emd_before"].as_f64().unwrap()
        );
        assert_eq!(
            value("model_emd_after"),
            event["model_emd_after"].as_f64().unwrap()
        );
        assert_eq!(&row[col("recipient")], "model");
    }
}

/// Issue 21, item 16: `--csv -` writes the CSV to standard output, not to a file `-`.
#[test]
fn export_to_standard_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = tomteach()
        .current_dir(dir.path())
        .arg("export")
        .arg(sample())
        .args(["--csv", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (file, _) = tomteach::persist::save::load(&sample()).unwrap();
    let expected = tomteach::persist::study::events_csv(&sample(), &file).unwrap();
    assert_eq!(out.stdout, expected);
    assert!(!dir.path().join("-").exists(), "a file named - was written");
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

/// Issue 8, item 5: `inspect` recomputes with the session's own reduction, so for a fresh
/// save its values equal the saved ones exactly — also right after a statement changed a
/// model at a turn's start (the saved error is then the one the console reported after it).
#[test]
fn inspect_of_a_fresh_save_equals_the_saved_values_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.script"), "wait-turn\nsave s.json\n").unwrap();
    tomteach()
        .current_dir(d)
        .args(["play", "s.script", "--seats", "sim,sim,sim,human:Ana"])
        .args(["--condition", "tom2", "--particles", "120", "--rounds", "8"])
        .args(["--emd-points", "40"])
        .assert()
        .success();
    let save: Value = serde_json::from_slice(&std::fs::read(d.join("s.json")).unwrap()).unwrap();
    assert_eq!(save["round"], 7);
    let sent: Vec<&Value> = save["history"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["event"] == "statement_sent" && e["round"] == 7)
        .collect();
    assert_eq!(sent.len(), 1, "Ana's turn opened with a statement");
    assert!(sent[0]["reported_emd_after"].is_f64());
    assert!(save["metrics"][6]["offset"].is_f64());
    let out = tomteach()
        .current_dir(d)
        .args(["inspect", "--json", "s.json"])
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    let s: Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(s["alignment"], s["saved_alignment"]);
    assert_eq!(s["model_emd"], s["saved_model_emd"]);
    assert_eq!(s["saved_model_emd"][3], sent[0]["reported_emd_after"]);
    assert_eq!(s["emd_offset"], save["metrics"][6]["offset"]);
    assert_eq!(s["emd_points"], save["settings"]["emd_points"]);
}

/// Issue 8, item 5: the `--emd-points` defaults in `--help` are the README's (500 points
/// for the reported metric), for the console and for `sim`.
#[test]
fn emd_points_defaults_agree_with_the_decisions() {
    let decisions =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/decisions.md"))
            .unwrap();
    assert!(decisions.contains("500 points for the reported metric"));
    for args in [vec!["--help"], vec!["sim", "--help"]] {
        let out = tomteach()
            .args(&args)
            .assert()
            .success()
            .get_output()
            .stdout
            .clone();
        let help = String::from_utf8(out).unwrap();
        let line = help
            .lines()
            .skip_while(|l| !l.contains("--emd-points"))
            .take(3)
            .collect::<Vec<_>>()
            .join(" ");
        assert!(line.contains("[default: 500]"), "{args:?}: {line}");
    }
}
