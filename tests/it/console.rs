//! The console's state machine and screens, driven headless: real key events into the real
//! `App`, the worker settled synchronously, every screen drawn into a `TestBackend` and
//! compared with a committed insta snapshot (at 80×24 and 120×40).

use ratatui::crossterm::event::KeyEvent;

use crate::util::screen;
use tomteach::core::reduction::EmdPoints;
use tomteach::sim::session::{Pending, SeatKind};
use tomteach::sim::Condition;
use tomteach::tui::app::{App, Mode, Msg, Screen, Tab};
use tomteach::tui::args::{parse_seats, ConsoleSetup, SessionArgs};
use tomteach::tui::keymap::Key;
use tomteach::tui::worker::Worker;
use tomteach::tui::{settle, start};

/// A small, fast session: the table scenario (d = 7), N = 300, fast EMD settings.
fn console(seats: &str, condition: Condition) -> (App, Worker) {
    start(console_setup(seats, condition, 8)).unwrap()
}

fn console_setup(seats: &str, condition: Condition, rounds: usize) -> ConsoleSetup {
    let args = SessionArgs {
        seats: Some(parse_seats(seats).unwrap()),
        condition: Some(condition),
        particles: Some(300),
        rounds: Some(rounds),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    };
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    setup.options.no_color = false;
    setup
}

fn key(app: &mut App, worker: &mut Worker, name: &str) {
    let k: KeyEvent = Key::parse(name).unwrap().event();
    app.handle(Msg::Key(k));
    settle(app, worker);
}

/// Lets simulated seats play (one tick past the pace per step) until a person is up.
fn wait_turn(app: &mut App, worker: &mut Worker) {
    for _ in 0..200 {
        if app.human_seat().is_some() || app.view().finished() {
            return;
        }
        app.handle(Msg::Tick(10_000));
        settle(app, worker);
    }
    panic!("no human turn came");
}

fn snap(name: &str, app: &App) {
    for (w, h) in [(80, 24), (120, 40)] {
        insta::assert_snapshot!(format!("{name}_{w}x{h}"), screen(app, w, h));
    }
}

#[test]
fn screens_of_a_teacher_condition() {
    let (mut app, mut w) = console("human:Ana,sim,sim,sim", Condition::Tom2);
    assert_eq!(app.ui().screen, Screen::Handoff { seat: 0 });
    snap("handoff", &app);
    key(&mut app, &mut w, "Enter");
    assert_eq!(app.ui().screen, Screen::Session);
    assert!(matches!(app.view().pending, Pending::Teach { .. }));
    snap("slate", &app);
    key(&mut app, &mut w, "Down");
    assert_eq!(app.ui().slate_index, 1);
    key(&mut app, &mut w, "e");
    assert!(app.ui().compose.is_some());
    key(&mut app, &mut w, "Down");
    key(&mut app, &mut w, "Right");
    key(&mut app, &mut w, "Right");
    let c = app.ui().compose.as_ref().unwrap();
    assert_eq!(c.feature, 1);
    assert!(c.predicted.is_some(), "the worker scores a composed query");
    snap("composing", &app);
    key(&mut app, &mut w, "a");
    assert_eq!(app.view().round, 2);
    assert!(app.ui().compose.is_none());
    key(&mut app, &mut w, "?");
    assert!(app.ui().help);
    snap("help", &app);
    key(&mut app, &mut w, "Esc");
    assert!(!app.ui().help);
    insta::assert_snapshot!("too_small_50x15", screen(&app, 50, 15));
    key(&mut app, &mut w, "S");
    assert!(matches!(app.ui().screen, Screen::Setup(_)));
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
    assert!(matches!(app.view().pending, Pending::Answer { .. }));
    snap("evr_turn", &app);
    key(&mut app, &mut w, "b");
    assert_eq!(app.view().round, 2);
    assert_eq!(app.view().metrics.len(), 2);
    assert!(app
        .shown()
        .flash
        .as_ref()
        .unwrap()
        .text
        .contains("Ana answered B"));
    key(&mut app, &mut w, "c");
    assert_eq!(app.view().round, 3, "can't tell still ends the round");
    assert!(app
        .shown()
        .flash
        .as_ref()
        .unwrap()
        .text
        .contains("no constraint"));
}

