//! What a driver tells the app that draws its session: the experimenter's overview mirrors
//! the host's session ([`App::mirror_host`]), a joined terminal shows the screens sent for
//! its seat ([`App::into_seat`], [`App::show_seat`]), the console's session reports its
//! full-belief EMDs ([`App::metered`]). These are the only ways from outside the app to set
//! what it shows.

use std::sync::Arc;

use super::{App, Mode, Screen};
use crate::live::protocol::SeatScreen;
use crate::sim::session::{Flash, FlashKind, SessionView, Shown};

impl App {
    /// The app of a session whose full-belief EMDs report their progress to `meter`.
    pub fn metered(mut self, meter: Arc<crate::core::reduction::EmdMeter>) -> Self {
        self.link.emd_meter = Some(meter);
        self
    }

    /// A message of this terminal's own on the status line (a joined terminal's word on a
    /// key it does not send).
    pub fn note(&mut self, kind: FlashKind, text: impl Into<String>) {
        self.flash(kind, text);
    }

    /// The app of `tomteach host`'s overview: everything shown, and the host's own keys.
    pub fn into_overview(mut self) -> Self {
        self.ui.mode = Mode::Demo;
        self.link.hosting = true;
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
        self.link.view = view.clone();
        self.link.shown = shown.clone();
        if note.is_some() {
            self.link.shown.flash = note;
        }
        self.ui.screen = Screen::Session;
        self.link.busy = usize::from(busy);
        self.ui.paused = paused;
    }

    /// The app of a joined terminal: attached to `seat` in study mode (or shown everything
    /// in demo mode, or watching, attached to none); a participant's keys only, and a meter
    /// for the host's reports of a full-belief EMD for this seat's step.
    pub fn into_seat(mut self, seat: usize, demo: bool, watching: bool) -> Self {
        self.link.attached = (!demo && !watching).then_some(seat);
        self.link.participant = true;
        self.link.emd_meter = Some(Arc::default());
        self.ui.mode = if demo { Mode::Demo } else { Mode::Study };
        self
    }

    /// A screen the host sent for `seat`: its view, what its viewer is shown, the host's
    /// pause (this terminal then says who paused and shows
    /// no spinner), and the hand-off card when the host shows one. The keyboard is the
    /// seat's once its turn is on screen, unless this terminal only watches.
    /// A study page on the screen ([`SeatScreen::page`]) is drawn instead of the session,
    /// and the keys are its own until the host sends none.
    pub fn show_seat(&mut self, screen: SeatScreen, seat: usize, watching: bool) {
        let page = screen.page;
        self.link.reveal = screen.visible.reveal;
        self.ui.paused = screen.paused;
        self.host_view(screen.view);
        self.link.shown = Shown::seen(screen.visible, self.link.shown.flash.take());
        if screen.handoff {
            self.ui.screen = Screen::Handoff { seat };
        } else if matches!(self.ui.screen, Screen::Handoff { .. }) {
            self.ui.screen = Screen::Session;
        }
        if !watching && !screen.handoff && self.link.view.current_seat() == Some(seat) {
            self.link.keyboard = Some(seat);
        }
        if page.is_some() {
            self.ui.help = false;
        }
        self.set_page(page);
    }
}
