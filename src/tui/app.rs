//! The application state machine: state only, no drawing and no I/O.
//!
//! [`App::handle`] takes one [`Msg`] (a key, a tick of elapsed time, a worker reply) and
//! updates the state; commands for the session thread collect in an outbox that the main
//! loop (or a test, or the headless player) drains with [`App::take_commands`]. Time enters
//! only through `Msg::Tick`, so a scripted run is exactly repeatable.
//!
//! Every key goes to the session's rulebook ([`Session::act`](crate::sim::session::Session::act))
//! as an [`Intent`]; the console acts as the experimenter, whose keyboard the people pass
//! (its hand-off card says whose turn it is), and a refusal comes back typed.
//!
//! An answer key (a, b, c, d, a slate pick) belongs to the query on screen when it was
//! typed: it names that round. One typed while that query's answer is being computed is
//! refused as stale once the answer lands, and counted on screen as dropped ("1 answer key
//! dropped"); the next query waits for a fresh key. Other keys for the turn (moving in the
//! slate, composing, ←/→ on a feature) pressed while a step is computing are queued and
//! applied, in order, once the worker has answered; keys left over when the turn they were
//! typed for has ended (the next step is another seat's) are dropped with a note. Editing a
//! composed query never waits: its predicted value follows when the worker has scored it,
//! and a value for a query no longer on screen is not shown.
//!
//! `app/replies.rs` takes the worker's replies (the events become inbox items and status
//! messages, through `sim`'s [`Shown`]); `app/shown.rs` holds the composed query. What the
//! person at the keyboard may see is `sim`'s [`Visible`] for the console's viewer.

mod attach;
mod cursor;
mod demo;
mod link;
mod page;
mod probing;
mod replies;
mod shown;
mod time;
mod ui;

use std::collections::VecDeque;

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

use super::keymap::{seat_digit, Action};
pub use super::options::{AppOptions, MapPlane, MapSettings, Mode, MAP_TURN, PACES};
use super::setup::SetupForm;
use super::theme::{self, Theme};
use crate::live::worker::{Command, Reply, SessionView};
use crate::sim::scenario::Scenario;
use crate::sim::session::{
    Actor, Event, Given, Intent, Pacing, Pending, Preference, Reveal, SeatKind, SeatSpec,
    SessionConfig, Viewer,
};
pub use crate::sim::session::{Flash, FlashKind, InboxItem, Shown, Visible};
pub use cursor::{middle, plain_refusal, points, PageCursor, ProbeCursor};
pub use link::{Audience, Link};
pub use shown::Compose;
pub use ui::{Screen, Tab, Ui};

/// Input to the state machine.
#[derive(Debug, Clone, PartialEq)]
pub enum Msg {
    Key(KeyEvent),
    /// Milliseconds of wall time since the last tick.
    Tick(u64),
    Worker(Reply),
}

/// How long a failure stays on screen if no key is pressed, in milliseconds.
pub const FAILURE_LINGER_MS: u64 = 60_000;
/// Keys within this many milliseconds of a failure were typed before it was shown.
const FAILURE_KEY_GRACE_MS: u64 = 300;

/// Everything the console shows; see the module docs. Its state is in two parts, each
/// read through [`App::ui`] and [`App::link`] and changed only by the app itself: the
/// console's own [`Ui`] and the [`Link`] to the session it shows.
#[derive(Debug, Clone)]
pub struct App {
    scenario: Scenario,
    /// The configuration the session started from (the setup screen edits a copy).
    config: SessionConfig,
    ui: Ui,
    link: Link,
    quit: bool,
    /// The session cannot go on (its thread stopped, or a simulated seat cannot move): the
    /// message is shown and the console ends (exit 1) at a key or after
    /// [`FAILURE_LINGER_MS`].
    failure: Option<String>,
    failure_ms: u64,
}

