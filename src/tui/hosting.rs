//! The host's and a participant's terminals: `tomteach host` runs the session, its
//! autosave and event log as the console does and shows the experimenter's overview (every
//! seat, who is attached, whose turn it is and whom the session waits for, all panes);
//! `tomteach join` shows one seat's view from the host.
//!
//! Overview keys: `1`–`9` fill a seat with a simulated teacher or take it back, `x` then
//! a seat's number frees that seat (its terminal is disconnected, as one gone silent
//! would be), `p` pauses the simulated seats, `q` ends the session (saved; clients are
//! told). A signal
//! or a hang-up ends it as the console's do (the watchdog saves and ends the process),
//! and every client is told first, as on `q`; the host's record ends with why (`stopped
//! by SIGTERM`, `the terminal hung up`), as it does with the experimenter's `q`.

use std::path::Path;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::KeyEvent;
use ratatui::layout::{Constraint, Layout};
use ratatui::text::Line;
use ratatui::widgets::Paragraph;
use ratatui::Frame;

use super::app::{App, Msg};
use super::args::ConsoleSetup;
use super::driver::{watch_readable, Driver, Events, Rearm, SPIN};
use super::join::{JoinError, Joined, Picked, SeatPicker};
use super::keymap::{free_seat_key, seat_digit, study_key, Action, StudyKey};
use super::options::AppOptions;
use super::panes::too_small::{TooSmall, MIN_HEIGHT, MIN_WIDTH};
use super::terminal::{Opened, Watchdog};
use super::{launch, view, ConsoleError, Ending};
use crate::live::acceptor::Limits;
use crate::live::access::Access;
use crate::live::host::{ended_message, Host, HostOptions, Overview};
use crate::live::protocol::{SeatStatus, ToClient};
use crate::live::record::record_path;
use crate::live::record::{now_ms, Record};
use crate::live::socket::Listening;
use crate::live::study::TeamRun;
use crate::sim::session::{Flash, FlashKind, SeatKind, Session};

/// How a host is opened.
#[derive(Debug, Clone)]
pub struct HostPlan {
    pub name: String,
    pub socket: std::path::PathBuf,
    pub access: Access,
    pub demo: bool,
    /// `--max-watchers`.
    pub max_watchers: usize,
    pub limits: Limits,
    /// What study mode shows a participant of the learner (`--show`).
    pub reveal: crate::sim::session::Reveal,
    /// The command that resumes the session as it is hosted (when it is saved): printed
    /// on `q` and on a signal, and written in the host's record.
    pub resume: Option<String>,
}

/// How much a seat's entry on the overview says: everything, the time to the minute, or
/// only the state, whichever lets the seat lines leave the console its rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Detail {
    Full,
    Minutes,
    State,
}

/// One seat's entry: its number (from 1, as the keys 1–9), its name, and whether it is a
/// person or simulated and, either way, whether its person's terminal is attached (a seat
/// the experimenter filled keeps its participant's terminal, to hand it back).
/// In a study, `page` is the seat's page and how long it has been on it ("consent
/// 0:42"; the page alone at [`Detail::State`]).
fn seat_entry(i: usize, s: &SeatStatus, detail: Detail, page: Option<&(String, u64)>) -> String {
    let attached = s.attached.as_ref().map(|a| {
        let at = crate::live::record::clock(a.since_ms);
        match detail {
            Detail::Full => format!("attached (uid {}) since {at}", a.uid),
            Detail::Minutes => format!("attached {} (uid {})", &at[..5], a.uid),
            Detail::State => "attached".to_string(),
        }
    });
    let who = match (s.kind, attached) {
        (SeatKind::Human, None) => "not connected".to_string(),
        (SeatKind::Human, Some(a)) => a,
        (SeatKind::Simulated, None) => "simulated".to_string(),
        (SeatKind::Simulated, Some(a)) if detail == Detail::State => format!("simulated, {a}"),
        (SeatKind::Simulated, Some(a)) => format!("simulated; terminal {a}"),
    };
    let page = page.map_or_else(String::new, |(name, ms)| match detail {
        Detail::State => format!(" · {name}"),
        _ => format!(" · {name} {}", on_page(*ms)),
    });
    format!("{} {}: {who}{page}", i + 1, s.name)
}

