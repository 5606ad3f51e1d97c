//! The top line: scenario, condition, round, whose turn, mode.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use crate::sim::session::SeatKind;
use crate::tui::app::App;

pub struct Banner<'a>(pub &'a App);

impl Widget for Banner<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let app = self.0;
        let t = &app.theme.banner;
        let v = &app.view;
        let round = if v.finished() {
            format!("finished ({} rounds)", v.rounds)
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
        let line = if super::participant_words(app) {
            Line::from(vec![
                Span::styled(
                    format!(" tomteach · {} · {round} ", app.scenario.name),
                    t.text,
                ),
                Span::styled(turn, if v.finished() { t.finished } else { t.turn }),
            ])
        } else {
            Line::from(vec![
                Span::styled(
                    format!(
                        " tomteach · {} · {} · {round} ",
                        app.scenario.name, v.condition
                    ),
                    t.text,
                ),
                Span::styled(turn, if v.finished() { t.finished } else { t.turn }),
                Span::styled(format!(" {} mode ", app.mode.name()), t.mode),
            ])
        };
        Paragraph::new(line).style(t.text).render(area, buf);
    }
}
