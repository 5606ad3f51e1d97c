//! The package's tables, built from a study directory: its protocol, its ledger, and each
//! team's `pages.jsonl`, `block-N.json` saves and `host.jsonl` (README, *Study data*).
//!
//! Each table's schema is written once, beside the code that fills it; [`Table::push`]
//! holds every row to it. A block's rows ([`BlockRows`], in `block_rows`) are made from
//! the block's history alone, so `study power` makes a simulated study's tables with the
//! same code.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

pub use super::block_rows::BlockRows;
use super::block_rows::{
    block_cells, block_fields, condition_field, numbers, participant, participant_key, team_key,
};
use super::{Cell, Field, Kind, Package, PackageError, Provenance, Table};
use crate::persist::ledger::{Entry, Ledger, Standing, Team};
use crate::persist::protocol::{self, Protocol};
use crate::persist::record::{Record, RecordLine};
use crate::persist::save::SaveFile;
use crate::sim::condition::Condition;
use crate::sim::questionnaire::Answer;
use crate::sim::walk::{Block, Page, Stage, WalkEvent};

/// Conditions separated by spaces.
fn conditions(c: &[Condition]) -> String {
    let n: Vec<&str> = c.iter().map(|c| c.name()).collect();
    n.join(" ")
}

/// A line of a team's `pages.jsonl`.
#[derive(Deserialize)]
struct PageLine {
    at_ms: u64,
    #[serde(flatten)]
    event: WalkEvent,
}

/// Reads a JSON Lines file (none: no lines), each line parsed as `T`, a bad one named.
fn lines<T: serde::de::DeserializeOwned>(path: &Path) -> Result<Vec<T>, PackageError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(source) => {
            return Err(PackageError::Read {
                path: path.to_path_buf(),
                source,
            })
        }
    };
    let mut out = Vec::new();
    for (i, raw) in text.split_inclusive('\n').enumerate() {
        let damaged = |problem: String| PackageError::Damaged {
            path: path.to_path_buf(),
            line: Some(i + 1),
            problem,
        };
        if !raw.ends_with('\n') {
            return Err(damaged("the last line is torn (written in part)".into()));
        }
        out.push(serde_json::from_str(raw).map_err(|e| damaged(e.to_string()))?);
    }
    Ok(out)
}

/// Each page of a team's walk with its number ([`crate::sim::walk::Walk::number`]).
fn numbered(stages: &[Stage]) -> Vec<(usize, &Page)> {
    let pages = stages.iter().flat_map(|s| match s {
        Stage::Pages { pages } => pages.as_slice(),
        Stage::Block(_) => &[],
    });
    pages.enumerate().collect()
}

fn blocks_of(stages: &[Stage]) -> Vec<Block> {
    (stages.iter())
        .filter_map(|s| match s {
            Stage::Block(b) => Some(*b),
            Stage::Pages { .. } => None,
        })
        .collect()
}

/// The tables of the study in `dir`, in the package's order.
pub fn build(dir: &Path, created_ms: u64) -> Result<Package, PackageError> {
    let protocol = Protocol::load(dir)?;
    let ledger = Ledger::load(dir)?;
    let provenance = Provenance {
        study: protocol.name.clone(),
        protocol_sha256: protocol::sha256(dir)?,
        seed: protocol.seed,
        created_ms,
    };
    let mut b = Builder::new(&protocol);
    for team in &ledger.teams {
        b.team(dir, &protocol, &ledger, team)?;
    }
    Ok(Package {
        provenance,
        tables: b.finish(),
    })
}

/// The tables as they fill, team by team.
struct Builder {
    seat_names: Vec<String>,
    people: Vec<bool>,
    teams: Table,
    participants: Table,
    blocks: Table,
    rows: BlockRows,
    questionnaires: Table,
    scores: Table,
    pages: Table,
    events: Table,
}