#[test]
fn statements_arrive_at_the_start_of_a_turn() {
    let (mut app, mut w) = console("sim,human:Ben", Condition::Tom2);
    wait_turn(&mut app, &mut w);
    assert_eq!(app.human_seat(), Some(1));
    assert_eq!(app.ui().screen, Screen::Handoff { seat: 1 });
    assert!(
        app.shown().inbox.iter().any(|i| i.seat == 1),
        "the learner addresses the seat whose turn starts"
    );
    key(&mut app, &mut w, "Enter");
    // Issue 8, item 5: one model error: the inbox's "after" is the seat pane's number.
    let item = app
        .shown()
        .inbox
        .iter()
        .rev()
        .find(|i| i.seat == 1)
        .unwrap();
    let after = item
        .reported_after
        .expect("measured as the reported metric");
    assert_eq!(app.shown().model_emd_now[1], Some(after));
    let s = screen(&app, 120, 40);
    assert!(s.contains(&format!("→ {after:.3}")), "{s}");
    assert!(
        s.contains(&format!(
            "Ben                          person β10   {after:.3}"
        )),
        "{s}"
    );
    snap("statements", &app);
    key(&mut app, &mut w, "Tab");
    assert_eq!(app.ui().tab, Tab::Inbox);
    snap("inbox", &app);
}

#[test]
fn simulated_seats_pause_step_and_fill_in() {
    let (mut app, mut w) = console("human,sim,sim,sim", Condition::Uninformed);
    key(&mut app, &mut w, "Enter");
    // Fill in for the person: seat 1 becomes simulated and plays on the next tick.
    key(&mut app, &mut w, "f");
    assert_eq!(app.view().seats[0].kind, SeatKind::Simulated);
    key(&mut app, &mut w, "p");
    assert!(app.ui().paused);
    app.handle(Msg::Tick(60_000));
    settle(&mut app, &mut w);
    assert_eq!(app.view().round, 1, "paused: no step");
    key(&mut app, &mut w, "s");
    assert_eq!(app.view().round, 2, "single step");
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
    assert_eq!(app.view().round, 2);
    app.handle(Msg::Tick(1));
    settle(&mut app, &mut w);
    assert_eq!(app.view().round, 3);
    // Seat 1 back to a person with the digit key.
    key(&mut app, &mut w, "1");
    assert_eq!(app.view().seats[0].kind, SeatKind::Human);
    while !app.view().finished() {
        app.handle(Msg::Tick(60_000));
        settle(&mut app, &mut w);
        if app.human_seat().is_some() {
            key(&mut app, &mut w, "Enter");
            key(&mut app, &mut w, "a");
        }
    }
    assert_eq!(app.view().metrics.len(), 9);
    assert!(screen(&app, 80, 24).contains("session is over"));
}

