//! A study's ledger: `DIR/ledger.jsonl`, one JSON record a line, appended and never
//! rewritten. It assigns each new team the next slot of the order design (team slot `s`
//! plays the design's order `s`, see [`crate::sim::design::Design::order`]), and records
//! when a team starts, completes or is aborted; an aborted team's slot goes to the next
//! team, so the design stays balanced.
//!
//! A damaged ledger (a torn last line, a line edited by hand into something it cannot be)
//! is refused with its line, never silently rewritten: what the study has done is read
//! from it alone.

use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::sim::condition::Condition;

/// The ledger's file in a study directory.
pub const LEDGER: &str = "ledger.jsonl";

/// A team's directory in a study directory: its walk, pages, blocks and host record.
pub fn team_dir(study: &Path, code: &str) -> PathBuf {
    study.join("teams").join(code)
}

/// One line of the ledger.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Entry {
    /// Team `team` takes slot `slot` of the design, whose order is `order`; `dry_run` for
    /// a rehearsal with bots.
    Assigned {
        at_ms: u64,
        team: String,
        slot: usize,
        order: Vec<Condition>,
        dry_run: bool,
    },
    /// Team `team` starts, or continues after a stop, under the protocol whose
    /// `protocol.toml` has SHA-256 `protocol_sha256` (absent in ledgers written before it
    /// was recorded).
    Started {
        at_ms: u64,
        team: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        protocol_sha256: Option<String>,
    },
    Completed {
        at_ms: u64,
        team: String,
    },
    /// The team ended before its last page: its slot is free for the next team.
    Aborted {
        at_ms: u64,
        team: String,
        why: String,
    },
}

/// Where a team stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standing {
    /// Assigned, not started.
    ToRun,
    /// Started (or resumed), not finished.
    Running,
    Done,
    Aborted,
}

impl Standing {
    pub fn name(self) -> &'static str {
        match self {
            Standing::ToRun => "to run",
            Standing::Running => "running",
            Standing::Done => "done",
            Standing::Aborted => "aborted",
        }
    }
}

/// A team as the ledger has it.
#[derive(Debug, Clone, PartialEq)]
pub struct Team {
    pub code: String,
    pub slot: usize,
    pub order: Vec<Condition>,
    pub dry_run: bool,
    pub standing: Standing,
}

/// The teams of a study, read from its ledger.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ledger {
    pub teams: Vec<Team>,
    /// Every line, in order (each team's times are here).
    pub entries: Vec<Entry>,
    /// Lines in the file.
    lines: usize,
}

