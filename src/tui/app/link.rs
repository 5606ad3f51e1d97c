//! What a host tells the app that draws it: the experimenter's overview mirrors the host's
//! session ([`App::mirror_host`]), and a joined terminal shows the screens sent for its seat
//! ([`App::into_seat`], [`App::show_seat`]). These are the only ways from outside the app to
//! set what it shows.

use std::sync::Arc;

use super::{App, Mode, Screen};
use crate::live::protocol::SeatScreen;
use crate::sim::session::{Flash, SessionView, Shown};

impl App {
    /// The app of `tomteach host`'s overview: everything shown, and the host's own keys.
    pub fn into_overview(mut self) -> Self {
        self.mode = Mode::Demo;
        self.hosting = true;
        self
    }

    /// The overview drawn from the host's session as it stands; `note` is the overview's
    /// own message, shown in place of the session's.
    pub fn mirror_host(
        &mut self,
        view: &SessionView,
        shown: &Shown,
        busy: bool,
        paused: bool,
        note: Option<Flash>,
    ) {
        self.view = view.clone();
        self.shown = shown.clone();
        if note.is_some() {
            self.shown.flash = note;
        }
        self.screen = Screen::Session;
        self.busy = usize::from(busy);
        self.paused = paused;
    }

    /// The app of a joined terminal: attached to `seat` in study mode (or shown everything
    /// in demo mode, or watching, attached to none); a participant's keys only, and a meter
    /// for the host's reports of a full-belief EMD for this seat's step.
    pub fn into_seat(mut self, seat: usize, demo: bool, watching: bool) -> Self {
        self.attached = (!demo && !watching).then_some(seat);
        self.participant = true;
        self.emd_meter = Some(Arc::default());
        self.mode = if demo { Mode::Demo } else { Mode::Study };
        self
    }

    /// A screen the host sent for `seat`: its view, what its viewer is shown (the inbox
    /// comes newest first), the host's pause (this terminal then says who paused and shows
    /// no spinner), and the hand-off card when the host shows one. The keyboard is the
    /// seat's once its turn is on screen, unless this terminal only watches.
    pub fn show_seat(&mut self, screen: SeatScreen, seat: usize, watching: bool) {
        self.reveal = screen.visible.reveal;
        self.paused = screen.paused;
        self.host_view(screen.view);
        let mut inbox = screen.visible.inbox;
        inbox.reverse();
        self.shown = Shown {
            inbox,
            model_emd_now: screen.visible.model_emd,
            flash: screen.visible.flash.or(self.shown.flash.take()),
        };
        if screen.handoff {
            self.screen = Screen::Handoff { seat };
        } else if matches!(self.screen, Screen::Handoff { .. }) {
            self.screen = Screen::Session;
        }
        if !watching && !screen.handoff && self.view.current_seat() == Some(seat) {
            self.keyboard = Some(seat);
        }
    }
}
