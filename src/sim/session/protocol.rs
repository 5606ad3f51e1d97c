//! The running [`Session`] and its protocol: starting it, preparing each round (statements
//! at a turn's start, then the query or slate), taking the response and measuring the
//! round.

use std::sync::Arc;

use nalgebra::DVector;
use rand::RngExt;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::core::acquisition::select;
use crate::core::belief::{Belief, Constraint};
use crate::core::error::ModelError;
use crate::core::query::{teacher_slate, Origin, ScoredQuery};
use crate::core::reduction::{
    metered_full_model_error, model_error, reduce, reduced_model_error, reduced_sampling_floor,
    sampling_floor, EmdMeter, EmdPoints, Reduced,
};
use crate::core::rng::TeachRng;
use crate::core::sphere::uniform_point;
use crate::core::transport::TransportSolver;

use crate::sim::condition::Condition;
use crate::sim::probe::Probe;

use super::config::{MetricScope, SeatKind, SeatSpec, SessionConfig, SessionError};
mod statements;

use super::event::{
    Event, Pending, Preference, Recipient, Response, RoundMetrics, RoundStatements,
};

/// A teacher's seat: its settings and its model of the learner. A save holds it as it is:
/// the settings' fields (`name`, `kind`, `rationality`), `model` and the generator's state
/// (`rng`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Seat {
    #[serde(flatten)]
    pub spec: SeatSpec,
    /// The teacher's model of the learner (teacher conditions only).
    pub model: Option<Belief>,
    pub(super) rng: TeachRng,
}

/// A running session.
#[derive(Debug, Clone)]
pub struct Session {
    pub(super) config: SessionConfig,
    pub(super) target: DVector<f64>,
    pub(super) learner: Belief,
    pub(super) seats: Vec<Seat>,
    /// The round being played (1-based); `rounds + 1` once finished.
    pub(super) round: usize,
    pub(super) pending: Pending,
    pub(super) learner_rng: TeachRng,
    pub(super) statement_rng: TeachRng,
    pub(super) metric_rng: TeachRng,
    pub(super) solver: TransportSolver,
    /// Where a full-belief EMD reports its progress, if someone watches
    /// ([`Session::set_emd_meter`]).
    pub(super) meter: Option<Arc<EmdMeter>>,
    pub(super) metrics: Vec<RoundMetrics>,
    pub(super) history: Vec<Event>,
    /// Statements of the current round so far.
    pub(super) round_statements: RoundStatements,
    /// Whether each seat has read its hand-off card for its current turn (cleared when its
    /// turn starts; not saved: a resumed session shows every card again).
    pub(super) ready: Vec<bool>,
    /// The probes put and not yet answered, the one up first ([`Session::probe_up`]).
    pub(super) probes: Vec<Probe>,
}

impl Session {
    /// Starts a session: draws the target and the common prior, copies the prior into every
    /// teacher's model, measures round 0 and prepares round 1.
    pub fn new(config: SessionConfig) -> Result<Self, SessionError> {
        Self::new_metered(config, None)
    }

    /// [`Session::new`], with a full-belief model error reporting to `meter` from the first
    /// measurement on (see [`Session::set_emd_meter`]).
    pub fn new_metered(
        config: SessionConfig,
        meter: Option<Arc<EmdMeter>>,
    ) -> Result<Self, SessionError> {
        Self::new_with_solver(config, meter, TransportSolver::new())
    }

