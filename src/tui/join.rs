//! `tomteach join`: this terminal attached to one person seat of a running host. The seat's
//! view arrives from the host ([`SeatScreen`]) and is drawn by the console's own panes; the
//! console's keys become the session's own [`Intent`]s, sent to the host as they are (the
//! host's rulebook decides for the seat), never state. The terminal shows "computing" only
//! while the host has one of its answers or previews to take or refuse, never longer. The experimenter's
//! controls (seat switches, pause, pace, mode, a new session) are the host's alone, and
//! neither the key bar nor the help shows them here. A watcher ([`Joined::watch`], a
//! `--clients demo` session) is shown what a demo client sees and sends no actions.

use std::path::{Path, PathBuf};
use std::time::Duration;

use ratatui::crossterm::event::KeyEvent;
use ratatui::layout::{Constraint, Layout};
use ratatui::text::Line;
use ratatui::widgets::Paragraph;
use ratatui::Frame;

use super::app::{App, AppOptions, Mode, Msg, Screen, Tab};
use super::keymap::{seat_digit, Action as Key, KeyMap};
use super::panes::block;
use super::theme::Theme;
use std::collections::VecDeque;

use crate::live::conn::{Connection, Received};
use crate::live::frame::FrameError;
use crate::live::patch::apply;
use crate::live::protocol::{Action, SeatScreen, SeatStatus, ToClient, ToHost, Want, VERSION};
use crate::live::worker::{Command, Reply};
use crate::sim::session::{FlashKind, Intent, SeatKind, SessionConfig};

/// An action the host has yet to answer: an answer to a round (answered once a screen of
/// another round comes), or a preview (answered by its score).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sent {
    Answer(usize),
    Score,
}

/// A terminal attached to a seat (or watching).
pub struct Joined {
    conn: Connection,
    /// The seat (for a watcher, 0: it holds none).
    pub seat: usize,
    /// A read-only viewer: no seat, no actions.
    pub watching: bool,
    pub session: String,
    pub app: App,
    /// Set when the host ended the connection: what it said.
    pub ended: Option<String>,
    /// Actions sent whose answer (a screen, a score, a refusal) has not yet come.
    awaiting: usize,
    /// What the host was last told of this terminal's belief map ([`ToHost::Shows`]);
    /// `None` before the first word.
    map_told: Option<bool>,
    /// The last screen, as sent, for the next patch to apply to ([`ToClient::Patch`]).
    last: serde_json::Value,
    /// Answers and previews the host has yet to take, score or refuse, oldest first.
    in_flight: VecDeque<Sent>,
}

/// Why joining failed, or why a joined terminal lost its host.
#[derive(Debug, thiserror::Error)]
pub enum JoinError {
    /// The host refused (the seat is taken, no such seat, this user may not join): its
    /// reason, and the protocol's code for it when it gave one.
    #[error("refused: {reason}")]
    Refused {
        code: Option<String>,
        reason: String,
    },
    #[error("{}: cannot reach the host: {source}", path.display())]
    Unreachable {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("the host sent something unreadable: {0}")]
    Unreadable(#[from] FrameError),
    #[error("the host did not answer")]
    NoAnswer,
    #[error("the host closed the connection")]
    Closed,
    /// A first message that is not the answer to this terminal's hello.
    #[error("unexpected first message {0}")]
    Unexpected(String),
    #[error("the host sent no screen")]
    NoScreen,
    #[error("the host sent a screen that does not fit: {0}")]
    Misfit(String),
    #[error("the host is gone: {0}")]
    Gone(std::io::Error),
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> JoinError + '_ {
    move |source| JoinError::Unreachable {
        path: path.to_path_buf(),
        source,
    }
}

/// Waits for the host's next message (up to 30 s while attaching), answering its pings.
fn next(conn: &mut Connection) -> Result<ToClient, JoinError> {
    loop {
        match conn.recv(Duration::from_secs(30))? {
            Received::Message(ToClient::Ping) => {
                let _ = conn.send(&ToHost::Pong);
            }
            Received::Message(m) => return Ok(m),
            Received::Nothing => return Err(JoinError::NoAnswer),
            Received::Closed => return Err(JoinError::Closed),
        }
    }
}

/// Says hello to the host at `path` wanting `want`: its answer, unless it refused (with its
/// code) or sent an error, and the connection.
fn hello(path: &Path, want: Want) -> Result<(ToClient, Connection), JoinError> {
    let mut conn = Connection::connect(path).map_err(io(path))?;
    conn.send(&ToHost::Hello {
        version: VERSION,
        want,
    })
    .map_err(io(path))?;
    match next(&mut conn)? {
        ToClient::Refused { reason, code, .. } => Err(JoinError::Refused {
            code: Some(code),
            reason,
        }),
        ToClient::Error { message } => Err(JoinError::Refused {
            code: None,
            reason: message,
        }),
        answer => Ok((answer, conn)),
    }
}

/// The seats of the host at `path` (`join --list`).
pub fn list(path: &Path) -> Result<ToClient, JoinError> {
    hello(path, Want::List).map(|(roster, _)| roster)
}

impl Joined {
    /// Attaches to seat `seat` (a name or a number from 1) of the host at `path`.
    pub fn attach(
        path: &Path,
        seat: &str,
        take_over: bool,
        options: AppOptions,
    ) -> Result<Self, JoinError> {
        let want = Want::Seat {
            seat: seat.to_string(),
            take_over,
        };
        let (seat, session, scenario, conn) = match hello(path, want)? {
            (
                ToClient::Welcome {
                    seat,
                    session,
                    scenario,
                    ..
                },
                conn,
            ) => (seat, session, scenario, conn),
            (other, _) => return Err(JoinError::Unexpected(format!("{other:?}"))),
        };
        Self::open(conn, seat, session, *scenario, false, options)
    }

