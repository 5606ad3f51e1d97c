//! The main pane: the query or slate of the current step (tabbed with the inbox and the
//! task card). A learner's query and a teacher's candidates are feature-difference bars.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::bars::Bars;
use super::inbox::InboxPane;
use super::{block, fit};
use crate::core::query::{Origin, ScoredQuery};
use crate::sim::session::{Pending, SeatKind};
use crate::tui::app::{App, Tab};
use crate::tui::keymap::Action;

pub struct TurnPane<'a> {
    pub app: &'a App,
    pub tabbed: bool,
}

pub fn origin_name(o: Origin) -> &'static str {
    match o {
        Origin::Random => "random",
        Origin::ParticlePair => "particle pair",
        Origin::Eigenvector => "eigenvector floor",
        Origin::Counterfactual => "counterfactual",
        Origin::Composed => "composed",
    }
}

fn names(app: &App) -> Vec<&str> {
    app.scenario
        .features
        .iter()
        .map(|f| f.name.as_str())
        .collect()
}

impl Widget for TurnPane<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let app = self.app;
        let t = &app.theme;
        let mut title = vec![Span::raw(" ")];
        for (i, tab) in Tab::ALL.iter().enumerate() {
            if i > 0 {
                title.push(Span::styled(" │ ", t.base.border));
            }
            let style = if *tab == app.tab {
                t.query.selected
            } else {
                t.base.dim
            };
            let label = if *tab == Tab::Inbox {
                format!("{} ({})", tab.title(), app.visible_inbox().len())
            } else {
                tab.title().to_string()
            };
            title.push(Span::styled(label, style));
        }
        title.push(Span::raw(" "));
        let b = block(t, Line::from(title), true);
        let inner = b.inner(area);
        b.render(area, buf);
        match app.tab {
            Tab::Inbox => InboxPane {
                app,
                bordered: false,
            }
            .render(inner, buf),
            Tab::Task => Paragraph::new(task_lines(app, inner))
                .wrap(Wrap { trim: false })
                .render(inner, buf),
            Tab::Turn => Paragraph::new(turn_lines(app, inner)).render(inner, buf),
        }
    }
}

/// The task card: what the teacher wants, in words and as weights.
pub fn task_lines(app: &App, area: Rect) -> Vec<Line<'static>> {
    let t = &app.theme;
    let mut lines = vec![
        Line::from(app.scenario.description.clone()).style(t.base.title),
        Line::from(app.scenario.task.clone()).style(t.base.text),
        Line::from(""),
        Line::from("Your target weights:").style(t.base.title),
    ];
    let names = names(app);
    let bars = Bars {
        names: names.clone(),
        values: &app.view.target,
        target: None,
        cursor: None,
    };
    lines.extend(bars.lines(
        t,
        area.width as usize,
        (area.height as usize).saturating_sub(5),
    ));
    lines
}

