//! Demo mode's "what just happened" line (two or three lines, as the words need): the last
//! step in words.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use crate::tui::app::Audience;
use crate::tui::keymap::{Action, KeyMap};
use crate::tui::theme::Theme;

pub struct Narration<'a> {
    pub theme: &'a Theme,
    pub keymap: &'a KeyMap,
    /// The last step in words, once there is one.
    pub said: Option<&'a str>,
    pub audience: Audience,
}

/// The prefix of the narration.
const SAID: &str = "What just happened: ";

/// The lines `text` takes wrapped at word boundaries to `width` columns (as
/// `Wrap { trim: true }` wraps it; a word longer than the width is cut across lines).
pub fn wrapped_lines(text: &str, width: usize) -> usize {
    let width = width.max(1);
    let (mut lines, mut used) = (1, 0);
    for word in text.split_whitespace() {
        let n = word.chars().count();
        let need = if used == 0 { n } else { used + 1 + n };
        if need <= width {
            used = need;
        } else if used == 0 {
            lines += (n - 1) / width;
            used = (n - 1) % width + 1;
        } else {
            lines += 1 + (n.max(1) - 1) / width;
            used = (n - 1) % width + 1;
        }
    }
    lines
}

impl Narration<'_> {
    /// The rows the narration needs at `width`: two, or three when the words need them.
    pub fn rows(&self, width: u16) -> u16 {
        let text = format!("{SAID}{}", self.said());
        wrapped_lines(&text, usize::from(width)).clamp(2, 3) as u16
    }

    fn said(&self) -> String {
        let k = |a: Action| self.keymap.hint(a);
        self.said.map(str::to_string).unwrap_or_else(|| {
            if self.audience.participant() {
                return "the session plays on; the experimenter runs it".into();
            }
            format!(
                "the demo plays on its own: {} pauses, {} steps, {} changes the condition, {} restarts with a new seed",
                k(Action::Pause),
                k(Action::Step),
                k(Action::NextCondition),
                k(Action::NewSeed)
            )
        })
    }
}

impl Widget for Narration<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let t = self.theme;
        let said = self.said();
        Paragraph::new(Line::from(vec![
            Span::styled(SAID, t.base.title),
            Span::styled(said, t.base.text),
        ]))
        .wrap(Wrap { trim: true })
        .render(area, buf);
    }
}
