//! `tomteach play` end to end: the example scripts under `tests/scripts/` (a person in EVR,
//! a person with a tie band answering "about equal", a slate choice and a composed query, a seat switched to simulated, a whole simulated
//! session), save and resume through the CLI, refused saves, and the exit codes of a failed
//! `expect` and a malformed script.

use std::path::{Path, PathBuf};

use crate::util::tomteach;
use predicates::prelude::PredicateBooleanExt;
use serde_json::Value;

const FAST: [&str; 4] = ["--particles", "300", "--emd-points", "50"];

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/scripts")
        .join(name)
}

fn play(dir: &Path, script: &Path, flags: &[&str]) -> assert_cmd::assert::Assert {
    tomteach()
        .current_dir(dir)
        .arg("play")
        .arg(script)
        .args(flags)
        .args(FAST)
        .assert()
}

fn json(path: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

/// The `Answered` events of a save.
fn answers(save: &Value) -> Vec<&Value> {
    save["history"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["event"] == "answered")
        .collect()
}

#[test]
fn a_person_plays_evr() {
    let dir = tempfile::tempdir().unwrap();
    play(
        dir.path(),
        &script("evr_human.script"),
        &[
            "--seats",
            "human:Ana,sim",
            "--condition",
            "evr",
            "--rounds",
            "6",
        ],
    )
    .success();
    let save = json(&dir.path().join("evr.json"));
    assert_eq!(save["format"], "tomteach-save");
    assert_eq!(save["round"], 6);
    let a = answers(&save);
    assert_eq!(a[0]["seat"], 0);
    assert_eq!(a[0]["kind"], "human");
    assert_eq!(a[0]["preference"], "a");
    assert_eq!(
        a[0]["response_ms"], 1500,
        "the script's tick is the response time"
    );
    assert_eq!(a[1]["preference"], "cant_tell");
    assert!(
        a[1]["direction"].is_null(),
        "can't tell applies no constraint"
    );
    assert_eq!(a[2]["kind"], "simulated");
    assert_eq!(a[4]["preference"], "b");
}

#[test]
fn a_person_with_a_tie_band_answers_about_equal() {
    let dir = tempfile::tempdir().unwrap();
    let flags = [
        "--seats",
        "human:Ana,sim",
        "--condition",
        "evr",
        "--rounds",
        "4",
    ];
    let tie = [&flags[..], &["--tie", "0.1"]].concat();
    play(dir.path(), &script("about_equal.script"), &tie).success();
    let save = json(&dir.path().join("tie.json"));
    assert_eq!(save["settings"]["human_tie"], 0.1);
    let a = answers(&save);
    assert_eq!(a[0]["preference"], "about_equal");
    assert!(
        !a[0]["direction"].is_null(),
        "about equal is a constraint (the tie's likelihood), not a skip"
    );
    // Without a tie band the key is refused with a hint, and nothing is answered.
    let refused = dir.path().join("refused.script");
    std::fs::write(
        &refused,
        "expect \"Next teacher: Ana\"\nkey Enter\nexpect-not \"about equal\"\nkey d\n\
         expect \"needs a tie band: start the session with --tie\"\nexpect-round 1\n\
         key a\nexpect-round 2\nquit\n",
    )
    .unwrap();
    play(dir.path(), &refused, &flags).success();
}

#[test]
fn a_person_picks_from_the_slate_and_composes_a_query() {
    let dir = tempfile::tempdir().unwrap();
    play(
        dir.path(),
        &script("teacher_slate.script"),
        &[
            "--seats",
            "human:Ana,sim,sim,sim",
            "--condition",
            "tom2",
            "--save-dir",
            "saves",
        ],
    )
    .success();
    let screen = std::fs::read_to_string(dir.path().join("after_teaching.txt")).unwrap();
    assert!(screen.contains("round 2: Ana answered B"), "{screen}");
    // --save-dir: the autosave and its event log.
    let saves: Vec<_> = std::fs::read_dir(dir.path().join("saves"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    let save = saves
        .iter()
        .find(|p| p.extension().is_some_and(|e| e == "json"))
        .expect("an autosave");
    let save = json(save);
    let a = answers(&save);
    assert_eq!(a[0]["origin"], "counterfactual");
    assert_eq!(a[1]["origin"], "composed");
    assert_eq!(a[1]["preference"], "b");
    let log = saves
        .iter()
        .find(|p| p.to_string_lossy().ends_with(".events.jsonl"))
        .expect("an event log");
    let lines = std::fs::read_to_string(log).unwrap();
    assert_eq!(
        lines.lines().count(),
        save["history"].as_array().unwrap().len(),
        "one event a line, every event logged"
    );
}

#[test]
fn study_mode_keeps_two_people_apart() {
    let dir = tempfile::tempdir().unwrap();
    play(
        dir.path(),
        &script("study_two_people.script"),
        &[
            "--seats",
            "human:Ana,human:Ben,sim,sim",
            "--condition",
            "tom2",
            "--mode",
            "study",
        ],
    )
    .success();
}

#[test]
fn a_seat_switched_to_simulated_plays_on() {
    let dir = tempfile::tempdir().unwrap();
    play(
        dir.path(),
        &script("switch_seat.script"),
        &[
            "--seats",
            "human:Ana,sim,sim",
            "--condition",
            "mean",
            "--rounds",
            "8",
        ],
    )
    .success();
    let save = json(&dir.path().join("switched.json"));
    assert_eq!(save["seats"][0]["kind"], "simulated");
    let kinds: Vec<_> = answers(&save)
        .iter()
        .filter(|e| e["seat"] == 0)
        .map(|e| e["kind"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(kinds, ["human", "simulated", "simulated", "simulated"]);
}

#[test]
fn save_and_resume_through_the_cli_equal_a_straight_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let seats = ["--seats", "sim,sim,sim,sim", "--rounds", "8"];
    play(d, &script("demo.script"), &seats).success();
    std::fs::write(d.join("half.script"), "wait-round 5\nsave half.json\n").unwrap();
    play(d, &d.join("half.script"), &seats).success();
    let half = json(&d.join("half.json"));
    assert_eq!(half["round"], 5);
    std::fs::write(d.join("rest.script"), "wait-turn\nsave rest.json\n").unwrap();
    play(d, &d.join("rest.script"), &["--resume", "half.json"]).success();
    let (straight, resumed) = (json(&d.join("demo.json")), json(&d.join("rest.json")));
    for field in [
        "history",
        "metrics",
        "learner",
        "seats",
        "generators",
        "target",
    ] {
        assert_eq!(straight[field], resumed[field], "{field}");
    }
    // --resume never writes the file it read (without --save-dir, `play` autosaves nothing).
    assert_eq!(json(&d.join("half.json"))["round"], 5);
}

#[test]
fn a_refused_save_exits_2_and_is_left_alone() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.script"), "quit\n").unwrap();
    for (name, bytes, message) in [
        (
            "cut.json",
            &b"{\"format\": \"tomteach-save\", \"vers"[..],
            "truncated save",
        ),
        ("other.json", b"{\"format\": \"x\"}", "not a tomteach save"),
        (
            "future.json",
            b"{\"format\": \"tomteach-save\", \"version\": 2}",
            "save format version 2 is newer",
        ),
    ] {
        std::fs::write(d.join(name), bytes).unwrap();
        let out = play(d, &d.join("s.script"), &["--resume", name])
            .code(2)
            .get_output()
            .stderr
            .clone();
        let err = String::from_utf8_lossy(&out);
        assert!(
            err.contains(&format!("--resume: {name}: {message}")),
            "{err}"
        );
        assert_eq!(std::fs::read(d.join(name)).unwrap(), bytes);
    }
}

#[test]
fn a_failing_expect_exits_1_with_its_line_and_the_screen() {
    let dir = tempfile::tempdir().unwrap();
    let out = play(
        dir.path(),
        &script("failing.script"),
        &["--seats", "human:Ana,sim", "--condition", "evr"],
    )
    .code(1)
    .get_output()
    .stderr
    .clone();
    let err = String::from_utf8_lossy(&out);
    assert!(
        err.contains(
            "failing.script:4: expected \"a text that is never on the screen\" on the screen, which shows:"
        ),
        "{err}"
    );
    assert!(err.contains("the learner asks Ana: A or B?"), "{err}");
}

#[test]
fn a_malformed_script_exits_2_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("bad.script"), "save early.json\n\nkey Enter\njump\n").unwrap();
    let out = play(d, &d.join("bad.script"), &[])
        .code(2)
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8_lossy(&out);
    assert!(
        err.contains("bad.script:4: unknown directive 'jump'"),
        "{err}"
    );
    assert!(!d.join("early.json").exists(), "nothing ran");
}

#[test]
fn the_readme_shows_the_example_script_as_it_is() {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let example = std::fs::read_to_string(script("evr_human.script")).unwrap();
    assert!(readme.contains(&format!("```\n{example}```")));
}

#[test]
fn a_save_that_cannot_be_written_exits_2_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("s.script"), "key Enter\nsave no/such/dir/x.json\n").unwrap();
    let out = play(
        d,
        &d.join("s.script"),
        &["--seats", "sim,sim", "--rounds", "2"],
    )
    .code(2)
    .get_output()
    .stderr
    .clone();
    let err = String::from_utf8_lossy(&out);
    assert!(
        err.contains("s.script:2: no/such/dir/x.json: cannot write the save: "),
        "{err}"
    );
}

