//! `claims.md`: the paper's predictions checked on a run's own numbers, with their noise.
//!
//! Trials are paired: within a trial every condition faces the same target from the same
//! prior particles (common random numbers), so each comparison is made trial by trial. A
//! claim reports the mean of the per-trial differences, oriented so that the claim says it
//! is positive, with its Student-t 95% confidence interval over trials (`n − 1` degrees of
//! freedom; [`super::stats`]). The verdict is **PASS** when the interval lies on the claimed
//! side of 0, **FAIL** when it lies on the other, and **INCONCLUSIVE** otherwise, with the
//! number of trials a decision would take at the observed spread. A claim that does not
//! apply to the run's settings is **NOT APPLICABLE**, with the reason.
//!
//! * **P1** (fig2a): every teacher-guided condition has higher alignment than EVR at every
//!   round — per-round verdicts, with the rounds where each holds; the claim itself is
//!   judged on simultaneous (Bonferroni) intervals over the rounds.
//! * **Order** (fig2a): Ideal > ToM-2 > Mean > Uninformed in alignment averaged over rounds.
//! * **ToM-2 vs Mean** (fig2a): ToM-2's model error averaged over rounds is lower than
//!   Mean's, and its alignment averaged over rounds higher.
//! * **P3** (fig2a): among the drifting teacher conditions (uninformed, mean, tom2), the
//!   one with the lower model error has the higher alignment, for each pair; (fig2b) the
//!   model error decreases in the budget `u`.
//! * **P2** (fig2c, gap): the Ideal − EVR alignment gap averaged over rounds is larger at
//!   the higher dimension. Different dimensions are different trials, so the two gaps are
//!   compared as independent samples (Welch). It does not apply when every round is in the
//!   early phase `t < d` of the smaller dimension, where Proposition 1 predicts the *ratio*
//!   of the gains to grow, not their difference.
//! * **Gap slope** (gap): the log–log slope of the first-round Ideal/EVR gain ratio against
//!   `d` is positive (Proposition 1 predicts ½), with intervals by the delta method; one
//!   such claim for every other belief-only rule the run holds (Remark 1).

use std::collections::BTreeMap;
use std::fmt::Write;

use super::condition::Condition;
use super::experiment::{Experiment, RoundRow};
use super::gain::{first_round_gains_against, rules_in, slope_interval, GapPoint};
use super::report::SummaryRow;
use super::stats::{Interval, Verdict};

/// One checked claim.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub name: String,
    pub verdict: Verdict,
    pub detail: String,
}

fn label(c: Condition) -> &'static str {
    match c {
        Condition::Evr => "EVR",
        Condition::Ideal => "Ideal",
        Condition::Uninformed => "Uninformed",
        Condition::Mean => "Mean",
        Condition::Tom2 => "ToM-2",
        Condition::InfoGain => "info gain",
        Condition::VolumeRemoval => "volume removal",
        Condition::Thompson => "Thompson",
        Condition::Disagreement => "disagreement",
        Condition::Random => "random",
    }
}

/// Which quantity of a round a comparison uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Quantity {
    Alignment,
    ModelError,
}

/// One series' rows: trial → round → row.
type Trials<'a> = BTreeMap<u64, BTreeMap<usize, &'a RoundRow>>;

/// The rows of a run, indexed by series.
struct Data<'a> {
    series: BTreeMap<(Condition, usize, usize), Trials<'a>>,
}

impl<'a> Data<'a> {
    fn new(rows: &'a [RoundRow]) -> Self {
        let mut series: BTreeMap<(Condition, usize, usize), Trials<'a>> = BTreeMap::new();
        for r in rows {
            series
                .entry((r.condition, r.d, r.budget))
                .or_default()
                .entry(r.trial)
                .or_default()
                .insert(r.round, r);
        }
        Data { series }
    }

