//! Playing a script: every directive goes through the console's own [`App`], fed by its
//! session thread or by a host ([`Stage`]), and every `expect` looks at a frame drawn into
//! an in-memory terminal.

use std::fmt;

use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;

use super::parse::{Directive, Script, DEFAULT_SIZE};
use crate::tui::app::{App, FlashKind, Msg};
use crate::tui::{settle, view, Console};

/// Why a script stopped early.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlayError {
    /// An `expect` (or a wait) did not hold (exit 1).
    Failed(String),
    /// A file could not be written (exit 2).
    Input(String),
}

impl PlayError {
    pub fn code(&self) -> u8 {
        match self {
            PlayError::Failed(_) => 1,
            PlayError::Input(_) => 2,
        }
    }
}

impl fmt::Display for PlayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PlayError::Failed(m) | PlayError::Input(m) => f.write_str(m),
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
            return Err(PlayError::Failed(format!(
                "{at}: {what}: {}'s turn came at round {}",
                self.app.view.seats[seat].name, self.app.view.round
            )));
        }
        let round = self.app.view.round;
        self.tick(10_000)?;
        if self.app.view.round == round {
            return Err(PlayError::Failed(format!(
                "{at}: {what}: simulated play cannot go on at round {round} (paused, or a screen is open)"
            )));
        }
        Ok(())
    }

    fn save(&mut self, at: &str, path: &std::path::Path) -> Result<(), PlayError> {
        self.app.request_save(Some(path.to_path_buf()));
        settle(self.app, self.worker);
        match (self.app.shown.flash.as_ref()).filter(|f| f.kind == FlashKind::Error) {
            Some(f) => Err(PlayError::Input(format!("{at}: {}", f.text))),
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
    while !done(stage.app()) && !stage.app().view.finished() {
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
        (false, true) => Err(PlayError::Failed(format!(
            "{at}: expected \"{text}\" on the screen, which shows:\n{s}"
        ))),
        (true, false) => Err(PlayError::Failed(format!(
            "{at}: expected no \"{text}\" on the screen, which shows:\n{s}"
        ))),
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
                    if stage.app().quit {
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
                let round = stage.app().view.round;
                if round != *n {
                    return Err(PlayError::Failed(format!(
                        "{at}: expected round {n}, but round {round} is being played"
                    )));
                }
            }
            Directive::Snapshot(path) => {
                let s = screen(&mut term, stage.app());
                std::fs::write(path, s).map_err(|e| {
                    PlayError::Input(format!("{at}: cannot write {}: {e}", path.display()))
                })?;
            }
            Directive::Tick(ms) => stage.tick(*ms)?,
            Directive::WaitTurn => {
                while !stage.turn_came() && !stage.app().view.finished() {
                    stage.play_on(&at, "wait-turn")?;
                }
            }
            Directive::WaitRound(n) => {
                wait(stage, &at, &format!("wait-round {n}"), |a| {
                    a.view.round >= *n
                })?;
            }
            Directive::Save(path) => stage.save(&at, path)?,
            Directive::ExpectSave {
                file,
                pointer,
                value,
            } => expect_save(&at, file, pointer, value)?,
            Directive::Quit => return Ok(()),
        }
        if stage.app().quit {
            return Ok(());
        }
    }
    Ok(())
}

/// `expect-save FILE POINTER JSON`: the field of a save at a JSON pointer equals a value.
pub(super) fn expect_save(
    at: &str,
    file: &std::path::Path,
    pointer: &str,
    value: &serde_json::Value,
) -> Result<(), PlayError> {
    let text = std::fs::read(file)
        .map_err(|e| PlayError::Input(format!("{at}: cannot read {}: {e}", file.display())))?;
    let save: serde_json::Value = serde_json::from_slice(&text)
        .map_err(|e| PlayError::Input(format!("{at}: {} is not JSON: {e}", file.display())))?;
    match save.pointer(pointer) {
        Some(found) if found == value => Ok(()),
        found => Err(PlayError::Failed(format!(
            "{at}: expected {pointer} = {value} in {}, found {}",
            file.display(),
            found.map_or_else(|| "nothing".into(), ToString::to_string)
        ))),
    }
}
