//! A host's connections over their life, in this process: a client that goes silent is
//! detached and its seat rejoined, the experimenter frees a seat, connections that never
//! say hello are dropped and capped (per uid and in all) while attached ones are not
//! counted, and watchers of a classroom session.

use crate::util::{alone, hosting};

use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tomteach::core::reduction::EmdPoints;
use tomteach::live::acceptor::Limits;
use tomteach::live::access::Access;
use tomteach::live::conn::{Connection, Received};
use tomteach::live::host::{Host, HostOptions};
use tomteach::live::protocol::{Action, ToClient, ToHost, Want, VERSION};
use tomteach::live::socket::Listening;
use tomteach::sim::session::Preference;
use tomteach::sim::{Condition, Session};
use tomteach::tui::args::{parse_seats, SessionArgs};

const WAIT: Duration = Duration::from_secs(30);

type Job = Box<dyn FnOnce(&mut Host) + Send>;

/// A host on its own thread; `jobs` run on it between pumps (the experimenter's keys).
struct Running {
    jobs: Sender<Option<Job>>,
    thread: Option<JoinHandle<()>>,
    socket: PathBuf,
    log: PathBuf,
}

impl Running {
    fn start(dir: &Path, demo: bool, limits: Limits, max_watchers: usize) -> Running {
        let args = SessionArgs {
            seats: Some(parse_seats("human:Ana,human:Ben").unwrap()),
            condition: Some(Condition::Evr),
            particles: Some(200),
            rounds: Some(4),
            emd_points: Some(EmdPoints::Reduced(50)),
            ..SessionArgs::default()
        };
        let setup = args.resolve().unwrap();
        let socket = dir.join("run").join("pilot.sock");
        let listening = Listening::bind(&socket, &Access::owner_only()).unwrap();
        let log = dir.join("host.jsonl");
        let (jobs, inbox) = channel::<Option<Job>>();
        let record = log.clone();
        let thread = std::thread::spawn(move || {
            let session = Session::new(setup.config).unwrap();
            let options = HostOptions {
                max_watchers,
                limits,
                ..hosting::options(demo, Some(record))
            };
            let mut host = hosting::start(session, setup.scenario, None, listening, options);
            while host.pump(Duration::from_millis(5)) {
                match inbox.try_recv() {
                    Ok(Some(job)) => job(&mut host),
                    Ok(None) => {
                        host.end("test over");
                    }
                    Err(_) => {}
                }
            }
        });
        Running {
            jobs,
            thread: Some(thread),
            socket,
            log,
        }
    }

    fn on_host(&self, job: impl FnOnce(&mut Host) + Send + 'static) {
        self.jobs.send(Some(Box::new(job))).unwrap();
    }