/// Time on a page, `m:ss`.
fn on_page(ms: u64) -> String {
    let s = ms / 1000;
    format!("{}:{:02}", s / 60, s % 60)
}

/// The entries packed into as few lines of `width` as they fit on, in order.
fn pack(entries: &[String], width: usize) -> Vec<String> {
    const GAP: &str = "   ";
    let mut lines: Vec<String> = Vec::new();
    for e in entries {
        match lines.last_mut() {
            Some(l) if l.chars().count() + GAP.len() + e.chars().count() <= width => {
                l.push_str(GAP);
                l.push_str(e);
            }
            _ => lines.push(e.clone()),
        }
    }
    lines
}

/// The experimenter's overview: the console's screen with everything shown, and above it
/// a line saying whom the session waits for and the seats, as many to a line as fit (who
/// is attached and since when), so that 80×24 leaves the console its 60×20. A smaller
/// terminal is told its own size and the size it needs. In a study the line names the
/// team and where it is, and each seat's entry its page and the time on it.
pub fn draw_overview(frame: &mut Frame, app: &App, overview: &Overview, name: &str) {
    let area = frame.area();
    let fits = |rows: usize| rows + 1 + MIN_HEIGHT as usize <= area.height as usize;
    let seats = |detail| {
        let entries: Vec<String> = (overview.seats.iter().enumerate())
            .map(|(i, s)| {
                let page = (overview.study.as_ref())
                    .and_then(|st| st.pages.get(i))
                    .and_then(Option::as_ref);
                seat_entry(i, s, detail, page)
            })
            .collect();
        pack(&entries, area.width as usize)
    };
    let mut rows = seats(Detail::Full);
    for detail in [Detail::Minutes, Detail::State] {
        if !fits(rows.len()) {
            rows = seats(detail);
        }
    }
    let top_h = rows.len() as u16 + 1;
    if area.width < MIN_WIDTH || !fits(rows.len()) {
        let too_small = TooSmall {
            theme: &app.ui().theme,
            terminal: (area.width, area.height),
            needs: (MIN_WIDTH, MIN_HEIGHT + top_h),
        };
        frame.render_widget(too_small, area);
        return;
    }
    let [top, body] = Layout::vertical([Constraint::Length(top_h), Constraint::Min(0)]).areas(area);
    let t = &app.ui().theme;
    let team = (overview.study.as_ref()).map_or_else(String::new, |st| {
        let keys = if st.playing { "" } else { " · n: next page" };
        format!(" · team {} · {}{keys} · E: end team", st.team, st.stage)
    });
    // A study's team on pages: the seats' entries say who is on which page; no round is
    // being played.
    let session = match &overview.study {
        Some(st) if !st.playing => String::new(),
        _ => format!(
            " · round {}/{} · {}",
            overview.view.round.min(overview.view.rounds),
            overview.view.rounds,
            overview
                .waiting
                .as_deref()
                .unwrap_or(if overview.view.finished() {
                    "finished"
                } else {
                    "simulated seat playing"
                })
        ),
    };
    let mut lines = vec![Line::from(format!(
        "host {name}{team}{session}{}",
        if overview.paused { " · paused" } else { "" }
    ))
    .style(t.base.title)];
    lines.extend(rows.into_iter().map(|r| Line::from(r).style(t.base.text)));
    frame.render_widget(Paragraph::new(lines), top);
    view::draw_in(frame, app, body);
}

