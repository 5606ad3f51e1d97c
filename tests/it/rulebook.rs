//! The session's rulebook (`Session::act`): random intents from random actors never change
//! a session they are refused by and never break its invariants; and, through an
//! in-process host, the rules a pilot found missing: a double-pressed answer key answers
//! one query only, scoring a composed query is a preview that is never refused, and an
//! answer after a reconnect is timed from the query's first showing.

use crate::util::hosting;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use tomteach::core::reduction::EmdPoints;
use tomteach::live::access::Access;
use tomteach::live::conn::{Connection, Received};
use tomteach::live::protocol::{ToClient, ToHost, Want, VERSION};
use tomteach::live::socket::Listening;
use tomteach::sim::session::{
    Acted, Actor, Event, Given, Intent, Preference, Refusal, SeatKind, SeatSpec,
};
use tomteach::sim::{Condition, Pending, Session, SessionConfig};
use tomteach::tui::app::AppOptions;
use tomteach::tui::args::{parse_seats, SessionArgs};
use tomteach::tui::join::Joined;

fn small(condition: Condition) -> SessionConfig {
    let mut ana = SeatSpec::human("Ana", Some(8.0));
    ana.tie = 0.1;
    let mut c = SessionConfig {
        d: 3,
        particles: 60,
        rounds: 5,
        rounds_per_turn: 2,
        budget: 1,
        emd_points: EmdPoints::Reduced(20),
        seats: vec![
            ana,
            SeatSpec::human("Ben", Some(8.0)),
            SeatSpec::simulated("T3"),
        ],
        ..SessionConfig::paper(condition)
    };
    c.statement.scoring_points = EmdPoints::Reduced(20);
    c
}

/// One random intent, made concrete against the session as it stands.
#[derive(Debug, Clone)]
struct Draw {
    actor: usize,
    kind: usize,
    preference: usize,
    index: usize,
    round: i64,
    direction: Vec<f64>,
    seat: usize,
    simulated: bool,
}

fn draw() -> impl Strategy<Value = Draw> {
    (
        0usize..5,
        0usize..7,
        0usize..4,
        0usize..12,
        -2i64..2,
        prop::collection::vec(prop_oneof![Just(0.0), -1.0f64..1.0], 2..5),
        0usize..4,
        any::<bool>(),
    )
        .prop_map(
            |(actor, kind, preference, index, round, direction, seat, simulated)| Draw {
                actor,
                kind,
                preference,
                index,
                round,
                direction,
                seat,
                simulated,
            },
        )
}

fn concrete(d: &Draw, session: &Session) -> (Actor, Intent) {
    // Seat 3 does not exist: a terminal cannot name it, but the rulebook must hold.
    let actor = match d.actor {
        0 => Actor::Experimenter,
        s => Actor::Seat(s - 1),
    };
    let preference = [
        Preference::A,
        Preference::B,
        Preference::CantTell,
        Preference::AboutEqual,
    ][d.preference];
    // -2: no round named; else the round on screen, or one off it.
    let given = Given {
        round: (d.round > -2).then(|| (session.round() as i64 + d.round).max(0) as usize),
        after_reconnect: false,
    };
    let response_ms = Some(100);
    let intent = match d.kind {
        0 => Intent::Ready,
        1 => Intent::Answer {
            preference,
            response_ms,
            given,
        },
        2 => Intent::Pick {
            index: d.index,
            preference,
            response_ms,
            given,
        },
        3 => Intent::Compose {
            direction: d.direction.clone(),
            preference,
            response_ms,
            given,
        },
        4 => Intent::Score {
            direction: d.direction.clone(),
        },
        5 => Intent::Simulate,
        _ => Intent::SetSeatKind {
            seat: d.seat,
            kind: if d.simulated {
                SeatKind::Simulated
            } else {
                SeatKind::Human
            },
        },
    };
    (actor, intent)
}

/// The session's whole state: its save (every generator included) and the hand-off reads.
fn state(s: &Session) -> String {
    let ready: Vec<bool> = (0..s.seats().len()).map(|i| s.handoff_read(i)).collect();
    format!(
        "{}\n{ready:?}",
        serde_json::to_string(&s.snapshot()).unwrap()
    )
}

