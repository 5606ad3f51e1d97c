//! Every key counts, and a session that cannot go on says so: the console's state machine
//! and main loop driven headless (real key events, a `TestBackend`, scripted input), with
//! a worker that can be made to fail.

use std::time::{Duration, Instant};

use crate::util::text;
use ratatui::backend::TestBackend;
use ratatui::Terminal;

use tomteach::core::reduction::EmdPoints;
use tomteach::persist::save;
use tomteach::persist::store::Store;
use tomteach::sim::session::{Event as SessionEvent, Intent, Pending, Session};
use tomteach::sim::Condition;
use tomteach::tui::app::{App, Msg};
use tomteach::tui::args::{parse_seats, ConsoleSetup, SessionArgs};
use tomteach::tui::driver::{run, Event as LoopEvent, Events};
use tomteach::tui::keymap::Key;
use tomteach::tui::worker::{execute, Command, LiveSession, Reply, SessionView, Worker};
use tomteach::tui::{settle, Console, Ending};

fn setup(seats: &str) -> ConsoleSetup {
    let args = SessionArgs {
        seats: Some(parse_seats(seats).unwrap()),
        condition: Some(Condition::Tom2),
        particles: Some(300),
        rounds: Some(8),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    };
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    setup
}

/// An app and a worker running `run` for each command, autosaved to `save` if given.
fn console<F>(seats: &str, save: Option<&std::path::Path>, run: F) -> (App, Worker)
where
    F: FnMut(&mut LiveSession, Command) -> Reply + Send + 'static,
{
    let setup = setup(seats);
    let session = Session::new(setup.config.clone()).unwrap();
    let mut store = save.map(|p| Store::open(p).unwrap());
    if let Some(st) = store.as_mut() {
        st.record(&session, &setup.scenario, session.history())
            .unwrap();
    }
    let app = App::new(
        setup.scenario.clone(),
        setup.config.clone(),
        SessionView::of(&session),
        setup.options,
    );
    let held = LiveSession {
        session,
        scenario: setup.scenario,
        store,
    };
    (app, Worker::spawn_with(held, run))
}

fn press(app: &mut App, name: &str) {
    app.handle(Msg::Key(Key::parse(name).unwrap().event()));
}

/// Sends the app's commands; returns how many.
fn send(app: &mut App, worker: &mut Worker) -> usize {
    let commands = app.take_commands();
    let n = commands.len();
    for c in commands {
        worker.send(c);
    }
    n
}

/// Feeds every reply of the commands in flight to the app (not the commands that follow).
fn answer(app: &mut App, worker: &mut Worker) {
    for r in worker.wait_idle() {
        app.handle(Msg::Worker(r));
    }
}

#[test]
fn keys_typed_while_an_answer_computes_are_applied_in_order_but_not_an_answer_key() {
    let (mut app, mut w) = console("human:Ana,sim,sim,sim", None, execute);
    press(&mut app, "Enter");
    press(&mut app, "a");
    assert_eq!(send(&mut app, &mut w), 1, "the answer is sent");
    // While round 1's answer computes: compose round 2's query, move the first feature
    // three steps, and press an answer key (a double press of round 1's).
    for k in ["e", "Right", "Right", "Right", "a"] {
        press(&mut app, k);
    }
    assert_eq!(app.typeahead(), 5, "the keys wait for the step");
    assert!(app
        .shown()
        .flash
        .as_ref()
        .is_none_or(|f| !f.text.contains("still computing")));
    answer(&mut app, &mut w);
    assert_eq!(app.view().round, 2);
    assert_eq!(app.typeahead(), 0, "every key was applied");
    let Pending::Teach { slate, .. } = &app.view().pending else {
        panic!("round 2 is Ana's to teach: {:?}", app.view().pending);
    };
    let start = (slate[0].direction[0] * 10.0).round() / 10.0;
    let c = app.ui().compose.as_ref().expect("composing");
    let expected = (((start + 0.3) * 10.0).round() / 10.0).clamp(-1.0, 1.0);
    assert!((c.values[0] - expected).abs() < 1e-9, "{:?}", c.values);
    settle(&mut app, &mut w);
    // The answer key was typed while round 1's answer was computing: it was round 1's, and
    // is dropped; round 2's query waits for a fresh key.
    assert_eq!(app.view().round, 2, "no answer nobody gave");
    assert_eq!(app.link().dropped, 1);
    assert!(app.ui().compose.is_some(), "the composed query stays");
    press(&mut app, "a");
    settle(&mut app, &mut w);
    assert_eq!(app.view().round, 3, "a fresh key answers");
    assert_eq!(app.link().dropped, 0);
}

#[test]
fn a_burst_of_compose_keys_moves_the_feature_by_every_key() {
    let (mut app, mut w) = console("human:Ana,sim,sim,sim", None, execute);
    press(&mut app, "Enter");
    press(&mut app, "e");
    settle(&mut app, &mut w);
    for _ in 0..20 {
        press(&mut app, "Left");
    }
    // Eight Right arrive before any predicted value is back.
    for _ in 0..8 {
        press(&mut app, "Right");
    }
    let c = app.ui().compose.as_ref().unwrap();
    assert!((c.values[0] - -0.2).abs() < 1e-9, "{:?}", c.values);
    press(&mut app, "Right");
    press(&mut app, "a");
    settle(&mut app, &mut w);
    assert_eq!(app.view().round, 2, "the answer after the burst lands");
}

