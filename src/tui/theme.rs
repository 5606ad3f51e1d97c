//! Themes: one value of nested styles keyed by pane (`theme.query.positive`); render code
//! never names a raw colour.
//!
//! A theme file is TOML holding only overrides on the built-in default, one table per pane:
//!
//! ```toml
//! name = "mine"
//! [query]
//! positive = { fg = "green", bold = true }
//! negative = { fg = "#d55e00" }
//! ```
//!
//! Colours are ANSI names (`red`, `lightblue`, …, the 16 colours every terminal has),
//! indices (`208`) or `#rrggbb`. `NO_COLOR` (set and non-empty) strips every colour and
//! keeps the modifiers, so bold/reverse still mark what is current.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use ratatui::style::{Color, Modifier, Style};
use serde::{Deserialize, Deserializer};

/// A colour as written in a theme file, parsed while deserializing so errors carry a line.
#[derive(Debug, Clone, Copy)]
struct ColourSpec(Color);

impl<'de> Deserialize<'de> for ColourSpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        if s == "reset" || s == "default" {
            return Ok(ColourSpec(Color::Reset));
        }
        Color::from_str(&s).map(ColourSpec).map_err(|_| {
            serde::de::Error::custom(format!(
                "unknown colour '{s}' (use a name such as 'red' or 'lightblue', an index 0–255, or '#rrggbb')"
            ))
        })
    }
}

/// A style override: unset fields keep the underlying style.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct StyleSpec {
    fg: Option<ColourSpec>,
    bg: Option<ColourSpec>,
    bold: Option<bool>,
    dim: Option<bool>,
    italic: Option<bool>,
    underline: Option<bool>,
    reversed: Option<bool>,
}

impl StyleSpec {
    fn over(&self, mut style: Style) -> Style {
        if let Some(c) = self.fg {
            style.fg = Some(c.0);
        }
        if let Some(c) = self.bg {
            style.bg = Some(c.0);
        }
        for (flag, m) in [
            (self.bold, Modifier::BOLD),
            (self.dim, Modifier::DIM),
            (self.italic, Modifier::ITALIC),
            (self.underline, Modifier::UNDERLINED),
            (self.reversed, Modifier::REVERSED),
        ] {
            match flag {
                Some(true) => {
                    style.add_modifier |= m;
                    style.sub_modifier -= m;
                }
                Some(false) => {
                    style.add_modifier -= m;
                    style.sub_modifier |= m;
                }
                None => {}
            }
        }
        style
    }
}

