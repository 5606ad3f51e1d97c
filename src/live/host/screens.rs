//! What each attached terminal is sent: its seat's screen, cut by the session's rule for
//! its viewer ([`Viewer`], the one place that decides), and sent only when it changed —
//! the belief map (most of a screen's bytes) only while it is on that terminal's screen.

use super::{ClientId, Host, SeatKind, SeatScreen, ToClient, Viewer};
use crate::live::patch::diff;
use crate::sim::session::Reveal;

impl Host {
    /// What study mode shows a seat of the learner beyond its own model (`host --show`;
    /// by default nothing). Demo mode shows everything whatever this says.
    pub fn reveal(&mut self, reveal: Reveal) {
        self.reveal = reveal;
    }

    /// The viewer seat `seat`'s terminal is: everyone in demo mode, else that seat with
    /// the host's [`Reveal`].
    pub fn viewer_of(&self, seat: usize) -> Viewer {
        if self.options.demo {
            Viewer::Everyone
        } else {
            Viewer::Seat(seat, self.reveal)
        }
    }

    /// What seat `seat`'s terminal is shown; its belief map only if `map` (the map is on
    /// its screen), else an empty one.
    pub fn screen_for(&self, seat: usize, map: bool) -> SeatScreen {
        let viewer = self.viewer_of(seat);
        let mut view = self.view.seen_by(viewer);
        if !map {
            view.map = Default::default();
        }
        let mut visible = self.shown.visible(&self.view, viewer);
        // The metrics travel once, in the view (cut by the same rule); the terminal draws
        // from those.
        visible.metrics = Vec::new();
        SeatScreen {
            view,
            visible,
            handoff: self.view.current_seat() == Some(seat)
                && self.view.seats[seat].kind == SeatKind::Human
                && !self.view.handoff_read(seat),
            paused: self.paused,
        }
    }

    /// A terminal says whether its belief map is on screen and whether it takes patches;
    /// it is sent its screen again if that changes what it is sent. Returns whether
    /// anything changed.
    pub(super) fn shows(&mut self, id: ClientId, map: bool, patches: bool) -> bool {
        let Some(c) = self.clients.get_mut(&id) else {
            return false;
        };
        c.patches = patches;
        std::mem::replace(&mut c.map, map) != map
    }

    /// Sends every attached seat its screen, if it changed.
    pub(super) fn send_screens(&mut self) {
        let attached: Vec<(ClientId, usize, bool)> = self
            .clients
            .iter()
            .filter_map(|(id, c)| c.seat.map(|s| (*id, s, c.map)))
            .collect();
        for (id, seat, map) in attached {
            let screen = self.screen_for(seat, map);
            let Some(c) = self.clients.get_mut(&id) else {
                continue;
            };
            if c.last.as_ref() == Some(&screen) {
                continue;
            }
            // Only what changed since the last screen, to a client that takes patches.
            let patch = (c.last.as_ref())
                .filter(|_| c.patches)
                .and_then(|last| {
                    Some(diff(
                        &serde_json::to_value(last).ok()?,
                        &serde_json::to_value(&screen).ok()?,
                    ))
                })
                .flatten();
            c.last = Some(screen.clone());
            let message = match patch {
                Some(patch) => ToClient::Patch { patch },
                None => ToClient::Screen {
                    screen: Box::new(screen),
                },
            };
            self.send_to(id, &message);
        }
    }
}
