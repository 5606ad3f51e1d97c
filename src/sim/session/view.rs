//! What a front end draws a session from: a plain copy of the settings, the round, the
//! pending step, the seats and the metrics, with the session's rules on it.

use serde::{Deserialize, Serialize};

use crate::sim::condition::Condition;

use super::config::{SeatKind, SeatSpec};
use super::event::{Pending, RoundMetrics};
use super::map::BeliefMap;
use super::protocol::Session;
use super::turns::TurnOrder;
use crate::sim::probe::Probe;

/// What study mode shows a seat of the learner beyond the seat's own model of it (`tomteach
/// host --show`). Either tells a participant how another teacher did (the alignment moves
/// in every seat's turn; how the learner took an answer says how well it was taught), so
/// a study protocol shows them only by its own choice, and by default neither.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Reveal {
    /// The learner's alignment `x̄·x*`, every round of it.
    #[serde(default)]
    pub alignment: bool,
    /// How the learner's belief took the seat's own answers: the share of it an answer
    /// removed (and whether it contradicted what was taught), how the learner is split on
    /// the query it asks the seat, and the floor of the model error (the learner's own
    /// reduction noise).
    #[serde(default)]
    pub learner_state: bool,
}

impl Reveal {
    /// Everything (the experimenter, demo mode, the console).
    pub const ALL: Reveal = Reveal {
        alignment: true,
        learner_state: true,
    };

    /// The items of `--show`, as written there.
    pub const ITEMS: [&'static str; 2] = ["alignment", "learner-state"];

    /// `--show`'s comma-separated items (an empty list shows nothing).
    pub fn parse(list: &str) -> Result<Reveal, UnknownItem> {
        let mut reveal = Reveal::default();
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match item {
                "alignment" => reveal.alignment = true,
                "learner-state" => reveal.learner_state = true,
                other => return Err(UnknownItem(other.to_string())),
            }
        }
        Ok(reveal)
    }
}

/// An item of `--show` that is none of [`Reveal::ITEMS`].
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown item \"{0}\" (items: {items})", items = Reveal::ITEMS.join(", "))]
pub struct UnknownItem(pub String);

/// How a viewer is shown a status message it may see ([`Viewer::message`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessageForm {
    Whole,
    /// Without how the learner took the answer.
    Plain,
}

/// Who is looking at a session: everything is shown to the experimenter (and in demo
/// mode); in study mode a seat sees only its own queries, answers, statements and model
/// error, and of the learner what its [`Reveal`] shows. The one place that decides
/// study-mode privacy: everything a seat's terminal is sent ([`SessionView::seen_by`],
/// [`super::Shown::visible`]) is cut by these methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "viewer", content = "seat")]
pub enum Viewer {
    Everyone,
    Seat(usize, Reveal),
}

impl Viewer {
    /// A seat's view as the console's study mode shows it (the learner's alignment and how
    /// it took an answer included: the console's screen is the experimenter's too), or
    /// (`None`) everyone's.
    pub fn of(seat: Option<usize>) -> Self {
        seat.map_or(Viewer::Everyone, |s| Viewer::Seat(s, Reveal::ALL))
    }

    /// The same viewer shown `reveal` of the learner (everyone sees everything).
    pub fn revealing(self, reveal: Reveal) -> Self {
        match self {
            Viewer::Everyone => Viewer::Everyone,
            Viewer::Seat(s, _) => Viewer::Seat(s, reveal),
        }
    }

    /// The seat looking (`None` for everyone).
    pub fn seat(self) -> Option<usize> {
        match self {
            Viewer::Everyone => None,
            Viewer::Seat(s, _) => Some(s),
        }
    }

    /// What this viewer is shown of the learner beyond its own model.
    pub fn reveal(self) -> Reveal {
        match self {
            Viewer::Everyone => Reveal::ALL,
            Viewer::Seat(_, r) => r,
        }
    }

    /// Whether this viewer may see seat `seat`'s queries, answers, statements and model
    /// error.
    pub fn may_see(self, seat: usize) -> bool {
        self.seat().is_none_or(|v| v == seat)
    }

    /// Whether this viewer may see the learner's belief and `x*` (a seat in study mode sees
    /// only its own model of the learner).
    pub fn sees_learner(self) -> bool {
        self.seat().is_none()
    }

