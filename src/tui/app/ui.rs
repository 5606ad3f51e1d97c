//! The console's own state ([`Ui`]): the screen it shows and the tabs of its main pane.

use super::cursor::{PageCursor, ProbeCursor};
use super::shown::Compose;
use crate::tui::keymap::KeyMap;
use crate::tui::options::{MapSettings, Mode};
use crate::tui::setup::SetupForm;
use crate::tui::theme::Theme;

#[derive(Debug, Clone, PartialEq)]
pub enum Screen {
    Session,
    /// "Pass the keyboard to …": shown when a human seat's turn starts.
    Handoff {
        seat: usize,
    },
    Setup(SetupForm),
}

/// The tabs of the main pane.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tab {
    Turn,
    Inbox,
    Task,
    Map,
}

impl Tab {
    pub const ALL: [Tab; 4] = [Tab::Turn, Tab::Inbox, Tab::Task, Tab::Map];

    pub fn title(self) -> &'static str {
        match self {
            Tab::Turn => "Turn",
            Tab::Inbox => "Inbox",
            Tab::Task => "Task",
            Tab::Map => "Map",
        }
    }
}

/// The console's own state, which no session and no host sees: the screen and what is
/// over it, the tab, the look, the belief map's settings, the slate's cursor and the
/// composed query, the demo's line, the pace of simulated seats.
#[derive(Debug, Clone)]
pub struct Ui {
    pub screen: Screen,
    pub help: bool,
    pub tab: Tab,
    pub theme: Theme,
    /// Index into [`crate::tui::theme::BUILT_IN`] when a built-in theme is shown.
    pub theme_index: Option<usize>,
    pub no_color: bool,
    pub keymap: KeyMap,
    pub mode: Mode,
    pub slate_index: usize,
    pub compose: Option<Compose>,
    /// The belief map's plane and sphere rotation.
    pub map: MapSettings,
    /// The projector layout (see [`super::AppOptions::big`]).
    pub big: bool,
    /// `tomteach demo` (see [`super::AppOptions::demo`]).
    pub demo: bool,
    /// Demo mode's "what just happened" line: the last step in words.
    pub narration: Option<String>,
    pub paused: bool,
    /// Index into [`super::PACES`].
    pub pace: usize,
    /// `q` was pressed mid-session: `y` quits, any other key goes back.
    pub confirm_quit: bool,
    /// This terminal's place on a study page (see [`PageCursor`]).
    pub page: PageCursor,
    /// This terminal's draft answer to the probe on screen (see [`ProbeCursor`]).
    pub probe: ProbeCursor,
}
