//! `claims.md`: the paper's predictions checked on a run's own numbers.
//!
//! * **P1** (fig2a): every teacher-guided condition has higher mean alignment than EVR —
//!   checked round by round; PASS only if it holds at every round.
//! * **P2** (fig2c, gap): the Ideal − EVR alignment gap at matched rounds is larger at the
//!   higher dimension — PASS if the gap averaged over rounds is larger, with the rounds
//!   where it holds listed.
//! * **P3** (fig2a): the alignment ordering of the drifting teacher conditions (uninformed,
//!   mean, tom2) is the reverse of their model-error ordering; (fig2b) the model error
//!   decreases in the budget `u`.
//! * **Order** (fig2a): Ideal > ToM-2 > Mean > Uninformed in alignment averaged over rounds.
//! * **Gap slope** (gap): the log–log slope of the first-round Ideal/EVR gain ratio against
//!   `d`, which Proposition 1 predicts to be ½ — reported with the measured ratios.
//!
//! A FAIL is reported as such, with the figures behind it.

use std::collections::BTreeMap;
use std::fmt::Write;

use super::condition::Condition;
use super::experiment::{Experiment, RoundRow};
use super::figures::GapPoint;
use super::report::SummaryRow;

/// One checked claim.
#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub name: String,
    pub pass: bool,
    pub detail: String,
}

type Curve = BTreeMap<usize, f64>;

fn alignment_curve(
    summary: &[SummaryRow],
    cond: Condition,
    d: Option<usize>,
    budget: Option<usize>,
) -> Curve {
    summary
        .iter()
        .filter(|r| {
            r.condition == cond
                && d.is_none_or(|d| r.d == d)
                && budget.is_none_or(|u| r.budget == u)
        })
        .map(|r| (r.round, r.alignment_mean))
        .collect()
}

fn emd_curve(summary: &[SummaryRow], cond: Condition, budget: Option<usize>) -> Curve {
    summary
        .iter()
        .filter(|r| r.condition == cond && budget.is_none_or(|u| r.budget == u))
        .filter_map(|r| Some((r.round, r.model_emd_mean?)))
        .collect()
}

