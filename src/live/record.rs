//! The host's record of who was attached when: attaches, detaches, take-overs, refusals
//! and the end, one JSON object a line (`at_ms` is Unix time in milliseconds), beside the
//! save's event log (`session-1.json` → `session-1.host.jsonl`). Part of a study's record.
//! A line that names a seat (`seat`, from 0, as in the event log) also carries its
//! `seat_name`.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::Serialize;

pub use crate::persist::record::Record;

#[derive(Serialize)]
struct Line<'a> {
    at_ms: u64,
    #[serde(flatten)]
    record: &'a Record,
}

/// The host's record beside a save: `session-1.json` records to `session-1.host.jsonl`.
pub fn record_path(save: &Path) -> PathBuf {
    save.with_extension("host.jsonl")
}

/// An open record (or none, when the session is not saved); each line is synced. Clones
/// write to the same file, a whole line at a time: the host loop, and the watchdog ending
/// the process from outside, which records the end itself (the loop no longer runs).
#[derive(Debug, Default, Clone)]
pub struct HostLog {
    file: Arc<Mutex<Option<File>>>,
    /// The seats' names in seat order, written beside a record's seat number.
    seat_names: Arc<Vec<String>>,
}

impl HostLog {
    pub fn open(path: Option<&Path>) -> Self {
        let file = path.and_then(|p| OpenOptions::new().create(true).append(true).open(p).ok());
        HostLog {
            file: Arc::new(Mutex::new(file)),
            seat_names: Arc::default(),
        }
    }

    /// This record with the seats' names (in seat order) beside their numbers.
    pub fn with_seat_names(self, names: Vec<String>) -> Self {
        HostLog {
            seat_names: Arc::new(names),
            ..self
        }
    }

    /// The line of `record`: `at_ms`, the record, and the name of the seat it names.
    pub fn line(&self, at_ms: u64, record: &Record) -> serde_json::Value {
        let mut value = serde_json::to_value(Line { at_ms, record }).expect("plain data");
        let seat = value.get("seat").and_then(serde_json::Value::as_u64);
        let name = seat.and_then(|s| self.seat_names.get(s as usize));
        if let (Some(name), Some(fields)) = (name, value.as_object_mut()) {
            fields.insert("seat_name".into(), name.clone().into());
        }
        value
    }

    /// Appends `record`. The end ([`Record::Ended`]) is the last line: the record is closed
    /// after it, and what a host still notices while the process ends (a client hanging up
    /// on its last message) is not written.
    pub fn write(&self, at_ms: u64, record: &Record) {
        // A writer that panicked left at worst a line unsynced: the file is still whole.
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = file.as_mut() {
            let mut line = serde_json::to_vec(&self.line(at_ms, record)).expect("plain data");
            line.push(b'\n');
            let written = f.write_all(&line).and_then(|()| f.sync_data()).is_ok();
            if !written || matches!(record, Record::Ended { .. }) {
                *file = None;
            }
        }
    }
}

/// Now, as Unix time in milliseconds (the record's `at_ms`).
pub fn now_ms() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// `HH:MM:SS` UTC of a Unix time in milliseconds.
pub fn clock(ms: u64) -> String {
    let s = ms / 1000;
    format!(
        "{:02}:{:02}:{:02} UTC",
        (s / 3600) % 24,
        (s / 60) % 60,
        s % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_naming_a_seat_carries_its_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.host.jsonl");
        let log = HostLog::open(Some(&path)).with_seat_names(vec!["Ana".into(), "Ben".into()]);
        log.write(
            1,
            &Record::Attached {
                seat: 1,
                uid: 1000,
                pid: None,
            },
        );
        log.write(
            2,
            &Record::Refused {
                seat: None,
                uid: 1000,
                why: "no".into(),
            },
        );
        log.write(3, &Record::Hosting { name: "p".into() });
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<serde_json::Value> = text
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        assert_eq!(lines[0]["seat"], 1);
        assert_eq!(lines[0]["seat_name"], "Ben");
        assert!(lines[1].get("seat_name").is_none(), "{}", lines[1]);
        assert!(lines[2].get("seat_name").is_none(), "{}", lines[2]);
        // A line still reads back as its record.
        let back: Record = serde_json::from_value(lines[0].clone()).unwrap();
        assert_eq!(
            back,
            Record::Attached {
                seat: 1,
                uid: 1000,
                pid: None
            }
        );
    }
}
