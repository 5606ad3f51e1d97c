//! The rulebook: who may do what, and when. Every front end (the console, the host and its
//! joined terminals, the script player) sends an [`Intent`] for an [`Actor`] to
//! [`Session::act`], which either applies it or refuses it with a typed [`Refusal`] and
//! changes nothing. The rules live here once:
//!
//! * an answer (`answer`, `pick`, `compose`) names the round whose query was on screen when
//!   it was given; one for another round is [`Refusal::Stale`] (a key typed while the last
//!   answer was being computed belongs to that query, not to the next);
//! * a seat acts only in its own round, only while a person plays it, and (from its own
//!   terminal) only after reading its hand-off card for the turn ([`Intent::Ready`]);
//! * "about equal" needs the seat's tie band; a slate pick needs an entry of the slate; a
//!   composed query needs `d` finite numbers, not all zero;
//! * scoring a composed query ([`Intent::Score`]) is a preview on the seat's own model: it
//!   changes nothing and is never refused as out of turn;
//! * only the experimenter plays a simulated seat's step or switches a seat's kind. The
//!   experimenter's own keyboard (the console, where people pass one keyboard and the
//!   console's card says whose turn it is) may give a person's step without a hand-off read.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::core::query::Origin;
use crate::sim::probe::{Misfit, ProbeAnswer};
use crate::sim::questionnaire::Answer;

use super::config::{SeatKind, SessionError};
use super::event::{Event, Pending, Preference, Response};
use super::protocol::Session;

/// Who acts: the experimenter (the console's keyboard, the host itself) or a seat's own
/// terminal (numbered from 0).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "actor", content = "seat")]
pub enum Actor {
    Experimenter,
    Seat(usize),
}

/// What an actor asks of the session. This is the live protocol's `action` (its tag and
/// fields are the protocol's since version 1; `round` and `after_reconnect` were added in
/// version 2 and may be left out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "action", rename_all = "snake_case")]
pub enum Intent {
    /// The hand-off card was read: the seat's step is shown from now (its response time
    /// starts).
    Ready,
    /// `evr`: the answer to the learner's query.
    Answer {
        preference: Preference,
        response_ms: Option<u64>,
        #[serde(flatten)]
        given: Given,
    },
    /// Teacher conditions: slate entry `index` (from 0), with the side preferred.
    Pick {
        index: usize,
        preference: Preference,
        response_ms: Option<u64>,
        #[serde(flatten)]
        given: Given,
    },
    /// Teacher conditions: a composed query (A − B), with the side preferred.
    Compose {
        direction: Vec<f64>,
        preference: Preference,
        response_ms: Option<u64>,
        #[serde(flatten)]
        given: Given,
    },
    /// The removed mass `V(a)` of a query being composed, on the seat's own model (a
    /// preview: nothing changes).
    Score { direction: Vec<f64> },
    /// The experimenter's: a simulated seat takes its step.
    Simulate,
    /// The experimenter's: seat `seat` (from 0) is played by a person or simulated.
    SetSeatKind { seat: usize, kind: SeatKind },
    /// A study's page ([`crate::sim::walk`]): go on from a page of text, or hand in a
    /// questionnaire whose every item is answered. `page` names the page on screen
    /// ([`Walk::number`](crate::sim::walk::Walk::number)); `None`: whatever page is up.
    Continue {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        page: Option<usize>,
    },
    /// The consent form: agreed, or declined (the participant leaves the team).
    Consent {
        agree: bool,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        page: Option<usize>,
    },
    /// A questionnaire's item `item` (from 0) answered with `value`: a point of its scale
    /// (a choice's number), or words.
    Respond {
        item: usize,
        value: Answer,
        response_ms: Option<u64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        page: Option<usize>,
    },
    /// The answer to the probe up ([`crate::sim::probe`]). `probe` names the probe on
    /// screen (its [`Probe::number`](crate::sim::probe::Probe::number)); `None`: whatever
    /// probe is up.
    Probe {
        answer: ProbeAnswer,
        response_ms: Option<u64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        probe: Option<usize>,
        /// Set by the host (a terminal cannot claim it): the seat's terminal re-attached
        /// since the probe was first shown, and `response_ms` is measured from then.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        after_reconnect: bool,
    },
}