#[test]
fn expect_save_checks_a_field_of_a_save() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("s.script"),
        "save s.json\nexpect-save s.json /round 1\nexpect-save s.json /round 3\n",
    )
    .unwrap();
    let out = play(d, &d.join("s.script"), &["--seats", "human,sim"])
        .code(1)
        .get_output()
        .stderr
        .clone();
    let err = String::from_utf8_lossy(&out);
    assert!(
        err.contains("s.script:3: expected /round = 3 in s.json, found 1"),
        "{err}"
    );
}

#[test]
fn a_person_answers_probes_through_the_console_and_a_simulated_teacher_answers_its_own() {
    let dir = tempfile::tempdir().unwrap();
    let flags = [
        "--seats",
        "human:Ana,sim",
        "--condition",
        "tom2",
        "--rounds",
        "4",
        "--probes",
        "weights@handoff,ranking@every:2,prediction@end",
    ];
    play(dir.path(), &script("probes.script"), &flags).success();
    let save = json(&dir.path().join("probes.json"));
    let probed: Vec<&Value> = (save["history"].as_array().unwrap().iter())
        .filter(|e| e["event"] == "probed")
        .collect();
    // Ana: weights (round 1), ranking (2), prediction (end); T2: weights (3), ranking (4),
    // prediction (end).
    let seen: Vec<(u64, u64, &str, bool)> = (probed.iter())
        .map(|e| {
            let simulated = e["simulated"].as_bool().unwrap_or(false);
            let kind = e["answer"]["kind"].as_str().unwrap();
            (
                e["round"].as_u64().unwrap(),
                e["seat"].as_u64().unwrap(),
                kind,
                simulated,
            )
        })
        .collect();
    assert_eq!(
        seen,
        vec![
            (1, 0, "weights", false),
            (2, 0, "ranking", false),
            (3, 1, "weights", true),
            (4, 1, "ranking", true),
            (5, 0, "prediction", false),
            (5, 1, "prediction", true),
        ]
    );
    // The answers as the script typed them, through the probe's screen.
    assert_eq!(
        probed[0]["answer"]["weights"],
        serde_json::json!([0.5, 0.3, 0.3, 0.2, 0.1, -0.2, -0.4])
    );
    assert_eq!(probed[0]["response_ms"], 1800);
    assert_eq!(
        probed[1]["answer"]["ranks"],
        serde_json::json!([1, 2, 3, 4, 5, 7, 6])
    );
    let choices = &probed[4]["answer"]["choices"];
    assert_eq!(choices[0], serde_json::json!({"a": true, "confidence": 80}));
    assert_eq!(
        choices[1],
        serde_json::json!({"a": false, "confidence": 60})
    );
    // Scored against the learner, beside the learner's model of Ana.
    assert!(probed[0]["measured"]["emd"].as_f64().unwrap() > 0.0);
    assert!(probed[0]["modelled"]["emd"].as_f64().is_some());
    // `export --probes`: a row a probe, its scores at full precision, the pairs asked.
    let out = tomteach()
        .current_dir(dir.path())
        .args(["export", "probes.json", "--probes", "-"])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    let mut rows = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = rows.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(&header[..4], ["session", "scenario", "condition", "seed"]);
    let rows: Vec<csv::StringRecord> = rows.records().map(Result::unwrap).collect();
    assert_eq!(rows.len(), 6);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let first = &rows[0];
    assert_eq!(
        (
            &first[col("seat")],
            &first[col("seat_name")],
            &first[col("moment")]
        ),
        ("0", "Ana", "handoff")
    );
    assert_eq!(&first[col("answer")], "0.5;0.3;0.3;0.2;0.1;-0.2;-0.4");
    let emd: f64 = first[col("measured_emd")].parse().unwrap();
    assert_eq!(
        emd,
        probed[0]["measured"]["emd"].as_f64().unwrap(),
        "every bit"
    );
    assert_eq!(&first[col("player")], "human");
    assert_eq!(&first[col("measured_tau")], "");
    let prediction = &rows[4];
    assert_eq!(&prediction[col("answer")], "a:80;b:60;a:100");
    assert_eq!(prediction[col("pairs")].split(';').count(), 3);
    assert_eq!(&rows[5][col("player")], "simulated");
    // `inspect`: how many each seat answered, and the weights probes' means.
    let out = tomteach()
        .current_dir(dir.path())
        .args(["inspect", "probes.json"])
        .assert()
        .success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    let emd = probed[0]["measured"]["emd"].as_f64().unwrap();
    assert!(text.contains("probes answered per seat"), "{text}");
    assert!(
        text.contains(&format!("  1 Ana          3 · weights {emd:.4}; ")),
        "{text}"
    );
    tomteach()
        .current_dir(dir.path())
        .args(["export", "probes.json"])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--csv").and(predicates::str::contains("--probes")));
}

