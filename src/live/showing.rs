//! When each seat's query (and probe) was first shown, so that a response time survives a
//! reconnect: a terminal that re-attaches starts its own clock again, so for an answer
//! given after a re-attach the host measures the time since the query or probe was first
//! shown, and marks the answer ([`Given::after_reconnect`], and a probe answer's own
//! `after_reconnect`).

use std::time::Instant;

use crate::sim::session::{Given, Intent, SeatKind, SessionView};

/// Per seat: the round whose query it was last shown and when it was first shown, and the
/// round (if any) during which its terminal re-attached; the same for probes, by number.
#[derive(Debug, Default)]
pub(super) struct Showings {
    first: Vec<Option<(usize, Instant)>>,
    reattached: Vec<Option<usize>>,
    probe_first: Vec<Option<(usize, Instant)>>,
    probe_reattached: Vec<Option<usize>>,
}

impl Showings {
    pub(super) fn new(seats: usize) -> Self {
        Showings {
            first: vec![None; seats],
            reattached: vec![None; seats],
            probe_first: vec![None; seats],
            probe_reattached: vec![None; seats],
        }
    }

    /// After every change: a person's step whose hand-off card is read is shown from now,
    /// unless it already was.
    pub(super) fn note(&mut self, view: &SessionView) {
        let Some(s) = view.current_seat() else {
            return;
        };
        let person = view.seats[s].kind == SeatKind::Human;
        if let Some(p) = &view.probe {
            // A probe in a round shows after the hand-off card, one at the end at once.
            let shown = person && (p.round > view.rounds || view.handoff_read(s));
            if let Some(first) = self.probe_first.get_mut(s) {
                if shown && first.is_none_or(|(n, _)| n != p.number) {
                    *first = Some((p.number, Instant::now()));
                }
            }
            return;
        }
        let shown = person && view.handoff_read(s);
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
        if let (Some(Some((n, _))), Some(mark), Some(p)) = (
            self.probe_first.get(seat),
            self.probe_reattached.get_mut(seat),
            &view.probe,
        ) {
            if *n == p.number {
                *mark = Some(*n);
            }
        }
    }

    /// Stamps seat `seat`'s answer to round `round`: after a re-attach during that query,
    /// the time since it was first shown and the mark; else the terminal's own time, and
    /// no mark (a terminal cannot claim one).
    pub(super) fn stamp(&self, seat: usize, round: usize, intent: &mut Intent) {
        if let Intent::Probe {
            response_ms,
            probe,
            after_reconnect,
            ..
        } = intent
        {
            let first = self.probe_first.get(seat).copied().flatten();
            let number = probe.or(first.map(|(n, _)| n));
            let after =
                number.is_some() && self.probe_reattached.get(seat).copied().flatten() == number;
            *after_reconnect = after;
            if let (true, Some((n, at))) = (after, first) {
                if Some(n) == number {
                    *response_ms = Some(at.elapsed().as_millis() as u64);
                }
            }
            return;
        }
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
