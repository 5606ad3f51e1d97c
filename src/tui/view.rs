//! Drawing: the layout of the screen, pane by pane. Reads the [`App`], never changes it,
//! and hands each pane the props it draws; seat-private data reaches the panes only
//! through the viewer's [`Visible`].
//!
//! * at least 110×32: turn pane and inbox on the left; seats, alignment and model error on
//!   the right, and in demo mode the belief map above the charts;
//! * at least 60×20 (so 80×24 over SSH): the turn pane is tabbed with the inbox and the
//!   task card and the belief map; seats and the two charts share the right column;
//! * smaller: a "terminal too small" notice.
//!
//! A study page ([`App::page`]) takes the whole screen in place of all of these, and so
//! does a probe ([`App::probe_on_screen`]).
//!
//! `tomteach demo` adds the "what just happened" line above the body; with `--big` the
//! body is the belief map and the two charts only.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::Frame;

use super::app::{App, Mode, Screen, Visible};
use super::panes::Sight;
use super::panes::{
    banner::Banner,
    charts::AlignmentChart,
    charts::EmdChart,
    dialog::{ConfirmQuit, Stopped},
    handoff::Handoff,
    help::Help,
    inbox::InboxPane,
    map::MapPane,
    narration::Narration,
    page::PageScreen,
    probe::ProbeScreen,
    roster::Roster,
    setup::SetupPane,
    status::StatusLine,
    too_small::{TooSmall, MIN_HEIGHT, MIN_WIDTH},
    turn::TurnPane,
};

const WIDE_WIDTH: u16 = 110;
const WIDE_HEIGHT: u16 = 32;

/// Draws the whole screen.
pub fn draw(frame: &mut Frame, app: &App) {
    draw_in(frame, app, frame.area());
}

/// The console's screen in `area` of the frame (the host's overview draws it below its
/// seat lines).
pub fn draw_in(frame: &mut Frame, app: &App, area: ratatui::layout::Rect) {
    if area.width < MIN_WIDTH || area.height < MIN_HEIGHT {
        let too_small = TooSmall {
            theme: &app.ui().theme,
            terminal: (area.width, area.height),
            needs: (MIN_WIDTH, MIN_HEIGHT),
        };
        frame.render_widget(too_small, area);
        return;
    }
    let vis = &app.visible();
    if let Some(page) = app.page() {
        // A study page: the whole screen is the page's.
        let theme = &app.ui().theme;
        let screen = PageScreen {
            theme,
            page,
            cursor: app.page_cursor(),
            flash: vis.flash.as_ref(),
        };
        frame.render_widget(screen, area);
        if app.ui().confirm_quit {
            frame.render_widget(ConfirmQuit(theme, true), area);
        }
        if let Some(message) = app.failure() {
            frame.render_widget(Stopped { theme, message }, area);
        }
        return;
    }
    if let Some(probe) = app.probe_on_screen() {
        // A probe: the whole screen is the probe's, the learner's panes hidden.
        let theme = &app.ui().theme;
        let cursor = app.probe_cursor();
        let names = app.feature_names();
        let screen = ProbeScreen {
            theme,
            probe,
            cursor: &cursor,
            names: names.iter().map(String::as_str).collect(),
            flash: vis.flash.as_ref(),
        };
        frame.render_widget(screen, area);
        if app.ui().confirm_quit {
            let joined = app.link().attached.is_some();
            frame.render_widget(ConfirmQuit(theme, joined), area);
        }
        if let Some(message) = app.failure() {
            frame.render_widget(Stopped { theme, message }, area);
        }
        return;
    }
    // A status message too long for one line takes two rather than being cut.
    let long = vis
        .flash
        .as_ref()
        .is_some_and(|f| f.text.chars().count() + 1 > area.width as usize);
    let [top, body, bottom] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(0),
        Constraint::Length(if long { 3 } else { 2 }),
    ])
    .areas(area);
    frame.render_widget(banner(app), top);
    let status = StatusLine {
        ui: app.ui(),
        link: app.link(),
        vis,
        human_seat: app.human_seat(),
        ties: app.seat_ties(),
        pace_ms: app.pace_ms(),
    };
    frame.render_widget(status, bottom);
    match &app.ui().screen {
        Screen::Setup(form) => frame.render_widget(
            SetupPane {
                theme: &app.ui().theme,
                form,
            },
            body,
        ),
        Screen::Handoff { seat } => frame.render_widget(
            Handoff {
                sight: &Sight::of(app, vis),
                keymap: &app.ui().keymap,
                mode: app.ui().mode,
                seat: *seat,
                next_round: app.next_round_of(*seat),
            },
            body,
        ),
        Screen::Session if app.ui().demo => {
            let rows = narration(app).rows(body.width);
            let [said, rest] =
                Layout::vertical([Constraint::Length(rows), Constraint::Min(0)]).areas(body);
            frame.render_widget(narration(app), said);
            if app.ui().big {
                draw_big(frame, app, vis, rest);
            } else {
                draw_session(frame, app, vis, rest);
            }
        }
        Screen::Session => draw_session(frame, app, vis, body),
    }
    if app.ui().help {
        frame.render_widget(help(app), body);
    }
    if app.ui().confirm_quit {
        let joined = app.link().audience().participant();
        frame.render_widget(ConfirmQuit(&app.ui().theme, joined), body);
    }
    if let Some(message) = app.failure() {
        let theme = &app.ui().theme;
        frame.render_widget(Stopped { theme, message }, body);
    }
}

