//! `sim frontier`: what a statement buys per interruption. The paper sends a fixed `u`
//! statements at every hand-off (§6, Fig. 2b) and notes that "each statement adds
//! interruption and workload for the human teacher", while the model error it traces
//! (the EMD of eq. 6) could decide "when a statement is worth its cost". Each point of the
//! frontier is one statement policy ([`StatementPolicy`]) of the ToM-2 condition at the
//! paper's settings: fixed `u ∈ {0, 1, 2, 4, 6}`, and sweeps of `threshold:θ@6` and
//! `gain:κ@6`. Its x is the statements sent per teacher turn, its y the learner's alignment
//! `x̄·x*` at `T` and the mean modelled model error over rounds `1..T`, each with its
//! Student-t 95% interval over trials.
//!
//! `claims.md` asks whether an adaptive policy beats a fixed budget at an equal number of
//! statements: at each fixed budget's mean statement count, each adaptive sweep is
//! interpolated linearly between its two policies whose mean counts bracket it (the same
//! weights for every trial), and the interpolated value is compared with the fixed
//! budget's trial by trial (trials share targets and priors).

use std::collections::BTreeMap;
use std::fmt::Write;

use serde::Serialize;

use crate::core::statement::StatementPolicy;
use crate::core::transport::DECISION_TOLERANCE;

use super::claims::{line, Claim};
use super::experiment::{Plan, PlanSettings, RoundRow, Run};
use super::report::ReportError;
use super::stats::{t95, Interval, Verdict};

impl PlanSettings {
    /// The statement policies the plan runs: `statements`, else `fixed:u` of each budget.
    pub fn policies(&self) -> Vec<StatementPolicy> {
        if self.statements.is_empty() {
            self.budgets
                .iter()
                .map(|&u| StatementPolicy::Fixed(u))
                .collect()
        } else {
            self.statements.clone()
        }
    }

    /// Policy `i`'s run settings: its most statements (the run's budget) and, for an
    /// adaptive one, its place in `statements`.
    pub(super) fn policy_config(&self, i: usize) -> (usize, Option<usize>) {
        let p = self.policies()[i];
        let u = p.max(self.budgets.first().copied().unwrap_or(1));
        (u, (!p.is_fixed()).then_some(i))
    }
}

impl Plan {
    /// A run's adaptive statement policy, its most statements the run's budget.
    pub(super) fn policy_of(&self, run: &Run) -> Option<StatementPolicy> {
        let p = *self.settings.statements.get(run.policy?)?;
        Some(match p {
            StatementPolicy::Threshold { theta, .. } => StatementPolicy::Threshold {
                theta,
                max: Some(run.budget),
            },
            StatementPolicy::Gain { kappa, .. } => StatementPolicy::Gain {
                kappa,
                max: Some(run.budget),
            },
            fixed => fixed,
        })
    }

    /// Whether `rounds.csv` names each row's statement policy (a `statements` column): in
    /// the frontier, and wherever a policy is adaptive.
    pub fn names_policies(&self) -> bool {
        self.experiment == super::experiment::Experiment::Frontier
            || self.settings.policies().iter().any(|p| !p.is_fixed())
    }

    /// Teacher turns (hand-offs) in a run of this plan.
    pub fn turns(&self) -> usize {
        let Some(run) = self.runs.first() else {
            return 0;
        };
        let order = self.session_config(run).turn_order();
        (1..=self.settings.rounds)
            .filter(|&r| order.starts_turn(r))
            .count()
    }
}

/// One trial of one policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrialPoint {
    /// Statements sent per teacher turn.
    pub sent: f64,
    /// Alignment `x̄·x*` after round `T`.
    pub alignment: f64,
    /// Mean modelled model error over rounds `1..T` (of the seat that taught each round).
    pub model_emd: f64,
}

/// A mean with its Student-t 95% interval over trials (`lo = hi = mean` for one trial).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    pub mean: f64,
    pub lo: f64,
    pub hi: f64,
}

