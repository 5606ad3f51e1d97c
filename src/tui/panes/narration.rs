//! Demo mode's "what just happened" line (two lines at most): the last step in words.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use crate::tui::app::App;
use crate::tui::keymap::Action;

pub struct Narration<'a>(pub &'a App);

impl Widget for Narration<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let app = self.0;
        let t = &app.theme;
        let k = |a: Action| app.keymap.hint(a);
        let said = app.narration.clone().unwrap_or_else(|| {
            if app.participant {
                return "the session plays on; the experimenter runs it".into();
            }
            format!(
                "the demo plays on its own: {} pauses, {} steps, {} changes the condition, {} restarts with a new seed",
                k(Action::Pause),
                k(Action::Step),
                k(Action::NextCondition),
                k(Action::NewSeed)
            )
        });
        Paragraph::new(Line::from(vec![
            Span::styled("What just happened: ", t.base.title),
            Span::styled(said, t.base.text),
        ]))
        .wrap(Wrap { trim: true })
        .render(area, buf);
    }
}
