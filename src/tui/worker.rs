//! The worker: a thread that owns the [`Session`], so selection, statements and metrics
//! run off the input path. The UI sends [`Command`]s; every command gets exactly one
//! [`Reply`] carrying the events that followed and a fresh [`SessionView`].
//!
//! Tests and the headless player drive it synchronously: send, then
//! [`Worker::wait_idle`] collects the replies of everything in flight.

use std::sync::mpsc::{channel, Receiver, Sender, TryRecvError};
use std::thread::JoinHandle;

use nalgebra::DVector;

use crate::sim::condition::Condition;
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
    /// Start over with a new configuration.
    Restart(Box<SessionConfig>),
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
    /// The command failed; the session is unchanged.
    Error {
        message: String,
        view: Box<SessionView>,
    },
}

/// Runs one command against the session (the worker thread's body; also usable inline).
pub fn execute(session: &mut Session, command: Command) -> Reply {
    let result = match command {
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
        Command::Restart(config) => match Session::new(*config) {
            Ok(s) => {
                *session = s;
                Ok(session.history().to_vec())
            }
            Err(e) => Err(e),
        },
    };
    match result {
        Ok(events) => Reply::Update {
            events,
            view: Box::new(SessionView::of(session)),
        },
        Err(e) => Reply::Error {
            message: e.to_string(),
            view: Box::new(SessionView::of(session)),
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
    /// Moves the session into a new thread.
    pub fn spawn(mut session: Session) -> Self {
        let (ctx, crx) = channel::<Command>();
        let (rtx, rrx) = channel::<Reply>();
        let thread = std::thread::Builder::new()
            .name("tomteach-session".into())
            .spawn(move || {
                for command in crx {
                    if rtx.send(execute(&mut session, command)).is_err() {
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
