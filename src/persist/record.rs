//! The host's record (`session-1.host.jsonl`, a study team's `host.jsonl`): what each of
//! its lines says. The host writes it as it runs; a study's data package reads it back
//! ([`super::package`]).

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
    /// The command that resumes this session as it was hosted (every flag it needs).
    Resume {
        command: String,
    },
    Ended {
        why: String,
    },
}

/// A line of the record as read back: its time (Unix ms) and what it records.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct RecordLine {
    pub at_ms: u64,
    #[serde(flatten)]
    pub record: Record,
}