/// When an answer was given: the round whose query was on screen (`None`: whatever round
/// is pending), and whether the seat's terminal had re-attached since the query was first
/// shown (set by the host, which measures `response_ms` from the first showing then).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Given {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub round: Option<usize>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub after_reconnect: bool,
}

impl Given {
    /// An answer to round `round`'s query.
    pub fn round(round: usize) -> Self {
        Given {
            round: Some(round),
            after_reconnect: false,
        }
    }
}

impl Intent {
    /// The answer's response time and stamp, for the three answering intents.
    pub fn timing_mut(&mut self) -> Option<(&mut Option<u64>, &mut Given)> {
        match self {
            Intent::Answer {
                response_ms, given, ..
            }
            | Intent::Pick {
                response_ms, given, ..
            }
            | Intent::Compose {
                response_ms, given, ..
            } => Some((response_ms, given)),
            _ => None,
        }
    }

    /// The intent's tag in the protocol (`"answer"`, `"score"`, …).
    pub fn name(&self) -> &'static str {
        match self {
            Intent::Ready => "ready",
            Intent::Answer { .. } => "answer",
            Intent::Pick { .. } => "pick",
            Intent::Compose { .. } => "compose",
            Intent::Score { .. } => "score",
            Intent::Simulate => "simulate",
            Intent::SetSeatKind { .. } => "set_seat_kind",
            Intent::Continue { .. } => "continue",
            Intent::Consent { .. } => "consent",
            Intent::Respond { .. } => "respond",
            Intent::Probe { .. } => "probe",
        }
    }

    /// Whether this intent is a study page's (decided by the walk, not the session).
    pub fn is_page_action(&self) -> bool {
        matches!(
            self,
            Intent::Continue { .. } | Intent::Consent { .. } | Intent::Respond { .. }
        )
    }

    /// The page a page action names.
    pub fn page(&self) -> Option<usize> {
        match self {
            Intent::Continue { page }
            | Intent::Consent { page, .. }
            | Intent::Respond { page, .. } => *page,
            _ => None,
        }
    }

    /// Whether this intent answers the pending step.
    pub fn is_answer(&self) -> bool {
        matches!(
            self,
            Intent::Answer { .. } | Intent::Pick { .. } | Intent::Compose { .. }
        )
    }
}

/// Why an intent was refused. The session is unchanged by every refusal but
/// [`Refusal::Failed`]. [`Refusal::code`] is stable (the protocol's `refused` carries it).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Refusal {
    #[error("an answer typed for round {typed_for}, whose answer was already given (round {now} is being played)")]
    Stale { typed_for: usize, now: usize },
    #[error("the session is over")]
    Finished,
    #[error("not {seat}'s turn: round {round} is {playing}'s")]
    NotYourTurn {
        seat: String,
        round: usize,
        playing: String,
    },
    #[error("{0} is being played by a simulated teacher")]
    SeatSimulated(String),
    #[error("the hand-off card is not yet confirmed")]
    HandoffUnread,
    #[error("the learner asks for an answer")]
    NeedsAnswer,
    #[error("this round asks for a teaching query")]
    NeedsTeaching,
    #[error("the slate has {len} entries, not {}", .index + 1)]
    SlateIndex { len: usize, index: usize },
    #[error("\"about equal\" needs a tie band: start the session with --tie (e.g. --tie 0.1)")]
    NoTieBand,
    #[error("a composed query needs at least one non-zero difference")]
    EmptyQuery,
    #[error("a composed query needs {expected} finite numbers (got {got})")]
    BadQuery { expected: usize, got: usize },
    #[error("only the experimenter can do that")]
    ExperimenterOnly,
    #[error("{0}'s step is a person's, not a simulated teacher's")]
    PersonsStep(String),
    #[error("no seat {0} (seats are numbered from 1)")]
    NoSeat(usize),
    #[error("this condition has no teacher's model to score a query on")]
    NoModel,
    #[error("a page is up: the session's steps wait until everyone is done with it")]
    PageUp,
    #[error("no page is up: a block is being played")]
    NoPage,
    #[error("done with these pages: waiting for the others")]
    PagesDone,
    #[error("an answer for page {typed_for}, which was left (page {now} is up)")]
    StalePage { typed_for: usize, now: usize },
    #[error("this page is not the consent form")]
    NotConsent,
    #[error("the consent form asks to agree or decline")]
    NeedsConsent,
    #[error("this page has no questions: continue")]
    NotQuestionnaire,
    #[error("the questionnaire has {len} items, not {}", .index + 1)]
    ItemIndex { len: usize, index: usize },
    #[error("{value} is not on the scale ({from} to {to} in steps of {step})")]
    OffScale {
        value: i32,
        from: i32,
        to: i32,
        step: i32,
    },
    #[error("{}", if *.words { "this question is answered in words: one line, not empty" } else { "this question is answered with a number" })]
    AnswerForm { words: bool },
    #[error("an answer of at most {max_chars} characters")]
    TooLong { max_chars: usize },
    #[error("question {item} has no answer yet")]
    Unanswered { item: usize },
    #[error("a probe is up: answer it first")]
    ProbeUp,
    #[error("no probe is up")]
    NoProbe,
    #[error("an answer for probe {typed_for}, which was answered (probe {now} is up)")]
    StaleProbe { typed_for: usize, now: usize },
    #[error("{0}")]
    BadProbe(Misfit),
    #[error("this participant has left the study")]
    LeftTeam,
    #[error("a page is the participant's to answer")]
    PersonsPage,
    /// The intent was valid but the step could not be computed.
    #[error("{0}")]
    Failed(SessionError),
}