fn turn_lines(app: &App, area: Rect) -> Vec<Line<'static>> {
    let t = &app.theme;
    let v = &app.view;
    let w = area.width as usize;
    let h = area.height as usize;
    let names = names(app);
    let mut lines: Vec<Line<'static>> = Vec::new();
    let Some(seat) = v.current_seat() else {
        let last = v.metrics.last();
        lines.push(Line::from("The session is over.").style(t.base.title));
        if let Some(m) = last {
            lines.push(Line::from(format!(
                "Final learner alignment {:+.3} after {} rounds.",
                m.alignment, m.round
            )));
        }
        lines.push(Line::from(format!(
            "Press {} for a new session or {} to quit.",
            app.keymap.hint(Action::Setup),
            app.keymap.hint(Action::Quit)
        )));
        return lines;
    };
    let seat_view = &v.seats[seat];
    let human = seat_view.kind == SeatKind::Human;
    // A fresh statement for this seat, at the top of its turn.
    if let Some(item) = app.inbox.last() {
        if item.seat == seat && item.round == v.round && app.viewer().is_none_or(|s| s == seat) {
            let delta = item
                .emd_after
                .zip(item.emd_before)
                .map_or(0.0, |(a, b)| a - b);
            let text = match item.direction {
                Some(_) => format!(
                    "✉ A statement arrived for {} (model error {delta:+.3}) — see {}",
                    seat_view.name,
                    Tab::Inbox.title()
                ),
                None => format!("✉ The learner stayed silent for {}", seat_view.name),
            };
            lines.push(Line::from(fit(&text, w)).style(t.inbox.fresh));
        }
    }
    if !human {
        if app.viewer().is_some() {
            lines.push(Line::from(format!(
                "{} (simulated) is teaching round {}.",
                seat_view.name, v.round
            )));
            lines.push(
                Line::from("Study mode: you see only your own turns. Wait for yours.")
                    .style(t.base.dim),
            );
            return lines;
        }
        let state = if app.busy > 0 {
            "thinking"
        } else if app.paused {
            "paused"
        } else {
            "about to play"
        };
        lines.push(Line::from(format!(
            "{} (simulated) — {state}, round {}",
            seat_view.name, v.round
        )));
    }
    match &v.pending {
        Pending::Answer { query, .. } => {
            if human {
                lines.push(
                    Line::from(format!(
                        "Round {} · the learner asks {}: A or B?",
                        v.round, seat_view.name
                    ))
                    .style(t.base.title),
                );
            }
            lines.push(
                Line::from(format!(
                    "A − B per feature. The learner is split {:.0}% / {:.0}% on it.",
                    (1.0 - query.removed_mass) * 100.0,
                    query.removed_mass * 100.0
                ))
                .style(t.query.origin),
            );
            let values: Vec<f64> = query.direction.iter().copied().collect();
            let room = h.saturating_sub(lines.len() + 1);
            lines.extend(
                Bars {
                    names: names.clone(),
                    values: &values,
                    target: Some(&v.target),
                    cursor: None,
                }
                .lines(t, w, room),
            );
            if human {
                lines.push(answer_hint(app, "A", "B"));
            }
        }
        Pending::Teach { slate, .. } => {
            if let Some(c) = &app.compose {
                lines.push(
                    Line::from(format!(
                        "{}: compose your own query (A − B)",
                        seat_view.name
                    ))
                    .style(t.base.title),
                );
                let value = c
                    .predicted
                    .map_or("…".to_string(), |p| format!("{:.0}%", p * 100.0));
                lines.push(
                    Line::from(format!(
                        "Teaching value: removes {value} of your model if you prefer A"
                    ))
                    .style(t.query.origin),
                );
                let room = h.saturating_sub(lines.len() + 1);
                lines.extend(
                    Bars {
                        names: names.clone(),
                        values: &c.values,
                        target: Some(&v.target),
                        cursor: Some(c.feature),
                    }
                    .lines(t, w, room),
                );
                lines.push(answer_hint(app, "A", "B"));
                return lines;
            }
            if human {
                lines.push(
                    Line::from(format!(
                        "Round {} · {}: pick a query, say which side you prefer",
                        v.round, seat_view.name
                    ))
                    .style(t.base.title),
                );
            }
            let list_rows = (h / 4).clamp(2, 6).min(slate.len());
            let sel = if human { app.slate_index } else { 0 };
            let start = sel.saturating_sub(list_rows.saturating_sub(1));
            for (i, q) in slate.iter().enumerate().skip(start).take(list_rows) {
                lines.push(slate_line(app, i, q, i == sel, w));
            }
            if let Some(q) = slate.get(sel) {
                let values: Vec<f64> = q.direction.iter().copied().collect();
                let room = h.saturating_sub(lines.len() + 1);
                lines.extend(
                    Bars {
                        names: names.clone(),
                        values: &values,
                        target: Some(&v.target),
                        cursor: None,
                    }
                    .lines(t, w, room),
                );
            }
            if human {
                lines.push(answer_hint(app, "A", "B"));
            }
        }
        Pending::Finished => {}
    }
    lines
}

fn slate_line(app: &App, i: usize, q: &ScoredQuery, selected: bool, w: usize) -> Line<'static> {
    let t = &app.theme.query;
    let text = format!(
        "{}#{:<2} removes {:>3.0}% of your model · {}",
        if selected { "▸" } else { " " },
        i + 1,
        q.removed_mass * 100.0,
        origin_name(q.origin)
    );
    Line::from(fit(&text, w)).style(if selected { t.selected } else { t.label })
}

fn answer_hint(app: &App, a: &str, b: &str) -> Line<'static> {
    let t = &app.theme.status;
    let k = |x: Action| app.keymap.hint(x);
    Line::from(vec![
        Span::styled(k(Action::PreferA), t.key),
        Span::styled(format!(" prefer {a}   "), t.text),
        Span::styled(k(Action::PreferB), t.key),
        Span::styled(format!(" prefer {b}   "), t.text),
        Span::styled(k(Action::CantTell), t.key),
        Span::styled(" can't tell", t.text),
    ])
}
