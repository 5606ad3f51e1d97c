//! A study-mode participant's terminal (`tomteach join`, drawn at 80×24 by the console's
//! panes from what the host sent): it speaks the participant's language, offers none of
//! the experimenter's controls, says how to see differences that do not fit, and says
//! why its seat plays itself or waits when the experimenter filled it or paused play.

use crate::util::{console_of, hosting, screen, wait_for, WAIT};

use std::path::{Path, PathBuf};
use std::sync::mpsc::{channel, Sender};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use tomteach::core::reduction::EmdPoints;
use tomteach::live::access::Access;
use tomteach::live::host::Host;
use tomteach::live::socket::Listening;
use tomteach::sim::session::SeatKind;
use tomteach::sim::{Condition, Session};
use tomteach::tui::app::{AppOptions, Tab};
use tomteach::tui::args::{parse_seats, SessionArgs};
use tomteach::tui::join::Joined;
use tomteach::tui::keymap::Key;

type Job = Box<dyn FnOnce(&mut Host) + Send>;

/// A host in a thread of its own, which runs what it is sent between its pumps.
struct Running {
    jobs: Option<Sender<Job>>,
    thread: Option<JoinHandle<()>>,
    socket: PathBuf,
}

impl Running {
    fn on_host(&self, job: impl FnOnce(&mut Host) + Send + 'static) {
        self.jobs.as_ref().unwrap().send(Box::new(job)).unwrap();
    }

    fn end(mut self) {
        self.on_host(|h| {
            h.end("test over");
        });
        self.jobs = None;
        self.thread.take().unwrap().join().unwrap();
    }
}

fn host(dir: &Path, args: SessionArgs, demo: bool) -> Running {
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    let socket = dir.join("pilot.sock");
    let listening = Listening::bind(&socket, &Access::owner_only()).unwrap();
    let (jobs, inbox) = channel::<Job>();
    let thread = std::thread::spawn(move || {
        let session = Session::new(setup.config).unwrap();
        let options = hosting::options(demo, None);
        let mut host = hosting::start(session, setup.scenario, None, listening, options);
        while host.pump(Duration::from_millis(5)) {
            while let Ok(job) = inbox.try_recv() {
                job(&mut host);
            }
        }
    });
    Running {
        jobs: Some(jobs),
        thread: Some(thread),
        socket,
    }
}

fn key(j: &mut Joined, k: &str) {
    j.key(Key::parse(k).unwrap().event()).unwrap();
}

/// A researcher's words and the experimenter's controls, none of which a study-mode
/// participant's screen may show.
pub const JARGON: [&str; 16] = [
    "counterfactual",
    "eigenvector",
    "particle pair",
    "Model error",
    "model error",
    "EMD",
    "x̄·x*",
    "x*",
    "β",
    "silence",
    "PCA",
    "tom2",
    "study mode",
    "switch seat",
    "Press S",
    "new session",
];

fn assert_plain(screen: &str, what: &str) {
    for word in JARGON {
        assert!(!screen.contains(word), "{what}: {word:?} on\n{screen}");
    }
}

fn args(seats: &str, rounds: usize) -> SessionArgs {
    SessionArgs {
        seats: Some(parse_seats(seats).unwrap()),
        condition: Some(Condition::Tom2),
        particles: Some(300),
        rounds: Some(rounds),
        turns_per_seat: Some(1),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    }
}

#[test]
fn a_participants_screens_speak_the_participants_language() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), args("human:Ana,human:Ben", 4), false);
    let mut ana = Joined::attach(&run.socket, "Ana", false, AppOptions::default()).unwrap();
    let mut ben = Joined::attach(&run.socket, "Ben", false, AppOptions::default()).unwrap();
    let mut screens = Vec::new();
    screens.push(wait_for(&mut ana, |s| s.contains("Next teacher: Ana")));
    screens.push(wait_for(&mut ben, |s| {
        s.contains("Ana is teaching round 1")
    }));
    key(&mut ana, "Enter");
    screens.push(wait_for(&mut ana, |s| s.contains("pick a query")));
    key(&mut ana, "e");
    screens.push(wait_for(&mut ana, |s| s.contains("compose your own")));
    key(&mut ana, "Esc");
    key(&mut ana, "?");
    screens.push(screen(&ana.app, 80, 24));
    key(&mut ana, "Esc");
    key(&mut ana, "b");
    screens.push(wait_for(&mut ana, |s| s.contains("Ana answered B")));
    // Ben's turn, with the learner's statement in his inbox; then every tab of his.
    screens.push(wait_for(&mut ben, |s| s.contains("Next teacher: Ben")));
    key(&mut ben, "Enter");
    screens.push(wait_for(&mut ben, |s| s.contains("pick a query")));
    for tab in [Tab::Inbox, Tab::Task, Tab::Map] {
        key(&mut ben, "Tab");
        assert_eq!(ben.app.ui().tab, tab);
        screens.push(wait_for(&mut ben, |_| true));
    }
    key(&mut ben, "Tab");
    key(&mut ben, "a");
    screens.push(wait_for(&mut ben, |s| s.contains("Ben answered A")));
    // Play to the end.
    let start = Instant::now();
    while !ana.app.view().finished() || !ben.app.view().finished() {
        assert!(start.elapsed() < WAIT);
        for j in [&mut ana, &mut ben] {
            j.receive(Duration::from_millis(20)).unwrap();
            if j.app.view().current_seat() == Some(j.seat) {
                key(j, "Enter");
                key(j, "a");
            }
        }
    }
    screens.push(wait_for(&mut ana, |s| s.contains("The session is over")));
    for (i, s) in screens.iter().enumerate() {
        assert_plain(s, &format!("screen {i}"));
        // By default (no --show) neither the learner's alignment nor how it took an answer.
        for hidden in [
            "How close the learner",
            "learner's belief",
            "learner is split",
        ] {
            assert!(!s.contains(hidden), "screen {i}: {hidden:?} on\n{s}");
        }
    }
    let inbox = &screens[8];
    assert!(
        inbox.contains("The learner already prefers") || inbox.contains("nothing new"),
        "{inbox}"
    );
    assert!(screens.last().unwrap().contains("Thank you for teaching"));
    // The experimenter's console, drawing the same session, keeps the precise terms.
    let console = screen(&console_of(&ben.app), 80, 24);
    assert!(console.contains("Model error (EMD)"), "{console}");
    assert!(console.contains("switch seat"), "{console}");
    run.end();
}

