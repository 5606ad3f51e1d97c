//! A host in the test's own process, started as `tomteach host` starts one, for the tests
//! that drive it through its socket (`tests/it/live_host.rs`, `live_conn.rs`,
//! `live_privacy.rs`, `live_words.rs`, `rulebook.rs`). Each test file uses what it needs.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use tomteach::live::acceptor::Limits;
use tomteach::live::access::Access;
use tomteach::live::host::{Host, HostOptions};
use tomteach::live::socket::Listening;
use tomteach::live::worker::{LiveSession, Worker};
use tomteach::persist::store::Store;
use tomteach::sim::scenario::Scenario;
use tomteach::sim::session::{SessionView, Shown};
use tomteach::sim::Session;

/// A test host's options: the session `pilot`, its owner only, simulated seats unpaced,
/// the default limits.
pub fn options(demo: bool, log: Option<PathBuf>) -> HostOptions {
    HostOptions {
        name: "pilot".into(),
        demo,
        access: Access::owner_only(),
        pace_ms: 0,
        log,
        max_watchers: 64,
        limits: Limits::default(),
    }
}

/// Hosts `session` on `listening`: its view and what its history has shown, the session
/// in a worker (autosaving to `store`, if any).
pub fn start(
    session: Session,
    scenario: Scenario,
    store: Option<Store>,
    listening: Listening,
    options: HostOptions,
) -> Host {
    let view = SessionView::of(&session);
    let mut shown = Shown::default();
    shown.absorb(session.history(), &view);
    let worker = Worker::spawn(LiveSession {
        session,
        scenario: scenario.clone(),
        store,
    });
    Host::start(options, listening, worker, scenario, view, shown).unwrap()
}

/// A host running in a thread of its own, pumped until [`Running::end`].
pub struct Running {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    /// Where it listens.
    pub socket: PathBuf,
}

impl Running {
    /// Runs the host `make` builds (in the thread) on `socket`, calling `each` after every
    /// pump.
    pub fn spawn(
        socket: PathBuf,
        make: impl FnOnce() -> Host + Send + 'static,
        mut each: impl FnMut(&Host) + Send + 'static,
    ) -> Running {
        let stop = Arc::new(AtomicBool::new(false));
        let flag = Arc::clone(&stop);
        let thread = std::thread::spawn(move || {
            let mut host = make();
            while host.pump(Duration::from_millis(5)) {
                each(&host);
                if flag.load(Ordering::SeqCst) {
                    host.end("test over");
                }
            }
        });
        Running {
            stop,
            thread: Some(thread),
            socket,
        }
    }

    /// Ends the session ("test over") and waits for the host's thread.
    pub fn end(mut self) {
        self.stop.store(true, Ordering::SeqCst);
        self.thread.take().unwrap().join().unwrap();
    }
}
