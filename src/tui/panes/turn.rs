//! The main pane: the query or slate of the current step (tabbed with the inbox and the
//! task card). A learner's query and a teacher's candidates are feature-difference bars.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::bars::{BarKind, Bars};
use super::inbox::InboxPane;
use super::map::MapPane;
use super::{block, fit, signed, wrap, Sight};
use crate::core::query::{Origin, ScoredQuery};
use crate::sim::session::{Pending, SeatKind};
use crate::tui::app::{Audience, Compose, MapSettings, Tab, Visible};
use crate::tui::keymap::{Action, KeyMap};

/// The main pane: its tabs, and on the Turn tab the step of the seat whose round it is.
pub struct TurnPane<'a> {
    pub sight: &'a Sight<'a>,
    pub keymap: &'a KeyMap,
    pub tab: Tab,
    /// The Map tab's plane and rotation, and the projector layout's glyphs.
    pub map: MapSettings,
    pub big: bool,
    /// The slate's cursor, and the query being composed.
    pub slate_index: usize,
    pub compose: Option<&'a Compose>,
    pub paused: bool,
    /// A command is in flight.
    pub busy: bool,
    /// The seat this terminal is attached to.
    pub attached: Option<usize>,
    /// The person at the keyboard may answer "about equal".
    pub ties: bool,
}

/// `text` wrapped to `w` as lines of one style.
fn para(text: &str, w: usize, style: ratatui::style::Style) -> Vec<Line<'static>> {
    wrap(text, w)
        .into_iter()
        .map(|l| Line::from(l).style(style))
        .collect()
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

fn names<'a>(p: &TurnPane<'a>) -> Vec<&'a str> {
    p.sight
        .scenario
        .features
        .iter()
        .map(|f| f.name.as_str())
        .collect()
}

impl Widget for TurnPane<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (p, vis) = (&self, self.sight.vis);
        let t = &p.sight.theme;
        let mut title = vec![Span::raw(" ")];
        for (i, tab) in Tab::ALL.iter().enumerate() {
            if i > 0 {
                title.push(Span::styled(" │ ", t.base.border));
            }
            let style = if *tab == p.tab {
                t.query.selected
            } else {
                t.base.dim
            };
            let label = if *tab == Tab::Inbox {
                format!("{} ({})", tab.title(), vis.inbox.len())
            } else {
                tab.title().to_string()
            };
            title.push(Span::styled(label, style));
        }
        title.push(Span::raw(" "));
        let b = block(t, Line::from(title), true);
        let inner = b.inner(area);
        b.render(area, buf);
        match p.tab {
            Tab::Inbox => InboxPane {
                sight: p.sight,
                bordered: false,
            }
            .render(inner, buf),
            Tab::Task => Paragraph::new(task_lines(p, inner))
                .wrap(Wrap { trim: false })
                .render(inner, buf),
            Tab::Map => MapPane {
                sight: p.sight,
                settings: p.map,
                big: p.big,
                bordered: false,
                tag: None,
            }
            .render(inner, buf),
            Tab::Turn => Paragraph::new(turn_lines(p, vis, inner)).render(inner, buf),
        }
    }
}

/// The task card: what the teacher wants, in words and as weights.
pub fn task_lines(p: &TurnPane, area: Rect) -> Vec<Line<'static>> {
    let t = &p.sight.theme;
    let w = area.width as usize;
    let mut lines = para(&p.sight.scenario.description, w, t.base.title);
    lines.extend(para(&p.sight.scenario.task, w, t.base.text));
    lines.push(Line::from(""));
    lines.push(Line::from("What you want, feature by feature:").style(t.base.title));
    let names = names(p);
    let bars = Bars {
        names: names.clone(),
        values: &p.sight.view.target,
        target: None,
        cursor: None,
        kind: BarKind::Target,
    };
    let room = (area.height as usize).saturating_sub(lines.len());
    lines.extend(bars.lines(t, w, room));
    lines
}