impl Estimate {
    fn of(values: impl Iterator<Item = f64>) -> Estimate {
        let v: Vec<f64> = values.collect();
        let n = v.len() as f64;
        let mean = v.iter().sum::<f64>() / n;
        let half = if v.len() > 1 {
            let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
            t95(n - 1.0) * (var / n).sqrt()
        } else {
            0.0
        };
        Estimate {
            mean,
            lo: mean - half,
            hi: mean + half,
        }
    }
}

/// One policy's point of the frontier.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyPoint {
    pub policy: StatementPolicy,
    pub trials: BTreeMap<u64, TrialPoint>,
    pub sent: Estimate,
    pub alignment: Estimate,
    pub model_emd: Estimate,
    /// On the Pareto frontier of (fewer statements, higher alignment) and of (fewer
    /// statements, lower model error).
    pub pareto_alignment: bool,
    pub pareto_model_emd: bool,
}

/// The frontier's points, one per policy in the rows (in the order they first appear),
/// from `rounds.csv` rows that name their policy; `turns` is the teacher turns of a run.
pub fn points(rows: &[RoundRow], turns: usize) -> Vec<PolicyPoint> {
    let mut order: Vec<String> = Vec::new();
    let mut runs: BTreeMap<(String, u64), Vec<&RoundRow>> = BTreeMap::new();
    for r in rows {
        let Some(policy) = &r.statements else {
            continue;
        };
        if !order.contains(policy) {
            order.push(policy.clone());
        }
        runs.entry((policy.clone(), r.trial)).or_default().push(r);
    }
    let mut out: Vec<PolicyPoint> = order
        .iter()
        .filter_map(|name| {
            let policy: StatementPolicy = name.parse().ok()?;
            let trials: BTreeMap<u64, TrialPoint> = runs
                .range((name.clone(), 0)..=(name.clone(), u64::MAX))
                .filter_map(|((_, trial), rs)| {
                    let last = rs.iter().max_by_key(|r| r.round)?;
                    let taught: Vec<&&RoundRow> = rs.iter().filter(|r| r.round > 0).collect();
                    let emd: Vec<f64> = taught.iter().filter_map(|r| r.model_emd).collect();
                    let sent: usize = taught.iter().map(|r| r.statements_sent).sum();
                    Some((
                        *trial,
                        TrialPoint {
                            sent: sent as f64 / turns.max(1) as f64,
                            alignment: last.alignment,
                            model_emd: emd.iter().sum::<f64>() / emd.len().max(1) as f64,
                        },
                    ))
                })
                .collect();
            (!trials.is_empty()).then(|| PolicyPoint {
                policy,
                sent: Estimate::of(trials.values().map(|t| t.sent)),
                alignment: Estimate::of(trials.values().map(|t| t.alignment)),
                model_emd: Estimate::of(trials.values().map(|t| t.model_emd)),
                trials,
                pareto_alignment: false,
                pareto_model_emd: false,
            })
        })
        .collect();
    let xs: Vec<f64> = out.iter().map(|p| p.sent.mean).collect();
    let align: Vec<f64> = out.iter().map(|p| p.alignment.mean).collect();
    let emd: Vec<f64> = out.iter().map(|p| -p.model_emd.mean).collect();
    // Mean model errors are sums of EMDs, so they are compared to the decision tolerance
    // (two policies that play the same sessions, as `threshold:0@u` and `fixed:u`, tie
    // whatever the solver's last bits); alignments and counts do not depend on those bits.
    let (on_a, on_e) = (
        pareto(&xs, &align, 0.0),
        pareto(&xs, &emd, DECISION_TOLERANCE),
    );
    for (i, p) in out.iter_mut().enumerate() {
        p.pareto_alignment = on_a[i];
        p.pareto_model_emd = on_e[i];
    }
    out
}

