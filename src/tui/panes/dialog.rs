//! Pop-ups over the screen: the quit question and the notice that the session stopped.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Widget, Wrap};

use super::block;
use crate::tui::theme::Theme;

/// A `w × h` box centred in `area` (clipped to it).
fn centred(area: Rect, w: u16, h: u16) -> Rect {
    let (w, h) = (w.min(area.width), h.min(area.height));
    Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    }
}

/// Clears `popup`, frames it with `title` and fills it with `lines`, wrapped.
fn render_popup(theme: &Theme, title: &str, lines: Vec<Line>, popup: Rect, buf: &mut Buffer) {
    Clear.render(popup, buf);
    let b = block(theme, title.to_string(), true);
    let inner = b.inner(popup);
    b.render(popup, buf);
    Paragraph::new(lines)
        .wrap(Wrap { trim: true })
        .render(inner, buf);
}

/// "Quit?": asked when `q` is pressed mid-session; a participant (`joined`) is told they
/// can come back, the experimenter where the session was saved.
pub struct ConfirmQuit<'a>(pub &'a Theme, pub bool);

impl Widget for ConfirmQuit<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let t = &self.0.help;
        let after = match self.1 {
            true => "You can come back: run the same join command again; your place is kept.",
            false => "On exit the console prints where it was saved and how to resume it.",
        };
        let lines = vec![
            Line::from("Quit this session?").style(t.heading),
            Line::from(after).style(t.text),
            Line::from(""),
            Line::from(vec![
                Span::styled("y", t.key),
                Span::styled(" quit   ", t.text),
                Span::styled("any other key", t.key),
                Span::styled(" back to the session", t.text),
            ]),
        ];
        render_popup(self.0, " Quit? ", lines, centred(area, 60, 7), buf);
    }
}

/// The session cannot go on: the message, and how to leave.
pub struct Stopped<'a> {
    pub theme: &'a Theme,
    pub message: &'a str,
}

impl Widget for Stopped<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let style = self.theme.status.error;
        let lines = vec![
            Line::from(self.message.to_string()).style(style),
            Line::from(""),
            Line::from("Everything up to the last completed step is in the autosave.").style(style),
            Line::from("Press any key to leave (the console exits with status 1).").style(style),
        ];
        let popup = centred(area, area.width.saturating_sub(4).min(76), 9);
        render_popup(self.theme, " The session stopped ", lines, popup, buf);
    }
}
