//! The panes: each renders itself through `impl Widget` from the props it draws, which
//! `view` hands it from the [`super::app::App`]; those that draw the session read it as
//! the viewer sees it, a [`Sight`].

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
pub mod page;
pub mod probe;
pub mod roster;
pub mod setup;
pub mod status;
pub mod too_small;
pub mod turn;

use ratatui::text::Line;
use ratatui::widgets::{Block, BorderType};

use super::app::{App, Audience, Visible};
use super::theme::Theme;
use crate::live::worker::SessionView;
use crate::sim::scenario::Scenario;

/// The session as a pane draws it: the look, the scenario, the session as it last showed
/// itself, what this screen's viewer may see of it, and whose screen it is.
pub struct Sight<'a> {
    pub theme: &'a Theme,
    pub scenario: &'a Scenario,
    pub view: &'a SessionView,
    pub vis: &'a Visible,
    pub audience: Audience,
    /// Which seats keep a model of the learner (whether or not the viewer sees its error).
    modelled: Vec<bool>,
}

impl<'a> Sight<'a> {
    pub fn of(app: &'a App, vis: &'a Visible) -> Sight<'a> {
        Sight {
            theme: &app.ui().theme,
            scenario: app.scenario(),
            view: app.view(),
            vis,
            audience: app.link().audience(),
            modelled: (app.shown().model_emd_now.iter())
                .map(Option::is_some)
                .collect(),
        }
    }

    /// Whether seat `seat` keeps a model of the learner.
    pub fn modelled(&self, seat: usize) -> bool {
        self.modelled.get(seat).copied().unwrap_or(false)
    }

    /// Whether any seat keeps one (not in a condition where the learner picks the queries).
    pub fn any_modelled(&self) -> bool {
        self.modelled.iter().any(|m| *m)
    }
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
