//! `tomteach study power`: how many teams the study needs, found before anyone is
//! recruited by running the whole protocol many times with noisy simulated teachers in
//! every seat, and asking of each simulated study the claims `study report` asks of
//! people's data (README, *Running a study*, "Power").
//!
//! A simulated study plays every condition block of each team as the real study would —
//! the protocol's seats, rounds, turns, statement policy, targets, and team slot `t`
//! playing the design's order `t` — with [`SimulatedTeacher`]s in every seat. The practice
//! block is left out (it is not analysed) and so are the probes (they change no step).
//! Its histories become the package's tables by the code `study export` uses
//! ([`BlockRows`]), its tables the claims' blocks by `study report`'s
//! ([`team_blocks`]), and those the verdicts by [`study_claims::check`]: a simulated study
//! has the shapes of a real one, and nothing is computed twice in two ways.
//!
//! A study of `n` teams is the first `n` teams of the simulated study of the largest
//! number asked for, as a real study's first `n` teams are its first `n`.
//!
//! Layout of the output directory (as a `sim` sweep's, [`crate::sim::batch`]):
//!
//! * `plan.json` — the settings; a run into the same directory with others is refused.
//! * `sims/<i>.csv` — simulated study `i`'s verdicts (`claim,teams,verdict`), written
//!   atomically when it is done; a run skips those on disk, so an interrupted run resumes,
//!   and shards (`--shard K/N`) writing into one directory share the work.
//! * `power.csv`, `power.png`, `power.svg` — from every simulation, in index order, once
//!   all are on disk: the same bytes for any `--jobs` and any split into shards.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::package::tables::BlockRows;
use super::protocol::{sha256_hex, Protocol, ProtocolError};
use super::study_report::team_blocks;
use crate::core::rng::mix;
use crate::sim::batch::{drain, Progress, Shard};
use crate::sim::figures::write_power;
use crate::sim::power::{parse_sim_csv, power_csv, sim_csv, tally, PowerRow, SimVerdict};
use crate::sim::probe::Schedule;
use crate::sim::report::{write_atomic, ReportError};
use crate::sim::session::{
    Event, SeatSpec, Session, SessionConfig, SessionError, SimulatedTeacher,
};
use crate::sim::study_claims;
use crate::sim::walk::{Block, Stage};

/// How simulated study `i` seeds its blocks, as `plan.json` states it.
pub const SEEDS: &str = "simulated study i (from 1) plays every block with the session seed \
    mix(seed, i) = splitmix64(seed XOR splitmix64(i)) of the protocol's seed, and the trial \
    1000·slot + block of the real study, so its targets and priors are its own and the same \
    on every run";

/// What to simulate.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerSettings {
    /// The numbers of teams to judge the claims at, increasing.
    pub teams: Vec<usize>,
    /// Simulated studies.
    pub sims: usize,
    /// The simulated teachers' rationality β (`Some(None)`: noiseless); `None`: what the
    /// learner assumes of people, the blocks' `human_rationality`.
    pub rationality: Option<Option<f64>>,
    /// The probability a simulated teacher skips a query.
    pub skip: f64,
}

/// How to run.
pub struct PowerOptions<'a> {
    pub jobs: usize,
    pub shard: Option<Shard>,
    /// Play nothing: write `power.csv` and the figure from the simulations on disk.
    pub merge: bool,
    /// Set by Ctrl-C: no new simulation starts, the running ones finish.
    pub interrupt: &'a AtomicBool,
    pub progress: &'a dyn Progress,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct PowerOutcome {
    pub sims: usize,
    /// This run's share (every simulation without `--shard`).
    pub mine: usize,
    /// Played by this run.
    pub played: usize,
    /// Of every simulation, on disk now.
    pub on_disk: usize,
    pub interrupted: bool,
    /// The rows of `power.csv`, when every simulation was on disk and it was written.
    pub rows: Option<Vec<PowerRow>>,
}