    /// The first series of `cond` (at `d` and budget `u` when given).
    fn get(&self, cond: Condition, d: Option<usize>, u: Option<usize>) -> Option<&Trials<'a>> {
        self.series
            .iter()
            .find(|((c, dd, uu), _)| {
                *c == cond && d.is_none_or(|d| d == *dd) && u.is_none_or(|u| u == *uu)
            })
            .map(|(_, t)| t)
    }

    fn dims(&self) -> Vec<usize> {
        let mut d: Vec<usize> = self.series.keys().map(|k| k.1).collect();
        d.sort_unstable();
        d.dedup();
        d
    }
}

fn value(r: &RoundRow, q: Quantity) -> Option<f64> {
    match q {
        Quantity::Alignment => Some(r.alignment),
        Quantity::ModelError => r.model_emd,
    }
}

/// Per trial: the quantity averaged over rounds ≥ 1.
fn averaged(t: &Trials, q: Quantity) -> BTreeMap<u64, f64> {
    t.iter()
        .filter_map(|(trial, rounds)| {
            let v: Vec<f64> = rounds
                .iter()
                .filter(|(r, _)| **r >= 1)
                .filter_map(|(_, row)| value(row, q))
                .collect();
            (!v.is_empty()).then(|| (*trial, v.iter().sum::<f64>() / v.len() as f64))
        })
        .collect()
}

/// Per trial: the quantity at `round`.
fn at_round(t: &Trials, q: Quantity, round: usize) -> BTreeMap<u64, f64> {
    t.iter()
        .filter_map(|(trial, rounds)| Some((*trial, value(rounds.get(&round)?, q)?)))
        .collect()
}

/// `a − b` for the trials both have.
fn paired(a: &BTreeMap<u64, f64>, b: &BTreeMap<u64, f64>) -> Vec<f64> {
    a.iter().filter_map(|(t, x)| Some(x - b.get(t)?)).collect()
}

fn rounds_of(t: &Trials) -> Vec<usize> {
    let mut r: Vec<usize> = t.values().flat_map(|m| m.keys().copied()).collect();
    r.sort_unstable();
    r.dedup();
    r.retain(|&r| r >= 1);
    r
}

/// One line of a comparison: its interval, verdict and, when undecided, the trials a
/// decision would take.
pub(crate) fn line(what: &str, i: &Interval) -> String {
    let v = i.verdict();
    let mut s = format!("- {what}: {} → {}", i.describe(), v.label());
    if v == Verdict::Inconclusive {
        s.push_str(&format!("; {}", needed(std::iter::once(i))));
    }
    s
}

/// "a decision would take about K trials at the observed spread" for the undecided ones.
fn needed<'i>(intervals: impl Iterator<Item = &'i Interval>) -> String {
    let mut worst: Option<usize> = Some(0);
    for i in intervals.filter(|i| i.verdict() == Verdict::Inconclusive) {
        worst = match (worst, i.trials_needed()) {
            (Some(w), Some(k)) => Some(w.max(k)),
            _ => None,
        };
    }
    match worst {
        Some(k) => format!("a decision would take about {k} trials at the observed spread"),
        None => "the trials a decision would take cannot be estimated (one trial, or no difference at all)".into(),
    }
}

fn not_applicable(name: &str, reason: impl Into<String>) -> Claim {
    Claim {
        name: name.into(),
        verdict: Verdict::NotApplicable,
        detail: format!("- {}\n", reason.into()),
    }
}

