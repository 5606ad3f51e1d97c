//! The worker: a thread that owns the [`Session`], so selection, statements and metrics
//! run off the input path. The UI sends [`Command`]s (an actor's intent goes through the
//! session's rulebook, and a refusal comes back typed, [`Reply::Refused`]); every command gets exactly one
//! [`Reply`] carrying the events that followed and a fresh [`SessionView`].
//!
//! Tests and the headless player drive it synchronously: send, then
//! [`Worker::wait_idle`] collects the replies of everything in flight.
//!
//! With a [`Store`], the worker autosaves: after every command that changed the session
//! (an applied constraint, a can't-tell, a seat switched) it appends the new events to the
//! event log and rewrites the save atomically. The save on disk therefore always holds the
//! last completed step, even while the next one is being computed.
//!
//! Ending from outside: a [`Stopper`] (taken with [`Worker::stopper`]) asks the thread to
//! stop between commands and write a final save; whoever asked waits for it with a bound
//! ([`Stopper::wait_saved`]) and, before ending the process, takes [`hold_store_writes`]
//! so that no save or log write is cut in half. A command that panics ends the thread
//! with [`Reply::Failed`]; the session it was changing is not saved (it may be half
//! changed), so the autosave of the last completed step stands.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender, TryRecvError};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, TryLockError};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::bell::Bell;
use crate::persist::paths::new_save_path;
use crate::persist::save::{self, SaveError};
use crate::persist::store::Store;
use crate::sim::scenario::Scenario;
use crate::sim::session::{Acted, Actor, Event, Intent, Refusal, Session, SessionConfig};
pub use crate::sim::session::{SeatView, SessionView};

/// What the UI asks of the session.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// An actor's intent, through the session's rulebook ([`Session::act`]): a step, a
    /// hand-off read, a seat switched, or a composed query's predicted value.
    Act(Actor, Intent),
    /// Start over with a new configuration on a scenario, autosaved to the file given, or
    /// (`None`) to a new file in the autosave's directory.
    Restart(Box<(Scenario, SessionConfig, Option<PathBuf>)>),
    /// Save now: to the given file, or (`None`) to the autosave.
    Save(Option<PathBuf>),
}

impl Command {
    /// Whether it gives the pending step its answer (a person's or a simulated seat's).
    pub fn is_step(&self) -> bool {
        matches!(self, Command::Act(_, i) if i.is_answer() || *i == Intent::Simulate)
    }
}

/// The answer to one command.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    Update {
        events: Vec<Event>,
        view: Box<SessionView>,
    },
    Score {
        seat: usize,
        direction: Vec<f64>,
        removed_mass: Option<f64>,
    },
    /// A save was written (`Ok` with its path) or failed.
    Saved(Result<PathBuf, SaveFailed>),
    /// The rulebook refused the intent (named by its tag, [`Intent::name`]); the session
    /// is unchanged.
    Refused {
        refusal: Refusal,
        action: &'static str,
        view: Box<SessionView>,
    },
    /// The command failed; the session is unchanged.
    Error {
        message: String,
        view: Box<SessionView>,
    },
    /// The session thread stopped (a command panicked, or the thread is gone): nothing
    /// more will be answered. The autosave holds the last completed step.
    Failed(String),
}

/// A save the session thread did not write.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SaveFailed {
    /// The final save of a session without an autosave.
    #[error("autosave is off")]
    AutosaveOff,
    /// Shared: a reply and the stop outcome may both hold it.
    #[error(transparent)]
    Write(Arc<SaveError>),
    /// A command panicked (the panic's message and place): the session, maybe half
    /// changed, is dropped unsaved.
    #[error("the session thread panicked: {0}")]
    Panicked(String),
}

/// Two failures are the same when they are the same kind and say the same (a
/// [`SaveError`] holds an `io::Error`, which has no equality).
impl PartialEq for SaveFailed {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (SaveFailed::AutosaveOff, SaveFailed::AutosaveOff) => true,
            (SaveFailed::Panicked(a), SaveFailed::Panicked(b)) => a == b,
            (SaveFailed::Write(a), SaveFailed::Write(b)) => {
                Arc::ptr_eq(a, b) || a.to_string() == b.to_string()
            }
            _ => false,
        }
    }
}

impl From<SaveError> for SaveFailed {
    fn from(e: SaveError) -> Self {
        SaveFailed::Write(Arc::new(e))
    }
}

/// The name of the thread that owns the session.
pub const SESSION_THREAD: &str = "tomteach-session";

