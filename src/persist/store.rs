//! A save and its event log kept up to date as a session goes: after every step the new
//! events are appended to the log and the save is rewritten atomically.

use std::path::{Path, PathBuf};

use super::log::{log_path, EventLog};
use super::save::{self, SaveError};
use crate::sim::scenario::Scenario;
use crate::sim::session::{Event, Session};

/// Where one session is saved.
#[derive(Debug)]
pub struct Store {
    path: PathBuf,
    log: EventLog,
}

impl Store {
    /// Saves to `path`, its log beside it.
    pub fn open(path: &Path) -> Result<Self, SaveError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| SaveError::Write {
                path: path.to_path_buf(),
                source,
            })?;
        }
        let log = EventLog::open(&log_path(path)).map_err(|source| SaveError::Write {
            path: log_path(path),
            source,
        })?;
        Ok(Store {
            path: path.to_path_buf(),
            log,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Logs `events` and rewrites the save of `session`, played on `scenario`.
    pub fn record(
        &mut self,
        session: &Session,
        scenario: &Scenario,
        events: &[Event],
    ) -> Result<(), SaveError> {
        let names: Vec<&str> = session
            .seats()
            .iter()
            .map(|s| s.spec.name.as_str())
            .collect();
        self.log
            .append(events, &names)
            .map_err(|source| SaveError::Write {
                path: self.log.path().to_path_buf(),
                source,
            })?;
        save::write(&self.path, session, scenario)
    }

    /// Moves to a new save (a restarted session).
    pub fn switch(&mut self, path: &Path) -> Result<(), SaveError> {
        *self = Store::open(path)?;
        Ok(())
    }
}
