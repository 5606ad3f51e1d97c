//! The paper's simulation study (§6) and the sweep it leaves for later, as plans of
//! independent runs.
//!
//! A *run* is one trial of one configuration (condition, `d`, `N`, budget `u`): a whole
//! simulated session of `T` rounds. Runs share nothing, and every generator of a run is
//! seeded from (seed, condition, d, N, trial, stream), so a plan gives the same numbers
//! however its runs are scheduled — on one thread, many, or many machines.
//!
//! | experiment | configurations (defaults) |
//! |---|---|
//! | `fig2a` | the five conditions at d = 20, N = 5000, u = 1 |
//! | `fig2b` | ToM-2 with u ∈ {0, 1, 2, 4, 6} (u = 0 is uninformed) plus Ideal, d = 20 |
//! | `fig2c` | EVR and Ideal at (d, N) = (20, 5000) and (40, 10000) |
//! | `gap`   | EVR and Ideal over d ∈ {10, 20, 40, 80} with N = 250·d (the paper's density), T = 20; `rules` puts other belief-only rules in EVR's place |
//! | `frontier` | ToM-2 under statement policies: fixed u ∈ {0, 1, 2, 4, 6} and sweeps of `threshold:θ@6` and `gain:κ@6` ([`super::frontier`]) |
//! | `noise` | the five conditions with simulated teachers of rationality β ∈ {∞, 20, 10, 5, 2, 1} (× tie bands × skip probabilities), d = 10, N = 2500, T = 20 |
//!
//! A plan's teachers are every combination of its `teacher_rationality`, `teacher_tie` and
//! `teacher_skip` lists ([`SimulatedTeacher`]); only `noise` sweeps them, the others take
//! one teacher for every run. Each teacher's runs share the seeds, targets and priors of
//! the others, so the noise levels are compared trial by trial.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::core::acquisition::AcquisitionRule;
use crate::core::reduction::EmdPoints;
use crate::core::statement::{CandidateSet, StatementPolicy};

use super::condition::Condition;
use super::probe::Schedule;
use super::session::{MetricScope, RoundMetrics, SessionConfig, SessionError, SimulatedTeacher};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Experiment {
    Fig2a,
    Fig2b,
    Fig2c,
    Gap,
    Noise,
    Frontier,
}

impl Experiment {
    /// The experiments `sim all` runs: the paper's figures and the gap sweep.
    pub const ALL: [Experiment; 4] = [
        Experiment::Fig2a,
        Experiment::Fig2b,
        Experiment::Fig2c,
        Experiment::Gap,
    ];

    /// Every experiment: [`Experiment::ALL`], the noise sweep and the statement frontier.
    pub const EVERY: [Experiment; 6] = [
        Experiment::Fig2a,
        Experiment::Fig2b,
        Experiment::Fig2c,
        Experiment::Gap,
        Experiment::Noise,
        Experiment::Frontier,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Experiment::Fig2a => "fig2a",
            Experiment::Fig2b => "fig2b",
            Experiment::Fig2c => "fig2c",
            Experiment::Gap => "gap",
            Experiment::Noise => "noise",
            Experiment::Frontier => "frontier",
        }
    }

    /// The paper's settings for this experiment.
    pub fn defaults(self) -> PlanSettings {
        let base = PlanSettings {
            trials: 50,
            dims: vec![20],
            particles: vec![5000],
            rounds: 40,
            budgets: vec![1],
            seed: 0,
            emd_points: EmdPoints::Reduced(500),
            tom2_candidates: CandidateSet::default(),
            rules: evr_only(),
            teacher_rationality: noiseless(),
            teacher_tie: zero(),
            teacher_skip: zero(),
            statements: Vec::new(),
            probes: Schedule::default(),
        };
        match self {
            Experiment::Fig2a => base,
            Experiment::Fig2b => PlanSettings {
                budgets: vec![0, 1, 2, 4, 6],
                ..base
            },
            Experiment::Fig2c => PlanSettings {
                dims: vec![20, 40],
                particles: vec![5000, 10000],
                ..base
            },
            // The proposition concerns the early, isotropic phase: 20 rounds cover it and
            // keep the d = 80, N = 20000 runs affordable.
            Experiment::Gap => PlanSettings {
                dims: vec![10, 20, 40, 80],
                particles: vec![2500, 5000, 10000, 20000],
                rounds: 20,
                ..base
            },
            Experiment::Noise => PlanSettings {
                dims: vec![10],
                particles: vec![2500],
                rounds: 20,
                teacher_rationality: vec![
                    None,
                    Some(20.0),
                    Some(10.0),
                    Some(5.0),
                    Some(2.0),
                    Some(1.0),
                ],
                ..base
            },
            Experiment::Frontier => PlanSettings {
                budgets: vec![6],
                statements: frontier_policies(),
                ..base
            },
        }
    }
}

