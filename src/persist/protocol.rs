//! A study's protocol: `DIR/protocol.toml`, what every team of the study does, in order
//! (`tomteach study init` writes the paper's four-condition design; README, *Running a
//! study*, shows it whole).
//!
//! It names the team's seats (people and simulated teachers), the scenario, the rounds
//! of a block, the conditions and the order design that counterbalances them across teams
//! ([`crate::sim::design`]), the planned number of teams, how each block's target is
//! chosen, the pages every participant goes through (consent, instructions, a practice
//! block, the condition blocks with questionnaires after each, breaks, a debrief; each
//! page's text from a file beside the protocol), and what happens when a participant
//! declines consent or drops out. [`Protocol::load`] checks all of it before anyone is
//! touched: every problem names the file and, where it has one, the line.

use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use crate::core::statement::{PolicyError, StatementPolicy};
use crate::sim::condition::Condition;
use crate::sim::design::{Design, OrderDesign};
use crate::sim::probe::{Schedule, ScheduleError};
pub use crate::sim::questionnaire::Instrument;
use crate::sim::scenario::{line_of, Scenario, ScenarioError};
use crate::sim::session::{SeatSpec, SessionConfig, SessionError};
pub use crate::sim::walk::Declined;
use crate::sim::walk::{self, Block, Stage, TextKind};

/// The protocol's file in a study directory.
pub const PROTOCOL: &str = "protocol.toml";

/// SHA-256 of `dir/protocol.toml`'s bytes, in hex: which protocol a team ran under (the
/// ledger records it at every start) and which a data package was made with.
pub fn sha256(dir: &Path) -> Result<String, ProtocolError> {
    let file = dir.join(PROTOCOL);
    let bytes = std::fs::read(&file).map_err(|e| ProtocolError {
        file: file.clone(),
        line: None,
        problem: Problem::Unreadable(e),
    })?;
    Ok(sha256_hex(&bytes))
}

/// SHA-256 of `bytes`, in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    let digest = sha2::Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// A page of the protocol, in the order every participant meets it.
#[derive(Debug, Clone, PartialEq)]
pub enum Page {
    Consent {
        text: String,
    },
    Instructions {
        text: String,
        timeout_s: Option<u64>,
    },
    /// A block not analysed, in `condition`.
    Practice {
        condition: Condition,
        rounds: usize,
    },
    /// The condition blocks, in the team's order, each followed by `after`.
    Blocks {
        after: Vec<Instrument>,
    },
    Questionnaire {
        instrument: Instrument,
    },
    /// `timeout_s`: the page moves on by itself that many seconds after it is shown.
    Break {
        text: String,
        timeout_s: Option<u64>,
    },
    Debrief {
        text: String,
        timeout_s: Option<u64>,
    },
}

/// What happens while a participant who hung up is away.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Dropout {
    /// The team waits (the overview counts the time).
    Wait,
    /// A simulated teacher takes the seat after this many seconds (its rows flagged).
    Simulate { after_s: u64 },
    /// The team ends.
    End,
}

/// How each block's target `x*` is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Targets {
    /// A new target per block, drawn from the study's seed, so that learning does not carry
    /// over from one block to the next.
    Drawn,
    /// The scenario's own target in every block.
    Fixed,
}

/// A checked protocol.
#[derive(Debug, Clone)]
pub struct Protocol {
    pub name: String,
    pub scenario: Scenario,
    pub seed: u64,
    /// Each seat of a team: `true` for a person, `false` for a simulated teacher.
    pub seats: Vec<bool>,
    pub rounds: usize,
    pub turns_per_seat: usize,
    pub particles: Option<usize>,
    pub budget: usize,
    /// How many statements each hand-off sends, in the statement conditions (the
    /// budget's `fixed:u` unless the protocol says otherwise).
    pub statements: StatementPolicy,
    /// The probes of every block, practice included ([`crate::sim::probe`]; none unless
    /// the protocol's `[team]` says `probes`).
    pub probes: Schedule,
    pub conditions: Vec<Condition>,
    pub order: OrderDesign,
    pub design: Design,
    /// The teams planned (a whole number of the design's rounds).
    pub teams: usize,
    pub targets: Targets,
    pub pages: Vec<Page>,
    pub declined: Declined,
    pub dropout: Dropout,
}

