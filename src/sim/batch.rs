//! Running a plan into an output directory: in parallel, resumable, shardable.
//!
//! Layout of `DIR`:
//!
//! * `plan.json` — the experiment, its settings and the shard; a rerun into the same
//!   directory must match it.
//! * `runs/<key>.csv` — one file per completed run, written atomically as each finishes.
//!   A rerun skips runs whose file exists, so an interrupted sweep resumes where it stopped.
//! * `runs/<key>.probes.csv` — with a probe schedule (`--probes`), the run's probes,
//!   written before its `runs/<key>.csv` (a run is done once both are there).
//! * `rounds.csv`, `summary.csv`, `manifest.json` (and with probes `probes.csv`) —
//!   assembled from the run files in the plan's canonical order, so the output does not
//!   depend on `--jobs` or on scheduling.
//!
//! Interruption (Ctrl-C or SIGTERM) stops new runs from starting, lets the running ones
//! finish, and still assembles valid CSVs of every completed run.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::condition::Condition;
use super::experiment::{Experiment, Plan, PlanError, PlanSettings, RoundRow, Run};
use super::probe_rows::{probes_csv, read_probe_rows, ProbeRow};
use super::report::{
    read_rows, rows_csv, summarise, summary_csv, write_atomic, Manifest, Protocol, ReportError,
    SummaryRow,
};
use super::session::SessionError;

/// A deterministic slice of a plan: runs whose index `i` has `i mod count = index − 1`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// From 1.
    pub index: usize,
    pub count: usize,
}

/// A `--shard` that is not `K/N` with 1 ≤ K ≤ N; carries what was written.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ShardError {
    #[error("'{0}' is not of the form K/N (e.g. 2/8)")]
    Form(String),
    #[error("'{0}' is not a shard number")]
    Index(String),
    #[error("'{0}' is not a shard count")]
    Count(String),
    #[error("shard {index}/{count}: need 1 ≤ K ≤ N")]
    OutOfRange { index: usize, count: usize },
}