impl fmt::Display for Experiment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is none of [`Experiment::EVERY`]'s (nor `all`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown experiment '{0}' (expected fig2a, fig2b, fig2c, gap, noise, frontier or all)")]
pub struct UnknownExperiment(pub String);

impl FromStr for Experiment {
    type Err = UnknownExperiment;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Experiment::EVERY
            .into_iter()
            .find(|e| e.name() == s)
            .ok_or_else(|| UnknownExperiment(s.to_string()))
    }
}

/// The sweep's adaptive policies send at most this many statements (the largest fixed `u`).
pub const SWEEP_MAX: usize = 6;

/// The frontier's policies ([`super::frontier`]): the paper's fixed budgets, then the threshold and gain sweeps.
pub fn frontier_policies() -> Vec<StatementPolicy> {
    let max = Some(SWEEP_MAX);
    let fixed = [0, 1, 2, 4, 6].map(StatementPolicy::Fixed);
    let thresholds =
        [1.0, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4].map(|theta| StatementPolicy::Threshold { theta, max });
    let gains =
        [0.1, 0.05, 0.02, 0.01, 0.005, 0.001].map(|kappa| StatementPolicy::Gain { kappa, max });
    fixed.into_iter().chain(thresholds).chain(gains).collect()
}

/// The settings a researcher can change. `particles` pairs with `dims` element by element
/// (one value applies to every `d`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlanSettings {
    pub trials: u64,
    pub dims: Vec<usize>,
    pub particles: Vec<usize>,
    pub rounds: usize,
    pub budgets: Vec<usize>,
    pub seed: u64,
    pub emd_points: EmdPoints,
    /// The ToM-2 candidate set (`plan.json` files written before this setting read as
    /// the default, tilted).
    #[serde(default)]
    pub tom2_candidates: CandidateSet,
    /// The belief-only rules `gap` runs beside Ideal (written only when not EVR alone, so
    /// older `plan.json` files read, and are written, as before).
    #[serde(default = "evr_only", skip_serializing_if = "is_evr_only")]
    pub rules: Vec<AcquisitionRule>,
    /// The simulated teachers' rationalities `β` (`None`: noiseless), tie bands and skip
    /// probabilities; the plan's teachers are every combination (written only when not
    /// the paper's noiseless teacher alone).
    #[serde(default = "noiseless", skip_serializing_if = "is_noiseless")]
    pub teacher_rationality: Vec<Option<f64>>,
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub teacher_tie: Vec<f64>,
    #[serde(default = "zero", skip_serializing_if = "is_zero")]
    pub teacher_skip: Vec<f64>,
    /// The statement policies of the statement conditions, in place of `budgets` (each
    /// `fixed:u` is the budget `u`; a policy without `@u` sends at most the first budget).
    /// Empty, and not written, when the budgets say it all, so older `plan.json` files
    /// read, and are written, as before.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub statements: Vec<StatementPolicy>,
    /// The probes every run's sessions put (`probes.csv`, [`super::probe_rows`]); empty,
    /// and not written, without `--probes`, so older `plan.json` files read as before.
    #[serde(default, skip_serializing_if = "Schedule::is_empty")]
    pub probes: Schedule,
}

