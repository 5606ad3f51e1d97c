//! What each attached terminal is sent: its seat's screen, cut by the session's rule for
//! its viewer ([`Viewer`], the one place that decides), and sent only when it changed —
//! the belief map (most of a screen's bytes) only while it is on that terminal's screen.
//! The numbers of the pending query or slate go at the precision a terminal shows them.

use super::{ClientId, Host, SeatKind, SeatScreen, ToClient, Viewer};
use crate::core::query::ScoredQuery;
use crate::live::patch::diff;
use crate::sim::session::{Pending, Reveal};

/// The shortest decimal of `v`, from 2 digits, that `shows` renders exactly as it renders
/// `v` (`v` itself if none up to 6 digits does).
fn displayed(v: f64, shows: impl Fn(f64) -> (String, u64)) -> f64 {
    let want = shows(v);
    (2..=6)
        .filter_map(|digits| format!("{v:.digits$}").parse::<f64>().ok())
        .find(|&r| shows(r) == want)
        .unwrap_or(v)
}

/// A query as a terminal is sent it: each feature difference at the 2 decimals its bars
/// print, keeping the 0.1 step a composed query starts from (`App`'s compose key rounds
/// the entry to it, and that start is sent back as the composed direction); the share it
/// removes (and its score, the same share for a teacher) at the whole percent shown. The
/// host keeps the exact query: a pick travels back as the slate's index, so nothing the
/// session records comes from these numbers. (A slate of 96 entries at d = 20 is 38 KB
/// at full precision, 13 KB so.)
fn at_display_precision(q: &mut ScoredQuery) {
    let difference = |x: f64| (format!("{x:.2}"), ((x * 10.0).round() / 10.0).to_bits());
    let share = |x: f64| (format!("{:.0} {:.0}", x * 100.0, (1.0 - x) * 100.0), 0);
    q.direction
        .iter_mut()
        .for_each(|x| *x = displayed(*x, difference));
    q.removed_mass = displayed(q.removed_mass, share);
    q.score = displayed(q.score, share);
}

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
        match &mut view.pending {
            Pending::Answer { query, .. } => at_display_precision(query),
            Pending::Teach { slate, .. } => slate.iter_mut().for_each(at_display_precision),
            _ => {}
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
            page: self.team.as_ref().and_then(|t| t.page_for(seat)),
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    /// What a terminal shows of a difference, and the start a compose key takes from it.
    fn shown(x: f64) -> (String, u64) {
        (format!("{x:.2}"), ((x * 10.0).round() / 10.0).to_bits())
    }

    #[test]
    fn a_query_is_sent_as_shown_and_composes_from_the_same_start() {
        // 0.0496 prints 0.05 but composes from 0.0: 0.05 would compose from 0.1.
        let exact = vec![
            0.123456789,
            -0.0496,
            0.0496,
            -0.004,
            0.25,
            -0.95,
            0.049999,
            1.0,
        ];
        let mut q = ScoredQuery {
            direction: DVector::from_vec(exact.clone()),
            removed_mass: 0.12549,
            score: 0.87451,
            origin: crate::core::query::Origin::ParticlePair,
        };
        at_display_precision(&mut q);
        for (sent, exact) in q.direction.iter().zip(&exact) {
            assert_eq!(shown(*sent), shown(*exact), "{sent} for {exact}");
            assert_eq!((sent * 1e6).round() / 1e6, *sent, "at most 6 decimals");
        }
        assert_eq!(q.direction[0], 0.12);
        assert_eq!(q.direction[1], -0.0496);
        assert_eq!(q.removed_mass, 0.13);
        assert_eq!(q.score, 0.87);
    }
}