/// Mean over rounds ≥ 1.
fn average(c: &Curve) -> f64 {
    let v: Vec<f64> = c
        .iter()
        .filter(|(r, _)| **r >= 1)
        .map(|(_, v)| *v)
        .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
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

fn p1(summary: &[SummaryRow]) -> Claim {
    let evr = alignment_curve(summary, Condition::Evr, None, None);
    let mut pass = true;
    let mut detail = String::new();
    for cond in [
        Condition::Ideal,
        Condition::Uninformed,
        Condition::Mean,
        Condition::Tom2,
    ] {
        let c = alignment_curve(summary, cond, None, None);
        let rounds: Vec<usize> = c.keys().copied().filter(|&r| r >= 1).collect();
        let holds: Vec<usize> = rounds
            .iter()
            .copied()
            .filter(|r| evr.get(r).is_some_and(|e| c[r] > *e))
            .collect();
        pass &= holds.len() == rounds.len() && !rounds.is_empty();
        let _ = writeln!(
            detail,
            "- {cond} > EVR at {}/{} rounds (rounds {}); mean alignment {:.4} vs {:.4}",
            holds.len(),
            rounds.len(),
            ranges(&holds),
            average(&c),
            average(&evr)
        );
    }
    Claim {
        name: "P1: every teacher-guided condition above EVR at every round".into(),
        pass,
        detail,
    }
}

fn order(summary: &[SummaryRow]) -> Claim {
    let conds = [
        Condition::Ideal,
        Condition::Tom2,
        Condition::Mean,
        Condition::Uninformed,
    ];
    let means: Vec<f64> = conds
        .iter()
        .map(|&c| average(&alignment_curve(summary, c, None, None)))
        .collect();
    let pass = means.windows(2).all(|w| w[0] > w[1]);
    let mut detail = String::new();
    for (c, m) in conds.iter().zip(&means) {
        let _ = writeln!(detail, "- {c}: mean alignment over rounds {m:.4}");
    }
    // Round-by-round, for the record.
    let curves: Vec<Curve> = conds
        .iter()
        .map(|&c| alignment_curve(summary, c, None, None))
        .collect();
    let rounds: Vec<usize> = curves[0].keys().copied().filter(|&r| r >= 1).collect();
    let holds: Vec<usize> = rounds
        .iter()
        .copied()
        .filter(|r| {
            let v: Option<Vec<f64>> = curves.iter().map(|c| c.get(r).copied()).collect();
            v.is_some_and(|v| v.windows(2).all(|w| w[0] > w[1]))
        })
        .collect();
    let _ = writeln!(
        detail,
        "- the full order holds at {}/{} rounds ({})",
        holds.len(),
        rounds.len(),
        ranges(&holds)
    );
    Claim {
        name: "Order: Ideal > ToM-2 > Mean > Uninformed (alignment averaged over rounds)".into(),
        pass,
        detail,
    }
}

fn p3_tracking(summary: &[SummaryRow]) -> Claim {
    let conds = [Condition::Uninformed, Condition::Mean, Condition::Tom2];
    let mut rows: Vec<(Condition, f64, f64)> = conds
        .iter()
        .map(|&c| {
            (
                c,
                average(&alignment_curve(summary, c, None, None)),
                average(&emd_curve(summary, c, None)),
            )
        })
        .collect();
    let by_alignment: Vec<Condition> = {
        rows.sort_by(|a, b| b.1.total_cmp(&a.1));
        rows.iter().map(|r| r.0).collect()
    };
    let by_error: Vec<Condition> = {
        let mut r = rows.clone();
        r.sort_by(|a, b| a.2.total_cmp(&b.2));
        r.iter().map(|r| r.0).collect()
    };
    let pass = by_alignment == by_error;
    let mut detail = String::new();
    for (c, a, e) in &rows {
        let _ = writeln!(
            detail,
            "- {c}: mean alignment {a:.4}, mean model EMD {e:.4}"
        );
    }
    let names = |v: &[Condition]| v.iter().map(|c| c.name()).collect::<Vec<_>>().join(" > ");
    let _ = writeln!(
        detail,
        "- highest alignment first: {}",
        names(&by_alignment)
    );
    let _ = writeln!(detail, "- lowest model error first: {}", names(&by_error));
    Claim {
        name: "P3: alignment ordering tracks model-error ordering".into(),
        pass,
        detail,
    }
}

fn p3_budget(summary: &[SummaryRow]) -> Claim {
    let mut budgets: Vec<usize> = summary
        .iter()
        .filter(|r| r.condition == Condition::Tom2)
        .map(|r| r.budget)
        .collect();
    budgets.sort_unstable();
    budgets.dedup();
    let errors: Vec<f64> = budgets
        .iter()
        .map(|&u| average(&emd_curve(summary, Condition::Tom2, Some(u))))
        .collect();
    let pass = budgets.len() >= 2 && errors.windows(2).all(|w| w[1] < w[0]);
    let mut detail = String::new();
    for (u, e) in budgets.iter().zip(&errors) {
        let a = average(&alignment_curve(summary, Condition::Tom2, None, Some(*u)));
        let _ = writeln!(
            detail,
            "- u = {u}: mean model EMD {e:.4}, mean alignment {a:.4}"
        );
    }
    Claim {
        name: "P3: model error decreasing in the statement budget u".into(),
        pass,
        detail,
    }
}

fn p2(summary: &[SummaryRow]) -> Claim {
    let mut dims: Vec<usize> = summary.iter().map(|r| r.d).collect();
    dims.sort_unstable();
    dims.dedup();
    let gap = |d: usize| -> Curve {
        let ideal = alignment_curve(summary, Condition::Ideal, Some(d), None);
        let evr = alignment_curve(summary, Condition::Evr, Some(d), None);
        ideal
            .iter()
            .filter(|(r, _)| **r >= 1)
            .filter_map(|(r, v)| Some((*r, v - evr.get(r)?)))
            .collect()
    };
    let mut pass = dims.len() >= 2;
    let mut detail = String::new();
    for w in dims.windows(2) {
        let (lo, hi) = (gap(w[0]), gap(w[1]));
        let holds: Vec<usize> = lo
            .iter()
            .filter(|(r, g)| hi.get(r).is_some_and(|h| h > g))
            .map(|(r, _)| *r)
            .collect();
        let (ml, mh) = (average(&lo), average(&hi));
        pass &= mh > ml;
        let _ = writeln!(
            detail,
            "- mean Ideal − EVR gap {ml:.4} at d = {} vs {mh:.4} at d = {}; larger at d = {} in {}/{} rounds ({})",
            w[0],
            w[1],
            w[1],
            holds.len(),
            lo.len(),
            ranges(&holds)
        );
    }
    Claim {
        name: "P2: the teacher–EVR gap widens with d at matched rounds".into(),
        pass,
        detail,
    }
}

/// First-round gains per `d`: mean over trials of `φ₁ − φ₀` for Ideal and EVR, and their ratio.
pub fn first_round_gains(rows: &[RoundRow]) -> Vec<(usize, usize, f64, f64, GapPoint)> {
    let mut gains: BTreeMap<(usize, usize, Condition), Vec<f64>> = BTreeMap::new();
    let mut start: BTreeMap<(usize, Condition, u64), f64> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.round == 0) {
        start.insert((r.d, r.condition, r.trial), r.alignment);
    }
    for r in rows.iter().filter(|r| r.round == 1) {
        if let Some(a0) = start.get(&(r.d, r.condition, r.trial)) {
            gains
                .entry((r.d, r.particles, r.condition))
                .or_default()
                .push(r.alignment - a0);
        }
    }
    let mean = |v: &Vec<f64>| v.iter().sum::<f64>() / v.len() as f64;
    let mut out = Vec::new();
    let keys: Vec<(usize, usize)> = {
        let mut k: Vec<(usize, usize)> = gains.keys().map(|(d, n, _)| (*d, *n)).collect();
        k.dedup();
        k
    };
    for (d, n) in keys {
        let (Some(ideal), Some(evr)) = (
            gains.get(&(d, n, Condition::Ideal)),
            gains.get(&(d, n, Condition::Evr)),
        ) else {
            continue;
        };
        let (gi, ge) = (mean(ideal), mean(evr));
        out.push((d, n, gi, ge, GapPoint { d, ratio: gi / ge }));
    }
    out
}