/// A protocol that cannot be run: the file, the line where there is one, and what to write.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {problem}", file.display(), line.map_or_else(String::new, |l| format!(", line {l}")))]
pub struct ProtocolError {
    pub file: PathBuf,
    pub line: Option<usize>,
    pub problem: Problem,
}

/// What is wrong in a protocol.
#[derive(Debug, thiserror::Error)]
pub enum Problem {
    #[error("cannot read it: {0}")]
    Unreadable(std::io::Error),
    #[error("{}", .0.message().trim_end())]
    Toml(Box<toml::de::Error>),
    #[error("`name` is empty")]
    NoName,
    #[error("scenario `{0}` is neither built in (table, abstract) nor a file beside the protocol")]
    NoScenario(String),
    #[error("{0}")]
    Scenario(Box<ScenarioError>),
    #[error("seat `{0}`: write \"person\" or \"sim\"")]
    SeatKind(String),
    #[error("a team needs at least one person seat (write \"person\" in `seats`)")]
    NoPerson,
    #[error("`{0}` must be at least 1")]
    Zero(&'static str),
    #[error("a within-team design needs at least 2 conditions (found {0})")]
    TooFewConditions(usize),
    #[error("condition `{0}` is listed twice")]
    Repeated(Condition),
    #[error("`order = \"fixed\"` needs `orders`, each order every condition once")]
    NoOrders,
    #[error("`orders` is only read with `order = \"fixed\"`")]
    OrdersUnused,
    #[error("order {0} is not every condition once: {1}")]
    NotAnOrder(usize, String),
    #[error(
        "{teams} teams do not fill whole rounds of the {design} design ({len} orders): write {} or {}",
        (teams / len).max(1) * len,
        (teams / len + 1) * len
    )]
    Unbalanced {
        teams: usize,
        design: &'static str,
        len: usize,
    },
    #[error("`statements`: {0}")]
    Statements(PolicyError),
    #[error("`probes`: {0}")]
    Probes(ScheduleError),
    #[error("page kind `{0}` is not one of consent, instructions, practice, blocks, questionnaire, break, debrief")]
    PageKind(String),
    #[error("a `{kind}` page needs `{field}`")]
    Missing {
        kind: &'static str,
        field: &'static str,
    },
    #[error("a `{kind}` page has no `{field}`")]
    Unused {
        kind: &'static str,
        field: &'static str,
    },
    #[error("text file {} is missing: write it beside the protocol, or change `text`", .0.display())]
    NoText(PathBuf),
    #[error("instrument `{0}` is neither built in (tlx, trust, sus) nor defined in an [[instrument]] table")]
    UnknownInstrument(String),
    #[error("instrument `{0}` is built in: give the one you define another name")]
    BuiltInName(String),
    #[error("instrument `{0}` is defined twice")]
    InstrumentTwice(String),
    #[error("instrument `{0}` has no items: add [[instrument.item]] tables")]
    NoItems(String),
    #[error("instrument `{instrument}`, item `{item}`: {what}")]
    BadItem {
        instrument: String,
        item: String,
        what: String,
    },
    #[error("no `blocks` page: the condition blocks have no place in the pages (add [[page]] kind = \"blocks\")")]
    NoBlocks,
    #[error("only one `blocks` page: every condition block is in it")]
    TwoBlocks,
    #[error("`policy = \"simulate\"` needs `after_s`, the seconds before a simulated teacher takes the seat")]
    NoWait,
    #[error("dropout policy `{0}`: write \"wait\", \"simulate\" or \"end\"")]
    DropoutPolicy(String),
    #[error("the {0} block cannot be played: {1}")]
    Block(String, SessionError),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: String,
    scenario: Spanned<String>,
    seed: u64,
    team: TeamFile,
    design: DesignFile,
    #[serde(default)]
    consent: ConsentFile,
    #[serde(default)]
    dropout: DropoutFile,
    #[serde(default, rename = "page")]
    pages: Vec<Spanned<PageFile>>,
    #[serde(default, rename = "instrument")]
    instruments: Vec<Spanned<instruments::InstrumentFile>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TeamFile {
    seats: Vec<Spanned<String>>,
    rounds: Spanned<usize>,
    turns_per_seat: Option<Spanned<usize>>,
    particles: Option<Spanned<usize>>,
    budget: Option<usize>,
    statements: Option<Spanned<String>>,
    probes: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DesignFile {
    conditions: Vec<Spanned<Condition>>,
    order: Spanned<OrderDesign>,
    orders: Option<Spanned<Vec<Vec<Condition>>>>,
    teams: Spanned<usize>,
    targets: Targets,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ConsentFile {
    declined: Declined,
}

impl Default for ConsentFile {
    fn default() -> Self {
        ConsentFile {
            declined: Declined::End,
        }
    }
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct DropoutFile {
    policy: Option<Spanned<String>>,
    after_s: Option<u64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PageFile {
    kind: Spanned<String>,
    text: Option<Spanned<String>>,
    condition: Option<Condition>,
    rounds: Option<Spanned<usize>>,
    #[serde(default)]
    after: Vec<Spanned<String>>,
    instrument: Option<Spanned<String>>,
    timeout_s: Option<Spanned<u64>>,
}

impl Protocol {
    /// Reads and checks `dir/protocol.toml` and the texts it names.
    pub fn load(dir: &Path) -> Result<Protocol, ProtocolError> {
        let file = dir.join(PROTOCOL);
        let text = std::fs::read_to_string(&file).map_err(|e| ProtocolError {
            file: file.clone(),
            line: None,
            problem: Problem::Unreadable(e),
        })?;
        Protocol::parse(&text, dir).map_err(|(line, problem)| ProtocolError {
            file,
            line,
            problem,
        })
    }

    /// Checks protocol `text`, whose texts and scenario files are in `dir`; a problem comes
    /// with its line, where it has one.
    fn parse(text: &str, dir: &Path) -> Result<Protocol, (Option<usize>, Problem)> {
        let at = |span: std::ops::Range<usize>| Some(line_of(text, span.start));
        let f: File = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s.start));
            (line, Problem::Toml(Box::new(e)))
        })?;
        if f.name.trim().is_empty() {
            return Err((None, Problem::NoName));
        }
        let scenario = match Scenario::built_in(f.scenario.get_ref(), None) {
            Some(s) => s,
            None => {
                let path = dir.join(f.scenario.get_ref());
                if !path.is_file() {
                    let name = f.scenario.get_ref().clone();
                    return Err((at(f.scenario.span()), Problem::NoScenario(name)));
                }
                Scenario::from_file(&path)
                    .map_err(|e| (at(f.scenario.span()), Problem::Scenario(Box::new(e))))?
            }
        };
        let seats = (f.team.seats.iter())
            .map(|s| match s.get_ref().as_str() {
                "person" => Ok(true),
                "sim" => Ok(false),
                other => Err((at(s.span()), Problem::SeatKind(other.to_string()))),
            })
            .collect::<Result<Vec<bool>, _>>()?;
        if !seats.contains(&true) {
            return Err((None, Problem::NoPerson));
        }
        let positive = |v: &Spanned<usize>, name: &'static str| {
            if *v.get_ref() == 0 {
                Err((at(v.span()), Problem::Zero(name)))
            } else {
                Ok(*v.get_ref())
            }
        };
        let rounds = positive(&f.team.rounds, "rounds")?;
        let turns_per_seat = match &f.team.turns_per_seat {
            Some(t) => positive(t, "turns_per_seat")?,
            None => 1,
        };
        let particles = match &f.team.particles {
            Some(p) => Some(positive(p, "particles")?),
            None => None,
        };
        let budget = f.team.budget.unwrap_or(1);
        let statements = match &f.team.statements {
            Some(s) => (s.get_ref().parse()).map_err(|e| (at(s.span()), Problem::Statements(e)))?,
            None => StatementPolicy::Fixed(budget),
        };
        let probes = match &f.team.probes {
            Some(s) => (s.get_ref().parse()).map_err(|e| (at(s.span()), Problem::Probes(e)))?,
            None => Schedule::default(),
        };
        let d = &f.design;
        let conditions: Vec<Condition> = d.conditions.iter().map(|c| *c.get_ref()).collect();
        if conditions.len() < 2 {
            return Err((None, Problem::TooFewConditions(conditions.len())));
        }
        for (i, c) in d.conditions.iter().enumerate() {
            if conditions[..i].contains(c.get_ref()) {
                return Err((at(c.span()), Problem::Repeated(*c.get_ref())));
            }
        }
        let k = conditions.len();
        let order = *d.order.get_ref();
        let design = match (order, &d.orders) {
            (OrderDesign::Fixed, None) => return Err((at(d.order.span()), Problem::NoOrders)),
            (OrderDesign::Fixed, Some(orders)) => {
                let mut list = Vec::new();
                for (i, o) in orders.get_ref().iter().enumerate() {
                    let idx: Vec<usize> = (o.iter())
                        .filter_map(|c| conditions.iter().position(|x| x == c))
                        .collect();
                    let mut sorted = idx.clone();
                    sorted.sort_unstable();
                    sorted.dedup();
                    if o.len() != k || sorted.len() != k {
                        let names: Vec<&str> = o.iter().map(|c| c.name()).collect();
                        let problem = Problem::NotAnOrder(i + 1, names.join(", "));
                        return Err((at(orders.span()), problem));
                    }
                    list.push(idx);
                }
                if list.is_empty() {
                    return Err((at(orders.span()), Problem::NoOrders));
                }
                Design::Orders(list)
            }
            (_, Some(orders)) => return Err((at(orders.span()), Problem::OrdersUnused)),
            (other, None) => Design::new(other, k, f.seed),
        };
        let teams = positive(&d.teams, "teams")?;
        if !teams.is_multiple_of(design.len()) {
            let problem = Problem::Unbalanced {
                teams,
                design: order.name(),
                len: design.len(),
            };
            return Err((at(d.teams.span()), problem));
        }
        let defined = instruments::defined(&f.instruments, text)?;
        let pages = pages(&f.pages, &defined, text, dir)?;
        let dropout = match (f.dropout.policy.as_ref(), f.dropout.after_s) {
            (None, _) => Dropout::Wait,
            (Some(p), after) => match (p.get_ref().as_str(), after) {
                ("wait", _) => Dropout::Wait,
                ("end", _) => Dropout::End,
                ("simulate", Some(after_s)) => Dropout::Simulate { after_s },
                ("simulate", None) => return Err((at(p.span()), Problem::NoWait)),
                (other, _) => {
                    return Err((at(p.span()), Problem::DropoutPolicy(other.to_string())))
                }
            },
        };
        let protocol = Protocol {
            name: f.name,
            scenario,
            seed: f.seed,
            seats,
            rounds,
            turns_per_seat,
            particles,
            budget,
            statements,
            probes,
            conditions,
            order,
            design,
            teams,
            targets: d.targets,
            pages,
            declined: f.consent.declined,
            dropout,
        };
        // Every block's session, with the settings it will be played with.
        for stage in protocol.stages(&protocol.conditions) {
            if let Stage::Block(b) = stage {
                let name = match b.practice {
                    true => "practice".to_string(),
                    false => b.condition.name().to_string(),
                };
                (protocol.block_config(&b, 0).validate_new())
                    .map_err(|e| (None, Problem::Block(name, e)))?;
            }
        }
        Ok(protocol)
    }
}