/// Held by every save and log write, so that the process can end between writes.
static STORE_WRITES: Mutex<()> = Mutex::new(());

/// Runs a save or log write under the store-write lock (see [`hold_store_writes`]).
pub(crate) fn writing<T>(write: impl FnOnce() -> T) -> T {
    let _guard = STORE_WRITES.lock().unwrap_or_else(|e| e.into_inner());
    write()
}

/// Waits (until `deadline`) for any save or log write under way to finish and keeps new
/// ones from starting while the guard lives; `None` if a write is still going at the
/// deadline. Taken just before the process ends.
pub fn hold_store_writes(deadline: Instant) -> Option<MutexGuard<'static, ()>> {
    loop {
        match STORE_WRITES.try_lock() {
            Ok(guard) => return Some(guard),
            Err(TryLockError::Poisoned(e)) => return Some(e.into_inner()),
            Err(TryLockError::WouldBlock) if Instant::now() >= deadline => return None,
            Err(TryLockError::WouldBlock) => std::thread::sleep(Duration::from_millis(5)),
        }
    }
}

/// What the session thread is sent: a command, or a wake-up to look at a stop request.
enum Job {
    Run(Command),
    Stop,
}

#[derive(Default)]
struct StopState {
    requested: AtomicBool,
    /// The final save's outcome, once the thread has stopped.
    saved: Mutex<Option<Result<PathBuf, SaveFailed>>>,
    done: Condvar,
    /// The way to the thread, shared by the [`Worker`] (which closes it when dropped, so
    /// the thread ends after its current step) and its stoppers (which wake the thread,
    /// waiting for a command, to stop it).
    jobs: Mutex<Option<Sender<Job>>>,
}

impl StopState {
    fn finish(&self, outcome: Result<PathBuf, SaveFailed>) {
        let mut saved = self.saved.lock().unwrap_or_else(|e| e.into_inner());
        *saved = Some(outcome);
        self.done.notify_all();
    }
}

/// Asks a session thread to stop between commands and write its final save.
#[derive(Clone)]
pub struct Stopper(Arc<StopState>);

impl Stopper {
    /// The thread finishes the command it is running (if any), answers no more and writes
    /// the final save.
    pub fn request(&self) {
        self.0.requested.store(true, Ordering::SeqCst);
        if let Some(jobs) = self
            .0
            .jobs
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
        {
            let _ = jobs.send(Job::Stop);
        }
    }

    /// Waits until `deadline` for the final save: its outcome, or `None` if the thread is
    /// still computing (then the autosave of the last completed step stands).
    pub fn wait_saved(&self, deadline: Instant) -> Option<Result<PathBuf, SaveFailed>> {
        let mut saved = self.0.saved.lock().unwrap_or_else(|e| e.into_inner());
        loop {
            if let Some(outcome) = saved.as_ref() {
                return Some(outcome.clone());
            }
            let left = deadline.checked_duration_since(Instant::now())?;
            saved = self
                .0
                .done
                .wait_timeout(saved, left)
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
    }
}

/// The text of a panic's payload.
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic".to_string()
    }
}

std::thread_local! {
    /// Where the session thread panicked, recorded by [`quiet_session_panics`]'s hook.
    static PANIC_AT: std::cell::RefCell<Option<String>> = const { std::cell::RefCell::new(None) };
}

/// Replaces the panic hook so that a panic on the session thread prints nothing (the
/// terminal is in raw mode on the alternate screen; the console reports the failure
/// itself) and leaves the terminal alone; panics elsewhere go to the previous hook.
pub fn quiet_session_panics() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() == Some(SESSION_THREAD) {
            let at = info
                .location()
                .map(|l| format!("{}:{}", l.file(), l.line()));
            PANIC_AT.with(|p| *p.borrow_mut() = at);
        } else {
            previous(info);
        }
    }));
}

/// The live session, as the worker thread owns it: the session, the scenario it is played
/// on and its autosave.
pub struct LiveSession {
    pub session: Session,
    pub scenario: Scenario,
    pub store: Option<Store>,
}