impl Builder {
    fn new(protocol: &Protocol) -> Builder {
        let seat_names = protocol.seat_names();
        let features: Vec<String> = (protocol.scenario.features.iter())
            .map(|f| f.name.clone())
            .collect();
        let standing = ["to_run", "running", "done", "aborted"];
        let teams = Table::new(
            "teams",
            "One row per team the ledger assigned: its slot of the order design and where it stands.",
            vec![
                Field::new("team", Kind::String, "The team's code (`T01`, …)."),
                Field::new("slot", Kind::Integer, "The team's slot of the design, from 1: slot s plays the design's order s, and an aborted team's slot goes to the next team."),
                Field::new("order", Kind::String, "The conditions in the order the team plays them, separated by spaces."),
                Field::new("dry_run", Kind::Boolean, "A rehearsal: every participant a bot (`study run --dry-run`)."),
                Field::new("standing", Kind::String, "Where the team stands.").values(standing),
                Field::new("assigned", Kind::Datetime, "When the ledger assigned the team its slot."),
                Field::new("started", Kind::Datetime, "When the team first started."),
                Field::new("ended", Kind::Datetime, "When the team completed or was aborted."),
                Field::new("why_aborted", Kind::String, "Why the team was aborted."),
                Field::new("protocol_sha256", Kind::String, "SHA-256 of `protocol.toml` when the team last started (empty in a ledger written before starts recorded it); the package's own is in datapackage.json."),
            ],
            vec!["team"],
            vec![],
        );
        let participants = Table::new(
            "participants",
            "One row per participant seat of every team (never a name: the key of names stays in the study directory).",
            vec![
                Field::new("participant", Kind::String, "The participant's code: the team's and the seat's (`T03-P1`)."),
                Field::new("team", Kind::String, "The team's code."),
                Field::new("seat", Kind::Integer, "The seat, from 0, as in the event logs."),
                Field::new("order", Kind::String, "The team's order of conditions, separated by spaces."),
                Field::new("consent", Kind::Boolean, "Agreed to take part; empty if never answered."),
                Field::new("completed", Kind::Boolean, "The team completed and the participant took part to the end."),
                Field::new("stood_in", Kind::Boolean, "The participant declined and a simulated teacher played the seat from then."),
            ],
            vec!["participant"],
            vec![team_key()],
        );
        let mut block_fields = block_fields();
        block_fields.extend([
            Field::new("rounds", Kind::Integer, "The block's rounds, as the protocol sets them."),
            Field::new("rounds_played", Kind::Integer, "The rounds the block's save holds played."),
            Field::new("target", Kind::String, "The block's target reward, the unit vector the teachers teach, in feature order, separated by spaces."),
            Field::new("seed", Kind::Integer, "The block's session seed (the protocol's)."),
            Field::new("trial", Kind::Integer, "The block's trial number, which draws its target and its prior: 1000 × (slot − 1) + block."),
            Field::new("started", Kind::Datetime, "When the block's session began."),
            Field::new("ended", Kind::Datetime, "When the block's session finished; empty if it did not."),
        ]);
        let blocks = Table::new(
            "blocks",
            "One row per block a team began: a session of its own in one condition.",
            block_fields,
            vec!["team", "block"],
            vec![team_key()],
        );
        let questionnaires = Table::new(
            "questionnaires",
            "One row per questionnaire item a participant answered (the last answer given, if they changed it).",
            vec![
                Field::new("participant", Kind::String, "The participant's code."),
                Field::new("team", Kind::String, "The team's code."),
                Field::new("page", Kind::Integer, "The questionnaire's page in the team's walk, from 0."),
                Field::new("block", Kind::Integer, "The block it follows; empty for a questionnaire that follows none."),
                condition_field("That block's condition; empty for a questionnaire that follows no block."),
                Field::new("position", Kind::Integer, "That block's place in the team's order, from 1."),
                Field::new("instrument", Kind::String, "The questionnaire (`tlx`, `trust`, `sus`, or the protocol's own)."),
                Field::new("item", Kind::Integer, "The item's number in the instrument, from 1."),
                Field::new("item_id", Kind::String, "The item's name (`mental`, `trust_1`, …)."),
                Field::new("response", Kind::Integer, "The point of the item's scale (a choice's number, from 1); empty for words."),
                Field::new("words", Kind::String, "A free-text item's answer, as written."),
                Field::new("response_ms", Kind::Integer, "From the item's showing to the answer; empty where it was not measured.").unit("ms"),
                Field::new("answered", Kind::Datetime, "When the answer was given."),
            ],
            vec!["participant", "page", "item"],
            vec![participant_key(), team_key()],
        );
        let scores = Table::new(
            "scores",
            "One row per questionnaire a participant handed in, with its score.",
            vec![
                Field::new("participant", Kind::String, "The participant's code."),
                Field::new("team", Kind::String, "The team's code."),
                Field::new("page", Kind::Integer, "The questionnaire's page in the team's walk, from 0."),
                Field::new("block", Kind::Integer, "The block it follows; empty for one that follows none."),
                condition_field("That block's condition."),
                Field::new("position", Kind::Integer, "That block's place in the team's order, from 1."),
                Field::new("practice", Kind::Boolean, "That block is the practice block."),
                Field::new("instrument", Kind::String, "The questionnaire."),
                Field::new("score", Kind::Number, "The instrument's score: raw TLX, the mean of the six subscales (0–100); trust, the mean of 12 items (1–7, items 1–5 reversed); SUS, 0–100; a protocol's own, the mean of its keyed scale answers. Empty when nothing scorable was answered."),
            ],
            vec!["participant", "page"],
            vec![participant_key(), team_key()],
        );
        let pages = Table::new(
            "pages",
            "One row per page a participant was shown: when they entered it and left it.",
            vec![
                Field::new("participant", Kind::String, "The participant's code."),
                Field::new("team", Kind::String, "The team's code."),
                Field::new("page", Kind::Integer, "The page's number in the team's walk, from 0."),
                Field::new("name", Kind::String, "The page (`consent`, `instructions`, `break`, `debrief`, or a questionnaire's instrument)."),
                Field::new("block", Kind::Integer, "For a questionnaire after a block, that block."),
                Field::new("entered", Kind::Datetime, "When the page was first shown."),
                Field::new("left", Kind::Datetime, "When the participant last left it; empty if they never did."),
                Field::new("duration_ms", Kind::Integer, "From entering to leaving.").unit("ms"),
                Field::new("how_left", Kind::String, "How they left it: answered or read by the participant, moved on by the experimenter, its time ran out, or the consent declined.")
                    .values(["participant", "experimenter", "timed_out", "declined"]),
            ],
            vec!["participant", "page"],
            vec![participant_key(), team_key()],
        );
        let events = Table::new(
            "events",
            "The team's record of attaches, drops, rejoins, refusals and stand-ins, from the host's record and the walk, in time order (user ids and process ids are left out).",
            vec![
                Field::new("team", Kind::String, "The team's code."),
                Field::new("number", Kind::Integer, "The event's place in the team's record, from 1."),
                Field::new("at", Kind::Datetime, "When."),
                Field::new("event", Kind::String, "What happened: `hosting`, `attached` (a terminal attached to the seat), `detached` (it went away: hung up, silent past the heartbeat, or the session ended), `taken_over`, `watching`, `refused` (an action or hello refused), `dropped` (a client cut off for what it sent), `seat_kind` (the seat switched between its participant and a simulated teacher), `stood_in` (a declining participant's seat given to a simulated teacher), `ended`, `resume`.")
                    .values(["hosting", "attached", "detached", "watching", "taken_over", "refused", "dropped", "seat_kind", "resume", "ended", "stood_in", "team_ended"]),
                Field::new("seat", Kind::Integer, "The seat it concerns, from 0."),
                Field::new("participant", Kind::String, "The participant in that seat."),
                Field::new("simulated", Kind::Boolean, "For `seat_kind`: the seat is now played by a simulated teacher."),
                Field::new("detail", Kind::String, "Why, in the host's words (a refusal's reason, a detach's cause), or the command that resumes the team."),
            ],
            vec!["team", "number"],
            vec![team_key()],
        );
        Builder {
            rows: BlockRows::new(&seat_names, &features),
            seat_names,
            people: protocol.seats.clone(),
            teams,
            participants,
            blocks,
            questionnaires,
            scores,
            pages,
            events,
        }
    }

