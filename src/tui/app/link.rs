//! The link to the session the app shows ([`Link`]) and whose screen it is ([`Audience`]).

use std::collections::VecDeque;
use std::sync::Arc;

use crate::core::reduction::EmdMeter;
use crate::live::protocol::PageView;
use crate::live::worker::Command;
use crate::sim::session::{Pacing, Reveal, SessionView, Shown};
use crate::tui::keymap::Action;

/// The link to the session the console shows, fed by its driver (the local worker's
/// replies, a host's screens): what the session last showed, the commands in flight and
/// the keys queued behind them, and whose terminal this is.
#[derive(Debug, Clone)]
pub struct Link {
    pub view: SessionView,
    /// What the session's events have shown: the inbox, the models' errors as of now, the
    /// status message.
    pub shown: Shown,
    /// Commands sent and not yet answered.
    pub busy: usize,
    /// Milliseconds the worker has been busy (the spinner shows after a short while).
    pub busy_ms: u64,
    pub spinner: usize,
    /// Where the session's full-belief EMD reports its progress (the status line shows it
    /// while the worker is busy with one).
    pub emd_meter: Option<Arc<EmdMeter>>,
    /// Answer keys dropped since the last answer given in time: typed while the answer to
    /// the query they were typed for was being computed.
    pub dropped: usize,
    /// The person who has the keyboard (who last confirmed a hand-off).
    pub keyboard: Option<usize>,
    /// The seat this terminal is attached to (`tomteach join` in study mode): the viewer,
    /// whatever the session is doing.
    pub attached: Option<usize>,
    /// A participant's terminal (`tomteach join`): only the keys a participant may use
    /// ([`Action::for_participant`](crate::tui::keymap::Action::for_participant)) are shown.
    pub participant: bool,
    /// What this terminal's viewer is shown of the learner beyond its own model: the
    /// host's `--show` for a joined study seat, everything elsewhere.
    pub reveal: Reveal,
    /// The experimenter's overview (`tomteach host`): the key bar and help list the host's
    /// keys, not a teacher's.
    pub hosting: bool,
    /// Commands in flight that move the pending step, oldest first: `true` for a
    /// simulated seat's step.
    pub(super) stepping: VecDeque<bool>,
    /// Turn keys typed while a step was in flight, with the seat whose step was pending
    /// and the round on screen.
    pub(super) typeahead: VecDeque<(Option<usize>, Action, usize)>,
    /// A new session from the setup screen is on its way.
    pub(super) restarting: bool,
    /// When the next simulated step is due.
    pub(super) pacing: Pacing,
    /// Milliseconds the current human step has been shown (its response time).
    pub(super) turn_ms: u64,
    pub(super) outbox: Vec<Command>,
    /// A joined study seat: the page the host's last screen carried, or whom it waits
    /// for; `None`: the session's own screen.
    pub page: Option<PageView>,
}

/// Whose screen the app draws, which decides its words and the keys it lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Audience {
    /// The console: the experimenter's words and every key.
    Console,
    /// The experimenter's overview (`tomteach host`): the host's keys.
    Host,
    /// A joined terminal (`tomteach join`): only a participant's keys. `plain` for a study
    /// seat's (attached to it): it then speaks the participant's language — what the
    /// learner prefers, how far off their picture of it is — rather than the researcher's
    /// (model error, EMD, `x̄·x*`, query origins, `β`). A demo client or a watcher keeps
    /// the precise terms.
    Participant { plain: bool },
}

impl Audience {
    /// A study-mode participant's screen, in the participant's language.
    pub fn plain(self) -> bool {
        self == Audience::Participant { plain: true }
    }

    /// A joined terminal: only the keys a participant may use.
    pub fn participant(self) -> bool {
        matches!(self, Audience::Participant { .. })
    }
}

impl Link {
    /// Whose screen this is.
    pub fn audience(&self) -> Audience {
        if self.hosting {
            Audience::Host
        } else if self.participant {
            Audience::Participant {
                plain: self.attached.is_some(),
            }
        } else {
            Audience::Console
        }
    }
}
