//! Key bindings: keys become [`Action`]s here and nowhere else, so bindings are
//! configurable and the help screen lists exactly what is bound.
//!
//! Key names (also the vocabulary of scripts): a single character (`a`, `?`, `+`), or
//! `Enter`, `Esc`, `Tab`, `BackTab`, `Backspace`, `Space`, `Up`, `Down`, `Left`, `Right`,
//! `Home`, `End`, `PageUp`, `PageDown`, `F1`…`F12`, optionally prefixed `ctrl-` or `alt-`.

use std::collections::BTreeMap;

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use serde::Deserialize;

/// Something a person can ask the console to do.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Action {
    Quit,
    Help,
    PreferA,
    PreferB,
    CantTell,
    AboutEqual,
    Up,
    Down,
    Increase,
    Decrease,
    Compose,
    Confirm,
    Back,
    Pause,
    Step,
    Faster,
    Slower,
    FillIn,
    NextTab,
    Theme,
    Mode,
    Setup,
    MapView,
    TurnLeft,
    TurnRight,
    TiltUp,
    TiltDown,
    NextCondition,
    NewSeed,
}

impl Action {
    pub const ALL: [Action; 29] = [
        Action::PreferA,
        Action::PreferB,
        Action::CantTell,
        Action::AboutEqual,
        Action::Up,
        Action::Down,
        Action::Compose,
        Action::Increase,
        Action::Decrease,
        Action::Confirm,
        Action::Back,
        Action::Pause,
        Action::Step,
        Action::Faster,
        Action::Slower,
        Action::FillIn,
        Action::NextTab,
        Action::Theme,
        Action::Mode,
        Action::Setup,
        Action::MapView,
        Action::TurnLeft,
        Action::TurnRight,
        Action::TiltUp,
        Action::TiltDown,
        Action::NextCondition,
        Action::NewSeed,
        Action::Help,
        Action::Quit,
    ];

    /// Whether a participant at a `tomteach join` terminal may use it: the controls of the
    /// session itself (pace, pause, seats, mode, a new session) are the experimenter's.
    pub fn for_participant(self) -> bool {
        !matches!(
            self,
            Action::Pause
                | Action::Step
                | Action::Faster
                | Action::Slower
                | Action::FillIn
                | Action::Mode
                | Action::Setup
                | Action::NextCondition
                | Action::NewSeed
        )
    }

    /// Whether the experimenter's overview (`tomteach host`) takes it: the host's own keys
    /// (with the digits, [`seat_digit`]); a teacher's keys are their terminals'.
    pub fn for_host(self) -> bool {
        matches!(
            self,
            Action::Pause
                | Action::NextTab
                | Action::Theme
                | Action::Back
                | Action::Help
                | Action::Quit
        )
    }

    /// The action's name in keys files (`prefer-a`).
    pub fn name(self) -> &'static str {
        match self {
            Action::Quit => "quit",
            Action::Help => "help",
            Action::PreferA => "prefer-a",
            Action::PreferB => "prefer-b",
            Action::CantTell => "cant-tell",
            Action::AboutEqual => "about-equal",
            Action::Up => "up",
            Action::Down => "down",
            Action::Increase => "increase",
            Action::Decrease => "decrease",
            Action::Compose => "compose",
            Action::Confirm => "confirm",
            Action::Back => "back",
            Action::Pause => "pause",
            Action::Step => "step",
            Action::Faster => "faster",
            Action::Slower => "slower",
            Action::FillIn => "fill-in",
            Action::NextTab => "next-tab",
            Action::Theme => "theme",
            Action::Mode => "mode",
            Action::Setup => "setup",
            Action::MapView => "map-view",
            Action::TurnLeft => "turn-left",
            Action::TurnRight => "turn-right",
            Action::TiltUp => "tilt-up",
            Action::TiltDown => "tilt-down",
            Action::NextCondition => "next-condition",
            Action::NewSeed => "new-seed",
        }
    }

    /// What the action does, for the help screen.
    pub fn describe(self) -> &'static str {
        match self {
            Action::Quit => "quit",
            Action::Help => "show / hide this help",
            Action::PreferA => "answer / prefer A",
            Action::PreferB => "answer / prefer B",
            Action::CantTell => "can't tell (no constraint)",
            Action::AboutEqual => "about equal (with --tie)",
            Action::Up => "previous candidate/feature",
            Action::Down => "next candidate/feature",
            Action::Increase => "compose: raise difference",
            Action::Decrease => "compose: lower difference",
            Action::Compose => "compose your own query",
            Action::Confirm => "continue (hand-off, setup)",
            Action::Back => "cancel compose / close",
            Action::Pause => "pause/resume simulated",
            Action::Step => "single step (when paused)",
            Action::Faster => "simulated seats faster",
            Action::Slower => "simulated seats slower",
            Action::FillIn => "fill in: person <-> sim",
            Action::NextTab => "tab: turn / inbox / task / map",
            Action::Theme => "next theme",
            Action::Mode => "study / demo mode",
            Action::Setup => "setup: new session",
            Action::MapView => "map: x*-mean / PCA / sphere",
            Action::TurnLeft => "map sphere: turn left",
            Action::TurnRight => "map sphere: turn right",
            Action::TiltUp => "map sphere: tilt up",
            Action::TiltDown => "map sphere: tilt down",
            Action::NextCondition => "demo: next condition",
            Action::NewSeed => "demo: restart, new seed",
        }
    }
}

