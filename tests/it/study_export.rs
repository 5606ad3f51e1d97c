//! `tomteach study export` and `study report`: a dry run's study as a data package whose
//! every table is what its schema says (checked here by a reader of the package's own,
//! field by field: types, allowed values, required cells, primary keys unique, foreign
//! keys resolved), with the practice block marked and every questionnaire's answers and
//! scores; a damaged team file refused with its line; the report's comparisons paired
//! within teams, as the exported tables give them. (`tests/python/check_study.py`, run by
//! CI, holds the paper's protocol to the Frictionless validator, pandas and scipy.)

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use predicates::prelude::PredicateBooleanExt;
use predicates::str::contains;
use serde_json::Value;

use crate::util::study::EFFORT;
use crate::util::{read, tomteach};

/// A small study (two conditions, two rounds a block of one round a turn, a one-round
/// practice, TLX and an instrument of its own after each block) dry-run for two teams.
fn dry_run(tmp: &Path) -> PathBuf {
    let dir = crate::util::study::small(tmp, 2, 1, |t| {
        // A turn a round: a hand-off, so a statement, in every block.
        t.replace(r#"after = ["tlx"]"#, r#"after = ["tlx", "effort"]"#)
            .replace("turns_per_seat = 2", "turns_per_seat = 1")
            + EFFORT
    });
    tomteach()
        .env("XDG_RUNTIME_DIR", tmp.join("run"))
        .args(["study", "run"])
        .arg(&dir)
        .args(["--dry-run", "--teams", "2"])
        .assert()
        .success();
    dir
}

/// `tomteach study SUBCOMMAND DIR --out OUT` (`export`, `report`).
fn study(subcommand: &str, dir: &Path, out: &Path) -> assert_cmd::assert::Assert {
    tomteach()
        .args(["study", subcommand])
        .arg(dir)
        .arg("--out")
        .arg(out)
        .assert()
}

/// A table read back: its schema's fields and its rows by field name.
struct Loaded {
    fields: Vec<Value>,
    rows: Vec<BTreeMap<String, String>>,
}

/// Reads every table of the package in `pkg` and holds each cell to its schema.
fn load(pkg: &Path) -> BTreeMap<String, Loaded> {
    let descriptor: Value = serde_json::from_str(&read(&pkg.join("datapackage.json"))).unwrap();
    assert_eq!(descriptor["profile"], "tabular-data-package");
    assert_eq!(
        descriptor["tomteach"]["protocol_sha256"]
            .as_str()
            .unwrap()
            .len(),
        64
    );
    assert!(
        descriptor.get("licenses").is_none(),
        "the researcher adds the licence"
    );
    let mut tables = BTreeMap::new();
    for r in descriptor["resources"].as_array().unwrap() {
        let name = r["name"].as_str().unwrap().to_string();
        let schema = &r["schema"];
        let fields = schema["fields"].as_array().unwrap().clone();
        let mut csv = csv::Reader::from_path(pkg.join(r["path"].as_str().unwrap())).unwrap();
        let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
        let names: Vec<String> = fields
            .iter()
            .map(|f| f["name"].as_str().unwrap().to_string())
            .collect();
        assert_eq!(header, names, "{name}: the header is the schema's fields");
        let mut rows = Vec::new();
        for record in csv.records() {
            let record = record.unwrap();
            let mut row = BTreeMap::new();
            for (cell, f) in record.iter().zip(&fields) {
                let field = format!("{name}.{}", f["name"].as_str().unwrap());
                if cell.is_empty() {
                    assert!(
                        f["constraints"]["required"] != true,
                        "{field} is required and empty"
                    );
                } else {
                    match f["type"].as_str().unwrap() {
                        "integer" => assert!(cell.parse::<i64>().is_ok(), "{field}: {cell}"),
                        "number" => assert!(cell.parse::<f64>().is_ok(), "{field}: {cell}"),
                        "boolean" => assert!(cell == "true" || cell == "false", "{field}: {cell}"),
                        "datetime" => assert!(
                            cell.len() == 24 && cell.ends_with('Z') && &cell[10..11] == "T",
                            "{field}: {cell}"
                        ),
                        "string" => {}
                        other => panic!("{field}: type {other}"),
                    }
                    if let Some(values) = f["constraints"]["enum"].as_array() {
                        assert!(values.iter().any(|v| v == cell), "{field}: {cell}");
                    }
                }
                row.insert(f["name"].as_str().unwrap().to_string(), cell.to_string());
            }
            rows.push(row);
        }
        let key: Vec<String> = (schema["primaryKey"].as_array().into_iter().flatten())
            .map(|k| k.as_str().unwrap().to_string())
            .collect();
        let mut seen = BTreeSet::new();
        for row in &rows {
            let k: Vec<&String> = key.iter().map(|k| &row[k]).collect();
            assert!(seen.insert(format!("{k:?}")), "{name}: key {k:?} twice");
        }
        tables.insert(name, Loaded { fields, rows });
    }
    // Every foreign key names a row of the table it references.
    for r in descriptor["resources"].as_array().unwrap() {
        let name = r["name"].as_str().unwrap();
        for fk in r["schema"]["foreignKeys"].as_array().into_iter().flatten() {
            let to = fk["reference"]["resource"].as_str().unwrap();
            let pick = |row: &BTreeMap<String, String>, fields: &Value| -> Vec<String> {
                (fields.as_array().unwrap().iter())
                    .map(|f| row[f.as_str().unwrap()].clone())
                    .collect()
            };
            let there: BTreeSet<Vec<String>> = (tables[to].rows.iter())
                .map(|row| pick(row, &fk["reference"]["fields"]))
                .collect();
            for row in &tables[name].rows {
                let k = pick(row, &fk["fields"]);
                if k.iter().all(|c| !c.is_empty()) {
                    assert!(there.contains(&k), "{name} {k:?} is not in {to}");
                }
            }
        }
    }
    tables
}

#[test]
fn a_dry_runs_study_exports_as_a_package_whose_tables_are_what_their_schemas_say() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = dry_run(tmp.path());
    let pkg = tmp.path().join("pkg");
    study("export", &dir, &pkg)
        .success()
        .stdout(contains("2 teams, 4 participants, 6 blocks"));
    let t = load(&pkg);
    let rows = |name: &str| &t[name].rows;
    assert_eq!(rows("teams").len(), 2);
    assert!(rows("teams")
        .iter()
        .all(|r| r["dry_run"] == "true" && r["standing"] == "done"));
    // Each team started under the protocol the package was made with.
    let descriptor: Value = serde_json::from_str(&read(&pkg.join("datapackage.json"))).unwrap();
    let sha = descriptor["tomteach"]["protocol_sha256"].as_str().unwrap();
    assert!(rows("teams").iter().all(|r| r["protocol_sha256"] == sha));
    // A practice block and two condition blocks a team; only block 1 is practice, and the
    // positions 1 and 2 are the condition blocks'.
    for b in rows("blocks") {
        assert_eq!(b["practice"] == "true", b["block"] == "1", "{b:?}");
        assert_eq!(b["position"].is_empty(), b["practice"] == "true");
        assert_eq!(
            b["target"].split(' ').count(),
            7,
            "the table scenario's features"
        );
    }
    // Rounds 0..=T of every block; one answer a round, each a simulated teacher's.
    let blocks = rows("blocks").len();
    let rounds: usize = rows("blocks")
        .iter()
        .map(|b| b["rounds"].parse::<usize>().unwrap() + 1)
        .sum();
    assert_eq!(blocks, 6);
    assert_eq!(rows("rounds").len(), rounds);
    assert_eq!(rows("answers").len(), rounds - blocks);
    assert!(rows("answers")
        .iter()
        .all(|a| a["simulated"] == "true" && a["response_ms"].is_empty()));
    assert!(t["answers"]
        .fields
        .iter()
        .any(|f| f["name"] == "query_plate_centred"));
    // The model error of every seat in the teacher conditions, none in the data of EVR.
    assert!(rows("rounds").iter().all(|r| !r["model_emd_p1"].is_empty()));
    assert!(rows("statements")
        .iter()
        .all(|s| s["condition"] == "tom2" && s["kind"] == "tom2"));
    // Each hand-off of a ToM-2 block sends its statement or withholds it (when no
    // candidate lowers the model error), as the rounds count.
    let handed: usize = (rows("rounds").iter())
        .filter(|r| r["condition"] == "tom2" && r["round"] == "2")
        .map(|r| {
            r["statements_sent"].parse::<usize>().unwrap()
                + r["statements_withheld"].parse::<usize>().unwrap()
        })
        .sum();
    assert_eq!(handed, 2, "one hand-off in each team's ToM-2 block");
    let sent: usize = (rows("rounds").iter())
        .map(|r| r["statements_sent"].parse::<usize>().unwrap())
        .sum();
    assert_eq!(rows("statements").len(), sent);
    // The protocol's probes (weights at each hand-off, a prediction at the end), each a
    // stand-in's in a dry run, scored against the learner and against its model.
    let probes = rows("probes");
    assert!(probes
        .iter()
        .any(|p| p["kind"] == "weights" && p["moment"] == "handoff"));
    assert!(probes.iter().any(|p| p["kind"] == "prediction"
        && p["moment"] == "end"
        && p["pairs"].split(';').count() == 3));
    assert!(probes.iter().all(
        |p| p["simulated"] == "true" && !p["measured_emd"].is_empty() || p["kind"] != "weights"
    ));
    // TLX and effort after each of two blocks, then trust and SUS: six scores each.
    for p in rows("participants") {
        let mine: Vec<_> = rows("scores")
            .iter()
            .filter(|s| s["participant"] == p["participant"])
            .collect();
        assert_eq!(mine.len(), 6, "{p:?}");
        assert!(mine.iter().all(|s| !s["score"].is_empty()));
        let tlx: Vec<_> = mine.iter().filter(|s| s["instrument"] == "tlx").collect();
        assert!(tlx
            .iter()
            .all(|s| s["practice"] == "false" && !s["condition"].is_empty()));
    }
    let words: Vec<_> = rows("questionnaires")
        .iter()
        .filter(|q| !q["words"].is_empty())
        .collect();
    assert!(
        !words.is_empty()
            && words
                .iter()
                .all(|q| q["response"].is_empty() && q["words"].starts_with("a dry run's answer"))
    );
    // Every page a participant met, entered before left.
    assert!(rows("pages")
        .iter()
        .all(|p| p["entered"] <= p["left"] && p["how_left"] == "participant"));
    assert!(rows("events")
        .iter()
        .any(|e| e["event"] == "attached" && e["participant"].ends_with("-P1")));
    let codebook = read(&pkg.join("README.md"));
    for name in t.keys() {
        assert!(codebook.contains(&format!("## `{name}.csv`")), "{name}");
    }
}