/// Why `study power` did not run or did not finish; each names the flag or the file.
#[derive(Debug, thiserror::Error)]
pub enum PowerError {
    #[error("{0}")]
    Protocol(#[from] ProtocolError),
    #[error("--teams: give at least one number of teams")]
    NoTeams,
    #[error(
        "--teams {given}: a study's teams fill whole rounds of its {design} design of {len} \
         orders, so each number of teams is a multiple of {len} (e.g. {}, {}, {})",
        len, 2 * len, 3 * len
    )]
    Teams {
        given: usize,
        design: &'static str,
        len: usize,
    },
    #[error("--sims: at least 1 simulated study")]
    Sims,
    #[error("{flag}: {message}")]
    Teacher { flag: &'static str, message: String },
    #[error(
        "{}: this directory holds a power run with other settings ({}): give another --out, \
         or the same settings to resume it", path.display(), differs.join("; ")
    )]
    Mismatch { path: PathBuf, differs: Vec<String> },
    #[error(
        "--merge: {count} of the {sims} simulated studies are not in {}: {list} (play them \
         with the same command without --merge)", dir.display()
    )]
    Missing {
        dir: PathBuf,
        count: usize,
        sims: usize,
        list: String,
    },
    #[error("{}: {message} (delete it to play that simulation again)", path.display())]
    Damaged { path: PathBuf, message: String },
    #[error("simulated study {index}, team {team}, block {block}: {source}")]
    Session {
        index: usize,
        team: String,
        block: usize,
        source: SessionError,
    },
    #[error("{0}")]
    Report(#[from] ReportError),
    #[error("--jobs {jobs}: cannot start the worker threads: {source}")]
    Threads {
        jobs: usize,
        source: rayon::ThreadPoolBuildError,
    },
}

/// What `plan.json` records: every setting the verdicts depend on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct PlanRecord {
    command: String,
    protocol: String,
    /// SHA-256 of `protocol.toml`, as `study export` records it.
    protocol_sha256: String,
    /// SHA-256 of the blocks' session settings (the scenario's too, from a file beside the
    /// protocol or built in).
    blocks_sha256: String,
    seed: u64,
    teams: Vec<usize>,
    sims: usize,
    /// `null`: noiseless.
    teacher_rationality: Option<f64>,
    teacher_skip: f64,
    seeds: String,
}

/// The study's name in the data (`T01`, …) of the team in design slot `slot`.
pub fn team_code(slot: usize) -> String {
    format!("T{:02}", slot + 1)
}

/// The session seed of simulated study `index` (from 1): [`SEEDS`].
pub fn sim_seed(seed: u64, index: usize) -> u64 {
    mix(seed, index as u64)
}

/// The condition blocks (no practice) of the team in slot `slot`.
fn condition_blocks(p: &Protocol, slot: usize) -> Vec<Block> {
    let order: Vec<_> = (p.design.order(slot).into_iter())
        .map(|i| p.conditions[i])
        .collect();
    (p.stages(&order).into_iter())
        .filter_map(|s| match s {
            Stage::Block(b) if !b.practice => Some(b),
            _ => None,
        })
        .collect()
}

/// The simulated teacher these settings give for protocol `p`.
fn teacher(p: &Protocol, settings: &PowerSettings) -> SimulatedTeacher {
    let assumed =
        (condition_blocks(p, 0).first()).and_then(|b| p.block_config(b, 0).human_rationality);
    SimulatedTeacher {
        rationality: settings.rationality.unwrap_or(assumed),
        tie: 0.0,
        skip: settings.skip,
    }
}

/// Block `block` of the team in slot `slot`, as simulated study `index` plays it.
fn sim_config(
    p: &Protocol,
    block: &Block,
    slot: usize,
    index: usize,
    teacher: SimulatedTeacher,
) -> SessionConfig {
    let mut c = p.block_config(block, slot);
    c.seed = sim_seed(p.seed, index);
    c.probes = Schedule::default();
    c.teacher = teacher;
    for s in &mut c.seats {
        *s = SeatSpec::simulated(s.name.clone());
    }
    c
}

