//! A session's complete state, for saves: [`Session::snapshot`] and the checked
//! [`Session::restore`].

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::core::belief::Belief;
use crate::core::query::ScoredQuery;
use crate::core::rng::RngState;
use crate::core::transport::{TransportSolver, EMD_SOLVER_VERSION};

use super::config::{SessionConfig, SessionError};
use super::event::{event_seat, Event, Pending, RoundMetrics, RoundStatements};
use super::protocol::{Seat, Session};
use crate::sim::probe::Probe;

/// Finite numbers, not all zero (a prediction's pair, at two decimals: not a unit vector).
fn finite_not_zero(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite()) && v.iter().any(|x| *x != 0.0)
}

/// The generators of a session besides the seats' own, as their full states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Generators {
    pub learner: RngState,
    pub statement: RngState,
    pub metric: RngState,
}

/// Everything a [`Session`] is, for saving and bit-identical resumption:
/// `Session::restore(s.snapshot())` continues exactly as `s` would. A save file is this
/// state, flattened, beside a header, so these fields, in this order, are the file's own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionState {
    pub settings: SessionConfig,
    pub target: Vec<f64>,
    pub learner: Belief,
    /// The seats in seat order, each with its model and generator.
    pub seats: Vec<Seat>,
    pub round: usize,
    pub pending: Pending,
    pub generators: Generators,
    /// Statements of the current round so far.
    pub round_statements: RoundStatements,
    pub history: Vec<Event>,
    pub metrics: Vec<RoundMetrics>,
    /// The probes put and not yet answered, the one up first; none, and not written,
    /// without probes.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub probes: Vec<Probe>,
}

impl Session {
    /// The complete state, for a save.
    pub fn snapshot(&self) -> SessionState {
        SessionState {
            settings: self.config.clone(),
            target: self.target.iter().copied().collect(),
            learner: self.learner.clone(),
            seats: self.seats.clone(),
            round: self.round,
            pending: self.pending.clone(),
            generators: Generators {
                learner: RngState::capture(&self.learner_rng),
                statement: RngState::capture(&self.statement_rng),
                metric: RngState::capture(&self.metric_rng),
            },
            round_statements: self.round_statements,
            history: self.history.clone(),
            metrics: self.metrics.clone(),
            probes: self.probes.clone(),
        }
    }

    /// A session continuing exactly from `state`, after checking that its parts fit
    /// together (the configuration, the seats, the beliefs' and the target's dimensions).
    /// A state from another EMD solver ([`SessionConfig::emd_solver`]) is restored as any
    /// other and goes on with today's, whose version the restored settings then carry.
    pub fn restore(state: SessionState) -> Result<Self, SessionError> {
        let c = &state.settings;
        c.validate()?;
        let bad = SessionError::Inconsistent;
        let unit = |v: &[f64]| {
            v.iter().all(|x| x.is_finite())
                && (v.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9
        };
        if state.target.len() != c.d || !unit(&state.target) {
            return Err(bad(format!(
                "the target is not a unit vector of {} numbers",
                c.d
            )));
        }
        let check = |what: &str, b: &Belief| -> Result<(), SessionError> {
            let w = b.weights();
            if b.dim() != c.d {
                return Err(bad(format!(
                    "{what} has {} dimensions, not {}",
                    b.dim(),
                    c.d
                )));
            }
            if w.len() != b.len() || b.is_empty() {
                return Err(bad(format!(
                    "{what} has {} particles but {} weights",
                    b.len(),
                    w.len()
                )));
            }
            if !w.iter().all(|x| x.is_finite() && *x >= 0.0) || w.iter().sum::<f64>() <= 0.0 {
                return Err(bad(format!(
                    "{what} has negative, non-finite or zero weights"
                )));
            }
            if !(0..b.len()).all(|i| unit(b.particle(i))) {
                return Err(bad(format!(
                    "{what} has a particle that is not a unit vector"
                )));
            }
            if b.constraints()
                .iter()
                .any(|k| !unit(k.direction.as_slice()))
            {
                return Err(bad(format!(
                    "{what} has a constraint that is not a unit vector of {} numbers",
                    c.d
                )));
            }
            if !(b.step_size().is_finite() && b.step_size() > 0.0) {
                return Err(bad(format!("{what} has an invalid step size")));
            }
            b.rejuvenation()
                .validate()
                .map_err(|e| bad(format!("{what}: {e}")))?;
            Ok(())
        };
        check("the learner", &state.learner)?;
        if state.seats.len() != c.seats.len() {
            return Err(bad(format!(
                "{} seats are saved but the settings have {}",
                state.seats.len(),
                c.seats.len()
            )));
        }
        for seat in &state.seats {
            match &seat.model {
                Some(m) => check(&format!("the model of seat '{}'", seat.spec.name), m)?,
                None if c.condition.teacher_guided() => {
                    return Err(bad(format!(
                        "seat '{}' has no model of the learner",
                        seat.spec.name
                    )))
                }
                None => {}
            }
        }
        if state.round < 1 || state.round > c.rounds + 1 {
            return Err(bad(format!(
                "round {} is outside 1..={}",
                state.round,
                c.rounds + 1
            )));
        }
        let seats = state.seats.len();
        let expected = if state.round > c.rounds {
            None
        } else {
            Some(c.turn_order().seat_of(state.round))
        };
        let queries: Vec<&ScoredQuery> = match &state.pending {
            Pending::Answer { seat, query } if Some(*seat) == expected => vec![query],
            Pending::Teach { seat, slate } if Some(*seat) == expected => slate.iter().collect(),
            Pending::Finished if expected.is_none() => Vec::new(),
            _ => return Err(bad("the pending step does not fit the round".into())),
        };
        if queries
            .iter()
            .any(|q| q.direction.len() != c.d || !q.direction.iter().all(|x| x.is_finite()))
        {
            return Err(bad(format!(
                "a pending query is not a vector of {} numbers",
                c.d
            )));
        }
        let fits = |seat: Option<usize>| seat.is_none_or(|s| s < seats);
        if let Some(i) = state.history.iter().position(|e| !fits(event_seat(e))) {
            return Err(bad(format!("event {} of the history names no seat", i + 1)));
        }
        if state
            .metrics
            .iter()
            .any(|m| m.model_emd.len() != seats || !fits(m.seat))
        {
            return Err(bad("the metrics do not fit the seats".into()));
        }
        let probe_fits = |p: &Probe| {
            p.seat < seats && p.pairs.iter().all(|q| q.len() == c.d && finite_not_zero(q))
        };
        if !state.probes.iter().all(probe_fits) {
            return Err(bad(format!(
                "a probe names no seat or has a pair that is not {} finite numbers",
                c.d
            )));
        }
        let target = DVector::from_vec(state.target);
        Ok(Session {
            learner_rng: state.generators.learner.restore(),
            statement_rng: state.generators.statement.restore(),
            metric_rng: state.generators.metric.restore(),
            target,
            learner: state.learner,
            seats: state.seats,
            round: state.round,
            pending: state.pending,
            solver: TransportSolver::new(),
            meter: None,
            metrics: state.metrics,
            history: state.history,
            round_statements: state.round_statements,
            ready: vec![false; seats],
            probes: state.probes,
            // The session goes on with today's solver, so its next save records today's.
            config: SessionConfig {
                emd_solver: EMD_SOLVER_VERSION,
                ..state.settings
            },
        })
    }
}