#[test]
fn themes_and_modes_switch_live() {
    let (mut app, mut w) = console("human,sim", Condition::Tom2);
    assert_eq!(app.ui().theme.name, "default");
    key(&mut app, &mut w, "t");
    assert_eq!(app.ui().theme.name, "high-contrast");
    key(&mut app, &mut w, "t");
    key(&mut app, &mut w, "t");
    assert_eq!(app.ui().theme.name, "colour-blind");
    key(&mut app, &mut w, "t");
    assert_eq!(app.ui().theme.name, "default");
    assert_eq!(app.ui().mode, tomteach::tui::app::Mode::Demo);
    key(&mut app, &mut w, "m");
    assert_eq!(app.ui().mode, tomteach::tui::app::Mode::Study);
    assert_eq!(app.viewer(), Some(0));
    // Mid-session, q asks first: any key but y goes back, y quits.
    key(&mut app, &mut w, "q");
    assert!(!app.quit());
    assert!(app.ui().confirm_quit);
    assert!(screen(&app, 80, 24).contains("Quit this session?"));
    key(&mut app, &mut w, "x");
    assert!(!app.quit() && !app.ui().confirm_quit, "another key returns");
    key(&mut app, &mut w, "q");
    snap("confirm_quit", &app);
    key(&mut app, &mut w, "y");
    assert!(app.quit());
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
    assert_eq!(app.view().condition, Condition::Mean);
    assert_eq!(app.view().seats.len(), 3);
    assert_eq!(app.view().seats[0].name, "Zoe");
    assert_eq!(app.ui().screen, Screen::Handoff { seat: 0 });
}

#[test]
fn study_mode_hides_other_seats() {
    let (mut app, mut w) = console("human:Ana,sim:Robo", Condition::Tom2);
    key(&mut app, &mut w, "m");
    key(&mut app, &mut w, "Enter");
    key(&mut app, &mut w, "a");
    key(&mut app, &mut w, "a");
    // Robo's turn: Ana sees that someone else is teaching, not the query.
    assert_eq!(app.view().current_seat(), Some(1));
    let s = screen(&app, 80, 24);
    assert!(s.contains("Study mode"), "{s}");
}

/// The screens of the moment at both sizes, on every tab (and with help open).
fn all_screens(app: &mut App, w: &mut Worker) -> Vec<String> {
    let mut out = Vec::new();
    for _ in 0..Tab::ALL.len() {
        out.push(screen(app, 80, 24));
        out.push(screen(app, 120, 40));
        if app.ui().screen == Screen::Session {
            key(app, w, "Tab");
        }
    }
    key(app, w, "?");
    out.push(screen(app, 80, 24));
    key(app, w, "Esc");
    out
}

/// A model error as the screens print it.
fn emd_texts(values: impl IntoIterator<Item = Option<f64>>) -> Vec<String> {
    values
        .into_iter()
        .flatten()
        .map(|e| format!("{e:.3}"))
        .collect()
}

