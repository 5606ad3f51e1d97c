//! The seats: who plays each (person or simulated), whose turn it is, each model's error.
//! The swatch beside each name is the seat's line in the model-error chart.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::{block, fit, Sight};
use crate::sim::session::SeatKind;

pub struct Roster<'a> {
    pub sight: &'a Sight<'a>,
}

impl Widget for Roster<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (sight, vis) = (self.sight, self.sight.vis);
        let t = &sight.theme;
        let v = &sight.view;
        let current = v.current_seat();
        let plain = sight.audience.plain();
        let inner_w = area.width.saturating_sub(2) as usize;
        let lines: Vec<Line> = v
            .seats
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let is_current = current == Some(i);
                let kind = match (s.kind, s.rationality) {
                    (SeatKind::Human, Some(b)) if !plain => format!("person β{b}"),
                    (SeatKind::Human, _) => "person".to_string(),
                    (SeatKind::Simulated, _) => "simulated".to_string(),
                };
                let has_model = sight.modelled(i);
                let emd = match vis.model_emd.get(i).copied().flatten() {
                    Some(e) => format!("{e:.3}"),
                    None if has_model => "·".into(),
                    None => "—".into(),
                };
                let name_w = inner_w.saturating_sub(3 + 2 + 13 + 6).max(4);
                let style = if is_current {
                    t.roster.current
                } else if s.kind == SeatKind::Human {
                    t.roster.human
                } else {
                    t.roster.simulated
                };
                Line::from(vec![
                    Span::styled(if is_current { "▶" } else { " " }, style),
                    Span::styled(format!("{}", i + 1), style),
                    Span::styled(" ■", t.seat(i)),
                    Span::styled(format!(" {:<name_w$}", fit(&s.name, name_w)), style),
                    Span::styled(format!(" {:<12}", fit(&kind, 12)), style),
                    Span::styled(format!("{emd:>6}"), t.roster.emd),
                ])
            })
            .collect();
        // Switching seats is the experimenter's (and the console's), not a participant's.
        let title = if sight.audience.participant() {
            " Seats "
        } else {
            " Seats  (n: switch seat n) "
        };
        Paragraph::new(lines)
            .block(block(t, title, false))
            .render(area, buf);
    }
}
