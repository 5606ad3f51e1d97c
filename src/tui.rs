//! The interactive teaching console, above [`crate::sim`] and never named by it.
//!
//! * [`app`] — the state machine (`App::handle(Msg)`), no drawing, no I/O;
//! * [`view`] and [`panes`] — drawing into any ratatui backend;
//! * [`worker`] — the thread that owns the session so the UI never blocks on computation;
//! * [`theme`], [`keymap`], [`setup`], [`args`] (the session flags), [`terminal`].
//!
//! The main loop is generic over the backend and the input: the real terminal here, a
//! `TestBackend` and scripted keys in tests.
//!
//! Ways out of [`run`]: `q` (exit 0, after a final save); a signal or a hang-up, handled by
//! the [`terminal::Watchdog`] even when the main loop is stuck (final save, exit 130 within
//! [`terminal::EXIT_WITHIN`]); a session that cannot go on (its thread panicked, a
//! simulated seat cannot move), shown on screen until a key, then exit 1 with the message.

pub mod app;
pub mod args;
pub mod compare;
pub mod hosting;
pub mod join;
pub mod keymap;
pub mod narrate;
pub mod options;
pub mod panes;
pub mod setup;
pub mod terminal;
pub mod theme;
pub mod view;
pub use crate::live::worker;

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::backend::Backend;
use ratatui::crossterm::event::Event as TermEvent;
use ratatui::Terminal;

use crate::core::reduction::EmdMeter;
use crate::live::worker::{LiveSession, SessionView, Worker};
use app::{App, Msg};
use args::ConsoleSetup;
use terminal::{Input, Polled, Watchdog, Why};

use crate::persist::store::Store;
use crate::sim::session::Session;

/// How the console ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Quit,
    /// SIGHUP, SIGTERM or SIGINT.
    Signal,
    /// The terminal went away.
    HungUp,
    /// The session could not go on ([`App::failure`] says why).
    Failed,
}

/// A console error: bad settings (exit 2), a terminal failure, or a session that could
/// not go on (exit 1).
#[derive(Debug)]
pub enum ConsoleError {
    Input(String),
    Io(std::io::Error),
    Failed(String),
}

/// Builds the app and its worker for a setup (no terminal involved, no autosave).
pub fn start(setup: ConsoleSetup) -> Result<(App, Worker), String> {
    launch(setup, None, None)
}

/// Builds the app and its worker: a new session from the setup, or `resumed` (whose
/// scenario the setup then carries), autosaved to `save` if given. A new session's first
/// events go to the log and its first save is written before anything is played.
pub fn launch(
    mut setup: ConsoleSetup,
    resumed: Option<Session>,
    save: Option<&Path>,
) -> Result<(App, Worker), String> {
    let mut store = save
        .map(Store::open)
        .transpose()
        .map_err(|e| e.to_string())?;
    let fresh = resumed.is_none();
    let meter = Arc::new(EmdMeter::default());
    let session = match resumed {
        Some(mut s) => {
            s.set_emd_meter(Arc::clone(&meter));
            s
        }
        None => Session::new_metered(setup.config.clone(), Some(Arc::clone(&meter)))
            .map_err(|e| e.to_string())?,
    };
    if fresh {
        if let Some(st) = store.as_mut() {
            worker::writing(|| st.record(&session, &setup.scenario, session.history()))
                .map_err(|e| e.to_string())?;
        }
    }
    setup.config = session.config().clone();
    let view = SessionView::of(&session);
    let mut app = App::new(setup.scenario.clone(), setup.config, view, setup.options);
    app.emd_meter = Some(meter);
    app.replay(session.history());
    let live = LiveSession {
        session,
        scenario: setup.scenario,
        store,
    };
    Ok((app, Worker::spawn(live)))
}

/// Drains the app's commands into the worker and the worker's ready replies into the app.
/// Returns whether anything went either way.
pub fn pump(app: &mut App, worker: &mut Worker) -> bool {
    let mut moved = false;
    for c in app.take_commands() {
        worker.send(c);
        moved = true;
    }
    while let Some(r) = worker.try_recv() {
        app.handle(Msg::Worker(r));
        moved = true;
    }
    moved
}

/// How often the console is drawn while nothing happens (no key, no reply, nothing
/// computing): often enough for what moves with time alone, such as a message fading.
const IDLE_REDRAW: Duration = Duration::from_millis(250);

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