/// A ledger that cannot be read or written.
#[derive(Debug, thiserror::Error)]
pub enum LedgerError {
    #[error("cannot read {}: {source}", path.display())]
    Unreadable {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}, line {line}: {problem} (the ledger is never rewritten: restore it from a backup, or remove the line by hand knowing what it recorded)", path.display())]
    Damaged {
        path: PathBuf,
        line: usize,
        problem: Damage,
    },
    #[error("cannot write {}: {source}", path.display())]
    Unwritable {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// What is wrong with a line of the ledger.
#[derive(Debug, thiserror::Error)]
pub enum Damage {
    #[error("the last line is torn (written in part, without its newline)")]
    Torn,
    #[error("not a ledger record: {0}")]
    NotARecord(serde_json::Error),
    #[error("team {0} is assigned twice")]
    Twice(String),
    #[error("slot {slot} is already team {holder}'s")]
    SlotTaken { slot: usize, holder: String },
    #[error("team {0} was never assigned")]
    Unknown(String),
    #[error("team {team} is {} already", .standing.name())]
    Over { team: String, standing: Standing },
}

impl Ledger {
    /// Reads `dir/ledger.jsonl` (no file: no team yet), checking every line.
    pub fn load(dir: &Path) -> Result<Ledger, LedgerError> {
        let path = dir.join(LEDGER);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
            Err(source) => return Err(LedgerError::Unreadable { path, source }),
        };
        let damaged = |line, problem| LedgerError::Damaged {
            path: path.clone(),
            line,
            problem,
        };
        let mut ledger = Ledger::default();
        let lines: Vec<&str> = text.split_inclusive('\n').collect();
        for (i, raw) in lines.iter().enumerate() {
            if !raw.ends_with('\n') {
                return Err(damaged(i + 1, Damage::Torn));
            }
            let entry: Entry =
                serde_json::from_str(raw).map_err(|e| damaged(i + 1, Damage::NotARecord(e)))?;
            ledger.apply(entry).map_err(|d| damaged(i + 1, d))?;
        }
        ledger.lines = lines.len();
        Ok(ledger)
    }

    /// Takes `entry` into the teams, refusing one that cannot follow what came before.
    fn apply(&mut self, entry: Entry) -> Result<(), Damage> {
        self.take(entry.clone())?;
        self.entries.push(entry);
        Ok(())
    }

    fn take(&mut self, entry: Entry) -> Result<(), Damage> {
        match entry {
            Entry::Assigned {
                team,
                slot,
                order,
                dry_run,
                ..
            } => {
                if self.teams.iter().any(|t| t.code == team) {
                    return Err(Damage::Twice(team));
                }
                let holder =
                    (self.teams.iter()).find(|t| t.slot == slot && t.standing != Standing::Aborted);
                if let Some(h) = holder {
                    return Err(Damage::SlotTaken {
                        slot,
                        holder: h.code.clone(),
                    });
                }
                self.teams.push(Team {
                    code: team,
                    slot,
                    order,
                    dry_run,
                    standing: Standing::ToRun,
                });
            }
            Entry::Started { team, .. } => self.move_to(&team, Standing::Running)?,
            Entry::Completed { team, .. } => self.move_to(&team, Standing::Done)?,
            Entry::Aborted { team, .. } => self.move_to(&team, Standing::Aborted)?,
        }
        Ok(())
    }

    fn move_to(&mut self, code: &str, standing: Standing) -> Result<(), Damage> {
        let team = (self.teams.iter_mut())
            .find(|t| t.code == code)
            .ok_or_else(|| Damage::Unknown(code.to_string()))?;
        if matches!(team.standing, Standing::Done | Standing::Aborted) {
            return Err(Damage::Over {
                team: code.to_string(),
                standing: team.standing,
            });
        }
        team.standing = standing;
        Ok(())
    }

    /// The slot the next team takes: the lowest slot an aborted team left and no team
    /// took since, else the next unused one.
    pub fn next_slot(&self) -> usize {
        let live =
            |s: usize| (self.teams.iter()).any(|t| t.slot == s && t.standing != Standing::Aborted);
        (0..).find(|&s| !live(s)).unwrap_or(0)
    }

    /// The next team's code: `T01`, `T02`, … by the number of teams assigned.
    pub fn next_code(&self) -> String {
        format!("T{:02}", self.teams.len() + 1)
    }

    /// How many teams stand at `standing`.
    pub fn count(&self, standing: Standing) -> usize {
        self.teams.iter().filter(|t| t.standing == standing).count()
    }

    /// Appends `entry` to `dir/ledger.jsonl` (one write of the whole line, then fsync) once
    /// it follows what the ledger holds.
    pub fn append(&mut self, dir: &Path, entry: Entry) -> Result<(), LedgerError> {
        let path = dir.join(LEDGER);
        let mut line = serde_json::to_string(&entry).expect("a ledger entry serializes");
        line.push('\n');
        let line_no = self.lines + 1;
        self.clone()
            .apply(entry.clone())
            .map_err(|problem| LedgerError::Damaged {
                path: path.clone(),
                line: line_no,
                problem,
            })?;
        let write = || -> std::io::Result<()> {
            let mut f = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&path)?;
            f.write_all(line.as_bytes())?;
            f.sync_all()
        };
        write().map_err(|source| LedgerError::Unwritable {
            path: path.clone(),
            source,
        })?;
        self.apply(entry).expect("checked above");
        self.lines += 1;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assigned(team: &str, slot: usize) -> Entry {
        Entry::Assigned {
            at_ms: 0,
            team: team.into(),
            slot,
            order: vec![Condition::Evr, Condition::Tom2],
            dry_run: false,
        }
    }

    #[test]
    fn an_aborted_teams_slot_goes_to_the_next_team() {
        let dir = tempfile::tempdir().unwrap();
        let mut l = Ledger::load(dir.path()).unwrap();
        assert_eq!((l.next_slot(), l.next_code()), (0, "T01".to_string()));
        l.append(dir.path(), assigned("T01", 0)).unwrap();
        l.append(dir.path(), assigned("T02", 1)).unwrap();
        let started = Entry::Started {
            at_ms: 1,
            team: "T01".into(),
            protocol_sha256: None,
        };
        l.append(dir.path(), started).unwrap();
        let aborted = Entry::Aborted {
            at_ms: 2,
            team: "T01".into(),
            why: "consent declined".into(),
        };
        l.append(dir.path(), aborted).unwrap();
        assert_eq!(l.next_slot(), 0);
        assert_eq!(l.next_code(), "T03");
        l.append(dir.path(), assigned("T03", 0)).unwrap();
        assert_eq!(l.next_slot(), 2);
        // What was appended reads back the same.
        assert_eq!(Ledger::load(dir.path()).unwrap(), l);
        assert_eq!(l.count(Standing::Aborted), 1);
        assert_eq!(l.count(Standing::ToRun), 2);
    }

    #[test]
    fn a_damaged_ledger_is_refused_with_its_line_and_left_as_it_is() {
        let dir = tempfile::tempdir().unwrap();
        let mut l = Ledger::default();
        l.append(dir.path(), assigned("T01", 0)).unwrap();
        let path = dir.path().join(LEDGER);
        let good = std::fs::read_to_string(&path).unwrap();
        // A torn last line.
        std::fs::write(&path, format!("{good}{{\"event\":\"started\",\"te")).unwrap();
        let e = Ledger::load(dir.path()).unwrap_err().to_string();
        assert!(e.contains("line 2: the last line is torn"), "{e}");
        assert!(std::fs::read_to_string(&path).unwrap().ends_with("\"te"));
        // A line edited into another team's slot.
        let taken = serde_json::to_string(&assigned("T02", 0)).unwrap();
        std::fs::write(&path, format!("{good}{taken}\n")).unwrap();
        let e = Ledger::load(dir.path()).unwrap_err().to_string();
        assert!(e.contains("line 2: slot 0 is already team T01's"), "{e}");
        // Not a record at all.
        std::fs::write(&path, format!("{good}hello\n")).unwrap();
        let e = Ledger::load(dir.path()).unwrap_err().to_string();
        assert!(e.contains("line 2: not a ledger record"), "{e}");
    }

    #[test]
    fn an_entry_that_cannot_follow_is_not_written() {
        let dir = tempfile::tempdir().unwrap();
        let mut l = Ledger::default();
        let done = Entry::Completed {
            at_ms: 0,
            team: "T09".into(),
        };
        let e = l.append(dir.path(), done).unwrap_err().to_string();
        assert!(e.contains("team T09 was never assigned"), "{e}");
        assert!(!dir.path().join(LEDGER).exists());
    }
}
