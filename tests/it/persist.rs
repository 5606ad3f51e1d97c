//! Saves: bit-identical resumption, exact float round trips, the committed sample saves of
//! every format version, and the refusal of every kind of bad file with its exact message.

use std::path::{Path, PathBuf};

use tomteach::core::reduction::EmdPoints;
use tomteach::core::transport::EMD_SOLVER_VERSION;
use tomteach::persist::log::{self, EventLog};
use tomteach::persist::save::{self, SaveFile};
use tomteach::sim::scenario::Scenario;
use tomteach::sim::session::{Preference, RoundMetrics, SeatSpec, DEFAULT_HUMAN_RATIONALITY};
use tomteach::sim::{Condition, Event, Pending, Response, Session, SessionConfig};

use crate::util::decisions::agree;

fn config(condition: Condition, rounds: usize) -> SessionConfig {
    let mut c = SessionConfig {
        d: 5,
        particles: 200,
        rounds,
        emd_points: EmdPoints::Reduced(40),
        seats: vec![
            SeatSpec::human("Ana", Some(10.0)),
            SeatSpec::simulated("T2"),
            SeatSpec::simulated("T3"),
        ],
        seed: 11,
        ..SessionConfig::paper(condition)
    };
    c.statement.scoring_points = EmdPoints::Reduced(40);
    c
}

/// One step: simulated seats by their policy; the person answers B on odd rounds (so some
/// answers go against the target) and teaches the second candidate of the slate.
fn step(s: &mut Session) {
    let response = if s.awaits_simulated() {
        Response::Simulated
    } else {
        let preference = if s.round() % 2 == 1 {
            Preference::B
        } else {
            Preference::A
        };
        match s.pending() {
            Pending::Answer { .. } => Response::Answer {
                preference,
                response_ms: Some(700 + s.round() as u64),
            },
            Pending::Teach { slate, .. } => {
                let q = &slate[1.min(slate.len() - 1)];
                Response::Teach {
                    direction: q.direction.clone(),
                    origin: q.origin,
                    preference,
                    response_ms: Some(900),
                }
            }
            Pending::Finished | Pending::Hidden { .. } => unreachable!("not called once finished"),
        }
    };
    s.submit(response).unwrap();
}

fn play_to(s: &mut Session, round: usize) {
    while !s.is_finished() && s.round() < round {
        step(s);
    }
}

fn scenario(d: usize) -> Scenario {
    Scenario::abstract_features(d)
}

#[test]
fn playing_straight_and_through_a_save_give_identical_sessions() {
    let dir = tempfile::tempdir().unwrap();
    for condition in [
        Condition::Tom2,
        Condition::Evr,
        Condition::Mean,
        Condition::Ideal,
    ] {
        let t = 4;
        let mut straight = Session::new(config(condition, 2 * t)).unwrap();
        play_to(&mut straight, 2 * t + 1);
        assert!(straight.is_finished());

        let mut first = Session::new(config(condition, 2 * t)).unwrap();
        play_to(&mut first, t + 1);
        let path = dir.path().join(format!("{}.json", condition.name()));
        save::write(&path, &first, &scenario(5)).unwrap();
        drop(first);
        let (_, mut resumed) = save::load(&path).unwrap();
        play_to(&mut resumed, 2 * t + 1);

        assert_eq!(resumed.history(), straight.history(), "{condition}");
        assert_eq!(resumed.metrics(), straight.metrics(), "{condition}");
        assert_eq!(resumed.snapshot(), straight.snapshot(), "{condition}");
    }
}

#[test]
fn floats_survive_the_json_exactly() {
    let mut s = Session::new(config(Condition::Tom2, 6)).unwrap();
    play_to(&mut s, 4);
    let file = SaveFile::of(&s, &scenario(5));
    let json = serde_json::to_string(&file).unwrap();
    let back: SaveFile = serde_json::from_str(&json).unwrap();
    assert_eq!(back, file);
    let bits = |b: &tomteach::core::belief::Belief| -> Vec<u64> {
        b.particles().iter().map(|x| x.to_bits()).collect()
    };
    assert_eq!(bits(&back.state.learner), bits(&file.state.learner));
    // The documented layout: particles as a list of unit vectors.
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(v["format"], "tomteach-save");
    assert_eq!(v["version"], 1);
    assert_eq!(v["learner"]["particles"].as_array().unwrap().len(), 200);
    assert_eq!(v["learner"]["particles"][0].as_array().unwrap().len(), 5);
    assert_eq!(v["seats"][0]["name"], "Ana");
    assert!(v["seats"][0]["model"]["weights"].is_array());
}

