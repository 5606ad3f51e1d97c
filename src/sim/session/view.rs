//! What a front end draws a session from: a plain copy of the settings, the round, the
//! pending step, the seats and the metrics, with the session's rules on it.

use serde::{Deserialize, Serialize};

use crate::sim::condition::Condition;

use super::config::SeatSpec;
use super::event::{Pending, RoundMetrics};
use super::map::BeliefMap;
use super::protocol::Session;
use super::turns::TurnOrder;

/// Who is looking at a session: everything is shown to the experimenter (and in demo
/// mode); in study mode a seat sees only its own queries, answers, statements and model
/// error. The one place that decides study-mode privacy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "viewer", content = "seat")]
pub enum Viewer {
    Everyone,
    Seat(usize),
}

impl Viewer {
    /// A seat's view, or (`None`) everyone's.
    pub fn of(seat: Option<usize>) -> Self {
        seat.map_or(Viewer::Everyone, Viewer::Seat)
    }

    /// The seat looking (`None` for everyone).
    pub fn seat(self) -> Option<usize> {
        match self {
            Viewer::Everyone => None,
            Viewer::Seat(s) => Some(s),
        }
    }

    /// Whether this viewer may see seat `seat`'s queries, answers, statements and model
    /// error.
    pub fn may_see(self, seat: usize) -> bool {
        self.seat().is_none_or(|v| v == seat)
    }

    /// Whether this viewer may see the learner's belief and `x*` (a seat in study mode sees
    /// only its own model of the learner).
    pub fn sees_learner(self) -> bool {
        self.seat().is_none()
    }

    /// The belief map as this viewer may see it: everything, or a seat's own model, its
    /// own query and the statements sent to it, without the learner's belief and `x*`.
    pub fn belief_map(self, map: &BeliefMap) -> BeliefMap {
        if self.sees_learner() {
            return map.clone();
        }
        let hide = |s: usize| !self.may_see(s);
        BeliefMap {
            learner: None,
            models: (map.models.iter().enumerate())
                .map(|(s, m)| m.clone().filter(|_| !hide(s)))
                .collect(),
            target: None,
            query: map.query.clone().filter(|q| !hide(q.seat)),
            statements: (map.statements.iter().enumerate())
                .map(|(s, b)| b.clone().filter(|_| !hide(s)))
                .collect(),
        }
    }

    /// Per-seat model errors with those this viewer may not see removed.
    pub fn model_errors(self, model_emd: &[Option<f64>]) -> Vec<Option<f64>> {
        model_emd
            .iter()
            .enumerate()
            .map(|(s, e)| e.filter(|_| self.may_see(s)))
            .collect()
    }
}

/// One seat as a front end sees it: its settings.
pub type SeatView = SeatSpec;

/// What a front end needs to draw the session (a copy; the session stays where it runs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionView {
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    pub rounds: usize,
    /// `K`, consecutive rounds per turn.
    pub rounds_per_turn: usize,
    pub budget: usize,
    /// The round being played, from 1; `rounds + 1` once finished.
    pub round: usize,
    pub pending: Pending,
    pub seats: Vec<SeatView>,
    pub metrics: Vec<RoundMetrics>,
    /// The unit target `x*`.
    pub target: Vec<f64>,
    /// What a belief map draws (see [`BeliefMap`]); read it through
    /// [`SessionView::map_for`].
    #[serde(default)]
    pub map: BeliefMap,
    /// Whether each seat has read its hand-off card for its current turn
    /// ([`Session::handoff_read`]): the host's to know, never sent to a terminal.
    #[serde(skip)]
    pub handoff_read: Vec<bool>,
}

impl SessionView {
    pub fn of(session: &Session) -> Self {
        let c = session.config();
        SessionView {
            condition: c.condition,
            d: c.d,
            particles: c.particles,
            rounds: c.rounds,
            rounds_per_turn: c.rounds_per_turn,
            budget: c.budget,
            round: session.round(),
            pending: session.pending().clone(),
            seats: session.seats().iter().map(|s| s.spec.clone()).collect(),
            metrics: session.metrics().to_vec(),
            target: session.target().iter().copied().collect(),
            map: BeliefMap::of(session),
            handoff_read: (0..session.seats().len())
                .map(|s| session.handoff_read(s))
                .collect(),
        }
    }

    /// Whether seat `seat` has read its hand-off card for its current turn.
    pub fn handoff_read(&self, seat: usize) -> bool {
        self.handoff_read.get(seat).copied().unwrap_or(false)
    }

    /// The seat whose round it is (`None` once finished).
    pub fn current_seat(&self) -> Option<usize> {
        self.pending.seat()
    }

    pub fn finished(&self) -> bool {
        self.pending.is_finished()
    }

    /// Whether the pending step belongs to a simulated seat.
    pub fn awaits_simulated(&self) -> bool {
        self.pending
            .awaits_simulated(self.seats.iter().map(|s| s.kind))
    }

    /// The metrics of every completed round as `viewer` may see them.
    pub fn metrics_for(&self, viewer: Viewer) -> Vec<RoundMetrics> {
        self.metrics
            .iter()
            .map(|m| RoundMetrics {
                model_emd: viewer.model_errors(&m.model_emd),
                ..m.clone()
            })
            .collect()
    }

    /// The belief map as `viewer` may see it.
    pub fn map_for(&self, viewer: Viewer) -> BeliefMap {
        viewer.belief_map(&self.map)
    }

    /// The view as `viewer` may see it: the metrics without the model errors it may not
    /// see, and another seat's pending step reduced to whose it is ([`Pending::Hidden`]).
    /// What a terminal attached to one seat receives, and nothing more.
    pub fn seen_by(&self, viewer: Viewer) -> SessionView {
        let pending = match self.pending.seat() {
            Some(seat) if !viewer.may_see(seat) => Pending::Hidden { seat },
            _ => self.pending.clone(),
        };
        SessionView {
            metrics: self.metrics_for(viewer),
            pending,
            ..self.clone()
        }
    }

    /// Whether `viewer` may see the pending step (the query or slate of the seat whose
    /// round it is).
    pub fn step_visible_to(&self, viewer: Viewer) -> bool {
        self.current_seat().is_some_and(|s| viewer.may_see(s))
    }

    /// The turn being played, from 0 (`None` once finished).
    pub fn turn(&self) -> Option<usize> {
        (!self.finished()).then(|| self.turn_order().turn_of(self.round))
    }

    /// The session's round robin.
    pub fn turn_order(&self) -> TurnOrder {
        TurnOrder {
            seats: self.seats.len(),
            rounds_per_turn: self.rounds_per_turn,
            rounds: self.rounds,
        }
    }
}