    /// [`Session::new_metered`] with its EMDs computed by `solver` (e.g. one that perturbs
    /// its results, [`TransportSolver::with_perturbed_results`], to show that every decision
    /// holds to the decision tolerance). The solver is not saved: a restored session uses a
    /// plain one.
    pub fn new_with_solver(
        config: SessionConfig,
        meter: Option<Arc<EmdMeter>>,
        solver: TransportSolver,
    ) -> Result<Self, SessionError> {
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
            solver,
            meter,
            metrics: Vec::new(),
            history: Vec::new(),
            round_statements: RoundStatements::default(),
            ready: Vec::new(),
            probes: Vec::new(),
        };
        session.ready = vec![false; session.seats.len()];
        let initial = session.measure(0, None, None)?;
        session.metrics.push(initial.clone());
        session.history.push(Event::RoundCompleted(initial));
        let mut events = Vec::new();
        session.begin_round(&mut events)?;
        session.history.extend(events);
        Ok(session)
    }

    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    /// From now on, a full-belief model error ([`EmdPoints::Full`]) reports how far it has
    /// got to `meter` while it runs (the console shows it; the values are the same).
    pub fn set_emd_meter(&mut self, meter: Arc<EmdMeter>) {
        self.meter = Some(meter);
    }

    /// The meter given by [`Session::set_emd_meter`], if any.
    pub fn emd_meter(&self) -> Option<&Arc<EmdMeter>> {
        self.meter.as_ref()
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

    /// Whether the session is over: its rounds played and every probe answered.
    pub fn is_finished(&self) -> bool {
        self.pending.is_finished() && self.probes.is_empty()
    }

    /// What the session needs next.
    pub fn pending(&self) -> &Pending {
        &self.pending
    }

    /// The seat the session waits for: the one a probe is up for, or whose round it is
    /// (`None` once finished).
    pub fn current_seat(&self) -> Option<usize> {
        self.probe_up().map(|p| p.seat).or(self.pending.seat())
    }

    /// Whether the session waits for a simulated seat (its probe, or else its step).
    pub fn awaits_simulated(&self) -> bool {
        self.probe_awaits_simulated().unwrap_or_else(|| {
            self.pending
                .awaits_simulated(self.seats.iter().map(|s| s.spec.kind))
        })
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
        self.config.turn_order().seat_of(round)
    }

    /// Switches a seat (numbered from 0) between human and simulated play. A seat made a
    /// person gets the session's human rationality and tie band; a simulated seat is
    /// noiseless, as the paper's.
    pub fn set_seat_kind(&mut self, seat: usize, kind: SeatKind) -> Result<(), SessionError> {
        let (beta, tie) = (self.config.human_rationality, self.config.human_tie);
        let s = self
            .seats
            .get_mut(seat)
            .ok_or(SessionError::NoSeat(seat + 1))?;
        if s.spec.kind != kind {
            s.spec.kind = kind;
            (s.spec.rationality, s.spec.tie) = match kind {
                SeatKind::Human => (beta, tie),
                SeatKind::Simulated => (None, 0.0),
            };
        }
        Ok(())
    }

    /// Plays simulated seats (their steps and their probes) until a human seat is up or
    /// the session ends.
    pub fn run_simulated(&mut self) -> Result<Vec<Event>, SessionError> {
        let mut events = Vec::new();
        while self.awaits_simulated() {
            if self.probe_up().is_some() {
                events.extend(self.simulate_probe());
            } else {
                events.extend(self.submit(Response::Simulated)?);
            }
        }
        Ok(events)
    }

    /// Gives the pending step its response; returns the events that followed, up to and
    /// including the preparation of the next round.
    pub fn submit(&mut self, response: Response) -> Result<Vec<Event>, SessionError> {
        self.submit_given(response, false)
    }

    /// [`Session::submit`], for an answer given after the seat's terminal re-attached
    /// (`after_reconnect`, recorded in its [`Event::Answered`]).
    pub(super) fn submit_given(
        &mut self,
        response: Response,
        after_reconnect: bool,
    ) -> Result<Vec<Event>, SessionError> {
        if self.probe_up().is_some() {
            return Err(SessionError::ProbeUp);
        }
        let response_is_simulated = matches!(response, Response::Simulated);
        let round = self.round;
        let mut answer = self.answer_of(response)?;
        if response_is_simulated {
            self.noisy(&mut answer);
        }
        answer.after_reconnect = after_reconnect;
        let seat = answer.seat;
        let mut events = Vec::new();
        let removed = self.apply_answer(round, answer, &mut events)?;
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

    /// The answer a response gives to the pending step; an error, and nothing changed, if
    /// the response does not fit it.
    fn answer_of(&self, response: Response) -> Result<Answer, SessionError> {
        match (&self.pending, response) {
            (Pending::Finished, _) => Err(SessionError::Finished),
            (Pending::Hidden { .. }, other) => Err(SessionError::WrongResponse {
                needed: "nothing a viewer can see",
                got: other.name(),
            }),
            (Pending::Answer { seat, query }, Response::Simulated) => {
                Ok(simulated_answer(*seat, query, &self.target))
            }
            (
                Pending::Answer { seat, query },
                Response::Answer {
                    preference,
                    response_ms,
                },
            ) => Ok(Answer {
                seat: *seat,
                direction: query.direction.clone(),
                preference,
                origin: query.origin,
                response_ms,
                after_reconnect: false,
            }),
            (Pending::Teach { seat, slate }, Response::Simulated) => {
                simulated_teaching(*seat, slate)
            }
            (
                Pending::Teach { seat, .. },
                Response::Teach {
                    direction,
                    origin,
                    preference,
                    response_ms,
                },
            ) => Ok(Answer {
                seat: *seat,
                direction: composed_direction(direction, self.config.d)?,
                preference,
                origin,
                response_ms,
                after_reconnect: false,
            }),
            (Pending::Answer { .. }, other) => Err(SessionError::WrongResponse {
                needed: "an answer",
                got: other.name(),
            }),
            (Pending::Teach { .. }, other) => Err(SessionError::WrongResponse {
                needed: "a teaching query",
                got: other.name(),
            }),
        }
    }

    /// A noisy simulated teacher's answer ([`super::config::SimulatedTeacher`]), drawn
    /// from its seat's generator: it skips with probability `skip`, else answers by the
    /// response model at `s = a·x*`. A noiseless teacher draws nothing.
    fn noisy(&mut self, answer: &mut Answer) {
        let teacher = self.config.teacher;
        if teacher.is_noiseless() || self.seats[answer.seat].spec.kind != SeatKind::Simulated {
            return;
        }
        let rng = &mut self.seats[answer.seat].rng;
        if teacher.skip > 0.0 && rng.random::<f64>() < teacher.skip {
            answer.preference = Preference::CantTell;
            return;
        }
        let p = teacher
            .response()
            .probabilities(answer.direction.dot(&self.target));
        let u: f64 = rng.random::<f64>();
        answer.preference = if u < p[0] {
            Preference::A
        } else if u < p[0] + p[1] {
            Preference::B
        } else {
            Preference::AboutEqual
        };
    }

    /// Records the answer and applies the constraint it orients to the learner and, in the
    /// teacher conditions but `ideal`, to the answering seat's model. Returns the removed
    /// mass `V(a)` on the learner (`None` for can't-tell).
    fn apply_answer(
        &mut self,
        round: usize,
        answer: Answer,
        events: &mut Vec<Event>,
    ) -> Result<Option<f64>, SessionError> {
        let seat = answer.seat;
        let kind = self.seats[seat].spec.kind;
        let tie = answer.preference == Preference::AboutEqual;
        // "About equal" agrees with the target inside the answering seat's own tie band.
        let band = self.config.response_of(&self.seats[seat].spec).tie;
        let oriented = answer.oriented();
        let agrees = oriented.as_ref().map(|a| {
            let s = a.dot(&self.target);
            if tie {
                s.abs() < band
            } else {
                s >= 0.0
            }
        });
        events.push(Event::Answered {
            round,
            seat,
            kind,
            preference: answer.preference,
            origin: answer.origin,
            direction: oriented.clone(),
            agrees_with_target: agrees,
            response_ms: answer.response_ms,
            after_reconnect: answer.after_reconnect,
        });
        let Some(a) = oriented else {
            return Ok(None);
        };
        let likelihood = self.config.likelihood(&self.seats[seat].spec, tie)?;
        let constraint = Constraint::new(a, likelihood)?;
        let removed = self.learner.removed_mass(&constraint.direction);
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
        Ok(Some(removed))
    }

    fn sync_models(&mut self) {
        for seat in &mut self.seats {
            seat.model = Some(self.learner.clone());
        }
    }

    /// Prepares the current round: statements at a turn's start, then the query or slate.
    fn begin_round(&mut self, events: &mut Vec<Event>) -> Result<(), SessionError> {
        self.round_statements = RoundStatements::default();
        if self.round > self.config.rounds {
            self.pending = Pending::Finished;
            // Finished once the end's probes, if any, are answered.
            if !self.put_end_probes(events) {
                events.push(Event::Finished {
                    rounds: self.config.rounds,
                });
            }
            return Ok(());
        }
        let round = self.round;
        let seat = self.seat_of_round(round);
        let first_event = events.len();
        let turn_starts = self.config.turn_order().starts_turn(round);
        if turn_starts {
            events.push(Event::TurnStarted { round, seat });
            if let Some(r) = self.ready.get_mut(seat) {
                *r = false;
            }
            if self.config.condition == Condition::Ideal {
                self.sync_models();
            }
            if let Some(kind) = self.config.condition.statements() {
                let policy = self.config.policy();
                let most = policy.max(self.config.budget);
                for k in 0..most {
                    if !self.send_statement(kind, policy, most - k, round, seat, events)? {
                        break;
                    }
                }
            }
        }
        self.pending = if let Some(rule) = self.config.condition.rule() {
            let response = self.config.response_of(&self.seats[seat].spec);
            let query = select(
                rule,
                &self.learner,
                &response,
                &self.config.query,
                &mut self.learner_rng,
            )?;
            events.push(Event::QueryPosed {
                round,
                seat,
                query: query.clone(),
                slate_len: 1,
            });
            Pending::Answer { seat, query }
        } else {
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
        };
        let stated = (events[first_event..].iter())
            .any(|e| matches!(e, Event::StatementSent { seat: s, .. } if *s == seat));
        self.put_turn_probes(round, seat, turn_starts, stated, events);
        Ok(())
    }

    /// The learner's reduction for `points` at `offset` (`None` for [`EmdPoints::Full`]):
    /// made once and shared by every model error measured against the same learner with the
    /// same points and offset, as [`Self::model_error_of`] takes it.
    fn learner_reduction(&self, points: EmdPoints, offset: f64) -> Option<Reduced> {
        (points != EmdPoints::Full).then(|| reduce(&self.learner, points, offset))
    }

    /// The seat's model error against the learner; `learner` is
    /// [`Self::learner_reduction`]`(points, offset)` of the current learner.
    fn model_error_of(
        &mut self,
        seat: usize,
        points: EmdPoints,
        offset: f64,
        learner: Option<&Reduced>,
    ) -> Result<f64, SessionError> {
        let model = self.seats[seat]
            .model
            .as_ref()
            .expect("only seats with a model are measured");
        if let Some(learner) = learner {
            return Ok(reduced_model_error(
                model,
                learner,
                points,
                offset,
                &mut self.solver,
            )?);
        }
        if let (EmdPoints::Full, Some(meter)) = (points, &self.meter) {
            return Ok(metered_full_model_error(model, &self.learner, meter)?);
        }
        Ok(model_error(
            model,
            &self.learner,
            points,
            offset,
            &mut self.solver,
        )?)
    }

    /// The model errors of the seats measured this round (`None` for the others) and the
    /// sampling floor, against the learner with `points` at `offset`.
    ///
    /// With reduced beliefs the learner is reduced once for all of them, and the solves (one
    /// per measured seat, and the floor's) run in parallel, each with its own solver of the
    /// session's solver's settings ([`TransportSolver::with_same_settings`]; a solve never
    /// depends on earlier ones, so the same bits whatever the threads). Full
    /// beliefs are solved one after the other: each takes `N × N` memory, and the meter
    /// shows one solve at a time.
    fn model_errors_and_floor(
        &mut self,
        measured: &[bool],
        points: EmdPoints,
        offset: f64,
    ) -> Result<(Vec<Option<f64>>, f64), SessionError> {
        // The seats measured this round that have a model.
        let measured: Vec<bool> = (self.seats.iter().zip(measured))
            .map(|(seat, &m)| m && seat.model.is_some())
            .collect();
        if points == EmdPoints::Full {
            let mut errors = Vec::with_capacity(measured.len());
            for (seat, &m) in measured.iter().enumerate() {
                errors.push(match m {
                    true => Some(self.model_error_of(seat, points, offset, None)?),
                    false => None,
                });
            }
            let floor = sampling_floor(&self.learner, points, offset, &mut self.solver)?;
            return Ok((errors, floor));
        }
        let learner = reduce(&self.learner, points, offset);
        // One job per measured seat (its model), and the floor last (`None`).
        let jobs: Vec<Option<&Belief>> = (self.seats.iter().zip(&measured))
            .filter(|(_, &m)| m)
            .map(|(seat, _)| seat.model.as_ref())
            .chain([None])
            .collect();
        let solver = &self.solver;
        let results: Vec<Result<f64, ModelError>> = jobs
            .par_iter()
            .map(|job| {
                let mut solver = solver.with_same_settings();
                match job {
                    Some(model) => {
                        reduced_model_error(model, &learner, points, offset, &mut solver)
                    }
                    None => {
                        reduced_sampling_floor(&self.learner, &learner, points, offset, &mut solver)
                    }
                }
            })
            .collect();
        let mut values = Vec::with_capacity(results.len());
        for result in results {
            values.push(result?);
        }
        let floor = values.pop().expect("the floor is the last job");
        let mut measured_values = values.into_iter();
        let errors = (measured.iter())
            .map(|&m| m.then(|| measured_values.next()).flatten())
            .collect();
        Ok((errors, floor))
    }

    fn measure(
        &mut self,
        round: usize,
        seat: Option<usize>,
        removed_mass: Option<f64>,
    ) -> Result<RoundMetrics, SessionError> {
        let offset: f64 = self.metric_rng.random::<f64>();
        let points = self.config.emd_points;
        let measured: Vec<bool> = (0..self.seats.len())
            .map(|s| match self.config.metric_scope {
                MetricScope::AllSeats => true,
                // Round 0 has no active seat: measure the first teacher's (a copy of the prior).
                MetricScope::ActiveSeat => seat.unwrap_or(0) == s,
            })
            .collect();
        let (model_emd, floor) = self.model_errors_and_floor(&measured, points, offset)?;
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
            statements_sent: self.round_statements.sent,
            statements_withheld: self.round_statements.withheld,
            offset: Some(offset),
        })
    }
}

