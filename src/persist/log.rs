//! The event log: append-only JSON Lines beside a save, one [`Event`] a line, each line
//! written and synced to disk as it happens, so a power cut loses at most the event in flight.
//! A line that names a seat (`seat`, from 0, as in the save) also carries its `seat_name`,
//! for whoever reads the log; the save's events do not (its format keeps its indices), and
//! reading a line back ignores the name.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::sim::session::{event_seat, Event};

/// The log of a save: `session-1.json` logs to `session-1.events.jsonl`.
pub fn log_path(save: &Path) -> PathBuf {
    save.with_extension("events.jsonl")
}

/// An open event log.
#[derive(Debug)]
pub struct EventLog {
    path: PathBuf,
    file: File,
}

impl EventLog {
    /// Opens (creating if needed) the log for appending.
    pub fn open(path: &Path) -> std::io::Result<Self> {
        let file = OpenOptions::new().create(true).append(true).open(path)?;
        Ok(EventLog {
            path: path.to_path_buf(),
            file,
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends the events, each as one line, synced after each; `seat_names` are the
    /// seats' names in seat order.
    pub fn append(&mut self, events: &[Event], seat_names: &[&str]) -> std::io::Result<()> {
        for event in events {
            let mut line =
                serde_json::to_vec(&line_of(event, seat_names)).map_err(std::io::Error::other)?;
            line.push(b'\n');
            self.file.write_all(&line)?;
            self.file.sync_data()?;
        }
        Ok(())
    }
}

/// The log's line for `event`: the event, and the name of the seat it names beside the
/// seat's number.
pub fn line_of(event: &Event, seat_names: &[&str]) -> serde_json::Value {
    let mut value = serde_json::to_value(event).unwrap_or(serde_json::Value::Null);
    let name = event_seat(event).and_then(|s| seat_names.get(s));
    if let (Some(name), Some(fields)) = (name, value.as_object_mut()) {
        fields.insert("seat_name".into(), (*name).into());
    }
    value
}

/// An event log that could not be read back; the message names the file and the line.
#[derive(Debug, thiserror::Error)]
pub enum LogError {
    #[error("{}: cannot read the event log: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Line `line` (from 1) is not an event.
    #[error("{}:{line}: not an event: {source}", path.display())]
    NotAnEvent {
        path: PathBuf,
        line: usize,
        #[source]
        source: serde_json::Error,
    },
}

/// Reads a log back: the events, or the 1-based line that is not an event.
pub fn read(path: &Path) -> Result<Vec<Event>, LogError> {
    let text = std::fs::read_to_string(path).map_err(|source| LogError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l).map_err(|source| LogError::NotAnEvent {
                path: path.to_path_buf(),
                line: i + 1,
                source,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_that_is_not_an_event_is_named_by_its_number() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.events.jsonl");
        std::fs::write(&path, "\n{\"not\": \"an event\"}\n").unwrap();
        let e = read(&path).unwrap_err();
        assert!(
            matches!(&e, LogError::NotAnEvent { path: p, line: 2, .. } if *p == path),
            "{e:?}"
        );
        assert!(
            e.to_string()
                .starts_with(&format!("{}:2: not an event: ", path.display())),
            "{e}"
        );
        let missing = dir.path().join("none.events.jsonl");
        assert!(matches!(read(&missing), Err(LogError::Read { path, .. }) if path == missing));
    }
}
