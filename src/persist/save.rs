//! The save format (docs/contracts.md): versioned JSON holding everything needed to resume a session
//! bit-identically.
//!
//! The top level is `format` (`"tomteach-save"`), `version` (this reader writes and reads
//! [`VERSION`]), `saved_by` (the program version), `scenario` (feature names and the task
//! card), then the session's state: `settings` (the session configuration), `target` (a
//! unit vector), `learner`
//! (`particles`, a list of unit vectors, and `weights`, with the belief's absorbed
//! constraints, history key, step size and counters), `seats` (in seat order: `name`,
//! `kind`, `rationality`, `model` in teacher conditions, and the seat's generator state),
//! `round`, `pending` (the step the session waits for), `generators` (the learner's,
//! statements' and metrics' generator states), `round_statements`, `history` (every event:
//! the oriented constraints with issuer, query or statement, answer, agreement with the
//! target and response time) and `metrics` (per round: `alignment`, `model_emd`, …).
//!
//! Readers take the fields by name, in any order (saves written before the scenario moved
//! ahead of the settings read as before).
//!
//! Floats are written by serde_json in their shortest round-trip form and read back exactly
//! (the `float_roundtrip` feature), so a resumed session continues bit for bit.

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::sim::scenario::Scenario;
use crate::sim::session::{Session, SessionState};

/// The value of the `format` field.
pub const FORMAT: &str = "tomteach-save";
/// The format version this program writes; it reads every version up to this one.
pub const VERSION: u64 = 1;

/// A save file's contents: a header (the format, its version, the program that wrote it and
/// the scenario played) beside the session's state, whose fields are the file's own
/// (flattened), so the save holds everything a [`SessionState`] holds, by construction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SaveFile {
    pub format: String,
    pub version: u64,
    pub saved_by: String,
    pub scenario: Scenario,
    #[serde(flatten)]
    pub state: SessionState,
}

impl SaveFile {
    /// The save of a session played on `scenario`.
    pub fn of(session: &Session, scenario: &Scenario) -> Self {
        SaveFile {
            format: FORMAT.into(),
            version: VERSION,
            saved_by: env!("CARGO_PKG_VERSION").into(),
            scenario: scenario.clone(),
            state: session.snapshot(),
        }
    }
}

/// A save that could not be written or was refused; the message names the file and says
/// what is wrong. A refused file is never overwritten.
#[derive(Debug, Error)]
pub enum SaveError {
    #[error("{}: cannot read the save: {source}", path.display())]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: cannot write the save: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: the file is empty, not a tomteach save", path.display())]
    Empty { path: PathBuf },
    #[error("{}: truncated save: the JSON ends early (line {line}, column {column})", path.display())]
    Truncated {
        path: PathBuf,
        line: usize,
        column: usize,
    },
    #[error("{}: corrupted save: invalid JSON at line {line}, column {column}", path.display())]
    Corrupted {
        path: PathBuf,
        line: usize,
        column: usize,
    },
    #[error("{}: not a tomteach save ({what})", path.display())]
    Foreign { path: PathBuf, what: String },
    #[error(
        "{}: save format version {version} is newer than this tomteach reads (up to {VERSION}); use a newer tomteach",
        path.display()
    )]
    Future { path: PathBuf, version: u64 },
    #[error("{}: damaged save: {what}", path.display())]
    Damaged { path: PathBuf, what: String },
}

fn json_error(path: &Path, e: &serde_json::Error) -> SaveError {
    let path = path.to_path_buf();
    let (line, column) = (e.line(), e.column());
    match e.classify() {
        serde_json::error::Category::Eof => SaveError::Truncated { path, line, column },
        _ => SaveError::Corrupted { path, line, column },
    }
}

/// Reads a save and checks it; the contents and the restored session.
pub fn load(path: &Path) -> Result<(SaveFile, Session), SaveError> {
    let bytes = fs::read(path).map_err(|source| SaveError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(SaveError::Empty {
            path: path.to_path_buf(),
        });
    }
    let foreign = |what: String| SaveError::Foreign {
        path: path.to_path_buf(),
        what,
    };
    // The JSON first, to tell a damaged file from a foreign or future one.
    let value: serde_json::Value =
        serde_json::from_slice(&bytes).map_err(|e| json_error(path, &e))?;
    let Some(header) = value.as_object() else {
        return Err(foreign("not a JSON object".into()));
    };
    match header.get("format") {
        Some(serde_json::Value::String(f)) if f == FORMAT => {}
        Some(other) => {
            return Err(foreign(format!("its format is {other}, not \"{FORMAT}\"")));
        }
        None => return Err(foreign(format!("no \"format\": \"{FORMAT}\" field"))),
    }
    let version = match header.get("version") {
        Some(serde_json::Value::Number(n)) => n.as_u64().filter(|v| *v >= 1),
        _ => None,
    };
    let damaged = |what: String| SaveError::Damaged {
        path: path.to_path_buf(),
        what,
    };
    match version {
        None => return Err(damaged("\"version\" is not a positive integer".into())),
        Some(v) if v > VERSION => {
            return Err(SaveError::Future {
                path: path.to_path_buf(),
                version: v,
            })
        }
        Some(_) => {}
    }
    let file: SaveFile = serde_json::from_slice(&bytes).map_err(|e| damaged(e.to_string()))?;
    if file.scenario.features.len() != file.state.settings.d {
        return Err(damaged(format!(
            "the scenario has {} features but the settings have d = {}",
            file.scenario.features.len(),
            file.state.settings.d
        )));
    }
    let session = Session::restore(file.state.clone()).map_err(|e| damaged(e.to_string()))?;
    Ok((file, session))
}

/// Saves a session atomically.
pub fn write(path: &Path, session: &Session, scenario: &Scenario) -> Result<(), SaveError> {
    let json =
        serde_json::to_vec(&SaveFile::of(session, scenario)).map_err(|e| SaveError::Write {
            path: path.to_path_buf(),
            source: std::io::Error::other(e),
        })?;
    crate::atomic::write_atomic(path, &json).map_err(|source| SaveError::Write {
        path: path.to_path_buf(),
        source,
    })
}
