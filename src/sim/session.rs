//! The step-able multi-teacher session (paper §6, DESIGN §2).
//!
//! # Protocol
//!
//! One query per round, `T` rounds. Seats take turns round robin, `K` consecutive rounds
//! each: round `r` (from 1) belongs to seat `⌊(r−1)/K⌋ mod S`, and a turn starts when
//! `(r−1) mod K = 0`. At the start of each turn, in the `mean` and `tom2` conditions, the
//! learner sends that seat `u` understanding statements, which update only that seat's
//! model. Then the round's query is made:
//!
//! * `evr`: the learner selects a balanced cut from its own belief and the seat answers it;
//! * teacher conditions: the seat's model yields a slate of candidates scored by removed
//!   mass; a simulated seat takes the best, a person picks one (or composes their own) and
//!   says which side they prefer. The answer, not the target, orients the constraint.
//!
//! The oriented constraint updates the learner and, in teacher conditions, the issuing
//! seat's model (its model is built only from what it taught and was told, so it goes
//! stale while others teach). In `ideal` every model is replaced by an exact copy of the
//! learner after every round. Each round ends with its metrics: alignment `x̄·x*`, every
//! seat's model error `EMD(model ‖ learner)` and the EMD's sampling floor.
//!
//! # Driving it
//!
//! [`Session::pending`] says what the session needs next; [`Session::submit`] gives it and
//! returns the events that followed. A simulated seat is answered with
//! [`Response::Simulated`]; any seat can be switched between human and simulated at any
//! time ([`Session::set_seat_kind`]).
//!
//! # Reproducibility
//!
//! Every generator is seeded from a [`SeedPath`] of (seed, condition, d, N, trial, stream).
//! The target and the prior particles leave the condition out, so the conditions of one
//! trial are compared on common random numbers. Nothing depends on the clock or on threads.
//! [`Session::snapshot`] captures the complete state (every generator included) and
//! [`Session::restore`] continues from it bit for bit; saves are built on the pair.

use nalgebra::DVector;
use rand::RngExt;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::core::belief::{Belief, Constraint, Likelihood, Rejuvenation, UpdateOutcome};
use crate::core::error::ModelError;
use crate::core::query::{select_evr, teacher_slate, Origin, QuerySettings, ScoredQuery};
use crate::core::reduction::{emd_memory, model_error, sampling_floor, EmdPoints};
use crate::core::rng::{RngState, SeedPath, TeachRng};
use crate::core::sphere::uniform_point;
use crate::core::statement::{
    mean_statement, tom2_statement, StatementKind, StatementSettings, Tom2Choice,
    UnderstandingStatement,
};
use crate::core::transport::TransportSolver;

use super::condition::Condition;

/// Whether a person or the simulated policy plays a seat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeatKind {
    Human,
    Simulated,
}

/// One teacher's seat as configured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeatSpec {
    pub name: String,
    pub kind: SeatKind,
    /// Rationality `β` of this seat's answers as the learner models them; `None` is
    /// noiseless (hard constraints, as the paper's simulated teachers).
    pub rationality: Option<f64>,
}

impl SeatSpec {
    pub fn simulated(name: impl Into<String>) -> Self {
        SeatSpec {
            name: name.into(),
            kind: SeatKind::Simulated,
            rationality: None,
        }
    }

    pub fn human(name: impl Into<String>, rationality: Option<f64>) -> Self {
        SeatSpec {
            name: name.into(),
            kind: SeatKind::Human,
            rationality,
        }
    }

    fn likelihood(&self) -> Result<Likelihood, ModelError> {
        self.rationality
            .map_or(Ok(Likelihood::Hard), Likelihood::soft)
    }
}

/// Everything that defines a session. [`SessionConfig::validate`] checks it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionConfig {
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    /// `T`, the number of rounds (one query each).
    pub rounds: usize,
    /// `K`, consecutive rounds per seat's turn.
    pub turns_per_seat: usize,
    /// `u`, statements at the start of each turn (mean and tom2 only).
    pub budget: usize,
    pub seats: Vec<SeatSpec>,
    pub seed: u64,
    pub trial: u64,
    /// The target `x*`; drawn uniformly from the seed when `None`.
    pub target: Option<Vec<f64>>,
    /// Points per belief for the reported model error.
    pub emd_points: EmdPoints,
    pub query: QuerySettings,
    pub statement: StatementSettings,
    pub rejuvenation: Rejuvenation,
    /// Whose model error each round measures.
    pub metric_scope: MetricScope,
    /// The rationality `β` of a person's answers, given to every seat that becomes a person
    /// mid-session (`None`: noiseless). Saves without it get the default,
    /// [`DEFAULT_HUMAN_RATIONALITY`].
    #[serde(default = "default_human_rationality")]
    pub human_rationality: Option<f64>,
}