/// Per-round verdicts of `a − b`: the rounds where each verdict of the 95% interval
/// holds. The claim "at every round" is judged on simultaneous intervals (Bonferroni over
/// the `R` rounds, each at `1 − 0.05/R`), so that one of 40 rounds landing on the wrong side
/// by chance does not decide it: it FAILs only where a round is below 0 with 95%
/// confidence for the rounds jointly.
fn per_round(a: &Trials, b: &Trials, q: Quantity, what: &str, detail: &mut String) -> Verdict {
    let rounds = rounds_of(a);
    let joint = 1.0 - 0.05 / rounds.len().max(1) as f64;
    let mut by: BTreeMap<Verdict, Vec<usize>> = BTreeMap::new();
    let mut overall: BTreeMap<Verdict, Vec<usize>> = BTreeMap::new();
    let mut undecided = Vec::new();
    for &r in &rounds {
        let diffs = paired(&at_round(a, q, r), &at_round(b, q, r));
        let (Some(i), Some(j)) = (Interval::paired(&diffs), Interval::paired_at(&diffs, joint))
        else {
            continue;
        };
        by.entry(i.verdict()).or_default().push(r);
        overall.entry(j.verdict()).or_default().push(r);
        if j.verdict() == Verdict::Inconclusive {
            undecided.push(j);
        }
    }
    let count = |m: &BTreeMap<Verdict, Vec<usize>>, v: Verdict| m.get(&v).map_or(0, Vec::len);
    let list = |m: &BTreeMap<Verdict, Vec<usize>>, v: Verdict| {
        m.get(&v).map_or("none".into(), |r| ranges(r))
    };
    let total: usize = by.values().map(Vec::len).sum();
    let _ = writeln!(
        detail,
        "- {what}: PASS at {}/{total} rounds ({}), FAIL at {} ({}), INCONCLUSIVE at {} ({})",
        count(&by, Verdict::Pass),
        list(&by, Verdict::Pass),
        count(&by, Verdict::Fail),
        list(&by, Verdict::Fail),
        count(&by, Verdict::Inconclusive),
        list(&by, Verdict::Inconclusive),
    );
    let mut s = format!(
        "  jointly over the {total} rounds (Bonferroni, family-wise 95%): PASS at {}, FAIL at {}",
        list(&overall, Verdict::Pass),
        list(&overall, Verdict::Fail),
    );
    if !undecided.is_empty() {
        s.push_str(&format!(
            "; undecided at {}, where {}",
            list(&overall, Verdict::Inconclusive),
            needed(undecided.iter())
        ));
    }
    let _ = writeln!(detail, "{s}");
    if total == 0 {
        Verdict::NotApplicable
    } else {
        Verdict::all(overall.keys().copied())
    }
}

/// Compresses a sorted list of rounds into ranges: `1–5, 8, 10–12`.
fn ranges(rounds: &[usize]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < rounds.len() {
        let mut j = i;
        while j + 1 < rounds.len() && rounds[j + 1] == rounds[j] + 1 {
            j += 1;
        }
        out.push(if i == j {
            rounds[i].to_string()
        } else {
            format!("{}–{}", rounds[i], rounds[j])
        });
        i = j + 1;
    }
    if out.is_empty() {
        "none".into()
    } else {
        out.join(", ")
    }
}

const P1: &str = "P1: every teacher-guided condition above EVR at every round";
const ORDER: &str = "Order: Ideal > ToM-2 > Mean > Uninformed (alignment averaged over rounds)";
const VERSUS: &str =
    "ToM-2 vs Mean: lower model error and higher alignment (each averaged over rounds)";
const TRACKING: &str = "P3: alignment ordering tracks model-error ordering";
const BUDGET: &str = "P3: model error decreasing in the statement budget u";
const P2: &str = "P2: the teacher–EVR gap widens with d at matched rounds";
const SLOPE: &str = "Gap: first-round teacher/EVR gain ratio grows with d (slope ½ predicted)";

fn p1(data: &Data) -> Claim {
    let Some(evr) = data.get(Condition::Evr, None, None) else {
        return not_applicable(P1, "the run has no EVR condition");
    };
    let mut detail = String::new();
    let mut verdicts = Vec::new();
    for cond in [
        Condition::Ideal,
        Condition::Uninformed,
        Condition::Mean,
        Condition::Tom2,
    ] {
        let Some(c) = data.get(cond, None, None) else {
            continue;
        };
        let what = format!("{} − EVR alignment", label(cond));
        verdicts.push(per_round(c, evr, Quantity::Alignment, &what, &mut detail));
        if let Some(i) = Interval::paired(&paired(
            &averaged(c, Quantity::Alignment),
            &averaged(evr, Quantity::Alignment),
        )) {
            let _ = writeln!(detail, "  (averaged over rounds: {})", i.describe());
        }
    }
    Claim {
        name: P1.into(),
        verdict: Verdict::all(verdicts),
        detail,
    }
}