impl Shard {
    pub fn parse(s: &str) -> Result<Self, ShardError> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| ShardError::Form(s.to_string()))?;
        let index: usize = k
            .trim()
            .parse()
            .map_err(|_| ShardError::Index(k.to_string()))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| ShardError::Count(n.to_string()))?;
        if count == 0 || index == 0 || index > count {
            return Err(ShardError::OutOfRange { index, count });
        }
        Ok(Shard { index, count })
    }

    fn contains(&self, i: usize) -> bool {
        i % self.count == self.index - 1
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What `plan.json` records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanRecord {
    pub experiment: Experiment,
    pub settings: PlanSettings,
    pub shard: Option<Shard>,
}

#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    #[error(transparent)]
    Report(#[from] ReportError),
    #[error("{dir}: holds a different run ({found}); choose another --out or remove it")]
    Mismatch { dir: PathBuf, found: String },
    #[error("run {run}: {source}")]
    Session { run: String, source: SessionError },
    #[error("merge: cannot start {jobs} worker threads: {source}")]
    Threads {
        jobs: usize,
        source: rayon::ThreadPoolBuildError,
    },
    /// Merged directories hold different runs: `found` in `dir`, `expected` before it.
    #[error("merge: {} holds {found}, which differs from {expected}", dir.display())]
    MergeMismatch {
        dir: PathBuf,
        found: String,
        expected: String,
    },
    #[error("merge: no directories given")]
    NothingToMerge,
    #[error("merge: {0}")]
    MergePlan(#[source] PlanError),
}

/// Plays `todo` on the workers of `pool` (at most `jobs`), each taking the next item from
/// one queue (greedy list scheduling: with the items longest first, the work left when a
/// worker falls idle is at most one short item; a worker with none left helps the others
/// through an item's parallel parts), until every item is played, `interrupt` is set (no
/// new item starts, those running finish) or one fails: then the first failure. Each item
/// played is told to `progress`, and the end.
pub fn drain<T: Sync, E: Send>(
    pool: &rayon::ThreadPool,
    jobs: usize,
    todo: &[T],
    interrupt: &AtomicBool,
    progress: &dyn Progress,
    play: impl Fn(&T) -> Result<(), E> + Sync,
) -> Result<(), E> {
    let failure: Mutex<Option<E>> = Mutex::new(None);
    let next = AtomicUsize::new(0);
    let workers = jobs.max(1).min(todo.len());
    pool.install(|| {
        (0..workers).into_par_iter().for_each(|_| loop {
            let Some(item) = todo.get(next.fetch_add(1, Ordering::Relaxed)) else {
                return;
            };
            if interrupt.load(Ordering::Relaxed) || failure.lock().is_ok_and(|f| f.is_some()) {
                return;
            }
            match play(item) {
                Ok(()) => progress.run_done(),
                Err(e) => {
                    if let Ok(mut f) = failure.lock() {
                        f.get_or_insert(e);
                    }
                }
            }
        })
    });
    progress.finish();
    match failure.into_inner().ok().flatten() {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Observes progress (the CLI draws a bar; tests pass [`Quiet`]).
pub trait Progress: Sync {
    fn start(&self, _total: usize, _already_done: usize) {}
    fn run_done(&self) {}
    fn finish(&self) {}
}

/// No progress output.
pub struct Quiet;
impl Progress for Quiet {}

pub struct BatchOptions<'a> {
    pub jobs: usize,
    pub shard: Option<Shard>,
    pub interrupt: Arc<AtomicBool>,
    pub progress: &'a dyn Progress,
}

/// How a batch ended.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOutcome {
    pub runs_total: usize,
    pub runs_done: usize,
    pub interrupted: bool,
    pub rows: Vec<RoundRow>,
    pub summary: Vec<SummaryRow>,
    /// The rows of `probes.csv` (none without a probe schedule).
    pub probes: Vec<ProbeRow>,
}

impl BatchOutcome {
    pub fn complete(&self) -> bool {
        self.runs_done == self.runs_total
    }
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> ReportError + '_ {
    move |e| ReportError::io(path, e)
}

/// Creates `dir` (and `dir/runs`) and checks that it can be written.
pub fn prepare_dir(dir: &Path) -> Result<(), ReportError> {
    let runs = dir.join("runs");
    fs::create_dir_all(&runs).map_err(io(dir))?;
    let probe = dir.join(".write-test");
    fs::write(&probe, b"").map_err(io(dir))?;
    fs::remove_file(&probe).map_err(io(dir))?;
    Ok(())
}

fn check_plan_record(dir: &Path, record: &PlanRecord) -> Result<(), BatchError> {
    let path = dir.join("plan.json");
    match fs::read(&path) {
        Ok(bytes) => {
            let found: PlanRecord = serde_json::from_slice(&bytes)
                .map_err(|e| ReportError::format(&path, format!("not a tomteach plan: {e}")))?;
            if &found != record {
                return Err(BatchError::Mismatch {
                    dir: dir.to_path_buf(),
                    found: describe(&found),
                });
            }
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            let json = serde_json::to_vec_pretty(record).expect("plan records serialise");
            write_atomic(&path, &json)?;
            Ok(())
        }
        Err(e) => Err(ReportError::io(&path, e).into()),
    }
}

fn describe(r: &PlanRecord) -> String {
    let shard = r.shard.map_or(String::new(), |s| format!(", shard {s}"));
    let probes = &r.settings.probes;
    let probes = match probes.is_empty() {
        true => String::new(),
        false => format!(", probes {probes}"),
    };
    format!(
        "{} with {} trials, d {:?}, N {:?}, T {}, u {:?}, seed {}, ToM-2 candidates {}{probes}{shard}",
        r.experiment,
        r.settings.trials,
        r.settings.dims,
        r.settings.particles,
        r.settings.rounds,
        r.settings.budgets,
        r.settings.seed,
        r.settings.tom2_candidates
    )
}

fn run_path(dir: &Path, run: &Run) -> PathBuf {
    dir.join("runs").join(format!("{}.csv", run.key()))
}

fn probes_path(dir: &Path, run: &Run) -> PathBuf {
    dir.join("runs").join(format!("{}.probes.csv", run.key()))
}

/// Whether `run` of `plan` is done in `dir`: its rounds are there, and its probes where the
/// plan puts any.
fn run_done(dir: &Path, run: &Run, plan: &Plan) -> bool {
    run_path(dir, run).exists() && (!plan.probed() || probes_path(dir, run).exists())
}

/// Writes one run's files: its probes first (where the plan puts any), then its rounds,
/// which mark it done.
fn write_run(
    dir: &Path,
    plan: &Plan,
    run: &Run,
    (rows, probes): (Vec<RoundRow>, Vec<ProbeRow>),
) -> Result<(), ReportError> {
    if plan.probed() {
        let csv = probes_csv(&probes, &plan.probe_columns())?;
        write_atomic(&probes_path(dir, run), &csv)?;
    }
    write_atomic(&run_path(dir, run), &rows_csv(&rows)?)
}

/// Runs `plan` (or its shard) into `dir`, resuming whatever is already there.
pub fn run_plan(
    plan: &Plan,
    dir: &Path,
    options: &BatchOptions,
) -> Result<BatchOutcome, BatchError> {
    let started = Instant::now();
    prepare_dir(dir)?;
    let record = PlanRecord {
        experiment: plan.experiment,
        settings: plan.settings.clone(),
        shard: options.shard,
    };
    check_plan_record(dir, &record)?;
    let mine: Vec<Run> = plan
        .runs
        .iter()
        .enumerate()
        .filter(|(i, _)| options.shard.is_none_or(|s| s.contains(*i)))
        .map(|(_, r)| *r)
        .collect();
    let mut todo: Vec<Run> = mine
        .iter()
        .filter(|r| !run_done(dir, r, plan))
        .copied()
        .collect();
    // Longest first (a stable sort: equal estimates keep the plan's order), so that the
    // last runs to start are short ones and no worker is left alone with a long one.
    todo.sort_by(|a, b| estimated_cost(b, plan).total_cmp(&estimated_cost(a, plan)));
    options.progress.start(mine.len(), mine.len() - todo.len());

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.max(1))
        .build()
        .map_err(|source| BatchError::Threads {
            jobs: options.jobs,
            source,
        })?;
    drain(
        &pool,
        options.jobs,
        &todo,
        &options.interrupt,
        options.progress,
        |run| -> Result<(), BatchError> {
            let played = plan
                .play_probed(run)
                .map_err(|source| BatchError::Session {
                    run: run.key(),
                    source,
                })?;
            Ok(write_run(dir, plan, run, played)?)
        },
    )?;
    let outcome = assemble(dir, plan, &mine)?;
    let interrupted = options.interrupt.load(Ordering::Relaxed) && !outcome.complete();
    let manifest = manifest(
        plan.experiment,
        &plan.settings,
        options.shard,
        &outcome,
        started.elapsed().as_secs_f64(),
        options.jobs,
    );
    write_manifest(dir, &manifest)?;
    Ok(BatchOutcome {
        interrupted,
        ..outcome
    })
}

/// A run's relative cost, for scheduling only: its rounds times the work of a round, about
/// `N d` for the belief updates and a constant for the reduced EMDs, scaled by what the
/// condition adds (the teachers' models, their statements; measured on the paper's
/// settings: Uninformed about 1.4 times an EVR round, Mean and ToM-2 about 1.6).
fn estimated_cost(run: &Run, plan: &Plan) -> f64 {
    let condition = match (run.condition.teacher_guided(), run.condition.statements()) {
        (_, Some(_)) => 1.4 + 0.1 * run.budget as f64,
        (true, None) if run.condition != Condition::Ideal => 1.4,
        _ => 1.0,
    };
    let round = (run.particles * run.d) as f64 + 50_000.0;
    plan.settings.rounds as f64 * round * condition
}

/// Reads the files of the runs of `runs` that are done and writes `rounds.csv` and
/// `summary.csv`, and `probes.csv` where `plan` puts probes.
fn assemble(dir: &Path, plan: &Plan, runs: &[Run]) -> Result<BatchOutcome, BatchError> {
    let mut rows = Vec::new();
    let mut probes = Vec::new();
    let mut done = 0;
    for run in runs.iter().filter(|r| run_done(dir, r, plan)) {
        rows.extend(read_rows(&run_path(dir, run))?);
        if plan.probed() {
            probes.extend(read_probe_rows(&probes_path(dir, run))?);
        }
        done += 1;
    }
    let summary = summarise(&rows);
    write_atomic(&dir.join("rounds.csv"), &rows_csv(&rows)?)?;
    write_atomic(&dir.join("summary.csv"), &summary_csv(&summary)?)?;
    if plan.probed() {
        let csv = probes_csv(&probes, &plan.probe_columns())?;
        write_atomic(&dir.join("probes.csv"), &csv)?;
    }
    Ok(BatchOutcome {
        runs_total: runs.len(),
        runs_done: done,
        interrupted: false,
        rows,
        summary,
        probes,
    })
}

fn manifest(
    experiment: Experiment,
    settings: &PlanSettings,
    shard: Option<Shard>,
    outcome: &BatchOutcome,
    wall_time_s: f64,
    threads: usize,
) -> Manifest {
    Manifest {
        tool: "tomteach".into(),
        version: env!("CARGO_PKG_VERSION").into(),
        experiment,
        settings: settings.clone(),
        shard: shard.map(|s| s.to_string()),
        runs_total: outcome.runs_total,
        runs_done: outcome.runs_done,
        complete: outcome.complete(),
        wall_time_s,
        threads,
        protocol: Protocol {
            seats: 4,
            turns_per_seat: 2,
            statement_scoring_points: "200".into(),
            model_emd: "EMD between the model of the seat that taught the round and the learner, after the round".into(),
            seeds: "every generator seeded from (seed, condition, d, N, trial, stream); target and prior shared across conditions".into(),
        },
    }
}

fn write_manifest(dir: &Path, manifest: &Manifest) -> Result<(), ReportError> {
    let json = serde_json::to_vec_pretty(manifest).expect("manifests serialise");
    write_atomic(&dir.join("manifest.json"), &json)
}

/// Combines shard directories into `out`, which then holds exactly what one unsharded run
/// of the same plan would have written (but for the wall time).
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(Plan, BatchOutcome), BatchError> {
    let started = Instant::now();
    let mut record: Option<PlanRecord> = None;
    let mut sources: BTreeMap<String, PathBuf> = BTreeMap::new();
    let mut wall = 0.0;
    for dir in dirs {
        let path = dir.join("plan.json");
        let bytes = fs::read(&path).map_err(io(&path))?;
        let found: PlanRecord = serde_json::from_slice(&bytes)
            .map_err(|e| ReportError::format(&path, format!("not a tomteach plan: {e}")))?;
        let unsharded = PlanRecord {
            shard: None,
            ..found
        };
        match &record {
            None => record = Some(unsharded),
            Some(r) if *r != unsharded => {
                return Err(BatchError::MergeMismatch {
                    dir: dir.clone(),
                    found: describe(&unsharded),
                    expected: describe(r),
                })
            }
            Some(_) => {}
        }
        if let Ok(m) = fs::read(dir.join("manifest.json")) {
            if let Ok(m) = serde_json::from_slice::<Manifest>(&m) {
                wall += m.wall_time_s;
            }
        }
        let runs = dir.join("runs");
        for entry in fs::read_dir(&runs).map_err(io(&runs))?.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            if name.ends_with(".csv") {
                sources.entry(name).or_insert(entry.path());
            }
        }
    }
    let record = record.ok_or(BatchError::NothingToMerge)?;
    let plan =
        Plan::new(record.experiment, record.settings.clone()).map_err(BatchError::MergePlan)?;
    prepare_dir(out)?;
    check_plan_record(out, &record)?;
    for run in &plan.runs {
        // The probes first, as a run writes them: its rounds file marks it done.
        let files = [
            (format!("{}.probes.csv", run.key()), probes_path(out, run)),
            (format!("{}.csv", run.key()), run_path(out, run)),
        ];
        for (name, target) in files {
            if let Some(src) = sources.get(&name) {
                if src != &target {
                    let bytes = fs::read(src).map_err(io(src))?;
                    write_atomic(&target, &bytes)?;
                }
            }
        }
    }
    let outcome = assemble(out, &plan, &plan.runs)?;
    let manifest = manifest(
        plan.experiment,
        &plan.settings,
        None,
        &outcome,
        wall + started.elapsed().as_secs_f64(),
        0,
    );
    write_manifest(out, &manifest)?;
    Ok((plan, outcome))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The scheduling estimate ranks the paper's conditions as their rounds cost (ToM-2 and
    /// Mean above Uninformed above Ideal and EVR) and larger beliefs above smaller ones, and
    /// sorting by it keeps the plan's order among equal estimates.
    #[test]
    fn runs_are_ranked_longest_first() {
        let plan = Plan::new(Experiment::Gap, Experiment::Gap.defaults()).unwrap();
        let fig2a = Plan::new(Experiment::Fig2a, Experiment::Fig2a.defaults()).unwrap();
        let cost = |plan: &Plan, condition: Condition| {
            let run = plan.runs.iter().find(|r| r.condition == condition).unwrap();
            estimated_cost(run, plan)
        };
        assert!(cost(&fig2a, Condition::Tom2) > cost(&fig2a, Condition::Uninformed));
        assert!(cost(&fig2a, Condition::Mean) > cost(&fig2a, Condition::Uninformed));
        assert!(cost(&fig2a, Condition::Uninformed) > cost(&fig2a, Condition::Ideal));
        assert_eq!(cost(&fig2a, Condition::Ideal), cost(&fig2a, Condition::Evr));
        let mut runs = plan.runs.clone();
        runs.sort_by(|a, b| estimated_cost(b, &plan).total_cmp(&estimated_cost(a, &plan)));
        let size = |r: &Run| r.d * r.particles;
        assert_eq!(size(&runs[0]), plan.runs.iter().map(size).max().unwrap());
        for pair in runs.windows(2) {
            let (a, b) = (&pair[0], &pair[1]);
            if estimated_cost(a, &plan) == estimated_cost(b, &plan) {
                let at = |r: &Run| plan.runs.iter().position(|p| p == r).unwrap();
                assert!(at(a) < at(b), "equal estimates keep the plan's order");
            }
        }
    }

    /// Shards of different plans are not merged: the error names the directory that
    /// differs, and merging nothing is refused as such.
    #[test]
    fn merging_different_plans_names_the_directory_that_differs() {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        assert!(matches!(merge(&[], &out), Err(BatchError::NothingToMerge)));
        let write = |name: &str, trials: u64| {
            let dir = tmp.path().join(name);
            fs::create_dir_all(&dir).unwrap();
            let record = PlanRecord {
                experiment: Experiment::Gap,
                settings: PlanSettings {
                    trials,
                    ..Experiment::Gap.defaults()
                },
                shard: None,
            };
            fs::write(dir.join("plan.json"), serde_json::to_vec(&record).unwrap()).unwrap();
            fs::create_dir_all(dir.join("runs")).unwrap();
            dir
        };
        let (a, b) = (write("a", 2), write("b", 3));
        let e = merge(&[a, b.clone()], &out).unwrap_err();
        assert!(
            matches!(&e, BatchError::MergeMismatch { dir, .. } if *dir == b),
            "{e:?}"
        );
        assert!(
            e.to_string()
                .starts_with(&format!("merge: {} holds ", b.display())),
            "{e}"
        );
    }
}