impl PlanSettings {
    /// Every combination of the teacher lists, rationality slowest; the noiseless teacher
    /// (`β = ∞`) takes no tie band, so its combinations with a band are left out.
    pub fn teachers(&self) -> Vec<SimulatedTeacher> {
        let mut out = Vec::new();
        for &rationality in &self.teacher_rationality {
            for &tie in &self.teacher_tie {
                if rationality.is_none() && tie != 0.0 {
                    continue;
                }
                for &skip in &self.teacher_skip {
                    out.push(SimulatedTeacher {
                        rationality,
                        tie,
                        skip,
                    });
                }
            }
        }
        out
    }
}

fn noiseless() -> Vec<Option<f64>> {
    vec![None]
}

fn is_noiseless(v: &Vec<Option<f64>>) -> bool {
    *v == noiseless()
}

fn zero() -> Vec<f64> {
    vec![0.0]
}

fn is_zero(v: &Vec<f64>) -> bool {
    *v == zero()
}

fn evr_only() -> Vec<AcquisitionRule> {
    vec![AcquisitionRule::Evr]
}

fn is_evr_only(rules: &Vec<AcquisitionRule>) -> bool {
    *rules == evr_only()
}

/// One trial of one configuration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Run {
    pub experiment: Experiment,
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    pub budget: usize,
    pub trial: u64,
    /// The run's simulated teacher: its place in [`PlanSettings::teachers`].
    #[serde(default)]
    pub teacher: usize,
    /// An adaptive statement policy's place in [`PlanSettings::statements`] (`None`: the
    /// paper's fixed `budget`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub policy: Option<usize>,
}

impl Run {
    /// A file-name-safe key, unique within a plan.
    pub fn key(&self) -> String {
        let teacher = match self.teacher {
            0 => String::new(),
            k => format!("-k{k}"),
        };
        let policy = self.policy.map_or(String::new(), |p| format!("-p{p}"));
        format!(
            "{}-{}-d{}-n{}-u{}{policy}{teacher}-t{}",
            self.experiment, self.condition, self.d, self.particles, self.budget, self.trial
        )
    }
}

/// A validated experiment: its settings and its runs in canonical order.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub experiment: Experiment,
    pub settings: PlanSettings,
    pub runs: Vec<Run>,
}

/// A problem with an experiment's settings, naming the flag.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{flag}: {message}")]
pub struct PlanError {
    pub flag: &'static str,
    pub message: String,
}

fn bad(flag: &'static str, message: impl Into<String>) -> PlanError {
    PlanError {
        flag,
        message: message.into(),
    }
}