/// The rationality `β` of a person's answers unless the settings say otherwise.
pub const DEFAULT_HUMAN_RATIONALITY: f64 = 10.0;

fn default_human_rationality() -> Option<f64> {
    Some(DEFAULT_HUMAN_RATIONALITY)
}

/// Whose model error a round measures. Each is one exact EMD, so the batch runner measures
/// only the seat that just taught, while the console charts every seat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MetricScope {
    AllSeats,
    /// The seat whose round it was (round 0: the first seat).
    ActiveSeat,
}

/// Limits on the protocol's integers (beyond them a setting is surely a typo).
pub const MAX_SEATS: usize = 64;
pub const MAX_BUDGET: usize = 64;
pub const MAX_TURNS_PER_SEAT: usize = 10_000;
/// A new session needs at least this many particles per dimension (`N ≥ 10·d`): with
/// fewer, a belief has too few particles to tell candidate queries apart (each one seems
/// to remove all of its mass). Saves with fewer still load.
pub const MIN_PARTICLES_PER_DIM: usize = 10;

/// The setting a validation error is about, so a front end can name its own flag or field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Setting {
    Dims,
    Particles,
    Rounds,
    TurnsPerSeat,
    Budget,
    Seats,
    Rationality,
    Target,
}

impl Setting {
    /// The setting's name in messages.
    pub fn label(self) -> &'static str {
        match self {
            Setting::Dims => "dimension d",
            Setting::Particles => "particles",
            Setting::Rounds => "rounds",
            Setting::TurnsPerSeat => "turns per seat",
            Setting::Budget => "statement budget",
            Setting::Seats => "seats",
            Setting::Rationality => "rationality",
            Setting::Target => "target",
        }
    }
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

impl SessionConfig {
    /// The paper's protocol: four simulated teachers, two turns each, one statement per
    /// turn, 40 rounds (the paper does not state `T`), d = 20, N = 5000.
    pub fn paper(condition: Condition) -> Self {
        SessionConfig {
            condition,
            d: 20,
            particles: 5000,
            rounds: 40,
            turns_per_seat: 2,
            budget: 1,
            seats: (1..=4)
                .map(|i| SeatSpec::simulated(format!("T{i}")))
                .collect(),
            seed: 0,
            trial: 0,
            target: None,
            emd_points: EmdPoints::Reduced(500),
            query: QuerySettings::default(),
            statement: StatementSettings::default(),
            rejuvenation: Rejuvenation::default(),
            metric_scope: MetricScope::AllSeats,
            human_rationality: default_human_rationality(),
        }
    }

    /// Checks every setting; the first problem found is the error.
    pub fn validate(&self) -> Result<(), SessionError> {
        if self.d < 2 {
            return Err(ModelError::Dimension(self.d).into());
        }
        if self.particles < 1 {
            return Err(ModelError::Particles(self.particles).into());
        }
        let range = |what: Setting, got: usize, min: usize, max: usize| {
            if got < min || got > max {
                Err(SessionError::Range {
                    what,
                    min,
                    max,
                    got,
                })
            } else {
                Ok(())
            }
        };
        range(Setting::Rounds, self.rounds, 1, usize::MAX)?;
        range(
            Setting::TurnsPerSeat,
            self.turns_per_seat,
            1,
            MAX_TURNS_PER_SEAT,
        )?;
        range(Setting::Budget, self.budget, 0, MAX_BUDGET)?;
        range(Setting::Seats, self.seats.len(), 1, MAX_SEATS)?;
        for (i, seat) in self.seats.iter().enumerate() {
            if seat.name.trim().is_empty() {
                return Err(SessionError::SeatName(i + 1));
            }
            seat.likelihood()?;
        }
        if let Some(b) = self.human_rationality {
            Likelihood::soft(b)?;
        }
        if let Some(target) = &self.target {
            if target.len() != self.d {
                return Err(ModelError::Length {
                    expected: self.d,
                    got: target.len(),
                }
                .into());
            }
        }
        self.emd_points.validate()?;
        self.statement.validate()?;
        self.rejuvenation.validate()?;
        Ok(())
    }

