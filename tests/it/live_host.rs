//! A host on a temporary socket and its clients in this process: a whole two-person
//! session, privacy over every message, refusals, garbage, a dropped and rejoined seat,
//! take-over, and the host's end.

use crate::util::hosting::{self, Running};
use crate::util::{console_of, wait_for};

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use tomteach::core::reduction::{EmdMeter, EmdPoints};
use tomteach::live::access::Access;
use tomteach::live::conn::{Connection, Received};
use tomteach::live::host::HostOptions;
use tomteach::live::protocol::{Action, SeatScreen, ToClient, ToHost, Want, VERSION};
use tomteach::live::socket::Listening;
use tomteach::sim::session::{Given, Pending, Preference};
use tomteach::sim::{Condition, Session};
use tomteach::tui::args::{parse_seats, SessionArgs};

const WAIT: Duration = Duration::from_secs(60);

fn host(dir: &Path, seats: &str, condition: Condition, rounds: usize) -> Running {
    host_saved(dir, seats, condition, rounds, 1, None)
}

/// A host whose session is autosaved to `save` (resumed from it if it exists).
fn host_saved(
    dir: &Path,
    seats: &str,
    condition: Condition,
    rounds: usize,
    rounds_per_turn: usize,
    save: Option<PathBuf>,
) -> Running {
    let args = SessionArgs {
        seats: Some(parse_seats(seats).unwrap()),
        condition: Some(condition),
        particles: Some(300),
        rounds: Some(rounds),
        turns_per_seat: Some(rounds_per_turn),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    };
    host_with(dir, args, save, None)
}

/// A host of the session `args` describe (scoring statements on 50 points), autosaved to
/// `save` as [`host_saved`]'s, its full-belief EMDs reported to `meter`.
fn host_with(
    dir: &Path,
    args: SessionArgs,
    save: Option<PathBuf>,
    meter: Option<Arc<EmdMeter>>,
) -> Running {
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    let socket = dir.join("run").join("pilot.sock");
    let listening = Listening::bind(&socket, &Access::owner_only()).unwrap();
    let log = dir.join("host.jsonl");
    Running::spawn(
        socket,
        move || {
            let resumed = save
                .as_deref()
                .filter(|p| p.exists())
                .map(|p| tomteach::persist::save::load(p).unwrap().1);
            let fresh = resumed.is_none();
            let session = resumed
                .unwrap_or_else(|| Session::new_metered(setup.config, meter.clone()).unwrap());
            let store = save.as_deref().map(|p| {
                let mut st = tomteach::persist::store::Store::open(p).unwrap();
                if fresh {
                    st.record(&session, &setup.scenario, session.history())
                        .unwrap();
                }
                st
            });
            let options = HostOptions {
                // These clients answer no pings (the heartbeat has tests of its own).
                limits: tomteach::live::acceptor::Limits {
                    heartbeat: Duration::from_secs(3600),
                    ..tomteach::live::acceptor::Limits::default()
                },
                ..hosting::options(false, Some(log))
            };
            let mut host = hosting::start(session, setup.scenario, store, listening, options);
            host.relay_emd(meter);
            host
        },
        |_| {},
    )
}

/// One participant's terminal, recording every message it was sent.
struct Seat {
    conn: Connection,
    seat: usize,
    received: Vec<ToClient>,
    closed: bool,
}

impl Seat {
    fn join(socket: &Path, name: &str, take_over: bool) -> Seat {
        let mut conn = Connection::connect(socket).unwrap();
        conn.send(&ToHost::Hello {
            version: VERSION,
            want: Want::Seat {
                seat: name.into(),
                take_over,
            },
        })
        .unwrap();
        let mut s = Seat {
            conn,
            seat: usize::MAX,
            received: Vec::new(),
            closed: false,
        };
        s.read(Duration::from_secs(10));
        if let Some(ToClient::Welcome { seat, .. }) = s.received.first() {
            s.seat = *seat;
        }
        s
    }

    /// Reads what has arrived, waiting at most `wait` for the first message.
    fn read(&mut self, wait: Duration) {
        let mut wait = wait;
        while !self.closed {
            match self.conn.recv(wait).unwrap() {
                Received::Message(m) => self.received.push(m),
                Received::Nothing => return,
                Received::Closed => self.closed = true,
            }
            wait = Duration::from_millis(1);
        }
    }