/// Issue 8, item 3: in study mode no screen shown while Ben has the keyboard (his
/// hand-off, his turns, the simulated turns after his, the end) shows what only Ana's
/// turns produced — her answers, her query, her statements, her model error — nor the
/// simulated seats' model errors.
#[test]
fn study_mode_keeps_each_teachers_turns_private() {
    let mut setup = console_setup("human:Ana,human:Ben,sim,sim", Condition::Tom2, 12);
    setup.options.mode = Mode::Study;
    // A seed on which no number Ben may see (the learner's alignment, say) happens to print
    // like another seat's model error, so any match below is a leak.
    setup.config.seed = 1;
    let (mut app, mut w) = start(setup).unwrap();
    assert_eq!(app.ui().screen, Screen::Handoff { seat: 0 });
    key(&mut app, &mut w, "Enter");
    key(&mut app, &mut w, "b");
    assert!(app
        .shown()
        .flash
        .as_ref()
        .unwrap()
        .text
        .contains("Ana answered B"));
    // Round 2: Ana composes her own query; its bar rows are hers alone.
    key(&mut app, &mut w, "e");
    key(&mut app, &mut w, "Down");
    for _ in 0..3 {
        key(&mut app, &mut w, "Right");
    }
    let ana_rows: Vec<String> = screen(&app, 80, 24)
        .lines()
        .filter(|l| l.contains('┃') && (l.contains('█') || l.contains('▓')))
        .map(|l| l.chars().take(46).collect())
        .collect();
    assert!(ana_rows.len() >= 3, "{ana_rows:?}");
    key(&mut app, &mut w, "a");
    assert_eq!(app.view().round, 3);

    let mut ben = Vec::new();
    let mut ben_emd = Vec::new();
    let mut others_emd = Vec::new();
    let record = |app: &App, ben_emd: &mut Vec<String>, others: &mut Vec<String>| {
        ben_emd.extend(emd_texts(
            app.view()
                .metrics
                .iter()
                .map(|m| m.model_emd[1])
                .chain([app.shown().model_emd_now[1]]),
        ));
        for s in [0, 2, 3] {
            others.extend(emd_texts(
                app.view()
                    .metrics
                    .iter()
                    .map(|m| m.model_emd[s])
                    .chain([app.shown().model_emd_now[s]]),
            ));
        }
    };
    // Ben's first turn and the simulated turns after it, then (after Ana's second turn) his
    // second turn and the end.
    for part in 0..2 {
        assert_eq!(
            app.ui().screen,
            Screen::Handoff { seat: 1 },
            "Ben is handed the keyboard"
        );
        assert_eq!(app.viewer(), Some(1));
        ben.extend(all_screens(&mut app, &mut w));
        key(&mut app, &mut w, "Enter");
        for _ in 0..2 {
            assert_eq!(app.human_seat(), Some(1));
            ben.extend(all_screens(&mut app, &mut w));
            record(&app, &mut ben_emd, &mut others_emd);
            key(&mut app, &mut w, "a");
        }
        while !app.view().finished() && app.human_seat().is_none() {
            assert_eq!(app.viewer(), Some(1), "the keyboard stays with Ben");
            ben.extend(all_screens(&mut app, &mut w));
            record(&app, &mut ben_emd, &mut others_emd);
            app.handle(Msg::Tick(10_000));
            settle(&mut app, &mut w);
        }
        if part == 0 {
            // Ana's second turn (not Ben's screens).
            assert_eq!(app.ui().screen, Screen::Handoff { seat: 0 });
            assert_eq!(app.viewer(), Some(0));
            key(&mut app, &mut w, "Enter");
            key(&mut app, &mut w, "a");
            key(&mut app, &mut w, "a");
        }
    }
    assert!(app.view().finished());
    ben.extend(all_screens(&mut app, &mut w));
    record(&app, &mut ben_emd, &mut others_emd);

    assert!(
        app.shown()
            .inbox
            .iter()
            .any(|i| i.seat == 0 && i.round == 9),
        "Ana received statements"
    );
    let mut forbidden: Vec<String> = vec!["Ana answered".into(), "→ Ana".into()];
    forbidden.extend(ana_rows);
    forbidden.extend(
        others_emd
            .into_iter()
            .filter(|e| e != "0.000" && !ben_emd.contains(e)),
    );
    assert!(forbidden.len() > 6, "{forbidden:?}");
    for s in &ben {
        for f in &forbidden {
            assert!(!s.contains(f.as_str()), "Ben's screen shows {f:?}:\n{s}");
        }
    }
    // Ben does see his own.
    assert!(ben.iter().any(|s| s.contains("Ben answered A")));
    assert!(ben.iter().any(|s| s.contains("→ Ben")));
}

/// Study mode at 80×24: a simulated seat's turn as the person at the keyboard sees it.
#[test]
fn study_mode_screens() {
    let mut setup = console_setup("human:Ana,human:Ben,sim,sim", Condition::Tom2, 8);
    setup.options.mode = Mode::Study;
    let (mut app, mut w) = start(setup).unwrap();
    snap("study_handoff", &app);
    for _ in 0..2 {
        key(&mut app, &mut w, "Enter");
        key(&mut app, &mut w, "a");
        key(&mut app, &mut w, "a");
    }
    assert_eq!(app.view().current_seat(), Some(2));
    let s = screen(&app, 80, 24);
    assert!(s.contains("Study mode: you see only your own turns"), "{s}");
    assert!(!s.contains("T3 0."), "{s}");
    snap("study_simulated_turn", &app);
}

