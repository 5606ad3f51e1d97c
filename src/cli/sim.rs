//! `tomteach sim`: an experiment's flags become a validated [`Plan`], which runs in
//! parallel (resumable, sharded) with a progress bar, then its report, claims and figures;
//! `sim merge` joins shards; `sim fig3` draws the paper's Fig. 3 from a run.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::{machine_memory, memory_check, memory_settings, Exit, Failure};
use crate::core::acquisition::AcquisitionRule;
use crate::core::reduction::EmdPoints;
use crate::core::statement::{CandidateSet, StatementPolicy};
use crate::sim::batch::{merge, run_plan, BatchOptions, BatchOutcome, Progress, Shard};
use crate::sim::claims;
use crate::sim::experiment::{Experiment, Plan};
use crate::sim::figures::{write_figures, write_frontier, write_probes};
use crate::sim::frontier;
use crate::sim::probe::{Schedule, ScheduleError};
use crate::sim::report::write_atomic;
use crate::sim::session::SessionConfig;
use crate::tui::args::{parse_emd_points, parse_statements, ValueError, Whole};

#[derive(Debug, Args)]
#[command(
    after_help = "Examples:\n  tomteach sim fig2a --out results/fig2a\n  tomteach sim gap --trials 20 --out results/gap\n  tomteach sim fig3 --seed 0 --out results/fig3\n  tomteach sim fig2a --shard 1/4 --out shard1   (… then: tomteach sim merge shard1 shard2 shard3 shard4 --out fig2a)"
)]
pub struct SimArgs {
    /// fig2a | fig2b | fig2c | gap | noise | frontier | all | merge | fig3
    pub experiment: String,
    /// With `merge`: the shard directories to combine.
    pub dirs: Vec<PathBuf>,
    /// Trials per configuration [default: 50].
    #[arg(long, allow_negative_numbers = true, value_parser = Whole::<u64>::new("≥ 1"))]
    pub trials: Option<u64>,
    /// Dimensions, comma-separated [default: the experiment's].
    #[arg(long, value_delimiter = ',', value_name = "D,..", allow_negative_numbers = true, value_parser = Whole::<usize>::new("≥ 2"))]
    pub dims: Option<Vec<usize>>,
    /// Particles (each at least 10·d), one for all dimensions or one per dimension [default: the experiment's].
    #[arg(long, value_delimiter = ',', value_name = "N,..", allow_negative_numbers = true, value_parser = Whole::<usize>::new("≥ 10·d"))]
    pub particles: Option<Vec<usize>>,
    /// Rounds per trial [default: 40].
    #[arg(long, value_name = "T", allow_negative_numbers = true, value_parser = Whole::<usize>::new("≥ 1"))]
    pub rounds: Option<usize>,
    /// Statement budgets per turn [default: 1; fig2b: 0,1,2,4,6].
    #[arg(long, value_delimiter = ',', value_name = "U,..", allow_negative_numbers = true, value_parser = Whole::<usize>::new("from 0 to 64"))]
    pub budgets: Option<Vec<usize>>,
    /// Statement policies in place of `--budgets` (the help text gives the syntax; the
    /// README's "Statement policies" the rules).
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "POLICY,..",
        value_parser = parse_statements,
        help = "Statement policies in place of --budgets, comma-separated: fixed:U, threshold:θ[@U] (send while the model error is at least θ), gain:κ[@U] (while a statement lowers it by at least κ), at most U [default: --budgets's; frontier: fixed:0,1,2,4,6 and sweeps of threshold:θ@6 and gain:κ@6]"
    )]
    pub statements: Option<Vec<StatementPolicy>>,
    /// Seed of every generator [default: 0].
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = Whole::<u64>::new("≥ 0"))]
    pub seed: Option<u64>,
    /// Points per belief for the reported EMD, or 'full' [default: 500].
    #[arg(long, value_name = "N|full", allow_negative_numbers = true, value_parser = parse_emd_points)]
    pub emd_points: Option<EmdPoints>,
    /// The ToM-2 candidate set: tilted, raw or both [default: tilted].
    #[arg(long, value_name = "SET")]
    pub tom2_candidates: Option<CandidateSet>,
    /// gap: the belief-only rules to put against Ideal, comma-separated: evr, info-gain,
    /// volume-removal, thompson, disagreement, random [default: evr].
    #[arg(long, value_delimiter = ',', value_name = "RULE,..")]
    pub rules: Option<Vec<AcquisitionRule>>,
    /// The simulated teachers' rationality β, or 'inf' (noiseless); a list sweeps (noise)
    /// [default: inf; noise: inf,20,10,5,2,1]. A person's β is the console's --rationality.
    #[arg(long, value_delimiter = ',', value_name = "β|inf,..", value_parser = parse_teacher_beta)]
    pub teacher_rationality: Option<Vec<Option<f64>>>,
    /// The simulated teachers' tie band τ from 0 to below 1: they answer "about equal" when
    /// |a·x*| is inside it (needs a finite β: a sweep leaves out inf with a band); a list
    /// sweeps (noise) [default: 0].
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "τ,..",
        allow_negative_numbers = true
    )]
    pub teacher_tie: Option<Vec<f64>>,
    /// The probability from 0 to below 1 that a simulated teacher skips a query; a list
    /// sweeps (noise) [default: 0].
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "P,..",
        allow_negative_numbers = true
    )]
    pub teacher_skip: Option<Vec<f64>>,
    /// Probes of what each simulated teacher believes the learner believes, put in every
    /// trial's sessions and written to probes.csv (with probes.png and probes.svg for the
    /// weights probes): KIND@WHEN,… with KIND weights, ranking or prediction and WHEN
    /// handoff, statement, every:K or end, e.g. weights@handoff,prediction@end [default:
    /// none].
    #[arg(long, value_name = "KIND@WHEN,..", value_parser = parse_probes)]
    pub probes: Option<Schedule>,
    /// Worker threads [default: all cores]; results do not depend on it.
    #[arg(long, value_name = "J", allow_negative_numbers = true, value_parser = Whole::<usize>::new("≥ 1"))]
    pub jobs: Option<usize>,
    /// Run only the K-th of N deterministic slices of the trials (merge them afterwards).
    #[arg(long, value_name = "K/N", value_parser = Shard::parse)]
    pub shard: Option<Shard>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
}