/// The experimenter's overview of a host: the app that draws it, a mirror of the host's
/// state, redrawn only when that changes (a step, a reply, a seat taken or freed, the
/// pause), at a key, or while something computes.
pub struct Hosting<'a> {
    app: &'a mut App,
    host: &'a mut Host,
    name: &'a str,
    /// `x` was pressed: the next seat number frees that seat.
    freeing: bool,
    /// `E` was pressed on a study's team: `E` again ends it.
    ending: bool,
    /// What the screen was last mirrored from.
    seen: Option<(u64, Vec<SeatStatus>, bool)>,
    /// The host stopped (its session thread failed).
    failed: bool,
}

impl<'a> Hosting<'a> {
    /// The host rings the loop with every reply and message from now on.
    pub fn new(app: &'a mut App, host: &'a mut Host, name: &'a str, events: &Events) -> Self {
        host.ring_with(events.ring());
        let mut hosting = Hosting {
            app,
            host,
            name,
            freeing: false,
            ending: false,
            seen: None,
            failed: false,
        };
        hosting.mirror();
        hosting
    }

    /// Copies the host's state into the app that draws it.
    fn mirror(&mut self) {
        let host = &*self.host;
        let ask = match (self.freeing, self.ending) {
            (true, _) => Some("free which seat? press its number (Esc: cancel)".to_string()),
            (_, true) => host.team().map(|t| {
                format!(
                    "end team {}? it is recorded as aborted and its order goes to the next team: press E again (any other key: cancel)",
                    t.code()
                )
            }),
            _ => None,
        };
        let note = ask.map(|ask| Flash::new(host.view(), None, FlashKind::Info, ask));
        let (busy, paused) = (host.busy(), host.paused());
        (self.app).mirror_host(host.view(), host.shown(), busy, paused, note);
        self.seen = Some((host.generation(), host.roster(), paused));
    }
}

impl Driver for Hosting<'_> {
    fn draw(&self, frame: &mut Frame) {
        draw_overview(frame, self.app, &self.host.overview(), self.name)
    }

    fn key(&mut self, k: KeyEvent) {
        let (app, host) = (&mut *self.app, &mut *self.host);
        if app.ui().confirm_quit || app.ui().help {
            app.handle(Msg::Key(k));
            app.take_commands();
        } else if self.freeing {
            self.freeing = false;
            if let Some(seat) = seat_digit(&k) {
                host.free_seat(seat);
            }
        } else if self.ending {
            self.ending = false;
            if study_key(&k) == Some(StudyKey::EndTeam) {
                host.end_team("the experimenter ended the team");
            }
        } else if free_seat_key(&k) {
            self.freeing = true;
        } else if let Some(key) = study_key(&k).filter(|_| host.team().is_some()) {
            match key {
                StudyKey::Advance => host.advance_team(),
                StudyKey::EndTeam => self.ending = true,
            }
        } else {
            match (app.ui().keymap.action(&k), seat_digit(&k)) {
                (Some(Action::Pause), _) => host.toggle_pause(),
                (None, Some(seat)) if seat < host.view().seats.len() => {
                    host.set_seat_kind(seat, host.view().seats[seat].kind.switched());
                }
                (
                    Some(
                        Action::Quit
                        | Action::Help
                        | Action::Back
                        | Action::Confirm
                        | Action::NextTab
                        | Action::Theme,
                    ),
                    _,
                ) => {
                    app.handle(Msg::Key(k));
                    app.take_commands();
                }
                _ => {}
            }
        }
        self.mirror();
    }

    fn pump(&mut self) -> bool {
        if !self.host.pump(Duration::ZERO) {
            self.failed = true;
            return true;
        }
        let now = (
            self.host.generation(),
            self.host.roster(),
            self.host.paused(),
        );
        if self.seen.as_ref() == Some(&now) && !self.host.busy() {
            return false;
        }
        self.mirror();
        true
    }

    fn wake_in(&self) -> Option<Duration> {
        let spin = self.host.busy().then_some(SPIN);
        self.host.wake_in().into_iter().chain(spin).min()
    }

    fn moving(&self) -> bool {
        self.host.busy()
    }

    fn over(&self) -> Option<Ending> {
        if self.failed {
            Some(Ending::Failed)
        } else {
            self.app.quit().then_some(Ending::Quit)
        }
    }
}

