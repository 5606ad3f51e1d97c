//! What a front end draws a session from: a plain copy of the settings, the round, the
//! pending step, the seats and the metrics, with the session's rules on it.

use serde::{Deserialize, Serialize};

use crate::sim::condition::Condition;

use super::config::SeatSpec;
use super::event::{Pending, RoundMetrics};
use super::protocol::Session;
use super::turns::TurnOrder;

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
        }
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

    /// The session's round robin.
    pub fn turn_order(&self) -> TurnOrder {
        TurnOrder {
            seats: self.seats.len(),
            rounds_per_turn: self.rounds_per_turn,
            rounds: self.rounds,
        }
    }
}
