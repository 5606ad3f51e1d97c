//! `tomteach demo --compare A,B`: two sessions on the same seed, target and prior, side by
//! side — a line of narration each, both belief maps, both alignment curves on one chart and
//! both model errors (each round, the teachers' mean model error) on another. The
//! first session is drawn in braille, the second in dots, so the curves read without colour.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph, Widget, Wrap};

use super::dialog::{ConfirmQuit, Stopped};
use super::map::MapPane;
use super::narration::wrapped_lines;
use super::Sight;
use super::{block, fit};
use crate::tui::app::App;

pub struct Compare<'a>(pub [&'a App; 2]);

/// The teachers' mean model error each round (the team's model error).
fn team_error(app: &App) -> Vec<(f64, f64)> {
    app.view()
        .metrics
        .iter()
        .filter_map(|m| {
            let e: Vec<f64> = m.model_emd.iter().flatten().copied().collect();
            (!e.is_empty()).then(|| (m.round as f64, e.iter().sum::<f64>() / e.len() as f64))
        })
        .collect()
}

fn marker(i: usize) -> Marker {
    if i == 0 {
        Marker::Braille
    } else {
        Marker::Dot
    }
}

impl Widget for Compare<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let apps = self.0;
        let t = &apps[0].ui().theme;
        let big = apps[0].ui().big;
        let w = area.width as usize;
        let said: Vec<(String, String)> = apps
            .iter()
            .map(|a| {
                let said = a.ui().narration.as_deref().unwrap_or("starting…");
                (format!("{}: ", a.view().condition), said.to_string())
            })
            .collect();
        // Each narration gets the lines its words need (up to three, one on a projector),
        // taken from the charts rather than cut.
        let needed: u16 = said
            .iter()
            .map(|(who, what)| {
                let lines = wrapped_lines(&format!("{who}{what}"), w);
                lines.clamp(1, if big { 1 } else { 3 }) as u16
            })
            .sum();
        let narration_h = needed.max(if big { 2 } else { 4 });
        let charts_h = (area.height * if big { 30 } else { 38 } / 100)
            .max(8)
            .saturating_sub(narration_h.saturating_sub(4))
            .max(7);
        let [top, narration, maps, charts, keys] = Layout::vertical([
            Constraint::Length(1),
            Constraint::Length(narration_h),
            Constraint::Fill(1),
            Constraint::Length(charts_h),
            Constraint::Length(1),
        ])
        .areas(area);
        let v = &apps[0].view();
        let round = |a: &App| {
            if a.view().finished() {
                "finished".to_string()
            } else {
                format!("round {}/{}", a.view().round, a.view().rounds)
            }
        };
        // The two sessions mostly keep step: their round is said once, unless they differ
        // (then briefly, each beside its condition: `mean 3/24 · tom2 2/24`).
        let progress = match (round(apps[0]), round(apps[1])) {
            (a, b) if a == b => a,
            _ => {
                let brief = |a: &App| {
                    let at = if a.view().finished() {
                        "finished".to_string()
                    } else {
                        format!("{}/{}", a.view().round, a.view().rounds)
                    };
                    format!("{} {at}", a.view().condition)
                };
                format!("{} · {}", brief(apps[0]), brief(apps[1]))
            }
        };
        let banner = format!(
            " tomteach demo · {} · {} vs {} · seed {} · {progress} ",
            apps[0].scenario().name,
            v.condition,
            apps[1].view().condition,
            apps[0].config().seed,
        );
        Paragraph::new(fit(&banner, w))
            .style(t.banner.text)
            .render(top, buf);
        let lines: Vec<Line> = said
            .into_iter()
            .map(|(who, what)| {
                Line::from(vec![
                    Span::styled(who, t.base.title),
                    Span::styled(what, t.base.text),
                ])
            })
            .collect();
        Paragraph::new(lines)
            .wrap(Wrap { trim: true })
            .render(narration, buf);
        let halves: [Rect; 2] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
                .areas(maps);
        for (a, half) in apps.iter().zip(halves) {
            let vis = a.visible();
            MapPane {
                sight: &Sight::of(a, &vis),
                settings: a.ui().map,
                big: a.ui().big,
                bordered: true,
                tag: Some(a.view().condition.name()),
            }
            .render(half, buf);
        }
        let [align, emd]: [Rect; 2] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
                .areas(charts);
        let alignment: Vec<Vec<(f64, f64)>> = apps
            .iter()
            .map(|a| {
                a.view()
                    .metrics
                    .iter()
                    .map(|m| (m.round as f64, m.alignment))
                    .collect()
            })
            .collect();
        let errors: Vec<Vec<(f64, f64)>> = apps.iter().map(|a| team_error(a)).collect();
        let now = |d: &[(f64, f64)]| d.last().map_or("—".to_string(), |p| format!("{:.3}", p.1));
        let names: Vec<&str> = apps.iter().map(|a| a.view().condition.name()).collect();
        // The title names both curves' latest values; in a narrow chart its words shorten
        // rather than the values being cut.
        let title = |what: [&str; 2], d: &[Vec<(f64, f64)>], width: u16| {
            let values = format!(
                "⣿ {} {}  • {} {}",
                names[0],
                now(&d[0]),
                names[1],
                now(&d[1])
            );
            let room = usize::from(width.saturating_sub(2));
            let long = format!(" {}  {values} ", what[0]);
            if long.chars().count() <= room {
                return long;
            }
            let short = format!(" {} {values} ", what[1]);
            if short.chars().count() <= room {
                return short;
            }
            fit(&format!(" {values} "), room)
        };
        let max_err = errors
            .iter()
            .flatten()
            .map(|p| p.1)
            .fold(0.05_f64, f64::max);
        for (area, data, what, bounds, labels) in [
            (
                align,
                &alignment,
                ["Alignment x̄·x*", "x̄·x*"],
                [-1.0, 1.0],
                vec!["-1".to_string(), "1".to_string()],
            ),
            (
                emd,
                &errors,
                ["Model error (teachers' mean)", "EMD"],
                [0.0, max_err],
                vec!["0".to_string(), format!("{max_err:.2}")],
            ),
        ] {
            if area.height < 5 {
                Paragraph::new(title(what, data, area.width))
                    .block(block(t, "", false))
                    .render(area, buf);
                continue;
            }
            let sets = (0..2)
                .map(|i| {
                    Dataset::default()
                        .marker(marker(i))
                        .graph_type(GraphType::Line)
                        .style(t.seat(i))
                        .data(&data[i])
                })
                .collect();
            Chart::new(sets)
                .block(block(t, title(what, data, area.width), false))
                .x_axis(
                    Axis::default()
                        .bounds([0.0, v.rounds as f64])
                        .labels(vec![Line::from("0"), Line::from(v.rounds.to_string())])
                        .style(t.chart.axis),
                )
                .y_axis(
                    Axis::default()
                        .bounds(bounds)
                        .labels(labels.into_iter().map(Line::from).collect::<Vec<_>>())
                        .style(t.chart.axis),
                )
                .hidden_legend_constraints((Constraint::Length(0), Constraint::Length(0)))
                .render(area, buf);
        }
        let km = &apps[0].ui().keymap;
        let hints = format!(
            " {} pause  {} step  +/- pace  {} map view  {} new seed  {} quit ",
            km.hint(crate::tui::keymap::Action::Pause),
            km.hint(crate::tui::keymap::Action::Step),
            km.hint(crate::tui::keymap::Action::MapView),
            km.hint(crate::tui::keymap::Action::NewSeed),
            km.hint(crate::tui::keymap::Action::Quit),
        );
        let paused = if apps[0].ui().paused { "PAUSED " } else { "" };
        Paragraph::new(Line::from(vec![
            Span::styled(paused, t.status.paused),
            Span::styled(fit(&hints, w.saturating_sub(paused.len())), t.status.text),
        ]))
        .render(keys, buf);
        // Keys go to both sessions, so the first one's overlays stand for both.
        if apps[0].ui().help {
            crate::tui::view::help(apps[0]).render(area, buf);
        }
        if apps[0].ui().confirm_quit {
            ConfirmQuit(&apps[0].ui().theme, false).render(area, buf);
        }
        for app in apps {
            if let Some(message) = app.failure() {
                let theme = &app.ui().theme;
                Stopped { theme, message }.render(area, buf);
            }
        }
    }
}
