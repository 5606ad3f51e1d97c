//! The hand-off screen: names the next teacher and shows their task card.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Clear, Paragraph, Widget, Wrap};

use super::block;
use crate::tui::app::App;
use crate::tui::keymap::Action;

pub struct Handoff<'a> {
    pub app: &'a App,
    pub seat: usize,
}

impl Widget for Handoff<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let app = self.app;
        let t = &app.theme;
        let v = &app.view;
        let name = v.seats.get(self.seat).map_or("?", |s| s.name.as_str());
        let waiting = app
            .inbox
            .iter()
            .filter(|i| i.seat == self.seat && i.round == v.round)
            .count();
        let [_, mid, _] = Layout::horizontal([
            Constraint::Fill(1),
            Constraint::Max(72),
            Constraint::Fill(1),
        ])
        .areas(area);
        Clear.render(area, buf);
        let b = block(t, " Hand-off ", true);
        let inner = b.inner(mid);
        b.render(mid, buf);
        let mut lines = vec![
            Line::from(""),
            Line::from(format!("Round {} of {}", v.round, v.rounds)).style(t.help.text),
            Line::from(format!("Next teacher: {name} (seat {})", self.seat + 1))
                .style(t.help.heading),
            Line::from(""),
            Line::from(format!(
                "{} rounds in this turn; {} statement(s) waiting in your inbox.",
                v.turns_per_seat, waiting
            ))
            .style(t.help.text),
            Line::from(""),
            Line::from("Task card").style(t.help.heading),
            Line::from(app.scenario.task.clone()).style(t.help.text),
            Line::from(""),
        ];
        lines.push(
            Line::from(format!(
                "Press {} to start your turn.",
                app.keymap.hint(Action::Confirm)
            ))
            .style(t.status.key),
        );
        Paragraph::new(lines)
            .wrap(Wrap { trim: true })
            .render(inner, buf);
    }
}