impl Refusal {
    /// The refusal's stable name, in snake_case.
    pub fn code(&self) -> &'static str {
        match self {
            Refusal::Stale { .. } => "stale",
            Refusal::Finished => "finished",
            Refusal::NotYourTurn { .. } => "not_your_turn",
            Refusal::SeatSimulated(_) => "seat_simulated",
            Refusal::HandoffUnread => "handoff_unread",
            Refusal::NeedsAnswer => "needs_answer",
            Refusal::NeedsTeaching => "needs_teaching",
            Refusal::SlateIndex { .. } => "slate_index",
            Refusal::NoTieBand => "no_tie_band",
            Refusal::EmptyQuery => "empty_query",
            Refusal::BadQuery { .. } => "bad_query",
            Refusal::ExperimenterOnly => "experimenter_only",
            Refusal::PersonsStep(_) => "persons_step",
            Refusal::NoSeat(_) => "no_seat",
            Refusal::NoModel => "no_model",
            Refusal::PageUp => "page_up",
            Refusal::NoPage => "no_page",
            Refusal::PagesDone => "pages_done",
            Refusal::StalePage { .. } => "stale_page",
            Refusal::NotConsent => "not_consent",
            Refusal::NeedsConsent => "needs_consent",
            Refusal::NotQuestionnaire => "not_questionnaire",
            Refusal::ItemIndex { .. } => "item_index",
            Refusal::OffScale { .. } => "off_scale",
            Refusal::AnswerForm { .. } => "answer_form",
            Refusal::TooLong { .. } => "too_long",
            Refusal::Unanswered { .. } => "unanswered",
            Refusal::ProbeUp => "probe_up",
            Refusal::NoProbe => "no_probe",
            Refusal::StaleProbe { .. } => "stale_probe",
            Refusal::BadProbe(_) => "bad_probe",
            Refusal::LeftTeam => "left_team",
            Refusal::PersonsPage => "persons_page",
            Refusal::Failed(_) => "failed",
        }
    }

    /// Every code, for the README's table and its test.
    pub const CODES: [&'static str; 34] = [
        "stale",
        "finished",
        "not_your_turn",
        "seat_simulated",
        "handoff_unread",
        "needs_answer",
        "needs_teaching",
        "slate_index",
        "no_tie_band",
        "empty_query",
        "bad_query",
        "experimenter_only",
        "persons_step",
        "no_seat",
        "no_model",
        "page_up",
        "no_page",
        "pages_done",
        "stale_page",
        "not_consent",
        "needs_consent",
        "not_questionnaire",
        "item_index",
        "off_scale",
        "answer_form",
        "too_long",
        "unanswered",
        "probe_up",
        "no_probe",
        "stale_probe",
        "bad_probe",
        "left_team",
        "persons_page",
        "failed",
    ];
}