/// Issue 8, item 7: the task card and the end of a session at 80×24 (and 120×40).
#[test]
fn task_card_and_finished_screens() {
    let (mut app, mut w) = console("human:Ana,sim", Condition::Tom2);
    key(&mut app, &mut w, "Enter");
    key(&mut app, &mut w, "Tab");
    key(&mut app, &mut w, "Tab");
    assert_eq!(app.ui().tab, Tab::Task);
    let s = screen(&app, 80, 24);
    assert!(
        s.contains("want") && !s.contains("A−B"),
        "the target as a target:\n{s}"
    );
    snap("task", &app);
    // A status message longer than the line takes two lines rather than being cut.
    let text = "round 1: Ana answered B — against 95% of the learner's belief; accepted — against the target (recorded)";
    app.note(tomteach::tui::app::FlashKind::Warning, text);
    let s = screen(&app, 80, 24);
    assert!(s.contains("against the target (recorded)"), "{s}");
    assert!(s.contains("? help"), "{s}");
    while app.ui().tab != Tab::Turn {
        key(&mut app, &mut w, "Tab");
    }
    while !app.view().finished() {
        if app.human_seat().is_some() {
            key(&mut app, &mut w, "a");
        } else {
            app.handle(Msg::Tick(10_000));
            settle(&mut app, &mut w);
        }
    }
    let s = screen(&app, 80, 24);
    assert!(s.contains("Final learner alignment"), "{s}");
    assert!(!s.contains("-0.000"), "{s}");
    snap("finished", &app);
}

/// Issue 8, item 6: the hand-off card when the person at the keyboard changes, not every
/// turn; a seat made a person gets its card; a status message belongs to its turn.
#[test]
fn the_hand_off_card_comes_when_the_person_changes() {
    let (mut app, mut w) =
        start(console_setup("human:Ana,sim,sim,sim", Condition::Evr, 16)).unwrap();
    let s = screen(&app, 80, 24);
    assert!(s.contains("Next teacher: Ana"), "{s}");
    assert!(!s.contains("statement"), "EVR sends no statements:\n{s}");
    snap("evr_handoff", &app);
    key(&mut app, &mut w, "Enter");
    key(&mut app, &mut w, "a");
    key(&mut app, &mut w, "b");
    assert!(app
        .shown()
        .flash
        .as_ref()
        .unwrap()
        .text
        .contains("round 2: Ana answered B"));
    wait_turn(&mut app, &mut w);
    assert_eq!(app.view().round, 9);
    assert_eq!(app.ui().screen, Screen::Session, "the same person: no card");
    assert!(
        app.shown().flash.is_none(),
        "round 2 message is gone by round 9: {:?}",
        app.shown().flash
    );
    assert!(!screen(&app, 80, 24).contains("answered"));
    // Seat 3 becomes a person: it gets its card at its turn, with the session's β.
    key(&mut app, &mut w, "3");
    assert_eq!(app.view().seats[2].rationality, Some(10.0));
    key(&mut app, &mut w, "a");
    key(&mut app, &mut w, "a");
    wait_turn(&mut app, &mut w);
    assert_eq!(app.human_seat(), Some(2));
    assert_eq!(app.ui().screen, Screen::Handoff { seat: 2 });
    assert!(screen(&app, 80, 24).contains("Next teacher: T3"));
}

