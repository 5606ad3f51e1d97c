//! A study's team on a host (`tomteach study run`): the team's walk through its pages and
//! blocks ([`Walk`], whose rulebook decides every participant's action first), and its
//! files in the study directory, `DIR/teams/CODE/`:
//!
//! * `walk.json` — where the walk stands, rewritten atomically after every change, so a
//!   team resumes where it stopped;
//! * `pages.jsonl` — every page entered and left, every consent, every questionnaire
//!   answer with its response time, every stand-in, each with the host's clock (`at_ms`),
//!   appended and synced line by line;
//! * `block-N.json` — block `N`'s save (and its event log beside it), as any session's;
//! * `host.jsonl` — the host's record of attaches, detaches and refusals.
//!
//! When the walk is over the ledger records the team as completed, or aborted with why.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use super::record::now_ms;
use crate::atomic::{write_atomic, write_private};
use crate::persist::ledger::{Entry, Ledger, Team};
use crate::persist::protocol::Protocol;
use crate::sim::session::{Actor, Intent, Refusal, SeatKind, SessionConfig};
use crate::sim::walk::{Block, PageView, Routed, Stage, Walk, WalkEvent, WalkState};

pub use crate::persist::ledger::team_dir;

/// The walk's file, as saved.
#[derive(Serialize, Deserialize)]
struct WalkFile {
    team: String,
    state: WalkState,
}

/// One line of `pages.jsonl`.
#[derive(Serialize)]
struct PageLine<'a> {
    at_ms: u64,
    #[serde(flatten)]
    event: &'a WalkEvent,
}

/// Why a team cannot be run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("cannot read {}: {source}", path.display())]
    Unreadable {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}: {problem} (it is never rewritten: restore it from a backup)", path.display())]
    Damaged { path: PathBuf, problem: String },
    #[error("cannot write {}: {source}", path.display())]
    Unwritable {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// A study team's place, for the experimenter's overview.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOverview {
    /// The team's code (`T03`).
    pub team: String,
    /// Where the walk is: "pages before block 1 of 5", "block 2 of 5 · tom2 · position 1",
    /// "finished".
    pub stage: String,
    /// Whether a block is being played (else the team is on pages, or over).
    pub playing: bool,
    /// Each seat: its page's name (`consent`, `tlx`, …) and for how many milliseconds it
    /// has been on it; `None` for a simulated seat or one done with the stage's pages.
    pub pages: Vec<Option<(String, u64)>>,
}

/// A team's walk and its files.
pub struct TeamRun {
    study: PathBuf,
    protocol: Protocol,
    team: Team,
    dir: PathBuf,
    walk: Walk,
    /// When each seat entered the page it is on (the overview's clock).
    entered: Vec<Option<Instant>>,
    /// A file of the team's could not be written: the host ends the team with this.
    broken: Option<String>,
    /// What each seat's participant would be called on the others' screens, from the
    /// study's key of names.
    shown: Vec<Option<String>>,
}

/// The study's key of names, `DIR/names.json` (mode 0600): each participant's code and the
/// name they gave to be called by. Nothing else of the study holds a name.
pub const NAMES: &str = "names.json";

/// The longest name a participant may give.
const NAME_CHARS: usize = 32;

fn read_names(study: &Path) -> Result<BTreeMap<String, String>, StudyError> {
    let path = study.join(NAMES);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text).map_err(|e| StudyError::Damaged {
            path,
            problem: e.to_string(),
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(BTreeMap::new()),
        Err(source) => Err(StudyError::Unreadable { path, source }),
    }
}

impl TeamRun {
    /// Team `team` of the study in `study`: its saved walk, or a new one.
    pub fn open(study: &Path, protocol: Protocol, team: Team) -> Result<TeamRun, StudyError> {
        // A damaged key of names is refused before anyone joins, not found out later.
        read_names(study)?;
        let dir = team_dir(study, &team.code);
        let stages = protocol.stages(&team.order);
        let names = protocol.seat_names();
        let path = dir.join("walk.json");
        let walk = match std::fs::read_to_string(&path) {
            Ok(text) => {
                let damaged = |problem: String| StudyError::Damaged {
                    path: path.clone(),
                    problem,
                };
                let file: WalkFile =
                    serde_json::from_str(&text).map_err(|e| damaged(e.to_string()))?;
                if file.team != team.code {
                    return Err(damaged(format!("it is team {}'s", file.team)));
                }
                Walk::restore(stages, names, protocol.declined, file.state).map_err(damaged)?
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                std::fs::create_dir_all(&dir).map_err(|source| StudyError::Unwritable {
                    path: dir.clone(),
                    source,
                })?;
                let (walk, events) = Walk::new(stages, names, &protocol.seats, protocol.declined);
                let mut run = TeamRun::with(study, protocol, team, dir, walk);
                run.record(&events);
                return match run.broken.take() {
                    Some(why) => Err(StudyError::Unwritable {
                        path: run.dir.join("pages.jsonl"),
                        source: std::io::Error::other(why),
                    }),
                    None => Ok(run),
                };
            }
            Err(source) => return Err(StudyError::Unreadable { path, source }),
        };
        Ok(TeamRun::with(study, protocol, team, dir, walk))
    }

