//! Study mode over the wire: raw clients on a host's socket keep every byte they are sent
//! over a whole session and look, by walking each message's whole JSON tree (so a field
//! added later is covered too), for any value of another seat or of the learner that the
//! session held at some point (the client and the walker are in `tests/it/util/wire.rs`); and the
//! bytes each participant is sent per state change.

use crate::util::hosting;
use crate::util::wire;

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use tomteach::core::reduction::EmdPoints;
use tomteach::live::access::Access;
use tomteach::live::socket::Listening;
use tomteach::persist::store::Store;
use tomteach::sim::session::{Event, Reveal};
use tomteach::sim::{Condition, Session};
use tomteach::tui::args::{parse_seats, parse_statements, SessionArgs};
use wire::{assert_pending_is_own, assert_private, assert_probes_are_own, play_out, Held};

/// A study-mode host in this process; what it held is kept in `held`.
/// A host and what its session held at some point.
struct Running {
    host: hosting::Running,
    socket: PathBuf,
    held: Arc<Mutex<Held>>,
    /// The host's autosave: its history holds what no view does (the probes' answers and
    /// scores).
    save: PathBuf,
}

impl Running {
    fn end(self) -> Held {
        self.host.end();
        let mut held = std::mem::take(&mut *self.held.lock().unwrap());
        held.keep_session(&tomteach::persist::save::load(&self.save).unwrap().1);
        held
    }
}

fn host(dir: &Path, args: SessionArgs, reveal: Reveal) -> Running {
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    let socket = dir.join("pilot.sock");
    let save = dir.join("pilot.json");
    let store = Store::open(&save).unwrap();
    let listening = Listening::bind(&socket, &Access::owner_only()).unwrap();
    let held = Arc::new(Mutex::new(Held::default()));
    let kept = Arc::clone(&held);
    let host = hosting::Running::spawn(
        socket.clone(),
        move || {
            let session = Session::new(setup.config).unwrap();
            let options = hosting::options(false, None);
            let mut host = hosting::start(session, setup.scenario, Some(store), listening, options);
            host.reveal(reveal);
            host
        },
        move |host| kept.lock().unwrap().keep(host.view(), host.shown()),
    );
    Running {
        host,
        socket,
        held,
        save,
    }
}

fn args(dims: usize, rounds: usize) -> SessionArgs {
    SessionArgs {
        seats: Some(parse_seats("human:Ana,human:Ben,sim").unwrap()),
        condition: Some(Condition::Tom2),
        dims: Some(dims),
        particles: Some(400),
        rounds: Some(rounds),
        turns_per_seat: Some(1),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    }
}

#[test]
fn a_study_seat_is_sent_nothing_of_another_seat_or_the_learner() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), args(3, 6), Reveal::default());
    let seats = play_out(&run.socket, &["Ana", "Ben"], true, false, || ());
    let held = run.end();
    assert!(
        held.inbox.iter().any(|i| i.emd_before.is_some()),
        "no statement was scored"
    );
    for s in &seats {
        // The map was on screen, and so sent: its own model is there to be found.
        let last = s.last_screen().unwrap();
        assert!(last.view.map.models[s.seat].is_some(), "no map was sent");
        assert_private(s, &held, &["Ana", "Ben", "T3"], Reveal::default());
        assert!(
            assert_pending_is_own(s, &held) > 0,
            "seat {} was sent no step of its own",
            s.seat
        );
    }
}

#[test]
fn a_probe_is_sent_only_to_its_own_seat_and_nothing_of_another_seat_with_it() {
    let tmp = tempfile::tempdir().unwrap();
    let probes = "weights@handoff,ranking@every:2,prediction@end";
    let args = SessionArgs {
        probes: Some(probes.parse().unwrap()),
        ..args(3, 6)
    };
    let run = host(tmp.path(), args, Reveal::default());
    let seats = play_out(&run.socket, &["Ana", "Ben"], true, false, || ());
    let held = run.end();
    // Every probe's scores were held (from the history), so a leak of any would be caught.
    let scored = held
        .probes
        .iter()
        .filter(|e| matches!(e, Event::Probed { .. }));
    // T3 plays rounds 3 and 6: two hand-offs, every:2's ranking at 6, and the end.
    assert_eq!(scored.count(), 4 + 4 + 4, "Ana's, Ben's and T3's");
    for s in &seats {
        assert_private(s, &held, &["Ana", "Ben", "T3"], Reveal::default());
        // Every probe a seat was shown, whole or in a patch, was its own; it was shown some.
        let own = assert_probes_are_own(s);
        // Turns of one round over three seats: Ana plays 1 and 4, Ben 2 and 5 (a hand-off
        // probe each), every:2 probes the players of rounds 2, 4 and 6, and the end every
        // seat: four each.
        assert_eq!(own.len(), 4, "seat {}: {own:?}", s.seat);
    }
}

