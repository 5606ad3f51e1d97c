//! The host's record of who was attached when: attaches, detaches, take-overs, refusals
//! and the end, one JSON object a line (`at_ms` is Unix time in milliseconds), beside the
//! save's event log (`session-1.json` → `session-1.host.jsonl`). Part of a study's record.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

/// One line of the host's record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Record {
    Hosting {
        name: String,
    },
    Attached {
        seat: usize,
        uid: u32,
        pid: Option<u32>,
    },
    Detached {
        seat: usize,
        why: String,
    },
    /// A watcher attached (`tomteach join --watch`, a demo session).
    Watching {
        uid: u32,
        pid: Option<u32>,
    },
    TakenOver {
        seat: usize,
        uid: u32,
        pid: Option<u32>,
    },
    /// A hello or an action that was refused.
    Refused {
        seat: Option<usize>,
        uid: u32,
        why: String,
    },
    /// A client disconnected for what it sent (or for falling behind).
    Dropped {
        seat: Option<usize>,
        uid: u32,
        why: String,
    },
    SeatKind {
        seat: usize,
        simulated: bool,
    },
    Ended {
        why: String,
    },
}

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
}

impl HostLog {
    pub fn open(path: Option<&Path>) -> Self {
        let file = path.and_then(|p| OpenOptions::new().create(true).append(true).open(p).ok());
        HostLog {
            file: Arc::new(Mutex::new(file)),
        }
    }

    /// Appends `record`. The end ([`Record::Ended`]) is the last line: the record is closed
    /// after it, and what a host still notices while the process ends (a client hanging up
    /// on its last message) is not written.
    pub fn write(&self, at_ms: u64, record: &Record) {
        // A writer that panicked left at worst a line unsynced: the file is still whole.
        let mut file = self.file.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = file.as_mut() {
            let mut line = serde_json::to_vec(&Line { at_ms, record }).expect("plain data");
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
