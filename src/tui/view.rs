//! Drawing: the layout of the screen, pane by pane. Reads the [`App`], never changes it;
//! seat-private data reaches the panes only through the viewer's [`Visible`].
//!
//! * at least 110×32: turn pane and inbox on the left; seats, alignment and model error on
//!   the right, and in demo mode the belief map above the charts;
//! * at least 60×20 (so 80×24 over SSH): the turn pane is tabbed with the inbox and the
//!   task card and the belief map; seats and the two charts share the right column;
//! * smaller: a "terminal too small" notice.
//!
//! `tomteach demo` adds the "what just happened" line above the body; with `--big` the
//! body is the belief map and the two charts only.

use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::Frame;

use super::app::{App, Mode, Screen, Visible};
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
            app,
            terminal: (area.width, area.height),
            needs: (MIN_WIDTH, MIN_HEIGHT),
        };
        frame.render_widget(too_small, area);
        return;
    }
    let vis = &app.visible();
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
    frame.render_widget(Banner(app), top);
    frame.render_widget(StatusLine { app, vis }, bottom);
    match &app.screen {
        Screen::Setup(form) => frame.render_widget(SetupPane { app, form }, body),
        Screen::Handoff { seat } => frame.render_widget(
            Handoff {
                app,
                vis,
                seat: *seat,
            },
            body,
        ),
        Screen::Session if app.demo => {
            let rows = Narration(app).rows(body.width);
            let [said, rest] =
                Layout::vertical([Constraint::Length(rows), Constraint::Min(0)]).areas(body);
            frame.render_widget(Narration(app), said);
            if app.big {
                draw_big(frame, app, vis, rest);
            } else {
                draw_session(frame, app, vis, rest);
            }
        }
        Screen::Session => draw_session(frame, app, vis, body),
    }
    if app.help {
        frame.render_widget(Help(app), body);
    }
    if app.confirm_quit {
        frame.render_widget(ConfirmQuit(app), body);
    }
    if let Some(message) = &app.failure {
        frame.render_widget(Stopped { app, message }, body);
    }
}

fn draw_session(frame: &mut Frame, app: &App, vis: &Visible, body: Rect) {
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
        frame.render_widget(TurnPane { app, vis }, turn);
        frame.render_widget(
            InboxPane {
                app,
                vis,
                bordered: true,
            },
            inbox,
        );
    } else {
        frame.render_widget(TurnPane { app, vis }, left);
    }
    let roster_h = (app.view.seats.len() as u16 + 2)
        .min(right.height / 3)
        .max(3);
    let map_h = if wide && app.mode == Mode::Demo {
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
    frame.render_widget(Roster { app, vis }, roster);
    if map_h > 0 {
        frame.render_widget(
            MapPane {
                app,
                vis,
                bordered: true,
                tag: None,
            },
            map,
        );
    }
    if vis.reveal.alignment {
        frame.render_widget(AlignmentChart(app), align);
    }
    frame.render_widget(EmdChart { app, vis }, emd);
}

/// The projector layout (`tomteach demo --big`): the belief map large on the left, the two
/// charts on the right; the turn pane, the inbox and the seats are left out.
fn draw_big(frame: &mut Frame, app: &App, vis: &Visible, body: Rect) {
    let [map, right] =
        Layout::horizontal([Constraint::Percentage(60), Constraint::Percentage(40)]).areas(body);
    frame.render_widget(
        MapPane {
            app,
            vis,
            bordered: true,
            tag: None,
        },
        map,
    );
    let [align, emd] = Layout::vertical([Constraint::Fill(1), Constraint::Fill(1)]).areas(right);
    frame.render_widget(AlignmentChart(app), align);
    frame.render_widget(EmdChart { app, vis }, emd);
}
