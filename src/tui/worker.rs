//! The worker: a thread that owns the [`Session`], so selection, statements and metrics
//! run off the input path. The UI sends [`Command`]s; every command gets exactly one
//! [`Reply`] carrying the events that followed and a fresh [`SessionView`].
//!
//! Tests and the headless player drive it synchronously: send, then
//! [`Worker::wait_idle`] collects the replies of everything in flight.
//!
//! With a [`Store`], the worker autosaves: after every command that changed the session
//! (an applied constraint, a can't-tell, a seat switched) it appends the new events to the
//! event log and rewrites the save atomically.

use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;

use nalgebra::DVector;

use crate::persist::paths::new_save_path;
use crate::persist::save;
use crate::persist::store::Store;
use crate::sim::condition::Condition;
use crate::sim::scenario::Scenario;
use crate::sim::session::{
    Event, Pending, Response, RoundMetrics, SeatKind, Session, SessionConfig,
};

/// What the UI asks of the session.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Give the pending step its response.
    Submit(Response),
    /// Switch a seat (from 0) between human and simulated.
    SetSeatKind(usize, SeatKind),
    /// The predicted teaching value `V(a)` of a composed direction on `seat`'s model.
    Score { seat: usize, direction: Vec<f64> },
    /// Start over with a new configuration on a scenario (autosaved to a new file).
    Restart(Box<(Scenario, SessionConfig)>),
    /// Save now: to the given file, or (`None`) to the autosave.
    Save(Option<PathBuf>),
}

/// One seat as the UI sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct SeatView {
    pub name: String,
    pub kind: SeatKind,
    pub rationality: Option<f64>,
}

/// What the UI needs to draw the session (a copy; the session stays in the worker).
#[derive(Debug, Clone, PartialEq)]
pub struct SessionView {
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    pub rounds: usize,
    pub turns_per_seat: usize,
    pub budget: usize,
    /// The round being played, from 1; `rounds + 1` once finished.
    pub round: usize,
    pub pending: Pending,
    pub seats: Vec<SeatView>,
    pub metrics: Vec<RoundMetrics>,
    /// The unit target `x*`.
    pub target: Vec<f64>,
}

impl SessionView {
    pub fn of(session: &Session) -> Self {
        let c = session.config();
        SessionView {
            condition: c.condition,
            d: c.d,
            particles: c.particles,
            rounds: c.rounds,
            turns_per_seat: c.turns_per_seat,
            budget: c.budget,
            round: session.round(),
            pending: session.pending().clone(),
            seats: session
                .seats()
                .iter()
                .map(|s| SeatView {
                    name: s.spec.name.clone(),
                    kind: s.spec.kind,
                    rationality: s.spec.rationality,
                })
                .collect(),
            metrics: session.metrics().to_vec(),
            target: session.target().iter().copied().collect(),
        }
    }

    pub fn current_seat(&self) -> Option<usize> {
        match self.pending {
            Pending::Answer { seat, .. } | Pending::Teach { seat, .. } => Some(seat),
            Pending::Finished => None,
        }
    }

    pub fn finished(&self) -> bool {
        self.pending == Pending::Finished
    }

    pub fn awaits_simulated(&self) -> bool {
        self.current_seat()
            .is_some_and(|s| self.seats[s].kind == SeatKind::Simulated)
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
    Saved(Result<PathBuf, String>),
    /// The command failed; the session is unchanged.
    Error {
        message: String,
        view: Box<SessionView>,
    },
}

/// What the worker thread owns: the session, its scenario and its autosave.
pub struct Held {
    pub session: Session,
    pub scenario: Scenario,
    pub store: Option<Store>,
}

/// Runs one command against the session and autosaves what changed (the worker thread's
/// body; also usable inline).
pub fn execute(held: &mut Held, command: Command) -> Reply {
    let Held {
        session,
        scenario,
        store,
    } = held;
    let result = match command {
        Command::Save(path) => {
            return Reply::Saved(match (path, store.as_mut()) {
                (Some(path), _) => save::write(&path, session, scenario)
                    .map(|()| path)
                    .map_err(|e| e.to_string()),
                (None, Some(store)) => store
                    .record(session, scenario, &[])
                    .map(|()| store.path().to_path_buf())
                    .map_err(|e| e.to_string()),
                (None, None) => Err("autosave is off".into()),
            });
        }
        Command::Submit(r) => session.submit(r),
        Command::SetSeatKind(seat, kind) => session.set_seat_kind(seat, kind).map(|()| Vec::new()),
        Command::Score { seat, direction } => {
            let removed_mass = session
                .seats()
                .get(seat)
                .and_then(|s| s.model.as_ref())
                .and_then(|m| {
                    let a = crate::core::sphere::normalize(DVector::from_vec(direction.clone()))
                        .ok()?;
                    (a.len() == m.dim()).then(|| m.removed_mass(&a))
                });
            return Reply::Score {
                seat,
                direction,
                removed_mass,
            };
        }
        Command::Restart(restart) => {
            let (new_scenario, config) = *restart;
            match Session::new(config) {
                Ok(s) => {
                    *session = s;
                    *scenario = new_scenario;
                    if let Some(st) = store.as_mut() {
                        let dir = st.path().parent().map(PathBuf::from).unwrap_or_default();
                        if let Err(e) = st.switch(&new_save_path(&dir)) {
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
        (Ok(events), Some(st)) => st.record(session, scenario, events),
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

/// The handle the UI keeps on the worker thread.
pub struct Worker {
    commands: Option<Sender<Command>>,
    replies: Receiver<Reply>,
    in_flight: usize,
    thread: Option<JoinHandle<()>>,
}

impl Worker {
    /// Moves the session (with its scenario and autosave) into a new thread.
    pub fn spawn(mut held: Held) -> Self {
        let (ctx, crx) = channel::<Command>();
        let (rtx, rrx) = channel::<Reply>();
        let thread = std::thread::Builder::new()
            .name("tomteach-session".into())
            .spawn(move || {
                for command in crx {
                    if rtx.send(execute(&mut held, command)).is_err() {
                        break;
                    }
                }
            })
            .expect("spawning the session thread");
        Worker {
            commands: Some(ctx),
            replies: rrx,
            in_flight: 0,
            thread: Some(thread),
        }
    }

    pub fn send(&mut self, command: Command) {
        if let Some(tx) = &self.commands {
            if tx.send(command).is_ok() {
                self.in_flight += 1;
            }
        }
    }

    /// Commands sent and not yet answered.
    pub fn in_flight(&self) -> usize {
        self.in_flight
    }

    /// A reply if one is ready (never blocks).
    pub fn try_recv(&mut self) -> Option<Reply> {
        match self.replies.try_recv() {
            Ok(r) => {
                self.in_flight -= 1;
                Some(r)
            }
            Err(TryRecvError::Empty | TryRecvError::Disconnected) => None,
        }
    }

    /// Blocks until every command in flight is answered; returns the replies in order.
    pub fn wait_idle(&mut self) -> Vec<Reply> {
        let mut out = Vec::new();
        while self.in_flight > 0 {
            match self.replies.recv() {
                Ok(r) => {
                    self.in_flight -= 1;
                    out.push(r);
                }
                Err(_) => {
                    self.in_flight = 0;
                }
            }
        }
        out
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Closing the channel ends the thread after its current step; don't wait for it.
        self.commands = None;
        drop(self.thread.take());
    }
}