/// A seat's answer to the pending step: the query's direction (A − B), the side preferred,
/// where the query came from and how long the person took.
struct Answer {
    seat: usize,
    direction: DVector<f64>,
    preference: Preference,
    origin: Origin,
    response_ms: Option<u64>,
    after_reconnect: bool,
}

impl Answer {
    /// The constraint's direction as the answer orients it (`None` for can't-tell; the
    /// query's own for "about equal", which has no side).
    fn oriented(&self) -> Option<DVector<f64>> {
        match self.preference {
            Preference::A | Preference::AboutEqual => Some(self.direction.clone()),
            Preference::B => Some(-&self.direction),
            Preference::CantTell => None,
        }
    }
}

/// The simulated policy's answer to the learner's query: noiseless, from the target.
fn simulated_answer(seat: usize, query: &ScoredQuery, target: &DVector<f64>) -> Answer {
    let preference = if query.direction.dot(target) >= 0.0 {
        Preference::A
    } else {
        Preference::B
    };
    Answer {
        seat,
        direction: query.direction.clone(),
        preference,
        origin: query.origin,
        response_ms: None,
        after_reconnect: false,
    }
}

/// The simulated teacher's query: the best of the slate, oriented towards the target (side
/// A, as the slate is).
fn simulated_teaching(seat: usize, slate: &[ScoredQuery]) -> Result<Answer, SessionError> {
    let best = slate.first().ok_or(ModelError::Setting {
        what: "teacher candidates",
        min: 1,
        got: 0,
    })?;
    Ok(Answer {
        seat,
        direction: best.direction.clone(),
        preference: Preference::A,
        origin: best.origin,
        response_ms: None,
        after_reconnect: false,
    })
}

/// A person's teaching direction as a unit vector of `d` numbers.
fn composed_direction(direction: DVector<f64>, d: usize) -> Result<DVector<f64>, SessionError> {
    if direction.len() != d {
        return Err(ModelError::Length {
            expected: d,
            got: direction.len(),
        }
        .into());
    }
    Ok(crate::core::sphere::normalize(direction)?)
}
