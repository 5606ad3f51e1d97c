//! The main loop of `tomteach demo --compare A,B`: two sessions, each with its own worker,
//! drawn side by side ([`panes::compare`](super::panes::compare)). Every key goes to both,
//! and they play in step: a session ahead by a round waits for the other, so the class
//! compares them round by round.

use std::path::Path;
use std::time::Duration;

use ratatui::crossterm::event::KeyEvent;
use ratatui::Frame;

use super::app::{App, Msg};
use super::args::ConsoleSetup;
use super::driver::Driver;
use super::panes::compare::Compare;
use super::terminal::{Opened, Watchdog};
use super::worker::Worker;
use super::{launch, pump, ConsoleError, Ending, LaunchError};

/// The two apps and their workers.
pub type Pair = ([App; 2], [Worker; 2]);

/// Builds both sessions (autosaved where a save is given).
pub fn launch_pair(
    setups: [ConsoleSetup; 2],
    saves: [Option<&Path>; 2],
) -> Result<Pair, LaunchError> {
    let [a, b] = setups;
    let (app_a, worker_a) = launch(a, None, saves[0])?;
    let (app_b, worker_b) = launch(b, None, saves[1])?;
    Ok(([app_a, app_b], [worker_a, worker_b]))
}

/// Time for each session: a session ahead of the other by a round waits for it (unless the
/// other is finished).
pub fn tick(apps: &mut [App; 2], ms: u64) {
    let rounds = [apps[0].view().round, apps[1].view().round];
    for (i, app) in apps.iter_mut().enumerate() {
        let other = rounds[1 - i];
        if rounds[i] <= other || other > app.view().rounds {
            app.handle(Msg::Tick(ms));
        }
    }
}

/// The two sessions side by side, each with its session thread (both ring the loop).
pub struct Paired<'a> {
    pub apps: &'a mut [App; 2],
    pub workers: &'a mut [Worker; 2],
}

impl Driver for Paired<'_> {
    fn draw(&self, frame: &mut Frame) {
        frame.render_widget(Compare([&self.apps[0], &self.apps[1]]), frame.area())
    }
    fn tick(&mut self, ms: u64) {
        tick(self.apps, ms)
    }
    fn key(&mut self, key: KeyEvent) {
        self.apps.iter_mut().for_each(|a| a.handle(Msg::Key(key)))
    }
    fn pump(&mut self) -> bool {
        let mut moved = false;
        for (app, worker) in self.apps.iter_mut().zip(self.workers.iter_mut()) {
            moved |= pump(app, worker);
        }
        moved
    }
    fn wake_in(&self) -> Option<Duration> {
        self.apps.iter().filter_map(App::wake_in).min()
    }
    fn moving(&self) -> bool {
        self.apps.iter().any(App::moving)
    }
    fn over(&self) -> Option<Ending> {
        let ended: Vec<Ending> = self.apps.iter().filter_map(App::ending).collect();
        match ended.as_slice() {
            [] => None,
            _ if ended.contains(&Ending::Failed) => Some(Ending::Failed),
            [first, ..] => Some(*first),
        }
    }
}

/// Opens both sessions on the real terminal until `q` (then `y`), a signal or a hang-up.
pub fn run_compare(
    setups: [ConsoleSetup; 2],
    saves: [Option<&Path>; 2],
) -> Result<Ending, ConsoleError> {
    let watchdog = Watchdog::start().map_err(ConsoleError::Io)?;
    let mut opened = Opened::open(Some(&watchdog)).map_err(ConsoleError::Io)?;
    let (mut apps, mut workers) = launch_pair(setups, saves).map_err(ConsoleError::Input)?;
    // A signal or a hang-up stops both and writes both final saves.
    for worker in &workers {
        watchdog.watch(worker.stopper());
        worker.bell().on_ring(opened.events.ring());
    }
    let result = opened.run(&mut Paired {
        apps: &mut apps,
        workers: &mut workers,
    });
    opened.close(&result);
    for (app, worker) in apps.iter_mut().zip(workers.iter_mut()) {
        if saves.iter().any(Option::is_some) {
            app.request_save(None);
            super::settle(app, worker);
        }
    }
    match result {
        Ok(Ending::Failed) => Err(ConsoleError::Failed(
            apps.iter()
                .find_map(|a| a.failure())
                .unwrap_or_default()
                .to_string(),
        )),
        other => other.map_err(ConsoleError::Io),
    }
}
