//! The script language: one directive a line; blank lines and lines starting with `#` are
//! ignored. Text arguments are double-quoted (`\"` and `\\` escape); see the README for
//! every directive.

use std::path::{Path, PathBuf};

use crate::tui::keymap::{Key, UnknownKey};

/// A malformed script: the file, the line (from 1) and what is wrong there.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}:{line}: {problem}", file.display())]
pub struct ScriptError {
    pub file: PathBuf,
    pub line: usize,
    pub problem: LineError,
}

/// What is wrong with a script's line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LineError {
    #[error("unknown directive '{0}'")]
    UnknownDirective(String),
    /// `word` needs an argument: `what`.
    #[error("{word} needs {what}")]
    Needs { word: String, what: &'static str },
    #[error("{word} takes no argument (got '{got}')")]
    NoArgument { word: String, got: String },
    #[error("{what}: expected a number, got '{got}'")]
    NotANumber { what: String, got: String },
    #[error("expected a double-quoted text, got {0}")]
    NotQuoted(String),
    #[error("unknown escape \\{} (use \\\" or \\\\)", .0.map_or(String::new(), String::from))]
    UnknownEscape(Option<char>),
    #[error("a quote inside the text must be written \\\"")]
    BareQuote,
    #[error("size: expected WxH, got '{0}'")]
    SizeForm(String),
    #[error("size: {w}x{h} is outside 1x1..1000x1000")]
    SizeRange { w: u16, h: u16 },
    #[error(transparent)]
    Key(#[from] UnknownKey),
    #[error("expect-save: expected FILE /POINTER VALUE, got '{0}'")]
    SaveForm(String),
    #[error("expect-save: '{0}' is not a JSON value")]
    NotJson(String),
    /// A probe's answer written wrong: the directive and what it takes.
    #[error("{word}: {what}")]
    ProbeForm { word: String, what: &'static str },
}

/// One directive.
#[derive(Debug, Clone, PartialEq)]
pub enum Directive {
    /// `size WxH`: the in-memory terminal's size (default 100×30).
    Size(u16, u16),
    /// `key K [N]`: press a key (a name such as `a`, `Enter`, `Up`, `ctrl-c`), N times.
    Key(Key, usize),
    /// `type "text"`: press each character as a key.
    Type(String),
    /// `expect "text"`: the screen shows the text.
    Expect(String),
    /// `expect-not "text"`: the screen does not show the text.
    ExpectNot(String),
    /// `expect-round N`: round N is being played (`rounds + 1` once finished).
    ExpectRound(usize),
    /// `snapshot FILE`: the screen's text to a file.
    Snapshot(PathBuf),
    /// `tick MS`: let MS milliseconds pass (response times, the pace of simulated play).
    Tick(u64),
    /// `wait-turn`: simulated seats play until a person's seat is up or the session ends.
    WaitTurn,
    /// `wait-round N`: simulated seats play until round N is up or the session ends.
    WaitRound(usize),
    /// `save FILE`: save the session.
    Save(PathBuf),
    /// `expect-save FILE POINTER JSON`: the field of a save at a JSON pointer (`/round`,
    /// `/seats/0/kind`) equals a JSON value (`6`, `"human"`, `true`).
    ExpectSave {
        file: PathBuf,
        pointer: String,
        value: serde_json::Value,
    },
    /// `probe-weights W1,W2,…`: answer the weights probe on screen, a value per feature
    /// in the scenario's order, from −1 to +1 in steps of 0.1 (the slider's).
    ProbeWeights(Vec<f64>),
    /// `probe-ranking R1,R2,…`: answer the ranking probe on screen, a rank per feature (1
    /// matters most).
    ProbeRanking(Vec<usize>),
    /// `probe-prediction a:80,b:60,…`: answer the prediction probe on screen, a choice and
    /// a confidence (50 to 100 in steps of 10) per pair.
    ProbePrediction(Vec<(bool, u8)>),
    /// `quit`: end the script here.
    Quit,
}

/// A directive and its line number (from 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    pub number: usize,
    pub directive: Directive,
}

/// A parsed script.
#[derive(Debug, Clone, PartialEq)]
pub struct Script {
    pub file: PathBuf,
    pub lines: Vec<Line>,
}

/// The terminal size of a script without `size`.
pub const DEFAULT_SIZE: (u16, u16) = (100, 30);

/// A double-quoted string, whole.
fn quoted(arg: &str) -> Result<String, LineError> {
    let inner = arg
        .strip_prefix('"')
        .and_then(|a| a.strip_suffix('"'))
        .filter(|_| arg.len() >= 2)
        .ok_or_else(|| LineError::NotQuoted(arg.to_string()))?;
    let mut out = String::new();
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' => match chars.next() {
                Some(e @ ('"' | '\\')) => out.push(e),
                Some('n') => out.push('\n'),
                other => return Err(LineError::UnknownEscape(other)),
            },
            '"' => return Err(LineError::BareQuote),
            c => out.push(c),
        }
    }
    Ok(out)
}