impl App {
    pub fn new(
        scenario: Scenario,
        config: SessionConfig,
        view: SessionView,
        options: AppOptions,
    ) -> Self {
        let theme = if options.no_color {
            options.theme.without_colour()
        } else {
            options.theme
        };
        let shown = Shown {
            model_emd_now: view
                .metrics
                .last()
                .map_or_else(Vec::new, |m| m.model_emd.clone()),
            ..Shown::default()
        };
        let (d, facing) = (view.d, view.target.clone());
        let ui = Ui {
            screen: Screen::Session,
            help: false,
            tab: Tab::Turn,
            theme,
            theme_index: options.theme_index,
            no_color: options.no_color,
            keymap: options.keymap,
            mode: options.mode,
            slate_index: 0,
            compose: None,
            map: MapSettings::for_dim(d, (options.mode == Mode::Demo).then_some(&facing[..])),
            big: options.big,
            demo: options.demo,
            narration: None,
            paused: options.paused,
            pace: options.pace.min(PACES.len() - 1),
            confirm_quit: false,
            page: PageCursor::default(),
            probe: ProbeCursor::default(),
        };
        let link = Link {
            view,
            shown,
            busy: 0,
            busy_ms: 0,
            spinner: 0,
            emd_meter: None,
            dropped: 0,
            keyboard: None,
            attached: None,
            participant: false,
            reveal: Reveal::ALL,
            hosting: false,
            stepping: VecDeque::new(),
            typeahead: VecDeque::new(),
            restarting: false,
            pacing: Pacing::default(),
            turn_ms: 0,
            outbox: Vec::new(),
            page: None,
        };
        let mut app = App {
            scenario,
            config,
            ui,
            link,
            quit: false,
            failure: None,
            failure_ms: 0,
        };
        app.open_handoff();
        app
    }

    /// The console's own state.
    pub fn ui(&self) -> &Ui {
        &self.ui
    }

    /// The link to the session shown.
    pub fn link(&self) -> &Link {
        &self.link
    }

    /// What the session last showed of itself.
    pub fn view(&self) -> &SessionView {
        &self.link.view
    }

    /// What the session's events have shown (see [`Link::shown`]).
    pub fn shown(&self) -> &Shown {
        &self.link.shown
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The configuration the session started from.
    pub fn config(&self) -> &SessionConfig {
        &self.config
    }

    /// The person at the keyboard asked to leave (or a failure was acknowledged).
    pub fn quit(&self) -> bool {
        self.quit
    }

    /// Why the session cannot go on, once it cannot.
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }

    /// A session opens with the hand-off card of the first person to play.
    fn open_handoff(&mut self) {
        self.ui.screen = match self.human_seat().or_else(|| self.next_person()) {
            Some(seat) => Screen::Handoff { seat },
            None => Screen::Session,
        };
    }

    /// The next person to play, from the seat whose round it is on in turn order.
    pub fn next_person(&self) -> Option<usize> {
        let from = self.link.view.current_seat()?;
        self.link
            .view
            .turn_order()
            .seats_from(from)
            .find(|&s| self.link.view.seats[s].kind == SeatKind::Human)
    }

    /// The first round of seat `seat`'s next turn, from the round being played.
    pub fn next_round_of(&self, seat: usize) -> Option<usize> {
        self.link
            .view
            .turn_order()
            .next_round_of(seat, self.link.view.round)
    }

    /// Asks the worker to save: to `path`, or (`None`) to the autosave.
    pub fn request_save(&mut self, path: Option<std::path::PathBuf>) {
        self.send(Command::Save(path));
    }

    /// Rebuilds the inbox and the seats' model errors from a session's history (a resumed
    /// session's, or a new one's first events); old messages are not shown again.
    pub fn replay(&mut self, history: &[Event]) {
        self.link.shown.model_emd_now.clear();
        self.link.shown.absorb(history, &self.link.view);
        self.link.shown.flash = None;
    }

    /// Commands for the worker since the last call.
    pub fn take_commands(&mut self) -> Vec<Command> {
        std::mem::take(&mut self.link.outbox)
    }

    pub fn pace_ms(&self) -> u64 {
        PACES[self.ui.pace]
    }

    /// The seat whose step is pending, if it is a person's.
    pub fn human_seat(&self) -> Option<usize> {
        self.link
            .view
            .current_seat()
            .filter(|&s| self.link.view.seats[s].kind == SeatKind::Human)
    }

