//! The panes: each renders itself from the [`super::app::App`] through `impl Widget`.

pub mod banner;
pub mod bars;
pub mod charts;
pub mod compare;
pub mod dialog;
pub mod handoff;
pub mod help;
pub mod inbox;
pub mod map;
pub mod narration;
pub mod roster;
pub mod setup;
pub mod status;
pub mod too_small;
pub mod turn;

use ratatui::text::Line;
use ratatui::widgets::{Block, BorderType};

use super::app::App;
use super::theme::Theme;

/// Whether this screen is a study-mode participant's (`tomteach join` to a `--clients
/// study` host): it then speaks the participant's language — what the learner prefers,
/// how far off their picture of it is — rather than the researcher's (model error, EMD,
/// `x̄·x*`, query origins, `β`), and shows none of the experimenter's controls. The
/// experimenter's, the console's and a demo client's screens keep the precise terms.
pub fn participant_words(app: &App) -> bool {
    app.participant && app.attached.is_some()
}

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

/// `x` with a sign and `decimals` decimals, never `-0.000`: a value that rounds to zero
/// prints as `+0.000`.
pub fn signed(x: f64, decimals: usize) -> String {
    let s = format!("{x:+.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        format!("+{}", &s[1..])
    } else {
        s
    }
}

/// `text` broken into lines of at most `width` characters at spaces (a word longer than
/// the width is cut with an ellipsis).
pub fn wrap(text: &str, width: usize) -> Vec<String> {
    let width = width.max(1);
    let mut out = Vec::new();
    let mut line = String::new();
    for word in text.split(' ') {
        let (lw, ww) = (line.chars().count(), word.chars().count());
        if lw > 0 && lw + 1 + ww > width {
            out.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() || out.is_empty() {
        out.push(line);
    }
    out.into_iter().map(|l| fit(&l, width)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_negative_zero() {
        assert_eq!(signed(-0.0004, 3), "+0.000");
        assert_eq!(signed(-0.0, 3), "+0.000");
        assert_eq!(signed(-0.007, 3), "-0.007");
        assert_eq!(signed(0.5, 2), "+0.50");
    }

    #[test]
    fn wraps_at_spaces() {
        assert_eq!(wrap("ab cd ef", 5), vec!["ab cd", "ef"]);
        assert_eq!(wrap("abcdefgh", 4), vec!["abc…"]);
        assert_eq!(wrap("", 4), vec![""]);
    }
}