#[test]
fn keys_left_when_the_turn_ends_are_dropped_with_a_note() {
    let (mut app, mut w) = console("human:Ana,sim,sim,sim", None, execute);
    press(&mut app, "Enter");
    press(&mut app, "a");
    settle(&mut app, &mut w);
    assert_eq!(app.view().round, 2);
    // Round 2 is Ana's last of her turn; a key typed behind its answer has no step left.
    press(&mut app, "a");
    press(&mut app, "Down");
    assert_eq!(app.typeahead(), 1);
    settle(&mut app, &mut w);
    assert_eq!(app.view().round, 3);
    assert!(app.human_seat().is_none(), "a simulated seat is up");
    assert_eq!(app.typeahead(), 0);
    let flash = app.shown().flash.as_ref().unwrap();
    assert!(
        flash
            .text
            .contains("1 key typed for the last turn not used"),
        "{}",
        flash.text
    );
}

/// Keys from a script, sent to the loop's channel from a thread, each once its delay (from
/// the key before) has passed; once the script has been over for `patience`, a hang-up, so
/// that a loop that never ends fails the test.
fn script(events: &Events, steps: Vec<(Duration, &'static str)>, patience: Duration) {
    let tx = events.sender();
    std::thread::spawn(move || {
        for (delay, key) in steps {
            std::thread::sleep(delay);
            let _ = tx.send(LoopEvent::Key(Key::parse(key).unwrap().event()));
        }
        std::thread::sleep(patience);
        let _ = tx.send(LoopEvent::HungUp);
    });
}

#[test]
fn a_panicking_worker_is_reported_on_screen_and_ends_the_loop() {
    let dir = tempfile::tempdir().unwrap();
    let save_path = dir.path().join("session.json");
    let (mut app, mut w) = console("human:Ana,sim,sim,sim", Some(&save_path), |held, c| {
        if c.is_step() {
            panic!("the solver exploded");
        }
        execute(held, c)
    });
    let mut terminal = Terminal::new(TestBackend::new(100, 30)).unwrap();
    let events = Events::default();
    script(
        &events,
        vec![
            (Duration::ZERO, "Enter"),
            (Duration::ZERO, "a"),
            // The failure is on screen by then; any key leaves.
            (Duration::from_millis(1500), "x"),
        ],
        Duration::from_secs(10),
    );
    let ending = run(
        &mut terminal,
        &mut Console::new(&mut app, &mut w, &events),
        &events,
        || false,
    )
    .unwrap();
    assert_eq!(ending, Ending::Failed);
    let message = app.failure().expect("the failure is kept");
    assert!(message.contains("the solver exploded"), "{message}");
    let seen = text(terminal.backend().buffer());
    assert!(seen.contains("The session stopped"), "{seen}");
    assert!(seen.contains("the solver exploded"), "{seen}");
    assert!(seen.contains("Press any key to leave"), "{seen}");
    assert!(!seen.contains("still computing"), "{seen}");
    assert_eq!(app.link().busy, 0, "nothing is left computing");
    // The autosave holds the last completed step: round 1, Ana to teach.
    let (_, session) = save::load(&save_path).unwrap();
    assert_eq!(session.round(), 1);
    assert!(matches!(session.pending(), Pending::Teach { seat: 0, .. }));
}

#[test]
fn a_simulated_seat_that_cannot_move_stops_the_session() {
    let (mut app, mut w) = console("sim,sim", None, |held, c| match c {
        Command::Act(_, Intent::Simulate) => Reply::Error {
            message: "the assignment did not converge".into(),
            view: Box::new(SessionView::of(&held.session)),
        },
        c => execute(held, c),
    });
    app.handle(Msg::Tick(10_000));
    settle(&mut app, &mut w);
    let message = app.failure().expect("a failure");
    assert!(
        message.contains("a simulated seat could not take its turn")
            && message.contains("did not converge"),
        "{message}"
    );
    // No retry: ticks send nothing more.
    app.handle(Msg::Tick(10_000));
    assert!(app.take_commands().is_empty());
    // It stays on screen until a key (after a moment) or the linger time.
    app.handle(Msg::Tick(1_000));
    press(&mut app, "x");
    assert!(app.quit());
}

#[test]
fn a_stop_request_saves_between_commands_and_never_waits_for_a_computation() {
    let dir = tempfile::tempdir().unwrap();
    let save_path = dir.path().join("session.json");
    // Idle: the final save comes at once.
    let (_app, w) = console("human:Ana,sim", Some(&save_path), execute);
    let stopper = w.stopper();
    stopper.request();
    let saved = stopper.wait_saved(Instant::now() + Duration::from_secs(5));
    assert_eq!(saved, Some(Ok(save_path.clone())));

    // Mid-computation: the wait ends at its bound, and the save on disk still holds the
    // last completed step.
    let save_path = dir.path().join("busy.json");
    let (started, step_started) = std::sync::mpsc::channel();
    let (mut app, mut w) = console("human:Ana,sim", Some(&save_path), move |held, c| {
        if c.is_step() {
            let _ = started.send(());
            std::thread::sleep(Duration::from_secs(3));
        }
        execute(held, c)
    });
    press(&mut app, "Enter");
    press(&mut app, "a");
    assert_eq!(send(&mut app, &mut w), 1);
    // The step is being computed when the stop is asked for.
    step_started.recv_timeout(Duration::from_secs(10)).unwrap();
    let stopper = w.stopper();
    stopper.request();
    let asked = Instant::now();
    assert_eq!(
        stopper.wait_saved(Instant::now() + Duration::from_millis(300)),
        None
    );
    assert!(asked.elapsed() < Duration::from_secs(1));
    let (_, session) = save::load(&save_path).unwrap();
    assert_eq!(session.round(), 1);
    assert!(
        !session
            .history()
            .iter()
            .any(|e| matches!(e, SessionEvent::Answered { .. })),
        "the computation in progress is not in the save"
    );
}
