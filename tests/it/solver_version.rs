//! Issue 25: a save records the version of the EMD solver that computed it
//! (`settings.emd_solver`), written only when it is not version 1, the solver of every save
//! written before the field, so those saves read and write as before. A save from another
//! solver resumes with every decision the same and every EMD within 1e-9; the resumed
//! session goes on with today's solver and its saves say so.

use std::path::{Path, PathBuf};

use serde_json::Value;
use tomteach::core::reduction::EmdPoints;
use tomteach::core::statement::StatementPolicy;
use tomteach::core::transport::{TransportSolver, EMD_SOLVER_VERSION};
use tomteach::persist::save::{self, SaveFile};
use tomteach::sim::scenario::Scenario;
use tomteach::sim::session::{Preference, SeatSpec, UNRECORDED_EMD_SOLVER};
use tomteach::sim::{Condition, Pending, Response, Session, SessionConfig};

use crate::util::decisions::agree;

fn config(condition: Condition) -> SessionConfig {
    let mut c = SessionConfig {
        d: 5,
        particles: 200,
        rounds: 12,
        emd_points: EmdPoints::Reduced(40),
        seats: vec![
            SeatSpec::simulated("T1"),
            SeatSpec::simulated("T2"),
            SeatSpec::simulated("T3"),
        ],
        seed: 5,
        ..SessionConfig::paper(condition)
    };
    c.statement.scoring_points = EmdPoints::Reduced(40);
    c
}

/// One step: simulated seats by their policy, a person answering A and teaching the first
/// query of the slate.
fn step(s: &mut Session) {
    let response = if s.awaits_simulated() {
        Response::Simulated
    } else {
        match s.pending() {
            Pending::Answer { .. } => Response::Answer {
                preference: Preference::A,
                response_ms: Some(800),
            },
            Pending::Teach { slate, .. } => Response::Teach {
                direction: slate[0].direction.clone(),
                origin: slate[0].origin,
                preference: Preference::A,
                response_ms: Some(900),
            },
            Pending::Finished | Pending::Hidden { .. } => unreachable!("not called once finished"),
        }
    };
    s.submit(response).unwrap();
}

fn finish(s: &mut Session) -> Value {
    while !s.is_finished() {
        step(s);
    }
    serde_json::to_value(s.snapshot()).unwrap()
}

fn saves_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("saves")
}

/// A save's JSON with `settings.emd_solver` set to `version`.
fn tagged(save: &[u8], version: u32) -> Vec<u8> {
    let mut value: Value = serde_json::from_slice(save).unwrap();
    value["settings"]["emd_solver"] = version.into();
    serde_json::to_vec(&value).unwrap()
}

#[test]
fn the_solver_version_is_written_only_when_it_is_not_the_first() {
    // Today's solver is not the one of the saves before the field: it is written.
    assert_ne!(EMD_SOLVER_VERSION, UNRECORDED_EMD_SOLVER);
    let session = Session::new(config(Condition::Tom2)).unwrap();
    let json =
        serde_json::to_string(&SaveFile::of(&session, &Scenario::abstract_features(5))).unwrap();
    assert!(
        json.contains(&format!("\"emd_solver\":{EMD_SOLVER_VERSION}")),
        "{json}"
    );
    // Version 1 is not written; another is, and read back.
    let mut first = config(Condition::Tom2);
    first.emd_solver = UNRECORDED_EMD_SOLVER;
    assert!(!serde_json::to_string(&first)
        .unwrap()
        .contains("emd_solver"));
    let mut other = config(Condition::Tom2);
    other.emd_solver = 7;
    let text = serde_json::to_string(&other).unwrap();
    assert!(text.ends_with(",\"emd_solver\":7}"), "{text}");
    let back: SessionConfig = serde_json::from_str(&text).unwrap();
    assert_eq!(back, other);
    // Every sample save reads as version 1, and writes its settings without the field
    // (what else it writes anew, such as settings added since with their defaults, is as
    // before this field).
    for entry in std::fs::read_dir(saves_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let bytes = std::fs::read(&path).unwrap();
        let file: SaveFile = serde_json::from_slice(&bytes).unwrap();
        assert_eq!(file.state.settings.emd_solver, UNRECORDED_EMD_SOLVER);
        let written = serde_json::to_string(&file).unwrap();
        assert!(!written.contains("emd_solver"), "{}", path.display());
    }
}

/// A session played up to round 6 by another solver — one whose every EMD differs from
/// today's in its last bits, as the next solver's may (here today's, its results perturbed
/// by ±1e-12) — and saved with an older version number, resumes under today's solver with
/// every decision the same as a session played by today's solver throughout, and every EMD
/// within 1e-9.
#[test]
fn a_save_from_an_older_solver_resumes_with_the_same_decisions() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = Scenario::abstract_features(5);
    // `gain:0` withholds a repeated mean statement, whose errors before and after tie to
    // the bit in the older solver's values as in today's.
    for (condition, policy) in [
        (Condition::Tom2, None),
        (Condition::Mean, None),
        (Condition::Mean, Some("gain:0@3")),
    ] {
        let config = || {
            let mut c = config(condition);
            if let Some(p) = policy {
                c.set_policy(p.parse::<StatementPolicy>().unwrap());
            }
            c
        };
        let straight = finish(&mut Session::new(config()).unwrap());
        for stream in [1, 2] {
            let older = TransportSolver::new().with_perturbed_results(1e-12, stream);
            let mut session = Session::new_with_solver(config(), None, older).unwrap();
            while session.round() <= 6 {
                step(&mut session);
            }
            let path = dir
                .path()
                .join(format!("{condition:?}-{}-{stream}.json", policy.is_some()));
            let mut file = SaveFile::of(&session, &scenario);
            file.state.settings.emd_solver = 0;
            std::fs::write(&path, serde_json::to_vec(&file).unwrap()).unwrap();

            let (loaded, mut resumed) = save::load(&path).unwrap();
            assert_eq!(loaded.state.settings.emd_solver, 0);
            // The resumed session goes on with today's solver, and its saves say so.
            assert_eq!(resumed.config().emd_solver, EMD_SOLVER_VERSION);
            let again = serde_json::to_string(&SaveFile::of(&resumed, &scenario)).unwrap();
            assert!(again.contains(&format!("\"emd_solver\":{EMD_SOLVER_VERSION}")));
            let resumed = finish(&mut resumed);
            // The older solver's EMDs are in the history up to round 6: the same decisions,
            // the EMDs within 1e-9 (they differ by about 1e-12 here).
            if let Err(e) = agree(&straight, &resumed, "save", 1e-9) {
                panic!("{condition:?} {policy:?} stream {stream}: {e}");
            }
            assert_ne!(
                straight, resumed,
                "the older solver's EMDs differ in their bits"
            );
        }
    }
}

