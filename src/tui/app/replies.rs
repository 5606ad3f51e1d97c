//! The worker's replies: the new view, the events that followed (inbox items, status
//! messages, the seats' model errors as of now), scores, saves and failures.

use super::{App, FlashKind, InboxItem, MapSettings, Mode};
use crate::core::belief::UpdateOutcome;
use crate::sim::session::{fold_reported_emd, Event, Preference, Recipient, SeatKind};
use crate::tui::narrate::narrate;
use crate::tui::worker::{Reply, SessionView};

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
                let turn = Self::turn_of(&view);
                if self.flash.as_ref().is_some_and(|f| f.turn != turn) {
                    self.flash = None;
                }
                self.view = *view;
                let view = self.view.clone();
                self.absorb_events(&events, &view);
                if let Some(n) = narrate(&events, &view, &self.feature_names()) {
                    self.narration = Some(n);
                }
                if std::mem::take(&mut self.restarting) {
                    self.flash = None;
                    let facing = (self.mode == Mode::Demo).then_some(&view.target[..]);
                    self.map = MapSettings::for_dim(view.d, facing);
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

    pub(super) fn absorb_events(&mut self, events: &[Event], view: &SessionView) {
        for event in events {
            let now = |app: &App, seat: usize| app.model_emd_now.get(seat).copied().flatten();
            match event {
                Event::StatementSent {
                    round,
                    seat,
                    statement,
                    model_emd_before,
                    model_emd_after,
                    reported_emd_before,
                    reported_emd_after,
                    ..
                } => self.inbox.push(InboxItem {
                    round: *round,
                    seat: *seat,
                    direction: Some(statement.direction.iter().copied().collect()),
                    emd_before: Some(*model_emd_before),
                    emd_after: Some(*model_emd_after),
                    reported_before: *reported_emd_before,
                    reported_after: *reported_emd_after,
                }),
                Event::StatementWithheld {
                    round,
                    seat,
                    baseline,
                } => self.inbox.push(InboxItem {
                    round: *round,
                    seat: *seat,
                    direction: None,
                    emd_before: *baseline,
                    emd_after: *baseline,
                    reported_before: now(self, *seat),
                    reported_after: now(self, *seat),
                }),
                Event::Answered {
                    round,
                    seat,
                    kind: SeatKind::Human,
                    preference,
                    agrees_with_target,
                    ..
                } => {
                    let name = &view.seats[*seat].name;
                    let removed = events.iter().find_map(|e| match e {
                        Event::RoundCompleted(m) if m.round == *round => m.removed_mass,
                        _ => None,
                    });
                    let learner_outcome = events.iter().find_map(|e| match e {
                        Event::ConstraintApplied {
                            round: r,
                            recipient: Recipient::Learner,
                            outcome,
                        } if r == round => Some(*outcome),
                        _ => None,
                    });
                    let answer = match preference {
                        Preference::A => "A",
                        Preference::B => "B",
                        Preference::CantTell => "can't tell",
                        Preference::AboutEqual => "about equal",
                    };
                    let mut text = format!("round {round}: {name} answered {answer}");
                    let mut kind = FlashKind::Info;
                    if *preference == Preference::CantTell {
                        text.push_str(" — no constraint, logged");
                    }
                    // A teaching query is meant to cut a lot; an answer that cuts nearly
                    // everything (or contradicts the hard constraints) goes against what
                    // was taught so far.
                    match (learner_outcome, removed) {
                        (Some(UpdateOutcome::Rejected), _) => {
                            kind = FlashKind::Warning;
                            text.push_str(
                                " — contradicts what was taught so far; recorded, belief kept",
                            );
                        }
                        (Some(UpdateOutcome::Regenerated), _) => {
                            kind = FlashKind::Warning;
                            text.push_str(
                                " — contradicts everything taught so far; accepted, belief regrown",
                            );
                        }
                        (_, Some(v)) if v >= 0.9 => {
                            kind = FlashKind::Warning;
                            text.push_str(&format!(
                                " — against {:.0}% of the learner's belief; accepted",
                                v * 100.0
                            ));
                        }
                        _ => {}
                    }
                    if agrees_with_target == &Some(false) {
                        kind = FlashKind::Warning;
                        text.push_str(" — against the target (recorded)");
                    }
                    self.flash_for(Some(*seat), kind, text);
                }
                Event::Finished { rounds } => {
                    self.flash(
                        FlashKind::Info,
                        format!("session finished after {rounds} rounds"),
                    );
                }
                _ => {}
            }
            fold_reported_emd(&mut self.model_emd_now, event);
        }
    }
}
