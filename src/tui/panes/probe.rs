//! A probe on its person's screen ([`crate::tui::app::App::probe_on_screen`]), full-screen
//! in place of every pane (the learner's alignment, its map and the model errors are
//! hidden while it is up), in the participant's words: what does the learner think
//! matters, in which order, and which would it choose.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::bars::{BarKind, Bars};
use super::page::full_screen;
use super::{fit, signed, wrap};
use crate::sim::probe::{Probe, ProbeKind};
use crate::sim::session::Flash;
use crate::tui::app::ProbeCursor;
use crate::tui::theme::Theme;

/// The probe screen's props.
pub struct ProbeScreen<'a> {
    pub theme: &'a Theme,
    pub probe: &'a Probe,
    pub cursor: &'a ProbeCursor,
    /// The scenario's feature names, in its order.
    pub names: Vec<&'a str>,
    pub flash: Option<&'a Flash>,
}

/// What a probe asks, in the participant's words.
pub fn question(kind: ProbeKind) -> &'static str {
    match kind {
        ProbeKind::Weights => {
            "What does the learner think matters, and which way? For each feature, show \
             how much the learner now thinks it counts: right if more of it is better, \
             left if less of it is better."
        }
        ProbeKind::Ranking => {
            "Which features does the learner think matter most? Put them in order, the \
             one it thinks matters most first."
        }
        ProbeKind::Prediction => {
            "Which of these two would the learner choose now? For each pair, choose A or B \
             and say how sure you are."
        }
    }
}

impl ProbeScreen<'_> {
    fn keys(&self) -> Vec<(&'static str, &'static str)> {
        match self.probe.kind {
            ProbeKind::Weights => vec![
                ("↑↓", "feature"),
                ("← →", "less / more"),
                ("Enter", "hand in"),
            ],
            ProbeKind::Ranking => vec![
                ("1–9 or →", "next in order"),
                ("←", "take back"),
                ("Enter", "hand in"),
            ],
            ProbeKind::Prediction => vec![
                ("↑↓", "pair"),
                ("a b", "choose"),
                ("← →", "how sure"),
                ("Enter", "hand in"),
            ],
        }
    }

    /// A slider per feature, from −1 (left) to +1 (right), the value printed.
    fn weights(&self, width: usize) -> Vec<Line<'static>> {
        let t = self.theme;
        let label_w = self.label_width();
        let half = (width.saturating_sub(label_w + 2 + 7) / 2).clamp(2, 20);
        let mut out = vec![Line::from(vec![
            Span::raw(" ".repeat(label_w + 2)),
            Span::styled(format!("{:>half$}", fit("◀ less", half)), t.query.negative),
            Span::styled("┃", t.query.axis),
            Span::styled(format!("{:<half$}", fit("more ▶", half)), t.query.positive),
        ])];
        for (i, name) in self.names.iter().enumerate() {
            let v = self.cursor.weights.get(i).copied().unwrap_or(0.0);
            let at = ((v * half as f64).round() as i64).clamp(-(half as i64), half as i64);
            let cell = |k: i64| {
                if k == at {
                    "●"
                } else if k == 0 {
                    "┃"
                } else {
                    "─"
                }
            };
            let track: String = (-(half as i64)..=half as i64).map(cell).collect();
            let on = self.cursor.focus == i;
            let style = if on { t.query.selected } else { t.query.label };
            out.push(Line::from(vec![
                Span::styled(format!("{:<label_w$}", fit(name, label_w)), style),
                Span::styled(if on { " ▸" } else { "  " }, t.query.selected),
                Span::styled(track, t.query.axis),
                Span::styled(format!(" {:>5}", signed(v, 1)), t.query.value),
            ]));
        }
        out
    }

    /// Every feature with its digit and its place in the order so far, and the order.
    fn ranking(&self, width: usize) -> Vec<Line<'static>> {
        let t = self.theme;
        let label_w = self.label_width();
        let mut out = Vec::new();
        for (i, name) in self.names.iter().enumerate() {
            let place = (self.cursor.order.iter()).position(|&f| f == i);
            let on = self.cursor.focus == i;
            let style = if on { t.query.selected } else { t.query.label };
            let digit = if i < 9 {
                format!("{} ", i + 1)
            } else {
                "  ".to_string()
            };
            let placed = place.map_or(String::new(), |p| format!("  {}", ordinal(p + 1)));
            out.push(Line::from(vec![
                Span::styled(if on { "▸ " } else { "  " }, t.query.selected),
                Span::styled(digit, t.base.dim),
                Span::styled(format!("{:<label_w$}", fit(name, label_w)), style),
                Span::styled(placed, t.query.value),
            ]));
        }
        out.push(Line::from(""));
        let order: Vec<&str> = self.cursor.order.iter().map(|&f| self.names[f]).collect();
        let said = if order.is_empty() {
            "Your order: none yet.".to_string()
        } else {
            format!("Your order, most first: {}.", order.join(", "))
        };
        out.extend(
            wrap(&said, width)
                .into_iter()
                .map(|l| Line::from(l).style(t.base.text)),
        );
        out
    }

    /// The pair with the focus as feature differences, its choice and confidence.
    fn prediction(&self, width: usize, rows: usize) -> Vec<Line<'static>> {
        let t = self.theme;
        let c = self.cursor;
        let n = self.probe.pairs.len();
        let focus = c.focus.min(n.saturating_sub(1));
        let Some(pair) = self.probe.pairs.get(focus) else {
            return Vec::new();
        };
        let mut marks: Vec<Span> = Vec::new();
        for (i, (choice, _)) in c.choices.iter().enumerate() {
            let mark = if choice.is_some() { "●" } else { "○" };
            let style = if i == focus {
                t.query.selected
            } else {
                t.base.text
            };
            marks.push(Span::styled(format!("{mark} "), style));
        }
        let title = format!("Pair {} of {n}", focus + 1);
        let gap = width.saturating_sub(title.chars().count() + 2 * n);
        let mut top = vec![
            Span::styled(title, t.help.heading),
            Span::raw(" ".repeat(gap)),
        ];
        top.extend(marks);
        let mut out = vec![Line::from(top)];
        let bars = Bars {
            kind: BarKind::Difference,
            names: self.names.clone(),
            values: pair,
            target: None,
            cursor: None,
        };
        out.extend(bars.lines(t, width, rows.saturating_sub(4).max(2)));
        let (choice, confidence) = c.choices.get(focus).copied().unwrap_or((None, 50));
        let option = |label: &'static str, on: bool| {
            let style = if on { t.query.selected } else { t.base.text };
            Span::styled(format!("{} {label}   ", if on { "●" } else { "○" }), style)
        };
        let mut line = vec![
            option("A", choice == Some(true)),
            option("B", choice == Some(false)),
        ];
        line.push(match choice {
            Some(_) => Span::styled(format!("how sure: {confidence} %"), t.query.value),
            None => Span::styled("choose A or B", t.base.dim),
        });
        out.push(Line::from(""));
        out.push(Line::from(line));
        out
    }

    fn label_width(&self) -> usize {
        (self.names.iter().map(|n| n.chars().count()).max())
            .unwrap_or(2)
            .clamp(2, 18)
    }
}

