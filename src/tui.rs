//! The interactive teaching console (DESIGN §5), above [`crate::sim`] and never named by it.
//!
//! * [`app`] — the state machine (`App::handle(Msg)`), no drawing, no I/O;
//! * [`view`] and [`panes`] — drawing into any ratatui backend;
//! * [`worker`] — the thread that owns the session so the UI never blocks on computation;
//! * [`theme`], [`keymap`], [`setup`], [`args`] (the session flags), [`terminal`].
//!
//! The main loop is generic over the backend: the real terminal here, a `TestBackend` in
//! tests and the headless player.

pub mod app;
pub mod args;
pub mod keymap;
pub mod panes;
pub mod setup;
pub mod terminal;
pub mod theme;
pub mod view;
pub mod worker;

use std::time::{Duration, Instant};

use ratatui::backend::Backend;
use ratatui::crossterm::event::{self, Event as TermEvent};
use ratatui::Terminal;

use app::{App, Msg};
use args::ConsoleSetup;
use worker::{SessionView, Worker};

use crate::sim::session::Session;

/// How the console ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Quit,
    /// SIGHUP, SIGTERM or SIGINT.
    Signal,
}

/// A console error: bad settings (exit 2) or a terminal failure.
#[derive(Debug)]
pub enum ConsoleError {
    Input(String),
    Io(std::io::Error),
}

/// Builds the app and its worker for a setup (no terminal involved).
pub fn start(setup: ConsoleSetup) -> Result<(App, Worker), String> {
    let session = Session::new(setup.config.clone()).map_err(|e| e.to_string())?;
    let view = SessionView::of(&session);
    let app = App::new(setup.scenario, setup.config, view, setup.options);
    Ok((app, Worker::spawn(session)))
}

/// Drains the app's commands into the worker and the worker's ready replies into the app.
pub fn pump(app: &mut App, worker: &mut Worker) {
    for c in app.take_commands() {
        worker.send(c);
    }
    while let Some(r) = worker.try_recv() {
        app.handle(Msg::Worker(r));
    }
}

/// Runs the worker until it is idle, feeding every reply to the app (tests, the player).
pub fn settle(app: &mut App, worker: &mut Worker) {
    loop {
        for c in app.take_commands() {
            worker.send(c);
        }
        if worker.in_flight() == 0 {
            break;
        }
        for r in worker.wait_idle() {
            app.handle(Msg::Worker(r));
        }
    }
}

/// Opens the console on the real terminal.
pub fn run(setup: ConsoleSetup) -> Result<Ending, ConsoleError> {
    let (mut app, mut worker) = start(setup).map_err(ConsoleError::Input)?;
    let hangup = terminal::hangup_flag();
    let mut guard = terminal::TerminalGuard::enter().map_err(ConsoleError::Io)?;
    let result = run_loop(&mut guard.terminal, &mut app, &mut worker, || {
        terminal::raised(&hangup)
    });
    drop(guard);
    result.map_err(ConsoleError::Io)
}

/// The main loop: draw, wait briefly for a key, feed replies and time, repeat.
pub fn run_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    worker: &mut Worker,
    interrupted: impl Fn() -> bool,
) -> std::io::Result<Ending>
where
    B::Error: Into<std::io::Error>,
{
    let frame = Duration::from_millis(25);
    let mut last = Instant::now();
    loop {
        terminal.draw(|f| view::draw(f, app)).map_err(Into::into)?;
        if app.quit {
            return Ok(Ending::Quit);
        }
        if interrupted() {
            return Ok(Ending::Signal);
        }
        if event::poll(frame)? {
            // Take every key already queued before drawing again.
            loop {
                match event::read()? {
                    TermEvent::Key(k) => app.handle(Msg::Key(k)),
                    TermEvent::Resize(..) => terminal.autoresize().map_err(Into::into)?,
                    _ => {}
                }
                if !event::poll(Duration::ZERO)? {
                    break;
                }
            }
        }
        pump(app, worker);
        let ms = last.elapsed().as_millis() as u64;
        if ms > 0 {
            last += Duration::from_millis(ms);
            app.handle(Msg::Tick(ms));
            pump(app, worker);
        }
    }
}