impl Protocol {
    /// A team's walk through the pages, for a team meeting the conditions in `order`: the
    /// protocol's pages in turn, the `blocks` page unrolled into one block per condition,
    /// each followed by its questionnaires; consecutive pages make one stage.
    pub fn stages(&self, order: &[Condition]) -> Vec<Stage> {
        let mut stages: Vec<Stage> = Vec::new();
        let mut number = 0;
        let push_page = |stages: &mut Vec<Stage>, page: walk::Page| match stages.last_mut() {
            Some(Stage::Pages { pages }) => pages.push(page),
            _ => stages.push(Stage::Pages { pages: vec![page] }),
        };
        for page in &self.pages {
            match page {
                Page::Consent { text } => {
                    push_page(&mut stages, walk::Page::Consent { text: text.clone() })
                }
                Page::Instructions { text, timeout_s } => push_page(
                    &mut stages,
                    text_page(TextKind::Instructions, text, *timeout_s),
                ),
                Page::Break { text, timeout_s } => {
                    push_page(&mut stages, text_page(TextKind::Break, text, *timeout_s))
                }
                Page::Debrief { text, timeout_s } => {
                    push_page(&mut stages, text_page(TextKind::Debrief, text, *timeout_s))
                }
                Page::Questionnaire { instrument } => push_page(
                    &mut stages,
                    walk::Page::Questionnaire {
                        instrument: instrument.clone(),
                        block: None,
                    },
                ),
                Page::Practice { condition, rounds } => {
                    number += 1;
                    stages.push(Stage::Block(Block {
                        number,
                        condition: *condition,
                        practice: true,
                        rounds: *rounds,
                        position: None,
                    }));
                }
                Page::Blocks { after } => {
                    for (i, condition) in order.iter().enumerate() {
                        number += 1;
                        stages.push(Stage::Block(Block {
                            number,
                            condition: *condition,
                            practice: false,
                            rounds: self.rounds,
                            position: Some(i + 1),
                        }));
                        for instrument in after {
                            push_page(
                                &mut stages,
                                walk::Page::Questionnaire {
                                    instrument: instrument.clone(),
                                    block: Some(number),
                                },
                            );
                        }
                    }
                }
            }
        }
        stages
    }
}