/// Issue 8, item 4: every person seat has the session's β, however it became one, and the
/// save holds it.
#[test]
fn every_person_seat_gets_the_human_rationality() {
    let dir = tempfile::tempdir().unwrap();
    let (mut app, mut w) = console("human:Ana,sim,sim", Condition::Tom2);
    key(&mut app, &mut w, "Enter");
    key(&mut app, &mut w, "2"); // digit key
    key(&mut app, &mut w, "f"); // Ana to simulated …
    key(&mut app, &mut w, "f"); // … and back
    for s in [0, 1] {
        assert_eq!(app.view().seats[s].kind, SeatKind::Human);
        assert_eq!(app.view().seats[s].rationality, Some(10.0), "seat {s}");
    }
    assert_eq!(
        app.view().seats[2].rationality,
        None,
        "simulated seats are noiseless"
    );
    let path = dir.path().join("s.json");
    app.request_save(Some(path.clone()));
    settle(&mut app, &mut w);
    let save: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    assert_eq!(save["seats"][1]["rationality"], 10.0);
    assert_eq!(save["settings"]["human_rationality"], 10.0);
    // The setup screen: seat 3 made a person.
    key(&mut app, &mut w, "S");
    for _ in 0..5 {
        key(&mut app, &mut w, "Down");
    }
    key(&mut app, &mut w, "Right");
    key(&mut app, &mut w, "Enter");
    assert_eq!(app.view().seats[2].kind, SeatKind::Human);
    assert_eq!(app.view().seats[2].rationality, Some(10.0));
}

/// Issue 8, item 6: a session from the setup screen starts exactly like a fresh launch of
/// the same settings.
#[test]
fn a_session_from_the_setup_screen_starts_like_a_fresh_launch() {
    let (mut app, mut w) = console("human:Ana,sim", Condition::Tom2);
    key(&mut app, &mut w, "Enter");
    while !app.view().finished() {
        if app.human_seat().is_some() {
            key(&mut app, &mut w, "a");
        } else {
            app.handle(Msg::Tick(10_000));
            settle(&mut app, &mut w);
        }
    }
    assert!(app
        .shown()
        .flash
        .as_ref()
        .unwrap()
        .text
        .contains("session finished"));
    key(&mut app, &mut w, "S");
    key(&mut app, &mut w, "Enter");
    let restarted = screen(&app, 80, 24);
    assert!(!restarted.contains("finished"), "{restarted}");
    let fresh = ConsoleSetup {
        scenario: app.scenario().clone(),
        config: app.config().clone(),
        options: console_setup("human:Ana,sim", Condition::Tom2, 8).options,
    };
    let (mut fresh, mut fw) = start(fresh).unwrap();
    assert_eq!(restarted, screen(&fresh, 80, 24));
    assert_eq!(app.shown().inbox, fresh.shown().inbox);
    key(&mut app, &mut w, "Enter");
    key(&mut fresh, &mut fw, "Enter");
    key(&mut app, &mut w, "Tab");
    key(&mut fresh, &mut fw, "Tab");
    assert_eq!(screen(&app, 80, 24), screen(&fresh, 80, 24));
}

/// Issue 8, item 6: what the console prints on exit — the save and the exact command.
#[test]
fn the_exit_note_names_the_save_and_the_resume_command() {
    use std::path::Path;
    let note = tomteach::cli::resume_note(Path::new("/s/session-1.json"), None, 7);
    assert_eq!(
        note,
        "tomteach: session saved to /s/session-1.json (seed 7)\nresume it with: tomteach --resume /s/session-1.json\n"
    );
    let note = tomteach::cli::resume_note(
        Path::new("/my saves/s.json"),
        Some(Path::new("/my saves")),
        0,
    );
    assert!(
        note.ends_with("tomteach --resume '/my saves/s.json' --save-dir '/my saves'\n"),
        "{note}"
    );
}

/// The last line of the screen (the keys and, while the worker is busy, what it is doing).
fn status_line(app: &App, w: u16, h: u16) -> String {
    screen(app, w, h)
        .lines()
        .nth(h as usize - 1)
        .unwrap_or("")
        .to_string()
}