#[test]
fn a_save_round_trips_byte_identically() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.json");
    let mut s = Session::new(config(Condition::Tom2, 8)).unwrap();
    play_to(&mut s, 4);
    let bytes = serde_json::to_vec(&SaveFile::of(&s, &scenario(5))).unwrap();
    save::write(&path, &s, &scenario(5)).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), bytes);
    let (file, resumed) = save::load(&path).unwrap();
    assert_eq!(serde_json::to_vec(&file).unwrap(), bytes);
    assert_eq!(
        serde_json::to_vec(&SaveFile::of(&resumed, &file.scenario)).unwrap(),
        bytes
    );
    // The generators' word positions are plain JSON numbers, read back through the
    // flattened state.
    let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
    assert!(v["generators"]["statement"]["word_pos"].as_u64().unwrap() > 0);
    assert!(v["seats"][0]["rng"]["word_pos"].is_u64());
}

#[test]
fn a_save_is_the_session_state_beside_a_header_so_no_field_is_left_out() {
    let mut s = Session::new(config(Condition::Mean, 6)).unwrap();
    play_to(&mut s, 3);
    let state = serde_json::to_string(&s.snapshot()).unwrap();
    let sc = serde_json::to_string(&scenario(5)).unwrap();
    let expected = format!(
        "{{\"format\":\"tomteach-save\",\"version\":1,\"saved_by\":\"{}\",\"scenario\":{sc},{}",
        env!("CARGO_PKG_VERSION"),
        &state[1..]
    );
    assert_eq!(
        serde_json::to_string(&SaveFile::of(&s, &scenario(5))).unwrap(),
        expected
    );
}

#[test]
fn rewriting_the_sample_save_keeps_every_field_and_adds_only_the_newer_defaults() {
    let path = saves_dir().join("v1-tom2-table.json");
    let mut original: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let (file, _) = save::load(&path).unwrap();
    let rewritten: serde_json::Value = serde_json::to_value(&file).unwrap();
    // The settings added to format version 1 after the sample was written, at their defaults.
    original["settings"]["statement"]["candidate_set"] = "tilted".into();
    original["settings"]["human_rationality"] = DEFAULT_HUMAN_RATIONALITY.into();
    // Every rejuvenation setting (the session's and each belief's) names the proposals the
    // sample was played with.
    mark_sequential_proposals(&mut original);
    assert_eq!(rewritten, original);
}

fn mark_sequential_proposals(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Object(map) => {
            if let Some(serde_json::Value::Object(r)) = map.get_mut("rejuvenation") {
                r.insert("proposals".into(), "sequential".into());
            }
            map.values_mut().for_each(mark_sequential_proposals);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(mark_sequential_proposals),
        _ => {}
    }
}

fn saves_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("saves")
}

