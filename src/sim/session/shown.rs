//! What a viewer may see of a session at this moment, beside the settings and the round of
//! the [`SessionView`]: the statements in its inbox, each seat's model error as of now, the
//! last message, and whether the pending step is its own. Plain data (serde), computed
//! here once for the console and for every terminal attached to a session.

use serde::{Deserialize, Serialize};

use crate::core::belief::UpdateOutcome;
use crate::core::statement::PolicyNote;

use super::config::SeatKind;
use super::event::{fold_reported_emd, Event, Preference, Recipient, RoundMetrics};
use super::view::{MessageForm, Reveal, SessionView, Viewer};

/// An understanding statement (or a silence) in the inbox.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InboxItem {
    pub round: usize,
    pub seat: usize,
    /// `None` for a withheld statement (silence).
    pub direction: Option<Vec<f64>>,
    /// The seat's model error before and after; for a silence, the error no statement
    /// could lower (`None` when the mean statement was withheld as untrue of the learner).
    pub emd_before: Option<f64>,
    pub emd_after: Option<f64>,
    /// The seat's model error before and after as the reported metric (the number the seat
    /// pane and the chart show); for a silence, the model error it left unchanged. `None`
    /// in a session that did not measure it (older saves).
    pub reported_before: Option<f64>,
    pub reported_after: Option<f64>,
    /// Why an adaptive statement policy sent the statement or stopped (`None` under
    /// `fixed:u`, and for a seat not shown the learner's state: it speaks of the model
    /// error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub policy: Option<PolicyNote>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlashKind {
    Info,
    Warning,
    Error,
}

/// A one-line message in the status area (the last answer, an error). It belongs to the
/// turn it was raised in and is cleared when another turn is being played.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Flash {
    pub text: String,
    pub kind: FlashKind,
    /// The seat whose private step it reports (a person's answer), shown only to that seat
    /// in study mode; `None` for a message anyone may see.
    pub seat: Option<usize>,
    /// The turn it belongs to (`None` once the session is finished).
    pub turn: Option<usize>,
    /// The same message as a seat reads it, without how the learner took the answer (its
    /// kind and text), for a seat that is not shown the learner's state
    /// ([`Viewer::message`]). Never sent.
    #[serde(skip)]
    pub plain: Option<(FlashKind, String)>,
    /// The same message as a seat shown the learner's state reads it: a participant is not
    /// told how their answer compared with the target (`text` says it, for the
    /// experimenter and in demo mode). Never sent.
    #[serde(skip)]
    pub own: Option<(FlashKind, String)>,
}

impl Flash {
    /// A message raised now, in the turn `view` is playing.
    pub fn new(view: &SessionView, seat: Option<usize>, kind: FlashKind, text: String) -> Self {
        Flash {
            text,
            kind,
            seat,
            turn: view.turn(),
            plain: None,
            own: None,
        }
    }
}

/// What a session's events have shown so far, for every seat: the statements and silences
/// in order, each seat's reported model error as of now, and the last message.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Shown {
    /// Oldest first.
    pub inbox: Vec<InboxItem>,
    /// Each seat's reported model error as of now (see [`fold_reported_emd`]).
    pub model_emd_now: Vec<Option<f64>>,
    pub flash: Option<Flash>,
}

impl Shown {
    /// Folds in the events that led to `view`: statements and silences join the inbox, a
    /// person's answer and the end of the session become the message.
    pub fn absorb(&mut self, events: &[Event], view: &SessionView) {
        for event in events {
            let now = |s: &Shown, seat: usize| s.model_emd_now.get(seat).copied().flatten();
            match event {
                Event::StatementSent {
                    round,
                    seat,
                    statement,
                    model_emd_before,
                    model_emd_after,
                    reported_emd_before,
                    reported_emd_after,
                    policy,
                    ..
                } => self.inbox.push(InboxItem {
                    round: *round,
                    seat: *seat,
                    direction: Some(statement.direction.iter().copied().collect()),
                    emd_before: Some(*model_emd_before),
                    emd_after: Some(*model_emd_after),
                    reported_before: *reported_emd_before,
                    reported_after: *reported_emd_after,
                    policy: policy.clone(),
                }),
                Event::StatementWithheld {
                    round,
                    seat,
                    baseline,
                    policy,
                    ..
                } => self.inbox.push(InboxItem {
                    round: *round,
                    seat: *seat,
                    direction: None,
                    emd_before: *baseline,
                    emd_after: *baseline,
                    reported_before: now(self, *seat),
                    reported_after: now(self, *seat),
                    policy: policy.clone(),
                }),
                Event::Answered {
                    round,
                    seat,
                    kind: SeatKind::Human,
                    preference,
                    agrees_with_target,
                    ..
                } => {
                    let (answer, learner) =
                        answer_message(events, view, *round, *seat, *preference);
                    let against = agrees_with_target == &Some(false);
                    let say = |kind: FlashKind, text: String| {
                        if against {
                            let text = format!("{text} — against the target (recorded)");
                            (FlashKind::Warning, text)
                        } else {
                            (kind, text)
                        }
                    };
                    let plain = (FlashKind::Info, answer.clone());
                    let own = match learner {
                        Some((kind, note)) => (kind, format!("{answer}{note}")),
                        None => plain.clone(),
                    };
                    let (kind, text) = say(own.0, own.1.clone());
                    let mut flash = Flash::new(view, Some(*seat), kind, text);
                    flash.plain = Some(plain);
                    flash.own = Some(own);
                    self.flash = Some(flash);
                }
                Event::Finished { rounds } => {
                    self.flash = Some(Flash::new(
                        view,
                        None,
                        FlashKind::Info,
                        format!("session finished after {rounds} rounds"),
                    ));
                }
                _ => {}
            }
            fold_reported_emd(&mut self.model_emd_now, event);
        }
    }