impl SimArgs {
    fn plan(&self, experiment: Experiment) -> Result<Plan, Failure> {
        let mut s = experiment.defaults();
        if let Some(t) = self.trials {
            s.trials = t;
        }
        if let Some(d) = &self.dims {
            s.dims = d.clone();
            if self.particles.is_none() {
                // Keep the paper's particle density, N = 250·d.
                s.particles = d.iter().map(|d| 250 * d).collect();
            }
        }
        if let Some(n) = &self.particles {
            s.particles = n.clone();
        }
        if let Some(t) = self.rounds {
            s.rounds = t;
        }
        if let Some(u) = &self.budgets {
            s.budgets = u.clone();
        }
        if let Some(p) = &self.statements {
            // Fixed policies alone are budgets, so the plan is the one `--budgets` makes.
            let fixed: Option<Vec<usize>> = p
                .iter()
                .map(|p| match p {
                    StatementPolicy::Fixed(u) => Some(*u),
                    _ => None,
                })
                .collect();
            match fixed {
                Some(u) if experiment != Experiment::Frontier => {
                    s.budgets = u;
                    s.statements = Vec::new();
                }
                _ => s.statements = p.clone(),
            }
        }
        if let Some(seed) = self.seed {
            s.seed = seed;
        }
        if let Some(e) = self.emd_points {
            s.emd_points = e;
        }
        if let Some(c) = self.tom2_candidates {
            s.tom2_candidates = c;
        }
        if let Some(b) = &self.teacher_rationality {
            s.teacher_rationality = b.clone();
        }
        if let Some(t) = &self.teacher_tie {
            s.teacher_tie = t.clone();
        }
        if let Some(p) = &self.teacher_skip {
            s.teacher_skip = p.clone();
        }
        if let Some(p) = &self.probes {
            s.probes = p.clone();
        }
        // `all` gives the rules to its gap experiment; another experiment refuses them.
        if let Some(r) = &self.rules {
            if experiment == Experiment::Gap || self.experiment != "all" {
                s.rules = r.clone();
            }
        }
        Plan::new(experiment, s).map_err(|e| Failure::input(e.to_string()))
    }
}

