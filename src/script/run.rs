//! Playing a script: every directive goes through the console's own [`App`], fed by its
//! session thread or by a host ([`Stage`]), and every `expect` looks at a frame drawn into
//! an in-memory terminal.

use std::path::PathBuf;

use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;

use super::parse::{Directive, Script, DEFAULT_SIZE};
use crate::sim::probe::ProbeKind;
use crate::tui::app::{App, FlashKind, Msg};
use crate::tui::join::JoinError;
use crate::tui::{settle, view, Console};

/// Why a script stopped early, at `at` (`FILE:LINE`). A check or a wait that failed is
/// exit 1; a file that could not be written or read, or a `save` refused, exit 2.
#[derive(Debug, thiserror::Error)]
pub enum PlayError {
    #[error("{at}: expected \"{text}\" on the screen, which shows:\n{screen}")]
    NotShown {
        at: String,
        text: String,
        screen: String,
    },
    #[error("{at}: expected no \"{text}\" on the screen, which shows:\n{screen}")]
    Shown {
        at: String,
        text: String,
        screen: String,
    },
    #[error("{at}: expected round {want}, but round {now} is being played")]
    Round { at: String, want: usize, now: usize },
    /// `expect-save`: the field wanted (`POINTER = JSON`) and what the save holds there.
    #[error("{at}: expected {wanted} in {}, found {found}", file.display())]
    SaveField {
        at: String,
        wanted: String,
        file: PathBuf,
        found: String,
    },
    /// A wait (`what`: `wait-turn`, `wait-round N`) that cannot end.
    #[error("{at}: {what}: {why}")]
    Stuck {
        at: String,
        what: String,
        why: Stuck,
    },
    /// The host, for a seat played against it.
    #[error(transparent)]
    Host(#[from] JoinError),
    #[error("{at}: cannot write {}: {source}", path.display())]
    Write {
        at: String,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{at}: cannot read {}: {source}", path.display())]
    Read {
        at: String,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{at}: {} is not JSON: {source}", path.display())]
    NotJson {
        at: String,
        path: PathBuf,
        source: serde_json::Error,
    },
    /// A save that was refused or failed: why.
    #[error("{at}: {why}")]
    Save { at: String, why: String },
    /// A probe directive with no such probe on the screen, or an answer of the wrong
    /// length: what was wanted and what the screen shows.
    #[error("{at}: {why}, and the screen shows:\n{screen}")]
    Probe {
        at: String,
        why: String,
        screen: String,
    },
}

/// Why a wait cannot end.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Stuck {
    #[error("{seat}'s turn came at round {round}")]
    TurnCame { seat: String, round: usize },
    #[error("simulated play cannot go on at round {round} (paused, or a screen is open)")]
    CannotGoOn { round: usize },
    /// The host ended the session: what it said.
    #[error("{0}")]
    Ended(String),
    #[error("nothing came from the host in {secs} s (round {round})")]
    Silent { secs: u64, round: usize },
}

impl PlayError {
    pub fn code(&self) -> u8 {
        match self {
            PlayError::Write { .. }
            | PlayError::Read { .. }
            | PlayError::NotJson { .. }
            | PlayError::Save { .. } => 2,
            _ => 1,
        }
    }
}

pub(super) fn terminal(w: u16, h: u16) -> Terminal<TestBackend> {
    match Terminal::new(TestBackend::new(w, h)) {
        Ok(t) => t,
        Err(e) => match e {},
    }
}

/// The frame's text, each row with trailing spaces removed.
pub fn screen(terminal: &mut Terminal<TestBackend>, app: &App) -> String {
    if let Err(e) = terminal.draw(|f| view::draw(f, app)) {
        match e {}
    }
    let buf = terminal.backend().buffer();
    let area = buf.area;
    let mut out = String::new();
    for y in 0..area.height {
        let mut line = String::new();
        for x in 0..area.width {
            line.push_str(buf[(x, y)].symbol());
        }
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// What a script plays against: the console's own session ([`Console`]) or one seat of a
/// running host ([`Joined`](crate::tui::join::Joined), `play --join`). The directives are
/// played once, by [`play`], against either.
pub trait Stage {
    /// The console's state, as drawn and checked.
    fn app(&self) -> &App;
    /// A key, and everything it set off answered.
    fn press(&mut self, key: KeyEvent) -> Result<(), PlayError>;
    /// `tick MS`: time passing.
    fn tick(&mut self, ms: u64) -> Result<(), PlayError>;
    /// Whether the turn `wait-turn` waits for has come: a person's (this terminal's seat's,
    /// when joined).
    fn turn_came(&self) -> bool;
    /// Lets others play one step towards what `what` waits for (simulated seats here, the
    /// host's other seats when joined); an error naming `at` when play cannot go on.
    fn play_on(&mut self, at: &str, what: &str) -> Result<(), PlayError>;
    /// `save FILE`.
    fn save(&mut self, at: &str, path: &std::path::Path) -> Result<(), PlayError>;
}

impl Stage for Console<'_> {
    fn app(&self) -> &App {
        self.app
    }

    fn press(&mut self, key: KeyEvent) -> Result<(), PlayError> {
        self.app.handle(Msg::Key(key));
        settle(self.app, self.worker);
        Ok(())
    }

    fn tick(&mut self, ms: u64) -> Result<(), PlayError> {
        self.app.handle(Msg::Tick(ms));
        settle(self.app, self.worker);
        Ok(())
    }

    fn turn_came(&self) -> bool {
        self.app.human_seat().is_some()
    }

    /// One simulated step, a tick longer than the slowest pace.
    fn play_on(&mut self, at: &str, what: &str) -> Result<(), PlayError> {
        if let Some(seat) = self.app.human_seat() {
            return Err(PlayError::Stuck {
                at: at.into(),
                what: what.into(),
                why: Stuck::TurnCame {
                    seat: self.app.view().seats[seat].name.clone(),
                    round: self.app.view().round,
                },
            });
        }
        // A step is a round played or a probe answered.
        let at_step = |app: &App| {
            (
                app.view().round,
                app.view().probe.as_ref().map(|p| p.number),
            )
        };
        let (round, before) = (self.app.view().round, at_step(self.app));
        self.tick(10_000)?;
        if at_step(self.app) == before {
            return Err(PlayError::Stuck {
                at: at.into(),
                what: what.into(),
                why: Stuck::CannotGoOn { round },
            });
        }
        Ok(())
    }

    fn save(&mut self, at: &str, path: &std::path::Path) -> Result<(), PlayError> {
        self.app.request_save(Some(path.to_path_buf()));
        settle(self.app, self.worker);
        match (self.app.shown().flash.as_ref()).filter(|f| f.kind == FlashKind::Error) {
            Some(f) => Err(PlayError::Save {
                at: at.into(),
                why: f.text.clone(),
            }),
            None => Ok(()),
        }
    }
}

/// Lets play go on until `done` (or the session's end).
fn wait(
    stage: &mut impl Stage,
    at: &str,
    what: &str,
    done: impl Fn(&App) -> bool,
) -> Result<(), PlayError> {
    while !done(stage.app()) && !stage.app().view().finished() {
        stage.play_on(at, what)?;
    }
    Ok(())
}

/// Checks the frame `stage` draws now against `expect` / `expect-not`.
fn expect(
    term: &mut Terminal<TestBackend>,
    stage: &impl Stage,
    at: &str,
    text: &str,
    shown: bool,
) -> Result<(), PlayError> {
    let s = screen(term, stage.app());
    match (s.contains(text), shown) {
        (true, true) | (false, false) => Ok(()),
        (false, true) => Err(PlayError::NotShown {
            at: at.into(),
            text: text.into(),
            screen: s,
        }),
        (true, false) => Err(PlayError::Shown {
            at: at.into(),
            text: text.into(),
            screen: s,
        }),
    }
}

/// Plays `script` on `stage`; `Ok` at `quit`, at a quit key or at the end.
pub fn play(script: &Script, stage: &mut impl Stage) -> Result<(), PlayError> {
    let (w, h) = DEFAULT_SIZE;
    let mut term = terminal(w, h);
    for line in &script.lines {
        let at = format!("{}:{}", script.file.display(), line.number);
        match &line.directive {
            Directive::Size(w, h) => term = terminal(*w, *h),
            Directive::Key(key, times) => {
                for _ in 0..*times {
                    stage.press(key.event())?;
                    if stage.app().quit() {
                        break;
                    }
                }
            }
            Directive::Type(text) => {
                for c in text.chars() {
                    stage.press(KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE))?;
                }
            }
            Directive::Expect(text) => expect(&mut term, stage, &at, text, true)?,
            Directive::ExpectNot(text) => expect(&mut term, stage, &at, text, false)?,
            Directive::ExpectRound(n) => {
                let round = stage.app().view().round;
                if round != *n {
                    return Err(PlayError::Round {
                        at,
                        want: *n,
                        now: round,
                    });
                }
            }
            Directive::Snapshot(path) => {
                let s = screen(&mut term, stage.app());
                std::fs::write(path, s).map_err(|source| PlayError::Write {
                    at: at.clone(),
                    path: path.clone(),
                    source,
                })?;
            }
            Directive::Tick(ms) => stage.tick(*ms)?,
            Directive::WaitTurn => {
                while !stage.turn_came() && !stage.app().view().finished() {
                    stage.play_on(&at, "wait-turn")?;
                }
            }
            Directive::WaitRound(n) => {
                wait(stage, &at, &format!("wait-round {n}"), |a| {
                    a.view().round >= *n
                })?;
            }
            Directive::Save(path) => stage.save(&at, path)?,
            Directive::ExpectSave {
                file,
                pointer,
                value,
            } => expect_save(&at, file, pointer, value)?,
            Directive::ProbeWeights(_)
            | Directive::ProbeRanking(_)
            | Directive::ProbePrediction(_) => {
                let keys =
                    probe_keys(stage.app(), &line.directive).map_err(|why| PlayError::Probe {
                        at: at.clone(),
                        why,
                        screen: screen(&mut term, stage.app()),
                    })?;
                for key in keys {
                    stage.press(KeyEvent::new(key, KeyModifiers::NONE))?;
                }
            }
            Directive::Quit => return Ok(()),
        }
        if stage.app().quit() {
            return Ok(());
        }
    }
    Ok(())
}

/// The keys that answer the probe on `app`'s screen as a probe directive says, the way a
/// person would (the arrows, `a`/`b`, Backspace, Enter): so a script drives the probe's
/// screen and the rulebook as the keyboard does. `Err`: why it cannot.
fn probe_keys(app: &App, directive: &Directive) -> Result<Vec<KeyCode>, String> {
    let (word, kind) = match directive {
        Directive::ProbeWeights(_) => ("probe-weights", ProbeKind::Weights),
        Directive::ProbeRanking(_) => ("probe-ranking", ProbeKind::Ranking),
        _ => ("probe-prediction", ProbeKind::Prediction),
    };
    let Some(probe) = app.probe_on_screen().filter(|p| p.kind == kind) else {
        return Err(format!("{word}: no {} probe is on the screen", kind.name()));
    };
    let d = app.view().d;
    let cursor = app.probe_cursor();
    let items = if kind == ProbeKind::Prediction {
        probe.pairs.len()
    } else {
        d
    };
    let length = |n: usize| {
        if n == items {
            Ok(())
        } else {
            let what = if kind == ProbeKind::Prediction {
                "pair"
            } else {
                "feature"
            };
            Err(format!("{word}: {n} values for {items}, one per {what}"))
        }
    };
    let mut keys = vec![KeyCode::Up; items];
    let repeat = |keys: &mut Vec<KeyCode>, key, n: usize| keys.extend(std::iter::repeat_n(key, n));
    match directive {
        Directive::ProbeWeights(w) => {
            length(w.len())?;
            for (i, target) in w.iter().enumerate() {
                let now = cursor.weights.get(i).copied().unwrap_or(0.0);
                let steps = ((target - now) * 10.0).round() as i64;
                let key = if steps > 0 {
                    KeyCode::Right
                } else {
                    KeyCode::Left
                };
                repeat(&mut keys, key, steps.unsigned_abs() as usize);
                keys.push(KeyCode::Down);
            }
        }
        Directive::ProbeRanking(ranks) => {
            length(ranks.len())?;
            let mut order: Vec<usize> = (0..d).collect();
            order.sort_by_key(|&f| ranks[f]);
            repeat(&mut keys, KeyCode::Backspace, cursor.order.len());
            for f in order {
                repeat(&mut keys, KeyCode::Up, d);
                repeat(&mut keys, KeyCode::Down, f);
                keys.push(KeyCode::Right);
            }
        }
        Directive::ProbePrediction(choices) => {
            length(choices.len())?;
            for &(a, confidence) in choices {
                keys.push(KeyCode::Char(if a { 'a' } else { 'b' }));
                repeat(&mut keys, KeyCode::Left, 5);
                repeat(&mut keys, KeyCode::Right, usize::from(confidence - 50) / 10);
                keys.push(KeyCode::Down);
            }
        }
        _ => {}
    }
    keys.push(KeyCode::Enter);
    Ok(keys)
}

/// `expect-save FILE POINTER JSON`: the field of a save at a JSON pointer equals a value.
pub(super) fn expect_save(
    at: &str,
    file: &std::path::Path,
    pointer: &str,
    value: &serde_json::Value,
) -> Result<(), PlayError> {
    let text = std::fs::read(file).map_err(|source| PlayError::Read {
        at: at.into(),
        path: file.to_path_buf(),
        source,
    })?;
    let save: serde_json::Value =
        serde_json::from_slice(&text).map_err(|source| PlayError::NotJson {
            at: at.into(),
            path: file.to_path_buf(),
            source,
        })?;
    match save.pointer(pointer) {
        Some(found) if found == value => Ok(()),
        found => Err(PlayError::SaveField {
            at: at.into(),
            wanted: format!("{pointer} = {value}"),
            file: file.to_path_buf(),
            found: found.map_or_else(|| "nothing".into(), ToString::to_string),
        }),
    }
}