/// Runs one command against the session and autosaves what changed (the worker thread's
/// body; also usable inline).
pub fn execute(live: &mut LiveSession, command: Command) -> Reply {
    let LiveSession {
        session,
        scenario,
        store,
    } = live;
    let result = match command {
        Command::Save(path) => {
            return Reply::Saved(match path {
                Some(path) => writing(|| save::write(&path, session, scenario))
                    .map(|()| path)
                    .map_err(SaveFailed::from),
                None => final_save(session, scenario, store.as_mut()),
            });
        }
        Command::Act(actor, intent) => match (intent.name(), session.act(actor, intent)) {
            (_, Ok(Acted::Events(events))) => Ok(events),
            (
                _,
                Ok(Acted::Scored {
                    seat,
                    direction,
                    removed_mass,
                }),
            ) => {
                return Reply::Score {
                    seat,
                    direction,
                    removed_mass,
                }
            }
            (_, Err(Refusal::Failed(e))) => Err(e),
            (action, Err(refusal)) => {
                return Reply::Refused {
                    refusal,
                    action,
                    view: Box::new(SessionView::of(session)),
                }
            }
        },
        Command::Restart(restart) => {
            let (new_scenario, config, to) = *restart;
            match Session::new_metered(config, session.emd_meter().cloned()) {
                Ok(s) => {
                    *session = s;
                    *scenario = new_scenario;
                    let to = to.or_else(|| {
                        let st = store.as_ref()?;
                        let dir = st.path().parent().map(PathBuf::from).unwrap_or_default();
                        Some(new_save_path(&dir))
                    });
                    if let Some(to) = to {
                        let opened = match store.as_mut() {
                            Some(st) => writing(|| st.switch(&to)),
                            None => Store::open(&to).map(|st| *store = Some(st)),
                        };
                        if let Err(e) = opened {
                            *store = None;
                            return Reply::Error {
                                message: format!("autosave stopped: {e}"),
                                view: Box::new(SessionView::of(session)),
                            };
                        }
                    }
                    Ok(session.history().to_vec())
                }
                Err(e) => Err(e),
            }
        }
    };
    let saved = match (&result, store.as_mut()) {
        (Ok(events), Some(st)) => writing(|| st.record(session, scenario, events)),
        _ => Ok(()),
    };
    let view = Box::new(SessionView::of(session));
    match (result, saved) {
        (Ok(_), Err(e)) => Reply::Error {
            message: format!("autosave failed: {e}"),
            view,
        },
        (Ok(events), Ok(())) => Reply::Update { events, view },
        (Err(e), _) => Reply::Error {
            message: e.to_string(),
            view,
        },
    }
}

/// Rewrites the autosave with the session as it is.
fn final_save(
    session: &Session,
    scenario: &Scenario,
    store: Option<&mut Store>,
) -> Result<PathBuf, SaveFailed> {
    match store {
        Some(store) => writing(|| store.record(session, scenario, &[]))
            .map(|()| store.path().to_path_buf())
            .map_err(SaveFailed::from),
        None => Err(SaveFailed::AutosaveOff),
    }
}

/// The handle the UI keeps on the worker thread.
pub struct Worker {
    replies: Receiver<Reply>,
    in_flight: usize,
    /// The thread is gone and that was reported (as [`Reply::Failed`]).
    gone: bool,
    stop: Arc<StopState>,
    /// Rung after every reply, so the front end's loop need not
    /// look for replies.
    bell: Bell,
    thread: Option<JoinHandle<()>>,
}

impl Worker {
    /// Moves the session (with its scenario and autosave) into a new thread.
    pub fn spawn(live: LiveSession) -> Self {
        Self::spawn_with(live, execute)
    }

    /// As [`Worker::spawn`], with `run` in place of [`execute`] for each command (a test
    /// can make a command fail or panic this way).
    pub fn spawn_with<F>(mut live: LiveSession, mut run: F) -> Self
    where
        F: FnMut(&mut LiveSession, Command) -> Reply + Send + 'static,
    {
        let (ctx, crx) = channel::<Job>();
        let (rtx, rrx) = channel::<Reply>();
        let stop = Arc::new(StopState {
            jobs: Mutex::new(Some(ctx)),
            ..StopState::default()
        });
        let state = Arc::clone(&stop);
        let bell = Bell::default();
        let ring = bell.clone();
        let thread = std::thread::Builder::new()
            .name(SESSION_THREAD.into())
            .spawn(move || loop {
                if state.requested.load(Ordering::SeqCst) {
                    let LiveSession {
                        session,
                        scenario,
                        store,
                    } = &mut live;
                    state.finish(final_save(session, scenario, store.as_mut()));
                    return;
                }
                // Blocks until a command, a stop request (which wakes it) or the worker's
                // end.
                let command = match crx.recv() {
                    Ok(Job::Run(c)) => c,
                    Ok(Job::Stop) => continue,
                    Err(_) => return,
                };
                if state.requested.load(Ordering::SeqCst) {
                    continue;
                }
                match catch_unwind(AssertUnwindSafe(|| run(&mut live, command))) {
                    Ok(reply) => {
                        if rtx.send(reply).is_err() {
                            return;
                        }
                        ring.ring();
                    }
                    Err(payload) => {
                        let mut message = panic_text(payload.as_ref());
                        if let Some(at) = PANIC_AT.with(|p| p.borrow_mut().take()) {
                            message.push_str(&format!(" (at {at})"));
                        }
                        state.finish(Err(SaveFailed::Panicked(message.clone())));
                        let _ = rtx.send(Reply::Failed(format!(
                            "the session thread panicked: {message}"
                        )));
                        ring.ring();
                        // The session may be half changed: it is dropped unsaved.
                        return;
                    }
                }
            })
            .expect("spawning the session thread");
        Worker {
            replies: rrx,
            in_flight: 0,
            gone: false,
            stop,
            bell,
            thread: Some(thread),
        }
    }