fn check_invariants(s: &Session) {
    let c = s.config();
    assert!((1..=c.rounds + 1).contains(&s.round()));
    assert_eq!(
        s.metrics().len(),
        s.round(),
        "one metric per completed round"
    );
    let answered = s
        .history()
        .iter()
        .filter(|e| matches!(e, Event::Answered { .. }))
        .count();
    assert_eq!(answered, s.round() - 1, "one answer per completed round");
    match s.pending() {
        Pending::Finished => assert_eq!(s.round(), c.rounds + 1),
        p => assert_eq!(p.seat(), Some(s.seat_of_round(s.round()))),
    }
    if c.condition.statements().is_some() {
        for m in &s.metrics()[1..] {
            let expected = if c.turn_order().starts_turn(m.round) {
                c.budget
            } else {
                0
            };
            assert_eq!(m.statements_sent + m.statements_withheld, expected);
        }
    }
    assert!(Session::restore(s.snapshot()).is_ok(), "the state restores");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn a_refusal_changes_nothing_and_an_accepted_intent_keeps_the_invariants(
        tom2 in any::<bool>(),
        draws in prop::collection::vec(draw(), 1..40),
    ) {
        let condition = if tom2 { Condition::Tom2 } else { Condition::Evr };
        let mut session = Session::new(small(condition)).unwrap();
        for d in &draws {
            let (actor, intent) = concrete(d, &session);
            let before = state(&session);
            match session.act(actor, intent.clone()) {
                Err(refusal) => {
                    prop_assert!(!matches!(refusal, Refusal::Failed(_)), "{refusal}");
                    prop_assert!(Refusal::CODES.contains(&refusal.code()));
                    prop_assert_eq!(&state(&session), &before, "{:?} {:?}: {}", actor, intent, refusal);
                }
                Ok(Acted::Scored { .. }) => {
                    prop_assert_eq!(&state(&session), &before, "a preview changes nothing");
                }
                Ok(Acted::Events(_)) => check_invariants(&session),
            }
        }
    }
}

#[test]
fn the_rules_of_a_turn_are_the_sessions() {
    let mut s = Session::new(small(Condition::Evr)).unwrap();
    let answer = |round| Intent::Answer {
        preference: Preference::A,
        response_ms: Some(10),
        given: Given::round(round),
    };
    // Ben out of turn, Ana before her card, a simulated step on a person's.
    let refused = |s: &mut Session, actor, intent| s.act(actor, intent).unwrap_err().code();
    assert_eq!(refused(&mut s, Actor::Seat(1), answer(1)), "not_your_turn");
    assert_eq!(refused(&mut s, Actor::Seat(0), answer(1)), "handoff_unread");
    assert_eq!(
        refused(&mut s, Actor::Seat(0), Intent::Simulate),
        "experimenter_only"
    );
    assert_eq!(
        refused(&mut s, Actor::Experimenter, Intent::Simulate),
        "persons_step"
    );
    s.act(Actor::Seat(0), Intent::Ready).unwrap();
    s.act(Actor::Seat(0), answer(1)).unwrap();
    // The same key again, typed for round 1: stale, whoever's round 2 is.
    let stale = s.act(Actor::Seat(0), answer(1)).unwrap_err();
    assert_eq!(
        stale,
        Refusal::Stale {
            typed_for: 1,
            now: 2
        }
    );
    // "About equal" needs the seat's tie band: Ana has one, Ben has none.
    let ana_tie = Intent::Answer {
        preference: Preference::AboutEqual,
        response_ms: None,
        given: Given::round(2),
    };
    assert!(s.act(Actor::Seat(0), ana_tie).is_ok());
    let mut s2 = Session::new(SessionConfig {
        rounds_per_turn: 1,
        ..small(Condition::Evr)
    })
    .unwrap();
    s2.act(Actor::Experimenter, answer(1)).unwrap();
    let tie = Intent::Answer {
        preference: Preference::AboutEqual,
        response_ms: None,
        given: Given::round(2),
    };
    assert_eq!(refused(&mut s2, Actor::Experimenter, tie), "no_tie_band");
    // A preview is never out of turn.
    let mut t = Session::new(small(Condition::Tom2)).unwrap();
    let scored = t
        .act(
            Actor::Seat(1),
            Intent::Score {
                direction: vec![1.0, 0.0, 0.0],
            },
        )
        .unwrap();
    assert!(matches!(
        scored,
        Acted::Scored {
            seat: 1,
            removed_mass: Some(_),
            ..
        }
    ));
}

// ---- through an in-process host ----

const WAIT: Duration = Duration::from_secs(60);