    /// The seat whose view is shown: in study mode the person at the keyboard (the one a
    /// hand-off card is addressed to, the person playing, else the last one to play or the
    /// next); `None` means everything (demo mode, or no person seated).
    pub fn viewer(&self) -> Option<usize> {
        if self.link.attached.is_some() {
            return self.link.attached;
        }
        match (self.ui.mode, &self.ui.screen) {
            (Mode::Demo, _) => None,
            (Mode::Study, Screen::Handoff { seat }) => Some(*seat),
            (Mode::Study, _) => self
                .human_seat()
                .or(self.link.keyboard)
                .or_else(|| self.next_person()),
        }
    }

    /// What the viewer may see (see [`Visible`]).
    pub fn visible(&self) -> Visible {
        let viewer = Viewer::of(self.viewer()).revealing(self.link.reveal);
        self.link.shown.visible(&self.link.view, viewer)
    }

    /// The update function.
    pub fn handle(&mut self, msg: Msg) {
        match msg {
            Msg::Key(key) => {
                if key.kind == KeyEventKind::Press {
                    self.on_key(key);
                }
            }
            Msg::Tick(ms) => self.on_tick(ms),
            Msg::Worker(reply) => self.on_reply(reply),
        }
        self.apply_typeahead();
    }

    /// Turn keys still queued behind a step in flight.
    pub fn typeahead(&self) -> usize {
        self.link.typeahead.len()
    }

    fn send(&mut self, command: Command) {
        if self.failure.is_some() {
            return;
        }
        match &command {
            Command::Act(_, Intent::Score { .. }) | Command::Save(_) => {}
            Command::Act(_, intent) => self.link.stepping.push_back(*intent == Intent::Simulate),
            Command::Restart(_) => self.link.stepping.push_back(false),
        }
        self.link.busy += 1;
        self.link.outbox.push(command);
    }

    /// A key for the turn: applied now, or queued while the step it acts on is computing.
    fn turn_key(&mut self, action: Action) {
        let pending = self.link.view.current_seat();
        let person = pending.is_some_and(|s| self.link.view.seats[s].kind == SeatKind::Human);
        if !self.link.stepping.is_empty() || !self.link.typeahead.is_empty() {
            // A key during a simulated seat's step acts on nothing, as it would when idle.
            if person {
                self.link
                    .typeahead
                    .push_back((pending, action, self.link.view.round));
            }
            return;
        }
        self.on_turn_key(action, self.link.view.round);
    }

    /// Applies queued turn keys, in order, while no step is in flight.
    fn apply_typeahead(&mut self) {
        while self.link.stepping.is_empty()
            && !self.ui.help
            && matches!(self.ui.screen, Screen::Session | Screen::Handoff { .. })
        {
            let Some((seat, action, typed_for)) = self.link.typeahead.pop_front() else {
                return;
            };
            let answer = matches!(
                action,
                Action::PreferA | Action::PreferB | Action::CantTell | Action::AboutEqual
            );
            if answer && typed_for != self.link.view.round {
                // The rulebook refuses it as stale; its refusal is counted as dropped.
                self.on_turn_key(action, typed_for);
                continue;
            }
            if seat != self.link.view.current_seat() || self.human_seat().is_none() {
                let unused = self.link.typeahead.len() + 1;
                self.link.typeahead.clear();
                let note = format!(
                    "{unused} key{} typed for the last turn not used",
                    if unused == 1 { "" } else { "s" }
                );
                match &mut self.link.shown.flash {
                    Some(f) => f.text = format!("{} ({note})", f.text),
                    None => self.flash(FlashKind::Info, note),
                }
                return;
            }
            self.on_turn_key(action, typed_for);
        }
    }

    /// The session cannot go on: say so, stop computing, and leave at the next key.
    fn fail(&mut self, message: String) {
        self.flash(
            FlashKind::Error,
            format!("{message} — press any key to leave"),
        );
        self.failure = Some(message);
        self.failure_ms = 0;
        self.link.busy = 0;
        self.link.busy_ms = 0;
        self.link.stepping.clear();
        self.link.typeahead.clear();
        self.link.outbox.clear();
    }