fn turn_lines(p: &TurnPane, vis: &Visible, area: Rect) -> Vec<Line<'static>> {
    let t = &p.sight.theme;
    let v = &p.sight.view;
    let w = area.width as usize;
    let h = area.height as usize;
    let names = names(p);
    let mut lines: Vec<Line<'static>> = Vec::new();
    let Some(seat) = v.current_seat() else {
        let last = v.metrics.last();
        lines.push(Line::from("The session is over.").style(t.base.title));
        if let Some(m) = last.filter(|_| vis.reveal.alignment) {
            lines.extend(para(
                &format!(
                    "Final learner alignment {} after {} rounds.",
                    signed(m.alignment, 3),
                    m.round
                ),
                w,
                t.base.text,
            ));
        }
        // A participant may not start a session: only leaving is theirs.
        let next = if p.sight.audience.participant() {
            format!(
                "Thank you for teaching. Press {} to leave.",
                p.keymap.hint(Action::Quit)
            )
        } else {
            format!(
                "Press {} for a new session or {} to quit.",
                p.keymap.hint(Action::Setup),
                p.keymap.hint(Action::Quit)
            )
        };
        lines.extend(para(&next, w, t.base.text));
        return lines;
    };
    let seat_view = &v.seats[seat];
    let human = seat_view.kind == SeatKind::Human;
    let plain = p.sight.audience.plain();
    // A fresh statement for this seat, at the top of its turn.
    if let Some(item) = vis.inbox.first() {
        if item.seat == seat && item.round == v.round && vis.may_see(seat) {
            let text = match (&item.direction, item.reported_before, item.reported_after) {
                (Some(_), _, _) if plain => format!(
                    "✉ The learner told you something it already prefers ({} tab)",
                    Tab::Inbox.title()
                ),
                (None, _, _) if plain => "✉ The learner had nothing new to tell you".into(),
                (Some(_), Some(b), Some(a)) => format!(
                    "✉ A statement for {}: model error {b:.3} → {a:.3} ({} tab)",
                    seat_view.name,
                    Tab::Inbox.title()
                ),
                (Some(_), _, _) => format!(
                    "✉ A statement arrived for {} ({} tab)",
                    seat_view.name,
                    Tab::Inbox.title()
                ),
                (None, _, _) => format!("✉ The learner stayed silent for {}", seat_view.name),
            };
            lines.extend(para(&text, w, t.inbox.fresh));
        }
    }
    // A question about the learner put to this seat (to another screen: its own, or a
    // simulated teacher answering from its model).
    if let Some(probe) = v.probe.as_ref().filter(|p| p.seat == seat) {
        let how = if human { "" } else { " (simulated)" };
        lines.extend(para(
            &format!(
                "{}{how} is answering a question about the learner: {}",
                seat_view.name,
                super::probe::question(probe.kind)
            ),
            w,
            t.base.text,
        ));
        return lines;
    }
    if !human {
        if !vis.step {
            let doing = if v.round > v.rounds {
                format!("The rounds are over: waiting for {}.", seat_view.name)
            } else {
                format!(
                    "{} (simulated) is teaching round {}.",
                    seat_view.name, v.round
                )
            };
            lines.extend(para(&doing, w, t.base.text));
            if p.paused {
                lines.extend(para("Paused by the experimenter.", w, t.base.title));
            }
            lines.extend(para(wait_note(plain), w, t.base.dim));
            return lines;
        }
        // A participant whose seat the experimenter filled is told why it plays itself.
        if p.attached == Some(seat) {
            lines.extend(para(
                "The experimenter has handed your seat to a simulated teacher; it plays \
                 your turns until they hand it back.",
                w,
                t.base.title,
            ));
        }
        let state = if p.paused {
            if p.sight.audience.participant() {
                "paused by the experimenter"
            } else {
                "paused"
            }
        } else if p.busy {
            "thinking"
        } else {
            "about to play"
        };
        lines.extend(para(
            &format!(
                "{} (simulated) — {state}, round {}",
                seat_view.name, v.round
            ),
            w,
            t.base.text,
        ));
    }
    match &v.pending {
        Pending::Answer { query, .. } => {
            if human {
                lines.extend(para(
                    &format!(
                        "Round {} · the learner asks {}: A or B?",
                        v.round, seat_view.name
                    ),
                    w,
                    t.base.title,
                ));
            }
            if vis.reveal.learner_state {
                lines.extend(para(
                    &format!(
                        "The learner is split {:.0}% / {:.0}% on it.",
                        (1.0 - query.removed_mass) * 100.0,
                        query.removed_mass * 100.0
                    ),
                    w,
                    t.query.origin,
                ));
            }
            let values: Vec<f64> = query.direction.iter().copied().collect();
            let room = h.saturating_sub(lines.len() + usize::from(human));
            lines.extend(
                Bars {
                    names: names.clone(),
                    values: &values,
                    target: Some(&v.target),
                    cursor: None,
                    kind: BarKind::Difference,
                }
                .lines(t, w, room),
            );
            if human {
                lines.extend(answer_hint(p, w, false));
            }
        }
        Pending::Teach { slate, .. } => {
            if let Some(c) = p.compose {
                lines.extend(para(
                    &format!("{}: compose your own query (A − B)", seat_view.name),
                    w,
                    t.base.title,
                ));
                let value = c
                    .predicted
                    .map_or("…".to_string(), |p| format!("{:.0}%", p * 100.0));
                let removes = if plain {
                    format!(
                        "If you prefer A, this rules out {value} of what you think the \
                         learner may believe."
                    )
                } else {
                    format!("If you prefer A, it removes {value} of your model.")
                };
                lines.extend(para(&removes, w, t.query.origin));
                let room = h.saturating_sub(lines.len() + 2);
                lines.extend(
                    Bars {
                        names: names.clone(),
                        values: &c.values,
                        target: Some(&v.target),
                        cursor: Some(c.feature),
                        kind: BarKind::Difference,
                    }
                    .lines(t, w, room),
                );
                lines.extend(answer_hint(p, w, true));
                return lines;
            }
            if human {
                lines.extend(para(
                    &format!(
                        "Round {} · {}: pick a query, say which side you prefer",
                        v.round, seat_view.name
                    ),
                    w,
                    t.base.title,
                ));
            }
            let list_rows = (h / 4).clamp(2, 6).min(slate.len());
            let sel = if human { p.slate_index } else { 0 };
            let start = sel.saturating_sub(list_rows.saturating_sub(1));
            for (i, q) in slate.iter().enumerate().skip(start).take(list_rows) {
                lines.push(slate_line(p, i, q, i == sel, w));
            }
            if let Some(q) = slate.get(sel) {
                let values: Vec<f64> = q.direction.iter().copied().collect();
                let room = h.saturating_sub(lines.len() + usize::from(human));
                lines.extend(
                    Bars {
                        names: names.clone(),
                        values: &values,
                        target: Some(&v.target),
                        cursor: None,
                        kind: BarKind::Difference,
                    }
                    .lines(t, w, room),
                );
            }
            if human {
                lines.extend(answer_hint(p, w, false));
            }
        }
        Pending::Hidden { .. } => {
            // After the last round another seat still has its questions to answer.
            let doing = if v.round > v.rounds {
                format!("The rounds are over: waiting for {}.", seat_view.name)
            } else {
                format!("{} is teaching round {}.", seat_view.name, v.round)
            };
            lines.extend(para(&doing, w, t.base.text));
            lines.extend(para(wait_note(plain), w, t.base.dim));
        }
        Pending::Finished => {}
    }
    lines
}

