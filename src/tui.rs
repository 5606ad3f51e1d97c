//! The interactive teaching console, above [`crate::sim`] and never named by it.
//!
//! * [`app`] — the state machine (`App::handle(Msg)`), no drawing, no I/O;
//! * [`view`] and [`panes`] — drawing into any ratatui backend;
//! * [`worker`] — the thread that owns the session so the UI never blocks on computation;
//! * [`theme`], [`keymap`], [`setup`], [`args`] (the session flags), [`terminal`].
//!
//! Every screen runs the one event loop of [`driver`]; the console's own is fed by
//! [`Console`]. The loop is generic over the backend and fed by a channel: the real
//! terminal here, a `TestBackend` and scripted keys in tests.
//!
//! Ways out of [`run`]: `q` (exit 0, after a final save); a signal or a hang-up, handled by
//! the [`terminal::Watchdog`] even when the main loop is stuck (final save, exit 130 within
//! [`terminal::EXIT_WITHIN`]); a session that cannot go on (its thread panicked, a
//! simulated seat cannot move), shown on screen until a key, then exit 1 with the message.

pub mod app;
pub mod args;
pub mod compare;
pub mod driver;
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
use std::time::Duration;

use ratatui::crossterm::event::KeyEvent;
use ratatui::Frame;

use crate::core::reduction::EmdMeter;
use crate::live::worker::{LiveSession, SessionView, Worker};
use app::{App, Msg};
use args::ConsoleSetup;
pub use driver::Ending;
use driver::{Driver, Events};
use terminal::{Opened, Watchdog, Why};

use crate::live::socket::SocketError;
use crate::persist::save::SaveError;
use crate::persist::store::Store;
use crate::sim::session::{Session, SessionError};

/// Why a screen could not be opened on its session: the autosave, the session's settings,
/// or (for a host) its socket. Bad input: exit 2.
#[derive(Debug, thiserror::Error)]
pub enum LaunchError {
    #[error(transparent)]
    Save(#[from] SaveError),
    #[error(transparent)]
    Session(#[from] SessionError),
    #[error(transparent)]
    Socket(#[from] SocketError),
}

/// A console error: a screen that could not be opened (exit 2), a terminal failure, or a
/// session that could not go on (exit 1, with the session thread's reason).
#[derive(Debug)]
pub enum ConsoleError {
    Input(LaunchError),
    Io(std::io::Error),
    Failed(String),
}

/// Builds the app and its worker for a setup (no terminal involved, no autosave).
pub fn start(setup: ConsoleSetup) -> Result<(App, Worker), LaunchError> {
    launch(setup, None, None)
}

/// Builds the app and its worker: a new session from the setup, or `resumed` (whose
/// scenario the setup then carries), autosaved to `save` if given. A new session's first
/// events go to the log and its first save is written before anything is played.
pub fn launch(
    mut setup: ConsoleSetup,
    resumed: Option<Session>,
    save: Option<&Path>,
) -> Result<(App, Worker), LaunchError> {
    let mut store = save.map(Store::open).transpose()?;
    let fresh = resumed.is_none();
    let meter = Arc::new(EmdMeter::default());
    let session = match resumed {
        Some(mut s) => {
            s.set_emd_meter(Arc::clone(&meter));
            s
        }
        None => Session::new_metered(setup.config.clone(), Some(Arc::clone(&meter)))?,
    };
    if fresh {
        if let Some(st) = store.as_mut() {
            worker::writing(|| st.record(&session, &setup.scenario, session.history()))?;
        }
    }
    setup.config = session.config().clone();
    let view = SessionView::of(&session);
    let mut app =
        App::new(setup.scenario.clone(), setup.config, view, setup.options).metered(meter);
    app.replay(session.history());
    let live = LiveSession {
        session,
        scenario: setup.scenario,
        store,
    };
    Ok((app, Worker::spawn(live)))
}

/// Drains the app's commands into the worker and the worker's ready replies into the app,
/// until neither has more (a reply can make the app ask for more). Returns whether anything
/// went either way.
pub fn pump(app: &mut App, worker: &mut Worker) -> bool {
    let mut moved = false;
    loop {
        let mut now = false;
        for c in app.take_commands() {
            worker.send(c);
            now = true;
        }
        while let Some(r) = worker.try_recv() {
            app.handle(Msg::Worker(r));
            now = true;
        }
        if !now {
            return moved;
        }
        moved = true;
    }
}

/// The console's own session: its app, and the session thread it drives (which rings the
/// loop with every reply).
pub struct Console<'a> {
    pub app: &'a mut App,
    pub worker: &'a mut Worker,
}

impl<'a> Console<'a> {
    pub fn new(app: &'a mut App, worker: &'a mut Worker, events: &Events) -> Self {
        worker.bell().on_ring(events.ring());
        Console { app, worker }
    }
}

impl Driver for Console<'_> {
    fn draw(&self, frame: &mut Frame) {
        view::draw(frame, self.app)
    }
    fn tick(&mut self, ms: u64) {
        self.app.handle(Msg::Tick(ms))
    }
    fn key(&mut self, key: KeyEvent) {
        self.app.handle(Msg::Key(key))
    }
    fn pump(&mut self) -> bool {
        pump(self.app, self.worker)
    }
    fn wake_in(&self) -> Option<Duration> {
        self.app.wake_in()
    }
    fn moving(&self) -> bool {
        self.app.moving()
    }
    fn over(&self) -> Option<Ending> {
        self.app.ending()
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
    let mut opened = Opened::open(Some(&watchdog)).map_err(ConsoleError::Io)?;
    let (mut app, mut worker) = launch(setup, resumed, save).map_err(ConsoleError::Input)?;
    watchdog.watch(worker.stopper());
    let autosave = save.is_some();
    let result = opened.run(&mut Console::new(&mut app, &mut worker, &opened.events));
    opened.close(&result);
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
            app.failure().unwrap_or_default().to_string(),
        )),
        other => other.map_err(ConsoleError::Io),
    }
}

/// What the last save waits for when the console closes while a step is being computed:
/// the step, and, when it is computing full-belief EMDs, how long each should take.
fn finishing(app: &App) -> String {
    match app.link().emd_meter.as_ref().and_then(|m| m.current()) {
        Some(run) => format!(
            "saving once the step under way is done (it is computing exact EMDs of {}×{} particles, about {:.0} s each)",
            run.sources,
            run.targets,
            run.estimate_s.max(1.0)
        ),
        None => "saving once the step under way is done".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::reduction::EmdRun;
    use crate::tui::args::SessionArgs;
    use std::time::Instant;

    #[test]
    fn closing_during_a_full_emd_says_what_the_last_save_waits_for() {
        let args = SessionArgs {
            particles: Some(100),
            rounds: Some(2),
            ..SessionArgs::default()
        };
        let (app, _worker) = start(args.resolve().unwrap()).unwrap();
        assert_eq!(finishing(&app), "saving once the step under way is done");
        let meter = app.link().emd_meter.as_ref().expect("the console's meter");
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
