//! Feature-difference bars: one row per named feature, `A − B` drawn left (B has more) or
//! right (A has more) of a centre rule, with the signed value printed, so sign and size
//! read without colour.

use ratatui::style::Style;
use ratatui::text::{Line, Span};

use super::fit;
use crate::tui::theme::Theme;

/// What the bars stand for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BarKind {
    /// A query's feature differences `A − B`.
    Difference,
    /// The target weights: how much the teacher wants each feature.
    Target,
}

/// What to draw.
pub struct Bars<'a> {
    pub kind: BarKind,
    pub names: Vec<&'a str>,
    pub values: &'a [f64],
    /// The seat's target weights, printed beside each row ("want").
    pub target: Option<&'a [f64]>,
    /// A highlighted row (the feature being composed).
    pub cursor: Option<usize>,
}

const VALUE_W: usize = 6;
const WANT_W: usize = 6;

impl Bars<'_> {
    /// The header and rows for `width` × at most `rows` lines. When the rows do not fit,
    /// the largest differences are kept, largest first (in feature order while composing,
    /// so that the cursor's row stays put), and a last line counts the rest and says how to
    /// see them.
    pub fn lines(&self, theme: &Theme, width: usize, rows: usize) -> Vec<Line<'static>> {
        let t = &theme.query;
        let n = self.values.len();
        let label_w = self
            .names
            .iter()
            .map(|s| s.chars().count())
            .max()
            .unwrap_or(2)
            .clamp(2, 16);
        // The target column whenever the bars keep at least 4 cells a side.
        let want = self.target.is_some() && width >= label_w + 2 + VALUE_W + WANT_W + 8;
        let fixed = label_w + 1 + 1 + 1 + VALUE_W + if want { WANT_W } else { 0 };
        let half = width.saturating_sub(fixed) / 2;
        if rows < 2 || half < 2 {
            return vec![Line::from("(no room for the bars)").style(theme.base.dim)];
        }
        let mut shown: Vec<usize> = (0..n).collect();
        let mut hidden = 0;
        if n + 1 > rows {
            let keep = rows.saturating_sub(2).max(1);
            shown.sort_by(|&a, &b| self.values[b].abs().total_cmp(&self.values[a].abs()));
            shown.truncate(keep);
            if let Some(c) = self.cursor {
                if !shown.contains(&c) {
                    shown.pop();
                    shown.push(c);
                }
            }
            if self.cursor.is_some() {
                shown.sort_unstable();
            }
            hidden = n - shown.len();
        }
        let scale = shown
            .iter()
            .map(|&i| self.values[i].abs())
            .fold(0.0_f64, f64::max)
            .max(1e-12);
        let mut out = Vec::with_capacity(shown.len() + 2);
        let (left, right, value) = match (self.kind, half >= 8) {
            (BarKind::Difference, true) => ("◀ B more", "A more ▶", "A−B"),
            (BarKind::Difference, false) => ("◀ B", "A ▶", "A−B"),
            (BarKind::Target, true) => ("◀ less", "more ▶", "want"),
            (BarKind::Target, false) => ("◀ −", "+ ▶", "want"),
        };
        let mut header = vec![
            Span::raw(" ".repeat(label_w + 1)),
            Span::styled(format!("{:>half$}", fit(left, half)), t.negative),
            Span::styled("┃", t.axis),
            Span::styled(format!("{:<half$}", fit(right, half)), t.positive),
            Span::styled(format!("{value:>VALUE_W$}"), t.value),
        ];
        if want {
            header.push(Span::styled(format!("{:>WANT_W$}", "want"), t.target));
        }
        out.push(Line::from(header));
        for &i in &shown {
            let v = self.values[i];
            let cells = ((v.abs() / scale) * half as f64).round() as usize;
            let cells = if v.abs() >= 0.005 { cells.max(1) } else { 0 }.min(half);
            let (left, right) = if v < 0.0 {
                (
                    format!("{}{}", " ".repeat(half - cells), "▓".repeat(cells)),
                    " ".repeat(half),
                )
            } else {
                (
                    " ".repeat(half),
                    format!("{}{}", "█".repeat(cells), " ".repeat(half - cells)),
                )
            };
            let label_style: Style = if self.cursor == Some(i) {
                t.selected
            } else {
                t.label
            };
            let marker = if self.cursor == Some(i) { "▸" } else { " " };
            let mut spans = vec![
                Span::styled(
                    format!("{:<label_w$}", fit(self.names[i], label_w)),
                    label_style,
                ),
                Span::styled(marker.to_string(), t.selected),
                Span::styled(left, t.negative),
                Span::styled("┃", t.axis),
                Span::styled(right, t.positive),
                Span::styled(format!("{:>VALUE_W$}", super::signed(v, 2)), t.value),
            ];
            if want {
                let w = self.target.map_or(0.0, |t| t[i]);
                spans.push(Span::styled(
                    format!("{:>WANT_W$}", super::signed(w, 2)),
                    t.target,
                ));
            }
            out.push(Line::from(spans));
        }
        if hidden > 0 {
            let said = if self.cursor.is_some() {
                vec![
                    format!("  … {hidden} smaller of {n} differences not shown (↑↓ reaches each)"),
                    format!("… {hidden} of {n} hidden; ↑↓ reaches each"),
                ]
            } else {
                vec![
                    format!("  … {hidden} smaller of {n} differences not shown (largest first; a taller window shows all)"),
                    format!("  … {hidden} smaller of {n} not shown; a taller window shows all"),
                    format!("… {hidden} of {n} hidden; a taller window shows all"),
                    format!("… {hidden} of {n} hidden (taller: all)"),
                ]
            };
            let fits = said.iter().find(|l| l.chars().count() <= width);
            let line = fits.unwrap_or(&said[said.len() - 1]);
            out.push(Line::from(fit(line, width)).style(theme.base.dim));
        }
        out
    }
}

/// The `k` largest differences as text: "+0.52 plate centred, −0.40 clutter".
pub fn top_features(names: &[&str], values: &[f64], k: usize) -> String {
    let mut idx: Vec<usize> = (0..values.len()).collect();
    idx.sort_by(|&a, &b| values[b].abs().total_cmp(&values[a].abs()));
    idx.truncate(k);
    idx.iter()
        .map(|&i| {
            format!(
                "{} {}",
                super::signed(values[i], 2),
                names.get(i).copied().unwrap_or("?")
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}
