//! Help: every binding in the key map (in two columns when the screen is short); on a
//! participant's terminal, only the participant's; on the experimenter's overview, only
//! the host's.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Widget};

use super::block;
use crate::tui::app::Audience;
use crate::tui::keymap::{Action, KeyMap};
use crate::tui::theme::Theme;

pub struct Help<'a> {
    pub theme: &'a Theme,
    pub keymap: &'a KeyMap,
    pub audience: Audience,
}

/// What a key does, in a study-mode participant's words where the precise ones are a
/// researcher's.
fn describe(audience: Audience, a: Action) -> &'static str {
    if !audience.plain() {
        return a.describe();
    }
    match a {
        Action::CantTell => "can't tell",
        Action::AboutEqual => "about equal",
        Action::Confirm => "continue",
        Action::MapView => "map: another view",
        Action::Compose => "make your own pair (A − B)",
        _ => a.describe(),
    }
}

impl Widget for Help<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (audience, host) = (self.audience, self.audience == Audience::Host);
        let t = &self.theme.help;
        let mut rows: Vec<Line> = Action::ALL
            .iter()
            .filter(|a| !audience.participant() || a.for_participant())
            .filter(|a| !host || a.for_host())
            .map(|a| {
                let keys: Vec<String> = self.keymap.keys(*a).iter().map(|k| k.name()).collect();
                let what = match a {
                    Action::Quit if host => "end the session (saved; clients are told)",
                    Action::Back if host => "close help / dialog",
                    _ => describe(audience, *a),
                };
                Line::from(vec![
                    Span::styled(format!("{:<11}", keys.join(" ")), t.key),
                    Span::styled(what.to_string(), t.text),
                ])
            })
            .collect();
        if host {
            rows.insert(
                0,
                Line::from(vec![
                    Span::styled(format!("{:<11}", "1 … 9"), t.key),
                    Span::styled("seat n: simulated teacher <-> its person", t.text),
                ]),
            );
            rows.insert(
                1,
                Line::from(vec![
                    Span::styled(format!("{:<11}", "x 1 … 9"), t.key),
                    Span::styled("free seat n (its terminal is let go)", t.text),
                ]),
            );
        } else if audience == Audience::Console {
            rows.push(Line::from(vec![
                Span::styled(format!("{:<11}", "1 … 9"), t.key),
                Span::styled("seat n: person <-> sim", t.text),
            ]));
        }
        Clear.render(area, buf);
        let b = block(self.theme, " Help — keys (Esc closes) ", true);
        let inner = b.inner(area);
        b.render(area, buf);
        if rows.len() <= inner.height as usize || inner.width < 100 {
            let [body] = Layout::horizontal([Constraint::Fill(1)]).areas(inner);
            if rows.len() <= inner.height as usize {
                Paragraph::new(rows).render(body, buf);
                return;
            }
        }
        let half = rows.len().div_ceil(2);
        let right = rows.split_off(half);
        let [l, r] = Layout::horizontal([Constraint::Percentage(50), Constraint::Percentage(50)])
            .areas(inner);
        Paragraph::new(rows).render(l, buf);
        Paragraph::new(right).render(r, buf);
    }
}
