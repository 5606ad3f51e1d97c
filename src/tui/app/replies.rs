//! The worker's replies: the new view, the events that followed (folded into what the
//! session has shown, [`crate::sim::session::Shown`]), scores, saves and failures.

use std::collections::VecDeque;

use super::{App, FlashKind, MapSettings, Mode};
use crate::live::worker::{Reply, SessionView};
use crate::sim::session::{Event, Refusal};
use crate::tui::narrate::narrate;

impl App {
    pub(super) fn on_reply(&mut self, reply: Reply) {
        if self.failure.is_some() {
            return;
        }
        self.link.busy = self.link.busy.saturating_sub(1);
        let simulated_step = match reply {
            Reply::Update { .. } | Reply::Error { .. } | Reply::Refused { .. } => {
                self.link.stepping.pop_front().unwrap_or(false)
            }
            _ => false,
        };
        match reply {
            Reply::Update { events, view } => self.take_view(&events, *view),
            Reply::Score {
                direction,
                removed_mass,
                ..
            } => {
                if let Some(c) = &mut self.ui.compose {
                    if c.values == direction {
                        c.predicted = removed_mass;
                    }
                }
            }
            Reply::Saved(Ok(path)) => {
                self.flash(FlashKind::Info, format!("saved to {}", path.display()));
            }
            Reply::Saved(Err(e)) => self.flash(FlashKind::Error, e.to_string()),
            Reply::Error { message, view } => {
                // A simulated seat's step that failed left the session as it was; trying
                // again would fail the same way.
                let stuck = simulated_step
                    && view.round == self.link.view.round
                    && view.pending == self.link.view.pending;
                self.link.view = *view;
                if std::mem::take(&mut self.link.restarting) {
                    self.open_handoff();
                }
                if stuck {
                    self.fail(format!(
                        "a simulated seat could not take its turn: {message}"
                    ));
                } else {
                    self.flash(FlashKind::Error, message);
                }
            }
            Reply::Refused { refusal, view, .. } => {
                self.link.view = *view;
                self.refused(&refusal);
            }
            Reply::Failed(message) => self.fail(message),
        }
    }

    /// A new view of the session and the events that led to it.
    fn take_view(&mut self, events: &[Event], view: SessionView) {
        let round_changed = view.round != self.link.view.round;
        let turn = view.turn();
        if self
            .link
            .shown
            .flash
            .as_ref()
            .is_some_and(|f| f.turn != turn)
        {
            self.link.shown.flash = None;
        }
        self.link.view = view;
        self.link.shown.absorb(events, &self.link.view);
        if let Some(n) = narrate(events, &self.link.view, &self.feature_names()) {
            self.ui.narration = Some(n);
        }
        if std::mem::take(&mut self.link.restarting) {
            self.link.shown.flash = None;
            let facing = (self.ui.mode == Mode::Demo).then_some(&self.link.view.target[..]);
            self.ui.map = MapSettings::for_dim(self.link.view.d, facing);
            self.open_handoff();
            return;
        }
        if round_changed {
            self.ui.slate_index = 0;
            self.ui.compose = None;
            self.link.turn_ms = 0;
        }
        self.check_turn_start();
    }

    /// A joined terminal: the view the host sent.
    pub fn host_view(&mut self, view: SessionView) {
        self.take_view(&[], view);
    }

    /// A joined terminal: how many of its answers the host has yet to take or refuse
    /// (`steps`) and of its previews yet to score; the keys queued behind them wait, the
    /// others apply now. The terminal computes nothing the host is not computing.
    pub fn host_settled(&mut self, steps: usize, previews: usize) {
        self.link.stepping = VecDeque::from(vec![false; steps]);
        self.link.busy = steps + previews;
        if self.link.busy == 0 {
            self.link.busy_ms = 0;
        }
        self.apply_typeahead();
    }

    /// A joined terminal: the host refused one of its actions (`code`, [`Refusal::code`]).
    /// A page action's refusal is said in plain words ([`super::plain_refusal`]).
    pub fn host_refused(&mut self, code: &str, reason: String) {
        if self.link.page.is_some() {
            self.page_refused();
            let plain = super::plain_refusal(code).map_or(reason, str::to_string);
            self.flash(FlashKind::Warning, plain);
            return;
        }
        self.refusal_shown(
            code == Refusal::Stale {
                typed_for: 0,
                now: 0,
            }
            .code(),
            reason,
        );
    }

    /// A refusal from the rulebook: a stale answer is counted as dropped; anything else is
    /// said.
    pub(super) fn refused(&mut self, refusal: &Refusal) {
        self.refusal_shown(
            matches!(refusal, Refusal::Stale { .. }),
            refusal.to_string(),
        );
    }

    fn refusal_shown(&mut self, stale: bool, reason: String) {
        self.probe_refused();
        if stale {
            self.link.dropped += 1;
            let n = self.link.dropped;
            self.flash(
                FlashKind::Info,
                format!(
                    "{n} answer key{} typed while the last answer was being computed dropped",
                    if n == 1 { "" } else { "s" }
                ),
            );
        } else {
            self.flash(FlashKind::Warning, reason);
        }
    }
}