    /// What a viewer was shown, held as the session's own (the inbox oldest first, as it
    /// came): the part of a [`Visible`] that [`Shown::visible`] makes from a `Shown`. A
    /// joined terminal keeps its seat's screens this way; its `flash` stands when the
    /// screen has none of its own.
    pub fn seen(visible: Visible, flash: Option<Flash>) -> Shown {
        let mut inbox = visible.inbox;
        inbox.reverse();
        Shown {
            inbox,
            model_emd_now: visible.model_emd,
            flash: visible.flash.or(flash),
        }
    }

    /// What `viewer` may see of it, with the pending step and the metrics of `view`, each
    /// cut by the [`Viewer`]'s rule.
    pub fn visible(&self, view: &SessionView, viewer: Viewer) -> Visible {
        Visible {
            viewer: viewer.seat(),
            reveal: viewer.reveal(),
            metrics: view.metrics_for(viewer),
            model_emd: viewer.model_errors(&self.model_emd_now),
            inbox: self
                .inbox
                .iter()
                .rev()
                .filter(|i| viewer.may_see(i.seat))
                .map(|i| InboxItem {
                    policy: i.policy.clone().filter(|_| viewer.reveal().learner_state),
                    ..i.clone()
                })
                .collect(),
            flash: self.flash.as_ref().and_then(|f| {
                let mut f = f.clone();
                let (plain, own) = (f.plain.take(), f.own.take());
                let form = match viewer.message(f.seat)? {
                    _ if viewer.seat().is_none() => None,
                    MessageForm::Plain => plain,
                    MessageForm::Whole => own,
                };
                if let Some((kind, text)) = form {
                    (f.kind, f.text) = (kind, text);
                }
                Some(f)
            }),
            step: view.step_visible_to(viewer),
        }
    }
}

/// The message for a person's answer in round `round`: what they answered, and (apart, with
/// its kind) whether it went against what was taught so far, from the learner's update
/// among `events`.
fn answer_message(
    events: &[Event],
    view: &SessionView,
    round: usize,
    seat: usize,
    preference: Preference,
) -> (String, Option<(FlashKind, String)>) {
    let name = &view.seats[seat].name;
    let removed = events.iter().find_map(|e| match e {
        Event::RoundCompleted(m) if m.round == round => m.removed_mass,
        _ => None,
    });
    let learner_outcome = events.iter().find_map(|e| match e {
        Event::ConstraintApplied {
            round: r,
            recipient: Recipient::Learner,
            outcome,
        } if *r == round => Some(*outcome),
        _ => None,
    });
    let answer = match preference {
        Preference::A => "A",
        Preference::B => "B",
        Preference::CantTell => "can't tell",
        Preference::AboutEqual => "about equal",
    };
    let mut text = format!("round {round}: {name} answered {answer}");
    if preference == Preference::CantTell {
        text.push_str(" — no constraint, logged");
    }
    // A teaching query is meant to cut a lot; an answer that cuts nearly everything (or
    // contradicts the hard constraints) goes against what was taught so far.
    let learner = match (learner_outcome, removed) {
        (Some(UpdateOutcome::Rejected), _) => {
            Some(" — contradicts what was taught so far; recorded, belief kept".to_string())
        }
        (Some(UpdateOutcome::Regenerated), _) => {
            Some(" — contradicts everything taught so far; accepted, belief regrown".to_string())
        }
        (_, Some(v)) if v >= 0.9 => Some(format!(
            " — against {:.0}% of the learner's belief; accepted",
            v * 100.0
        )),
        _ => None,
    };
    (text, learner.map(|note| (FlashKind::Warning, note)))
}

/// What a viewer may see of the session, by the session's own rule ([`Viewer`]): every
/// pane draws seat-private data (queries, answers, statements, model errors) from a
/// `Visible`, never from the session view itself. In study mode the viewer is one seat and
/// sees only its own; in demo mode (or for the experimenter) everything.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Visible {
    /// The seat whose view this is; `None` shows every seat.
    pub viewer: Option<usize>,
    /// What the viewer is shown of the learner beyond its own model (a study protocol's
    /// choice, `host --show`), so that its panes leave out what was not sent.
    #[serde(default)]
    pub reveal: Reveal,
    /// Per-round metrics as the viewer may see them ([`Viewer::round_metrics`]).
    pub metrics: Vec<RoundMetrics>,
    /// Each seat's model error as of now (the reported metric), `None` where hidden or
    /// without a model.
    pub model_emd: Vec<Option<f64>>,
    /// The statements (and silences) the viewer may see, newest first.
    pub inbox: Vec<InboxItem>,
    pub flash: Option<Flash>,
    /// Whether the pending step (the query or slate of the seat whose round it is) may be
    /// shown.
    pub step: bool,
}

impl Visible {
    /// Whether the viewer may see seat `seat`'s queries, answers, statements and model error.
    pub fn may_see(&self, seat: usize) -> bool {
        Viewer::of(self.viewer).may_see(seat)
    }
}