/// Which points no other dominates: none has fewer (or as few) statements `x` and a better
/// (or as good) `y`, one of them strictly. Two `y` within `tolerance` of the larger in
/// magnitude are as good as each other (neither is better).
pub fn pareto(x: &[f64], y: &[f64], tolerance: f64) -> Vec<bool> {
    let better = |a: f64, b: f64| a > b + tolerance * a.abs().max(b.abs());
    (0..x.len())
        .map(|i| {
            !(0..x.len()).any(|j| {
                j != i && x[j] <= x[i] && !better(y[i], y[j]) && (x[j] < x[i] || better(y[j], y[i]))
            })
        })
        .collect()
}

/// The columns of `frontier.csv`, in order.
pub const FRONTIER_COLUMNS: [&str; 15] = [
    "statements",
    "policy",
    "level",
    "max",
    "trials",
    "sent_per_turn_mean",
    "sent_per_turn_lo",
    "sent_per_turn_hi",
    "alignment_mean",
    "alignment_lo",
    "alignment_hi",
    "model_emd_mean",
    "model_emd_lo",
    "model_emd_hi",
    "pareto",
];

/// `frontier.csv`: one row per policy (intervals are Student-t 95% over trials; `pareto`
/// says on which frontiers the point lies: `alignment`, `model_emd`, both or neither).
pub fn frontier_csv(points: &[PolicyPoint]) -> Result<Vec<u8>, ReportError> {
    let bad =
        |e: csv::Error| ReportError::format(std::path::Path::new("frontier.csv"), e.to_string());
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(FRONTIER_COLUMNS).map_err(bad)?;
    for p in points {
        let level = match p.policy {
            StatementPolicy::Fixed(_) => String::new(),
            StatementPolicy::Threshold { theta: x, .. }
            | StatementPolicy::Gain { kappa: x, .. } => x.to_string(),
        };
        let pareto = match (p.pareto_alignment, p.pareto_model_emd) {
            (true, true) => "both",
            (true, false) => "alignment",
            (false, true) => "model_emd",
            (false, false) => "",
        };
        let mut record = vec![
            p.policy.to_string(),
            p.policy.name().to_string(),
            level,
            p.policy.max(0).to_string(),
            p.trials.len().to_string(),
        ];
        for e in [p.sent, p.alignment, p.model_emd] {
            record.extend([e.mean, e.lo, e.hi].map(|v| v.to_string()));
        }
        record.push(pareto.to_string());
        w.write_record(&record).map_err(bad)?;
    }
    w.into_inner()
        .map_err(|e| ReportError::format(std::path::Path::new("frontier.csv"), e.to_string()))
}

/// Per trial, an adaptive sweep's value at statement count `x`: linear between the two
/// policies whose mean counts bracket `x` (`None` outside the sweep's range).
fn interpolated(
    sweep: &[&PolicyPoint],
    x: f64,
    value: impl Fn(&TrialPoint) -> f64,
) -> Option<(BTreeMap<u64, f64>, String)> {
    let mut s: Vec<&PolicyPoint> = sweep.to_vec();
    s.sort_by(|a, b| a.sent.mean.total_cmp(&b.sent.mean));
    let k = s
        .windows(2)
        .position(|w| w[0].sent.mean <= x && x <= w[1].sent.mean)?;
    let (a, b) = (s[k], s[k + 1]);
    let span = b.sent.mean - a.sent.mean;
    let w = if span > 0.0 {
        (x - a.sent.mean) / span
    } else {
        0.0
    };
    let per_trial = a
        .trials
        .iter()
        .filter_map(|(t, pa)| {
            let pb = b.trials.get(t)?;
            Some((*t, (1.0 - w) * value(pa) + w * value(pb)))
        })
        .collect();
    Some((per_trial, format!("between {} and {}", a.policy, b.policy)))
}

const ALIGNMENT: &str = "an adaptive policy beats a fixed budget at an equal number of statements: higher alignment at T";
const MODEL_ERROR: &str = "an adaptive policy beats a fixed budget at an equal number of statements: lower mean model error";