    fn screen(&self) -> Option<&SeatScreen> {
        self.received.iter().rev().find_map(|m| match m {
            ToClient::Screen { screen } => Some(screen.as_ref()),
            _ => None,
        })
    }

    fn act(&mut self, action: Action) {
        self.conn.send(&ToHost::Act { action }).unwrap();
    }

    /// Plays this seat's step if its screen asks for one; whether it did.
    fn play(&mut self) -> bool {
        let Some(screen) = self.screen().cloned() else {
            return false;
        };
        if screen.view.current_seat() != Some(self.seat) {
            return false;
        }
        if screen.handoff {
            self.act(Action::Ready);
            return true;
        }
        let action = match &screen.view.pending {
            Pending::Answer { .. } => Action::Answer {
                preference: Preference::A,
                response_ms: Some(800),
                given: Given::default(),
            },
            Pending::Teach { .. } => Action::Pick {
                index: 0,
                preference: Preference::B,
                response_ms: Some(1200),
                given: Given::default(),
            },
            _ => return false,
        };
        self.act(action);
        true
    }
}

/// Everything `seat` received, checked against study-mode privacy: no other seat's
/// statements, model errors, answers or pending step.
fn assert_private(seat: &Seat, names: &[&str]) {
    let me = seat.seat;
    for m in &seat.received {
        let json = serde_json::to_string(m).unwrap();
        for (other, name) in names.iter().enumerate().filter(|(s, _)| *s != me) {
            assert!(
                !json.contains(&format!("{name} answered")),
                "seat {me} was sent {name}'s answer: {json}"
            );
            if let ToClient::Screen { screen } = m {
                let v = &screen.visible;
                assert!(v.inbox.iter().all(|i| i.seat == me), "{json}");
                assert_eq!(v.model_emd.get(other).copied().flatten(), None, "{json}");
                assert!(
                    v.metrics
                        .iter()
                        .chain(&screen.view.metrics)
                        .all(|r| r.model_emd[other].is_none()),
                    "{json}"
                );
                assert!(v
                    .flash
                    .as_ref()
                    .is_none_or(|f| f.seat.is_none_or(|s| s == me)));
                if screen.view.current_seat() == Some(other) {
                    assert_eq!(
                        screen.view.pending,
                        Pending::Hidden { seat: other },
                        "{json}"
                    );
                    assert!(!v.step);
                }
            }
        }
    }
}

#[test]
fn a_two_person_session_is_played_to_the_end_and_no_seat_sees_the_other() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,human:Ben,sim", Condition::Tom2, 6);
    let mut ana = Seat::join(&run.socket, "Ana", false);
    let mut ben = Seat::join(&run.socket, "Ben", false);
    assert!(matches!(ana.received[0], ToClient::Welcome { seat: 0, .. }));
    assert!(
        matches!(
            ben.received.first(),
            Some(ToClient::Welcome { seat: 1, .. })
        ),
        "{:?} closed {}",
        ben.received,
        ben.closed
    );
    let start = Instant::now();
    while !(ana.screen().is_some_and(|s| s.view.finished())
        && ben.screen().is_some_and(|s| s.view.finished()))
    {
        assert!(start.elapsed() < WAIT, "the session did not finish");
        let before = (ana.received.len(), ben.received.len());
        if ana.play() || ben.play() {
            // Wait for the host's answer to the action.
            while (ana.received.len(), ben.received.len()) == before {
                ana.read(Duration::from_millis(20));
                ben.read(Duration::from_millis(20));
                assert!(start.elapsed() < WAIT);
            }
        }
        ana.read(Duration::from_millis(20));
        ben.read(Duration::from_millis(20));
    }
    let refused = |s: &Seat| {
        s.received
            .iter()
            .any(|m| matches!(m, ToClient::Refused { .. }))
    };
    assert!(!refused(&ana) && !refused(&ben), "{:?}", ana.received);
    // Both taught: each saw its own answers' messages and statements.
    for s in [&ana, &ben] {
        let json = serde_json::to_string(&s.received).unwrap();
        let name = ["Ana", "Ben"][s.seat];
        assert!(json.contains(&format!("{name} answered")), "{json}");
        let last = s.screen().unwrap();
        assert!(!last.visible.inbox.is_empty(), "tom2 sends statements");
    }
    assert_private(&ana, &["Ana", "Ben", "T3"]);
    assert_private(&ben, &["Ana", "Ben", "T3"]);
    run.end();
    ana.read(Duration::from_secs(5));
    assert!(ana.closed);
    assert!(
        matches!(ana.received.last(), Some(ToClient::Ended { message }) if message.contains("ended")),
        "{:?}",
        ana.received.last()
    );
    let log = std::fs::read_to_string(tmp.path().join("host.jsonl")).unwrap();
    assert!(log.contains("\"event\":\"attached\""), "{log}");
    // The end is the record's last line, after every client's detach.
    let last = log.lines().last().unwrap_or_default();
    assert!(last.contains("\"event\":\"ended\""), "{log}");
}