/// Least-squares slope of `log ratio` against `log d`.
pub fn log_log_slope(points: &[GapPoint]) -> Option<f64> {
    let valid: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.ratio > 0.0 && p.ratio.is_finite())
        .map(|p| ((p.d as f64).ln(), p.ratio.ln()))
        .collect();
    if valid.len() < 2 {
        return None;
    }
    let n = valid.len() as f64;
    let mx = valid.iter().map(|p| p.0).sum::<f64>() / n;
    let my = valid.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = valid.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = valid.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    Some(sxy / sxx)
}

fn gap_slope(rows: &[RoundRow]) -> Claim {
    let gains = first_round_gains(rows);
    let points: Vec<GapPoint> = gains.iter().map(|g| g.4).collect();
    let slope = log_log_slope(&points);
    let mut detail = String::new();
    for (d, n, gi, ge, p) in &gains {
        let _ = writeln!(
            detail,
            "- d = {d} (N = {n}): first-round gain Ideal {gi:.4}, EVR {ge:.4}, ratio {:.3} (√d = {:.3})",
            p.ratio,
            (*d as f64).sqrt()
        );
    }
    let increasing = points.windows(2).all(|w| w[1].ratio > w[0].ratio);
    let _ = writeln!(
        detail,
        "- log–log slope of the ratio against d: {} (Proposition 1: 0.5); ratio increasing in d: {}",
        slope.map_or("n/a".into(), |s| format!("{s:.3}")),
        if increasing { "yes" } else { "no" }
    );
    Claim {
        name: "Gap: first-round teacher/EVR gain ratio grows with d (slope ½ predicted)".into(),
        pass: increasing && slope.is_some_and(|s| s > 0.0),
        detail,
    }
}

/// The claims that apply to `experiment`.
pub fn check(experiment: Experiment, rows: &[RoundRow], summary: &[SummaryRow]) -> Vec<Claim> {
    match experiment {
        Experiment::Fig2a => vec![p1(summary), order(summary), p3_tracking(summary)],
        Experiment::Fig2b => vec![p3_budget(summary)],
        Experiment::Fig2c => vec![p2(summary)],
        Experiment::Gap => vec![p2(summary), gap_slope(rows)],
    }
}

/// Renders claims as Markdown.
pub fn markdown(experiment: Experiment, header: &str, claims: &[Claim]) -> String {
    let mut s = format!("# Claims checked on this run: {experiment}\n\n{header}\n\n");
    for c in claims {
        let _ = writeln!(
            s,
            "## {} — {}\n\n{}",
            if c.pass { "PASS" } else { "FAIL" },
            c.name,
            c.detail
        );
    }
    s
}