    fn finish(self) -> Vec<Table> {
        vec![
            self.teams,
            self.participants,
            self.blocks,
            self.rows.answers,
            self.rows.statements,
            self.rows.rounds,
            self.rows.probes,
            self.questionnaires,
            self.scores,
            self.pages,
            self.events,
        ]
    }

    /// Adds team `team`'s rows.
    fn team(
        &mut self,
        dir: &Path,
        protocol: &Protocol,
        ledger: &Ledger,
        team: &Team,
    ) -> Result<(), PackageError> {
        let code = team.code.as_str();
        let tdir = crate::persist::ledger::team_dir(dir, code);
        let pages: Vec<PageLine> = lines(&tdir.join("pages.jsonl"))?;
        let host: Vec<RecordLine> = lines(&tdir.join("host.jsonl"))?;
        let stages = protocol.stages(&team.order);
        self.ledger_row(ledger, team);

        // Participants: their consent and whether they left.
        let mut consent: BTreeMap<usize, bool> = BTreeMap::new();
        let mut stood_in: BTreeMap<usize, bool> = BTreeMap::new();
        for p in &pages {
            match p.event {
                WalkEvent::Consented { seat, agree } => {
                    consent.insert(seat, agree);
                }
                WalkEvent::StoodIn { seat } => {
                    stood_in.insert(seat, true);
                }
                _ => {}
            }
        }
        let (names, people) = (self.seat_names.clone(), self.people.clone());
        let who = |seat: usize| participant(code, &names, &people, seat);
        for (seat, _) in people.iter().enumerate().filter(|(_, p)| **p) {
            let left = consent.get(&seat) == Some(&false);
            self.participants.push(vec![
                who(seat),
                Cell::text(code),
                Cell::int(seat),
                Cell::text(conditions(&team.order)),
                Cell::opt(consent.get(&seat).copied(), Cell::Bool),
                Cell::Bool(team.standing == Standing::Done && !left),
                Cell::Bool(stood_in.get(&seat).copied().unwrap_or(false)),
            ]);
        }

        // Blocks, from their saves.
        let mut began: BTreeMap<usize, u64> = BTreeMap::new();
        let mut ended: BTreeMap<usize, u64> = BTreeMap::new();
        for p in &pages {
            match p.event {
                WalkEvent::BlockBegins { number } => {
                    began.entry(number).or_insert(p.at_ms);
                }
                WalkEvent::BlockEnds { number } => {
                    ended.insert(number, p.at_ms);
                }
                _ => {}
            }
        }
        let all_blocks = blocks_of(&stages);
        for block in &all_blocks {
            let path = tdir.join(format!("block-{}.json", block.number));
            let bytes = match std::fs::read(&path) {
                Ok(b) => b,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => continue,
                Err(source) => return Err(PackageError::Read { path, source }),
            };
            let save: SaveFile =
                serde_json::from_slice(&bytes).map_err(|e| PackageError::Damaged {
                    path: path.clone(),
                    line: Some(e.line()),
                    problem: e.to_string(),
                })?;
            let s = &save.state;
            let mut row = block_cells(code, block);
            row.extend([
                Cell::int(block.rounds),
                Cell::int(s.round.min(block.rounds)),
                Cell::text(numbers(&s.target)),
                Cell::int(s.settings.seed),
                Cell::int(s.settings.trial),
                Cell::opt(began.get(&block.number).copied(), Cell::Time),
                Cell::opt(ended.get(&block.number).copied(), Cell::Time),
            ]);
            self.blocks.push(row);
            self.rows
                .add(code, block, &self.seat_names, &self.people, &s.history);
        }

        self.walk_rows(code, &stages, &all_blocks, &pages);
        self.event_rows(code, &pages, &host);
        Ok(())
    }