fn number<T: std::str::FromStr>(what: &str, arg: &str) -> Result<T, LineError> {
    arg.parse().map_err(|_| LineError::NotANumber {
        what: what.to_string(),
        got: arg.to_string(),
    })
}

fn directive(line: &str) -> Result<Directive, LineError> {
    let (word, arg) = match line.split_once(char::is_whitespace) {
        Some((w, a)) => (w, a.trim()),
        None => (line, ""),
    };
    let need = |what: &'static str| {
        if arg.is_empty() {
            Err(LineError::Needs {
                word: word.to_string(),
                what,
            })
        } else {
            Ok(())
        }
    };
    let none = || {
        if arg.is_empty() {
            Ok(())
        } else {
            Err(LineError::NoArgument {
                word: word.to_string(),
                got: arg.to_string(),
            })
        }
    };
    Ok(match word {
        "size" => {
            need("a size such as 80x24")?;
            let (w, h) = arg
                .split_once(['x', '×'])
                .ok_or_else(|| LineError::SizeForm(arg.to_string()))?;
            let (w, h): (u16, u16) = (number("size", w)?, number("size", h)?);
            if !(1..=1000).contains(&w) || !(1..=1000).contains(&h) {
                return Err(LineError::SizeRange { w, h });
            }
            Directive::Size(w, h)
        }
        "key" => {
            need("a key name")?;
            let (name, times) = match arg.split_once(char::is_whitespace) {
                Some((k, n)) => (k, number("key", n.trim())?),
                None => (arg, 1),
            };
            Directive::Key(Key::parse(name)?, times)
        }
        "type" => {
            need("a quoted text")?;
            Directive::Type(quoted(arg)?)
        }
        "expect" => {
            need("a quoted text")?;
            Directive::Expect(quoted(arg)?)
        }
        "expect-not" => {
            need("a quoted text")?;
            Directive::ExpectNot(quoted(arg)?)
        }
        "expect-round" => {
            need("a round number")?;
            Directive::ExpectRound(number(word, arg)?)
        }
        "snapshot" => {
            need("a file name")?;
            Directive::Snapshot(PathBuf::from(arg))
        }
        "tick" => {
            need("milliseconds")?;
            Directive::Tick(number(word, arg)?)
        }
        "wait-turn" => {
            none()?;
            Directive::WaitTurn
        }
        "wait-round" => {
            need("a round number")?;
            Directive::WaitRound(number(word, arg)?)
        }
        "save" => {
            need("a file name")?;
            Directive::Save(PathBuf::from(arg))
        }
        "expect-save" => {
            need("a file, a JSON pointer and a JSON value")?;
            let mut parts = arg.splitn(3, char::is_whitespace);
            let (file, pointer, value) = match (parts.next(), parts.next(), parts.next()) {
                (Some(f), Some(p), Some(v)) if p.starts_with('/') => (f, p, v.trim()),
                _ => return Err(LineError::SaveForm(arg.to_string())),
            };
            let value =
                serde_json::from_str(value).map_err(|_| LineError::NotJson(value.to_string()))?;
            Directive::ExpectSave {
                file: PathBuf::from(file),
                pointer: pointer.into(),
                value,
            }
        }
        "quit" => {
            none()?;
            Directive::Quit
        }
        "probe-weights" | "probe-ranking" | "probe-prediction" => probe(word, arg)?,
        other => return Err(LineError::UnknownDirective(other.to_string())),
    })
}