/// A probe schedule, `KIND@WHEN,…` ([`Schedule`]); clap names the flag in its refusal.
fn parse_probes(s: &str) -> Result<Schedule, ScheduleError> {
    s.parse()
}

/// A simulated teacher's `β`: a positive number, or `inf` for the noiseless teacher.
fn parse_teacher_beta(s: &str) -> Result<Option<f64>, ValueError> {
    if s == "inf" {
        return Ok(None);
    }
    match s.parse::<f64>() {
        Ok(b) if b.is_finite() && b > 0.0 => Ok(Some(b)),
        _ => Err(ValueError::Rationality(s.to_string())),
    }
}

/// A progress bar with ETA on stderr, drawn only when stderr is a terminal: of a sweep's
/// runs, or (`study power`) of simulated studies.
pub(crate) struct Bar(ProgressBar);

impl Bar {
    /// A bar labelled `label`, counting `unit` (`runs`, `simulated studies`).
    pub(crate) fn new(quiet: bool, label: &str, unit: &str) -> Self {
        let target = if quiet || !std::io::stderr().is_terminal() {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        };
        let bar = ProgressBar::with_draw_target(Some(0), target);
        bar.set_style(
            ProgressStyle::with_template(
                &format!("{{msg:>6}} [{{bar:32}}] {{pos}}/{{len}} {unit}  {{elapsed_precise}} elapsed, ETA {{eta}}"),
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_message(label.to_string());
        Bar(bar)
    }
}

impl Progress for Bar {
    fn start(&self, total: usize, already_done: usize) {
        self.0.set_length(total as u64);
        self.0.set_position(already_done as u64);
        self.0.reset_eta();
    }
    fn run_done(&self) {
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}

/// Ctrl-C and SIGTERM set this flag; running trials finish and the outputs stay valid.
fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Registration fails only for forbidden signals, which these are not.
        let _ = signal_hook::flag::register(signal, Arc::clone(&flag));
    }
    flag
}

fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

pub fn run_sim(args: &SimArgs) -> Result<Exit, Failure> {
    if args.experiment == "merge" {
        return run_merge(args);
    }
    if args.experiment == "fig3" {
        return run_fig3(args);
    }
    if !args.dirs.is_empty() {
        return Err(Failure::input(format!(
            "unexpected argument '{}': only `sim merge` takes directories",
            args.dirs[0].display()
        )));
    }
    let experiments: Vec<Experiment> = if args.experiment == "all" {
        Experiment::ALL.to_vec()
    } else {
        vec![args.experiment.parse().map_err(Failure::input)?]
    };
    if let Some(0) = args.jobs {
        return Err(Failure::input("--jobs: must be at least 1"));
    }
    // Validate every plan before running any.
    let plans: Vec<Plan> = experiments
        .iter()
        .map(|&e| args.plan(e))
        .collect::<Result<_, _>>()?;
    let jobs = args.jobs.unwrap_or_else(default_jobs);
    for plan in &plans {
        check_plan_memory(plan, jobs)?;
        if !args.quiet {
            if let Some(line) = full_emd_estimate(plan, jobs) {
                crate::errln!("tomteach: {line}");
            }
        }
    }
    let interrupt = interrupt_flag();
    for plan in &plans {
        let dir = if plans.len() > 1 {
            args.out.join(plan.experiment.name())
        } else {
            args.out.clone()
        };
        let bar = Bar::new(args.quiet, plan.experiment.name(), "runs");
        let options = BatchOptions {
            jobs,
            shard: args.shard,
            interrupt: Arc::clone(&interrupt),
            progress: &bar,
        };
        let outcome = run_plan(plan, &dir, &options).map_err(|e| Failure::input(e.to_string()))?;
        if outcome.interrupted {
            crate::errln!(
                "tomteach: interrupted; {} of {} runs are in {} (run the same command again to resume)",
                outcome.runs_done,
                outcome.runs_total,
                dir.display()
            );
            return Ok(Exit::Interrupted);
        }
        if args.shard.is_none() {
            finish_report(plan, &outcome, &dir)?;
        }
        if !args.quiet {
            crate::errln!(
                "tomteach: {} — {} runs written to {}",
                plan.experiment,
                outcome.runs_done,
                dir.display()
            );
        }
    }
    Ok(Exit::Success)
}

/// `tomteach sim fig3`: one d = 3 ToM-2 run, drawn at its turn where the mean and ToM-2
/// statements differ most (`--seed`, `--particles N`, `--rounds`, `--emd-points`).
fn run_fig3(args: &SimArgs) -> Result<Exit, Failure> {
    let unused = [
        ("--trials", args.trials.is_some()),
        ("--dims", args.dims.is_some()),
        ("--budgets", args.budgets.is_some()),
        ("--statements", args.statements.is_some()),
        ("--tom2-candidates", args.tom2_candidates.is_some()),
        ("--jobs", args.jobs.is_some()),
        ("--shard", args.shard.is_some()),
        ("--probes", args.probes.is_some()),
        ("directories", !args.dirs.is_empty()),
    ];
    if let Some((flag, _)) = unused.iter().find(|(_, given)| *given) {
        return Err(Failure::input(format!(
            "{flag}: `sim fig3` is one d = 3 run and does not take it"
        )));
    }
    let mut settings = crate::sim::fig3::Fig3Settings::default();
    match args.particles.as_deref() {
        None => {}
        Some(&[n]) if n >= SessionConfig::min_particles(3) => settings.particles = n,
        Some(&[n]) => {
            return Err(Failure::input(format!(
                "--particles: at least 10·d = 30 particles are needed for d = 3 (got {n})"
            )))
        }
        Some(_) => return Err(Failure::input("--particles: `sim fig3` takes one number")),
    }
    settings.rounds = args.rounds.unwrap_or(settings.rounds);
    settings.seed = args.seed.unwrap_or(settings.seed);
    settings.emd_points = args.emd_points.unwrap_or(settings.emd_points);
    let scene =
        crate::sim::fig3::write(&args.out, &settings).map_err(|e| Failure::input(e.to_string()))?;
    if !args.quiet {
        for line in crate::sim::fig3::caption(&scene) {
            crate::errln!("tomteach: {line}");
        }
        crate::errln!(
            "tomteach: fig3.png and fig3.svg written to {}",
            args.out.display()
        );
    }
    Ok(Exit::Success)
}

/// With `--emd-points full`, what the exact EMDs of a plan will take when one is expected to
/// take over a second: every round of a run measures one model against the learner, whole
/// (the floor of a full belief is 0 without a solve), so a run solves `rounds + 1` of them.
/// The runs' bar (on a terminal) then shows the progress and its ETA.
fn full_emd_estimate(plan: &Plan, jobs: usize) -> Option<String> {
    if plan.settings.emd_points != EmdPoints::Full {
        return None;
    }
    let particles = plan.runs.iter().map(|r| r.particles).max()?;
    let each = crate::core::reduction::full_emd_seconds(particles, particles);
    if each <= 1.0 {
        return None;
    }
    let per_run = each * (plan.settings.rounds + 1) as f64;
    let at_once = jobs.clamp(1, plan.runs.len());
    let total = per_run * plan.runs.len() as f64 / at_once as f64;
    Some(format!(
        "{}: --emd-points full: each exact EMD of up to {particles} × {particles} particles takes about {each:.0} s, {} a run ({} rounds + 1), about {} for the plan's {} runs, {at_once} at once",
        plan.experiment,
        duration(per_run),
        plan.settings.rounds,
        duration(total),
        plan.runs.len()
    ))
}

/// Seconds as `42 s`, `7 min` or `3.5 h`.
fn duration(seconds: f64) -> String {
    if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

/// Refuses a plan whose largest run, times the runs going at once, needs more memory than
/// the machine has.
fn check_plan_memory(plan: &Plan, jobs: usize) -> Result<(), Failure> {
    let Some(run) = plan
        .runs
        .iter()
        .max_by_key(|r| plan.session_config(r).memory_estimate())
    else {
        return Ok(());
    };
    let at_once = jobs.clamp(1, plan.runs.len());
    let need = plan
        .session_config(run)
        .memory_estimate()
        .saturating_mul(at_once as u64);
    let what = format!(
        "{}, {at_once} runs at once (--jobs),",
        memory_settings(&run.particles.to_string(), plan.settings.emd_points)
    );
    memory_check(need, machine_memory(), &what).map_err(Failure::input)
}

/// Figures and `claims.md` for a complete plan (and `frontier.csv` for the frontier).
fn finish_report(plan: &Plan, outcome: &BatchOutcome, dir: &Path) -> Result<(), Failure> {
    let failed = |e: crate::sim::report::ReportError| Failure::input(e.to_string());
    let series = crate::sim::gain::gap_points_by_rule(&outcome.rows);
    let gap = (plan.experiment == Experiment::Gap).then_some(series.as_slice());
    write_figures(plan.experiment, &outcome.summary, gap, dir).map_err(failed)?;
    let probed = write_probes(&outcome.probes, dir).map_err(failed)?;
    let checked = match plan.experiment {
        Experiment::Noise => crate::sim::noise::check(&outcome.rows),
        Experiment::Frontier => {
            let points = frontier::points(&outcome.rows, plan.turns());
            let d = plan.runs.first().map_or(0, |r| r.d);
            write_atomic(
                &dir.join("frontier.csv"),
                &frontier::frontier_csv(&points).map_err(failed)?,
            )
            .map_err(failed)?;
            write_frontier(&points, d, dir).map_err(failed)?;
            frontier::check(&points)
        }
        e => claims::check(e, &outcome.rows, &outcome.summary),
    };
    let s = &plan.settings;
    let header = format!(
        "Settings: {} trials, d = {:?}, N = {:?}, T = {}, u = {:?}, seed {}, EMD points {:?}. \
         Figures: `{}.png`, `{}.svg`; data: `rounds.csv`, `summary.csv`.",
        s.trials,
        s.dims,
        s.particles,
        s.rounds,
        s.budgets,
        s.seed,
        s.emd_points,
        plan.experiment,
        plan.experiment
    );
    let header = if plan.names_policies() {
        let policies: Vec<String> = s.policies().iter().map(|p| p.to_string()).collect();
        format!(
            "{header} Statement policies: {}; `frontier.csv` holds each policy's point.",
            policies.join(", ")
        )
    } else {
        header
    };
    let header = match (plan.probed(), probed.is_empty()) {
        (false, _) => header,
        (true, true) => format!("{header} Probes ({}): `probes.csv`.", s.probes),
        (true, false) => format!(
            "{header} Probes ({}): `probes.csv`; the weights probes' model errors, measured \
             against modelled: `probes.png`, `probes.svg`.",
            s.probes
        ),
    };
    let header = if plan.names_teachers() {
        let teachers: Vec<String> = s
            .teachers()
            .iter()
            .map(|t| {
                crate::sim::noise::teacher_label(&[
                    t.rationality.unwrap_or(f64::INFINITY),
                    t.tie,
                    t.skip,
                ])
            })
            .collect();
        format!("{header} Simulated teachers: {}.", teachers.join("; "))
    } else {
        header
    };
    let md = claims::markdown(plan.experiment, &header, &checked);
    write_atomic(&dir.join("claims.md"), md.as_bytes()).map_err(|e| Failure::input(e.to_string()))
}

fn run_merge(args: &SimArgs) -> Result<Exit, Failure> {
    if args.dirs.is_empty() {
        return Err(Failure::input(
            "sim merge: give the shard directories to combine",
        ));
    }
    let (plan, outcome) =
        merge(&args.dirs, &args.out).map_err(|e| Failure::input(e.to_string()))?;
    if outcome.complete() {
        finish_report(&plan, &outcome, &args.out)?;
    } else {
        crate::errln!(
            "tomteach: merged {} of {} runs into {}; the rest are missing from the shards given",
            outcome.runs_done,
            outcome.runs_total,
            args.out.display()
        );
    }
    Ok(Exit::Success)
}