    fn on_key(&mut self, key: KeyEvent) {
        let ctrl_c =
            key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
        if self.failure.is_some() {
            if self.failure_ms >= FAILURE_KEY_GRACE_MS {
                self.quit = true;
            }
            return;
        }
        if self.ui.confirm_quit {
            self.ui.confirm_quit = false;
            if matches!(key.code, KeyCode::Char('y' | 'Y')) || ctrl_c {
                self.quit = true;
            }
            return;
        }
        if self.link.page.is_some() {
            self.page_key(key);
            return;
        }
        if self.probe_on_screen().is_some() && !self.ui.help && self.probe_key(&key) {
            return;
        }
        if let Screen::Setup(form) = &mut self.ui.screen {
            if ctrl_c {
                self.quit = true;
                return;
            }
            match form.on_key(key, &self.ui.keymap) {
                super::setup::SetupOutcome::Stay => {}
                super::setup::SetupOutcome::Cancel => self.ui.screen = Screen::Session,
                super::setup::SetupOutcome::Start => {
                    let form = form.clone();
                    self.start_from(&form);
                }
            }
            return;
        }
        let Some(action) = self.ui.keymap.action(&key) else {
            if let Some(seat) = seat_digit(&key) {
                self.toggle_seat(seat);
            }
            return;
        };
        if action == Action::Quit && ctrl_c {
            self.quit = true;
            return;
        }
        if self.ui.help {
            match action {
                Action::Quit => self.ask_quit(),
                Action::Help | Action::Back | Action::Confirm => self.ui.help = false,
                Action::Theme => self.next_theme(),
                _ => {}
            }
            return;
        }
        match action {
            Action::Quit => self.ask_quit(),
            Action::Help => self.ui.help = true,
            Action::Theme => self.next_theme(),
            Action::Mode => self.toggle_mode(),
            Action::Pause => self.toggle_pause(),
            Action::Step => self.step(),
            Action::Faster => self.ui.pace = self.ui.pace.saturating_sub(1),
            Action::Slower => self.ui.pace = (self.ui.pace + 1).min(PACES.len() - 1),
            Action::FillIn => {
                if let Some(s) = self.link.view.current_seat() {
                    self.toggle_seat(s);
                }
            }
            Action::NextTab => {
                let i = Tab::ALL.iter().position(|t| *t == self.ui.tab).unwrap_or(0);
                self.ui.tab = Tab::ALL[(i + 1) % Tab::ALL.len()];
            }
            Action::MapView => self.ui.map.plane = self.ui.map.plane.next(self.link.view.d),
            Action::TurnLeft => self.ui.map.sphere = self.ui.map.sphere.turned(-MAP_TURN, 0.0),
            Action::TurnRight => self.ui.map.sphere = self.ui.map.sphere.turned(MAP_TURN, 0.0),
            Action::TiltUp => self.ui.map.sphere = self.ui.map.sphere.turned(0.0, MAP_TURN),
            Action::TiltDown => self.ui.map.sphere = self.ui.map.sphere.turned(0.0, -MAP_TURN),
            Action::NextCondition | Action::NewSeed if self.ui.demo => self.demo_key(action),
            Action::Setup => {
                self.ui.screen = Screen::Setup(SetupForm::new(
                    &self.scenario,
                    &self.config,
                    &self.link.view,
                ))
            }
            _ => self.turn_key(action),
        }
    }

    /// `q`: quits at once when the session is over, else asks first.
    fn ask_quit(&mut self) {
        if self.link.view.finished() {
            self.quit = true;
        } else {
            self.ui.confirm_quit = true;
        }
    }

    /// Whether the person at the keyboard may answer "about equal" (a tie band).
    pub fn seat_ties(&self) -> bool {
        self.human_seat()
            .and_then(|seat| self.link.view.seats.get(seat))
            .is_some_and(SeatSpec::can_tie)
    }

