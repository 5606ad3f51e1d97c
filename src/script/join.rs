//! `tomteach play --join NAME --seat S SCRIPT`: a script played as one participant
//! against a running host, through the join client's keys and screens. The directives
//! are the player's; `wait-turn` and `wait-round N` wait for the host (other seats, people
//! or simulated, play meanwhile), and `save` is refused (the host saves).

use std::time::{Duration, Instant};

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::parse::{Directive, Script, DEFAULT_SIZE};
use super::run::{expect_save, screen, terminal, PlayError};
use crate::tui::join::Joined;

/// How long a directive waits for the host.
const HOST_WAIT: Duration = Duration::from_secs(120);

fn gone(e: impl std::fmt::Display) -> PlayError {
    PlayError::Failed(e.to_string())
}

fn press(joined: &mut Joined, key: KeyEvent) -> Result<(), PlayError> {
    joined.key(key).map_err(gone)?;
    joined.settle(HOST_WAIT).map_err(gone)
}

/// Waits for the host until `done`, or fails naming what was awaited.
fn wait(
    joined: &mut Joined,
    at: &str,
    what: &str,
    done: impl Fn(&Joined) -> bool,
) -> Result<(), PlayError> {
    let start = Instant::now();
    while !done(joined) && !joined.app.view.finished() {
        if let Some(m) = &joined.ended {
            return Err(PlayError::Failed(format!("{at}: {what}: {m}")));
        }
        if start.elapsed() > HOST_WAIT {
            return Err(PlayError::Failed(format!(
                "{at}: {what}: nothing came from the host in {} s (round {})",
                HOST_WAIT.as_secs(),
                joined.app.view.round
            )));
        }
        joined.receive(Duration::from_millis(20)).map_err(gone)?;
    }
    Ok(())
}

pub fn play_joined(script: &Script, joined: &mut Joined) -> Result<(), PlayError> {
    let (w, h) = DEFAULT_SIZE;
    let mut term = terminal(w, h);
    for line in &script.lines {
        let at = format!("{}:{}", script.file.display(), line.number);
        match &line.directive {
            Directive::Size(w, h) => term = terminal(*w, *h),
            Directive::Key(key, times) => {
                for _ in 0..*times {
                    press(joined, key.event())?;
                }
            }
            Directive::Type(text) => {
                for c in text.chars() {
                    press(joined, KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE))?;
                }
            }
            Directive::Expect(text) => {
                let s = screen(&mut term, &joined.app);
                if !s.contains(text.as_str()) {
                    return Err(PlayError::Failed(format!(
                        "{at}: expected \"{text}\" on the screen, which shows:\n{s}"
                    )));
                }
            }
            Directive::ExpectNot(text) => {
                let s = screen(&mut term, &joined.app);
                if s.contains(text.as_str()) {
                    return Err(PlayError::Failed(format!(
                        "{at}: expected no \"{text}\" on the screen, which shows:\n{s}"
                    )));
                }
            }
            Directive::ExpectRound(n) => {
                if joined.app.view.round != *n {
                    return Err(PlayError::Failed(format!(
                        "{at}: expected round {n}, but round {} is being played",
                        joined.app.view.round
                    )));
                }
            }
            Directive::Snapshot(path) => {
                let s = screen(&mut term, &joined.app);
                std::fs::write(path, s).map_err(|e| {
                    PlayError::Input(format!("{at}: cannot write {}: {e}", path.display()))
                })?;
            }
            Directive::Tick(ms) => joined.tick(*ms),
            Directive::WaitTurn => {
                let seat = joined.seat;
                wait(joined, &at, "wait-turn", |j| {
                    j.app.view.current_seat() == Some(seat)
                })?;
            }
            Directive::WaitRound(n) => {
                wait(joined, &at, &format!("wait-round {n}"), |j| {
                    j.app.view.round >= *n
                })?;
            }
            Directive::Save(_) => {
                return Err(PlayError::Input(format!(
                    "{at}: save: a participant cannot save; the host saves the session"
                )))
            }
            Directive::ExpectSave {
                file,
                pointer,
                value,
            } => expect_save(&at, file, pointer, value)?,
            Directive::Quit => return Ok(()),
        }
        if joined.app.quit {
            return Ok(());
        }
    }
    Ok(())
}