/// Under an adaptive statement policy the host decides at every hand-off and keeps its
/// reason (the model error it measured, the error after, the words): every message each
/// seat receives over a whole session is walked for them, another seat's and its own
/// alike, since they are the learner's state.
#[test]
fn a_study_seat_is_sent_no_statement_policys_reason() {
    for policy in ["threshold:0.3@2", "gain:0.001@2"] {
        let tmp = tempfile::tempdir().unwrap();
        let run = host(
            tmp.path(),
            SessionArgs {
                statements: Some(parse_statements(policy).unwrap()),
                ..args(3, 6)
            },
            Reveal::default(),
        );
        let seats = play_out(&run.socket, &["Ana", "Ben"], true, true, || ());
        let held = run.end();
        for me in 0..2 {
            assert!(
                (held.inbox.iter()).any(|i| i.seat == me && i.policy.is_some()),
                "{policy}: the host held no decision for seat {me}"
            );
        }
        for s in &seats {
            assert!(s.last_screen().unwrap().view.finished(), "{policy}");
            assert_private(s, &held, &["Ana", "Ben", "T3"], Reveal::default());
        }
    }
}

#[test]
fn what_study_mode_reveals_is_the_hosts_setting() {
    let tmp = tempfile::tempdir().unwrap();
    let reveal = Reveal {
        alignment: true,
        learner_state: true,
    };
    let run = host(tmp.path(), args(3, 4), reveal);
    let seats = play_out(&run.socket, &["Ana", "Ben"], false, true, || ());
    let held = run.end();
    let last = held.views.last().unwrap();
    for s in &seats {
        assert_private(s, &held, &["Ana", "Ben", "T3"], reveal);
        let screen = s.last_screen().unwrap();
        assert_eq!(screen.visible.reveal, reveal);
        // The team's alignment, every round of it, is shown.
        let sent: Vec<f64> = screen.view.metrics.iter().map(|m| m.alignment).collect();
        let held: Vec<f64> = last.metrics.iter().map(|m| m.alignment).collect();
        assert_eq!(sent, held);
        // No map was on screen, so none was sent.
        assert_eq!(screen.view.map, Default::default());
    }
}

/// Bytes per state change for each participant at d = 20: whole screens, and patches
/// (what changed since the last screen), each with the belief map off screen (the Turn
/// tab, what 80×24 shows first) and on screen. Taking patches with the map off screen,
/// no message is over 16 KB — the one that brings the seat its own teaching slate (96
/// candidates' 20 differences) included, its numbers at the precision shown — and no map
/// is sent.
#[test]
fn bytes_per_state_change_per_participant() {
    for (map, patches) in [(false, false), (true, false), (false, true), (true, true)] {
        let tmp = tempfile::tempdir().unwrap();
        let run = host(tmp.path(), args(20, 6), Reveal::default());
        let seats = play_out(&run.socket, &["Ana", "Ben"], map, patches, || ());
        run.end();
        for s in &seats {
            let sizes: Vec<usize> = s.screens().map(|l| l.len() + 1).collect();
            let max = sizes.iter().max().copied().unwrap_or(0);
            let total: usize = sizes.iter().sum();
            println!(
                "d=20, 6 rounds, map {}, {}: seat {} was sent {} screens, {} bytes, mean {} B, max {} B",
                if map { "shown" } else { "hidden" },
                if patches { "patches" } else { "whole screens" },
                s.seat,
                sizes.len(),
                total,
                total / sizes.len().max(1),
                max
            );
            assert!(s.last_screen().unwrap().view.finished());
            if map || !patches {
                continue;
            }
            let mut slates = 0;
            for line in s.screens() {
                assert!(
                    !line.contains("\"models\":[{"),
                    "a map was sent: {line:.200}"
                );
                assert!(line.len() <= 16 * 1024, "{} bytes: {line:.300}", line.len());
                slates += usize::from(line.contains("\"slate\""));
            }
            assert!(slates > 0, "no slate was sent");
        }
    }
}

#[test]
fn show_is_checked_and_named() {
    use crate::util::tomteach;
    use predicates::str::contains;
    tomteach()
        .args(["host", "--show", "alignment,beliefs"])
        .assert()
        .code(2)
        .stderr(contains("--show"))
        .stderr(contains(
            "unknown item \"beliefs\" (items: alignment, learner-state)",
        ));
    tomteach()
        .args(["host", "--clients", "demo", "--show", "alignment"])
        .assert()
        .code(2)
        .stderr(contains("--show: only with --clients study"));
    assert_eq!(
        Reveal::parse("learner-state"),
        Ok(Reveal {
            alignment: false,
            learner_state: true
        })
    );
    assert_eq!(Reveal::parse(""), Ok(Reveal::default()));
}