    /// Keys that act on the hand-off screen or on a person's pending step; an answer names
    /// `typed_for`, the round on screen when its key was typed.
    fn on_turn_key(&mut self, action: Action, typed_for: usize) {
        if let Screen::Handoff { seat } = self.ui.screen {
            if action == Action::Confirm {
                self.ui.screen = Screen::Session;
                self.link.keyboard = Some(seat);
                self.link.turn_ms = 0;
            }
            return;
        }
        if self.human_seat().is_none() {
            return;
        }
        let preference = match action {
            Action::PreferA => Some(Preference::A),
            Action::PreferB => Some(Preference::B),
            Action::CantTell => Some(Preference::CantTell),
            Action::AboutEqual => Some(Preference::AboutEqual),
            _ => None,
        };
        let (given, response_ms) = (Given::round(typed_for), Some(self.link.turn_ms));
        let intent = match (&self.link.view.pending, preference) {
            (Pending::Answer { .. }, Some(preference)) => Intent::Answer {
                preference,
                response_ms,
                given,
            },
            (Pending::Teach { .. }, Some(preference)) => match &self.ui.compose {
                Some(c) => Intent::Compose {
                    direction: c.values.clone(),
                    preference,
                    response_ms,
                    given,
                },
                None => Intent::Pick {
                    index: self.ui.slate_index,
                    preference,
                    response_ms,
                    given,
                },
            },
            (Pending::Teach { slate, .. }, None) => {
                let len = slate.len();
                self.compose_key(action, len);
                return;
            }
            _ => return,
        };
        if typed_for == self.link.view.round {
            self.link.dropped = 0;
        }
        self.send(Command::Act(Actor::Experimenter, intent));
    }

    /// Moving in the slate, and composing a query.
    fn compose_key(&mut self, action: Action, len: usize) {
        match (&mut self.ui.compose, action) {
            (None, Action::Up) => self.ui.slate_index = self.ui.slate_index.saturating_sub(1),
            (None, Action::Down) => {
                self.ui.slate_index = (self.ui.slate_index + 1).min(len.saturating_sub(1));
            }
            (None, Action::Compose) => {
                let values = match &self.link.view.pending {
                    Pending::Teach { slate, .. } => slate.get(self.ui.slate_index).map(|q| {
                        q.direction
                            .iter()
                            .map(|v| (v * 10.0).round() / 10.0)
                            .collect()
                    }),
                    _ => None,
                };
                self.ui.compose = Some(Compose {
                    values: values.unwrap_or_else(|| vec![0.0; self.link.view.d]),
                    feature: 0,
                    predicted: None,
                });
                self.score_compose();
            }
            (Some(c), Action::Up) => c.feature = c.feature.saturating_sub(1),
            (Some(c), Action::Down) => c.feature = (c.feature + 1).min(c.values.len() - 1),
            (Some(c), Action::Increase | Action::Decrease) => {
                let step = if action == Action::Increase {
                    0.1
                } else {
                    -0.1
                };
                let v = &mut c.values[c.feature];
                *v = ((*v + step) * 10.0).round() / 10.0;
                *v = v.clamp(-1.0, 1.0);
                c.predicted = None;
                self.score_compose();
            }
            (Some(_), Action::Back) => self.ui.compose = None,
            _ => {}
        }
    }

    /// Asks for the predicted value of the query being composed (a preview).
    fn score_compose(&mut self) {
        if let Some(c) = &self.ui.compose {
            if c.values.iter().any(|v| v.abs() > 1e-9) {
                let direction = c.values.clone();
                self.send(Command::Act(
                    Actor::Experimenter,
                    Intent::Score { direction },
                ));
            }
        }
    }

    fn flash(&mut self, kind: FlashKind, text: impl Into<String>) {
        self.flash_for(None, kind, text);
    }

    /// A message private to `seat` (in study mode only that seat sees it).
    fn flash_for(&mut self, seat: Option<usize>, kind: FlashKind, text: impl Into<String>) {
        self.link.shown.flash = Some(Flash::new(&self.link.view, seat, kind, text.into()));
    }

