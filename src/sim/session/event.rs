//! What a session asks for, what it is given, and what it reports: the pending step, the
//! responses, the events and the per-round metrics.

use nalgebra::DVector;
use serde::{Deserialize, Serialize};

use crate::core::belief::UpdateOutcome;
use crate::core::query::{Origin, ScoredQuery};
use crate::core::statement::{PolicyNote, UnderstandingStatement};

use super::config::SeatKind;
use crate::sim::probe::{Moment, Probe, ProbeAnswer, ProbeScore};

/// A person's (or the simulated policy's) answer to "do you prefer A or B?", where the
/// query direction is `ψ(A) − ψ(B)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preference {
    A,
    B,
    /// No constraint; logged. A simulated teacher that skips answers this.
    CantTell,
    /// "About equal": a simulated teacher with a tie band
    /// ([`super::config::SimulatedTeacher`]); absorbed with the tie's likelihood.
    AboutEqual,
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
    /// Another seat's step as shown to a viewer who may not see it ([`SessionView::seen_by`]
    /// in study mode): whose it is, not what it asks. A session itself never waits on it.
    ///
    /// [`SessionView::seen_by`]: super::SessionView::seen_by
    Hidden {
        seat: usize,
    },
    Finished,
}

impl Pending {
    /// The seat whose step this is (`None` once finished).
    pub fn seat(&self) -> Option<usize> {
        match self {
            Pending::Answer { seat, .. }
            | Pending::Teach { seat, .. }
            | Pending::Hidden { seat } => Some(*seat),
            Pending::Finished => None,
        }
    }

    pub fn is_finished(&self) -> bool {
        *self == Pending::Finished
    }

    /// Whether this step belongs to a simulated seat, given every seat's kind in seat order.
    pub fn awaits_simulated(&self, kinds: impl IntoIterator<Item = SeatKind>) -> bool {
        self.seat()
            .is_some_and(|s| kinds.into_iter().nth(s) == Some(SeatKind::Simulated))
    }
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
    pub(super) fn name(&self) -> &'static str {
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
    /// the [`MetricScope`](super::MetricScope) leaves it unmeasured.
    pub model_emd: Vec<Option<f64>>,
    /// The EMD between two independent reductions of the learner's belief.
    pub floor: f64,
    /// `V(a)` on the learner of this round's applied constraint (`None` if none applied).
    pub removed_mass: Option<f64>,
    pub resamples: u64,
    pub regenerations: u64,
    pub rejected: u64,
    /// Statements sent at the start of this round, and the rest of the statement policy's
    /// most (the budget, under `fixed:u`) left unsent, by silence or by the policy: the two
    /// add up to the policy's most at every hand-off.
    pub statements_sent: usize,
    pub statements_withheld: usize,
    /// The systematic-reduction offset this round's model errors and floor were measured
    /// with, so they can be recomputed exactly from the beliefs (absent in older saves).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset: Option<f64>,
}

/// The statements of the round being prepared so far: sent, and withheld by silence. Saved
/// as the pair `[sent, withheld]`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "(usize, usize)", into = "(usize, usize)")]
pub struct RoundStatements {
    pub sent: usize,
    pub withheld: usize,
}

impl From<(usize, usize)> for RoundStatements {
    fn from((sent, withheld): (usize, usize)) -> Self {
        RoundStatements { sent, withheld }
    }
}

impl From<RoundStatements> for (usize, usize) {
    fn from(r: RoundStatements) -> Self {
        (r.sent, r.withheld)
    }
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
        /// Why an adaptive statement policy sent it (`None` under `fixed:u`, not written).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        policy: Option<PolicyNote>,
    },
    /// No statement was sent: ToM-2 found none lowering the scored model error below
    /// `baseline`, or the mean statement would not have been true of the learner (`None`),
    /// or an adaptive statement policy stopped (`policy` says why; `baseline` is then the
    /// model error it looked at). `withheld` is how many of the policy's statements this
    /// silence leaves unsent (1, and not written, but when a policy stops early).
    StatementWithheld {
        round: usize,
        seat: usize,
        baseline: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        policy: Option<PolicyNote>,
        #[serde(default = "one", skip_serializing_if = "is_one")]
        withheld: usize,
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
        /// Milliseconds from the query's first showing to the answer (a person's).
        response_ms: Option<u64>,
        /// The seat's terminal had re-attached since the query was first shown (then the
        /// host measured `response_ms` from that first showing). Not written when false, so
        /// saves and logs read and write as before.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        after_reconnect: bool,
    },
    ConstraintApplied {
        round: usize,
        recipient: Recipient,
        outcome: UpdateOutcome,
    },
    RoundCompleted(RoundMetrics),
    /// A probe put to `probe.seat` ([`crate::sim::probe`]): what it asks, and for a
    /// prediction its pairs.
    ProbePut {
        probe: Probe,
    },
    /// The probe that was up, answered: the answer, its score against the learner's belief
    /// (`measured`), and the score against the learner's belief of the answer the learner's
    /// explicit model of that teacher gives (`modelled`; none without one, as in `evr`).
    Probed {
        round: usize,
        seat: usize,
        at: Moment,
        answer: ProbeAnswer,
        measured: ProbeScore,
        modelled: Option<ProbeScore>,
        /// A simulated teacher answered (a stand-in for a person's answer, flagged).
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        simulated: bool,
        /// Milliseconds from the probe's first showing to the answer (a person's).
        response_ms: Option<u64>,
        /// The seat's terminal had re-attached since the probe was first shown (then the
        /// host measured `response_ms` from that first showing). Not written when false.
        #[serde(default, skip_serializing_if = "std::ops::Not::not")]
        after_reconnect: bool,
    },
    Finished {
        rounds: usize,
    },
}

fn one() -> usize {
    1
}

fn is_one(n: &usize) -> bool {
    *n == 1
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

/// The seat an event names, if any (numbered from 0, as in the save).
pub fn event_seat(e: &Event) -> Option<usize> {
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
        Event::ProbePut { probe } => Some(probe.seat),
        Event::Probed { seat, .. } => Some(*seat),
        Event::RoundCompleted(m) => m.seat,
        Event::ConstraintApplied { .. } | Event::Finished { .. } => None,
    }
}
