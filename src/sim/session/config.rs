//! The settings of a session, their limits and their validation.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::core::belief::{Likelihood, Rejuvenation};
use crate::core::error::ModelError;
use crate::core::query::QuerySettings;
use crate::core::reduction::{dense_emd_memory, emd_memory, EmdPoints};
use crate::core::response::ResponseModel;
use crate::core::rng::SeedPath;
use crate::core::statement::{StatementPolicy, StatementSettings};
use crate::core::transport::EMD_SOLVER_VERSION;

use crate::sim::condition::Condition;
use crate::sim::probe::Schedule;

use super::turns::TurnOrder;

/// Whether a person or the simulated policy plays a seat.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SeatKind {
    Human,
    Simulated,
}

impl SeatKind {
    /// The other kind: what switching a seat makes it.
    pub fn switched(self) -> SeatKind {
        match self {
            SeatKind::Human => SeatKind::Simulated,
            SeatKind::Simulated => SeatKind::Human,
        }
    }
}

/// One teacher's seat as configured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeatSpec {
    pub name: String,
    pub kind: SeatKind,
    /// Rationality `β` of this seat's answers as the learner models them; `None` is
    /// noiseless (hard constraints, as the paper's simulated teachers).
    pub rationality: Option<f64>,
    /// A person's tie band `τ`: with `τ > 0` (and a finite `β`) the person may answer
    /// "about equal", and every answer is absorbed with the banded model's likelihood
    /// ([`crate::core::response`]). `0` (none, the default) is not written, so saves read
    /// and write as before.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub tie: f64,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Checks a person's tie band `tie` for rationality `rationality`: from 0 to below 1, and
/// above 0 only with a finite rationality.
pub fn check_tie(tie: f64, rationality: Option<f64>) -> Result<(), TieError> {
    if !(tie.is_finite() && (0.0..1.0).contains(&tie)) {
        return Err(TieError::OutOfRange(tie));
    }
    if tie > 0.0 && rationality.is_none() {
        return Err(TieError::Noiseless);
    }
    Ok(())
}

/// A tie band that cannot be used ([`check_tie`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TieError {
    #[error("a tie band is from 0 to below 1 (got {0})")]
    OutOfRange(f64),
    #[error("{NOISELESS_TIE}")]
    Noiseless,
}

/// Why a person's "about equal" cannot be taken ([`SessionError::PersonTie`]).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PersonTie {
    /// Seat `seat` (from 1) has a tie band that cannot be used.
    #[error("seat {seat} ({name}): {source}")]
    Seat {
        seat: usize,
        name: String,
        source: TieError,
    },
    /// The console's own band for people (`--tie`) cannot be used.
    #[error(transparent)]
    Console(TieError),
    /// A person answered "about equal" without a tie band.
    #[error("{name} answered \"about equal\", which needs a tie band (the console's --tie)")]
    NoBand { name: String },
}

/// Why a noiseless teacher cannot answer "about equal".
const NOISELESS_TIE: &str = "a tie band needs a finite rationality: a noiseless \"about \
    equal\" confines the belief to a slab |a·x| < τ, which no halfspace cut can hold";

impl SeatSpec {
    pub fn simulated(name: impl Into<String>) -> Self {
        SeatSpec {
            name: name.into(),
            kind: SeatKind::Simulated,
            rationality: None,
            tie: 0.0,
        }
    }

    pub fn human(name: impl Into<String>, rationality: Option<f64>) -> Self {
        SeatSpec {
            name: name.into(),
            kind: SeatKind::Human,
            rationality,
            tie: 0.0,
        }
    }

    /// Whether this seat may answer "about equal": a person with a tie band.
    pub fn can_tie(&self) -> bool {
        self.kind == SeatKind::Human && self.tie > 0.0
    }