/// Plays simulated study `index` with `teams` teams into the package's tables.
pub fn simulate(
    p: &Protocol,
    index: usize,
    teams: usize,
    teacher: SimulatedTeacher,
) -> Result<BlockRows, PowerError> {
    let blocks: Vec<(usize, Block)> = (0..teams)
        .flat_map(|slot| {
            condition_blocks(p, slot)
                .into_iter()
                .map(move |b| (slot, b))
        })
        .collect();
    let histories: Vec<Result<Vec<Event>, PowerError>> = (blocks.par_iter())
        .map(|(slot, b)| {
            let failed = |source| PowerError::Session {
                index,
                team: team_code(*slot),
                block: b.number,
                source,
            };
            let mut s = Session::new(sim_config(p, b, *slot, index, teacher)).map_err(failed)?;
            s.run_simulated().map_err(failed)?;
            Ok(s.history().to_vec())
        })
        .collect();
    let names = p.seat_names();
    let features: Vec<String> = (p.scenario.features.iter())
        .map(|f| f.name.clone())
        .collect();
    let mut rows = BlockRows::new(&names, &features);
    for ((slot, b), history) in blocks.iter().zip(histories) {
        rows.add(&team_code(*slot), b, &names, &p.seats, &history?);
    }
    Ok(rows)
}

/// The claims' verdicts on the first `n` teams of `rows`, for each `n` of `teams`.
pub fn verdicts(rows: &BlockRows, teams: &[usize]) -> Vec<SimVerdict> {
    let mut out = Vec::new();
    for &n in teams {
        let codes: BTreeSet<String> = (0..n).map(team_code).collect();
        let blocks = team_blocks(&codes, &rows.rounds, None);
        for c in study_claims::check(&blocks) {
            out.push(SimVerdict {
                claim: c.key.to_string(),
                teams: n,
                verdict: c.claim.verdict,
            });
        }
    }
    out
}

/// Checks `settings` against `p`: the team counts sorted, each a whole number of the
/// design's orders.
fn check(p: &Protocol, settings: &PowerSettings) -> Result<Vec<usize>, PowerError> {
    let mut teams = settings.teams.clone();
    teams.sort_unstable();
    teams.dedup();
    if teams.is_empty() {
        return Err(PowerError::NoTeams);
    }
    let len = p.design.len();
    if let Some(&given) = teams.iter().find(|&&n| n == 0 || !n.is_multiple_of(len)) {
        return Err(PowerError::Teams {
            given,
            design: p.order.name(),
            len,
        });
    }
    if settings.sims == 0 {
        return Err(PowerError::Sims);
    }
    let t = teacher(p, settings);
    t.check().map_err(|(what, message)| PowerError::Teacher {
        flag: match what {
            "skip" => "--teacher-skip",
            _ => "--teacher-rationality",
        },
        message,
    })?;
    Ok(teams)
}

fn plan_record(
    study: &Path,
    p: &Protocol,
    teams: &[usize],
    settings: &PowerSettings,
) -> Result<PlanRecord, PowerError> {
    let configs: Vec<SessionConfig> = (0..p.design.len())
        .flat_map(|slot| {
            (condition_blocks(p, slot).into_iter()).map(move |b| p.block_config(&b, slot))
        })
        .collect();
    let t = teacher(p, settings);
    Ok(PlanRecord {
        command: "tomteach study power".into(),
        protocol: p.name.clone(),
        protocol_sha256: super::protocol::sha256(study)?,
        blocks_sha256: sha256_hex(&serde_json::to_vec(&configs).expect("settings serialise")),
        seed: p.seed,
        teams: teams.to_vec(),
        sims: settings.sims,
        teacher_rationality: t.rationality,
        teacher_skip: t.skip,
        seeds: SEEDS.into(),
    })
}

/// What differs between the plan on disk (`was`) and this run's (`now`), in flags' words.
fn differences(was: &PlanRecord, now: &PlanRecord) -> Vec<String> {
    let list = |v: &[usize]| v.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
    let beta = |b: Option<f64>| b.map_or("inf".to_string(), |b| b.to_string());
    let mut d = Vec::new();
    let mut say = |what: &str, a: String, b: String| {
        if a != b {
            d.push(format!("{what} {a} there, {b} here"));
        }
    };
    say("--teams", list(&was.teams), list(&now.teams));
    say("--sims", was.sims.to_string(), now.sims.to_string());
    say(
        "--teacher-rationality",
        beta(was.teacher_rationality),
        beta(now.teacher_rationality),
    );
    say(
        "--teacher-skip",
        was.teacher_skip.to_string(),
        now.teacher_skip.to_string(),
    );
    say("the protocol", was.protocol.clone(), now.protocol.clone());
    say("seed", was.seed.to_string(), now.seed.to_string());
    if was.protocol_sha256 != now.protocol_sha256 {
        d.push("protocol.toml has changed".into());
    } else if was.blocks_sha256 != now.blocks_sha256 {
        d.push(
            "the blocks' settings have changed (the scenario, or this version of tomteach)".into(),
        );
    }
    if d.is_empty() && was != now {
        d.push("the plan's format".into());
    }
    d
}