/// A host whose session is autosaved to `save` and its record kept in `log`.
struct Running {
    host: hosting::Running,
    socket: PathBuf,
    save: PathBuf,
    log: PathBuf,
}

impl Running {
    fn end(self) -> Session {
        self.host.end();
        tomteach::persist::save::load(&self.save).unwrap().1
    }
}

/// A host of `seats` playing `condition`, autosaved, `K` rounds a turn.
fn host(dir: &Path, seats: &str, condition: Condition, rounds_per_turn: usize) -> Running {
    let args = SessionArgs {
        seats: Some(parse_seats(seats).unwrap()),
        condition: Some(condition),
        particles: Some(300),
        rounds: Some(6),
        turns_per_seat: Some(rounds_per_turn),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    };
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    let socket = dir.join("run").join("pilot.sock");
    let listening = Listening::bind(&socket, &Access::owner_only()).unwrap();
    let (save, log) = (dir.join("session.json"), dir.join("host.jsonl"));
    let (save2, log2) = (save.clone(), log.clone());
    let host = hosting::Running::spawn(
        socket.clone(),
        move || {
            let session = Session::new(setup.config).unwrap();
            let mut store = tomteach::persist::store::Store::open(&save2).unwrap();
            store
                .record(&session, &setup.scenario, session.history())
                .unwrap();
            let options = hosting::options(false, Some(log2));
            hosting::start(session, setup.scenario, Some(store), listening, options)
        },
        |_| {},
    );
    Running {
        host,
        socket,
        save,
        log,
    }
}

fn key(c: char) -> KeyEvent {
    KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE)
}

fn code(k: KeyCode) -> KeyEvent {
    KeyEvent::new(k, KeyModifiers::NONE)
}

/// Lets `joined` take what the host sends until `done`.
fn until(joined: &mut Joined, what: &str, done: impl Fn(&Joined) -> bool) {
    let start = Instant::now();
    while !done(joined) {
        joined.receive(Duration::from_millis(20)).unwrap();
        assert!(start.elapsed() < WAIT, "never came: {what}");
    }
}

