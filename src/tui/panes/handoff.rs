//! The hand-off screen: names the next teacher and shows their task card.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::Line;
use ratatui::widgets::{Clear, Paragraph, Widget, Wrap};

use super::{block, Sight};
use crate::tui::app::Mode;
use crate::tui::keymap::{Action, KeyMap};

pub struct Handoff<'a> {
    pub sight: &'a Sight<'a>,
    pub keymap: &'a KeyMap,
    pub mode: Mode,
    /// The seat the card is addressed to.
    pub seat: usize,
    /// The first round of that seat's next turn.
    pub next_round: Option<usize>,
}

impl Widget for Handoff<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (sight, vis) = (self.sight, self.sight.vis);
        let (t, v) = (sight.theme, sight.view);
        let name = v.seats.get(self.seat).map_or("?", |s| s.name.as_str());
        // Statements sent to this seat at the start of its current turn.
        let turn_start = v.turn_order().turn_start(v.round);
        let sent = vis
            .inbox
            .iter()
            .filter(|i| i.seat == self.seat && i.round >= turn_start && i.direction.is_some())
            .count();
        let up = v.current_seat() == Some(self.seat);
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
        let when = match (up, self.next_round) {
            (true, _) | (false, None) => format!("Round {} of {}", v.round, v.rounds),
            (false, Some(r)) => format!(
                "Round {} of {}: simulated seats play until your turn at round {r}",
                v.round, v.rounds
            ),
        };
        let turn = if v.rounds_per_turn == 1 {
            "1 round a turn".to_string()
        } else {
            format!("{} rounds a turn", v.rounds_per_turn)
        };
        let inbox = match (v.condition.statements().is_some(), up, sent) {
            (false, _, _) | (true, false, _) => String::new(),
            (true, true, 0) => "; the learner sent you no statement this turn".into(),
            (true, true, 1) => "; 1 statement from the learner in your inbox".into(),
            (true, true, n) => format!("; {n} statements from the learner in your inbox"),
        };
        let mut lines = vec![
            Line::from(""),
            Line::from(when).style(t.help.text),
            Line::from(format!("Next teacher: {name} (seat {})", self.seat + 1))
                .style(t.help.heading),
            Line::from(""),
            Line::from(format!("{turn}{inbox}.")).style(t.help.text),
            Line::from(""),
        ];
        if self.mode == Mode::Study {
            let note = if sight.audience.plain() {
                "You see only your own turns and what the learner tells you."
            } else {
                "Study mode: you see only your own turns and the statements sent to you."
            };
            lines.push(Line::from(note).style(t.help.text));
            lines.push(Line::from(""));
        }
        lines.extend([
            Line::from("Task card").style(t.help.heading),
            Line::from(sight.scenario.task.clone()).style(t.help.text),
            Line::from(""),
        ]);
        lines.push(
            Line::from(format!(
                "Press {} to start your turn.",
                self.keymap.hint(Action::Confirm)
            ))
            .style(t.status.key),
        );
        Paragraph::new(lines)
            .wrap(Wrap { trim: true })
            .render(inner, buf);
    }
}