#[test]
fn every_committed_sample_save_loads_and_plays_on() {
    let mut found = 0;
    for entry in std::fs::read_dir(saves_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        found += 1;
        let (file, mut session) =
            save::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(file.version <= save::VERSION);
        // The saved metrics are the session's own: a fresh session with the saved settings,
        // played by its simulated seats up to the saved round, recomputes them bit for bit
        // (every sample is saved where a person's turn begins) — under the solver version
        // that wrote them; under another, with the same decisions and every EMD within 1e-9
        // (issue 25).
        let recorded_by_today = file.state.settings.emd_solver == EMD_SOLVER_VERSION;
        let same = |recomputed: serde_json::Value, saved: serde_json::Value, what: &str| {
            if recorded_by_today {
                assert_eq!(recomputed, saved, "{}: {what}", path.display());
            } else if let Err(e) = agree(&saved, &recomputed, what, 1e-9) {
                panic!("{}: {e}", path.display());
            }
        };
        let mut fresh = Session::new(file.state.settings.clone()).unwrap();
        fresh.run_simulated().unwrap();
        assert_eq!(fresh.round(), file.state.round, "{}", path.display());
        assert!(!file.state.metrics.is_empty(), "{}", path.display());
        // A sample written before the metrics recorded their reduction offset (and statements
        // their reported model error) has neither: the replay is compared without them.
        let old = file.state.metrics.iter().all(|m| m.offset.is_none());
        let plain = |m: &RoundMetrics| RoundMetrics {
            offset: if old { None } else { m.offset },
            ..m.clone()
        };
        let recomputed: Vec<RoundMetrics> = fresh.metrics().iter().map(plain).collect();
        let json = |v| serde_json::to_value(v).unwrap();
        same(json(&recomputed), json(&file.state.metrics), "metrics");
        let replayed: Vec<Event> = fresh
            .history()
            .iter()
            .map(|e| match e {
                Event::RoundCompleted(m) => Event::RoundCompleted(plain(m)),
                Event::StatementSent {
                    round,
                    seat,
                    statement,
                    outcome,
                    model_emd_before,
                    model_emd_after,
                    ..
                } if old => Event::StatementSent {
                    round: *round,
                    seat: *seat,
                    statement: statement.clone(),
                    outcome: *outcome,
                    model_emd_before: *model_emd_before,
                    model_emd_after: *model_emd_after,
                    reported_emd_before: None,
                    reported_emd_after: None,
                    policy: None,
                },
                e => e.clone(),
            })
            .collect();
        same(
            serde_json::to_value(&replayed).unwrap(),
            serde_json::to_value(&file.state.history).unwrap(),
            "history",
        );
        assert_eq!(session.metrics(), file.state.metrics.as_slice());
        session.run_simulated().unwrap();
        while !session.is_finished() {
            step(&mut session);
        }
    }
    assert!(found >= 1, "no sample saves in saves/");
}

fn refused(name: &str, bytes: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, bytes).unwrap();
    let message = save::load(&path).unwrap_err().to_string();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        bytes,
        "a refused file is left alone"
    );
    message.replace(&dir.path().display().to_string(), "DIR")
}