/// Writes `plan.json` into `out`, or checks the one there against `record`.
fn check_plan(out: &Path, record: &PlanRecord) -> Result<(), PowerError> {
    let path = out.join("plan.json");
    match std::fs::read(&path) {
        Ok(bytes) => {
            let found: PlanRecord =
                serde_json::from_slice(&bytes).map_err(|e| PowerError::Damaged {
                    path: path.clone(),
                    message: format!("not a `study power` plan: {e}"),
                })?;
            match differences(&found, record) {
                d if d.is_empty() => Ok(()),
                differs => Err(PowerError::Mismatch { path, differs }),
            }
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let json = serde_json::to_vec_pretty(record).expect("plans serialise");
            Ok(write_atomic(&path, &json)?)
        }
        Err(e) => Err(ReportError::io(&path, e).into()),
    }
}

fn sim_path(out: &Path, index: usize) -> PathBuf {
    out.join("sims").join(format!("{index}.csv"))
}

/// Indices as ranges: `3, 5–9, 12`.
fn ranges(v: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let mut j = i;
        while j + 1 < v.len() && v[j + 1] == v[j] + 1 {
            j += 1;
        }
        parts.push(match j > i {
            true => format!("{}–{}", v[i], v[j]),
            false => v[i].to_string(),
        });
        i = j + 1;
    }
    parts.join(", ")
}