    /// The fewest particles a new session in `d` dimensions takes (`10·d`).
    pub fn min_particles(d: usize) -> usize {
        MIN_PARTICLES_PER_DIM.saturating_mul(d)
    }

    /// Checks a new session's settings: [`SessionConfig::validate`], and at least
    /// [`SessionConfig::min_particles`] particles.
    pub fn validate_new(&self) -> Result<(), SessionError> {
        self.validate()?;
        let min = Self::min_particles(self.d);
        if self.particles < min {
            return Err(SessionError::TooFewParticles {
                d: self.d,
                min,
                got: self.particles,
            });
        }
        Ok(())
    }

    /// About how many bytes a session with these settings holds at its peak: every belief
    /// (the learner and one model per seat, `d + 1` numbers per particle) and the largest
    /// EMD problem it solves (the reported metric or statement scoring; one at a time).
    pub fn memory_estimate(&self) -> u64 {
        let beliefs = (self.seats.len() as u64 + 1)
            .saturating_mul(self.particles as u64)
            .saturating_mul(8 * (self.d as u64 + 1));
        let emd = emd_memory(self.emd_points, self.particles, self.d).max(emd_memory(
            self.statement.scoring_points,
            self.particles,
            self.d,
        ));
        beliefs.saturating_add(emd)
    }

    fn path<'a>(&self, condition: Option<&'a str>, stream: &'a str) -> SeedPath<'a> {
        SeedPath {
            seed: self.seed,
            condition,
            d: self.d,
            particles: self.particles,
            trial: self.trial,
            stream,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum SessionError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error("{what} must be {} (got {got})", range_text(*.min, *.max))]
    Range {
        what: Setting,
        min: usize,
        max: usize,
        got: usize,
    },
    #[error("at least 10·d = {min} particles are needed for d = {d} (got {got})")]
    TooFewParticles { d: usize, min: usize, got: usize },
    #[error("seat {0} has an empty name")]
    SeatName(usize),
    #[error("no seat {0} (seats are numbered from 1)")]
    NoSeat(usize),
    /// A restored state whose parts do not fit together.
    #[error("{0}")]
    Inconsistent(String),
    #[error("the session is finished")]
    Finished,
    #[error("this round needs {needed}, not {got}")]
    WrongResponse {
        needed: &'static str,
        got: &'static str,
    },
}

fn range_text(min: usize, max: usize) -> String {
    if max == usize::MAX {
        format!("at least {min}")
    } else {
        format!("between {min} and {max}")
    }
}

impl SessionError {
    /// The setting a configuration error is about (`None` for errors of play and for the
    /// settings without a flag of their own).
    pub fn setting(&self) -> Option<Setting> {
        match self {
            SessionError::Range { what, .. } => Some(*what),
            SessionError::TooFewParticles { .. } => Some(Setting::Particles),
            SessionError::SeatName(_) => Some(Setting::Seats),
            SessionError::Model(e) => Some(match e {
                ModelError::Dimension(_) => Setting::Dims,
                ModelError::Particles(_) => Setting::Particles,
                ModelError::Rationality(_) => Setting::Rationality,
                ModelError::Length { .. } | ModelError::NotNormalisable => Setting::Target,
                // The EMD, statement and rejuvenation settings have no flag of their own.
                _ => return None,
            }),
            _ => None,
        }
    }
}

/// A person's (or the simulated policy's) answer to "do you prefer A or B?", where the
/// query direction is `ψ(A) − ψ(B)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preference {
    A,
    B,
    /// No constraint; logged.
    CantTell,
}

/// What the session needs next.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "step")]
pub enum Pending {
    /// `evr`: the learner asks `seat` about `query` (direction = A − B).
    Answer {
        seat: usize,
        query: ScoredQuery,
    },
    /// Teacher conditions: `seat` picks from `slate` (best first) or composes a query.
    Teach {
        seat: usize,
        slate: Vec<ScoredQuery>,
    },
    Finished,
}

/// The input for the pending step.
#[derive(Debug, Clone, PartialEq)]
pub enum Response {
    /// Let the seat's simulated policy answer (noiselessly, from `x*`).
    Simulated,
    /// A person's answer to the learner's query.
    Answer {
        preference: Preference,
        response_ms: Option<u64>,
    },
    /// A person's teaching query: a direction (A − B; from the slate or composed) and which
    /// side they prefer.
    Teach {
        direction: DVector<f64>,
        origin: Origin,
        preference: Preference,
        response_ms: Option<u64>,
    },
}