impl Plan {
    pub fn new(experiment: Experiment, settings: PlanSettings) -> Result<Self, PlanError> {
        if settings.trials == 0 {
            return Err(bad("--trials", "must be at least 1"));
        }
        if settings.rounds == 0 {
            return Err(bad("--rounds", "must be at least 1"));
        }
        if settings.dims.is_empty() {
            return Err(bad("--dims", "needs at least one dimension"));
        }
        if let Some(d) = settings.dims.iter().find(|&&d| d < 2) {
            return Err(bad(
                "--dims",
                format!("every d must be at least 2 (got {d})"),
            ));
        }
        if let Some(n) = settings.particles.iter().find(|&&n| n == 0) {
            return Err(bad(
                "--particles",
                format!("every N must be at least 1 (got {n})"),
            ));
        }
        let pairs: Vec<(usize, usize)> = match settings.particles.len() {
            1 => settings
                .dims
                .iter()
                .map(|&d| (d, settings.particles[0]))
                .collect(),
            n if n == settings.dims.len() => settings
                .dims
                .iter()
                .copied()
                .zip(settings.particles.iter().copied())
                .collect(),
            n => {
                return Err(bad(
                    "--particles",
                    format!(
                        "give one N, or one per dimension ({} for --dims), not {n}",
                        settings.dims.len()
                    ),
                ))
            }
        };
        if let Some(&(d, n)) = pairs
            .iter()
            .find(|&&(d, n)| n < SessionConfig::min_particles(d))
        {
            let e = SessionError::TooFewParticles {
                d,
                min: SessionConfig::min_particles(d),
                got: n,
            };
            return Err(bad("--particles", e.to_string()));
        }
        if settings.budgets.is_empty() {
            return Err(bad("--budgets", "needs at least one budget"));
        }
        if let Some(u) = settings
            .budgets
            .iter()
            .find(|&&u| u > super::session::MAX_BUDGET)
        {
            return Err(bad(
                "--budgets",
                format!(
                    "a budget is at most {} (got {u})",
                    super::session::MAX_BUDGET
                ),
            ));
        }
        if let Some(p) = settings
            .policies()
            .iter()
            .find(|p| p.max(settings.budgets[0]) > super::session::MAX_BUDGET)
        {
            return Err(bad(
                "--statements",
                format!(
                    "a policy sends at most {} statements (got {p})",
                    super::session::MAX_BUDGET
                ),
            ));
        }
        if experiment == Experiment::Frontier && settings.policies().len() < 2 {
            return Err(bad(
                "--statements",
                "the frontier needs at least two policies",
            ));
        }
        if settings.rules.is_empty() {
            return Err(bad("--rules", "needs at least one rule"));
        }
        if let Some(r) = settings
            .rules
            .iter()
            .enumerate()
            .find_map(|(i, r)| settings.rules[..i].contains(r).then_some(r))
        {
            return Err(bad("--rules", format!("'{r}' is given twice")));
        }
        if experiment != Experiment::Gap && !is_evr_only(&settings.rules) {
            return Err(bad("--rules", "only the gap experiment takes rules"));
        }
        for (flag, len) in [
            ("--teacher-rationality", settings.teacher_rationality.len()),
            ("--teacher-tie", settings.teacher_tie.len()),
            ("--teacher-skip", settings.teacher_skip.len()),
        ] {
            if len == 0 {
                return Err(bad(flag, "needs at least one value"));
            }
            if len > 1 && experiment != Experiment::Noise {
                return Err(bad(
                    flag,
                    "only the noise experiment sweeps teachers; give one value",
                ));
            }
        }
        if settings.teachers().is_empty() {
            let e = SimulatedTeacher {
                tie: settings.teacher_tie[0],
                ..SimulatedTeacher::default()
            };
            let message = e.check().err().map(|e| e.1).unwrap_or_default();
            return Err(bad("--teacher-tie", message));
        }
        for t in settings.teachers() {
            t.check().map_err(|(what, message)| {
                let flag = match what {
                    "rationality" => "--teacher-rationality",
                    "skip" => "--teacher-skip",
                    _ => "--teacher-tie",
                };
                bad(flag, message)
            })?;
        }
        if let EmdPoints::Reduced(0) = settings.emd_points {
            return Err(bad("--emd-points", "must be at least 1, or 'full'"));
        }
        // Configurations: (condition, budget) per experiment, over every (d, N).
        let policies = 0..settings.policies().len();
        let configs: Vec<(Condition, (usize, Option<usize>))> = match experiment {
            Experiment::Fig2a | Experiment::Noise => Condition::ALL
                .into_iter()
                .map(|c| {
                    (
                        c,
                        if c.statements().is_some() {
                            settings.policy_config(0)
                        } else {
                            (0, None)
                        },
                    )
                })
                .collect(),
            Experiment::Fig2b => policies
                .map(|i| (Condition::Tom2, settings.policy_config(i)))
                .chain([(Condition::Ideal, (0, None))])
                .collect(),
            Experiment::Frontier => policies
                .map(|i| (Condition::Tom2, settings.policy_config(i)))
                .collect(),
            Experiment::Fig2c => vec![(Condition::Evr, (0, None)), (Condition::Ideal, (0, None))],
            Experiment::Gap => settings
                .rules
                .iter()
                .map(|&r| (Condition::of_rule(r), (0, None)))
                .chain([(Condition::Ideal, (0, None))])
                .collect(),
        };
        let mut runs = Vec::new();
        for &(d, particles) in &pairs {
            for teacher in 0..settings.teachers().len() {
                for &(condition, (budget, policy)) in &configs {
                    for trial in 0..settings.trials {
                        runs.push(Run {
                            experiment,
                            condition,
                            d,
                            particles,
                            budget,
                            trial,
                            teacher,
                            policy,
                        });
                    }
                }
            }
        }
        Ok(Plan {
            experiment,
            settings,
            runs,
        })
    }

