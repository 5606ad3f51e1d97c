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

use ratatui::backend::Backend;
use ratatui::crossterm::event::Event as TermEvent;
use ratatui::layout::{Constraint, Layout};
use ratatui::text::Line;
use ratatui::widgets::Paragraph;
use ratatui::{Frame, Terminal};

use super::app::{App, Mode, Msg, Screen};
use super::args::ConsoleSetup;
use super::join::{JoinError, Joined, Picked, SeatPicker};
use super::keymap::{free_seat_key, seat_digit, Action};
use super::options::AppOptions;
use super::panes::too_small::{TooSmall, MIN_HEIGHT, MIN_WIDTH};
use super::terminal::{Input, Polled, TerminalGuard, TtyInput, Watchdog, Why};
use super::{launch, view, ConsoleError, Ending};
use crate::live::acceptor::Limits;
use crate::live::access::Access;
use crate::live::host::{ended_message, Host, HostOptions, Overview};
use crate::live::protocol::{SeatStatus, ToClient};
use crate::live::record::record_path;
use crate::live::record::{now_ms, Record};
use crate::live::socket::Listening;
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
fn seat_entry(i: usize, s: &SeatStatus, detail: Detail) -> String {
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
    format!("{} {}: {who}", i + 1, s.name)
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
/// terminal is told its own size and the size it needs.
pub fn draw_overview(frame: &mut Frame, app: &App, overview: &Overview, name: &str) {
    let area = frame.area();
    let fits = |rows: usize| rows + 1 + MIN_HEIGHT as usize <= area.height as usize;
    let seats = |detail| {
        let entries: Vec<String> = (overview.seats.iter().enumerate())
            .map(|(i, s)| seat_entry(i, s, detail))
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
            app,
            terminal: (area.width, area.height),
            needs: (MIN_WIDTH, MIN_HEIGHT + top_h),
        };
        frame.render_widget(too_small, area);
        return;
    }
    let [top, body] = Layout::vertical([Constraint::Length(top_h), Constraint::Min(0)]).areas(area);
    let t = &app.theme;
    let mut lines = vec![Line::from(format!(
        "host {name} · round {}/{} · {}{}",
        overview.view.round.min(overview.view.rounds),
        overview.view.rounds,
        overview
            .waiting
            .as_deref()
            .unwrap_or(if overview.view.finished() {
                "finished"
            } else {
                "simulated seat playing"
            }),
        if overview.paused { " · paused" } else { "" }
    ))
    .style(t.base.title)];
    lines.extend(rows.into_iter().map(|r| Line::from(r).style(t.base.text)));
    frame.render_widget(Paragraph::new(lines), top);
    view::draw_in(frame, app, body);
}

/// Copies the host's state into the app that draws it.
fn mirror(app: &mut App, host: &Host) {
    app.view = host.view().clone();
    app.shown = host.shown().clone();
    app.screen = Screen::Session;
    app.busy = usize::from(host.busy());
}

/// Runs a host on this terminal until the experimenter ends it.
pub fn run_host(
    setup: ConsoleSetup,
    resumed: Option<Session>,
    save: Option<&Path>,
    plan: HostPlan,
) -> Result<Ending, ConsoleError> {
    let listening = Listening::bind(&plan.socket, &plan.access)
        .map_err(|e| ConsoleError::Input(e.to_string()))?;
    let watchdog = Watchdog::start().map_err(ConsoleError::Io)?;
    let mut input = TtyInput::open().map_err(ConsoleError::Io)?;
    let mut guard = TerminalGuard::enter().map_err(ConsoleError::Io)?;
    let (mut app, worker) = launch(setup, resumed, save).map_err(ConsoleError::Input)?;
    watchdog.watch(worker.stopper());
    app.mode = Mode::Demo;
    app.hosting = true;
    let options = HostOptions {
        name: plan.name.clone(),
        demo: plan.demo,
        access: plan.access,
        pace_ms: app.pace_ms(),
        log: save.map(record_path),
        max_watchers: plan.max_watchers,
        limits: plan.limits,
    };
    let view = app.view.clone();
    let shown = app.shown.clone();
    let scenario = app.scenario.clone();
    let mut host =
        Host::start(options, listening, worker, scenario, view, shown).map_err(ConsoleError::Io)?;
    host.relay_emd(app.emd_meter.clone());
    host.reveal(plan.reveal);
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
    let result = host_loop(
        &mut guard.terminal,
        &mut app,
        &mut host,
        &mut input,
        &plan.name,
        || watchdog.begun(),
    );
    match &result {
        Ok(Ending::Signal | Ending::HungUp) => watchdog.park(Why::HungUp),
        Err(_) if watchdog.begun() || input.hung_up() => watchdog.park(Why::HungUp),
        _ => {}
    }
    drop(guard);
    host.end("the experimenter ended the session");
    result.map_err(ConsoleError::Io)
}