/// A probe directive's answer (see [`Directive::ProbeWeights`] and the others).
fn probe(word: &str, arg: &str) -> Result<Directive, LineError> {
    let form = |what| LineError::ProbeForm {
        word: word.to_string(),
        what,
    };
    let items: Vec<&str> = arg.split(',').map(str::trim).collect();
    if arg.trim().is_empty() || items.iter().any(|i| i.is_empty()) {
        return Err(form("needs its values separated by commas"));
    }
    Ok(match word {
        "probe-weights" => {
            let what = "each weight is a number from -1 to +1 in steps of 0.1";
            let mut out = Vec::new();
            for i in items {
                let w: f64 = i.parse().map_err(|_| form(what))?;
                let tenths = (w * 10.0).round();
                if !w.is_finite() || w.abs() > 1.0 || (w * 10.0 - tenths).abs() > 1e-9 {
                    return Err(form(what));
                }
                out.push(tenths / 10.0);
            }
            Directive::ProbeWeights(out)
        }
        "probe-ranking" => {
            let what = "each rank is a whole number from 1";
            let ranks: Result<Vec<usize>, _> = items.iter().map(|i| i.parse()).collect();
            Directive::ProbeRanking(ranks.map_err(|_| form(what))?)
        }
        _ => {
            let what = "each pair is a:C or b:C, C from 50 to 100 in steps of 10";
            let mut out = Vec::new();
            for i in items {
                let (side, c) = i.split_once(':').ok_or_else(|| form(what))?;
                let a = match side.trim() {
                    "a" | "A" => true,
                    "b" | "B" => false,
                    _ => return Err(form(what)),
                };
                let c: u8 = c.trim().parse().map_err(|_| form(what))?;
                if !(50..=100).contains(&c) || !c.is_multiple_of(10) {
                    return Err(form(what));
                }
                out.push((a, c));
            }
            Directive::ProbePrediction(out)
        }
    })
}

/// Parses a whole script; the error names the file and line of the first bad line.
pub fn parse(file: &Path, text: &str) -> Result<Script, ScriptError> {
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let d = directive(line).map_err(|problem| ScriptError {
            file: file.to_path_buf(),
            line: i + 1,
            problem,
        })?;
        lines.push(Line {
            number: i + 1,
            directive: d,
        });
    }
    Ok(Script {
        file: file.to_path_buf(),
        lines,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directives_parse_and_bad_lines_name_their_number() {
        let s = parse(
            Path::new("t.script"),
            "# a comment\nsize 80x24\n\nkey Down 3\ntype \"ab\"\nexpect \"say \\\"hi\\\"\"\nwait-turn\nquit\n",
        )
        .unwrap();
        assert_eq!(s.lines.len(), 6);
        assert_eq!(s.lines[0].directive, Directive::Size(80, 24));
        assert_eq!(s.lines[1].number, 4);
        assert_eq!(s.lines[3].directive, Directive::Expect("say \"hi\"".into()));
        let e = parse(Path::new("t.script"), "size 80x24\nfrobnicate\n").unwrap_err();
        assert_eq!(
            e,
            ScriptError {
                file: "t.script".into(),
                line: 2,
                problem: LineError::UnknownDirective("frobnicate".into())
            }
        );
        assert_eq!(e.to_string(), "t.script:2: unknown directive 'frobnicate'");
        let e = parse(Path::new("t.script"), "expect hello\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.script:1: expected a double-quoted text, got hello"
        );
        let s = parse(
            Path::new("t.script"),
            "expect-save s.json /seats/0/kind \"human\"\n",
        )
        .unwrap();
        assert_eq!(
            s.lines[0].directive,
            Directive::ExpectSave {
                file: "s.json".into(),
                pointer: "/seats/0/kind".into(),
                value: "human".into()
            }
        );
        let e = parse(Path::new("t.script"), "expect-save s.json round 6\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.script:1: expect-save: expected FILE /POINTER VALUE, got 's.json round 6'"
        );
        let e = parse(Path::new("t.script"), "wait-turn now\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "t.script:1: wait-turn takes no argument (got 'now')"
        );
        for (line, message) in [
            ("type \"a\\tb\"", "unknown escape \\t (use \\\" or \\\\)"),
            ("type \"a\\\"", "unknown escape \\ (use \\\" or \\\\)"),
            (
                "type \"a\"b\"",
                "a quote inside the text must be written \\\"",
            ),
            ("key nokey", "unknown key 'nokey'"),
            ("size 0x5", "size: 0x5 is outside 1x1..1000x1000"),
        ] {
            let e = parse(Path::new("t.script"), line).unwrap_err();
            assert_eq!(e.to_string(), format!("t.script:1: {message}"), "{line}");
        }
    }
}