    /// Watches the `--clients demo` session at `path`: no seat, what a demo client sees.
    pub fn watch(path: &Path, options: AppOptions) -> Result<Self, JoinError> {
        let (session, scenario, conn) = match hello(path, Want::Watch)? {
            (
                ToClient::Watching {
                    session, scenario, ..
                },
                conn,
            ) => (session, scenario, conn),
            (other, _) => return Err(JoinError::Unexpected(format!("{other:?}"))),
        };
        Self::open(conn, 0, session, *scenario, true, options)
    }

    /// The first screen, and the console's state to draw it with.
    fn open(
        mut conn: Connection,
        seat: usize,
        session: String,
        scenario: crate::sim::scenario::Scenario,
        watching: bool,
        options: AppOptions,
    ) -> Result<Self, JoinError> {
        let ToClient::Screen { screen } = next(&mut conn)? else {
            return Err(JoinError::NoScreen);
        };
        let v = &screen.view;
        let config = SessionConfig {
            d: v.d,
            particles: v.particles,
            rounds: v.rounds,
            rounds_per_turn: v.rounds_per_turn,
            budget: v.budget,
            seats: v.seats.clone(),
            ..SessionConfig::paper(v.condition)
        };
        let demo = screen.visible.viewer.is_none();
        let app = App::new(scenario, config, screen.view.clone(), options)
            .into_seat(seat, demo, watching);
        let mut joined = Joined {
            conn,
            seat,
            watching,
            session,
            app,
            ended: None,
            awaiting: 0,
            map_told: None,
            last: serde_json::to_value(&screen).unwrap_or_default(),
            in_flight: VecDeque::new(),
        };
        joined.show(*screen);
        joined.tell_shows()?;
        Ok(joined)
    }

    /// Puts a screen from the host on this terminal.
    fn show(&mut self, screen: SeatScreen) {
        // An answer is taken once the host shows another round.
        let round = screen.view.round;
        self.in_flight
            .retain(|s| !matches!(s, Sent::Answer(r) if *r != round));
        self.app.show_seat(screen, self.seat, self.watching);
        self.settled();
    }

    /// Tells the console how much the host has yet to answer.
    fn settled(&mut self) {
        let steps = self.in_flight.iter().filter(|s| **s != Sent::Score).count();
        let previews = self.in_flight.len() - steps;
        self.app.host_settled(steps, previews);
    }

    /// The oldest action in flight that `action` (a refused action's tag) names; the
    /// oldest of all when the host did not say.
    fn answered(&mut self, action: Option<&str>) {
        let at = self.in_flight.iter().position(|s| match (s, action) {
            (_, None) => true,
            (Sent::Score, Some(a)) => a == "score",
            (Sent::Answer(_), Some(a)) => matches!(a, "answer" | "pick" | "compose"),
        });
        if let Some(at) = at {
            self.in_flight.remove(at);
        }
    }