    /// The belief map as this viewer may see it: everything, or a seat's own model, its
    /// own query and the statements sent to it, without the learner's belief and `x*`.
    pub fn belief_map(self, map: &BeliefMap) -> BeliefMap {
        if self.sees_learner() {
            return map.clone();
        }
        let hide = |s: usize| !self.may_see(s);
        BeliefMap {
            learner: None,
            models: (map.models.iter().enumerate())
                .map(|(s, m)| m.clone().filter(|_| !hide(s)))
                .collect(),
            target: None,
            query: map.query.clone().filter(|q| !hide(q.seat)),
            statements: (map.statements.iter().enumerate())
                .map(|(s, b)| b.clone().filter(|_| !hide(s)))
                .collect(),
        }
    }

    /// Per-seat model errors with those this viewer may not see removed.
    pub fn model_errors(self, model_emd: &[Option<f64>]) -> Vec<Option<f64>> {
        model_emd
            .iter()
            .enumerate()
            .map(|(s, e)| e.filter(|_| self.may_see(s)))
            .collect()
    }

    /// A round's metrics as this viewer may see them: other seats' model errors removed;
    /// for a seat, the learner's alignment and floor zeroed unless revealed, the learner's
    /// removed mass kept only for the seat's own round and if revealed, the counts of
    /// resampled, regrown and rejected beliefs (every belief's, the learner's among them)
    /// zeroed, and the statements counted only in its own round.
    pub fn round_metrics(self, m: &RoundMetrics) -> RoundMetrics {
        let Viewer::Seat(me, reveal) = self else {
            return m.clone();
        };
        let own = m.seat == Some(me);
        RoundMetrics {
            round: m.round,
            seat: m.seat,
            alignment: if reveal.alignment { m.alignment } else { 0.0 },
            model_emd: self.model_errors(&m.model_emd),
            floor: if reveal.learner_state { m.floor } else { 0.0 },
            removed_mass: m.removed_mass.filter(|_| own && reveal.learner_state),
            resamples: 0,
            regenerations: 0,
            rejected: 0,
            statements_sent: if own { m.statements_sent } else { 0 },
            statements_withheld: if own { m.statements_withheld } else { 0 },
            offset: m.offset,
        }
    }

    /// The pending step as this viewer may see it: another seat's reduced to whose it is
    /// ([`Pending::Hidden`]); the learner's query to this seat without how the learner is
    /// split on it, unless revealed.
    pub fn pending(self, pending: &Pending) -> Pending {
        match pending {
            p if p.seat().is_some_and(|s| !self.may_see(s)) => Pending::Hidden {
                seat: p.seat().unwrap_or_default(),
            },
            Pending::Answer { seat, query } if !self.reveal().learner_state => {
                let mut query = query.clone();
                query.removed_mass = 0.0;
                query.score = 0.0;
                Pending::Answer { seat: *seat, query }
            }
            p => p.clone(),
        }
    }

    /// The seats as this viewer may see them: another seat's name and kind only (not how
    /// the learner models its answers).
    pub fn seats(self, seats: &[SeatSpec]) -> Vec<SeatSpec> {
        (seats.iter().enumerate())
            .map(|(s, spec)| {
                if self.may_see(s) {
                    spec.clone()
                } else {
                    SeatSpec {
                        name: spec.name.clone(),
                        kind: spec.kind,
                        rationality: None,
                        tie: 0.0,
                    }
                }
            })
            .collect()
    }

    /// Whether this viewer may see a status message about seat `seat`'s private step
    /// (`None`: anyone's), and if so whether with how the learner took it (else its plain
    /// form, [`super::Flash::plain`]).
    pub fn message(self, seat: Option<usize>) -> Option<MessageForm> {
        if seat.is_some_and(|s| !self.may_see(s)) {
            return None;
        }
        Some(if self.reveal().learner_state {
            MessageForm::Whole
        } else {
            MessageForm::Plain
        })
    }
}

/// One seat as a front end sees it: its settings.
pub type SeatView = SeatSpec;

/// What a front end needs to draw the session (a copy; the session stays where it runs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionView {
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    pub rounds: usize,
    /// `K`, consecutive rounds per turn.
    pub rounds_per_turn: usize,
    pub budget: usize,
    /// The round being played, from 1; `rounds + 1` once finished.
    pub round: usize,
    pub pending: Pending,
    pub seats: Vec<SeatView>,
    pub metrics: Vec<RoundMetrics>,
    /// The unit target `x*` (the task every teacher is given: "what you want").
    pub target: Vec<f64>,
    /// What a belief map draws (see [`BeliefMap`]); read it through
    /// [`SessionView::map_for`]. Empty in a seat's screen while its map is off screen.
    #[serde(default)]
    pub map: BeliefMap,
    /// Whether each seat has read its hand-off card for its current turn
    /// ([`Session::handoff_read`]): the host's to know, never sent to a terminal.
    #[serde(skip)]
    pub handoff_read: Vec<bool>,
    /// The probe up ([`Session::probe_up`]): the session waits for its answer first. Not
    /// written without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe: Option<Probe>,
}