    pub(super) fn likelihood(&self) -> Result<Likelihood, ModelError> {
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
    /// `K`, consecutive rounds per seat's turn (saved as `turns_per_seat`, the name of the
    /// console's flag).
    #[serde(rename = "turns_per_seat")]
    pub rounds_per_turn: usize,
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
    /// The tie band `τ` given with it (see [`SeatSpec::tie`]); `0`, not written, by default.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub human_tie: f64,
    /// How simulated seats answer; noiseless (the paper's) unless set, and then not
    /// written, so saves read and write as before.
    #[serde(default, skip_serializing_if = "SimulatedTeacher::is_noiseless")]
    pub teacher: SimulatedTeacher,
    /// How many statements a hand-off sends ([`StatementPolicy`]); `None` is the paper's
    /// `fixed:u` with `u` the budget, and is not written, so saves read and write as
    /// before. Set it with [`SessionConfig::set_policy`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statements: Option<StatementPolicy>,
    /// The probes put to the teachers and when ([`crate::sim::probe`]); none, and not
    /// written, unless set, so saves read and write as before.
    #[serde(default, skip_serializing_if = "Schedule::is_empty")]
    pub probes: Schedule,
    /// The version of the EMD solver that computed the session's EMDs
    /// ([`EMD_SOLVER_VERSION`], today's for a new session). A save without it was computed by
    /// version [`UNRECORDED_EMD_SOLVER`], and that version is not written, so those saves read
    /// and write as before, to the byte. [`Session::restore`](super::Session::restore) sets
    /// today's (the session goes on with today's solver): resumed under its own version a
    /// save continues bit for bit, under another with every decision the same and every EMD
    /// within `1e-9` relative (decisions hold to
    /// [`DECISION_TOLERANCE`](crate::core::transport::DECISION_TOLERANCE)).
    #[serde(
        default = "unrecorded_emd_solver",
        skip_serializing_if = "is_unrecorded_emd_solver"
    )]
    pub emd_solver: u32,
}

/// The EMD solver of every save written before saves recorded it: version 1, which is
/// never written. It stays 1 when [`EMD_SOLVER_VERSION`] is raised, so a save without the
/// field always means the same solver.
pub const UNRECORDED_EMD_SOLVER: u32 = 1;

fn unrecorded_emd_solver() -> u32 {
    UNRECORDED_EMD_SOLVER
}

fn is_unrecorded_emd_solver(v: &u32) -> bool {
    *v == UNRECORDED_EMD_SOLVER
}

/// A simulated teacher that makes mistakes: it answers by the response model
/// ([`crate::core::response`]) with rationality `β` (`None`: noiseless) and tie band `τ`
/// ("about equal" when `|a·x*|` is inside it, for a rational teacher), after skipping the
/// query (no answer, as a person's can't-tell) with probability `skip`. The learner and the
/// teacher's model absorb its answers with the same model's likelihoods
/// ([`SessionConfig::likelihood`]), so a mistake dents a belief and never collapses it.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SimulatedTeacher {
    pub rationality: Option<f64>,
    #[serde(default)]
    pub tie: f64,
    #[serde(default)]
    pub skip: f64,
}

impl SimulatedTeacher {
    pub fn is_noiseless(&self) -> bool {
        *self == SimulatedTeacher::default()
    }

    pub fn response(&self) -> ResponseModel {
        ResponseModel {
            rationality: self.rationality,
            tie: self.tie,
        }
    }

    /// The first problem with these settings, as (setting, message).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if let Some(b) = self.rationality {
            Likelihood::soft(b).map_err(|e| ("rationality", e.to_string()))?;
        }
        if !(self.tie.is_finite() && (0.0..1.0).contains(&self.tie)) {
            return Err((
                "tie",
                format!("a tie band is from 0 to below 1 (got {})", self.tie),
            ));
        }
        if !(self.skip.is_finite() && (0.0..1.0).contains(&self.skip)) {
            return Err((
                "skip",
                format!(
                    "a skip probability is from 0 to below 1 (got {})",
                    self.skip
                ),
            ));
        }
        if self.tie > 0.0 && self.rationality.is_none() {
            return Err(("tie", NOISELESS_TIE.into()));
        }
        Ok(())
    }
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
pub const MAX_ROUNDS_PER_TURN: usize = 10_000;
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
    RoundsPerTurn,
    Budget,
    Seats,
    Rationality,
    Target,
    /// The statement policy (its max, `@u`, is checked as the budget).
    Statements,
}