/// What an accepted intent did.
#[derive(Debug, Clone, PartialEq)]
pub enum Acted {
    /// The events that followed (none for a hand-off read or a seat switch).
    Events(Vec<Event>),
    /// A preview's value: `V(a)` of `direction` on `seat`'s model (`None`: not a direction
    /// of the model's dimension).
    Scored {
        seat: usize,
        direction: Vec<f64>,
        removed_mass: Option<f64>,
    },
}

impl Session {
    /// Applies `intent` for `actor`, or refuses it and changes nothing (see the module
    /// docs for the rules).
    pub fn act(&mut self, actor: Actor, intent: Intent) -> Result<Acted, Refusal> {
        if let Intent::Score { direction } = intent {
            return self.score(actor, direction);
        }
        if intent.is_page_action() {
            return Err(Refusal::NoPage);
        }
        match (actor, intent) {
            (Actor::Seat(_), Intent::Simulate | Intent::SetSeatKind { .. }) => {
                Err(Refusal::ExperimenterOnly)
            }
            (Actor::Experimenter, Intent::SetSeatKind { seat, kind }) => {
                self.set_seat_kind(seat, kind)
                    .map_err(|_| Refusal::NoSeat(seat + 1))?;
                Ok(Acted::Events(Vec::new()))
            }
            (Actor::Experimenter, Intent::Simulate) => {
                let seat = self.current_seat().ok_or(Refusal::Finished)?;
                if !self.awaits_simulated() {
                    return Err(Refusal::PersonsStep(self.seats[seat].spec.name.clone()));
                }
                if self.probe_up().is_some() {
                    return Ok(Acted::Events(self.simulate_probe()));
                }
                self.step(Response::Simulated, false)
            }
            (
                actor,
                Intent::Probe {
                    answer,
                    response_ms,
                    probe,
                    after_reconnect,
                },
            ) => self.probe_step(actor, answer, (response_ms, after_reconnect), probe),
            (actor, intent) => self.person_step(actor, intent),
        }
    }

    /// Whether seat `seat` has read its hand-off card for its current turn.
    pub fn handoff_read(&self, seat: usize) -> bool {
        self.ready.get(seat).copied().unwrap_or(false)
    }

    fn score(&self, actor: Actor, direction: Vec<f64>) -> Result<Acted, Refusal> {
        let seat = match actor {
            Actor::Seat(s) => s,
            Actor::Experimenter => self.current_seat().ok_or(Refusal::Finished)?,
        };
        let model = self.seats.get(seat).ok_or(Refusal::NoSeat(seat + 1))?;
        let model = model.model.as_ref().ok_or(Refusal::NoModel)?;
        let removed_mass = (direction.len() == model.dim())
            .then(|| crate::core::sphere::normalize(DVector::from_vec(direction.clone())).ok())
            .flatten()
            .map(|a| model.removed_mass(&a));
        Ok(Acted::Scored {
            seat,
            direction,
            removed_mass,
        })
    }