impl SessionView {
    pub fn of(session: &Session) -> Self {
        let c = session.config();
        SessionView {
            condition: c.condition,
            d: c.d,
            particles: c.particles,
            rounds: c.rounds,
            rounds_per_turn: c.rounds_per_turn,
            budget: c.budget,
            round: session.round(),
            pending: session.pending().clone(),
            seats: session.seats().iter().map(|s| s.spec.clone()).collect(),
            metrics: session.metrics().to_vec(),
            target: session.target().iter().copied().collect(),
            map: BeliefMap::of(session),
            handoff_read: (0..session.seats().len())
                .map(|s| session.handoff_read(s))
                .collect(),
            probe: session.probe_up().cloned(),
        }
    }

    /// Whether seat `seat` has read its hand-off card for its current turn.
    pub fn handoff_read(&self, seat: usize) -> bool {
        self.handoff_read.get(seat).copied().unwrap_or(false)
    }

    /// The seat the session waits for: the one a probe is up for, or whose round it is
    /// (`None` once finished).
    pub fn current_seat(&self) -> Option<usize> {
        self.probe.as_ref().map(|p| p.seat).or(self.pending.seat())
    }

    /// Whether the session is over (its rounds played, every probe answered).
    pub fn finished(&self) -> bool {
        self.pending.is_finished() && self.probe.is_none()
    }

    /// Whether the session waits for a simulated seat (its probe, or else its step).
    pub fn awaits_simulated(&self) -> bool {
        match &self.probe {
            Some(p) => self.seats.get(p.seat).map(|s| s.kind) == Some(SeatKind::Simulated),
            None => (self.pending).awaits_simulated(self.seats.iter().map(|s| s.kind)),
        }
    }

    /// The metrics of every completed round as `viewer` may see them.
    pub fn metrics_for(&self, viewer: Viewer) -> Vec<RoundMetrics> {
        self.metrics
            .iter()
            .map(|m| viewer.round_metrics(m))
            .collect()
    }

    /// The belief map as `viewer` may see it.
    pub fn map_for(&self, viewer: Viewer) -> BeliefMap {
        viewer.belief_map(&self.map)
    }

    /// The view as `viewer` may see it, every field cut by the [`Viewer`]'s rule: what a
    /// terminal attached to one seat receives, and nothing more. (Each field is named, so
    /// that a field added later must be decided here.)
    pub fn seen_by(&self, viewer: Viewer) -> SessionView {
        let SessionView {
            condition,
            d,
            particles,
            rounds,
            rounds_per_turn,
            budget,
            round,
            pending,
            seats,
            metrics: _,
            target,
            map,
            handoff_read,
            probe,
        } = self;
        SessionView {
            condition: *condition,
            d: *d,
            particles: *particles,
            rounds: *rounds,
            rounds_per_turn: *rounds_per_turn,
            budget: *budget,
            round: *round,
            // Another seat's probe after the last round: the session waits on that seat, as
            // on its step, and is not yet over for this one.
            pending: match probe {
                Some(p) if !viewer.may_see(p.seat) && pending.is_finished() => {
                    Pending::Hidden { seat: p.seat }
                }
                _ => viewer.pending(pending),
            },
            seats: viewer.seats(seats),
            metrics: self.metrics_for(viewer),
            target: target.clone(),
            map: viewer.belief_map(map),
            // Never sent (the host's to know); a seat's view holds only its own.
            handoff_read: (handoff_read.iter().enumerate())
                .map(|(s, &read)| read && viewer.may_see(s))
                .collect(),
            // Another seat's probe is not this viewer's to know of.
            probe: probe.clone().filter(|p| viewer.may_see(p.seat)),
        }
    }

    /// Whether `viewer` may see the pending step (the query or slate of the seat whose
    /// round it is).
    pub fn step_visible_to(&self, viewer: Viewer) -> bool {
        self.current_seat().is_some_and(|s| viewer.may_see(s))
    }

    /// The turn being played, from 0 (`None` once finished).
    pub fn turn(&self) -> Option<usize> {
        (!self.finished()).then(|| self.turn_order().turn_of(self.round))
    }

    /// The session's round robin.
    pub fn turn_order(&self) -> TurnOrder {
        TurnOrder {
            seats: self.seats.len(),
            rounds_per_turn: self.rounds_per_turn,
            rounds: self.rounds,
        }
    }
}