    /// The session a run plays: the paper's protocol with this plan's settings, measuring
    /// only the model of the seat that just taught.
    pub fn session_config(&self, run: &Run) -> SessionConfig {
        let mut config = SessionConfig {
            d: run.d,
            particles: run.particles,
            rounds: self.settings.rounds,
            budget: run.budget,
            seed: self.settings.seed,
            trial: run.trial,
            emd_points: self.settings.emd_points,
            metric_scope: MetricScope::ActiveSeat,
            ..SessionConfig::paper(run.condition)
        };
        config.statement.candidate_set = self.settings.tom2_candidates;
        config.teacher = self.teacher_of(run);
        config.statements = self.policy_of(run);
        config.probes = self.settings.probes.clone();
        config
    }

    pub(super) fn teacher_of(&self, run: &Run) -> SimulatedTeacher {
        self.settings
            .teachers()
            .get(run.teacher)
            .copied()
            .unwrap_or_default()
    }

    /// Whether `rounds.csv` names each row's teacher: in the noise experiment, and
    /// wherever the teacher is not the paper's noiseless one.
    pub fn names_teachers(&self) -> bool {
        self.experiment == Experiment::Noise
            || self.settings.teachers() != [SimulatedTeacher::default()]
    }

    /// Plays one run to the end and returns its rows, round 0 first (its probes'
    /// rows too: [`Plan::play_probed`]).
    pub fn play(&self, run: &Run) -> Result<Vec<RoundRow>, SessionError> {
        Ok(self.play_probed(run)?.0)
    }
}

/// One row of `rounds.csv` (docs/contracts.md): one round of one run. Its fields, in order, are the
/// file's columns ([`ROUND_COLUMNS`](super::report::ROUND_COLUMNS)); it is made from a run
/// and the session's [`RoundMetrics`] by [`RoundRow::new`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RoundRow {
    pub experiment: Experiment,
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    pub budget: usize,
    pub trial: u64,
    /// 0 is the prior.
    pub round: usize,
    /// The seat that taught this round, from 1 (empty for round 0).
    pub seat: Option<usize>,
    pub alignment: f64,
    /// EMD between that seat's model and the learner after the round (empty for EVR).
    pub model_emd: Option<f64>,
    /// The EMD's sampling floor at the learner's belief.
    pub floor: f64,
    /// `V(a)` on the learner of the applied constraint.
    pub removed_mass: Option<f64>,
    pub statements_sent: usize,
    pub statements_withheld: usize,
    /// Cumulative counts of the learner's belief.
    pub resamples: u64,
    pub regenerations: u64,
    pub rejected: u64,
    /// The simulated teacher's `β` (`inf`: noiseless), tie band and skip probability;
    /// columns only where [`Plan::names_teachers`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_rationality: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_tie: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_skip: Option<f64>,
    /// The run's statement policy (`none` for a condition without statements); a column
    /// only where [`Plan::names_policies`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statements: Option<String>,
}

impl RoundRow {
    /// The row of one round of `run`: the run's columns, then the round's metrics as
    /// `rounds.csv` reports them — the seat counted from 1, and the model error of the seat
    /// that taught (of seat 1 at round 0, before anyone has). The only constructor: it
    /// names every field of [`Run`] and [`RoundMetrics`], so a metric added to the session
    /// does not compile until the row takes it or says here why not.
    ///
    /// `teacher` fills the teacher's columns (`β` as `inf` when noiseless), given where the
    /// plan [names its teachers](Plan::names_teachers); else they are left out.
    pub fn new(run: &Run, metrics: &RoundMetrics, teacher: Option<SimulatedTeacher>) -> Self {
        let Run {
            experiment,
            condition,
            d,
            particles,
            budget,
            trial,
            // The teacher's index is a key, not a column: `teacher` gives its parameters.
            teacher: _,
            // The policy's index is a key; [`Plan::play`] names the policy.
            policy: _,
        } = *run;
        let RoundMetrics {
            round,
            seat,
            alignment,
            ref model_emd,
            floor,
            removed_mass,
            resamples,
            regenerations,
            rejected,
            statements_sent,
            statements_withheld,
            // The reduction offset lets a save's EMDs be recomputed from its beliefs; a
            // study keeps no beliefs, so its rows leave it out.
            offset: _,
        } = *metrics;
        let measured = seat.or((round == 0).then_some(0));
        RoundRow {
            experiment,
            condition,
            d,
            particles,
            budget,
            trial,
            round,
            seat: seat.map(|s| s + 1),
            alignment,
            model_emd: measured.and_then(|s| model_emd.get(s).copied().flatten()),
            floor,
            removed_mass,
            statements_sent,
            statements_withheld,
            resamples,
            regenerations,
            rejected,
            teacher_rationality: teacher.map(|t| t.rationality.unwrap_or(f64::INFINITY)),
            teacher_tie: teacher.map(|t| t.tie),
            teacher_skip: teacher.map(|t| t.skip),
            statements: None,
        }
    }