    fn ledger_row(&mut self, ledger: &Ledger, team: &Team) {
        let (mut assigned, mut started, mut ended, mut why) = (None, None, None, None);
        let mut protocol: Option<String> = None;
        for e in &ledger.entries {
            match e {
                Entry::Assigned { at_ms, team: t, .. } if *t == team.code => {
                    assigned = Some(*at_ms)
                }
                Entry::Started {
                    at_ms,
                    team: t,
                    protocol_sha256,
                } if *t == team.code => {
                    started = started.or(Some(*at_ms));
                    protocol = protocol_sha256.clone();
                }
                Entry::Completed { at_ms, team: t } if *t == team.code => ended = Some(*at_ms),
                Entry::Aborted {
                    at_ms,
                    team: t,
                    why: w,
                } if *t == team.code => {
                    ended = Some(*at_ms);
                    why = Some(w.clone());
                }
                _ => {}
            }
        }
        let standing = match team.standing {
            Standing::ToRun => "to_run",
            Standing::Running => "running",
            Standing::Done => "done",
            Standing::Aborted => "aborted",
        };
        self.teams.push(vec![
            Cell::text(&team.code),
            Cell::int(team.slot + 1),
            Cell::text(conditions(&team.order)),
            Cell::Bool(team.dry_run),
            Cell::text(standing),
            Cell::opt(assigned, Cell::Time),
            Cell::opt(started, Cell::Time),
            Cell::opt(ended, Cell::Time),
            Cell::opt(why, Cell::Text),
            Cell::opt(protocol, Cell::Text),
        ]);
    }

