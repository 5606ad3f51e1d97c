//! The console's start-up options beside the session itself: theme, keys, mode and pace.

use super::keymap::KeyMap;
use super::theme::Theme;

/// Who sees what: in study mode a seat sees only its own turns and the statements
/// addressed to it; in demo mode everything is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    Study,
    Demo,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Mode::Study => "study",
            Mode::Demo => "demo",
        }
    }
}

/// Pace steps for simulated seats, in milliseconds per round.
pub const PACES: [u64; 7] = [0, 100, 250, 500, 1000, 2000, 4000];

/// Start-up choices beside the session itself.
#[derive(Debug, Clone)]
pub struct AppOptions {
    pub theme: Theme,
    pub theme_index: Option<usize>,
    pub no_color: bool,
    pub keymap: KeyMap,
    pub mode: Mode,
    /// Index into [`PACES`].
    pub pace: usize,
    pub paused: bool,
}

impl Default for AppOptions {
    fn default() -> Self {
        AppOptions {
            theme: Theme::built_in("default").expect("built in"),
            theme_index: Some(0),
            no_color: false,
            keymap: KeyMap::default(),
            mode: Mode::Demo,
            pace: 3,
            paused: false,
        }
    }
}