/// The sample saves (version 1, no field) tagged with an older version load and resume as
/// they do untagged: today's solver plays on from the same state, to the same bits.
#[test]
fn the_sample_saves_tagged_with_an_older_solver_resume_as_untagged() {
    let dir = tempfile::tempdir().unwrap();
    let mut found = 0;
    for entry in std::fs::read_dir(saves_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        found += 1;
        let bytes = std::fs::read(&path).unwrap();
        let older = dir.path().join("older.json");
        std::fs::write(&older, tagged(&bytes, 0)).unwrap();
        let (_, mut plain) = save::load(&path).unwrap();
        let (file, mut tagged) = save::load(&older).unwrap();
        assert_eq!(file.state.settings.emd_solver, 0);
        assert_eq!(
            finish(&mut plain),
            finish(&mut tagged),
            "{}",
            path.display()
        );
    }
    assert!(found >= 1, "no sample saves in saves/");
}

/// A record with its settings' solver version taken out (it is the one difference the
/// solver's version makes to a record by design), and that version.
fn without_version(mut record: Value) -> (Value, Option<u64>) {
    let version = record["settings"]
        .as_object_mut()
        .and_then(|c| c.remove("emd_solver"))
        .and_then(|v| v.as_u64());
    (record, version)
}

/// The sample save (version 1) played to its end by each older solver, recorded before the
/// next version: `(version, record)`, this file's `finish` of the loaded save.
const FINISHED_BY: [(u32, &str); 3] = [
    (1, include_str!("fixtures/v1-tom2-table-finished.json")),
    (2, include_str!("fixtures/v2-tom2-table-finished.json")),
    (3, include_str!("fixtures/v3-tom2-table-finished.json")),
];

/// A seeded ToM-2 session (this file's `config`) played from the start by each older solver.
const PLAYED_BY: [(u32, &str); 3] = [
    (1, include_str!("fixtures/v1-tom2-played.json")),
    (2, include_str!("fixtures/v2-tom2-played.json")),
    (3, include_str!("fixtures/v3-tom2-played.json")),
];

/// The oldest version whose EMDs in these sessions (40 points a belief) are today's to the
/// bit: version 4 starts an assignment from a coarse problem only from 100 points (the unit
/// tests of `transport/assignment.rs` compare it with version 3's start where it does).
const SAME_BITS_SINCE: u32 = 3;

/// The sample save, written under solver version 1, resumed under today's solver and played
/// to its end takes every decision each older version took and reports every EMD within
/// 1e-9 of that version's (`FINISHED_BY`).
#[test]
fn the_sample_save_plays_on_under_todays_solver_as_under_every_older_one() {
    let (file, mut resumed) = save::load(&saves_dir().join("v1-tom2-table.json")).unwrap();
    assert_eq!(file.state.settings.emd_solver, UNRECORDED_EMD_SOLVER);
    let (played, version) = without_version(finish(&mut resumed));
    assert_eq!(version, Some(u64::from(EMD_SOLVER_VERSION)));
    for (old, text) in FINISHED_BY {
        assert!(old < EMD_SOLVER_VERSION);
        let (recorded, written) = without_version(serde_json::from_str(text).unwrap());
        let expected = (old != UNRECORDED_EMD_SOLVER).then_some(u64::from(old));
        assert_eq!(
            written, expected,
            "version 1 is not written, the others are"
        );
        if let Err(e) = agree(&recorded, &played, "finished", 1e-9) {
            panic!("against version {old}: {e}");
        }
    }
}

/// A ToM-2 session played from the start by today's solver takes every decision each older
/// version took, and every EMD is within 1e-9 of that version's (`PLAYED_BY`); before
/// [`SAME_BITS_SINCE`] some reported model errors and floors differ in their last bits
/// (version 2 pairs off the points their two reductions share, version 3 may transpose their
/// assignment), from it on none does.
#[test]
fn a_session_played_by_todays_solver_decides_as_every_older_one() {
    let (played, _) = without_version(finish(&mut Session::new(config(Condition::Tom2)).unwrap()));
    for (old, text) in PLAYED_BY {
        let (recorded, _) = without_version(serde_json::from_str(text).unwrap());
        if let Err(e) = agree(&recorded, &played, "played", 1e-9) {
            panic!("against version {old}: {e}");
        }
        if old < SAME_BITS_SINCE {
            assert_ne!(
                recorded, played,
                "version {old}'s EMDs differ in their last bits"
            );
        } else {
            assert_eq!(recorded, played, "version {old}'s EMDs are today's");
        }
    }
}