/// Comparisons `a − b` of a quantity averaged over rounds, each claimed positive.
fn averaged_claim(
    name: &str,
    data: &Data,
    parts: &[(Condition, Condition, Quantity, &str)],
) -> Claim {
    let mut detail = String::new();
    let mut verdicts = Vec::new();
    for &(a, b, q, what) in parts {
        let (Some(ta), Some(tb)) = (data.get(a, None, None), data.get(b, None, None)) else {
            return not_applicable(
                name,
                format!("the run lacks the {} or {} condition", label(a), label(b)),
            );
        };
        let Some(i) = Interval::paired(&paired(&averaged(ta, q), &averaged(tb, q))) else {
            return not_applicable(name, format!("no paired trials for {what}"));
        };
        let _ = writeln!(detail, "{}", line(what, &i));
        verdicts.push(i.verdict());
    }
    Claim {
        name: name.into(),
        verdict: Verdict::all(verdicts),
        detail,
    }
}

fn order(data: &Data) -> Claim {
    let q = Quantity::Alignment;
    averaged_claim(
        ORDER,
        data,
        &[
            (
                Condition::Ideal,
                Condition::Tom2,
                q,
                "Ideal − ToM-2 alignment",
            ),
            (
                Condition::Tom2,
                Condition::Mean,
                q,
                "ToM-2 − Mean alignment",
            ),
            (
                Condition::Mean,
                Condition::Uninformed,
                q,
                "Mean − Uninformed alignment",
            ),
        ],
    )
}

fn versus(data: &Data) -> Claim {
    averaged_claim(
        VERSUS,
        data,
        &[
            (
                Condition::Mean,
                Condition::Tom2,
                Quantity::ModelError,
                "Mean − ToM-2 model error",
            ),
            (
                Condition::Tom2,
                Condition::Mean,
                Quantity::Alignment,
                "ToM-2 − Mean alignment",
            ),
        ],
    )
}

fn p3_tracking(data: &Data) -> Claim {
    let conds = [Condition::Uninformed, Condition::Mean, Condition::Tom2];
    let mut detail = String::new();
    let mut verdicts = Vec::new();
    for (k, &a) in conds.iter().enumerate() {
        for &b in &conds[k + 1..] {
            let (Some(ta), Some(tb)) = (data.get(a, None, None), data.get(b, None, None)) else {
                return not_applicable(TRACKING, "the run lacks a drifting teacher condition");
            };
            let err = Interval::paired(&paired(
                &averaged(ta, Quantity::ModelError),
                &averaged(tb, Quantity::ModelError),
            ));
            let Some(err) = err else {
                return not_applicable(TRACKING, "no paired model errors");
            };
            let _ = writeln!(
                detail,
                "{}",
                line(&format!("{} − {} model error", label(a), label(b)), &err)
            );
            // The condition with the lower model error must have the higher alignment.
            let (lower, higher) = match err.verdict() {
                Verdict::Fail => (ta, tb),
                Verdict::Pass => (tb, ta),
                _ => {
                    let _ = writeln!(
                        detail,
                        "  which of {} and {} has the lower model error is undecided, so the pair is INCONCLUSIVE",
                        label(a),
                        label(b)
                    );
                    verdicts.push(Verdict::Inconclusive);
                    continue;
                }
            };
            let names = if std::ptr::eq(lower, ta) {
                (a, b)
            } else {
                (b, a)
            };
            if let Some(i) = Interval::paired(&paired(
                &averaged(lower, Quantity::Alignment),
                &averaged(higher, Quantity::Alignment),
            )) {
                let _ = writeln!(
                    detail,
                    "  {}",
                    line(
                        &format!(
                            "{} − {} alignment (lower error, so claimed higher)",
                            label(names.0),
                            label(names.1)
                        ),
                        &i
                    )
                    .trim_start_matches("- ")
                );
                verdicts.push(i.verdict());
            }
        }
    }
    Claim {
        name: TRACKING.into(),
        verdict: Verdict::all(verdicts),
        detail,
    }
}

