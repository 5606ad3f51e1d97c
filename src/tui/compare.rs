//! The main loop of `tomteach demo --compare A,B`: two sessions, each with its own worker,
//! drawn side by side ([`panes::compare`](super::panes::compare)). Every key goes to both,
//! and they play in step: a session ahead by a round waits for the other, so the class
//! compares them round by round.

use std::path::Path;
use std::time::{Duration, Instant};

use ratatui::backend::Backend;
use ratatui::crossterm::event::Event as TermEvent;
use ratatui::Terminal;

use super::app::{App, Msg};
use super::args::ConsoleSetup;
use super::panes::compare::Compare;
use super::terminal::{self, Input, Polled, Watchdog, Why};
use super::worker::Worker;
use super::{launch, pump, ConsoleError, Ending};

/// The two apps and their workers.
pub type Pair = ([App; 2], [Worker; 2]);

/// Builds both sessions (autosaved where a save is given).
pub fn launch_pair(setups: [ConsoleSetup; 2], saves: [Option<&Path>; 2]) -> Result<Pair, String> {
    let [a, b] = setups;
    let (app_a, worker_a) = launch(a, None, saves[0])?;
    let (app_b, worker_b) = launch(b, None, saves[1])?;
    Ok(([app_a, app_b], [worker_a, worker_b]))
}

/// Time for each session: a session ahead of the other by a round waits for it (unless the
/// other is finished).
pub fn tick(apps: &mut [App; 2], ms: u64) {
    let rounds = [apps[0].view.round, apps[1].view.round];
    for (i, app) in apps.iter_mut().enumerate() {
        let other = rounds[1 - i];
        if rounds[i] <= other || other > app.view.rounds {
            app.handle(Msg::Tick(ms));
        }
    }
}

/// Opens both sessions on the real terminal until `q` (then `y`), a signal or a hang-up.
pub fn run_compare(
    setups: [ConsoleSetup; 2],
    saves: [Option<&Path>; 2],
) -> Result<Ending, ConsoleError> {
    let watchdog = Watchdog::start().map_err(ConsoleError::Io)?;
    let mut input = terminal::TtyInput::open().map_err(ConsoleError::Io)?;
    let mut guard = terminal::TerminalGuard::enter().map_err(ConsoleError::Io)?;
    let (mut apps, mut workers) = launch_pair(setups, saves).map_err(ConsoleError::Input)?;
    // A signal or a hang-up stops both and writes both final saves.
    for worker in &workers {
        watchdog.watch(worker.stopper());
    }
    let result = run_loop(
        &mut guard.terminal,
        &mut apps,
        &mut workers,
        &mut input,
        || watchdog.begun(),
    );
    if matches!(result, Ok(Ending::Signal | Ending::HungUp)) || input.hung_up() {
        watchdog.park(Why::HungUp);
    }
    drop(guard);
    for (app, worker) in apps.iter_mut().zip(workers.iter_mut()) {
        if saves.iter().any(Option::is_some) {
            app.request_save(None);
            super::settle(app, worker);
        }
    }
    match result {
        Ok(Ending::Failed) => Err(ConsoleError::Failed(
            apps.iter()
                .find_map(|a| a.failure.clone())
                .unwrap_or_default(),
        )),
        other => other.map_err(ConsoleError::Io),
    }
}

fn run_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    apps: &mut [App; 2],
    workers: &mut [Worker; 2],
    input: &mut impl Input,
    stopping: impl Fn() -> bool,
) -> std::io::Result<Ending>
where
    B::Error: std::error::Error + Send + Sync + 'static,
{
    let frame = Duration::from_millis(25);
    let mut last = Instant::now();
    loop {
        if stopping() {
            return Ok(Ending::Signal);
        }
        terminal
            .draw(|f| f.render_widget(Compare([&apps[0], &apps[1]]), f.area()))
            .map_err(std::io::Error::other)?;
        if apps.iter().any(|a| a.quit) {
            return Ok(if apps.iter().any(|a| a.failure.is_some()) {
                Ending::Failed
            } else {
                Ending::Quit
            });
        }
        match input.wait(frame)? {
            Polled::Events(events) => {
                for e in events {
                    match e {
                        TermEvent::Key(k) => apps.iter_mut().for_each(|a| a.handle(Msg::Key(k))),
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
        for (app, worker) in apps.iter_mut().zip(workers.iter_mut()) {
            pump(app, worker);
        }
        let ms = last.elapsed().as_millis() as u64;
        if ms > 0 {
            last += Duration::from_millis(ms);
            tick(apps, ms);
            for (app, worker) in apps.iter_mut().zip(workers.iter_mut()) {
                pump(app, worker);
            }
        }
    }
}