/// "1st", "2nd", "3rd", "4th", …
fn ordinal(n: usize) -> String {
    let suffix = match (n % 10, n % 100) {
        (1, 11) | (2, 12) | (3, 13) => "th",
        (1, _) => "st",
        (2, _) => "nd",
        (3, _) => "rd",
        _ => "th",
    };
    format!("{n}{suffix}")
}

impl Widget for ProbeScreen<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let t = self.theme;
        let keys: Vec<(String, &str)> = (self.keys().into_iter().chain([("q", "quit")]))
            .map(|(k, w)| (k.to_string(), w))
            .collect();
        let title = "A question about the learner";
        let content = full_screen(t, title, self.flash, &keys, area, buf);
        let w = content.width as usize;
        let mut lines: Vec<Line> = wrap(question(self.probe.kind), w)
            .into_iter()
            .map(|l| Line::from(l).style(t.help.heading))
            .collect();
        lines.push(Line::from(""));
        let room = (content.height as usize).saturating_sub(lines.len() + 3);
        lines.extend(match self.probe.kind {
            ProbeKind::Weights => self.weights(w),
            ProbeKind::Ranking => self.ranking(w),
            ProbeKind::Prediction => self.prediction(w, room),
        });
        lines.push(Line::from(""));
        let note = if self.cursor.sent {
            "One moment…"
        } else {
            "The learner's screens are hidden while you answer."
        };
        lines.push(Line::from(note).style(t.base.dim));
        Paragraph::new(lines).render(content, buf);
    }
}