#[test]
fn out_of_turn_actions_garbage_and_a_second_terminal_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,human:Ben", Condition::Tom2, 4);
    let mut ana = Seat::join(&run.socket, "Ana", false);
    let mut ben = Seat::join(&run.socket, "Ben", false);
    // Round 1 is Ana's: Ben may not act.
    ben.act(Action::Ready);
    ben.read(Duration::from_secs(10));
    assert!(
        ben.received
            .iter()
            .any(|m| matches!(m, ToClient::Refused { reason, code, .. }
                if reason.contains("Ana's") && code == "not_your_turn")),
        "{:?}",
        ben.received
    );
    assert!(!ben.closed, "a refused action keeps the seat");
    // Ana may not answer before confirming her card.
    ana.act(Action::Pick {
        index: 0,
        preference: Preference::A,
        response_ms: None,
        given: Given::default(),
    });
    ana.read(Duration::from_secs(10));
    assert!(ana.received.iter().any(|m| matches!(m,
        ToClient::Refused { code, action, .. }
            if code == "handoff_unread" && action.as_deref() == Some("pick"))));
    // A second terminal for Ana is told who holds the seat.
    let second = Seat::join(&run.socket, "Ana", false);
    match &second.received[..] {
        [ToClient::Refused { reason, code, .. }] => {
            assert_eq!(code, "seat_held");
            assert!(
                reason.contains("held by uid") && reason.contains("--take-over"),
                "{reason}"
            )
        }
        other => panic!("{other:?}"),
    }
    // Garbage, an oversized frame and a wrong version each get an error and a hang-up;
    // the others are untouched.
    for bytes in [
        b"\xff\xfe\x00garbage\n".to_vec(),
        vec![b'x'; (1 << 20) + 10],
        format!(
            "{{\"type\":\"hello\",\"version\":{},\"want\":{{\"kind\":\"list\"}}}}\n",
            VERSION + 1
        )
        .into_bytes(),
    ] {
        let mut c = Connection::connect(&run.socket).unwrap();
        let _ = c.stream().write_all(&bytes);
        let mut got = Vec::new();
        loop {
            match c.recv(Duration::from_secs(10)) {
                Ok(Received::Message(m)) => got.push(m),
                Ok(Received::Closed) | Err(_) => break,
                Ok(Received::Nothing) => panic!("no answer to garbage"),
            }
        }
        assert!(matches!(got[..], [ToClient::Error { .. }]), "{got:?}");
    }
    // Take-over replaces Ana's terminal; the old one is told.
    let mut taker = Seat::join(&run.socket, "1", true);
    assert!(matches!(
        taker.received[0],
        ToClient::Welcome { seat: 0, .. }
    ));
    ana.read(Duration::from_secs(10));
    assert!(ana.closed);
    assert!(
        matches!(ana.received.last(), Some(ToClient::Ended { message }) if message.contains("took over"))
    );
    // The new terminal carries on where the seat was.
    assert!(taker.play());
    taker.read(Duration::from_secs(10));
    assert!(taker.screen().is_some_and(|s| !s.handoff));
    ben.read(Duration::from_millis(50));
    assert!(!ben.closed);
    run.end();
}