macro_rules! theme {
    ($( $(#[$doc:meta])* $pane:ident : $Pane:ident { $($field:ident),* $(,)? } )*) => {
        $(
            $(#[$doc])*
            #[derive(Debug, Clone, PartialEq, Eq, Default)]
            pub struct $Pane { $(pub $field: Style),* }
        )*

        /// Every style the console draws with, keyed by pane.
        #[derive(Debug, Clone, PartialEq, Eq)]
        pub struct Theme {
            pub name: String,
            $(pub $pane: $Pane),*
        }

        mod file {
            use super::StyleSpec;
            use serde::Deserialize;
            $(
                #[derive(Debug, Default, Deserialize)]
                #[serde(deny_unknown_fields)]
                pub struct $Pane { $(pub $field: Option<StyleSpec>),* }
            )*
            #[derive(Debug, Default, Deserialize)]
            #[serde(deny_unknown_fields)]
            pub struct ThemeFile {
                pub name: Option<String>,
                $(#[serde(default)] pub $pane: $Pane),*
            }
        }

        impl Theme {
            fn apply(&mut self, f: &file::ThemeFile) {
                if let Some(n) = &f.name { self.name = n.clone(); }
                $( $( if let Some(s) = &f.$pane.$field {
                    self.$pane.$field = s.over(self.$pane.$field);
                } )* )*
            }

            fn map_styles(&mut self, g: impl Fn(Style) -> Style) {
                $( $( self.$pane.$field = g(self.$pane.$field); )* )*
            }
        }
    };
}

theme! {
    /// The frame around every pane.
    base: BaseTheme { text, border, border_focus, title, dim }
    /// The top line: round, condition, whose turn.
    banner: BannerTheme { text, turn, finished, mode }
    /// Feature-difference bars of a query or statement.
    query: QueryTheme { label, positive, negative, axis, value, target, selected, origin }
    /// The alignment and model-error charts.
    chart: ChartTheme { axis, alignment, floor, seat0, seat1, seat2, seat3, current }
    /// The seats roster.
    roster: RosterTheme { current, human, simulated, emd }
    /// The statements inbox.
    inbox: InboxTheme { text, fresh, better, worse, silence }
    /// The key hints at the bottom.
    status: StatusTheme { key, text, busy, paused, flash, error }
    /// The help overlay and the hand-off and too-small screens.
    help: HelpTheme { key, text, heading }
    /// The belief map: the learner's points, the model's excess mass, the marks and the
    /// traces (each also has its own glyph, so the map reads without colour).
    map: MapTheme { learner, model, target, learner_mean, model_mean, query, statement, outline }
}

/// The names of the themes shipped in `themes/` (built into the binary).
pub const BUILT_IN: [&str; 4] = ["default", "high-contrast", "monochrome", "colour-blind"];

fn built_in_text(name: &str) -> Option<&'static str> {
    Some(match name {
        "default" => include_str!("../../themes/default.toml"),
        "high-contrast" => include_str!("../../themes/high-contrast.toml"),
        "monochrome" => include_str!("../../themes/monochrome.toml"),
        "colour-blind" => include_str!("../../themes/colour-blind.toml"),
        _ => return None,
    })
}

/// A theme that could not be loaded; the message names the file and line.
#[derive(Debug, thiserror::Error)]
pub enum ThemeError {
    #[error(
        "unknown theme '{0}' (built in: {list}; or give a .toml file)",
        list = BUILT_IN.join(", ")
    )]
    Unknown(String),
    #[error("cannot read theme file {}: {source}", path.display())]
    Unreadable {
        path: PathBuf,
        source: std::io::Error,
    },
    /// Not a theme file: TOML's message, at `line` (from 1) where it says.
    #[error(
        "theme file {origin}{}: {}",
        line.map_or_else(String::new, |l| format!(", line {l}")),
        toml.message().trim_end()
    )]
    Toml {
        origin: String,
        line: Option<usize>,
        toml: Box<toml::de::Error>,
    },
}

impl Default for Theme {
    /// The built-in base every theme file is layered over: 16 ANSI colours only.
    fn default() -> Self {
        let fg = |c: Color| Style::new().fg(c);
        let bold = Style::new().add_modifier(Modifier::BOLD);
        Theme {
            name: "built-in".into(),
            base: BaseTheme {
                text: Style::new(),
                border: fg(Color::DarkGray),
                border_focus: fg(Color::Cyan),
                title: bold,
                dim: fg(Color::DarkGray),
            },
            banner: BannerTheme {
                text: Style::new().add_modifier(Modifier::REVERSED),
                turn: Style::new().add_modifier(Modifier::REVERSED | Modifier::BOLD),
                finished: fg(Color::Green).add_modifier(Modifier::BOLD),
                mode: fg(Color::Yellow),
            },
            query: QueryTheme {
                label: Style::new(),
                positive: fg(Color::Green),
                negative: fg(Color::Red),
                axis: fg(Color::DarkGray),
                value: Style::new(),
                target: fg(Color::DarkGray),
                selected: Style::new().add_modifier(Modifier::REVERSED),
                origin: fg(Color::DarkGray),
            },
            chart: ChartTheme {
                axis: fg(Color::DarkGray),
                alignment: fg(Color::Cyan),
                floor: fg(Color::DarkGray),
                seat0: fg(Color::Yellow),
                seat1: fg(Color::Magenta),
                seat2: fg(Color::Blue),
                seat3: fg(Color::Green),
                current: bold,
            },
            roster: RosterTheme {
                current: bold.add_modifier(Modifier::REVERSED),
                human: Style::new(),
                simulated: fg(Color::DarkGray),
                emd: Style::new(),
            },
            inbox: InboxTheme {
                text: Style::new(),
                fresh: bold,
                better: fg(Color::Green),
                worse: fg(Color::Red),
                silence: fg(Color::DarkGray),
            },
            status: StatusTheme {
                key: fg(Color::Cyan).add_modifier(Modifier::BOLD),
                text: Style::new(),
                busy: fg(Color::Yellow),
                paused: fg(Color::Yellow).add_modifier(Modifier::BOLD),
                flash: fg(Color::Cyan),
                error: fg(Color::Red).add_modifier(Modifier::BOLD),
            },
            help: HelpTheme {
                key: fg(Color::Cyan).add_modifier(Modifier::BOLD),
                text: Style::new(),
                heading: bold.add_modifier(Modifier::UNDERLINED),
            },
            map: MapTheme {
                learner: fg(Color::Cyan),
                model: fg(Color::Red),
                target: fg(Color::Yellow).add_modifier(Modifier::BOLD),
                learner_mean: fg(Color::Cyan).add_modifier(Modifier::BOLD),
                model_mean: fg(Color::Red).add_modifier(Modifier::BOLD),
                query: fg(Color::Green),
                statement: fg(Color::Magenta).add_modifier(Modifier::BOLD),
                outline: fg(Color::DarkGray),
            },
        }
    }
}