fn p3_budget(data: &Data) -> Claim {
    let mut budgets: Vec<usize> = data
        .series
        .keys()
        .filter(|k| k.0 == Condition::Tom2)
        .map(|k| k.2)
        .collect();
    budgets.dedup();
    if budgets.len() < 2 {
        return not_applicable(BUDGET, "needs at least two statement budgets");
    }
    let mut detail = String::new();
    let mut verdicts = Vec::new();
    for w in budgets.windows(2) {
        let (Some(lo), Some(hi)) = (
            data.get(Condition::Tom2, None, Some(w[0])),
            data.get(Condition::Tom2, None, Some(w[1])),
        ) else {
            continue;
        };
        let Some(i) = Interval::paired(&paired(
            &averaged(lo, Quantity::ModelError),
            &averaged(hi, Quantity::ModelError),
        )) else {
            continue;
        };
        let _ = writeln!(
            detail,
            "{}",
            line(
                &format!("model error at u = {} − at u = {}", w[0], w[1]),
                &i
            )
        );
        verdicts.push(i.verdict());
    }
    Claim {
        name: BUDGET.into(),
        verdict: Verdict::all(verdicts),
        detail,
    }
}

/// Per trial at `d`: the Ideal − EVR alignment gap (averaged over rounds, or at `round`).
fn gaps(data: &Data, d: usize, round: Option<usize>) -> Vec<f64> {
    let (Some(ideal), Some(evr)) = (
        data.get(Condition::Ideal, Some(d), None),
        data.get(Condition::Evr, Some(d), None),
    ) else {
        return Vec::new();
    };
    let q = Quantity::Alignment;
    match round {
        None => paired(&averaged(ideal, q), &averaged(evr, q)),
        Some(r) => paired(&at_round(ideal, q, r), &at_round(evr, q, r)),
    }
}

fn p2(data: &Data, rounds: usize) -> Claim {
    let dims = data.dims();
    if dims.len() < 2 {
        return not_applicable(P2, "needs at least two dimensions");
    }
    if rounds < dims[0] {
        return not_applicable(
            P2,
            format!(
                "T = {rounds} rounds are all in the early phase t < d = {} of the smallest dimension, \
                 where Proposition 1 predicts the ratio of the gains to grow with d, not their \
                 difference (see the gap-slope claim)",
                dims[0]
            ),
        );
    }
    let mut detail = String::new();
    let mut verdicts = Vec::new();
    for w in dims.windows(2) {
        let Some(i) = Interval::welch(&gaps(data, w[1], None), &gaps(data, w[0], None)) else {
            continue;
        };
        let _ = writeln!(
            detail,
            "{}",
            line(
                &format!(
                    "Ideal − EVR gap at d = {} minus at d = {} (Welch, averaged over rounds)",
                    w[1], w[0]
                ),
                &i
            )
        );
        verdicts.push(i.verdict());
        let mut by: BTreeMap<Verdict, Vec<usize>> = BTreeMap::new();
        for r in 1..=rounds {
            if let Some(i) = Interval::welch(&gaps(data, w[1], Some(r)), &gaps(data, w[0], Some(r)))
            {
                by.entry(i.verdict()).or_default().push(r);
            }
        }
        let list = |v: Verdict| by.get(&v).map_or("none".into(), |r| ranges(r));
        let _ = writeln!(
            detail,
            "  by round: PASS at {}, FAIL at {}, INCONCLUSIVE at {}",
            list(Verdict::Pass),
            list(Verdict::Fail),
            list(Verdict::Inconclusive)
        );
    }
    Claim {
        name: P2.into(),
        verdict: Verdict::all(verdicts),
        detail,
    }
}