    /// A row with only what a test of the study's arithmetic sets; every count is 0, and
    /// the seat, model error and removed mass are empty.
    #[cfg(test)]
    pub(crate) fn bare(
        experiment: Experiment,
        condition: Condition,
        (d, particles): (usize, usize),
        (trial, round): (u64, usize),
        alignment: f64,
    ) -> Self {
        let run = Run {
            experiment,
            condition,
            d,
            particles,
            budget: 1,
            trial,
            teacher: 0,
            policy: None,
        };
        let metrics = RoundMetrics {
            round,
            seat: None,
            alignment,
            model_emd: Vec::new(),
            floor: 0.0,
            removed_mass: None,
            resamples: 0,
            regenerations: 0,
            rejected: 0,
            statements_sent: 0,
            statements_withheld: 0,
            offset: None,
        };
        RoundRow::new(&run, &metrics, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_counts_seats_from_1_and_reports_the_model_of_the_seat_that_taught() {
        let run = Run {
            experiment: Experiment::Fig2a,
            condition: Condition::Tom2,
            d: 20,
            particles: 5000,
            budget: 2,
            trial: 7,
            teacher: 1,
            policy: None,
        };
        let metrics = RoundMetrics {
            round: 5,
            seat: Some(2),
            alignment: 0.5,
            model_emd: vec![Some(0.1), None, Some(0.3)],
            floor: 0.01,
            removed_mass: Some(0.4),
            resamples: 3,
            regenerations: 1,
            rejected: 2,
            statements_sent: 1,
            statements_withheld: 1,
            offset: Some(0.25),
        };
        let row = RoundRow::new(&run, &metrics, None);
        assert_eq!(
            (
                row.experiment,
                row.condition,
                row.d,
                row.particles,
                row.budget,
                row.trial
            ),
            (Experiment::Fig2a, Condition::Tom2, 20, 5000, 2, 7)
        );
        assert_eq!(
            (row.round, row.seat, row.model_emd),
            (5, Some(3), Some(0.3))
        );
        assert_eq!(
            (row.alignment, row.floor, row.removed_mass),
            (0.5, 0.01, Some(0.4))
        );
        assert_eq!(
            (row.statements_sent, row.statements_withheld),
            (metrics.statements_sent, metrics.statements_withheld)
        );
        assert_eq!((row.resamples, row.regenerations, row.rejected), (3, 1, 2));
        let prior = RoundMetrics {
            round: 0,
            seat: None,
            ..metrics
        };
        let row = RoundRow::new(&run, &prior, None);
        assert_eq!((row.seat, row.model_emd), (None, Some(0.1)));
        assert_eq!(
            (row.teacher_rationality, row.teacher_tie, row.teacher_skip),
            (None, None, None)
        );
        let noisy = SimulatedTeacher {
            rationality: Some(5.0),
            tie: 0.1,
            skip: 0.2,
        };
        let row = RoundRow::new(&run, &prior, Some(noisy));
        assert_eq!(
            (row.teacher_rationality, row.teacher_tie, row.teacher_skip),
            (Some(5.0), Some(0.1), Some(0.2))
        );
        let row = RoundRow::new(&run, &prior, Some(SimulatedTeacher::default()));
        assert_eq!(row.teacher_rationality, Some(f64::INFINITY));
    }
}
