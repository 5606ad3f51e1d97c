//! The console's state machine and screens, driven headless: real key events into the real
//! `App`, the worker settled synchronously, every screen drawn into a `TestBackend` and
//! compared with a committed insta snapshot (at 80×24 and 120×40).

use ratatui::backend::TestBackend;
use ratatui::crossterm::event::KeyEvent;
use ratatui::Terminal;

use tomteach::core::reduction::EmdPoints;
use tomteach::sim::session::{Pending, SeatKind};
use tomteach::sim::Condition;
use tomteach::tui::app::{App, Msg, Screen, Tab};
use tomteach::tui::args::{parse_seats, SessionArgs};
use tomteach::tui::keymap::Key;
use tomteach::tui::worker::Worker;
use tomteach::tui::{settle, start, view};

/// A small, fast session: the table scenario (d = 7), N = 300, fast EMD settings.
fn console(seats: &str, condition: Condition) -> (App, Worker) {
    let args = SessionArgs {
        seats: Some(parse_seats(seats).unwrap()),
        condition: Some(condition),
        particles: Some(300),
        rounds: Some(8),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    };
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    setup.options.no_color = false;
    start(setup).unwrap()
}

fn key(app: &mut App, worker: &mut Worker, name: &str) {
    let k: KeyEvent = Key::parse(name).unwrap().event();
    app.handle(Msg::Key(k));
    settle(app, worker);
}

/// Lets simulated seats play (one tick past the pace per step) until a person is up.
fn wait_turn(app: &mut App, worker: &mut Worker) {
    for _ in 0..200 {
        if app.human_seat().is_some() || app.view.finished() {
            return;
        }
        app.handle(Msg::Tick(10_000));
        settle(app, worker);
    }
    panic!("no human turn came");
}