#[test]
fn a_seat_dropped_mid_turn_waits_and_rejoins_where_it_was() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,human:Ben", Condition::Tom2, 4);
    let mut ana = Seat::join(&run.socket, "Ana", false);
    ana.act(Action::Ready);
    ana.read(Duration::from_secs(10));
    let before = ana.screen().unwrap().clone();
    assert!(!before.handoff);
    drop(ana);
    // The list shows the seat free again.
    let mut c = Connection::connect(&run.socket).unwrap();
    c.send(&ToHost::Hello {
        version: VERSION,
        want: Want::List,
    })
    .unwrap();
    let mut roster = None;
    let deadline = Instant::now() + WAIT;
    while roster.is_none() {
        assert!(Instant::now() < deadline);
        if let Received::Message(ToClient::Roster { seats, .. }) =
            c.recv(Duration::from_secs(1)).unwrap()
        {
            if seats[0].attached.is_none() {
                roster = Some(seats);
            } else {
                c = Connection::connect(&run.socket).unwrap();
                c.send(&ToHost::Hello {
                    version: VERSION,
                    want: Want::List,
                })
                .unwrap();
            }
        }
    }
    let mut again = Seat::join(&run.socket, "Ana", false);
    assert_eq!(
        again.screen(),
        Some(&before),
        "the screen is restored exactly"
    );
    assert!(again.play());
    again.read(Duration::from_secs(30));
    assert!(again.screen().unwrap().view.round > before.view.round);
    run.end();
}

use tomteach::tui::join::{JoinError, Joined};

#[test]
fn join_clients_draw_their_seat_with_the_consoles_panes() {
    use tomteach::tui::app::AppOptions;
    use tomteach::tui::keymap::Key;
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,human:Ben", Condition::Tom2, 4);
    let mut ana = Joined::attach(&run.socket, "Ana", false, AppOptions::default()).unwrap();
    let mut ben = Joined::attach(&run.socket, "Ben", false, AppOptions::default()).unwrap();
    // A refusal keeps the protocol's code, for a caller to tell one from another.
    for (seat, want) in [("Ana", "seat_held"), ("Zoe", "no_seat")] {
        match Joined::attach(&run.socket, seat, false, AppOptions::default()) {
            Err(JoinError::Refused { code, .. }) => assert_eq!(code.as_deref(), Some(want)),
            Err(e) => panic!("{seat}: refused otherwise: {e}"),
            Ok(_) => panic!("{seat}: attached"),
        }
    }
    let key = |j: &mut Joined, k: &str| j.key(Key::parse(k).unwrap().event()).unwrap();
    let s = wait_for(&mut ana, |s| s.contains("Next teacher: Ana"));
    assert!(s.contains("You see only your own turns"), "{s}");
    let s = wait_for(&mut ben, |s| s.contains("Ana is teaching round 1"));
    assert!(!s.contains("pick a query"), "{s}");
    key(&mut ana, "Enter");
    wait_for(&mut ana, |s| s.contains("pick a query"));
    // The experimenter's controls are not a participant's.
    key(&mut ben, "f");
    wait_for(&mut ben, |s| s.contains("only the experimenter"));
    key(&mut ana, "b");
    let s = wait_for(&mut ana, |s| s.contains("Ana answered B"));
    assert!(s.contains("round 2") || s.contains("Round 2"), "{s}");
    let s = wait_for(&mut ben, |s| s.contains("round 2"));
    assert!(
        !s.contains("Ana answered"),
        "Ben never sees Ana's answer:\n{s}"
    );
    run.end();
    let start = Instant::now();
    while ana.ended.is_none() {
        ana.receive(Duration::from_millis(20)).unwrap();
        assert!(start.elapsed() < WAIT);
    }
    assert!(
        ana.ended.as_deref().unwrap().contains("ended"),
        "{:?}",
        ana.ended
    );
}