fn gap_slope(rows: &[RoundRow], rule: Condition) -> Claim {
    let name = match rule {
        Condition::Evr => SLOPE.to_string(),
        c => format!(
            "Gap ({c}): first-round teacher/rule gain ratio grows with d (slope ½ predicted)"
        ),
    };
    let gains = first_round_gains_against(rows, rule);
    let points: Vec<GapPoint> = gains.iter().map(|g| g.4).collect();
    let Some((slope, lo, hi)) = slope_interval(&points) else {
        return not_applicable(&name, "needs first-round gains at two dimensions or more");
    };
    let mut detail = String::new();
    for (d, n, gi, ge, p) in &gains {
        let _ = writeln!(
            detail,
            "- d = {d} (N = {n}): first-round gain Ideal {gi:.4}, {} {ge:.4}, ratio {:.3} (95% CI [{:.3}, {:.3}], n = {}; √d = {:.3})",
            label(rule),
            p.ratio,
            p.lo,
            p.hi,
            p.trials,
            (*d as f64).sqrt()
        );
    }
    let verdict = if lo > 0.0 {
        Verdict::Pass
    } else if hi < 0.0 {
        Verdict::Fail
    } else {
        Verdict::Inconclusive
    };
    let fmt = |x: f64| {
        if x.is_finite() {
            format!("{x:.3}")
        } else if x > 0.0 {
            "+∞".into()
        } else {
            "−∞".into()
        }
    };
    let _ = writeln!(
        detail,
        "- log–log slope of the ratio against d: {slope:+.3} (95% CI [{}, {}]) → {}; Proposition 1 predicts 0.5, which the interval {}",
        fmt(lo),
        fmt(hi),
        verdict.label(),
        if lo <= 0.5 && 0.5 <= hi { "contains" } else { "excludes" }
    );
    if verdict == Verdict::Inconclusive {
        let _ = writeln!(
            detail,
            "- undecided: more trials narrow the interval as 1/√n"
        );
    }
    Claim {
        name,
        verdict,
        detail,
    }
}

/// The claims that apply to `experiment`. `rounds` is the run's `T`.
pub fn check(experiment: Experiment, rows: &[RoundRow], summary: &[SummaryRow]) -> Vec<Claim> {
    let data = Data::new(rows);
    let rounds = summary.iter().map(|r| r.round).max().unwrap_or(0);
    match experiment {
        Experiment::Fig2a => vec![p1(&data), order(&data), versus(&data), p3_tracking(&data)],
        Experiment::Fig2b => vec![p3_budget(&data)],
        Experiment::Fig2c => vec![p2(&data, rounds)],
        // The noise sweep's claims are `sim::noise`'s, the frontier's `sim::frontier`'s.
        Experiment::Noise | Experiment::Frontier => Vec::new(),
        Experiment::Gap => {
            let rules = rules_in(rows);
            let slopes = rules.into_iter().map(|c| gap_slope(rows, c));
            std::iter::once(p2(&data, rounds)).chain(slopes).collect()
        }
    }
}

/// Renders claims as Markdown.
pub fn markdown(experiment: Experiment, header: &str, claims: &[Claim]) -> String {
    let mut s = format!(
        "# Claims checked on this run: {experiment}\n\n{header}\n\n\
         Each comparison is a mean per-trial difference, oriented so that the claim says it is \
         positive (trials are paired: every condition of a trial faces the same target from the \
         same prior), with its Student-t 95% confidence interval over trials. PASS: the \
         interval lies above 0; FAIL: below 0; INCONCLUSIVE: it contains 0, with the trials a \
         decision would take at the observed spread. A claim made of several comparisons \
         passes when all pass and fails when any fails.\n\n"
    );
    for c in claims {
        let _ = writeln!(s, "## {} — {}\n\n{}", c.verdict.label(), c.name, c.detail);
    }
    s
}

#[cfg(test)]
mod tests;