impl Protocol {
    /// The seats' names: participants `P1`, `P2`, … and simulated teachers `S1`, … in
    /// seat order (a participant's code in the data is the team's code and this name,
    /// `T03-P1`).
    pub fn seat_names(&self) -> Vec<String> {
        let (mut people, mut sims) = (0, 0);
        (self.seats.iter())
            .map(|&person| {
                if person {
                    people += 1;
                    format!("P{people}")
                } else {
                    sims += 1;
                    format!("S{sims}")
                }
            })
            .collect()
    }

    /// The session of `block` for the team in design slot `slot`: the protocol's
    /// scenario, seats, rounds, turns, statements and probes in the block's condition. With
    /// `targets = "drawn"` each block of each team has its own target, drawn from the
    /// study's seed (trial `1000·slot + block`); with `fixed`, the scenario's.
    pub fn block_config(&self, block: &Block, slot: usize) -> SessionConfig {
        let mut c = self.scenario.session_config(Some(block.condition));
        c.rounds = block.rounds;
        c.rounds_per_turn = self.turns_per_seat;
        c.budget = self.budget;
        c.set_policy(self.statements);
        c.probes = self.probes.clone();
        if let Some(p) = self.particles {
            c.particles = p;
        }
        let rationality = c.human_rationality;
        c.seats = (self.seat_names().into_iter().zip(&self.seats))
            .map(|(name, &person)| match person {
                true => SeatSpec::human(name, rationality),
                false => SeatSpec::simulated(name),
            })
            .collect();
        c.seed = self.seed;
        c.trial = 1000 * slot as u64 + block.number as u64;
        if self.targets == Targets::Drawn {
            c.target = None;
        }
        c
    }
}

