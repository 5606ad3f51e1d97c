//! The panes: each renders itself from the [`super::app::App`] through `impl Widget`.

pub mod banner;
pub mod bars;
pub mod charts;
pub mod handoff;
pub mod help;
pub mod inbox;
pub mod roster;
pub mod setup;
pub mod status;
pub mod too_small;
pub mod turn;

use ratatui::text::Line;
use ratatui::widgets::{Block, BorderType};

use super::theme::Theme;

/// A pane's frame with its title.
pub fn block<'a>(theme: &Theme, title: impl Into<Line<'a>>, focus: bool) -> Block<'a> {
    Block::bordered()
        .border_type(BorderType::Plain)
        .border_style(if focus {
            theme.base.border_focus
        } else {
            theme.base.border
        })
        .title(title.into().style(theme.base.title))
}

/// `text` cut to `width` characters (with an ellipsis when cut).
pub fn fit(text: &str, width: usize) -> String {
    if text.chars().count() <= width {
        text.to_string()
    } else if width == 0 {
        String::new()
    } else {
        let mut s: String = text.chars().take(width - 1).collect();
        s.push('…');
        s
    }
}