    /// Takes what the host sent in the last `wait`; returns whether anything came.
    pub fn receive(&mut self, wait: Duration) -> Result<bool, JoinError> {
        let mut wait = wait;
        let mut came = false;
        while self.ended.is_none() {
            let message = match self.conn.recv(wait)? {
                Received::Message(m) => m,
                Received::Nothing => break,
                Received::Closed => {
                    self.ended = Some(
                        "the host closed the connection (if the session ended, the experimenter can resume it and you can join again)"
                            .into(),
                    );
                    return Ok(true);
                }
            };
            came = true;
            wait = Duration::from_millis(1);
            if matches!(
                message,
                ToClient::Screen { .. }
                    | ToClient::Patch { .. }
                    | ToClient::Score { .. }
                    | ToClient::Refused { .. }
            ) {
                self.awaiting = self.awaiting.saturating_sub(1);
            }
            match message {
                ToClient::Screen { screen } => {
                    self.last = serde_json::to_value(&screen).unwrap_or_default();
                    self.show(*screen)
                }
                ToClient::Patch { patch } => {
                    let misfit = |e: &dyn std::fmt::Display| JoinError::Misfit(e.to_string());
                    apply(&mut self.last, &patch).map_err(|e| misfit(&e))?;
                    let screen: SeatScreen =
                        serde_json::from_value(self.last.clone()).map_err(|e| misfit(&e))?;
                    self.show(screen)
                }
                ToClient::Score {
                    direction,
                    removed_mass,
                } => {
                    self.answered(Some("score"));
                    // The console shows it only if it is still the query on screen.
                    self.app.handle(Msg::Worker(Reply::Score {
                        seat: self.seat,
                        direction,
                        removed_mass,
                    }));
                    self.settled();
                }
                ToClient::Refused {
                    reason,
                    code,
                    action,
                } => {
                    if action.as_deref() != Some("ready") {
                        self.answered(action.as_deref());
                    }
                    self.app.host_refused(&code, reason);
                    self.settled();
                }
                ToClient::Ended { message } | ToClient::Error { message } => {
                    self.ended = Some(message)
                }
                ToClient::Progress { emd } => {
                    if let Some(meter) = &self.app.link().emd_meter {
                        meter.set(emd.map(|p| p.run()));
                    }
                }
                // Is this terminal still there? It is, as long as this loop runs.
                ToClient::Ping => {
                    let _ = self.conn.send(&ToHost::Pong);
                }
                ToClient::Welcome { .. } | ToClient::Roster { .. } | ToClient::Watching { .. } => {}
            }
        }
        // Keys queued behind an answer apply once it is taken; what they ask goes now.
        self.flush()?;
        Ok(came)
    }

    /// A key: the experimenter's controls are refused here; the rest go to the console's
    /// state machine, whose commands become actions for the host.
    /// While a study page or a probe is up the keys are its own (digits answer a question
    /// there, they switch no seat): each goes to the console's state machine as it is.
    pub fn key(&mut self, key: KeyEvent) -> Result<(), JoinError> {
        let own_screen = self.app.page().is_some() || self.app.probe_on_screen().is_some();
        if own_screen && !self.watching {
            self.app.handle(Msg::Key(key));
            return self.flush();
        }
        let action = self.app.ui().keymap.action(&key);
        let experimenter = action.is_some_and(|a| !a.for_participant())
            || (action.is_none() && seat_digit(&key).is_some());
        if experimenter && !self.app.ui().confirm_quit && !self.app.ui().help {
            self.app
                .note(FlashKind::Warning, "only the experimenter can do that");
            return Ok(());
        }
        if self.watching {
            // Answering, composing and confirming are the participants'; the rest (tabs,
            // help, the theme, the map's view, leaving) work as on any screen.
            let acts = matches!(
                action,
                Some(
                    Key::PreferA
                        | Key::PreferB
                        | Key::CantTell
                        | Key::AboutEqual
                        | Key::Compose
                        | Key::Increase
                        | Key::Decrease
                        | Key::Confirm
                )
            ) && !self.app.ui().confirm_quit
                && !self.app.ui().help;
            if !acts {
                self.app.handle(Msg::Key(key));
            }
            if acts || !self.app.take_commands().is_empty() {
                self.app.note(
                    FlashKind::Info,
                    "you are watching: only the participants' terminals can act",
                );
            }
            return Ok(());
        }
        let handoff = matches!(self.app.ui().screen, Screen::Handoff { .. });
        self.app.handle(Msg::Key(key));
        if handoff && self.app.ui().screen == Screen::Session {
            self.send(Action::Ready)?;
        }
        self.flush()?;
        self.tell_shows()
    }

