//! The host's and a participant's terminals: `tomteach host` runs the session, its
//! autosave and event log as the console does and shows the experimenter's overview (every
//! seat, who is attached, whose turn it is and whom the session waits for, all panes);
//! `tomteach join` shows one seat's view from the host.
//!
//! Overview keys: `1`–`9` fill a seat with a simulated teacher or take it back, `p`
//! pauses the simulated seats, `q` ends the session (saved; clients are told). A signal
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
use super::join::{Joined, Picked, SeatPicker};
use super::keymap::{seat_digit, Action};
use super::options::AppOptions;
use super::panes::too_small::{TooSmall, MIN_HEIGHT, MIN_WIDTH};
use super::terminal::{Input, Polled, TerminalGuard, TtyInput, Watchdog, Why};
use super::{launch, view, ConsoleError, Ending};
use crate::live::access::Access;
use crate::live::host::{ended_message, Host, HostOptions, Overview};
use crate::live::protocol::SeatStatus;
use crate::live::protocol::ToClient;
use crate::live::record::record_path;
use crate::live::record::{now_ms, Record};
use crate::live::socket::Listening;
use crate::sim::session::{SeatKind, Session};

/// How a host is opened.
#[derive(Debug, Clone)]
pub struct HostPlan {
    pub name: String,
    pub socket: std::path::PathBuf,
    pub access: Access,
    pub demo: bool,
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
    };
    let view = app.view.clone();
    let shown = app.shown.clone();
    let scenario = app.scenario.clone();
    let mut host =
        Host::start(options, listening, worker, scenario, view, shown).map_err(ConsoleError::Io)?;
    host.relay_emd(app.emd_meter.clone());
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
    loop {
        if stopping() {
            return Ok(Ending::Signal);
        }
        mirror(app, host);
        let overview = host.overview();
        app.paused = overview.paused;
        terminal
            .draw(|f| draw_overview(f, app, &overview, name))
            .map_err(std::io::Error::other)?;
        if app.quit {
            return Ok(Ending::Quit);
        }
        match input.wait(Duration::from_millis(10))? {
            Polled::Events(events) => {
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
        if !host.pump(Duration::from_millis(5)) {
            return Ok(Ending::Failed);
        }
    }
}

/// Lets the participant choose among several free seats on this terminal: the seat's
/// name, or `None` if they left without one.
pub fn run_picker(
    mut picker: SeatPicker,
    options: &AppOptions,
) -> Result<Option<String>, ConsoleError> {
    let mut input = TtyInput::open().map_err(ConsoleError::Io)?;
    let mut guard = TerminalGuard::enter().map_err(ConsoleError::Io)?;
    loop {
        guard
            .terminal
            .draw(|f| picker.draw(f, &options.theme))
            .map_err(|e| ConsoleError::Io(std::io::Error::other(e)))?;
        match input
            .wait(Duration::from_millis(100))
            .map_err(ConsoleError::Io)?
        {
            Polled::Events(events) => {
                for e in events {
                    if let TermEvent::Key(k) = e {
                        match picker.key(&options.keymap, &k) {
                            Picked::Choosing => {}
                            Picked::Seat(name) => return Ok(Some(name)),
                            Picked::Left => return Ok(None),
                        }
                    }
                }
            }
            Polled::Idle => {}
            Polled::HungUp => return Ok(None),
        }
    }
}

/// Runs this terminal attached to a seat until the host ends or the participant leaves.
/// Returns the host's last word.
pub fn run_join(mut joined: Joined) -> Result<String, ConsoleError> {
    let mut input = TtyInput::open().map_err(ConsoleError::Io)?;
    let mut guard = TerminalGuard::enter().map_err(ConsoleError::Io)?;
    let mut last = Instant::now();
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
        match input
            .wait(Duration::from_millis(10))
            .map_err(ConsoleError::Io)?
        {
            Polled::Events(events) => {
                for e in events {
                    match e {
                        TermEvent::Key(k) => joined
                            .key(k)
                            .map_err(|e| ConsoleError::Failed(e.to_string()))?,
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
        joined
            .receive(Duration::from_millis(5))
            .map_err(|e| ConsoleError::Failed(e.to_string()))?;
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
