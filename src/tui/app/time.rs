//! Time in the console: the ticks that enter as [`Msg::Tick`](super::Msg::Tick) (a failure's
//! time on screen, the spinner, a person's response time, a simulated seat's pace), and how
//! long the event loop may sleep before the next of them is due.

use std::time::Duration;

use super::{App, Screen, FAILURE_LINGER_MS};
use crate::tui::driver::Ending;
use crate::tui::driver::SPIN;

impl App {
    /// How long the console may sleep with no key and no reply: until a failure's time on
    /// screen is up, the next frame of a spinner while something computes, or a simulated
    /// seat's step at the pace; `None` while only a key or a reply can change anything.
    pub fn wake_in(&self) -> Option<Duration> {
        if self.failure.is_some() {
            return Some(Duration::from_millis(
                FAILURE_LINGER_MS.saturating_sub(self.failure_ms),
            ));
        }
        if self.link.busy > 0 {
            return Some(SPIN);
        }
        self.steps_simulated()
            .then(|| Duration::from_millis(self.link.pacing.due_in(self.pace_ms())))
    }

    /// Whether the screen moves with time alone: a spinner while something computes.
    pub fn moving(&self) -> bool {
        self.link.busy > 0
    }

    /// How the console ended, once it has (`q`, or a failure shown and left).
    pub fn ending(&self) -> Option<Ending> {
        self.quit.then_some(if self.failure.is_some() {
            Ending::Failed
        } else {
            Ending::Quit
        })
    }

    /// Whether a simulated seat's step is this console's to play now, at the pace: not
    /// while paused or computing, and never on a participant's terminal (the host plays
    /// them).
    fn steps_simulated(&self) -> bool {
        !self.ui.paused
            && !self.link.participant
            && self.link.busy == 0
            && self.link.view.awaits_simulated()
            && matches!(self.ui.screen, Screen::Session | Screen::Handoff { .. })
    }

    pub(super) fn on_tick(&mut self, ms: u64) {
        if self.failure.is_some() {
            self.failure_ms += ms;
            if self.failure_ms >= FAILURE_LINGER_MS {
                self.quit = true;
            }
            return;
        }
        if self.link.busy > 0 {
            self.link.busy_ms += ms;
            self.link.spinner = self.link.spinner.wrapping_add(1);
        } else {
            self.link.busy_ms = 0;
        }
        self.page_tick(ms);
        self.probe_tick(ms);
        if self.human_seat().is_some() && self.ui.screen == Screen::Session {
            self.link.turn_ms += ms;
        }
        if self
            .link
            .pacing
            .pass(ms, self.steps_simulated(), self.pace_ms())
        {
            self.step();
        }
    }
}