#[test]
fn a_host_that_ends_saves_and_its_resumption_takes_the_seats_back() {
    let tmp = tempfile::tempdir().unwrap();
    let save = tmp.path().join("session-1.json");
    let run = host_saved(
        tmp.path(),
        "human:Ana,human:Ben",
        Condition::Tom2,
        4,
        1,
        Some(save.clone()),
    );
    let mut ana = Seat::join(&run.socket, "Ana", false);
    assert!(ana.play(), "the hand-off");
    ana.read(Duration::from_secs(10));
    assert!(ana.play(), "round 1");
    let start = Instant::now();
    while ana.screen().unwrap().view.round < 2 {
        ana.read(Duration::from_millis(50));
        assert!(start.elapsed() < WAIT);
    }
    let before = ana.screen().unwrap().clone();
    run.end();
    ana.read(Duration::from_secs(10));
    assert!(ana.closed);
    assert!(
        matches!(ana.received.last(), Some(ToClient::Ended { message }) if message.contains("saved"))
    );
    // Resumed: the same round, and Ana's screen as it was (her card confirmed again).
    let run = host_saved(
        tmp.path(),
        "human:Ana,human:Ben",
        Condition::Tom2,
        4,
        1,
        Some(save),
    );
    let again = Seat::join(&run.socket, "Ana", false);
    let screen = again.screen().unwrap().clone();
    assert_eq!(screen.view, before.view);
    assert_eq!(screen.visible.inbox, before.visible.inbox);
    // Round 2 is Ben's: he joins the resumed session and plays on.
    assert_eq!(screen.view.pending, Pending::Hidden { seat: 1 });
    let mut ben = Seat::join(&run.socket, "Ben", false);
    assert!(ben.play());
    ben.read(Duration::from_secs(10));
    assert!(ben.screen().is_some_and(|s| !s.handoff));
    run.end();
}

#[test]
fn a_script_plays_a_seat_against_a_running_host() {
    use tomteach::script::parse::parse;
    use tomteach::tui::app::AppOptions;
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,sim", Condition::Tom2, 4);
    let text = "expect \"Next teacher: Ana\"\nkey Enter\nexpect \"pick a query\"\nkey a\nexpect \"Ana answered A\"\nwait-turn\nexpect-round 3\nexpect \"Next teacher: Ana\"\nkey Enter\nkey b\nwait-round 5\nexpect \"The session is over\"\n";
    let script = parse(Path::new("ana.script"), text).unwrap();
    let mut joined = Joined::attach(&run.socket, "Ana", false, AppOptions::default()).unwrap();
    tomteach::script::run::play(&script, &mut joined).unwrap();
    let bad = parse(Path::new("bad.script"), "expect \"Ben answered\"\n").unwrap();
    let err = tomteach::script::run::play(&bad, &mut joined).unwrap_err();
    assert!(
        matches!(&err, tomteach::script::run::PlayError::NotShown { text, .. } if text == "Ben answered"),
        "{err}"
    );
    assert_eq!(err.code(), 1, "{err}");
    assert!(err.to_string().contains("bad.script:1"), "{err}");
    let save = parse(Path::new("s.script"), "save x.json\n").unwrap();
    assert_eq!(
        tomteach::script::run::play(&save, &mut joined)
            .unwrap_err()
            .code(),
        2
    );
    joined.leave();
    run.end();
}

#[test]
fn a_client_that_stops_reading_is_cut_off_and_slows_nobody() {
    let tmp = tempfile::tempdir().unwrap();
    let rounds = 400;
    let run = host_saved(
        tmp.path(),
        "human:Ana,human:Ben",
        Condition::Evr,
        rounds,
        rounds,
        None,
    );
    let mut ana = Seat::join(&run.socket, "Ana", false);
    // Ben attaches and never reads again.
    let mut ben = Connection::connect(&run.socket).unwrap();
    ben.send(&ToHost::Hello {
        version: VERSION,
        want: Want::Seat {
            seat: "Ben".into(),
            take_over: false,
        },
    })
    .unwrap();
    let start = Instant::now();
    let log = tmp.path().join("host.jsonl");
    let cut = || {
        std::fs::read_to_string(&log)
            .unwrap_or_default()
            .contains("fell too far behind")
    };
    while !cut() {
        assert!(
            start.elapsed() < WAIT * 2,
            "the stalled client was never cut off"
        );
        let before = ana.received.len();
        if ana.play() {
            while ana.received.len() == before {
                ana.read(Duration::from_millis(20));
                assert!(start.elapsed() < WAIT * 2);
            }
        }
        ana.read(Duration::from_millis(1));
        assert!(
            !ana.screen().unwrap().view.finished(),
            "Ben's queue never filled in {rounds} rounds"
        );
    }
    // Ana plays on; Ben's seat is free again.
    let round = ana.screen().unwrap().view.round;
    assert!(ana.play());
    while ana.screen().unwrap().view.round == round {
        ana.read(Duration::from_millis(20));
        assert!(start.elapsed() < WAIT * 2);
    }
    assert!(!ana.closed);
    let again = Seat::join(&run.socket, "Ben", false);
    assert!(
        matches!(again.received[0], ToClient::Welcome { seat: 1, .. }),
        "{:?}",
        again.received
    );
    run.end();
}