#[test]
fn a_probe_directive_with_no_probe_up_or_written_wrong_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.script");
    std::fs::write(&bad, "probe-weights 0.5,0.25\n").unwrap();
    play(dir.path(), &bad, &[])
        .code(2)
        .stderr(predicates::str::contains(
            "bad.script:1: probe-weights: each weight is a number from -1 to +1 in steps of 0.1",
        ));
    std::fs::write(&bad, "probe-prediction a:80,c:60\n").unwrap();
    play(dir.path(), &bad, &[])
        .code(2)
        .stderr(predicates::str::contains("each pair is a:C or b:C"));
    std::fs::write(&bad, "key Enter\nprobe-ranking 1,2,3\n").unwrap();
    play(dir.path(), &bad, &["--seats", "human:Ana,sim"])
        .code(1)
        .stderr(predicates::str::contains(
            "bad.script:2: probe-ranking: no ranking probe is on the screen",
        ));
    std::fs::write(&bad, "key Enter\nprobe-ranking 1,2,3\n").unwrap();
    play(
        dir.path(),
        &bad,
        &["--seats", "human:Ana,sim", "--probes", "ranking@handoff"],
    )
    .code(1)
    .stderr(predicates::str::contains(
        "probe-ranking: 3 values for 7, one per feature",
    ));
    tomteach()
        .args(["play", "x.script", "--probes", "weights@lunch"])
        .assert()
        .code(2)
        .stderr(predicates::prelude::PredicateBooleanExt::and(
            predicates::str::contains("--probes"),
            predicates::str::contains("'lunch' is not a moment"),
        ));
}