fn text_page(text_kind: TextKind, text: &str, timeout_s: Option<u64>) -> walk::Page {
    walk::Page::Text {
        text_kind,
        text: text.to_string(),
        timeout_s,
    }
}

/// The pages, each checked for its kind's fields and its text file; a questionnaire is
/// built in or one of `defined`.
fn pages(
    files: &[Spanned<PageFile>],
    defined: &[Instrument],
    text: &str,
    dir: &Path,
) -> Result<Vec<Page>, (Option<usize>, Problem)> {
    let at = |span: std::ops::Range<usize>| Some(line_of(text, span.start));
    let mut pages = Vec::new();
    for spanned in files {
        let p = spanned.get_ref();
        let line = at(p.kind.span());
        let kind: &'static str = match p.kind.get_ref().as_str() {
            "consent" => "consent",
            "instructions" => "instructions",
            "practice" => "practice",
            "blocks" => "blocks",
            "questionnaire" => "questionnaire",
            "break" => "break",
            "debrief" => "debrief",
            other => return Err((line, Problem::PageKind(other.to_string()))),
        };
        let missing = |field| (line, Problem::Missing { kind, field });
        let unused = |field| (line, Problem::Unused { kind, field });
        let read = |t: &Option<Spanned<String>>| -> Result<String, (Option<usize>, Problem)> {
            let t = t.as_ref().ok_or_else(|| missing("text"))?;
            let path = dir.join(t.get_ref());
            std::fs::read_to_string(&path).map_err(|_| (at(t.span()), Problem::NoText(path)))
        };
        let instrument = |s: &Spanned<String>| {
            let name = s.get_ref().as_str();
            (Instrument::built_in(name))
                .or_else(|| defined.iter().find(|i| i.name() == name).cloned())
                .ok_or_else(|| (at(s.span()), Problem::UnknownInstrument(name.to_string())))
        };
        let texted = matches!(kind, "consent" | "instructions" | "break" | "debrief");
        if !texted && p.text.is_some() {
            return Err(unused("text"));
        }
        if kind != "practice" && (p.condition.is_some() || p.rounds.is_some()) {
            return Err(unused(if p.condition.is_some() {
                "condition"
            } else {
                "rounds"
            }));
        }
        if kind != "blocks" && !p.after.is_empty() {
            return Err(unused("after"));
        }
        if kind != "questionnaire" && p.instrument.is_some() {
            return Err(unused("instrument"));
        }
        // Only a page of text moves on by itself: consent and questionnaires are the
        // participant's to answer.
        let timeout_s = match &p.timeout_s {
            Some(_) if !matches!(kind, "instructions" | "break" | "debrief") => {
                return Err(unused("timeout_s"))
            }
            Some(t) if *t.get_ref() == 0 => return Err((at(t.span()), Problem::Zero("timeout_s"))),
            t => t.as_ref().map(|t| *t.get_ref()),
        };
        pages.push(match kind {
            "consent" => Page::Consent {
                text: read(&p.text)?,
            },
            "instructions" => Page::Instructions {
                text: read(&p.text)?,
                timeout_s,
            },
            "break" => Page::Break {
                text: read(&p.text)?,
                timeout_s,
            },
            "debrief" => Page::Debrief {
                text: read(&p.text)?,
                timeout_s,
            },
            "practice" => Page::Practice {
                condition: p.condition.ok_or_else(|| missing("condition"))?,
                rounds: match &p.rounds {
                    Some(r) if *r.get_ref() == 0 => {
                        return Err((at(r.span()), Problem::Zero("rounds")))
                    }
                    Some(r) => *r.get_ref(),
                    None => return Err(missing("rounds")),
                },
            },
            "blocks" => Page::Blocks {
                after: p.after.iter().map(instrument).collect::<Result<_, _>>()?,
            },
            _ => Page::Questionnaire {
                instrument: instrument(
                    p.instrument.as_ref().ok_or_else(|| missing("instrument"))?,
                )?,
            },
        });
    }
    match pages
        .iter()
        .filter(|p| matches!(p, Page::Blocks { .. }))
        .count()
    {
        0 => Err((None, Problem::NoBlocks)),
        1 => Ok(pages),
        _ => Err((None, Problem::TwoBlocks)),
    }
}