fn screen(app: &App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| view::draw(f, app)).unwrap();
    let buf = t.backend().buffer();
    let mut out = String::new();
    for y in 0..h {
        let mut line = String::new();
        for x in 0..w {
            line.push_str(buf[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

fn snap(name: &str, app: &App) {
    for (w, h) in [(80, 24), (120, 40)] {
        insta::assert_snapshot!(format!("{name}_{w}x{h}"), screen(app, w, h));
    }
}

#[test]
fn screens_of_a_teacher_condition() {
    let (mut app, mut w) = console("human:Ana,sim,sim,sim", Condition::Tom2);
    assert_eq!(app.screen, Screen::Handoff { seat: 0 });
    snap("handoff", &app);
    key(&mut app, &mut w, "Enter");
    assert_eq!(app.screen, Screen::Session);
    assert!(matches!(app.view.pending, Pending::Teach { .. }));
    snap("slate", &app);
    key(&mut app, &mut w, "Down");
    assert_eq!(app.slate_index, 1);
    key(&mut app, &mut w, "e");
    assert!(app.compose.is_some());
    key(&mut app, &mut w, "Down");
    key(&mut app, &mut w, "Right");
    key(&mut app, &mut w, "Right");
    let c = app.compose.as_ref().unwrap();
    assert_eq!(c.feature, 1);
    assert!(c.predicted.is_some(), "the worker scores a composed query");
    snap("composing", &app);
    key(&mut app, &mut w, "a");
    assert_eq!(app.view.round, 2);
    assert!(app.compose.is_none());
    key(&mut app, &mut w, "?");
    assert!(app.help);
    snap("help", &app);
    key(&mut app, &mut w, "Esc");
    assert!(!app.help);
    insta::assert_snapshot!("too_small_50x15", screen(&app, 50, 15));
    key(&mut app, &mut w, "S");
    assert!(matches!(app.screen, Screen::Setup(_)));
    snap("setup", &app);
}

#[test]
fn too_small_shows_a_notice() {
    let (app, _w) = console("human,sim", Condition::Tom2);
    let s = screen(&app, 50, 15);
    assert!(s.contains("Terminal too small"), "{s}");
    assert!(s.contains("50×15"), "{s}");
}

#[test]
fn a_human_turn_in_evr() {
    let (mut app, mut w) = console("human:Ana,sim,sim,sim", Condition::Evr);
    key(&mut app, &mut w, "Enter");
    assert!(matches!(app.view.pending, Pending::Answer { .. }));
    snap("evr_turn", &app);
    key(&mut app, &mut w, "b");
    assert_eq!(app.view.round, 2);
    assert_eq!(app.view.metrics.len(), 2);
    assert!(app.flash.as_ref().unwrap().text.contains("Ana answered B"));
    key(&mut app, &mut w, "c");
    assert_eq!(app.view.round, 3, "can't tell still ends the round");
    assert!(app.flash.as_ref().unwrap().text.contains("no constraint"));
}

#[test]
fn statements_arrive_at_the_start_of_a_turn() {
    let (mut app, mut w) = console("sim,human:Ben", Condition::Tom2);
    wait_turn(&mut app, &mut w);
    assert_eq!(app.human_seat(), Some(1));
    assert_eq!(app.screen, Screen::Handoff { seat: 1 });
    assert!(
        app.inbox.iter().any(|i| i.seat == 1),
        "the learner addresses the seat whose turn starts"
    );
    key(&mut app, &mut w, "Enter");
    snap("statements", &app);
    key(&mut app, &mut w, "Tab");
    assert_eq!(app.tab, Tab::Inbox);
    snap("inbox", &app);
}

#[test]
fn simulated_seats_pause_step_and_fill_in() {
    let (mut app, mut w) = console("human,sim,sim,sim", Condition::Uninformed);
    key(&mut app, &mut w, "Enter");
    // Fill in for the person: seat 1 becomes simulated and plays on the next tick.
    key(&mut app, &mut w, "f");
    assert_eq!(app.view.seats[0].kind, SeatKind::Simulated);
    key(&mut app, &mut w, "p");
    assert!(app.paused);
    app.handle(Msg::Tick(60_000));
    settle(&mut app, &mut w);
    assert_eq!(app.view.round, 1, "paused: no step");
    key(&mut app, &mut w, "s");
    assert_eq!(app.view.round, 2, "single step");
    key(&mut app, &mut w, "p");
    let pace = app.pace_ms();
    key(&mut app, &mut w, "+");
    assert!(app.pace_ms() < pace);
    key(&mut app, &mut w, "-");
    key(&mut app, &mut w, "-");
    assert!(app.pace_ms() > pace);
    // Less than the pace: nothing; then past it: one round.
    app.handle(Msg::Tick(app.pace_ms() - 1));
    settle(&mut app, &mut w);
    assert_eq!(app.view.round, 2);
    app.handle(Msg::Tick(1));
    settle(&mut app, &mut w);
    assert_eq!(app.view.round, 3);
    // Seat 1 back to a person with the digit key.
    key(&mut app, &mut w, "1");
    assert_eq!(app.view.seats[0].kind, SeatKind::Human);
    while !app.view.finished() {
        app.handle(Msg::Tick(60_000));
        settle(&mut app, &mut w);
        if app.human_seat().is_some() {
            key(&mut app, &mut w, "Enter");
            key(&mut app, &mut w, "a");
        }
    }
    assert_eq!(app.view.metrics.len(), 9);
    assert!(screen(&app, 80, 24).contains("session is over"));
}

#[test]
fn themes_and_modes_switch_live() {
    let (mut app, mut w) = console("human,sim", Condition::Tom2);
    assert_eq!(app.theme.name, "default");
    key(&mut app, &mut w, "t");
    assert_eq!(app.theme.name, "high-contrast");
    key(&mut app, &mut w, "t");
    key(&mut app, &mut w, "t");
    assert_eq!(app.theme.name, "colour-blind");
    key(&mut app, &mut w, "t");
    assert_eq!(app.theme.name, "default");
    assert_eq!(app.mode, tomteach::tui::app::Mode::Demo);
    key(&mut app, &mut w, "m");
    assert_eq!(app.mode, tomteach::tui::app::Mode::Study);
    assert_eq!(app.viewer(), Some(0));
    key(&mut app, &mut w, "q");
    assert!(app.quit);
}

#[test]
fn the_setup_screen_starts_a_new_session() {
    let (mut app, mut w) = console("human,sim", Condition::Tom2);
    key(&mut app, &mut w, "S");
    key(&mut app, &mut w, "Down"); // condition
    key(&mut app, &mut w, "Left"); // tom2 -> mean
    key(&mut app, &mut w, "Down"); // seats
    key(&mut app, &mut w, "Right"); // 3 seats
    key(&mut app, &mut w, "Down"); // seat 1
    key(&mut app, &mut w, "Backspace");
    key(&mut app, &mut w, "Backspace");
    key(&mut app, &mut w, "Backspace");
    for c in ["Z", "o", "e"] {
        key(&mut app, &mut w, c);
    }
    key(&mut app, &mut w, "Enter");
    assert_eq!(app.view.condition, Condition::Mean);
    assert_eq!(app.view.seats.len(), 3);
    assert_eq!(app.view.seats[0].name, "Zoe");
    assert_eq!(app.screen, Screen::Handoff { seat: 0 });
}

#[test]
fn study_mode_hides_other_seats() {
    let (mut app, mut w) = console("human:Ana,sim:Robo", Condition::Tom2);
    key(&mut app, &mut w, "m");
    key(&mut app, &mut w, "Enter");
    key(&mut app, &mut w, "a");
    key(&mut app, &mut w, "a");
    // Robo's turn: Ana sees that someone else is teaching, not the query.
    assert_eq!(app.view.current_seat(), Some(1));
    let s = screen(&app, 80, 24);
    assert!(s.contains("Study mode"), "{s}");
}