    /// `questionnaires`, `scores` and `pages`, from the walk's record.
    fn walk_rows(&mut self, code: &str, stages: &[Stage], blocks: &[Block], lines: &[PageLine]) {
        let numbered = numbered(stages);
        let block = |n: Option<usize>| n.and_then(|n| blocks.iter().find(|b| b.number == n));
        // Per (seat, page): first entered, last left, how; the last answer per item.
        struct Visit {
            entered: u64,
            left: Option<u64>,
            how: Option<&'static str>,
        }
        let mut visits: BTreeMap<(usize, usize), Visit> = BTreeMap::new();
        // (seat, page, item) → the last answer, its response time and when.
        type Given<'a> = (&'a Answer, Option<u64>, u64);
        let mut answers: BTreeMap<(usize, usize, usize), Given> = BTreeMap::new();
        let mut moved: BTreeMap<(usize, usize), &'static str> = BTreeMap::new();
        let mut declined: BTreeMap<usize, bool> = BTreeMap::new();
        for l in lines {
            match &l.event {
                WalkEvent::Entered { seat, page } => {
                    visits.entry((*seat, *page)).or_insert(Visit {
                        entered: l.at_ms,
                        left: None,
                        how: None,
                    });
                }
                WalkEvent::Advanced { seat, page } => {
                    moved.insert((*seat, *page), "experimenter");
                }
                WalkEvent::TimedOut { seat, page } => {
                    moved.insert((*seat, *page), "timed_out");
                }
                WalkEvent::Consented { seat, agree } => {
                    declined.insert(*seat, !agree);
                }
                WalkEvent::Left { seat, page } => {
                    if let Some(v) = visits.get_mut(&(*seat, *page)) {
                        v.left = Some(l.at_ms);
                        v.how = Some(match moved.remove(&(*seat, *page)) {
                            Some(how) => how,
                            None if declined.get(seat) == Some(&true) => "declined",
                            None => "participant",
                        });
                    }
                }
                WalkEvent::Responded {
                    seat,
                    page,
                    item,
                    value,
                    response_ms,
                } => {
                    answers.insert((*seat, *page, *item), (value, *response_ms, l.at_ms));
                }
                _ => {}
            }
        }
        let (names, people) = (self.seat_names.clone(), self.people.clone());
        let who = |seat: usize| participant(code, &names, &people, seat);
        for ((seat, number), v) in &visits {
            let Some((_, page)) = numbered.get(*number) else {
                continue;
            };
            let after = match page {
                Page::Questionnaire { block, .. } => *block,
                _ => None,
            };
            self.pages.push(vec![
                who(*seat),
                Cell::text(code),
                Cell::int(*number),
                Cell::text(page.name()),
                Cell::opt(after, Cell::int),
                Cell::Time(v.entered),
                Cell::opt(v.left, Cell::Time),
                Cell::opt(v.left.map(|l| l.saturating_sub(v.entered)), Cell::int),
                Cell::opt(v.how, Cell::text),
            ]);
            let Page::Questionnaire {
                instrument,
                block: b,
            } = page
            else {
                continue;
            };
            let b = block(*b);
            // The columns `questionnaires` and `scores` begin with: who, and the block.
            let page_cells = || {
                vec![
                    who(*seat),
                    Cell::text(code),
                    Cell::int(*number),
                    Cell::opt(b.map(|b| b.number), Cell::int),
                    Cell::opt(b.map(|b| b.condition.name()), Cell::text),
                    Cell::opt(b.and_then(|b| b.position), Cell::int),
                ]
            };
            let items = instrument.items();
            let given: Vec<Option<Answer>> = (0..items.len())
                .map(|i| answers.get(&(*seat, *number, i)).map(|a| a.0.clone()))
                .collect();
            for (i, item) in items.iter().enumerate() {
                let Some((value, ms, at)) = answers.get(&(*seat, *number, i)) else {
                    continue;
                };
                let (response, words) = match value {
                    Answer::Point(x) => (Cell::Int(i64::from(*x)), Cell::Missing),
                    Answer::Words(w) => (Cell::Missing, Cell::text(w)),
                };
                let mut row = page_cells();
                row.extend([
                    Cell::text(instrument.name()),
                    Cell::int(i + 1),
                    Cell::text(item.id.as_ref()),
                    response,
                    words,
                    Cell::opt(*ms, Cell::int),
                    Cell::Time(*at),
                ]);
                self.questionnaires.push(row);
            }
            // A questionnaire is handed in when the participant leaves it themselves.
            if v.how == Some("participant") {
                let score = instrument.score(&given).ok().flatten();
                let mut row = page_cells();
                row.extend([
                    Cell::opt(b.map(|b| b.practice), Cell::Bool),
                    Cell::text(instrument.name()),
                    Cell::opt(score, Cell::num),
                ]);
                self.scores.push(row);
            }
        }
    }

    /// `events`: the host's record and the walk's stand-ins and end, in time order.
    fn event_rows(&mut self, code: &str, pages: &[PageLine], host: &[RecordLine]) {
        let (names, people) = (self.seat_names.clone(), self.people.clone());
        let who = |seat: Option<usize>| {
            seat.map_or(Cell::Missing, |s| participant(code, &names, &people, s))
        };
        let mut rows: Vec<(u64, &'static str, Option<usize>, Cell, Cell)> = Vec::new();
        for l in host {
            let (event, seat, simulated, detail) = match &l.record {
                Record::Hosting { .. } => ("hosting", None, None, None),
                Record::Attached { seat, .. } => ("attached", Some(*seat), None, None),
                Record::Detached { seat, why } => ("detached", Some(*seat), None, Some(why)),
                Record::Watching { .. } => ("watching", None, None, None),
                Record::TakenOver { seat, .. } => ("taken_over", Some(*seat), None, None),
                Record::Refused { seat, why, .. } => ("refused", *seat, None, Some(why)),
                Record::Dropped { seat, why, .. } => ("dropped", *seat, None, Some(why)),
                Record::SeatKind { seat, simulated } => {
                    ("seat_kind", Some(*seat), Some(*simulated), None)
                }
                Record::Resume { command } => ("resume", None, None, Some(command)),
                Record::Ended { why } => ("ended", None, None, Some(why)),
            };
            rows.push((
                l.at_ms,
                event,
                seat,
                Cell::opt(simulated, Cell::Bool),
                Cell::opt(detail, Cell::text),
            ));
        }
        for l in pages {
            match &l.event {
                WalkEvent::StoodIn { seat } => rows.push((
                    l.at_ms,
                    "stood_in",
                    Some(*seat),
                    Cell::Missing,
                    Cell::Missing,
                )),
                WalkEvent::Ended { why } => {
                    rows.push((l.at_ms, "team_ended", None, Cell::Missing, Cell::text(why)))
                }
                _ => {}
            }
        }
        // Stable: lines of one file at the same millisecond keep their order.
        rows.sort_by_key(|r| r.0);
        for (i, (at, event, seat, simulated, detail)) in rows.into_iter().enumerate() {
            self.events.push(vec![
                Cell::text(code),
                Cell::int(i + 1),
                Cell::Time(at),
                Cell::text(event),
                Cell::opt(seat, Cell::int),
                who(seat),
                simulated,
                detail,
            ]);
        }
    }
}
