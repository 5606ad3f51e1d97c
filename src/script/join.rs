//! `tomteach play --join NAME --seat S SCRIPT`: a script played as one participant
//! against a running host, through the join client's keys and screens ([`Joined`] as a
//! [`Stage`] of the one interpreter, [`super::run::play`]). `wait-turn` and `wait-round N`
//! wait for the host (other seats, people or simulated, play meanwhile), and `save` is
//! refused (the host saves).

use std::time::{Duration, Instant};

use ratatui::crossterm::event::KeyEvent;

use super::run::{PlayError, Stage, Stuck};
use crate::tui::app::App;
use crate::tui::join::Joined;

/// How long a directive waits for the host.
const HOST_WAIT: Duration = Duration::from_secs(120);

impl Stage for Joined {
    fn app(&self) -> &App {
        &self.app
    }

    fn press(&mut self, key: KeyEvent) -> Result<(), PlayError> {
        self.key(key)?;
        Ok(self.settle(HOST_WAIT)?)
    }

    fn tick(&mut self, ms: u64) -> Result<(), PlayError> {
        Joined::tick(self, ms);
        Ok(())
    }

    fn turn_came(&self) -> bool {
        self.app.view().current_seat() == Some(self.seat)
    }

    /// Waits for the host's next message.
    fn play_on(&mut self, at: &str, what: &str) -> Result<(), PlayError> {
        let start = Instant::now();
        loop {
            if let Some(m) = &self.ended {
                return Err(PlayError::Stuck {
                    at: at.into(),
                    what: what.into(),
                    why: Stuck::Ended(m.clone()),
                });
            }
            if start.elapsed() > HOST_WAIT {
                return Err(PlayError::Stuck {
                    at: at.into(),
                    what: what.into(),
                    why: Stuck::Silent {
                        secs: HOST_WAIT.as_secs(),
                        round: self.app.view().round,
                    },
                });
            }
            if self.receive(Duration::from_millis(20))? {
                return Ok(());
            }
        }
    }

    fn save(&mut self, at: &str, _: &std::path::Path) -> Result<(), PlayError> {
        Err(PlayError::Save {
            at: at.into(),
            why: "save: a participant cannot save; the host saves the session".into(),
        })
    }
}