#[test]
fn a_damaged_team_file_is_refused_with_its_line_and_no_package_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = dry_run(tmp.path());
    let pages = dir.join("teams/T02/pages.jsonl");
    let text = read(&pages);
    std::fs::write(&pages, format!("{text}{{\"at_ms\":1,\"event\":\"ent")).unwrap();
    let pkg = tmp.path().join("pkg");
    let line = text.lines().count() + 1;
    study("export", &dir, &pkg).code(2).stderr(contains(format!(
        "pages.jsonl, line {line}: the last line is torn"
    )));
    assert!(!pkg.exists());
    assert!(read(&pages).ends_with("\"ent"), "the file is left as it is");
}

#[test]
fn the_report_reads_the_exported_tables_and_pairs_every_comparison_within_teams() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = dry_run(tmp.path());
    let (pkg, out) = (tmp.path().join("pkg"), tmp.path().join("report"));
    study("export", &dir, &pkg).success();
    study("report", &dir, &out)
        .success()
        .stdout(contains("NOT APPLICABLE P1").and(contains("from 2 of 2 teams")));
    for f in [
        "report.md",
        "claims.md",
        "claims.csv",
        "fig2a.png",
        "fig2a.svg",
        "questionnaires.png",
    ] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 100, "{f}");
    }
    // Bots answer in a dry run: no response time, so no figure of them, and the report says why.
    assert!(!out.join("response_times.png").exists());
    let report = read(&out.join("report.md"));
    assert!(
        report.contains("every one a simulated teacher's"),
        "{report}"
    );
    assert!(report.contains("every one a dry run"), "{report}");
    assert!(report.contains("of them by a stand-in"), "{report}");
    assert!(report.contains("| tom2 | "), "{report}");
    let claims = read(&out.join("claims.md"));
    assert!(
        claims.contains("## NOT APPLICABLE — P1") && claims.contains("no EVR block"),
        "{claims}"
    );
    // The workload comparison, recomputed from the exported scores: each team's TLX in
    // its ToM-2 block minus its no-statement block, each the mean over its participants.
    let t = load(&pkg);
    let mut tlx: BTreeMap<(String, String), Vec<f64>> = BTreeMap::new();
    for s in t["scores"].rows.iter().filter(|s| s["instrument"] == "tlx") {
        tlx.entry((s["team"].clone(), s["condition"].clone()))
            .or_default()
            .push(s["score"].parse().unwrap());
    }
    let mean = |v: &Vec<f64>| v.iter().sum::<f64>() / v.len() as f64;
    let diffs: Vec<f64> = ["T01", "T02"]
        .iter()
        .map(|team| {
            let at = |c: &str| mean(&tlx[&(team.to_string(), c.to_string())]);
            at("tom2") - at("uninformed")
        })
        .collect();
    let mut csv = csv::Reader::from_path(out.join("claims.csv")).unwrap();
    let rows: Vec<csv::StringRecord> = csv.records().map(Result::unwrap).collect();
    let workload = rows.iter().find(|r| &r[0] == "workload").unwrap();
    assert_eq!(&workload[4], "2");
    let ours: f64 = workload[5].parse().unwrap();
    assert!(
        (ours - (diffs[0] + diffs[1]) / 2.0).abs() < 1e-12,
        "{ours} against {diffs:?}"
    );
    assert!(rows.iter().any(|r| &r[0] == "position" && &r[4] == "2"));
    // The protocol edited since the teams ran: the report says so.
    let protocol = dir.join("protocol.toml");
    std::fs::write(
        &protocol,
        read(&protocol) + "\n# edited after the teams ran\n",
    )
    .unwrap();
    study("report", &dir, &out).success();
    assert!(
        read(&out.join("claims.md")).contains("2 of the teams ran under another `protocol.toml`")
    );
}