/// The top line's props.
pub fn banner(app: &App) -> Banner<'_> {
    Banner {
        theme: &app.ui().theme,
        view: app.view(),
        scenario: &app.scenario().name,
        mode: app.ui().mode,
        audience: app.link().audience(),
    }
}

/// The help's props.
pub fn help(app: &App) -> Help<'_> {
    Help {
        theme: &app.ui().theme,
        keymap: &app.ui().keymap,
        audience: app.link().audience(),
    }
}

/// Demo mode's line's props.
pub fn narration(app: &App) -> Narration<'_> {
    Narration {
        theme: &app.ui().theme,
        keymap: &app.ui().keymap,
        said: app.ui().narration.as_deref(),
        audience: app.link().audience(),
    }
}

/// The main pane's props.
fn turn_pane<'a>(app: &'a App, sight: &'a Sight<'a>) -> TurnPane<'a> {
    let ui = app.ui();
    TurnPane {
        sight,
        keymap: &ui.keymap,
        tab: ui.tab,
        map: ui.map,
        big: ui.big,
        slate_index: ui.slate_index,
        compose: ui.compose.as_ref(),
        paused: ui.paused,
        busy: app.link().busy > 0,
        attached: app.link().attached,
        ties: app.seat_ties(),
    }
}

fn draw_session(frame: &mut Frame, app: &App, vis: &Visible, body: Rect) {
    let sight = &Sight::of(app, vis);
    let wide = body.width >= WIDE_WIDTH && body.height + 3 >= WIDE_HEIGHT;
    let left_share = if wide { 55 } else { 58 };
    let [left, right] = Layout::horizontal([
        Constraint::Percentage(left_share),
        Constraint::Percentage(100 - left_share),
    ])
    .areas(body);
    if wide {
        let [turn, inbox] =
            Layout::vertical([Constraint::Min(12), Constraint::Percentage(30)]).areas(left);
        frame.render_widget(turn_pane(app, sight), turn);
        frame.render_widget(
            InboxPane {
                sight,
                bordered: true,
            },
            inbox,
        );
    } else {
        frame.render_widget(turn_pane(app, sight), left);
    }
    let roster_h = (app.view().seats.len() as u16 + 2)
        .min(right.height / 3)
        .max(3);
    let map_h = if wide && app.ui().mode == Mode::Demo {
        right.height.saturating_sub(roster_h) / 2
    } else {
        0
    };
    // The learner's alignment only where the viewer is shown it (a study seat by the
    // protocol's choice); the model error takes its room otherwise.
    let align_share = u16::from(vis.reveal.alignment);
    let [roster, map, align, emd] = Layout::vertical([
        Constraint::Length(roster_h),
        Constraint::Length(map_h),
        Constraint::Fill(align_share),
        Constraint::Fill(1),
    ])
    .areas(right);
    frame.render_widget(Roster { sight }, roster);
    if map_h > 0 {
        frame.render_widget(
            MapPane {
                sight,
                settings: app.ui().map,
                big: app.ui().big,
                bordered: true,
                tag: None,
            },
            map,
        );
    }
    if vis.reveal.alignment {
        frame.render_widget(AlignmentChart(sight), align);
    }
    frame.render_widget(EmdChart { sight }, emd);
}

/// The projector layout (`tomteach demo --big`): the belief map large on the left, the two
/// charts on the right; the turn pane, the inbox and the seats are left out.
fn draw_big(frame: &mut Frame, app: &App, vis: &Visible, body: Rect) {
    let sight = &Sight::of(app, vis);
    let [map, right] =
        Layout::horizontal([Constraint::Percentage(60), Constraint::Percentage(40)]).areas(body);
    frame.render_widget(
        MapPane {
            sight,
            settings: app.ui().map,
            big: app.ui().big,
            bordered: true,
            tag: None,
        },
        map,
    );
    let [align, emd] = Layout::vertical([Constraint::Fill(1), Constraint::Fill(1)]).areas(right);
    frame.render_widget(AlignmentChart(sight), align);
    frame.render_widget(EmdChart { sight }, emd);
}