/// Runs a host on this terminal until the experimenter ends it.
pub fn run_host(
    setup: ConsoleSetup,
    resumed: Option<Session>,
    save: Option<&Path>,
    plan: HostPlan,
    team: Option<TeamRun>,
) -> Result<Ending, ConsoleError> {
    let listening =
        Listening::bind(&plan.socket, &plan.access).map_err(|e| ConsoleError::Input(e.into()))?;
    let watchdog = Watchdog::start().map_err(ConsoleError::Io)?;
    let mut opened = Opened::open(Some(&watchdog)).map_err(ConsoleError::Io)?;
    let (app, worker) = launch(setup, resumed, save).map_err(ConsoleError::Input)?;
    let mut app = app.into_overview();
    watchdog.watch(worker.stopper());
    let options = HostOptions {
        name: plan.name.clone(),
        demo: plan.demo,
        access: plan.access,
        pace_ms: app.pace_ms(),
        log: match &team {
            Some(t) => Some(t.dir().join("host.jsonl")),
            None => save.map(record_path),
        },
        max_watchers: plan.max_watchers,
        limits: plan.limits,
    };
    let view = app.view().clone();
    let shown = app.shown().clone();
    let scenario = app.scenario().clone();
    let mut host =
        Host::start(options, listening, worker, scenario, view, shown).map_err(ConsoleError::Io)?;
    host.relay_emd(app.link().emd_meter.clone());
    host.reveal(plan.reveal);
    if let Some(team) = team {
        host.run_team(team);
    }
    let (farewell, log) = (host.farewell(), host.log());
    if let Some(command) = &plan.resume {
        log.write(
            now_ms(),
            &Record::Resume {
                command: command.clone(),
            },
        );
        let command = command.clone();
        watchdog.resume_with(Box::new(move |_| command.clone()));
    }
    watchdog.last_word(Box::new(move |why, saved, deadline| {
        log.write(
            now_ms(),
            &Record::Ended {
                why: why.to_string(),
            },
        );
        let message = ToClient::Ended {
            message: ended_message(saved).to_string(),
        };
        farewell.say(&message, deadline);
    }));
    let result = opened.run(&mut Hosting::new(
        &mut app,
        &mut host,
        &plan.name,
        &opened.events,
    ));
    opened.close(&result);
    host.end("the experimenter ended the session");
    result.map_err(ConsoleError::Io)
}

/// How often the seat picker asks the host which seats are still free.
const PICKER_REFRESH: Duration = Duration::from_secs(1);

/// The seat picker of `join` without `--seat` while several person seats are free: the
/// list is asked for again (`roster`) every second, so seats taken by others
/// leave it; a seat taken between the choice and the attach (`take`) is said to be so, and
/// the picker goes on.
pub struct Picking<'a, R, T> {
    picker: SeatPicker,
    options: &'a AppOptions,
    roster: R,
    take: T,
    asked: Instant,
    /// The seat taken (`None`: left without one), or why taking failed.
    chosen: Option<Result<Option<Joined>, ConsoleError>>,
}

impl<R, T> Driver for Picking<'_, R, T>
where
    R: FnMut() -> Option<Vec<SeatStatus>>,
    T: FnMut(&str) -> Result<Joined, JoinError>,
{
    fn draw(&self, frame: &mut Frame) {
        self.picker.draw(frame, &self.options.theme)
    }

    fn key(&mut self, k: KeyEvent) {
        match self.picker.key(&self.options.keymap, &k) {
            Picked::Choosing => {}
            Picked::Seat(name) => match (self.take)(&name) {
                Ok(joined) => self.chosen = Some(Ok(Some(joined))),
                Err(JoinError::Refused { reason, .. }) => {
                    let now = (self.roster)();
                    self.asked = Instant::now();
                    self.picker.refused(&name, &reason, now.as_deref());
                }
                Err(e) => self.chosen = Some(Err(ConsoleError::Failed(e.to_string()))),
            },
            Picked::Left => self.chosen = Some(Ok(None)),
        }
    }

    fn pump(&mut self) -> bool {
        if self.asked.elapsed() < PICKER_REFRESH {
            return false;
        }
        self.asked = Instant::now();
        match (self.roster)() {
            Some(now) => {
                self.picker.refresh(&now);
                true
            }
            None => false,
        }
    }

    fn wake_in(&self) -> Option<Duration> {
        Some(PICKER_REFRESH.saturating_sub(self.asked.elapsed()))
    }

    fn moving(&self) -> bool {
        false
    }

    fn over(&self) -> Option<Ending> {
        self.chosen.is_some().then_some(Ending::Quit)
    }
}

