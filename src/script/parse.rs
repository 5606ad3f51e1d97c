//! The script language: one directive a line; blank lines and lines starting with `#` are
//! ignored. Text arguments are double-quoted (`\"` and `\\` escape); see the README for
//! every directive.

use std::path::{Path, PathBuf};

use crate::tui::keymap::Key;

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
fn quoted(arg: &str) -> Result<String, String> {
    let inner = arg
        .strip_prefix('"')
        .and_then(|a| a.strip_suffix('"'))
        .filter(|_| arg.len() >= 2)
        .ok_or_else(|| format!("expected a double-quoted text, got {arg}"))?;
    let mut out = String::new();
    let mut chars = inner.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' => match chars.next() {
                Some(e @ ('"' | '\\')) => out.push(e),
                Some('n') => out.push('\n'),
                other => {
                    return Err(format!(
                        "unknown escape \\{} (use \\\" or \\\\)",
                        other.map_or(String::new(), String::from)
                    ))
                }
            },
            '"' => return Err("a quote inside the text must be written \\\"".into()),
            c => out.push(c),
        }
    }
    Ok(out)
}

fn number<T: std::str::FromStr>(what: &str, arg: &str) -> Result<T, String> {
    arg.parse()
        .map_err(|_| format!("{what}: expected a number, got '{arg}'"))
}

fn directive(line: &str) -> Result<Directive, String> {
    let (word, arg) = match line.split_once(char::is_whitespace) {
        Some((w, a)) => (w, a.trim()),
        None => (line, ""),
    };
    let need = |what: &str| {
        if arg.is_empty() {
            Err(format!("{word} needs {what}"))
        } else {
            Ok(())
        }
    };
    let none = || {
        if arg.is_empty() {
            Ok(())
        } else {
            Err(format!("{word} takes no argument (got '{arg}')"))
        }
    };
    Ok(match word {
        "size" => {
            need("a size such as 80x24")?;
            let (w, h) = arg
                .split_once(['x', '×'])
                .ok_or_else(|| format!("size: expected WxH, got '{arg}'"))?;
            let (w, h): (u16, u16) = (number("size", w)?, number("size", h)?);
            if !(1..=1000).contains(&w) || !(1..=1000).contains(&h) {
                return Err(format!("size: {w}x{h} is outside 1x1..1000x1000"));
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
                _ => {
                    return Err(format!(
                        "expect-save: expected FILE /POINTER VALUE, got '{arg}'"
                    ))
                }
            };
            let value = serde_json::from_str(value)
                .map_err(|_| format!("expect-save: '{value}' is not a JSON value"))?;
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
        other => return Err(format!("unknown directive '{other}'")),
    })
}

/// Parses a whole script; the error names the file and line of the first bad line.
pub fn parse(file: &Path, text: &str) -> Result<Script, String> {
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let d = directive(line).map_err(|e| format!("{}:{}: {e}", file.display(), i + 1))?;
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
        assert_eq!(e, "t.script:2: unknown directive 'frobnicate'");
        let e = parse(Path::new("t.script"), "expect hello\n").unwrap_err();
        assert_eq!(e, "t.script:1: expected a double-quoted text, got hello");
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
            e,
            "t.script:1: expect-save: expected FILE /POINTER VALUE, got 's.json round 6'"
        );
        let e = parse(Path::new("t.script"), "wait-turn now\n").unwrap_err();
        assert_eq!(e, "t.script:1: wait-turn takes no argument (got 'now')");
    }
}