/// `tomteach study power` of the study in `study` into `out`.
pub fn run(
    study: &Path,
    out: &Path,
    settings: &PowerSettings,
    options: &PowerOptions,
) -> Result<PowerOutcome, PowerError> {
    let p = Protocol::load(study)?;
    let teams = check(&p, settings)?;
    let record = plan_record(study, &p, &teams, settings)?;
    let sims_dir = out.join("sims");
    std::fs::create_dir_all(&sims_dir).map_err(|e| ReportError::io(&sims_dir, e))?;
    check_plan(out, &record)?;
    let teacher = teacher(&p, settings);
    let most = *teams.last().expect("checked: not empty");
    let mine: Vec<usize> = (1..=settings.sims)
        .filter(|i| {
            options
                .shard
                .is_none_or(|s| (i - 1) % s.count == s.index - 1)
        })
        .collect();
    let todo: Vec<usize> = match options.merge {
        true => Vec::new(),
        false => (mine.iter().copied())
            .filter(|&i| !sim_path(out, i).exists())
            .collect(),
    };
    options.progress.start(mine.len(), mine.len() - todo.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build()
        .map_err(|source| PowerError::Threads {
            jobs: options.jobs,
            source,
        })?;
    let played = AtomicUsize::new(0);
    drain(
        &pool,
        options.jobs,
        &todo,
        options.interrupt,
        options.progress,
        |&index| -> Result<(), PowerError> {
            let rows = simulate(&p, index, most, teacher)?;
            let csv = sim_csv(&verdicts(&rows, &teams));
            write_atomic(&sim_path(out, index), &csv)?;
            played.fetch_add(1, Ordering::Relaxed);
            Ok(())
        },
    )?;
    let missing: Vec<usize> = (1..=settings.sims)
        .filter(|&i| !sim_path(out, i).exists())
        .collect();
    let mut outcome = PowerOutcome {
        sims: settings.sims,
        mine: mine.len(),
        played: played.into_inner(),
        on_disk: settings.sims - missing.len(),
        interrupted: options.interrupt.load(Ordering::Relaxed)
            && todo.iter().any(|&i| !sim_path(out, i).exists()),
        rows: None,
    };
    if !missing.is_empty() {
        if options.merge {
            return Err(PowerError::Missing {
                dir: sims_dir,
                count: missing.len(),
                sims: settings.sims,
                list: ranges(&missing),
            });
        }
        return Ok(outcome);
    }
    let mut all = Vec::with_capacity(settings.sims);
    for i in 1..=settings.sims {
        let path = sim_path(out, i);
        let bytes = std::fs::read(&path).map_err(|e| ReportError::io(&path, e))?;
        let v = parse_sim_csv(&bytes).map_err(|message| PowerError::Damaged {
            path: path.clone(),
            message,
        })?;
        all.push(v);
    }
    let rows = tally(&all);
    write_atomic(&out.join("power.csv"), &power_csv(&rows))?;
    let beta = teacher
        .rationality
        .map_or("∞".to_string(), |b| b.to_string());
    let title = format!(
        "{}: power of the study's claims (simulated teachers β = {beta}, skip {})",
        p.name, teacher.skip
    );
    write_power(&rows, &title, out)?;
    outcome.rows = Some(rows);
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::condition::Condition;

    /// The paper's protocol, made small: two rounds a block, 100 particles.
    fn small_paper(name: &str) -> (PathBuf, Protocol) {
        let dir =
            std::env::temp_dir().join(format!("tomteach-power-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        super::super::protocol::init(&dir).unwrap();
        let file = dir.join(super::super::protocol::PROTOCOL);
        let text = std::fs::read_to_string(&file).unwrap();
        let text = text.replace("rounds = 12 ", "rounds = 2 \nparticles = 100");
        std::fs::write(&file, text).unwrap();
        let p = Protocol::load(&dir).unwrap();
        (dir, p)
    }

    #[test]
    fn a_simulated_study_has_every_team_s_condition_blocks_in_the_design_s_order() {
        let (dir, p) = small_paper("blocks");
        let settings = PowerSettings {
            teams: vec![4],
            sims: 1,
            rationality: None,
            skip: 0.0,
        };
        let t = teacher(&p, &settings);
        assert_eq!(
            t.rationality,
            Some(10.0),
            "what the learner assumes of people"
        );
        let rows = simulate(&p, 1, 4, t).unwrap();
        let codes: BTreeSet<String> = (0..4).map(team_code).collect();
        let blocks = team_blocks(&codes, &rows.rounds, None);
        assert_eq!(
            blocks.len(),
            16,
            "four teams of four condition blocks, no practice"
        );
        for slot in 0..4 {
            let order = p.design.order(slot);
            for (position, &c) in order.iter().enumerate() {
                let b = (blocks.iter())
                    .find(|b| b.team == team_code(slot) && b.position == position + 1)
                    .unwrap();
                assert_eq!(b.condition, p.conditions[c]);
                assert_eq!(b.alignment.len(), 2, "rounds 1..=T");
                assert_eq!(b.workload, None, "no TLX in a simulated study");
                let modelled = b.model_error.iter().all(Option::is_some);
                assert_eq!(modelled, b.condition != Condition::Evr);
            }
        }
        // Every answer is a simulated teacher's.
        let simulated = rows.answers.column("simulated").unwrap();
        assert!(!rows.answers.rows.is_empty());
        assert!((rows.answers.rows.iter()).all(|r| r[simulated].as_bool() == Some(true)));
        // The same index plays the same study; another index another one.
        assert_eq!(simulate(&p, 1, 4, t).unwrap().rounds.rows, rows.rounds.rows);
        assert_ne!(simulate(&p, 2, 4, t).unwrap().rounds.rows, rows.rounds.rows);
        // A study of 4 teams is the first 4 of a study of 8.
        let eight = simulate(&p, 1, 8, t).unwrap();
        assert_eq!(
            eight.rounds.rows[..rows.rounds.rows.len()],
            rows.rounds.rows[..]
        );
        let v = verdicts(&eight, &[4, 8]);
        assert_eq!(v.len(), 10);
        assert_eq!(v[..5], verdicts(&rows, &[4])[..]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_simulations_are_told_as_ranges() {
        assert_eq!(ranges(&[1, 2, 3, 5, 7, 8]), "1–3, 5, 7–8");
        assert_eq!(ranges(&[4]), "4");
        assert_eq!(ranges(&[]), "");
    }

    #[test]
    fn each_simulated_study_has_its_own_seed() {
        let seeds: BTreeSet<u64> = (1..=1000).map(|i| sim_seed(2026, i)).collect();
        assert_eq!(seeds.len(), 1000);
        assert_eq!(sim_seed(2026, 3), mix(2026, 3));
        assert_ne!(sim_seed(2026, 1), 2026);
    }
}