fn host_loop<B: Backend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    host: &mut Host,
    input: &mut impl Input,
    name: &str,
    stopping: impl Fn() -> bool,
) -> std::io::Result<Ending>
where
    B::Error: std::error::Error + Send + Sync + 'static,
{
    // `x` was pressed: the next seat number frees that seat.
    let mut freeing = false;
    // What the screen was last drawn from: it is drawn again only when that changes, a key
    // or a resize came, or something on it moves (a computation's spinner and progress).
    let mut drawn = None;
    let mut touched = true;
    loop {
        if stopping() {
            return Ok(Ending::Signal);
        }
        let now = (host.generation(), host.roster(), host.paused());
        if touched || freeing || host.busy() || drawn.as_ref() != Some(&now) {
            mirror(app, host);
            if freeing {
                app.shown.flash = Some(Flash::new(
                    &app.view,
                    None,
                    FlashKind::Info,
                    "free which seat? press its number (Esc: cancel)".into(),
                ));
            }
            let overview = host.overview();
            app.paused = overview.paused;
            terminal
                .draw(|f| draw_overview(f, app, &overview, name))
                .map_err(std::io::Error::other)?;
            drawn = Some(now);
            touched = false;
        }
        if app.quit {
            return Ok(Ending::Quit);
        }
        match input.wait(HOST_WAIT)? {
            Polled::Events(events) => {
                touched = true;
                for e in events {
                    let TermEvent::Key(k) = e else {
                        if let TermEvent::Resize(..) = e {
                            terminal.autoresize().map_err(std::io::Error::other)?;
                        }
                        continue;
                    };
                    if app.confirm_quit || app.help {
                        app.handle(Msg::Key(k));
                        app.take_commands();
                        continue;
                    }
                    if freeing {
                        freeing = false;
                        if let Some(seat) = seat_digit(&k) {
                            host.free_seat(seat);
                        }
                        continue;
                    }
                    if free_seat_key(&k) {
                        freeing = true;
                        continue;
                    }
                    match (app.keymap.action(&k), seat_digit(&k)) {
                        (Some(Action::Pause), _) => host.toggle_pause(),
                        (None, Some(seat)) if seat < host.view().seats.len() => {
                            let kind = match host.view().seats[seat].kind {
                                SeatKind::Human => SeatKind::Simulated,
                                SeatKind::Simulated => SeatKind::Human,
                            };
                            host.set_seat_kind(seat, kind);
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
            }
            Polled::Idle => {}
            Polled::HungUp => return Ok(Ending::HungUp),
        }
        if !host.pump(HOST_WAIT) {
            return Ok(Ending::Failed);
        }
    }
}

/// How long the host's loop waits on the terminal, then on the connections, each turn: a
/// key or a message waits at most this long for the other.
const HOST_WAIT: Duration = Duration::from_millis(25);

/// How often a joined terminal with nothing moving on its screen wakes (to count the
/// response time and to notice a resize); it otherwise sleeps until a key or a message.
const IDLE_WAKE: Duration = Duration::from_millis(250);
/// How often it wakes while its screen moves (a spinner).
const BUSY_WAKE: Duration = Duration::from_millis(100);
/// How often the seat picker asks the host which seats are still free.
const PICKER_REFRESH: Duration = Duration::from_secs(1);

/// Lets the participant choose among several free seats on this terminal and takes the
/// one chosen (`take`); `None` if they left without one. The list is asked for again
/// (`roster`) every second (`PICKER_REFRESH`), so seats taken by others leave it; a seat taken
/// between the choice and the attach is said to be so, and the picker goes on.
pub fn run_picker(
    mut picker: SeatPicker,
    options: &AppOptions,
    mut roster: impl FnMut() -> Option<Vec<SeatStatus>>,
    mut take: impl FnMut(&str) -> Result<Joined, JoinError>,
) -> Result<Option<Joined>, ConsoleError> {
    let mut input = TtyInput::open().map_err(ConsoleError::Io)?;
    let mut guard = TerminalGuard::enter().map_err(ConsoleError::Io)?;
    let mut asked = Instant::now();
    loop {
        guard
            .terminal
            .draw(|f| picker.draw(f, &options.theme))
            .map_err(|e| ConsoleError::Io(std::io::Error::other(e)))?;
        let left = PICKER_REFRESH.saturating_sub(asked.elapsed());
        match input.wait(left).map_err(ConsoleError::Io)? {
            Polled::Events(events) => {
                for e in events {
                    if let TermEvent::Key(k) = e {
                        match picker.key(&options.keymap, &k) {
                            Picked::Choosing => {}
                            Picked::Seat(name) => match take(&name) {
                                Ok(joined) => return Ok(Some(joined)),
                                Err(JoinError::Refused(reason)) => {
                                    let now = roster();
                                    asked = Instant::now();
                                    picker.refused(&name, &reason, now.as_deref());
                                }
                                Err(JoinError::Io(m)) => return Err(ConsoleError::Failed(m)),
                            },
                            Picked::Left => return Ok(None),
                        }
                    }
                }
            }
            Polled::Idle => {}
            Polled::HungUp => return Ok(None),
        }
        if asked.elapsed() >= PICKER_REFRESH {
            if let Some(now) = roster() {
                picker.refresh(&now);
            }
            asked = Instant::now();
        }
    }
}

/// Runs this terminal attached to a seat (or watching) until the host ends or the
/// participant leaves. Returns the host's last word. It blocks on the terminal and the
/// host's socket at once (one `poll`), waking only for a key, a message, or every
/// quarter of a second (`IDLE_WAKE`; `BUSY_WAKE` while a spinner turns).
pub fn run_join(mut joined: Joined) -> Result<String, ConsoleError> {
    let mut input = TtyInput::open().map_err(ConsoleError::Io)?;
    let mut guard = TerminalGuard::enter().map_err(ConsoleError::Io)?;
    let mut last = Instant::now();
    let failed = |e: JoinError| ConsoleError::Failed(e.to_string());
    // Whatever arrived while the screen was being opened.
    joined.receive(Duration::ZERO).map_err(failed)?;
    let end = loop {
        guard
            .terminal
            .draw(|f| view::draw(f, &joined.app))
            .map_err(|e| ConsoleError::Io(std::io::Error::other(e)))?;
        if joined.app.quit {
            break "you left the seat; join again to come back".to_string();
        }
        if let Some(message) = joined.ended.clone() {
            break message;
        }
        let wake = if joined.animating() {
            BUSY_WAKE
        } else {
            IDLE_WAKE
        };
        let (polled, socket) = input
            .wait_with(joined.fd(), Some(wake))
            .map_err(ConsoleError::Io)?;
        match polled {
            Polled::Events(events) => {
                for e in events {
                    match e {
                        TermEvent::Key(k) => joined.key(k).map_err(failed)?,
                        TermEvent::Resize(..) => guard
                            .terminal
                            .autoresize()
                            .map_err(|e| ConsoleError::Io(std::io::Error::other(e)))?,
                        _ => {}
                    }
                }
            }
            Polled::Idle => {}
            Polled::HungUp => break "the terminal went away".to_string(),
        }
        if socket {
            joined.receive(Duration::ZERO).map_err(failed)?;
        }
        let ms = last.elapsed().as_millis() as u64;
        if ms > 0 {
            last += Duration::from_millis(ms);
            joined.tick(ms);
        }
    };
    drop(guard);
    if !joined.app.quit || joined.ended.is_none() {
        joined.leave();
    }
    Ok(end)
}