/// Seats are switched with the digits `1`…`9` (seat n between human and simulated); that is
/// not rebindable.
pub fn seat_digit(key: &KeyEvent) -> Option<usize> {
    match key.code {
        KeyCode::Char(c @ '1'..='9')
            if key.modifiers.difference(KeyModifiers::SHIFT).is_empty() =>
        {
            Some(c as usize - '1' as usize)
        }
        _ => None,
    }
}

/// On the host's overview, `x` then a seat's number frees that seat (disconnects the
/// terminal holding it); like the seat digits, not rebindable.
pub fn free_seat_key(key: &KeyEvent) -> bool {
    key.code == KeyCode::Char('x') && key.modifiers.difference(KeyModifiers::SHIFT).is_empty()
}

/// On the host's overview of a study's team, `n` moves every participant on a page of
/// text to the next page, and `E` (twice) ends the team; not rebindable.
pub fn study_key(key: &KeyEvent) -> Option<StudyKey> {
    if !key.modifiers.difference(KeyModifiers::SHIFT).is_empty() {
        return None;
    }
    match key.code {
        KeyCode::Char('n') => Some(StudyKey::Advance),
        KeyCode::Char('E') => Some(StudyKey::EndTeam),
        _ => None,
    }
}

/// The experimenter's keys for a study's team ([`study_key`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudyKey {
    Advance,
    EndTeam,
}

/// A key with its modifiers (shift is folded into the character).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Key {
    pub code: KeyCode,
    pub ctrl: bool,
    pub alt: bool,
}

/// A key name that names no key (see the module docs).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown key '{0}'")]
pub struct UnknownKey(pub String);

/// A keys file that is refused; the message names the file and, where known, the line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("keys file {origin}{}: {problem}", line.map_or_else(String::new, |l| format!(", line {l}")))]
pub struct KeysFileError {
    pub origin: String,
    /// From 1.
    pub line: Option<usize>,
    pub problem: KeysProblem,
}

/// What is wrong in a keys file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KeysProblem {
    #[error("{}", .0.message().trim_end())]
    Toml(Box<toml::de::Error>),
    #[error(transparent)]
    Key(UnknownKey),
    #[error("{} has no key left (give it at least one)", .0.name())]
    NoKey(Action),
    /// `key` is bound to `first` and to `second`, the one the file rebound.
    #[error(
        "key '{}' is bound to both {} and {} (a key can do one thing)",
        key.name(),
        first.name(),
        second.name()
    )]
    Twice {
        key: Key,
        first: Action,
        second: Action,
    },
}

impl Key {
    pub fn from_event(e: &KeyEvent) -> Self {
        Key {
            code: e.code,
            ctrl: e.modifiers.contains(KeyModifiers::CONTROL),
            alt: e.modifiers.contains(KeyModifiers::ALT),
        }
    }

    /// Parses a key name (see the module docs).
    pub fn parse(name: &str) -> Result<Self, UnknownKey> {
        let mut rest = name;
        let (mut ctrl, mut alt) = (false, false);
        loop {
            if let Some(r) = rest
                .strip_prefix("ctrl-")
                .or_else(|| rest.strip_prefix("C-"))
            {
                ctrl = true;
                rest = r;
            } else if let Some(r) = rest
                .strip_prefix("alt-")
                .or_else(|| rest.strip_prefix("M-"))
            {
                alt = true;
                rest = r;
            } else {
                break;
            }
        }
        let mut chars = rest.chars();
        let code = match (chars.next(), chars.next()) {
            (Some(c), None) => KeyCode::Char(c),
            _ => match rest.to_ascii_lowercase().as_str() {
                "enter" | "return" => KeyCode::Enter,
                "esc" | "escape" => KeyCode::Esc,
                "tab" => KeyCode::Tab,
                "backtab" => KeyCode::BackTab,
                "backspace" => KeyCode::Backspace,
                "space" => KeyCode::Char(' '),
                "up" => KeyCode::Up,
                "down" => KeyCode::Down,
                "left" => KeyCode::Left,
                "right" => KeyCode::Right,
                "home" => KeyCode::Home,
                "end" => KeyCode::End,
                "pageup" => KeyCode::PageUp,
                "pagedown" => KeyCode::PageDown,
                "delete" | "del" => KeyCode::Delete,
                f if f.starts_with('f')
                    && f[1..].parse::<u8>().is_ok_and(|n| (1..=12).contains(&n)) =>
                {
                    KeyCode::F(f[1..].parse().expect("checked"))
                }
                _ => return Err(UnknownKey(name.to_string())),
            },
        };
        Ok(Key { code, ctrl, alt })
    }