    fn with(study: &Path, protocol: Protocol, team: Team, dir: PathBuf, walk: Walk) -> Self {
        let seats = protocol.seats.len();
        let names = read_names(study).unwrap_or_default();
        let shown = (protocol.seat_names().iter())
            .map(|s| names.get(&format!("{}-{s}", team.code)).cloned())
            .collect();
        TeamRun {
            shown,
            study: study.to_path_buf(),
            protocol,
            team,
            dir,
            walk,
            entered: vec![Some(Instant::now()); seats],
            broken: None,
        }
    }

    pub fn walk(&self) -> &Walk {
        &self.walk
    }

    pub fn code(&self) -> &str {
        &self.team.code
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    pub fn protocol(&self) -> &Protocol {
        &self.protocol
    }

    /// Why the team's files could not be written, if they could not.
    pub fn broken(&self) -> Option<&str> {
        self.broken.as_deref()
    }

    /// What seat `seat`'s terminal shows of the walk; whom it waits for by the names they
    /// gave, where they gave one.
    pub fn page_for(&self, seat: usize) -> Option<PageView> {
        let mut page = self.walk.page_for(seat)?;
        if let PageView::Waiting { for_whom, .. } = &mut page {
            let codes = self.protocol.seat_names();
            for who in for_whom.iter_mut() {
                let s = codes.iter().position(|c| c == who);
                if let Some(name) = s.and_then(|s| self.shown[s].clone()) {
                    *who = name;
                }
            }
        }
        Some(page)
    }

    /// Participant `seat` would be called `name` on the others' screens: kept in the
    /// study's key of names (`names.json`, mode 0600) under their code.
    pub fn name_seat(&mut self, seat: usize, name: &str) -> Result<(), String> {
        let name = name.trim();
        if !self.joinable(seat) {
            return Err("only a participant's seat takes a name".into());
        }
        if name.is_empty()
            || name.chars().count() > NAME_CHARS
            || name.chars().any(char::is_control)
        {
            return Err(format!("a name is 1 to {NAME_CHARS} printable characters"));
        }
        let code = format!("{}-{}", self.team.code, self.protocol.seat_names()[seat]);
        let mut names = read_names(&self.study).map_err(|e| e.to_string())?;
        names.insert(code, name.to_string());
        let json = serde_json::to_vec_pretty(&names).expect("names serialize");
        let path = self.study.join(NAMES);
        write_private(&path, &json).map_err(|e| format!("{}: {e}", path.display()))?;
        self.shown[seat] = Some(name.to_string());
        Ok(())
    }

    /// The block whose session the host holds: the one being played, else the next, else
    /// the last (the walk's last pages follow it).
    pub fn block_now(&self) -> Block {
        let stages = self.walk.stages();
        let block = |s: &Stage| match s {
            Stage::Block(b) => Some(*b),
            Stage::Pages { .. } => None,
        };
        let at = self.walk.state().stage.min(stages.len());
        (stages[at..].iter().find_map(block))
            .or_else(|| stages.iter().rev().find_map(block))
            .expect("a checked protocol has a block")
    }

    /// Block `number`'s save.
    pub fn block_save(&self, number: usize) -> PathBuf {
        self.dir.join(format!("block-{number}.json"))
    }

    /// Block `block`'s session settings: the protocol's, with a simulated teacher in the
    /// seat of every participant who left the team, and (a dry run) of every bot.
    pub fn block_config(&self, block: &Block) -> SessionConfig {
        let mut config = self.protocol.block_config(block, self.team.slot);
        for (s, seat) in config.seats.iter_mut().enumerate() {
            if self.stood_in(s) {
                seat.kind = SeatKind::Simulated;
            }
        }
        config
    }

    /// Whether a simulated teacher plays participant seat `seat`'s steps: its participant
    /// left, or this is a dry run (its participants are bots).
    pub fn stood_in(&self, seat: usize) -> bool {
        let person = self.protocol.seats.get(seat).copied().unwrap_or(false);
        person && (self.walk.has_left(seat) || self.team.dry_run)
    }

    /// Whether seat `seat` has a participant still in the team (who may join it, even
    /// while a simulated teacher plays its steps).
    pub fn joinable(&self, seat: usize) -> bool {
        matches!(self.walk.state().seats.get(seat), Some(Some(w)) if !w.left)
    }

    /// Decides `actor`'s `intent` with the walk's rulebook; what the walk did is
    /// recorded before this returns.
    pub fn act(&mut self, actor: Actor, intent: Intent) -> Result<Routed, Refusal> {
        let routed = self.walk.act(actor, intent)?;
        if let Routed::Walked(events) = &routed {
            self.record(events);
        }
        Ok(routed)
    }

    /// The block's session is finished; the walk goes on.
    pub fn block_done(&mut self) -> Result<Vec<WalkEvent>, Refusal> {
        let events = self.walk.block_done()?;
        self.record(&events);
        Ok(events)
    }

    /// When the next page of text with a time runs out (a seat's page entered that many
    /// seconds ago), if any is up.
    pub fn timeout_due(&self) -> Option<Instant> {
        (0..self.entered.len())
            .filter_map(|s| Some(self.entered[s]? + Duration::from_secs(self.walk.timeout_s(s)?)))
            .min()
    }

    /// Every seat whose page of text ran out of time moves on.
    pub fn time_out_due(&mut self) -> Vec<WalkEvent> {
        let now = Instant::now();
        let due: Vec<usize> = (0..self.entered.len())
            .filter(|&s| {
                let up = self.entered[s].zip(self.walk.timeout_s(s));
                up.is_some_and(|(at, secs)| at + Duration::from_secs(secs) <= now)
            })
            .collect();
        let events: Vec<WalkEvent> = due
            .into_iter()
            .flat_map(|s| self.walk.time_out(s))
            .collect();
        self.record(&events);
        events
    }

    /// The experimenter moves the participants on pages of text to the next page.
    pub fn advance(&mut self) -> Vec<WalkEvent> {
        let events = self.walk.advance();
        self.record(&events);
        events
    }

    /// The experimenter ends the team.
    pub fn end(&mut self, why: &str) -> Vec<WalkEvent> {
        let events = self.walk.end(why);
        self.record(&events);
        events
    }

    /// Writes what the walk did: its lines in `pages.jsonl`, the walk's state, and the
    /// ledger's record of the team's end.
    fn record(&mut self, events: &[WalkEvent]) {
        if events.is_empty() {
            return;
        }
        for e in events {
            if let WalkEvent::Entered { seat, .. } = e {
                self.entered[*seat] = Some(Instant::now());
            }
        }
        if let Err(e) = self.write(events) {
            self.broken.get_or_insert(e);
        }
    }

    fn write(&self, events: &[WalkEvent]) -> Result<(), String> {
        let at_ms = now_ms();
        let path = self.dir.join("pages.jsonl");
        let mut lines = String::new();
        for event in events {
            let line =
                serde_json::to_string(&PageLine { at_ms, event }).expect("a walk event serializes");
            lines.push_str(&line);
            lines.push('\n');
        }
        let append = || -> std::io::Result<()> {
            let mut f = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&path)?;
            f.write_all(lines.as_bytes())?;
            f.sync_all()
        };
        let shown = |p: &Path, e: &dyn std::fmt::Display| format!("{}: {e}", p.display());
        append().map_err(|e| shown(&path, &e))?;
        let file = WalkFile {
            team: self.team.code.clone(),
            state: self.walk.state().clone(),
        };
        let walk = self.dir.join("walk.json");
        let json = serde_json::to_vec_pretty(&file).expect("a walk serializes");
        write_atomic(&walk, &json).map_err(|e| shown(&walk, &e))?;
        let end = events.iter().find_map(|e| match e {
            WalkEvent::Finished => Some(Entry::Completed {
                at_ms,
                team: self.team.code.clone(),
            }),
            WalkEvent::Ended { why } => Some(Entry::Aborted {
                at_ms,
                team: self.team.code.clone(),
                why: why.clone(),
            }),
            _ => None,
        });
        if let Some(entry) = end {
            let mut ledger = Ledger::load(&self.study).map_err(|e| e.to_string())?;
            ledger
                .append(&self.study, entry)
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// The team's place, for the experimenter's overview.
    pub fn overview(&self) -> StudyOverview {
        let stages = self.walk.stages();
        let at = self.walk.state().stage;
        let blocks = (stages.iter())
            .filter(|s| matches!(s, Stage::Block(_)))
            .count();
        let stage = match (&self.walk.state().ended, stages.get(at)) {
            (Some(why), _) => format!("ended: {why}"),
            (None, None) => "finished".to_string(),
            (None, Some(Stage::Block(b))) => format!(
                "block {} of {blocks} · {}{}",
                b.number,
                b.condition.name(),
                match b.position {
                    Some(p) => format!(" · position {p}"),
                    None => " · practice".to_string(),
                }
            ),
            (None, Some(Stage::Pages { .. })) => {
                let done = stages[..at]
                    .iter()
                    .filter(|s| matches!(s, Stage::Block(_)))
                    .count();
                match done {
                    0 => format!("pages before block 1 of {blocks}"),
                    n => format!("pages after block {n} of {blocks}"),
                }
            }
        };
        let pages = (self.walk.seat_pages().into_iter().enumerate())
            .map(|(s, page)| {
                let since = self.entered[s].map_or(0, |t| t.elapsed().as_millis() as u64);
                page.map(|p| (p.to_string(), since))
            })
            .collect();
        StudyOverview {
            team: self.team.code.clone(),
            stage,
            playing: self.walk.block().is_some(),
            pages,
        }
    }
}