/// Opens the console on the real terminal (see [`launch`]); on every way out — quit,
/// SIGHUP, SIGTERM, a terminal error — the autosave is written once more.
pub fn run(
    setup: ConsoleSetup,
    resumed: Option<Session>,
    save: Option<&Path>,
    resume_with: Option<terminal::ResumeWith>,
) -> Result<Ending, ConsoleError> {
    let watchdog = Watchdog::start().map_err(ConsoleError::Io)?;
    if let Some(resume) = resume_with {
        watchdog.resume_with(resume);
    }
    let mut input = terminal::TtyInput::open().map_err(ConsoleError::Io)?;
    let mut guard = terminal::TerminalGuard::enter().map_err(ConsoleError::Io)?;
    let (mut app, mut worker) = launch(setup, resumed, save).map_err(ConsoleError::Input)?;
    watchdog.watch(worker.stopper());
    let autosave = save.is_some();
    let result = run_loop(
        &mut guard.terminal,
        &mut app,
        &mut worker,
        &mut input,
        || watchdog.begun(),
    );
    match &result {
        // The watchdog has begun: it ends the process.
        Ok(Ending::Signal) => watchdog.park(Why::HungUp),
        Ok(Ending::HungUp) => watchdog.park(Why::HungUp),
        // A write or read that failed because the terminal went away.
        Err(_) if watchdog.begun() || input.hung_up() => watchdog.park(Why::HungUp),
        _ => {}
    }
    drop(guard);
    if autosave {
        if worker.in_flight() > 0 {
            // Not through `stdio`: a closed stderr must not end the process before the save.
            use std::io::Write;
            let _ = writeln!(std::io::stderr(), "tomteach: {}", finishing(&app));
        }
        app.request_save(None);
        settle(&mut app, &mut worker);
    }
    if watchdog.begun() {
        // A signal came while saving: the watchdog ends the process.
        watchdog.park(Why::HungUp);
    }
    match result {
        Ok(Ending::Failed) => Err(ConsoleError::Failed(
            app.failure.clone().unwrap_or_default(),
        )),
        other => other.map_err(ConsoleError::Io),
    }
}

/// What the last save waits for when the console closes while a step is being computed:
/// the step, and, when it is computing full-belief EMDs, how long each should take.
fn finishing(app: &App) -> String {
    match app.emd_meter.as_ref().and_then(|m| m.current()) {
        Some(run) => format!(
            "saving once the step under way is done (it is computing exact EMDs of {}×{} particles, about {:.0} s each)",
            run.sources,
            run.targets,
            run.estimate_s.max(1.0)
        ),
        None => "saving once the step under way is done".into(),
    }
}

/// The main loop: draw, wait briefly for input, feed replies and time, repeat. Ends on
/// quit, on a failure once it was shown and a key pressed, when the input hangs up, or
/// when `stopping` says so (then nothing more is drawn).
pub fn run_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    worker: &mut Worker,
    input: &mut impl Input,
    stopping: impl Fn() -> bool,
) -> std::io::Result<Ending>
where
    B::Error: std::error::Error + Send + Sync + 'static,
{
    let frame = Duration::from_millis(25);
    let mut last = Instant::now();
    // Drawn at once after a key, a resize or a reply, at the frame rate while something is
    // computing (its spinner and progress move), and otherwise every IDLE_REDRAW.
    let mut drawn: Option<Instant> = None;
    let mut touched = true;
    loop {
        if stopping() {
            return Ok(Ending::Signal);
        }
        if touched || app.busy > 0 || drawn.is_none_or(|at| at.elapsed() >= IDLE_REDRAW) {
            terminal
                .draw(|f| view::draw(f, app))
                .map_err(std::io::Error::other)?;
            drawn = Some(Instant::now());
            touched = false;
        }
        if app.quit {
            return Ok(if app.failure.is_some() {
                Ending::Failed
            } else {
                Ending::Quit
            });
        }
        // Nothing in flight and no simulated seat to pace: only a key can change anything,
        // and the wait ends at once for one.
        let idle = app.busy == 0 && (app.paused || !app.view.awaits_simulated());
        match input.wait(if idle { IDLE_REDRAW } else { frame })? {
            Polled::Events(events) => {
                touched = true;
                for e in events {
                    match e {
                        TermEvent::Key(k) => app.handle(Msg::Key(k)),
                        TermEvent::Resize(..) => {
                            terminal.autoresize().map_err(std::io::Error::other)?
                        }
                        _ => {}
                    }
                }
            }
            Polled::Idle => {}
            Polled::HungUp => return Ok(Ending::HungUp),
        }
        touched |= pump(app, worker);
        let ms = last.elapsed().as_millis() as u64;
        if ms > 0 {
            last += Duration::from_millis(ms);
            app.handle(Msg::Tick(ms));
            touched |= pump(app, worker);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::reduction::EmdRun;
    use crate::tui::args::SessionArgs;

    #[test]
    fn closing_during_a_full_emd_says_what_the_last_save_waits_for() {
        let args = SessionArgs {
            particles: Some(100),
            rounds: Some(2),
            ..SessionArgs::default()
        };
        let (app, _worker) = start(args.resolve().unwrap()).unwrap();
        assert_eq!(finishing(&app), "saving once the step under way is done");
        let meter = app.emd_meter.as_ref().expect("the console's meter");
        meter.set(Some(EmdRun {
            sources: 5000,
            targets: 3522,
            estimate_s: 3.4,
            started: Instant::now(),
            progress: None,
        }));
        assert_eq!(
            finishing(&app),
            "saving once the step under way is done (it is computing exact EMDs of \
             5000×3522 particles, about 3 s each)"
        );
    }
}
