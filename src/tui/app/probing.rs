//! A probe on the screen of the person it is put to ([`crate::sim::probe`]): which probe
//! is shown, this terminal's draft answer ([`ProbeCursor`], in `cursor.rs`), and the keys
//! that make it.
//!
//! A probe is shown to its seat's person once their hand-off card is read: on the console
//! to the person at the keyboard, on a joined terminal to its own seat only. It takes the
//! whole screen (the learner's panes are hidden while it is up, so it measures what the
//! person remembers and infers, not what they read off the screen). Its answer names the
//! probe on screen, so a key meant for one probe never answers the next.
//!
//! * weights: ↑/↓ a feature, ←/→ its value in steps of 0.1 from −1 to +1;
//! * ranking: a feature's digit (or ↑/↓ and →) puts it next in the order, most first;
//!   ← or Backspace takes the last one back;
//! * prediction: ↑/↓ a pair, `a` or `b` the choice, ←/→ the confidence in steps of 10
//!   from 50 to 100 %;
//!
//! and Enter hands the answer in, once it is whole.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::cursor::ProbeCursor;
use super::{App, Screen};
use crate::live::worker::Command;
use crate::sim::probe::{Probe, ProbeKind};
use crate::sim::session::{Actor, FlashKind, Intent, SeatKind};
use crate::tui::keymap::Action;

impl App {
    /// The probe on this screen, if one is up for the person here (module docs).
    pub fn probe_on_screen(&self) -> Option<&Probe> {
        let view = &self.link.view;
        let probe = view.probe.as_ref()?;
        let person = view.seats.get(probe.seat)?.kind == SeatKind::Human;
        let here = match self.link.attached {
            Some(seat) => seat == probe.seat,
            None => self.link.keyboard == Some(probe.seat),
        };
        (person && here && self.ui.screen == Screen::Session).then_some(probe)
    }

    /// This terminal's draft for the probe on screen (a fresh one until a key or a tick).
    pub fn probe_cursor(&self) -> ProbeCursor {
        match self.probe_on_screen() {
            Some(p) if self.ui.probe.number != p.number => {
                ProbeCursor::for_probe(p, self.link.view.d)
            }
            _ => self.ui.probe.clone(),
        }
    }

    /// The draft, made fresh when another probe came.
    fn probe_draft(&mut self) -> Option<(Probe, &mut ProbeCursor)> {
        let probe = self.probe_on_screen()?.clone();
        if self.ui.probe.number != probe.number {
            self.ui.probe = ProbeCursor::for_probe(&probe, self.link.view.d);
        }
        Some((probe, &mut self.ui.probe))
    }

    /// Time passing with a probe on screen (its response time).
    pub(super) fn probe_tick(&mut self, ms: u64) {
        if let Some((_, c)) = self.probe_draft() {
            c.ms += ms;
        }
    }

    /// The host or the session refused the answer: it can be handed in again.
    pub(super) fn probe_refused(&mut self) {
        self.ui.probe.sent = false;
    }

    /// A key while a probe is on screen; whether it was the probe's.
    pub(super) fn probe_key(&mut self, key: &KeyEvent) -> bool {
        let action = self.ui.keymap.action(key);
        if matches!(action, Some(Action::Quit | Action::Theme | Action::Help)) {
            return false;
        }
        let d = self.link.view.d;
        let Some((probe, c)) = self.probe_draft() else {
            return false;
        };
        let plain = !key
            .modifiers
            .intersects(KeyModifiers::CONTROL | KeyModifiers::ALT);
        let digit = match key.code {
            KeyCode::Char(ch @ '1'..='9') if plain => Some(ch as usize - '1' as usize),
            _ => None,
        };
        let items = match probe.kind {
            ProbeKind::Prediction => probe.pairs.len(),
            _ => d,
        };
        let (mut note, mut hand_in) = (None, None);
        match (probe.kind, action, key.code) {
            (_, Some(Action::Confirm), _) => match c.answer(&probe, d) {
                Ok(_) if c.sent => {}
                Ok(answer) => {
                    c.sent = true;
                    hand_in = Some(Intent::Probe {
                        answer,
                        response_ms: Some(c.ms),
                        probe: Some(probe.number),
                        after_reconnect: false,
                    });
                }
                Err(missing) => note = Some(missing),
            },
            (_, Some(Action::Up), _) => c.focus = c.focus.saturating_sub(1),
            (_, Some(Action::Down), _) => c.focus = (c.focus + 1).min(items.saturating_sub(1)),
            (ProbeKind::Weights, Some(Action::Increase | Action::Decrease), _) => {
                let step = if action == Some(Action::Increase) {
                    0.1
                } else {
                    -0.1
                };
                if let Some(v) = c.weights.get_mut(c.focus) {
                    *v = (((*v + step) * 10.0).round() / 10.0).clamp(-1.0, 1.0);
                }
            }
            (ProbeKind::Ranking, _, _) if digit.is_some() || action == Some(Action::Increase) => {
                let feature = digit.unwrap_or(c.focus);
                if feature >= d {
                    note = Some("there is no feature of that number");
                } else if c.order.contains(&feature) {
                    note = Some("that feature is already in the order (← takes the last back)");
                } else {
                    c.order.push(feature);
                }
            }
            (ProbeKind::Ranking, Some(Action::Decrease), _)
            | (ProbeKind::Ranking, _, KeyCode::Backspace) => {
                c.order.pop();
            }
            (ProbeKind::Prediction, Some(Action::PreferA | Action::PreferB), _) => {
                if let Some(choice) = c.choices.get_mut(c.focus) {
                    choice.0 = Some(action == Some(Action::PreferA));
                }
            }
            (ProbeKind::Prediction, Some(Action::Increase | Action::Decrease), _) => {
                let up = action == Some(Action::Increase);
                match c.choices.get_mut(c.focus) {
                    Some((None, _)) => note = Some("choose A or B first (a or b)"),
                    Some((_, confidence)) => {
                        *confidence = if up {
                            (*confidence + 10).min(100)
                        } else {
                            confidence.saturating_sub(10).max(50)
                        };
                    }
                    None => {}
                }
            }
            // Nothing behind the probe answers a key while it is up (no tab, no map).
            _ => {}
        }
        if let Some(intent) = hand_in {
            self.send(Command::Act(Actor::Experimenter, intent));
        }
        if let Some(note) = note {
            self.flash(FlashKind::Info, note);
        }
        true
    }
}
