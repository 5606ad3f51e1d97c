//! What the console shows beside the session view: inbox items, the query being composed,
//! the status message, and what the person at the keyboard may see.

use crate::sim::session::{RoundMetrics, Viewer};

/// An understanding statement (or a silence) in the inbox.
#[derive(Debug, Clone, PartialEq)]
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
}

/// A person's own query being edited.
#[derive(Debug, Clone, PartialEq)]
pub struct Compose {
    /// Feature differences A − B, each in [−1, 1].
    pub values: Vec<f64>,
    pub feature: usize,
    /// `V(a)` of the composed direction on the seat's model, once the worker has scored it.
    pub predicted: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlashKind {
    Info,
    Warning,
    Error,
}

/// A one-line message in the status area (the last answer, an error). It belongs to the
/// turn it was raised in and is cleared when another turn is being played.
#[derive(Debug, Clone, PartialEq)]
pub struct Flash {
    pub text: String,
    pub kind: FlashKind,
    /// The seat whose private step it reports (a person's answer), shown only to that seat
    /// in study mode; `None` for a message anyone may see.
    pub seat: Option<usize>,
    /// The turn it belongs to (`None` once the session is finished).
    pub turn: Option<usize>,
}

/// What the person at the keyboard may see of the session, by the session's own rule
/// ([`Viewer`]): every pane draws seat-private data (queries, answers, statements, model
/// errors) from a `Visible`, never from the session view itself. In study mode the viewer
/// is the seat at the keyboard and sees only its own; in demo mode (or with no person
/// seated) everything.
#[derive(Debug, Clone, PartialEq)]
pub struct Visible {
    /// The seat whose view this is; `None` shows every seat.
    pub viewer: Option<usize>,
    /// Per-round metrics with the model errors of seats the viewer may not see removed.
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