    /// Switches seat `seat` (from 0) between human and simulated ("fill in for me").
    pub fn toggle_seat(&mut self, seat: usize) {
        let Some(s) = self.link.view.seats.get_mut(seat) else {
            return;
        };
        s.kind = s.kind.switched();
        let (kind, name) = (s.kind, s.name.clone());
        self.send(Command::Act(
            Actor::Experimenter,
            Intent::SetSeatKind { seat, kind },
        ));
        let what = match kind {
            SeatKind::Human => "played by a person",
            SeatKind::Simulated => "simulated",
        };
        self.flash(FlashKind::Info, format!("{name} is now {what}"));
        if kind == SeatKind::Simulated && self.link.view.current_seat() == Some(seat) {
            self.ui.compose = None;
        }
        if kind == SeatKind::Simulated && self.ui.screen == (Screen::Handoff { seat }) {
            // The card was for this seat: open the next person's, if any.
            self.open_handoff();
        }
        if kind == SeatKind::Human {
            // A seat made a person gets its hand-off card (now, if its round is up).
            if self.link.keyboard == Some(seat) {
                self.link.keyboard = None;
            }
            self.check_turn_start();
        }
        self.link.pacing.restart();
    }

    pub fn toggle_pause(&mut self) {
        self.ui.paused = !self.ui.paused;
    }

    /// One simulated step, if a simulated seat is up and nothing is computing.
    pub fn step(&mut self) {
        if self.link.view.awaits_simulated() && self.link.busy == 0 {
            self.send(Command::Act(Actor::Experimenter, Intent::Simulate));
            self.link.pacing.restart();
        }
    }

    pub fn toggle_mode(&mut self) {
        self.ui.mode = match self.ui.mode {
            Mode::Study => Mode::Demo,
            Mode::Demo => Mode::Study,
        };
        self.flash(FlashKind::Info, format!("{} mode", self.ui.mode.name()));
    }

    /// Cycles through the built-in themes (a theme file given at start-up is left for the
    /// first built-in).
    pub fn next_theme(&mut self) {
        let next = self
            .ui
            .theme_index
            .map_or(0, |i| (i + 1) % theme::BUILT_IN.len());
        let name = theme::BUILT_IN[next];
        let t = Theme::built_in(name).expect("built in");
        self.ui.theme = if self.ui.no_color {
            t.without_colour()
        } else {
            t
        };
        self.ui.theme_index = Some(next);
        self.flash(FlashKind::Info, format!("theme: {name}"));
    }

    /// When a person's round is up and someone else has the keyboard, hand it over: the
    /// hand-off card shows when the person at the keyboard changes, not every turn.
    fn check_turn_start(&mut self) {
        if matches!(self.ui.screen, Screen::Setup(_)) {
            return;
        }
        if let Some(seat) = self.human_seat() {
            if self.link.keyboard != Some(seat) && self.ui.screen != (Screen::Handoff { seat }) {
                self.ui.screen = Screen::Handoff { seat };
                self.ui.tab = Tab::Turn;
                self.ui.help = false;
            }
        }
    }

    /// Replaces the session with the setup form's configuration.
    fn start_from(&mut self, form: &SetupForm) {
        match form.config(&self.config) {
            Ok((scenario, config)) => self.restart(scenario, config),
            Err(e) => {
                self.flash(FlashKind::Error, e.to_string());
            }
        }
    }

    /// Replaces the session with a new one on `scenario` with `config`.
    fn restart(&mut self, scenario: Scenario, config: SessionConfig) {
        self.scenario = scenario;
        self.config = config.clone();
        // The new session starts exactly as a fresh launch: its own first events fill the
        // inbox, and it opens with its first person's hand-off card.
        self.link.shown.inbox.clear();
        self.link.shown.model_emd_now.clear();
        self.ui.compose = None;
        self.ui.slate_index = 0;
        self.link.typeahead.clear();
        self.link.shown.flash = None;
        self.link.keyboard = None;
        self.ui.tab = Tab::Turn;
        self.ui.screen = Screen::Session;
        self.link.restarting = true;
        self.ui.narration = None;
        self.send(Command::Restart(Box::new((
            self.scenario.clone(),
            config,
            None,
        ))));
    }

    /// Statements in the inbox the current viewer may see, newest first.
    pub fn visible_inbox(&self) -> Vec<InboxItem> {
        self.visible().inbox
    }
}