/// `w × h` of `widget`, as text.
fn render(widget: impl ratatui::widgets::Widget, w: u16, h: u16) -> String {
    let area = ratatui::layout::Rect::new(0, 0, w, h);
    let mut buf = ratatui::buffer::Buffer::empty(area);
    widget.render(area, &mut buf);
    let mut out = String::new();
    for y in 0..h {
        for x in 0..w {
            out.push_str(buf[(x, y)].symbol());
        }
        out.push('\n');
    }
    out
}

#[test]
fn a_participant_is_shown_only_a_participants_keys() {
    use tomteach::tui::app::AppOptions;
    use tomteach::tui::view;
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), "human:Ana,human:Ben", Condition::Tom2, 4);
    let mut ben = Joined::attach(&run.socket, "Ben", false, AppOptions::default()).unwrap();
    let s = wait_for(&mut ben, |s| s.contains("Ana is teaching round 1"));
    let bar = s.lines().last().unwrap().trim_end().to_string();
    insta::assert_snapshot!("participant_key_bar_80", bar);
    for experimenter in ["pause", "fill in", "pace", "step"] {
        assert!(!bar.contains(experimenter), "{bar}");
    }
    let help = render(view::help(&ben.app), 80, 24);
    insta::assert_snapshot!("participant_help_80x24", help);
    for experimenter in [
        "pause",
        "fill in",
        "1 … 9",
        "study / demo",
        "setup:",
        "faster",
    ] {
        assert!(!help.contains(experimenter), "{help}");
    }
    // The same session's help at the console lists them all.
    let console = render(view::help(&console_of(&ben.app)), 80, 24);
    for experimenter in [
        "pause",
        "fill in",
        "1 … 9",
        "study / demo",
        "setup:",
        "faster",
    ] {
        assert!(console.contains(experimenter), "{console}");
    }
    run.end();
}

#[test]
fn the_seat_waiting_on_a_full_belief_emd_hears_how_far_it_has_got() {
    let tmp = tempfile::tempdir().unwrap();
    // Whole beliefs of 1500 particles: each model error is an exact solve that takes a
    // moment, reported to the meter while it runs.
    let args = SessionArgs {
        seats: Some(parse_seats("human:Ana,human:Ben").unwrap()),
        condition: Some(Condition::Tom2),
        particles: Some(1500),
        rounds: Some(4),
        turns_per_seat: Some(1),
        emd_points: Some(EmdPoints::Full),
        ..SessionArgs::default()
    };
    let run = host_with(tmp.path(), args, None, Some(Arc::default()));
    let mut ana = Seat::join(&run.socket, "Ana", false);
    let mut ben = Seat::join(&run.socket, "Ben", false);
    assert!(ana.play(), "Ana confirms her hand-off");
    ana.read(WAIT);
    let mark = ana.received.len();
    assert!(ana.play(), "Ana answers");
    // Her answer's step: what came before its screen.
    let screen_after = |a: &Seat| {
        a.received[mark..]
            .iter()
            .any(|m| matches!(m, ToClient::Screen { .. }))
    };
    let deadline = Instant::now() + WAIT;
    while !screen_after(&ana) {
        assert!(Instant::now() < deadline, "no screen after the answer");
        ana.read(Duration::from_millis(100));
    }
    let before: Vec<&ToClient> = ana.received[mark..]
        .iter()
        .take_while(|m| !matches!(m, ToClient::Screen { .. }))
        .collect();
    let reports: Vec<_> = before
        .iter()
        .filter_map(|m| match m {
            ToClient::Progress { emd } => Some(*emd),
            _ => None,
        })
        .collect();
    let first = reports
        .first()
        .copied()
        .flatten()
        .expect("a report while it ran");
    assert!(first.sources > 0 && first.targets > 0, "{first:?}");
    assert!(first.estimate_s > 0.0, "{first:?}");
    assert_eq!(
        reports.last(),
        Some(&None),
        "the end of the run is reported too"
    );
    // Ben's terminal was not waiting on it, and hears nothing of it.
    ben.read(Duration::from_millis(200));
    assert!(
        !ben.received
            .iter()
            .any(|m| matches!(m, ToClient::Progress { .. })),
        "{:?}",
        ben.received
    );
    run.end();
}
