//! When each seat's query was first shown, so that a response time survives a reconnect:
//! a terminal that re-attaches starts its own clock again, so for an answer given after a
//! re-attach the host measures the time since the query was first shown, and marks the
//! answer ([`Given::after_reconnect`]).

use std::time::Instant;

use crate::sim::session::{Given, Intent, SeatKind, SessionView};

/// Per seat: the round whose query it was last shown and when it was first shown, and the
/// round (if any) during which its terminal re-attached.
#[derive(Debug, Default)]
pub(super) struct Showings {
    first: Vec<Option<(usize, Instant)>>,
    reattached: Vec<Option<usize>>,
}

impl Showings {
    pub(super) fn new(seats: usize) -> Self {
        Showings {
            first: vec![None; seats],
            reattached: vec![None; seats],
        }
    }

    /// After every change: a person's step whose hand-off card is read is shown from now,
    /// unless it already was.
    pub(super) fn note(&mut self, view: &SessionView) {
        let Some(s) = view.current_seat() else {
            return;
        };
        let shown = view.seats[s].kind == SeatKind::Human && view.handoff_read(s);
        if let Some(first) = self.first.get_mut(s) {
            if shown && first.is_none_or(|(r, _)| r != view.round) {
                *first = Some((view.round, Instant::now()));
            }
        }
    }

    /// Seat `seat`'s terminal attached: if it was already shown the round's query, its
    /// answer to that query comes after a reconnect.
    pub(super) fn attached(&mut self, seat: usize, view: &SessionView) {
        if let (Some(Some((r, _))), Some(mark)) =
            (self.first.get(seat), self.reattached.get_mut(seat))
        {
            if *r == view.round {
                *mark = Some(*r);
            }
        }
    }

    /// Stamps seat `seat`'s answer to round `round`: after a re-attach during that query,
    /// the time since it was first shown and the mark; else the terminal's own time, and
    /// no mark (a terminal cannot claim one).
    pub(super) fn stamp(&self, seat: usize, round: usize, intent: &mut Intent) {
        let after = self.reattached.get(seat).copied().flatten() == Some(round);
        let first = self.first.get(seat).copied().flatten();
        let Some((response_ms, given)) = intent.timing_mut() else {
            return;
        };
        *given = Given {
            after_reconnect: after,
            ..*given
        };
        if let (true, Some((r, at))) = (after, first) {
            if r == round {
                *response_ms = Some(at.elapsed().as_millis() as u64);
            }
        }
    }
}