    fn record(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits until the host's record holds `what`.
    fn wait_record(&self, what: &str) -> String {
        let start = Instant::now();
        loop {
            let log = self.record();
            if log.contains(what) {
                return log;
            }
            assert!(start.elapsed() < WAIT, "no {what} in the record:\n{log}");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn end(mut self) {
        let _ = self.jobs.send(None);
        self.thread.take().unwrap().join().unwrap();
    }
}

/// A client that says hello (wanting `want`) and reads the first answer.
fn hello(socket: &Path, want: Want) -> (Connection, ToClient) {
    let mut conn = Connection::connect(socket).unwrap();
    conn.send(&ToHost::Hello {
        version: VERSION,
        want,
    })
    .unwrap();
    let first = next(&mut conn).expect("an answer to the hello");
    (conn, first)
}

fn seat(name: &str) -> Want {
    Want::Seat {
        seat: name.into(),
        take_over: false,
    }
}

/// The next message that is not a ping (`None`: the connection closed).
fn next(conn: &mut Connection) -> Option<ToClient> {
    let start = Instant::now();
    loop {
        match conn.recv(Duration::from_millis(100)).unwrap() {
            Received::Message(ToClient::Ping) => {}
            Received::Message(m) => return Some(m),
            Received::Closed => return None,
            Received::Nothing => assert!(start.elapsed() < WAIT, "the host said nothing"),
        }
    }
}

/// Reads until the host closes the connection; every message read, pings included.
fn until_closed(conn: &mut Connection) -> Vec<ToClient> {
    let start = Instant::now();
    let mut got = Vec::new();
    loop {
        match conn.recv(Duration::from_millis(100)).unwrap() {
            Received::Message(m) => got.push(m),
            Received::Closed => return got,
            Received::Nothing => assert!(start.elapsed() < WAIT, "never closed: {got:?}"),
        }
    }
}

fn threads() -> usize {
    std::fs::read_dir("/proc/self/task").map_or(0, |d| d.count())
}

#[test]
fn a_client_gone_silent_is_detached_and_its_seat_can_be_rejoined() {
    let tmp = tempfile::tempdir().unwrap();
    let limits = Limits {
        heartbeat: Duration::from_millis(1500),
        ..Limits::default()
    };
    let run = Running::start(tmp.path(), false, limits, 0);
    // Ana's terminal stops answering (a process stopped, a dropped Wi-Fi): it never
    // reads again and never closes.
    let (silent, first) = hello(&run.socket, seat("Ana"));
    assert!(
        matches!(first, ToClient::Welcome { seat: 0, .. }),
        "{first:?}"
    );
    // Ben's answers the pings.
    let (mut ben, first) = hello(&run.socket, seat("Ben"));
    assert!(
        matches!(first, ToClient::Welcome { seat: 1, .. }),
        "{first:?}"
    );
    let start = Instant::now();
    let mut pinged = 0;
    while start.elapsed() < Duration::from_millis(3500) {
        if let Received::Message(ToClient::Ping) = ben.recv(Duration::from_millis(50)).unwrap() {
            ben.send(&ToHost::Pong).unwrap();
            pinged += 1;
        }
    }
    assert!(pinged >= 2, "Ben was pinged {pinged} times");
    let log = run.wait_record(r#""event":"detached","seat":0,"seat_name":"Ana","why":"timed out""#);
    assert!(
        !log.contains(r#""seat":1,"seat_name":"Ben","why""#),
        "Ben answered: {log}"
    );
    // Ana's seat is free: she joins again without --take-over.
    let (_again, first) = hello(&run.socket, seat("Ana"));
    assert!(
        matches!(first, ToClient::Welcome { seat: 0, .. }),
        "{first:?}"
    );
    drop(silent);
    run.end();
}

#[test]
fn the_experimenter_frees_a_seat_and_its_terminal_is_told() {
    let tmp = tempfile::tempdir().unwrap();
    let run = Running::start(tmp.path(), false, Limits::default(), 0);
    let (mut ana, _) = hello(&run.socket, seat("Ana"));
    // A second terminal for Ana is refused while the first holds the seat.
    let (_, refused) = hello(&run.socket, seat("Ana"));
    assert!(matches!(refused, ToClient::Refused { .. }), "{refused:?}");
    run.on_host(|h| {
        assert!(h.free_seat(0));
        assert!(!h.free_seat(1), "nobody holds Ben's seat");
    });
    let got = until_closed(&mut ana);
    assert!(
        got.iter().any(
            |m| matches!(m, ToClient::Ended { message } if message.contains("experimenter freed"))
        ),
        "{got:?}"
    );
    run.wait_record(
        r#""event":"detached","seat":0,"seat_name":"Ana","why":"freed by the experimenter""#,
    );
    let (_again, first) = hello(&run.socket, seat("Ana"));
    assert!(
        matches!(first, ToClient::Welcome { seat: 0, .. }),
        "{first:?}"
    );
    run.end();
}

#[test]
fn connections_that_never_say_hello_are_capped_and_dropped() {
    // It counts the process's threads, which the tests beside it would change.
    if !alone("live_conn::connections_that_never_say_hello_are_capped_and_dropped") {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let limits = Limits {
        hello: Duration::from_millis(1500),
        unattached_per_uid: 4,
        unattached: 6,
        ..Limits::default()
    };
    let run = Running::start(tmp.path(), false, limits, 0);
    // Attached participants are not counted (a shared lab account is one uid for all).
    let (_ana, first) = hello(&run.socket, seat("Ana"));
    assert!(matches!(first, ToClient::Welcome { .. }), "{first:?}");
    let (_ben, first) = hello(&run.socket, seat("Ben"));
    assert!(matches!(first, ToClient::Welcome { .. }), "{first:?}");
    let before = threads();
    // Fifty connections that say nothing: four are taken, the rest refused at once.
    let mut idle: Vec<Connection> = (0..50)
        .map(|_| Connection::connect(&run.socket).unwrap())
        .collect();
    let mut refused = 0;
    let mut waiting = Vec::new();
    for mut c in idle.drain(..) {
        match c.recv(Duration::from_millis(200)).unwrap() {
            Received::Message(ToClient::Refused { reason, .. }) => {
                assert!(reason.contains("not joined yet"), "{reason}");
                refused += 1;
            }
            Received::Nothing => waiting.push(c),
            other => panic!("{other:?}"),
        }
    }
    assert_eq!((waiting.len(), refused), (4, 46));
    // Two threads for each connection taken, none for those refused.
    assert!(
        threads() <= before + 2 * 4,
        "{before} threads, then {}",
        threads()
    );
    let log = run.record();
    assert!(log.contains("too many connections of uid"), "{log}");
    // The ones that never said hello are told and dropped.
    for mut c in waiting {
        let got = until_closed(&mut c);
        assert!(
            got.iter()
                .any(|m| matches!(m, ToClient::Error { message } if message.contains("no hello"))),
            "{got:?}"
        );
    }
    run.wait_record(r#""event":"dropped","seat":null"#);
    assert!(run.record().contains("no hello within 1.5 s"));
    // Their places are free again.
    let (_, first) = hello(&run.socket, Want::List);
    assert!(matches!(first, ToClient::Roster { .. }), "{first:?}");
    run.end();
}

#[test]
fn watchers_see_a_classroom_session_and_a_study_refuses_them() {
    let tmp = tempfile::tempdir().unwrap();
    let run = Running::start(tmp.path(), true, Limits::default(), 2);
    let (mut ana, _) = hello(&run.socket, seat("Ana"));
    let mut watchers = Vec::new();
    for _ in 0..2 {
        let (mut w, first) = hello(&run.socket, Want::Watch);
        assert!(
            matches!(&first, ToClient::Watching { session, .. } if session == "pilot"),
            "{first:?}"
        );
        let Some(ToClient::Screen { screen }) = next(&mut w) else {
            panic!("no screen for the watcher");
        };
        assert!(
            screen.visible.viewer.is_none(),
            "a watcher sees what a demo client sees"
        );
        assert!(!screen.handoff);
        watchers.push(w);
    }
    let (_, third) = hello(&run.socket, Want::Watch);
    assert!(
        matches!(&third, ToClient::Refused { reason, .. } if reason.contains("2 watchers")),
        "{third:?}"
    );
    // A watcher cannot act, and stays.
    watchers[0]
        .send(&ToHost::Act {
            action: Action::Ready,
        })
        .unwrap();
    let got = next(&mut watchers[0]);
    assert!(
        matches!(&got, Some(ToClient::Refused { reason, .. }) if reason.contains("watcher")),
        "{got:?}"
    );
    // Watchers are no participants: the roster has the two seats, Ana's attached.
    let (_, roster) = hello(&run.socket, Want::List);
    let ToClient::Roster { seats, .. } = roster else {
        panic!("{roster:?}");
    };
    assert_eq!(seats.len(), 2);
    assert!(seats[0].attached.is_some() && seats[1].attached.is_none());
    // Ana's answer reaches the watchers.
    for action in [
        Action::Ready,
        Action::Answer {
            preference: Preference::A,
            response_ms: Some(500),
            given: Default::default(),
        },
    ] {
        ana.send(&ToHost::Act { action }).unwrap();
    }
    let start = Instant::now();
    let mut seen = false;
    while !seen {
        assert!(start.elapsed() < WAIT);
        if let Some(ToClient::Screen { screen }) = next(&mut watchers[1]) {
            seen = screen.view.round > 1;
        }
    }
    run.on_host(|h| assert_eq!(h.watchers(), 2));
    run.end();

    let tmp = tempfile::tempdir().unwrap();
    let run = Running::start(tmp.path(), false, Limits::default(), 64);
    let (_, first) = hello(&run.socket, Want::Watch);
    assert!(
        matches!(&first, ToClient::Refused { reason, .. } if reason.contains("--clients demo")),
        "{first:?}"
    );
    run.end();
}