    /// The event this key names (for scripts and tests).
    pub fn event(self) -> KeyEvent {
        let mut m = KeyModifiers::NONE;
        if self.ctrl {
            m |= KeyModifiers::CONTROL;
        }
        if self.alt {
            m |= KeyModifiers::ALT;
        }
        KeyEvent::new(self.code, m)
    }

    pub fn name(self) -> String {
        let base = match self.code {
            KeyCode::Char(' ') => "Space".to_string(),
            KeyCode::Char(c) => c.to_string(),
            KeyCode::Enter => "Enter".into(),
            KeyCode::Esc => "Esc".into(),
            KeyCode::Tab => "Tab".into(),
            KeyCode::BackTab => "BackTab".into(),
            KeyCode::Backspace => "Backspace".into(),
            KeyCode::Up => "Up".into(),
            KeyCode::Down => "Down".into(),
            KeyCode::Left => "Left".into(),
            KeyCode::Right => "Right".into(),
            KeyCode::Home => "Home".into(),
            KeyCode::End => "End".into(),
            KeyCode::PageUp => "PageUp".into(),
            KeyCode::PageDown => "PageDown".into(),
            KeyCode::Delete => "Delete".into(),
            KeyCode::F(n) => format!("F{n}"),
            other => format!("{other:?}"),
        };
        match (self.ctrl, self.alt) {
            (true, true) => format!("ctrl-alt-{base}"),
            (true, false) => format!("ctrl-{base}"),
            (false, true) => format!("alt-{base}"),
            (false, false) => base,
        }
    }
}

/// Keys → actions.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyMap {
    bindings: BTreeMap<Action, Vec<Key>>,
}

impl Default for KeyMap {
    fn default() -> Self {
        let defaults: [(Action, &[&str]); 29] = [
            (Action::Quit, &["q", "ctrl-c"]),
            (Action::Help, &["?", "F1"]),
            (Action::PreferA, &["a"]),
            (Action::PreferB, &["b"]),
            (Action::CantTell, &["c"]),
            (Action::AboutEqual, &["d"]),
            (Action::Up, &["Up", "k"]),
            (Action::Down, &["Down", "j"]),
            (Action::Increase, &["Right", "l"]),
            (Action::Decrease, &["Left", "h"]),
            (Action::Compose, &["e"]),
            (Action::Confirm, &["Enter"]),
            (Action::Back, &["Esc"]),
            (Action::Pause, &["p", "Space"]),
            (Action::Step, &["s", "."]),
            (Action::Faster, &["+", "="]),
            (Action::Slower, &["-"]),
            (Action::FillIn, &["f"]),
            (Action::NextTab, &["Tab"]),
            (Action::Theme, &["t"]),
            (Action::Mode, &["m"]),
            (Action::Setup, &["S"]),
            (Action::MapView, &["v"]),
            (Action::TurnLeft, &["["]),
            (Action::TurnRight, &["]"]),
            (Action::TiltUp, &["{"]),
            (Action::TiltDown, &["}"]),
            (Action::NextCondition, &["C"]),
            (Action::NewSeed, &["R"]),
        ];
        KeyMap {
            bindings: defaults
                .into_iter()
                .map(|(a, ks)| {
                    (
                        a,
                        ks.iter()
                            .map(|k| Key::parse(k).expect("default keys parse"))
                            .collect(),
                    )
                })
                .collect(),
        }
    }
}

impl KeyMap {
    /// The action bound to a key event, if any.
    pub fn action(&self, e: &KeyEvent) -> Option<Action> {
        let key = Key::from_event(e);
        self.bindings
            .iter()
            .find(|(_, keys)| keys.contains(&key))
            .map(|(a, _)| *a)
    }

    pub fn keys(&self, action: Action) -> &[Key] {
        self.bindings.get(&action).map_or(&[], Vec::as_slice)
    }

    /// The first key of an action, for hints.
    pub fn hint(&self, action: Action) -> String {
        self.keys(action).first().map_or("—".into(), |k| k.name())
    }