/// What a seat waiting for its turn is told in study mode.
fn wait_note(plain: bool) -> &'static str {
    if plain {
        "You see only your own turns and what the learner tells you. Wait for yours."
    } else {
        "Study mode: you see only your own turns and the statements sent to you. Wait for yours."
    }
}

fn slate_line(p: &TurnPane, i: usize, q: &ScoredQuery, selected: bool, w: usize) -> Line<'static> {
    let t = &p.sight.theme.query;
    // The candidate's source is kept whole: "of your model" goes first when space is short.
    let text = |of: &str| {
        format!(
            "{}#{:<2} removes {:>3.0}%{of} · {}",
            if selected { "▸" } else { " " },
            i + 1,
            q.removed_mass * 100.0,
            origin_name(q.origin)
        )
    };
    // A participant is shown how much a candidate rules out, not where it came from.
    if p.sight.audience.plain() {
        let text = |of: &str| {
            format!(
                "{}#{:<2} rules out {:>3.0}%{of}",
                if selected { "▸" } else { " " },
                i + 1,
                q.removed_mass * 100.0
            )
        };
        let long = text(" of what it may believe");
        let text = if long.chars().count() <= w {
            long
        } else {
            text("")
        };
        return Line::from(fit(&text, w)).style(if selected { t.selected } else { t.label });
    }
    let long = text(" of your model");
    let text = if long.chars().count() <= w {
        long
    } else {
        text("")
    };
    Line::from(fit(&text, w)).style(if selected { t.selected } else { t.label })
}

/// The answer keys; in compose mode also how to move and leave (wrapped to `w`).
fn answer_hint(p: &TurnPane, w: usize, compose: bool) -> Vec<Line<'static>> {
    // The experimenter's overview shows the person's step, not keys that do nothing there.
    if p.sight.audience == Audience::Host {
        return Vec::new();
    }
    let t = &p.sight.theme.status;
    let k = |x: Action| p.keymap.hint(x);
    let mut items = vec![
        (k(Action::PreferA), "prefer A"),
        (k(Action::PreferB), "prefer B"),
    ];
    if p.ties {
        items.push((k(Action::AboutEqual), "about equal"));
    }
    if compose {
        items.extend([
            ("↑↓".to_string(), "feature"),
            ("←→".to_string(), "±0.1"),
            (k(Action::Back), "back to the slate"),
        ]);
    } else {
        items.push((k(Action::CantTell), "can't tell"));
    }
    let mut out = Vec::new();
    let mut spans: Vec<Span<'static>> = Vec::new();
    let mut used = 0;
    for (key, what) in items {
        let len = key.chars().count() + what.chars().count() + 3;
        if used > 0 && used + len > w {
            out.push(Line::from(std::mem::take(&mut spans)));
            used = 0;
        }
        spans.push(Span::styled(key, t.key));
        spans.push(Span::styled(format!(" {what}  "), t.text));
        used += len;
    }
    out.push(Line::from(spans));
    out
}
