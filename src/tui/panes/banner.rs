//! The top line: scenario, condition, round, whose turn, mode.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use crate::live::worker::SessionView;
use crate::sim::session::SeatKind;
use crate::tui::app::{Audience, Mode};
use crate::tui::theme::Theme;

pub struct Banner<'a> {
    pub theme: &'a Theme,
    pub view: &'a SessionView,
    /// The scenario's name.
    pub scenario: &'a str,
    pub mode: Mode,
    pub audience: Audience,
}

impl Widget for Banner<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let t = &self.theme.banner;
        let v = self.view;
        let round = if v.finished() {
            format!("finished ({} rounds)", v.rounds)
        } else if v.round > v.rounds {
            // The last round played; the end's questions about the learner are up.
            format!("{} rounds · questions", v.rounds)
        } else {
            format!("round {}/{}", v.round, v.rounds)
        };
        let turn = match v.current_seat() {
            Some(s) => {
                let seat = &v.seats[s];
                let kind = match seat.kind {
                    SeatKind::Human => "person",
                    SeatKind::Simulated => "simulated",
                };
                format!(" turn: {} ({kind}) ", seat.name)
            }
            None => " session over ".to_string(),
        };
        // A participant is not told the condition (nor the mode): it is the experiment's.
        let line = if self.audience.plain() {
            Line::from(vec![
                Span::styled(format!(" tomteach · {} · {round} ", self.scenario), t.text),
                Span::styled(turn, if v.finished() { t.finished } else { t.turn }),
            ])
        } else {
            Line::from(vec![
                Span::styled(
                    format!(" tomteach · {} · {} · {round} ", self.scenario, v.condition),
                    t.text,
                ),
                Span::styled(turn, if v.finished() { t.finished } else { t.turn }),
                Span::styled(format!(" {} mode ", self.mode.name()), t.mode),
            ])
        };
        Paragraph::new(line).style(t.text).render(area, buf);
    }
}