#[test]
fn at_twenty_features_the_hidden_differences_are_counted_and_how_to_see_them_said() {
    let tmp = tempfile::tempdir().unwrap();
    let mut a = args("human:Ana,sim", 2);
    a.dims = Some(20);
    a.particles = Some(400);
    let run = host(tmp.path(), a, false);
    let mut ana = Joined::attach(&run.socket, "Ana", false, AppOptions::default()).unwrap();
    wait_for(&mut ana, |s| s.contains("Next teacher: Ana"));
    key(&mut ana, "Enter");
    let s = wait_for(&mut ana, |s| s.contains("pick a query"));
    assert_plain(&s, "d = 20");
    assert!(
        s.contains("11 of 20 hidden; a taller window shows all"),
        "the count and how to see the rest:\n{s}"
    );
    run.end();
}

#[test]
fn a_participant_is_told_when_the_experimenter_fills_their_seat_or_pauses() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), args("human:Ana,human:Ben,sim", 6), false);
    let mut ana = Joined::attach(&run.socket, "Ana", false, AppOptions::default()).unwrap();
    wait_for(&mut ana, |s| s.contains("Next teacher: Ana"));
    run.on_host(|h| h.toggle_pause());
    run.on_host(|h| h.set_seat_kind(0, SeatKind::Simulated));
    let s = wait_for(&mut ana, |s| s.contains("handed your seat"));
    let said: String = (s.lines())
        .map(|l| l.split('│').nth(1).unwrap_or("").trim())
        .collect::<Vec<_>>()
        .join(" ");
    assert!(
        said.contains("The experimenter has handed your seat to a simulated teacher"),
        "{s}"
    );
    assert!(s.contains("Paused by the experimenter"), "{s}");
    assert!(!s.contains("computing") && !s.contains("thinking"), "{s}");
    // Resumed, the simulated teacher plays Ana's turn and the session goes on.
    run.on_host(|h| h.toggle_pause());
    let s = wait_for(&mut ana, |s| !s.contains("Paused by the experimenter"));
    assert_plain(&s, "a filled seat");
    run.end();
}

/// Issue 21: a participant is not told how their answer compared with the target; the
/// experimenter's screen (the host's message) still says it, and so does a demo client's.
#[test]
fn a_participant_is_not_told_their_answer_went_against_the_target() {
    for demo in [false, true] {
        let tmp = tempfile::tempdir().unwrap();
        // Ben's turn waits for him: the message about Ana's answer stays.
        let run = host(tmp.path(), args("human:Ana,human:Ben", 4), demo);
        let mut ana = Joined::attach(&run.socket, "Ana", false, AppOptions::default()).unwrap();
        wait_for(&mut ana, |s| s.contains("Next teacher: Ana"));
        key(&mut ana, "Enter");
        wait_for(&mut ana, |s| s.contains("pick a query"));
        // The slate faces the target on side A: preferring B goes against it.
        key(&mut ana, "b");
        let s = wait_for(&mut ana, |s| s.contains("Ana answered B"));
        let (tx, rx) = channel();
        run.on_host(move |h| {
            let _ = tx.send(h.shown().flash.as_ref().map(|f| f.text.clone()));
        });
        let told = rx.recv_timeout(WAIT).unwrap().unwrap_or_default();
        assert!(told.contains("against the target (recorded)"), "{told}");
        let flat: String = s.split_whitespace().collect::<Vec<_>>().join(" ");
        assert_eq!(
            flat.contains("against the target"),
            demo,
            "demo {demo}:\n{s}"
        );
        run.end();
    }
}
