//! Shown instead of garbage when the terminal is below the minimum size.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Paragraph, Widget, Wrap};

use crate::tui::theme::Theme;

/// The smallest terminal the console draws in (80×24 over SSH fits).
pub const MIN_WIDTH: u16 = 60;
pub const MIN_HEIGHT: u16 = 20;

pub struct TooSmall<'a> {
    pub theme: &'a Theme,
    /// The terminal's size, as the message names it (the host's overview draws the console
    /// below its seat lines, so its terminal needs more rows than the console's area).
    pub terminal: (u16, u16),
    /// The smallest terminal that fits.
    pub needs: (u16, u16),
}

impl Widget for TooSmall<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let t = &self.theme.help;
        let text = vec![
            Line::from("Terminal too small").style(t.heading),
            Line::from(format!(
                "{}×{}; tomteach needs at least {}×{}.",
                self.terminal.0, self.terminal.1, self.needs.0, self.needs.1
            ))
            .style(t.text),
            Line::from("Enlarge the window, or press q to quit.").style(t.text),
        ];
        Paragraph::new(text)
            .wrap(Wrap { trim: true })
            .render(area, buf);
    }
}
