//! Playing a script: every directive goes through the console's own [`App`] and worker,
//! and every `expect` looks at a frame drawn into an in-memory terminal.

use std::fmt;

use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;

use super::parse::{Directive, Script, DEFAULT_SIZE};
use crate::live::worker::Worker;
use crate::tui::app::{App, FlashKind, Msg};
use crate::tui::{settle, view};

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

fn press(app: &mut App, worker: &mut Worker, key: KeyEvent) {
    app.handle(Msg::Key(key));
    settle(app, worker);
}

/// Lets simulated seats play, one step a tick, until `done`; fails if play cannot go on.
fn wait(
    app: &mut App,
    worker: &mut Worker,
    at: &str,
    what: &str,
    done: impl Fn(&App) -> bool,
) -> Result<(), PlayError> {
    while !done(app) && !app.view.finished() {
        if app.human_seat().is_some() {
            return Err(PlayError::Failed(format!(
                "{at}: {what}: {}'s turn came at round {}",
                app.view.seats[app.human_seat().unwrap_or(0)].name,
                app.view.round
            )));
        }
        let round = app.view.round;
        // Longer than the slowest pace, so every tick takes one simulated step.
        app.handle(Msg::Tick(10_000));
        settle(app, worker);
        if app.view.round == round {
            return Err(PlayError::Failed(format!(
                "{at}: {what}: simulated play cannot go on at round {round} (paused, or a screen is open)"
            )));
        }
    }
    Ok(())
}

/// Plays `script` on a started console; `Ok` at `quit`, at a quit key or at the end.
pub fn play(script: &Script, app: &mut App, worker: &mut Worker) -> Result<(), PlayError> {
    let (w, h) = DEFAULT_SIZE;
    let mut term = terminal(w, h);
    settle(app, worker);
    for line in &script.lines {
        let at = format!("{}:{}", script.file.display(), line.number);
        match &line.directive {
            Directive::Size(w, h) => term = terminal(*w, *h),
            Directive::Key(key, times) => {
                for _ in 0..*times {
                    press(app, worker, key.event());
                    if app.quit {
                        break;
                    }
                }
            }
            Directive::Type(text) => {
                for c in text.chars() {
                    press(
                        app,
                        worker,
                        KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE),
                    );
                }
            }
            Directive::Expect(text) => {
                let s = screen(&mut term, app);
                if !s.contains(text.as_str()) {
                    return Err(PlayError::Failed(format!(
                        "{at}: expected \"{text}\" on the screen, which shows:\n{s}"
                    )));
                }
            }
            Directive::ExpectNot(text) => {
                let s = screen(&mut term, app);
                if s.contains(text.as_str()) {
                    return Err(PlayError::Failed(format!(
                        "{at}: expected no \"{text}\" on the screen, which shows:\n{s}"
                    )));
                }
            }
            Directive::ExpectRound(n) => {
                if app.view.round != *n {
                    return Err(PlayError::Failed(format!(
                        "{at}: expected round {n}, but round {} is being played",
                        app.view.round
                    )));
                }
            }
            Directive::Snapshot(path) => {
                let s = screen(&mut term, app);
                std::fs::write(path, s).map_err(|e| {
                    PlayError::Input(format!("{at}: cannot write {}: {e}", path.display()))
                })?;
            }
            Directive::Tick(ms) => {
                app.handle(Msg::Tick(*ms));
                settle(app, worker);
            }
            Directive::WaitTurn => {
                wait(app, worker, &at, "wait-turn", |a| a.human_seat().is_some())?;
            }
            Directive::WaitRound(n) => {
                wait(app, worker, &at, &format!("wait-round {n}"), |a| {
                    a.view.round >= *n
                })?;
            }
            Directive::Save(path) => {
                app.request_save(Some(path.clone()));
                settle(app, worker);
                if let Some(f) = app
                    .shown
                    .flash
                    .as_ref()
                    .filter(|f| f.kind == FlashKind::Error)
                {
                    return Err(PlayError::Input(format!("{at}: {}", f.text)));
                }
            }
            Directive::ExpectSave {
                file,
                pointer,
                value,
            } => expect_save(&at, file, pointer, value)?,
            Directive::Quit => return Ok(()),
        }
        if app.quit {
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