fn answers(session: &Session) -> Vec<(usize, Option<u64>, bool)> {
    session
        .history()
        .iter()
        .filter_map(|e| match e {
            Event::Answered {
                round,
                response_ms,
                after_reconnect,
                ..
            } => Some((*round, *response_ms, *after_reconnect)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_double_pressed_answer_key_answers_one_query_and_the_next_waits_for_a_fresh_key() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,sim", Condition::Evr, 3);
    let mut ana = Joined::attach(&run.socket, "Ana", false, AppOptions::default()).unwrap();
    ana.key(code(KeyCode::Enter)).unwrap();
    until(&mut ana, "the query", |j| {
        j.app.ui().screen == tomteach::tui::app::Screen::Session
    });
    ana.tick(700);
    // Both presses before anything comes back from the host.
    ana.key(key('a')).unwrap();
    ana.key(key('a')).unwrap();
    until(&mut ana, "round 2 and the key dropped", |j| {
        j.app.view().round == 2 && j.app.link().dropped == 1 && j.app.link().busy == 0
    });
    let flash = ana
        .app
        .shown()
        .flash
        .clone()
        .map(|f| f.text)
        .unwrap_or_default();
    assert!(
        flash.contains("1 answer key typed while the last answer was being computed dropped"),
        "{flash}"
    );
    // Nothing more is answered until a fresh key.
    let start = Instant::now();
    while start.elapsed() < Duration::from_millis(600) {
        ana.receive(Duration::from_millis(20)).unwrap();
    }
    assert_eq!(ana.app.view().round, 2);
    assert_eq!(ana.app.link().busy, 0, "the terminal waits on nothing");
    ana.tick(300);
    ana.key(key('b')).unwrap();
    until(&mut ana, "round 3", |j| j.app.view().round == 3);
    ana.leave();
    let session = run.end();
    let got = answers(&session);
    assert_eq!(got.len(), 2, "{got:?}");
    assert_eq!(got[0].0, 1);
    assert!(got[0].1.unwrap() >= 700, "{got:?}");
    assert_eq!(got[1].0, 2);
    assert!(got[1].1.unwrap() >= 300, "a fresh key's own time: {got:?}");
}

#[test]
fn scoring_a_burst_of_edits_is_never_refused_and_shows_the_querys_own_value() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,sim", Condition::Tom2, 2);
    let mut ana = Joined::attach(&run.socket, "Ana", false, AppOptions::default()).unwrap();
    ana.key(code(KeyCode::Enter)).unwrap();
    until(&mut ana, "the slate", |j| {
        j.app.ui().screen == tomteach::tui::app::Screen::Session
    });
    ana.key(key('e')).unwrap();
    // A burst: every key before any reply.
    for _ in 0..6 {
        ana.key(code(KeyCode::Right)).unwrap();
    }
    ana.key(code(KeyCode::Down)).unwrap();
    for _ in 0..4 {
        ana.key(code(KeyCode::Left)).unwrap();
    }
    until(&mut ana, "every score", |j| j.app.link().busy == 0);
    let compose = ana.app.ui().compose.clone().expect("still composing");
    let predicted = compose.predicted.expect("the value of the query on screen");
    assert!((0.0..=1.0).contains(&predicted));
    let flash = ana
        .app
        .shown()
        .flash
        .clone()
        .map(|f| f.text)
        .unwrap_or_default();
    assert!(!flash.contains("still being computed"), "{flash}");
    ana.leave();
    let log = std::fs::read_to_string(&run.log).unwrap();
    run.end();
    assert!(!log.contains("\"refused\""), "nothing refused:\n{log}");
}

fn raw_join(socket: &Path) -> Connection {
    let mut conn = Connection::connect(socket).unwrap();
    conn.send(&ToHost::Hello {
        version: VERSION,
        want: Want::Seat {
            seat: "Ana".into(),
            take_over: false,
        },
    })
    .unwrap();
    conn
}

/// Reads until a screen satisfies `done`.
fn screen_until(
    conn: &mut Connection,
    done: impl Fn(&tomteach::live::protocol::SeatScreen) -> bool,
) {
    let start = Instant::now();
    loop {
        if let Received::Message(ToClient::Screen { screen }) =
            conn.recv(Duration::from_millis(50)).unwrap()
        {
            if done(&screen) {
                return;
            }
        }
        assert!(start.elapsed() < WAIT, "no such screen");
    }
}

#[test]
fn an_answer_after_a_reconnect_is_timed_from_the_querys_first_showing_and_marked() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,sim", Condition::Evr, 3);
    let answer = |round| ToHost::Act {
        action: Intent::Answer {
            preference: Preference::A,
            response_ms: Some(5),
            // A terminal cannot claim a reconnect.
            given: Given {
                round: Some(round),
                after_reconnect: round == 1,
            },
        },
    };
    let mut conn = raw_join(&run.socket);
    screen_until(&mut conn, |s| s.handoff);
    conn.send(&ToHost::Act {
        action: Intent::Ready,
    })
    .unwrap();
    screen_until(&mut conn, |s| !s.handoff);
    // Round 1 without a reconnect: the terminal's time, unmarked.
    conn.send(&answer(1)).unwrap();
    screen_until(&mut conn, |s| s.view.round == 2);
    std::thread::sleep(Duration::from_millis(400));
    // The connection drops mid-query; the new terminal's clock starts again.
    drop(conn);
    std::thread::sleep(Duration::from_millis(100));
    let mut conn = raw_join(&run.socket);
    screen_until(&mut conn, |s| s.view.round == 2 && !s.handoff);
    conn.send(&answer(2)).unwrap();
    screen_until(&mut conn, |s| s.view.round == 3);
    let _ = conn.send(&ToHost::Bye);
    let save = run.save.clone();
    let session = run.end();
    let got = answers(&session);
    assert_eq!(got[0], (1, Some(5), false), "{got:?}");
    assert_eq!(got[1].0, 2);
    assert!(got[1].1.unwrap() >= 500, "since the first showing: {got:?}");
    assert!(got[1].2, "marked: {got:?}");
    // The mark is written only where it is true.
    let text = std::fs::read_to_string(save).unwrap();
    assert_eq!(text.matches("\"after_reconnect\":true").count(), 1);
    assert!(!text.contains("\"after_reconnect\":false"));
}

#[test]
fn a_client_of_version_1_is_told_the_version_the_host_speaks() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,sim", Condition::Evr, 1);
    let mut conn = Connection::connect(&run.socket).unwrap();
    conn.send(&ToHost::Hello {
        version: 1,
        want: Want::List,
    })
    .unwrap();
    match conn.recv(WAIT).unwrap() {
        Received::Message(ToClient::Error { message }) => {
            assert_eq!(message, "protocol version 1; this host speaks 2")
        }
        other => panic!("{other:?}"),
    }
    run.end();
}