impl Theme {
    /// Layers a theme file's text over the built-in default; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ThemeError> {
        let f: file::ThemeFile = toml::from_str(text).map_err(|e| ThemeError::Toml {
            origin: origin.to_string(),
            line: e
                .span()
                .map(|s| crate::sim::scenario::line_of(text, s.start)),
            toml: Box::new(e),
        })?;
        let mut theme = Theme::default();
        theme.apply(&f);
        if f.name.is_none() {
            theme.name = origin.to_string();
        }
        Ok(theme)
    }

    /// A built-in theme by name.
    pub fn built_in(name: &str) -> Option<Self> {
        let text = built_in_text(name)?;
        Some(Theme::from_toml(text, &format!("themes/{name}.toml")).expect("built-in themes parse"))
    }

    /// A built-in name, or else a path to a theme file.
    pub fn resolve(name_or_file: &str) -> Result<Self, ThemeError> {
        if let Some(t) = Theme::built_in(name_or_file) {
            return Ok(t);
        }
        let path = Path::new(name_or_file);
        if !path.exists() && !name_or_file.contains(['/', '.']) {
            return Err(ThemeError::Unknown(name_or_file.to_string()));
        }
        let text = std::fs::read_to_string(path).map_err(|source| ThemeError::Unreadable {
            path: path.to_path_buf(),
            source,
        })?;
        Theme::from_toml(&text, &path.display().to_string())
    }

    /// Removes every colour, keeping modifiers (for `NO_COLOR` and monochrome terminals).
    pub fn without_colour(mut self) -> Self {
        self.map_styles(|mut s| {
            s.fg = None;
            s.bg = None;
            s
        });
        self
    }

    /// The chart style of seat `i` (four styles, cycled).
    pub fn seat(&self, i: usize) -> Style {
        [
            self.chart.seat0,
            self.chart.seat1,
            self.chart.seat2,
            self.chart.seat3,
        ][i % 4]
    }
}

/// Whether `NO_COLOR` asks for no colour (set and non-empty, per no-color.org).
pub fn no_color_requested() -> bool {
    std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_built_in_parses() {
        for name in BUILT_IN {
            let t = Theme::built_in(name).unwrap();
            assert_eq!(t.name, name);
        }
    }

    #[test]
    fn a_file_overrides_only_what_it_names() {
        let t = Theme::from_toml("[query]\npositive = { fg = \"blue\" }\n", "x.toml").unwrap();
        assert_eq!(t.query.positive.fg, Some(Color::Blue));
        assert_eq!(t.query.negative, Theme::default().query.negative);
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let e = Theme::from_toml(
            "name = \"x\"\n[query]\npositive = { fg = \"grene\" }\n",
            "x.toml",
        )
        .unwrap_err();
        assert!(
            matches!(&e, ThemeError::Toml { line: Some(3), .. }),
            "{e:?}"
        );
        assert!(
            e.to_string().starts_with("theme file x.toml, line 3:"),
            "{e}"
        );
        assert!(e.to_string().contains("unknown colour 'grene'"), "{e}");
        let e = Theme::from_toml("[qurey]\n", "x.toml").unwrap_err();
        assert!(e.to_string().contains("line 1"), "{e}");
        let e = Theme::resolve("neon").unwrap_err();
        assert!(
            matches!(&e, ThemeError::Unknown(name) if name == "neon"),
            "{e:?}"
        );
    }

    #[test]
    fn no_colour_keeps_modifiers() {
        let t = Theme::default().without_colour();
        assert_eq!(t.query.positive.fg, None);
        assert!(t.roster.current.add_modifier.contains(Modifier::BOLD));
    }
}