    /// Applies a keys file: `action = ["key", …]` per line, replacing that action's keys.
    /// `origin` names the file in errors, with the line. Refused: a key bound to two
    /// actions (both named) and an action left without a key.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, KeysFileError> {
        let error = |line: Option<usize>, problem| KeysFileError {
            origin: origin.to_string(),
            line,
            problem,
        };
        let table: BTreeMap<Action, toml::Spanned<Vec<String>>> =
            toml::from_str(text).map_err(|e| {
                let line = e
                    .span()
                    .map(|s| crate::sim::scenario::line_of(text, s.start));
                error(line, KeysProblem::Toml(Box::new(e)))
            })?;
        let line = |action: Action| {
            table
                .get(&action)
                .map(|v| crate::sim::scenario::line_of(text, v.span().start))
        };
        let mut map = KeyMap::default();
        for (action, names) in &table {
            let keys = names
                .get_ref()
                .iter()
                .map(|n| Key::parse(n).map_err(|e| error(line(*action), KeysProblem::Key(e))))
                .collect::<Result<Vec<_>, _>>()?;
            if keys.is_empty() {
                return Err(error(line(*action), KeysProblem::NoKey(*action)));
            }
            map.bindings.insert(*action, keys);
        }
        // Each key does one thing: report the first key two actions share, blaming the
        // action the file rebound (the later line when it rebound both).
        let written = |a: Action| table.get(&a).map(|v| v.span().start);
        let mut owner: std::collections::HashMap<Key, Action> = std::collections::HashMap::new();
        for (action, keys) in &map.bindings {
            for key in keys {
                if let Some(&other) = owner.get(key) {
                    if other == *action {
                        continue;
                    }
                    let blamed = if written(*action) >= written(other) {
                        *action
                    } else {
                        other
                    };
                    return Err(error(
                        line(blamed),
                        KeysProblem::Twice {
                            key: *key,
                            first: other,
                            second: *action,
                        },
                    ));
                }
                owner.insert(*key, *action);
            }
        }
        Ok(map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for n in ["a", "Enter", "ctrl-c", "F1", "Space", "?", "Up"] {
            assert_eq!(Key::parse(n).unwrap().name(), n);
        }
        assert!(Key::parse("Hyper").is_err());
    }

    #[test]
    fn every_action_has_a_default_key() {
        let m = KeyMap::default();
        for a in Action::ALL {
            assert!(!m.keys(a).is_empty(), "{a:?}");
        }
        let q = Key::parse("q").unwrap().event();
        assert_eq!(m.action(&q), Some(Action::Quit));
    }

    #[test]
    fn a_keys_file_rebinds() {
        let m = KeyMap::from_toml("prefer-a = [\"1\", \"y\"]\n", "k.toml").unwrap();
        assert_eq!(
            m.action(&Key::parse("y").unwrap().event()),
            Some(Action::PreferA)
        );
        assert_eq!(m.action(&Key::parse("a").unwrap().event()), None);
        let e = KeyMap::from_toml("\nprefer-z = [\"1\"]\n", "k.toml").unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(matches!(e.problem, KeysProblem::Toml(_)), "{e:?}");
        assert!(e.to_string().contains("k.toml, line 2"), "{e}");
    }

    #[test]
    fn action_names_are_the_keys_file_names() {
        for a in Action::ALL {
            let text = format!("{} = [\"F12\"]\n", a.name());
            let m = KeyMap::from_toml(&text, "k.toml").unwrap();
            assert_eq!(m.keys(a), [Key::parse("F12").unwrap()], "{a:?}");
        }
    }

    #[test]
    fn a_key_bound_twice_or_an_action_left_without_keys_is_refused() {
        let e = KeyMap::from_toml("prefer-a = [\"b\"]\n", "k.toml").unwrap_err();
        assert_eq!(
            e.problem,
            KeysProblem::Twice {
                key: Key::parse("b").unwrap(),
                first: Action::PreferA,
                second: Action::PreferB
            }
        );
        assert_eq!(
            e.to_string(),
            "keys file k.toml, line 1: key 'b' is bound to both prefer-a and prefer-b (a key can do one thing)"
        );
        // Moving both answers is fine; swapping them too.
        KeyMap::from_toml("prefer-a = [\"b\"]\nprefer-b = [\"a\"]\n", "k.toml").unwrap();
        let e = KeyMap::from_toml("quit = [\"x\"]\n\nhelp = [\"x\"]\n", "k.toml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "keys file k.toml, line 3: key 'x' is bound to both quit and help (a key can do one thing)"
        );
        let e = KeyMap::from_toml("compose = []\n", "k.toml").unwrap_err();
        assert_eq!(
            e.to_string(),
            "keys file k.toml, line 1: compose has no key left (give it at least one)"
        );
    }
}
