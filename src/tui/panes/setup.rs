//! The setup screen: scenario, condition, seats.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use super::block;
use crate::sim::session::SeatKind;
use crate::tui::setup::SetupForm;
use crate::tui::theme::Theme;

pub struct SetupPane<'a> {
    pub theme: &'a Theme,
    pub form: &'a SetupForm,
}

impl Widget for SetupPane<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let t = self.theme;
        let f = self.form;
        let row = |i: usize, label: &str, value: String| {
            let sel = f.row == i;
            Line::from(vec![
                Span::styled(if sel { "▸ " } else { "  " }, t.query.selected),
                Span::styled(format!("{label:<12}"), t.help.text),
                Span::styled(
                    format!("◀ {value} ▶"),
                    if sel { t.query.selected } else { t.base.text },
                ),
            ])
        };
        let sc = &f.scenarios[f.scenario];
        let mut lines = vec![
            Line::from("New session").style(t.help.heading),
            Line::from(""),
            row(
                0,
                "Scenario",
                format!("{} ({} features)", sc.name, sc.dim()),
            ),
            row(1, "Condition", f.condition.name().to_string()),
            row(2, "Seats", f.seats.len().to_string()),
        ];
        for (i, (kind, name)) in f.seats.iter().enumerate() {
            let k = match kind {
                SeatKind::Human => "person",
                SeatKind::Simulated => "simulated",
            };
            let cursor = if f.row == 3 + i { "_" } else { "" };
            lines.push(row(
                3 + i,
                &format!("Seat {}", i + 1),
                format!("{k:<9} {name}{cursor}"),
            ));
        }
        lines.push(Line::from(""));
        let start = f.start_row();
        lines.push(Line::from(Span::styled(
            format!(
                "{}[ Start ]  (Enter starts from any row; type to rename a seat)",
                if f.row == start { "▸ " } else { "  " }
            ),
            if f.row == start {
                t.query.selected
            } else {
                t.status.key
            },
        )));
        Paragraph::new(lines)
            .block(block(t, " Setup ", true))
            .render(area, buf);
    }
}