    /// A person's hand-off read or answer.
    fn person_step(&mut self, actor: Actor, mut intent: Intent) -> Result<Acted, Refusal> {
        let given = intent.timing_mut().map(|(_, g)| *g).unwrap_or_default();
        if let Some(typed_for) = given.round.filter(|&r| r != self.round) {
            return Err(Refusal::Stale {
                typed_for,
                now: self.round,
            });
        }
        let seat = self.current_seat().ok_or(Refusal::Finished)?;
        let name = |s: usize| self.seats[s].spec.name.clone();
        if let Actor::Seat(s) = actor {
            if s >= self.seats.len() {
                return Err(Refusal::NoSeat(s + 1));
            }
            if s != seat {
                return Err(Refusal::NotYourTurn {
                    seat: name(s),
                    round: self.round,
                    playing: name(seat),
                });
            }
        }
        let spec = &self.seats[seat].spec;
        if spec.kind != SeatKind::Human {
            return Err(Refusal::SeatSimulated(name(seat)));
        }
        if intent == Intent::Ready {
            self.ready[seat] = true;
            return Ok(Acted::Events(Vec::new()));
        }
        if matches!(actor, Actor::Seat(_)) && !self.ready[seat] {
            return Err(Refusal::HandoffUnread);
        }
        if self.probe_up().is_some() {
            return Err(Refusal::ProbeUp);
        }
        let can_tie = spec.can_tie();
        let response = match (intent, &self.pending) {
            (
                Intent::Answer {
                    preference,
                    response_ms,
                    ..
                },
                Pending::Answer { .. },
            ) => {
                tie_allowed(preference, can_tie)?;
                Response::Answer {
                    preference,
                    response_ms,
                }
            }
            (
                Intent::Pick {
                    index,
                    preference,
                    response_ms,
                    ..
                },
                Pending::Teach { slate, .. },
            ) => {
                let q = slate.get(index).ok_or(Refusal::SlateIndex {
                    len: slate.len(),
                    index,
                })?;
                tie_allowed(preference, can_tie)?;
                Response::Teach {
                    direction: q.direction.clone(),
                    origin: q.origin,
                    preference,
                    response_ms,
                }
            }
            (
                Intent::Compose {
                    direction,
                    preference,
                    response_ms,
                    ..
                },
                Pending::Teach { .. },
            ) => {
                if direction.len() != self.config.d || !direction.iter().all(|v| v.is_finite()) {
                    return Err(Refusal::BadQuery {
                        expected: self.config.d,
                        got: direction.len(),
                    });
                }
                if direction.iter().all(|v| v.abs() < 1e-9) {
                    return Err(Refusal::EmptyQuery);
                }
                tie_allowed(preference, can_tie)?;
                Response::Teach {
                    direction: DVector::from_vec(direction),
                    origin: Origin::Composed,
                    preference,
                    response_ms,
                }
            }
            (_, Pending::Answer { .. }) => return Err(Refusal::NeedsAnswer),
            (_, _) => return Err(Refusal::NeedsTeaching),
        };
        self.step(response, given.after_reconnect)
    }

    /// A person's answer to the probe up: from its seat (or the experimenter's keyboard),
    /// for the probe on screen, after the turn's hand-off card (a probe in a round).
    fn probe_step(
        &mut self,
        actor: Actor,
        answer: ProbeAnswer,
        (response_ms, after_reconnect): (Option<u64>, bool),
        typed_for: Option<usize>,
    ) -> Result<Acted, Refusal> {
        let probe = self.probe_up().ok_or(Refusal::NoProbe)?;
        let (seat, now) = (probe.seat, probe.number);
        let in_round = probe.round <= self.config.rounds;
        if let Some(typed_for) = typed_for.filter(|&t| t != now) {
            return Err(Refusal::StaleProbe { typed_for, now });
        }
        let name = |s: usize| self.seats[s].spec.name.clone();
        if let Actor::Seat(s) = actor {
            if s >= self.seats.len() {
                return Err(Refusal::NoSeat(s + 1));
            }
            if s != seat {
                return Err(Refusal::NotYourTurn {
                    seat: name(s),
                    round: self.round.min(self.config.rounds),
                    playing: name(seat),
                });
            }
            if in_round && !self.ready[seat] {
                return Err(Refusal::HandoffUnread);
            }
        }
        if self.seats[seat].spec.kind != SeatKind::Human {
            return Err(Refusal::SeatSimulated(name(seat)));
        }
        (self.answer_probe(answer, response_ms, false, after_reconnect))
            .map(Acted::Events)
            .map_err(Refusal::BadProbe)
    }

    fn step(&mut self, response: Response, after_reconnect: bool) -> Result<Acted, Refusal> {
        self.submit_given(response, after_reconnect)
            .map(Acted::Events)
            .map_err(Refusal::Failed)
    }
}

fn tie_allowed(preference: Preference, can_tie: bool) -> Result<(), Refusal> {
    if preference == Preference::AboutEqual && !can_tie {
        return Err(Refusal::NoTieBand);
    }
    Ok(())
}