    /// Whether this terminal shows its belief map: on the Map tab, or in demo mode (whose
    /// wide and `--big` layouts draw it beside the rest).
    pub fn shows_map(&self) -> bool {
        self.app.ui().tab == Tab::Map || self.app.ui().mode == Mode::Demo
    }

    /// Tells the host when the belief map comes on or goes off this terminal's screen, so
    /// that it is sent only while shown ([`ToHost::Shows`]).
    fn tell_shows(&mut self) -> Result<(), JoinError> {
        let map = self.shows_map();
        if Some(map) == self.map_told {
            return Ok(());
        }
        self.map_told = Some(map);
        self.conn
            .send(&ToHost::Shows { map, patches: true })
            .map_err(JoinError::Gone)
    }

    /// The host's socket, to wait on beside the terminal.
    pub fn fd(&self) -> std::os::fd::BorrowedFd<'_> {
        self.conn.fd()
    }

    /// Whether the screen moves by itself (a spinner while the host computes, a failure
    /// about to close the screen): then the terminal is woken often to draw it.
    pub fn animating(&self) -> bool {
        self.awaiting > 0 || self.app.link().busy > 0 || self.app.failure().is_some()
    }

    /// Time passing (the response time of the step on screen).
    pub fn tick(&mut self, ms: u64) {
        self.app.handle(Msg::Tick(ms));
    }

    /// Sends the console's intents to the host as they are.
    fn flush(&mut self) -> Result<(), JoinError> {
        for command in self.app.take_commands() {
            let intent = match command {
                // The experimenter's (a simulated step, a seat switch) are the host's own,
                // as are a save and a new session.
                Command::Act(_, Intent::Simulate | Intent::SetSeatKind { .. }) => continue,
                Command::Act(_, intent) => intent,
                Command::Save(_) | Command::Restart(_) => continue,
            };
            match &intent {
                Intent::Score { .. } => self.in_flight.push_back(Sent::Score),
                i if i.is_answer() => {
                    let round = match i {
                        Intent::Answer { given, .. }
                        | Intent::Pick { given, .. }
                        | Intent::Compose { given, .. } => given.round,
                        _ => None,
                    };
                    self.in_flight
                        .push_back(Sent::Answer(round.unwrap_or(self.app.view().round)));
                }
                _ => {}
            }
            self.send(intent)?;
        }
        self.settled();
        Ok(())
    }

    /// In a study: the name the others' screens call this participant by (the host keeps
    /// it only in the study's key of names; a name it cannot take is refused in words).
    pub fn call_me(&mut self, name: &str) -> Result<(), JoinError> {
        let name = ToHost::Name {
            name: name.to_string(),
        };
        self.conn.send(&name).map_err(JoinError::Gone)
    }

    fn send(&mut self, action: Action) -> Result<(), JoinError> {
        self.awaiting += 1;
        self.conn
            .send(&ToHost::Act { action })
            .map_err(JoinError::Gone)
    }

    /// Takes what the host sends until it has answered every action sent, it ends, or
    /// `limit` passes.
    pub fn settle(&mut self, limit: Duration) -> Result<(), JoinError> {
        let start = std::time::Instant::now();
        while self.awaiting > 0 && self.ended.is_none() && start.elapsed() < limit {
            self.receive(Duration::from_millis(20))?;
        }
        Ok(())
    }

    /// Leaves the seat.
    pub fn leave(mut self) {
        let _ = self.conn.send(&ToHost::Bye);
    }
}

/// `join` without `--seat` while several person seats are free: the participant picks
/// one (↑↓ or its number, then Enter; `q` or Esc leaves without one).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SeatPicker {
    pub session: String,
    /// The free person seats: (index in the session, name).
    pub free: Vec<(usize, String)>,
    /// Which of `free` is highlighted.
    pub selected: usize,
    /// Why the last seat chosen was not taken (shown under the list).
    pub notice: Option<String>,
}

/// What a key did to the picker.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Picked {
    /// Still choosing.
    Choosing,
    /// This seat (its name, for `Joined::attach`).
    Seat(String),
    /// Left without a seat.
    Left,
}