/// The frontier's claims: for each adaptive sweep, at each fixed budget `u ≥ 1` whose
/// statement count the sweep reaches, the paired difference in alignment at `T`
/// (adaptive − fixed) and in mean model error (fixed − adaptive); each claim passes when
/// every comparison does.
pub fn check(points: &[PolicyPoint]) -> Vec<Claim> {
    let fixed: Vec<&PolicyPoint> = points
        .iter()
        .filter(|p| matches!(p.policy, StatementPolicy::Fixed(u) if u > 0))
        .collect();
    let mut claims = Vec::new();
    for family in ["threshold", "gain"] {
        let sweep: Vec<&PolicyPoint> = points
            .iter()
            .filter(|p| p.policy.name() == family)
            .collect();
        for (name, alignment) in [(ALIGNMENT, true), (MODEL_ERROR, false)] {
            let name = format!("Frontier ({family}): {name}");
            let mut detail = String::new();
            let mut verdicts = Vec::new();
            if sweep.len() < 2 || fixed.is_empty() {
                let _ = writeln!(
                    detail,
                    "- needs at least two {family} policies and a fixed budget u ≥ 1"
                );
            }
            for f in fixed.iter().filter(|_| sweep.len() >= 2) {
                let x = f.sent.mean;
                let value = |t: &TrialPoint| if alignment { t.alignment } else { t.model_emd };
                let Some((adaptive, between)) = interpolated(&sweep, x, value) else {
                    let _ = writeln!(
                        detail,
                        "- {}: its {x:.2} statements per turn are outside the {family} sweep's range",
                        f.policy
                    );
                    continue;
                };
                let diffs: Vec<f64> = adaptive
                    .iter()
                    .filter_map(|(t, a)| {
                        let v = value(f.trials.get(t)?);
                        Some(if alignment { a - v } else { v - a })
                    })
                    .collect();
                let Some(i) = Interval::paired(&diffs) else {
                    continue;
                };
                let what = if alignment {
                    format!(
                        "alignment at T, {family} ({between}) − {} at {x:.2} statements per turn",
                        f.policy
                    )
                } else {
                    format!(
                        "mean model error, {} − {family} ({between}) at {x:.2} statements per turn",
                        f.policy
                    )
                };
                let _ = writeln!(detail, "{}", line(&what, &i));
                verdicts.push(i.verdict());
            }
            claims.push(Claim {
                name,
                verdict: Verdict::all(verdicts),
                detail,
            });
        }
    }
    claims
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pareto_frontier_keeps_the_undominated_points() {
        let x = [0.0, 1.0, 1.0, 2.0, 3.0];
        let y = [0.1, 0.5, 0.4, 0.5, 0.9];
        assert_eq!(pareto(&x, &y, 0.0), [true, true, false, false, true]);
    }

    #[test]
    fn a_near_tie_on_the_frontier_is_no_domination() {
        // Two policies that played the same sessions: the same count, model errors that
        // differ in their last bits. Without the tolerance one would dominate the other.
        let x = [1.0, 1.0, 2.0];
        let y = [-0.3, -0.3 * (1.0 + 1e-12), -0.1];
        assert_eq!(pareto(&x, &y, 0.0), [true, false, true]);
        assert_eq!(pareto(&x, &y, DECISION_TOLERANCE), [true, true, true]);
        // A real difference still dominates.
        let y = [-0.3, -0.3 * (1.0 + 1e-6), -0.1];
        assert_eq!(pareto(&x, &y, DECISION_TOLERANCE), [true, false, true]);
    }

    #[test]
    fn the_default_policies_have_no_commas_and_read_back() {
        for p in super::super::experiment::frontier_policies() {
            let text = p.to_string();
            assert!(!text.contains(','));
            assert_eq!(text.parse::<StatementPolicy>().unwrap(), p);
        }
    }
}