/// Lets the participant choose among several free seats on this terminal and takes the
/// one chosen ([`Picking`]); `None` if they left without one.
pub fn run_picker(
    opened: &mut Opened,
    picker: SeatPicker,
    options: &AppOptions,
    roster: impl FnMut() -> Option<Vec<SeatStatus>>,
    take: impl FnMut(&str) -> Result<Joined, JoinError>,
) -> Result<Option<Joined>, ConsoleError> {
    let mut picking = Picking {
        picker,
        options,
        roster,
        take,
        asked: Instant::now(),
        chosen: None,
    };
    opened.run(&mut picking).map_err(ConsoleError::Io)?;
    picking.chosen.unwrap_or(Ok(None))
}

/// A terminal attached to a seat (or watching): the host's messages wake the loop through
/// a thread that waits on the socket ([`watch_readable`]).
pub struct Joining {
    joined: Joined,
    socket: Rearm,
    /// The host could not be reached or sent something unreadable.
    error: Option<String>,
}

impl Joining {
    pub fn new(joined: Joined, events: &Events) -> std::io::Result<Self> {
        let fd = joined.fd().try_clone_to_owned()?;
        let socket = watch_readable(fd, events.ring())?;
        Ok(Joining {
            joined,
            socket,
            error: None,
        })
    }
}

impl Driver for Joining {
    fn draw(&self, frame: &mut Frame) {
        view::draw(frame, &self.joined.app)
    }

    fn tick(&mut self, ms: u64) {
        self.joined.tick(ms)
    }

    fn key(&mut self, k: KeyEvent) {
        if let Err(e) = self.joined.key(k) {
            self.error = Some(e.to_string());
        }
    }

    fn pump(&mut self) -> bool {
        let received = self.joined.receive(Duration::ZERO);
        self.socket.done();
        match received {
            Ok(changed) => changed,
            Err(e) => {
                self.error = Some(e.to_string());
                true
            }
        }
    }

    fn wake_in(&self) -> Option<Duration> {
        if self.joined.animating() {
            Some(SPIN)
        } else {
            self.joined.app.wake_in()
        }
    }

    fn moving(&self) -> bool {
        self.joined.animating()
    }

    fn over(&self) -> Option<Ending> {
        if self.error.is_some() {
            Some(Ending::Failed)
        } else {
            (self.joined.app.quit() || self.joined.ended.is_some()).then_some(Ending::Quit)
        }
    }
}

/// Runs this terminal attached to a seat (or watching) until the host ends or the
/// participant leaves. Returns the host's last word.
pub fn run_join(opened: &mut Opened, joined: Joined) -> Result<String, ConsoleError> {
    let mut joining = Joining::new(joined, &opened.events).map_err(ConsoleError::Io)?;
    let result = opened.run(&mut joining);
    opened.close(&result);
    let Joining { joined, error, .. } = joining;
    if let Some(e) = error {
        return Err(ConsoleError::Failed(e));
    }
    let end = match result.map_err(ConsoleError::Io)? {
        Ending::HungUp => "the terminal went away".to_string(),
        _ if joined.app.quit() => "you left the seat; join again to come back".to_string(),
        _ => joined.ended.clone().unwrap_or_default(),
    };
    if !joined.app.quit() || joined.ended.is_none() {
        joined.leave();
    }
    Ok(end)
}