impl Response {
    fn name(&self) -> &'static str {
        match self {
            Response::Simulated => "a simulated answer",
            Response::Answer { .. } => "an answer",
            Response::Teach { .. } => "a teaching query",
        }
    }
}

/// Which belief a constraint was applied to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "to", content = "seat")]
pub enum Recipient {
    Learner,
    Model(usize),
}

/// Per-round measurements.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundMetrics {
    /// 0 is the prior, before any query.
    pub round: usize,
    /// The seat whose round it was (`None` for round 0).
    pub seat: Option<usize>,
    /// `x̄·x*` of the learner.
    pub alignment: f64,
    /// `EMD(model ‖ learner)` per seat, in seat order; `None` where there is no model or
    /// the [`MetricScope`] leaves it unmeasured.
    pub model_emd: Vec<Option<f64>>,
    /// The EMD between two independent reductions of the learner's belief.
    pub floor: f64,
    /// `V(a)` on the learner of this round's applied constraint (`None` if none applied).
    pub removed_mass: Option<f64>,
    pub resamples: u64,
    pub regenerations: u64,
    pub rejected: u64,
    /// Statements sent at the start of this round, and budget left unused by silence.
    pub statements_sent: usize,
    pub statements_withheld: usize,
    /// The systematic-reduction offset this round's model errors and floor were measured
    /// with, so they can be recomputed exactly from the beliefs (absent in older saves).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

/// What happened, in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "event")]
pub enum Event {
    TurnStarted {
        round: usize,
        seat: usize,
    },
    /// An understanding statement applied to `seat`'s model, with its model error before and
    /// after (at the statement scoring resolution).
    StatementSent {
        round: usize,
        seat: usize,
        statement: UnderstandingStatement,
        outcome: UpdateOutcome,
        model_emd_before: f64,
        model_emd_after: f64,
        /// The same change as the reported metric measures it (the session's EMD points and
        /// the last round's offset), when every seat's model error is reported; the seat's
        /// reported model error is `reported_emd_after` from then until the round ends.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reported_emd_before: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        reported_emd_after: Option<f64>,
    },
    /// No statement was sent: ToM-2 found none lowering the scored model error below
    /// `baseline`, or the mean statement would not have been true of the learner (`None`).
    StatementWithheld {
        round: usize,
        seat: usize,
        baseline: Option<f64>,
    },
    QueryPosed {
        round: usize,
        seat: usize,
        /// The learner's EVR query, or the best of the teacher's slate.
        query: ScoredQuery,
        slate_len: usize,
    },
    Answered {
        round: usize,
        seat: usize,
        kind: SeatKind,
        preference: Preference,
        origin: Origin,
        /// The constraint as oriented by the answer (`None` for can't-tell).
        #[serde(with = "crate::core::sphere::vector_list::option")]
        direction: Option<DVector<f64>>,
        agrees_with_target: Option<bool>,
        response_ms: Option<u64>,
    },
    ConstraintApplied {
        round: usize,
        recipient: Recipient,
        outcome: UpdateOutcome,
    },
    RoundCompleted(RoundMetrics),
    Finished {
        rounds: usize,
    },
}

/// A teacher's seat: its settings and its model of the learner.
#[derive(Debug, Clone, PartialEq)]
pub struct Seat {
    pub spec: SeatSpec,
    /// The teacher's model of the learner (teacher conditions only).
    pub model: Option<Belief>,
    rng: TeachRng,
}

/// One seat's part of a [`SessionState`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeatState {
    pub spec: SeatSpec,
    pub model: Option<Belief>,
    pub rng: RngState,
}

/// The generators of a session besides the seats' own, as their full states.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Generators {
    pub learner: RngState,
    pub statement: RngState,
    pub metric: RngState,
}

/// Everything a [`Session`] is, for saving and bit-identical resumption:
/// `Session::restore(s.snapshot())` continues exactly as `s` would.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionState {
    pub config: SessionConfig,
    pub target: Vec<f64>,
    pub learner: Belief,
    pub seats: Vec<SeatState>,
    pub round: usize,
    pub pending: Pending,
    pub generators: Generators,
    pub metrics: Vec<RoundMetrics>,
    pub history: Vec<Event>,
    /// Statements of the current round so far: (sent, withheld).
    pub round_statements: (usize, usize),
}