#[test]
fn bad_files_are_refused_with_a_message_naming_the_file_and_the_problem() {
    let s = Session::new(config(Condition::Tom2, 4)).unwrap();
    let good = serde_json::to_string(&SaveFile::of(&s, &scenario(5))).unwrap();
    let value: serde_json::Value = serde_json::from_str(&good).unwrap();

    let truncated = &good.as_bytes()[..good.len() / 2];
    let msg = refused("cut.json", truncated);
    assert!(
        msg.starts_with("DIR/cut.json: truncated save: the JSON ends early (line 1, column "),
        "{msg}"
    );

    let corrupt = good.replacen("\"round\":", "\"round\":#", 1);
    let msg = refused("bad.json", corrupt.as_bytes());
    assert!(
        msg.starts_with("DIR/bad.json: corrupted save: invalid JSON at line 1, column "),
        "{msg}"
    );

    assert_eq!(
        refused("empty.json", b""),
        "DIR/empty.json: the file is empty, not a tomteach save"
    );
    assert_eq!(
        refused("list.json", b"[1, 2, 3]"),
        "DIR/list.json: not a tomteach save (not a JSON object)"
    );
    assert_eq!(
        refused("other.json", br#"{"name": "something else"}"#),
        "DIR/other.json: not a tomteach save (no \"format\": \"tomteach-save\" field)"
    );
    assert_eq!(
        refused("theirs.json", br#"{"format": "other-app", "version": 1}"#),
        "DIR/theirs.json: not a tomteach save (its format is \"other-app\", not \"tomteach-save\")"
    );

    let mut future = value.clone();
    future["version"] = 7.into();
    assert_eq!(
        refused("future.json", future.to_string().as_bytes()),
        "DIR/future.json: save format version 7 is newer than this tomteach reads (up to 1); use a newer tomteach"
    );

    let mut no_version = value.clone();
    no_version["version"] = "one".into();
    assert_eq!(
        refused("version.json", no_version.to_string().as_bytes()),
        "DIR/version.json: damaged save: \"version\" is not a positive integer"
    );

    let mut missing = value.clone();
    missing.as_object_mut().unwrap().remove("learner");
    let msg = refused("missing.json", missing.to_string().as_bytes());
    assert!(
        msg.starts_with("DIR/missing.json: damaged save: missing field `learner`"),
        "{msg}"
    );

    let mut short = value.clone();
    short["target"] = serde_json::json!([1.0, 0.0]);
    assert_eq!(
        refused("target.json", short.to_string().as_bytes()),
        "DIR/target.json: damaged save: the target is not a unit vector of 5 numbers"
    );

    let mut weights = value.clone();
    weights["learner"]["weights"] = serde_json::json!([1.0]);
    assert_eq!(
        refused("weights.json", weights.to_string().as_bytes()),
        "DIR/weights.json: damaged save: the learner has 200 particles but 1 weights"
    );

    let mut pending = value.clone();
    pending["pending"]["seat"] = 2.into();
    assert_eq!(
        refused("pending.json", pending.to_string().as_bytes()),
        "DIR/pending.json: damaged save: the pending step does not fit the round"
    );

    let mut history = value.clone();
    history["history"][1]["seat"] = 9.into();
    assert_eq!(
        refused("history.json", history.to_string().as_bytes()),
        "DIR/history.json: damaged save: event 2 of the history names no seat"
    );

    let mut step = value.clone();
    step["learner"]["step"] = (-1.0).into();
    assert_eq!(
        refused("step.json", step.to_string().as_bytes()),
        "DIR/step.json: damaged save: the learner has an invalid step size"
    );

    let mut particle = value;
    particle["seats"][1]["model"]["particles"][3] = serde_json::json!([2.0, 0.0, 0.0, 0.0, 0.0]);
    assert_eq!(
        refused("particle.json", particle.to_string().as_bytes()),
        "DIR/particle.json: damaged save: the model of seat 'T2' has a particle that is not a unit vector"
    );

    let missing = save::load(Path::new("/nonexistent/save.json")).unwrap_err();
    assert!(
        missing
            .to_string()
            .starts_with("/nonexistent/save.json: cannot read the save: "),
        "{missing}"
    );
}

#[test]
fn the_event_log_appends_one_event_a_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = log::log_path(&dir.path().join("s.json"));
    assert!(path.ends_with("s.events.jsonl"));
    let mut s = Session::new(config(Condition::Evr, 4)).unwrap();
    let names: Vec<String> = s.seats().iter().map(|t| t.spec.name.clone()).collect();
    let names: Vec<&str> = names.iter().map(String::as_str).collect();
    let mut log = EventLog::open(&path).unwrap();
    log.append(s.history(), &names).unwrap();
    let n = s.history().len();
    step(&mut s);
    log.append(&s.history()[n..], &names).unwrap();
    drop(log);
    assert_eq!(log::read(&path).unwrap(), s.history());
}

#[test]
fn each_event_log_line_names_its_seat_and_the_save_keeps_only_the_index() {
    let dir = tempfile::tempdir().unwrap();
    let save_path = dir.path().join("s.json");
    let mut s = Session::new(config(Condition::Tom2, 4)).unwrap();
    while !s.is_finished() {
        step(&mut s);
    }
    let scenario = Scenario::abstract_features(5);
    let mut store = tomteach::persist::store::Store::open(&save_path).unwrap();
    store.record(&s, &scenario, s.history()).unwrap();
    drop(store);
    let text = std::fs::read_to_string(log::log_path(&save_path)).unwrap();
    let mut named = 0;
    for (line, event) in text.lines().zip(s.history()) {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        match tomteach::sim::session::event_seat(event) {
            Some(seat) => {
                assert_eq!(
                    v["seat_name"].as_str(),
                    Some(s.seats()[seat].spec.name.as_str()),
                    "{line}"
                );
                named += 1;
            }
            None => assert!(v.get("seat_name").is_none(), "{line}"),
        }
    }
    assert!(named > 0, "no event named a seat:\n{text}");
    // The log reads back as the events; the save has no names beside its indices.
    assert_eq!(log::read(&log::log_path(&save_path)).unwrap(), s.history());
    let saved = std::fs::read_to_string(&save_path).unwrap();
    assert!(!saved.contains("seat_name"), "the save format changed");
}
