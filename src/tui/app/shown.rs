//! What the console shows beside the session's own view ([`Shown`], [`Visible`], computed
//! in `sim`): the query being composed.

/// A person's own query being edited.
#[derive(Debug, Clone, PartialEq)]
pub struct Compose {
    /// Feature differences A − B, each in [−1, 1].
    pub values: Vec<f64>,
    pub feature: usize,
    /// `V(a)` of the composed direction on the seat's model, once the worker has scored it.
    pub predicted: Option<f64>,
}

#[cfg(doc)]
use crate::sim::session::{Shown, Visible};