/// Folds one event into each seat's reported model error as of now: a completed round sets
/// every seat's to the round's metric, and a statement sent since replaces its seat's with
/// the error after it (where the session measured that as the reported metric).
pub fn fold_reported_emd(now: &mut Vec<Option<f64>>, event: &Event) {
    match event {
        Event::RoundCompleted(m) => now.clone_from(&m.model_emd),
        Event::StatementSent {
            seat,
            reported_emd_after: Some(after),
            ..
        } => {
            if let Some(e) = now.get_mut(*seat) {
                *e = Some(*after);
            }
        }
        _ => {}
    }
}

/// The seat an event names, if any.
fn event_seat(e: &Event) -> Option<usize> {
    match e {
        Event::TurnStarted { seat, .. }
        | Event::StatementSent { seat, .. }
        | Event::StatementWithheld { seat, .. }
        | Event::QueryPosed { seat, .. }
        | Event::Answered { seat, .. }
        | Event::ConstraintApplied {
            recipient: Recipient::Model(seat),
            ..
        } => Some(*seat),
        Event::RoundCompleted(m) => m.seat,
        Event::ConstraintApplied { .. } | Event::Finished { .. } => None,
    }
}

/// A running session.
#[derive(Debug, Clone)]
pub struct Session {
    config: SessionConfig,
    target: DVector<f64>,
    learner: Belief,
    seats: Vec<Seat>,
    /// The round being played (1-based); `rounds + 1` once finished.
    round: usize,
    pending: Pending,
    learner_rng: TeachRng,
    statement_rng: TeachRng,
    metric_rng: TeachRng,
    solver: TransportSolver,
    metrics: Vec<RoundMetrics>,
    history: Vec<Event>,
    /// Statements of the current round so far: (sent, withheld).
    round_statements: (usize, usize),
}

impl Session {
    /// Starts a session: draws the target and the common prior, copies the prior into every
    /// teacher's model, measures round 0 and prepares round 1.
    pub fn new(config: SessionConfig) -> Result<Self, SessionError> {
        config.validate()?;
        let cond = Some(config.condition.name());
        let target = match &config.target {
            Some(t) => crate::core::sphere::normalize(DVector::from_column_slice(t))?,
            None => uniform_point(config.d, &mut config.path(None, "target").rng()),
        };
        let prior_seed = config.path(None, "prior").derive();
        let learner =
            Belief::uniform_prior(config.d, config.particles, prior_seed, config.rejuvenation)?;
        let seats = config
            .seats
            .iter()
            .enumerate()
            .map(|(i, spec)| {
                let stream = format!("seat-{i}");
                Seat {
                    spec: spec.clone(),
                    model: config.condition.teacher_guided().then(|| learner.clone()),
                    rng: config.path(cond, &stream).rng(),
                }
            })
            .collect();
        let mut session = Session {
            learner_rng: config.path(cond, "learner").rng(),
            statement_rng: config.path(cond, "statement").rng(),
            metric_rng: config.path(cond, "metric").rng(),
            config,
            target,
            learner,
            seats,
            round: 1,
            pending: Pending::Finished,
            solver: TransportSolver::new(),
            metrics: Vec::new(),
            history: Vec::new(),
            round_statements: (0, 0),
        };
        let initial = session.measure(0, None, None)?;
        session.metrics.push(initial.clone());
        session.history.push(Event::RoundCompleted(initial));
        let mut events = Vec::new();
        session.begin_round(&mut events)?;
        session.history.extend(events);
        Ok(session)
    }

    /// The complete state, for a save.
    pub fn snapshot(&self) -> SessionState {
        SessionState {
            config: self.config.clone(),
            target: self.target.iter().copied().collect(),
            learner: self.learner.clone(),
            seats: self
                .seats
                .iter()
                .map(|s| SeatState {
                    spec: s.spec.clone(),
                    model: s.model.clone(),
                    rng: RngState::capture(&s.rng),
                })
                .collect(),
            round: self.round,
            pending: self.pending.clone(),
            generators: Generators {
                learner: RngState::capture(&self.learner_rng),
                statement: RngState::capture(&self.statement_rng),
                metric: RngState::capture(&self.metric_rng),
            },
            metrics: self.metrics.clone(),
            history: self.history.clone(),
            round_statements: self.round_statements,
        }
    }