/// The paper's four-condition design (`tomteach study init`): its protocol and texts, each
/// as (file name in the study directory, contents).
pub const PAPER_STUDY: [(&str, &str); 5] = [
    (PROTOCOL, include_str!("protocol/paper.toml")),
    ("texts/consent.txt", include_str!("protocol/consent.txt")),
    (
        "texts/instructions.txt",
        include_str!("protocol/instructions.txt"),
    ),
    ("texts/break.txt", include_str!("protocol/break.txt")),
    ("texts/debrief.txt", include_str!("protocol/debrief.txt")),
];

/// Writes the paper's design into `dir`, which must not exist yet.
pub fn init(dir: &Path) -> Result<(), InitError> {
    if dir.exists() {
        return Err(InitError::Exists(dir.to_path_buf()));
    }
    for (name, contents) in PAPER_STUDY {
        let path = dir.join(name);
        let write = || -> std::io::Result<()> {
            std::fs::create_dir_all(path.parent().unwrap_or(dir))?;
            crate::atomic::write_atomic(&path, contents.as_bytes())
        };
        write().map_err(|source| InitError::Write { path, source })?;
    }
    Ok(())
}

/// Why `study init` wrote nothing, or not everything.
#[derive(Debug, thiserror::Error)]
pub enum InitError {
    #[error("{}: already exists (a study directory is made by `study init`; give a new path)", .0.display())]
    Exists(PathBuf),
    #[error("cannot write {}: {source}", path.display())]
    Write {
        path: PathBuf,
        source: std::io::Error,
    },
}

mod instruments;
#[cfg(test)]
mod tests;