#[test]
fn a_full_belief_emd_shows_its_progress_in_the_status_line() {
    let mut setup = console_setup("sim,sim,sim,sim", Condition::Tom2, 3);
    setup.config.particles = 2000;
    setup.config.emd_points = EmdPoints::Full;
    let (mut app, mut worker) = start(setup).unwrap();
    let meter = app
        .link()
        .emd_meter
        .clone()
        .expect("the console watches the session's EMDs");
    // Step the simulated seats while another thread would draw: the meter shows each seat's
    // exact EMD while it runs, and the status line says so.
    let mut seen = None;
    for _ in 0..3 {
        app.handle(Msg::Tick(10_000));
        tomteach::tui::pump(&mut app, &mut worker);
        while worker.in_flight() > 0 {
            // The line is drawn after the meter is read: kept only if it shows that solve
            // (the next seat's may have begun in between).
            if let Some(run) = meter.current() {
                let line = status_line(&app, 120, 40);
                if line.contains(&format!("EMD {}×{}:", run.sources, run.targets)) {
                    seen = Some((run, line));
                }
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
            tomteach::tui::pump(&mut app, &mut worker);
        }
    }
    let (run, line) = seen.expect("an exact EMD was seen under way in the status line");
    assert!(run.sources > 0 && run.targets > 0 && run.estimate_s > 0.0);
    assert!(
        line.contains(" s "),
        "the seconds beside the estimate: {line}"
    );
    assert_eq!(
        meter.current(),
        None,
        "nothing under way once the worker is idle"
    );
    // The line itself, at 80 columns, from a fixed report while a step is in flight (sent,
    // not yet taken by the worker): the size, the mass placed and the seconds beside the
    // estimate.
    let (mut app, _idle) = start(console_setup("sim,sim,sim,sim", Condition::Tom2, 3)).unwrap();
    app.handle(Msg::Tick(10_000));
    assert_eq!(app.link().busy, 1, "a simulated step is in flight");
    let meter = app.link().emd_meter.clone().expect("the console's meter");
    meter.set(Some(tomteach::core::reduction::EmdRun {
        sources: 5000,
        targets: 3522,
        estimate_s: 3.4,
        started: std::time::Instant::now(),
        progress: Some(tomteach::core::transport::SimplexProgress {
            pivots: 12_000,
            artificial: 0.59,
        }),
    }));
    let line = status_line(&app, 80, 24);
    assert!(line.contains("EMD 5000×3522: 41% placed 0/~3 s"), "{line}");
    meter.set(None);
    assert!(status_line(&app, 80, 24).contains("computing"));
}

#[test]
fn each_kind_of_probe_takes_the_whole_screen() {
    let args = SessionArgs {
        seats: Some(parse_seats("human:Ana,sim").unwrap()),
        condition: Some(Condition::Tom2),
        particles: Some(300),
        rounds: Some(2),
        emd_points: Some(EmdPoints::Reduced(50)),
        probes: Some(
            "weights@handoff,ranking@every:2,prediction@end"
                .parse()
                .unwrap(),
        ),
        ..SessionArgs::default()
    };
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    setup.options.no_color = false;
    let (mut app, mut w) = start(setup).unwrap();
    key(&mut app, &mut w, "Enter");
    for k in ["Right", "Right", "Down", "Left"] {
        key(&mut app, &mut w, k);
    }
    snap("probe_weights", &app);
    key(&mut app, &mut w, "Enter");
    key(&mut app, &mut w, "a");
    for k in ["3", "1"] {
        key(&mut app, &mut w, k);
    }
    snap("probe_ranking", &app);
    for k in ["2", "4", "5", "6", "7", "Enter", "a"] {
        key(&mut app, &mut w, k);
    }
    wait_turn(&mut app, &mut w);
    for k in ["b", "Right", "Right"] {
        key(&mut app, &mut w, k);
    }
    snap("probe_prediction", &app);
    let s = screen(&app, 80, 24);
    for hidden in ["alignment", "Model error", "Belief map", "Inbox"] {
        assert!(!s.contains(hidden), "{hidden:?} on\n{s}");
    }
}