    /// A session continuing exactly from `state`, after checking that its parts fit
    /// together (the configuration, the seats, the beliefs' and the target's dimensions).
    pub fn restore(state: SessionState) -> Result<Self, SessionError> {
        let c = &state.config;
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
            Some(((state.round - 1) / c.turns_per_seat) % seats)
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
        let target = DVector::from_vec(state.target);
        Ok(Session {
            learner_rng: state.generators.learner.restore(),
            statement_rng: state.generators.statement.restore(),
            metric_rng: state.generators.metric.restore(),
            target,
            learner: state.learner,
            seats: state
                .seats
                .into_iter()
                .map(|s| Seat {
                    spec: s.spec,
                    model: s.model,
                    rng: s.rng.restore(),
                })
                .collect(),
            round: state.round,
            pending: state.pending,
            solver: TransportSolver::new(),
            metrics: state.metrics,
            history: state.history,
            round_statements: state.round_statements,
            config: state.config,
        })
    }

    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    pub fn target(&self) -> &DVector<f64> {
        &self.target
    }

    pub fn learner(&self) -> &Belief {
        &self.learner
    }

    pub fn seats(&self) -> &[Seat] {
        &self.seats
    }

    /// The round being played, from 1; `rounds + 1` once finished.
    pub fn round(&self) -> usize {
        self.round
    }

    pub fn is_finished(&self) -> bool {
        self.pending == Pending::Finished
    }

    /// What the session needs next.
    pub fn pending(&self) -> &Pending {
        &self.pending
    }

    /// The seat whose round it is (`None` once finished).
    pub fn current_seat(&self) -> Option<usize> {
        match self.pending {
            Pending::Answer { seat, .. } | Pending::Teach { seat, .. } => Some(seat),
            Pending::Finished => None,
        }
    }

    /// Whether the pending step belongs to a simulated seat.
    pub fn awaits_simulated(&self) -> bool {
        self.current_seat()
            .is_some_and(|s| self.seats[s].spec.kind == SeatKind::Simulated)
    }

    /// Metrics of every completed round, round 0 (the prior) first.
    pub fn metrics(&self) -> &[RoundMetrics] {
        &self.metrics
    }

    /// Every event so far, in order.
    pub fn history(&self) -> &[Event] {
        &self.history
    }

    /// The seat that plays round `round` (1-based).
    pub fn seat_of_round(&self, round: usize) -> usize {
        ((round - 1) / self.config.turns_per_seat) % self.seats.len()
    }

    /// Switches a seat (numbered from 0) between human and simulated play. A seat made a
    /// person gets the session's human rationality; a simulated seat is noiseless, as the
    /// paper's.
    pub fn set_seat_kind(&mut self, seat: usize, kind: SeatKind) -> Result<(), SessionError> {
        let beta = self.config.human_rationality;
        let s = self
            .seats
            .get_mut(seat)
            .ok_or(SessionError::NoSeat(seat + 1))?;
        if s.spec.kind != kind {
            s.spec.kind = kind;
            s.spec.rationality = match kind {
                SeatKind::Human => beta,
                SeatKind::Simulated => None,
            };
        }
        Ok(())
    }

    /// Plays simulated seats until a human seat is up or the session ends.
    pub fn run_simulated(&mut self) -> Result<Vec<Event>, SessionError> {
        let mut events = Vec::new();
        while self.awaits_simulated() {
            events.extend(self.submit(Response::Simulated)?);
        }
        Ok(events)
    }