impl Setting {
    /// The setting's name in messages.
    pub fn label(self) -> &'static str {
        match self {
            Setting::Dims => "dimension d",
            Setting::Particles => "particles",
            Setting::Rounds => "rounds",
            Setting::RoundsPerTurn => "turns per seat",
            Setting::Budget => "statement budget",
            Setting::Seats => "seats",
            Setting::Rationality => "rationality",
            Setting::Target => "target",
            Setting::Statements => "statement policy",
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
            rounds_per_turn: 2,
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
            human_tie: 0.0,
            teacher: SimulatedTeacher::default(),
            statements: None,
            probes: Schedule::default(),
            emd_solver: EMD_SOLVER_VERSION,
        }
    }

    /// The statement policy of every hand-off: the one set, else `fixed:u` of the budget.
    pub fn policy(&self) -> StatementPolicy {
        self.statements
            .unwrap_or(StatementPolicy::Fixed(self.budget))
    }

    /// Sets the statement policy. A `fixed:u` (and a max `@u`) sets the budget `u`, and
    /// `fixed:u` is kept as the budget alone, so a session started with `--statements
    /// fixed:u` is the one started with `--budget u`, to the byte.
    pub fn set_policy(&mut self, policy: StatementPolicy) {
        if let Some(u) = policy.given_max() {
            self.budget = u;
        }
        self.statements = (!policy.is_fixed()).then_some(policy);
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
            Setting::RoundsPerTurn,
            self.rounds_per_turn,
            1,
            MAX_ROUNDS_PER_TURN,
        )?;
        range(Setting::Budget, self.budget, 0, MAX_BUDGET)?;
        if let Some(p) = self.statements {
            range(Setting::Statements, p.max(self.budget), 0, MAX_BUDGET)?;
        }
        range(Setting::Seats, self.seats.len(), 1, MAX_SEATS)?;
        for (i, seat) in self.seats.iter().enumerate() {
            if seat.name.trim().is_empty() {
                return Err(SessionError::SeatName(i + 1));
            }
            seat.likelihood()?;
            if seat.kind == SeatKind::Human || seat.tie != 0.0 {
                check_tie(seat.tie, seat.rationality).map_err(|source| {
                    SessionError::PersonTie(PersonTie::Seat {
                        seat: i + 1,
                        name: seat.name.clone(),
                        source,
                    })
                })?;
            }
        }
        if let Some(b) = self.human_rationality {
            Likelihood::soft(b)?;
        }
        check_tie(self.human_tie, self.human_rationality)
            .map_err(|e| SessionError::PersonTie(PersonTie::Console(e)))?;
        self.teacher
            .check()
            .map_err(|(what, message)| SessionError::Teacher { what, message })?;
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
        let emd = emd_memory(self.emd_points, self.particles, self.d).max(dense_emd_memory(
            self.statement.scoring_points,
            self.particles,
            self.d,
        ));
        beliefs.saturating_add(emd)
    }

    /// How the learner models a seat's answers (the response model its acquisition rule
    /// hedges over): a person's rationality without a tie band, or the simulated teacher's
    /// model.
    pub fn response_of(&self, seat: &SeatSpec) -> ResponseModel {
        match seat.kind {
            SeatKind::Simulated if !self.teacher.is_noiseless() => self.teacher.response(),
            _ => ResponseModel {
                rationality: seat.rationality,
                tie: if seat.kind == SeatKind::Human {
                    seat.tie
                } else {
                    0.0
                },
            },
        }
    }

    /// The likelihood a seat's answer is absorbed with: the constraint is oriented by the
    /// answer (for "about equal", either way), and its likelihood is the response
    /// model's `P(answer | x)`: a hard cut for a noiseless teacher, `σ(β a·x)`
    /// without a band, `σ(β(a·x − τ))` and the tie's with one.
    pub fn likelihood(&self, seat: &SeatSpec, tie: bool) -> Result<Likelihood, SessionError> {
        let response = self.response_of(seat);
        Ok(match (response.rationality, response.tie > 0.0, tie) {
            (None, false, false) => Likelihood::Hard,
            (Some(beta), false, false) => Likelihood::soft(beta)?,
            (Some(beta), true, false) => Likelihood::Banded {
                beta: Likelihood::soft(beta).map(|_| beta)?,
                tie: response.tie,
            },
            (Some(beta), true, true) => Likelihood::Tie {
                beta: Likelihood::soft(beta).map(|_| beta)?,
                tie: response.tie,
            },
            _ if seat.kind == SeatKind::Human => {
                return Err(SessionError::PersonTie(PersonTie::NoBand {
                    name: seat.name.clone(),
                }))
            }
            _ => {
                return Err(SessionError::Teacher {
                    what: "tie",
                    message: "an \"about equal\" answer needs a finite rationality and a tie band"
                        .into(),
                })
            }
        })
    }

    /// The round robin these settings play.
    pub fn turn_order(&self) -> TurnOrder {
        TurnOrder {
            seats: self.seats.len(),
            rounds_per_turn: self.rounds_per_turn,
            rounds: self.rounds,
        }
    }

    pub(super) fn path<'a>(&self, condition: Option<&'a str>, stream: &'a str) -> SeedPath<'a> {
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
    #[error("simulated teacher's {what}: {message}")]
    Teacher { what: &'static str, message: String },
    /// A person's tie band ([`SeatSpec::tie`]) out of range, or an "about equal" from a
    /// person without one.
    #[error("a person's tie band: {0}")]
    PersonTie(PersonTie),
    #[error("seat {0} has an empty name")]
    SeatName(usize),
    #[error("no seat {0} (seats are numbered from 1)")]
    NoSeat(usize),
    /// A restored state whose parts do not fit together.
    #[error("{0}")]
    Inconsistent(String),
    #[error("the session is finished")]
    Finished,
    #[error("a probe is up: it is answered first")]
    ProbeUp,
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
