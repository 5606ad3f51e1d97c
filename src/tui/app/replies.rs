//! The worker's replies: the new view, the events that followed (folded into what the
//! session has shown, [`crate::sim::session::Shown`]), scores, saves and failures.

use super::{App, FlashKind, MapSettings, Mode};
use crate::live::worker::Reply;
use crate::tui::narrate::narrate;

impl App {
    pub(super) fn on_reply(&mut self, reply: Reply) {
        if self.failure.is_some() {
            return;
        }
        self.busy = self.busy.saturating_sub(1);
        let simulated_step = match reply {
            Reply::Update { .. } | Reply::Error { .. } => {
                self.stepping.pop_front().unwrap_or(false)
            }
            _ => false,
        };
        match reply {
            Reply::Update { events, view } => {
                let round_changed = view.round != self.view.round;
                let turn = view.turn();
                if self.shown.flash.as_ref().is_some_and(|f| f.turn != turn) {
                    self.shown.flash = None;
                }
                self.view = *view;
                self.shown.absorb(&events, &self.view);
                if let Some(n) = narrate(&events, &self.view, &self.feature_names()) {
                    self.narration = Some(n);
                }
                if std::mem::take(&mut self.restarting) {
                    self.shown.flash = None;
                    let facing = (self.mode == Mode::Demo).then_some(&self.view.target[..]);
                    self.map = MapSettings::for_dim(self.view.d, facing);
                    self.open_handoff();
                    return;
                }
                if round_changed {
                    self.slate_index = 0;
                    self.compose = None;
                    self.turn_ms = 0;
                }
                self.check_turn_start();
            }
            Reply::Score {
                direction,
                removed_mass,
                ..
            } => {
                if let Some(c) = &mut self.compose {
                    if c.values == direction {
                        c.predicted = removed_mass;
                    }
                }
            }
            Reply::Saved(Ok(path)) => {
                self.flash(FlashKind::Info, format!("saved to {}", path.display()));
            }
            Reply::Saved(Err(message)) => self.flash(FlashKind::Error, message),
            Reply::Error { message, view } => {
                // A simulated seat's step that failed left the session as it was; trying
                // again would fail the same way.
                let stuck = simulated_step
                    && view.round == self.view.round
                    && view.pending == self.view.pending;
                self.view = *view;
                if std::mem::take(&mut self.restarting) {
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
            Reply::Failed(message) => self.fail(message),
        }
    }
}