    /// Gives the pending step its response; returns the events that followed, up to and
    /// including the preparation of the next round.
    pub fn submit(&mut self, response: Response) -> Result<Vec<Event>, SessionError> {
        let round = self.round;
        let (seat, constraint_dir, preference, origin, response_ms) =
            match (&self.pending, response) {
                (Pending::Finished, _) => return Err(SessionError::Finished),
                (Pending::Answer { seat, query }, Response::Simulated) => {
                    let a = query.direction.clone();
                    let pref = if a.dot(&self.target) >= 0.0 {
                        Preference::A
                    } else {
                        Preference::B
                    };
                    (*seat, Some(a), pref, query.origin, None)
                }
                (
                    Pending::Answer { seat, query },
                    Response::Answer {
                        preference,
                        response_ms,
                    },
                ) => (
                    *seat,
                    Some(query.direction.clone()),
                    preference,
                    query.origin,
                    response_ms,
                ),
                (Pending::Teach { seat, slate }, Response::Simulated) => {
                    let best = slate.first().ok_or(ModelError::Setting {
                        what: "teacher candidates",
                        min: 1,
                        got: 0,
                    })?;
                    (
                        *seat,
                        Some(best.direction.clone()),
                        Preference::A,
                        best.origin,
                        None,
                    )
                }
                (
                    Pending::Teach { seat, .. },
                    Response::Teach {
                        direction,
                        origin,
                        preference,
                        response_ms,
                    },
                ) => {
                    if direction.len() != self.config.d {
                        return Err(ModelError::Length {
                            expected: self.config.d,
                            got: direction.len(),
                        }
                        .into());
                    }
                    let unit = crate::core::sphere::normalize(direction)?;
                    (*seat, Some(unit), preference, origin, response_ms)
                }
                (Pending::Answer { .. }, other) => {
                    return Err(SessionError::WrongResponse {
                        needed: "an answer",
                        got: other.name(),
                    })
                }
                (Pending::Teach { .. }, other) => {
                    return Err(SessionError::WrongResponse {
                        needed: "a teaching query",
                        got: other.name(),
                    })
                }
            };
        let kind = self.seats[seat].spec.kind;
        let likelihood = self.seats[seat].spec.likelihood()?;
        let oriented = match preference {
            Preference::A => constraint_dir,
            Preference::B => constraint_dir.map(|a| -a),
            Preference::CantTell => None,
        };
        let mut events = vec![Event::Answered {
            round,
            seat,
            kind,
            preference,
            origin,
            direction: oriented.clone(),
            agrees_with_target: oriented.as_ref().map(|a| a.dot(&self.target) >= 0.0),
            response_ms,
        }];
        let mut removed = None;
        if let Some(a) = oriented {
            let constraint = Constraint::new(a, likelihood)?;
            removed = Some(self.learner.removed_mass(&constraint.direction));
            let outcome = self.learner.absorb(&constraint)?;
            events.push(Event::ConstraintApplied {
                round,
                recipient: Recipient::Learner,
                outcome,
            });
            if self.config.condition.teacher_guided() && self.config.condition != Condition::Ideal {
                if let Some(model) = self.seats[seat].model.as_mut() {
                    let outcome = model.absorb(&constraint)?;
                    events.push(Event::ConstraintApplied {
                        round,
                        recipient: Recipient::Model(seat),
                        outcome,
                    });
                }
            }
        }
        if self.config.condition == Condition::Ideal {
            self.sync_models();
        }
        let metrics = self.measure(round, Some(seat), removed)?;
        self.metrics.push(metrics.clone());
        events.push(Event::RoundCompleted(metrics));
        self.round += 1;
        self.begin_round(&mut events)?;
        self.history.extend(events.iter().cloned());
        Ok(events)
    }

    fn sync_models(&mut self) {
        for seat in &mut self.seats {
            seat.model = Some(self.learner.clone());
        }
    }

    /// Prepares the current round: statements at a turn's start, then the query or slate.
    fn begin_round(&mut self, events: &mut Vec<Event>) -> Result<(), SessionError> {
        self.round_statements = (0, 0);
        if self.round > self.config.rounds {
            self.pending = Pending::Finished;
            events.push(Event::Finished {
                rounds: self.config.rounds,
            });
            return Ok(());
        }
        let round = self.round;
        let seat = self.seat_of_round(round);
        if (round - 1) % self.config.turns_per_seat == 0 {
            events.push(Event::TurnStarted { round, seat });
            if self.config.condition == Condition::Ideal {
                self.sync_models();
            }
            if let Some(kind) = self.config.condition.statements() {
                for _ in 0..self.config.budget {
                    self.send_statement(kind, round, seat, events)?;
                }
            }
        }
        self.pending = if self.config.condition.teacher_guided() {
            let Seat {
                model: Some(model),
                rng,
                ..
            } = &mut self.seats[seat]
            else {
                unreachable!("teacher conditions give every seat a model");
            };
            let slate = teacher_slate(model, &self.target, &self.config.query, rng);
            if let Some(best) = slate.first() {
                events.push(Event::QueryPosed {
                    round,
                    seat,
                    query: best.clone(),
                    slate_len: slate.len(),
                });
            }
            Pending::Teach { seat, slate }
        } else {
            let query = select_evr(&self.learner, &self.config.query, &mut self.learner_rng)?;
            events.push(Event::QueryPosed {
                round,
                seat,
                query: query.clone(),
                slate_len: 1,
            });
            Pending::Answer { seat, query }
        };
        Ok(())
    }