impl SeatPicker {
    /// The free person seats of `roster`.
    pub fn new(session: &str, roster: &[SeatStatus]) -> Self {
        SeatPicker {
            session: session.to_string(),
            free: roster
                .iter()
                .enumerate()
                .filter(|(_, s)| s.kind == SeatKind::Human && s.attached.is_none())
                .map(|(i, s)| (i, s.name.clone()))
                .collect(),
            selected: 0,
            notice: None,
        }
    }

    /// The seats as they stand now (several people join at once): a seat taken meanwhile
    /// leaves the list, and the selection stays on its seat while that is free.
    pub fn refresh(&mut self, roster: &[SeatStatus]) {
        let on = self.free.get(self.selected).map(|(i, _)| *i);
        self.free = SeatPicker::new(&self.session, roster).free;
        self.selected = on
            .and_then(|i| self.free.iter().position(|(j, _)| *j == i))
            .unwrap_or(self.selected)
            .min(self.free.len().saturating_sub(1));
    }

    /// Taking seat `name` was refused with `reason`; `roster` is the session as it stands
    /// after. A seat held now was taken a moment ago by someone else: say so, with the seats
    /// still free, and let the participant choose again (never suggest `--take-over`,
    /// which would take a classmate's seat).
    pub fn refused(&mut self, name: &str, reason: &str, roster: Option<&[SeatStatus]>) {
        if let Some(r) = roster {
            self.refresh(r);
        }
        let taken =
            roster.is_some_and(|r| r.iter().any(|s| s.name == name && s.attached.is_some()));
        self.notice = Some(if taken {
            let free: Vec<&str> = self.free.iter().map(|(_, n)| n.as_str()).collect();
            format!(
                "{name} was taken a moment ago; free seats: {}",
                if free.is_empty() {
                    "none".to_string()
                } else {
                    free.join(", ")
                }
            )
        } else {
            reason.to_string()
        });
    }

    /// A key: ↑↓ move, a seat's number (from 1, as in `--seat N`) selects that seat,
    /// Enter takes the one selected, `q`/ctrl-c/Esc leave.
    pub fn key(&mut self, keymap: &KeyMap, key: &KeyEvent) -> Picked {
        if let Some(seat) = seat_digit(key) {
            if let Some(at) = self.free.iter().position(|(i, _)| *i == seat) {
                self.selected = at;
            }
            return Picked::Choosing;
        }
        let last = self.free.len().saturating_sub(1);
        match keymap.action(key) {
            Some(Key::Up) => self.selected = self.selected.saturating_sub(1),
            Some(Key::Down) => self.selected = (self.selected + 1).min(last),
            Some(Key::Confirm) => {
                if let Some((_, name)) = self.free.get(self.selected) {
                    return Picked::Seat(name.clone());
                }
            }
            Some(Key::Quit | Key::Back) => return Picked::Left,
            _ => {}
        }
        Picked::Choosing
    }

    /// The list of free seats, the selected one highlighted, and the keys.
    pub fn draw(&self, frame: &mut Frame, theme: &Theme) {
        let rows = self.free.len() as u16 + 2;
        let [_, list, keys, notice, _] = Layout::vertical([
            Constraint::Fill(1),
            Constraint::Length(rows),
            Constraint::Length(1),
            Constraint::Length(u16::from(self.notice.is_some())),
            Constraint::Fill(1),
        ])
        .areas(frame.area());
        let [_, list, _] = Layout::horizontal([
            Constraint::Fill(1),
            Constraint::Length(48),
            Constraint::Fill(1),
        ])
        .areas(list);
        let lines: Vec<Line> = self
            .free
            .iter()
            .enumerate()
            .map(|(at, (i, name))| {
                let (mark, style) = if at == self.selected {
                    ("›", theme.query.selected)
                } else {
                    (" ", theme.base.text)
                };
                Line::from(format!("{mark} {} {name} ", i + 1)).style(style)
            })
            .collect();
        let title = format!(" {}: choose your seat ", self.session);
        frame.render_widget(Paragraph::new(lines).block(block(theme, title, true)), list);
        frame.render_widget(
            Paragraph::new(" ↑↓ or a number: choose   Enter: take the seat   q: leave")
                .style(theme.base.text)
                .centered(),
            keys,
        );
        if let Some(n) = &self.notice {
            frame.render_widget(
                Paragraph::new(n.as_str()).style(theme.base.text).centered(),
                notice,
            );
        }
    }
}