    /// The bell the session thread rings after each reply ([`Bell::on_ring`] says what
    /// that does).
    pub fn bell(&self) -> &Bell {
        &self.bell
    }

    /// A handle that asks the thread to stop and save (see the module docs).
    pub fn stopper(&self) -> Stopper {
        Stopper(Arc::clone(&self.stop))
    }

    /// The reply for a thread that is gone, once.
    fn gone_reply(&mut self) -> Option<Reply> {
        if self.gone || self.in_flight == 0 {
            self.in_flight = 0;
            return None;
        }
        self.gone = true;
        self.in_flight = 0;
        Some(Reply::Failed(
            "the session thread stopped without answering".into(),
        ))
    }

    pub fn send(&mut self, command: Command) {
        if self.gone {
            return;
        }
        let jobs = self.stop.jobs.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(tx) = jobs.as_ref() {
            // A send to a thread that is gone counts as in flight: its answer is the
            // failure reported by the next receive.
            let _ = tx.send(Job::Run(command));
            self.in_flight += 1;
        }
    }

    /// Commands sent and not yet answered.
    pub fn in_flight(&self) -> usize {
        self.in_flight
    }

    /// A reply if one is ready (never blocks).
    pub fn try_recv(&mut self) -> Option<Reply> {
        match self.replies.try_recv() {
            Ok(r) => Some(self.received(r)),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => self.gone_reply(),
        }
    }

    /// Blocks until every command in flight is answered; returns the replies in order.
    pub fn wait_idle(&mut self) -> Vec<Reply> {
        let mut out = Vec::new();
        while self.in_flight > 0 {
            match self.replies.recv() {
                Ok(r) => out.push(self.received(r)),
                Err(_) => out.extend(self.gone_reply()),
            }
        }
        out
    }

    fn received(&mut self, reply: Reply) -> Reply {
        if matches!(reply, Reply::Failed(_)) {
            // Nothing after a failure is answered.
            self.gone = true;
            self.in_flight = 0;
        } else {
            self.in_flight = self.in_flight.saturating_sub(1);
        }
        reply
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Closing the channel ends the thread after its current step; don't wait for it.
        *self.stop.jobs.lock().unwrap_or_else(|e| e.into_inner()) = None;
        drop(self.thread.take());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::persist::save::SaveError;

    fn live() -> LiveSession {
        let scenario = Scenario::table();
        let mut config = scenario.session_config(None);
        config.seats = vec![crate::sim::session::SeatSpec::simulated("T1")];
        LiveSession {
            session: Session::new(config).unwrap(),
            scenario,
            store: None,
        }
    }

    #[test]
    fn a_save_that_fails_says_why_as_a_variant() {
        let dir = tempfile::tempdir().unwrap();
        // A directory cannot be written as a file: the save error, with its path.
        let reply = execute(&mut live(), Command::Save(Some(dir.path().to_path_buf())));
        let Reply::Saved(Err(SaveFailed::Write(e))) = &reply else {
            panic!("{reply:?}")
        };
        assert!(
            matches!(&**e, SaveError::Write { path, .. } if path == dir.path()),
            "{e:?}"
        );
        // Without an autosave, the final save is refused as such.
        let w = Worker::spawn(live());
        let stopper = w.stopper();
        stopper.request();
        let saved = stopper.wait_saved(Instant::now() + Duration::from_secs(5));
        assert_eq!(saved, Some(Err(SaveFailed::AutosaveOff)));
        assert_eq!(SaveFailed::AutosaveOff.to_string(), "autosave is off");
    }
}