    fn send_statement(
        &mut self,
        kind: StatementKind,
        round: usize,
        seat: usize,
        events: &mut Vec<Event>,
    ) -> Result<(), SessionError> {
        let offset: f64 = self.statement_rng.random::<f64>();
        let model = self.seats[seat]
            .model
            .as_ref()
            .expect("statement conditions give every seat a model");
        let (statement, baseline) = match kind {
            StatementKind::Mean => (
                mean_statement(&self.learner, self.config.statement.max_learner_cut),
                None,
            ),
            StatementKind::Tom2 => match tom2_statement(
                &self.learner,
                model,
                &self.config.statement,
                offset,
                &mut self.statement_rng,
                &mut self.solver,
            )? {
                Tom2Choice::Send(s) => (Some(s), None),
                Tom2Choice::Silence { baseline } => (None, Some(baseline)),
            },
        };
        let Some(statement) = statement else {
            self.round_statements.1 += 1;
            events.push(Event::StatementWithheld {
                round,
                seat,
                baseline,
            });
            return Ok(());
        };
        // The statement's effect is measured at the scoring resolution, with the offset the
        // selection used (for ToM-2, `before` is the baseline it scored against).
        let points = self.config.statement.scoring_points;
        let before = self.model_error_of(seat, points, offset)?;
        // Where every seat's error is reported (the console), the change is also measured
        // as the reported metric, so what a screen calls "model error" is one number.
        let reported = match (self.config.metric_scope, self.metrics.last()) {
            (MetricScope::AllSeats, Some(m)) => {
                let (p, o) = (self.config.emd_points, m.offset.unwrap_or(0.5));
                Some((p, o, self.model_error_of(seat, p, o)?))
            }
            _ => None,
        };
        let constraint = Constraint::hard(statement.direction.clone())?;
        let outcome = self.seats[seat]
            .model
            .as_mut()
            .expect("statement conditions give every seat a model")
            .absorb(&constraint)?;
        let after = self.model_error_of(seat, points, offset)?;
        let (reported_emd_before, reported_emd_after) = match reported {
            Some((points, offset, before)) => (
                Some(before),
                Some(self.model_error_of(seat, points, offset)?),
            ),
            None => (None, None),
        };
        self.round_statements.0 += 1;
        events.push(Event::StatementSent {
            round,
            seat,
            statement,
            outcome,
            model_emd_before: before,
            model_emd_after: after,
            reported_emd_before,
            reported_emd_after,
        });
        Ok(())
    }

    fn model_error_of(
        &mut self,
        seat: usize,
        points: EmdPoints,
        offset: f64,
    ) -> Result<f64, SessionError> {
        let model = self.seats[seat]
            .model
            .as_ref()
            .expect("only seats with a model are measured");
        Ok(model_error(
            model,
            &self.learner,
            points,
            offset,
            &mut self.solver,
        )?)
    }

    fn measure(
        &mut self,
        round: usize,
        seat: Option<usize>,
        removed_mass: Option<f64>,
    ) -> Result<RoundMetrics, SessionError> {
        let offset: f64 = self.metric_rng.random::<f64>();
        let mut model_emd = Vec::with_capacity(self.seats.len());
        for s in 0..self.seats.len() {
            let measured = match self.config.metric_scope {
                MetricScope::AllSeats => true,
                // Round 0 has no active seat: measure the first teacher's (a copy of the prior).
                MetricScope::ActiveSeat => seat.unwrap_or(0) == s,
            };
            model_emd.push(match self.seats[s].model {
                Some(_) if measured => {
                    Some(self.model_error_of(s, self.config.emd_points, offset)?)
                }
                _ => None,
            });
        }
        let floor = sampling_floor(
            &self.learner,
            self.config.emd_points,
            offset,
            &mut self.solver,
        )?;
        let counters = self.learner.counters();
        Ok(RoundMetrics {
            round,
            seat,
            alignment: self.learner.alignment(&self.target),
            model_emd,
            floor,
            removed_mass,
            resamples: counters.resamples,
            regenerations: counters.regenerations,
            rejected: counters.rejected,
            statements_sent: self.round_statements.0,
            statements_withheld: self.round_statements.1,
            offset: Some(offset),
        })
    }
}
