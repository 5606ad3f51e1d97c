//! Proposition 1's first-round gain: how much one Ideal (teacher-guided) query raises the
//! learner's alignment `φ₁ − φ₀`, against one EVR query, at each dimension `d`; their
//! ratio (predicted to grow like `√d`) with its 95% interval, and the log–log slope of the
//! ratio against `d` (predicted ½) with its interval. The gap figure draws these numbers
//! and `claims.md` judges them, so both come from here. Every belief-only rule
//! ([`crate::core::acquisition`]) a run holds is measured against Ideal the same way
//! ([`first_round_gains_against`]).

use std::collections::BTreeMap;

use super::condition::Condition;
use super::experiment::RoundRow;
use super::stats::t95;

/// The first-round gain of Ideal over EVR at one `d` (for the gap figure).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GapPoint {
    pub d: usize,
    pub ratio: f64,
    /// The ratio's 95% interval (`NaN` when it cannot be estimated); see
    /// [`first_round_gains`].
    pub lo: f64,
    pub hi: f64,
    /// The standard error of `ln ratio` (delta method).
    pub log_se: f64,
    pub trials: usize,
}

/// First-round gains per `(d, N)`: the mean over trials of `φ₁ − φ₀` for Ideal and EVR,
/// and their ratio with its 95% interval. Ideal and EVR of one trial share the target and
/// the prior, so the interval is the delta method's on `log ratio` with the paired
/// covariance, `t_{0.975, n−1}` wide.
pub fn first_round_gains(rows: &[RoundRow]) -> Vec<(usize, usize, f64, f64, GapPoint)> {
    first_round_gains_against(rows, Condition::Evr)
}

/// The learner-guided conditions (acquisition rules) the rows hold, in
/// [`Condition::EVERY`] order.
pub fn rules_in(rows: &[RoundRow]) -> Vec<Condition> {
    Condition::EVERY
        .into_iter()
        .filter(|c| c.rule().is_some() && rows.iter().any(|r| r.condition == *c))
        .collect()
}

/// The gap points of every rule the rows hold ([`rules_in`]), each against Ideal.
pub fn gap_points_by_rule(rows: &[RoundRow]) -> Vec<(Condition, Vec<GapPoint>)> {
    rules_in(rows)
        .into_iter()
        .map(|c| {
            let points = first_round_gains_against(rows, c)
                .iter()
                .map(|g| g.4)
                .collect();
            (c, points)
        })
        .collect()
}

/// As [`first_round_gains`], with the learner-guided condition `rule` in EVR's place.
pub fn first_round_gains_against(
    rows: &[RoundRow],
    rule: Condition,
) -> Vec<(usize, usize, f64, f64, GapPoint)> {
    let mut start: BTreeMap<(usize, usize, Condition, u64), f64> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.round == 0) {
        start.insert((r.d, r.particles, r.condition, r.trial), r.alignment);
    }
    // (d, N) → trial → (Ideal gain, the rule's gain).
    type Gains = BTreeMap<u64, (Option<f64>, Option<f64>)>;
    let mut gains: BTreeMap<(usize, usize), Gains> = BTreeMap::new();
    for r in rows.iter().filter(|r| r.round == 1) {
        let Some(a0) = start.get(&(r.d, r.particles, r.condition, r.trial)) else {
            continue;
        };
        let e = gains
            .entry((r.d, r.particles))
            .or_default()
            .entry(r.trial)
            .or_default();
        if r.condition == Condition::Ideal {
            e.0 = Some(r.alignment - a0);
        } else if r.condition == rule {
            e.1 = Some(r.alignment - a0);
        }
    }
    let mut out = Vec::new();
    for ((d, n), trials) in gains {
        let pairs: Vec<(f64, f64)> = trials
            .values()
            .filter_map(|(i, e)| Some(((*i)?, (*e)?)))
            .collect();
        if pairs.is_empty() {
            continue;
        }
        let k = pairs.len() as f64;
        let gi = pairs.iter().map(|p| p.0).sum::<f64>() / k;
        let ge = pairs.iter().map(|p| p.1).sum::<f64>() / k;
        let ratio = gi / ge;
        // Var(log(ḡi/ḡe)) ≈ (s_i²/ḡi² + s_e²/ḡe² − 2 s_ie/(ḡi ḡe)) / n.
        let (mut lo, mut hi, mut log_se) = (f64::NAN, f64::NAN, f64::NAN);
        if pairs.len() > 1 && gi > 0.0 && ge > 0.0 {
            let cov = |f: &dyn Fn(&(f64, f64)) -> f64| pairs.iter().map(f).sum::<f64>() / (k - 1.0);
            let vi = cov(&|p| (p.0 - gi) * (p.0 - gi));
            let ve = cov(&|p| (p.1 - ge) * (p.1 - ge));
            let cie = cov(&|p| (p.0 - gi) * (p.1 - ge));
            let var = (vi / (gi * gi) + ve / (ge * ge) - 2.0 * cie / (gi * ge)).max(0.0) / k;
            log_se = var.sqrt();
            let half = t95(k - 1.0) * log_se;
            lo = ratio * (-half).exp();
            hi = ratio * half.exp();
        }
        out.push((
            d,
            n,
            gi,
            ge,
            GapPoint {
                d,
                ratio,
                lo,
                hi,
                log_se,
                trials: pairs.len(),
            },
        ));
    }
    out
}

/// Least-squares slope of `log ratio` against `log d`.
pub fn log_log_slope(points: &[GapPoint]) -> Option<f64> {
    slope_interval(points).map(|s| s.0)
}

/// The slope of `log ratio` against `log d` and its 95% interval: the ratios at different
/// `d` are independent, so `Var(slope) = Σ (x_k − x̄)² Var(y_k) / Sxx²`, with
/// `t_{0.975, n−1}` for the smallest trial count `n`. `(slope, lo, hi)`; the bounds are
/// infinite when a ratio has no interval.
pub fn slope_interval(points: &[GapPoint]) -> Option<(f64, f64, f64)> {
    let valid: Vec<(f64, f64, f64, usize)> = points
        .iter()
        .filter(|p| p.ratio > 0.0 && p.ratio.is_finite())
        .map(|p| ((p.d as f64).ln(), p.ratio.ln(), p.log_se, p.trials))
        .collect();
    if valid.len() < 2 {
        return None;
    }
    let n = valid.len() as f64;
    let mx = valid.iter().map(|p| p.0).sum::<f64>() / n;
    let my = valid.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = valid.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = valid.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    if sxx == 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let var: f64 = valid
        .iter()
        .map(|p| (p.0 - mx).powi(2) * p.2 * p.2)
        .sum::<f64>()
        / (sxx * sxx);
    let trials = valid.iter().map(|p| p.3).min().unwrap_or(0);
    if !var.is_finite() || trials < 2 {
        return Some((slope, f64::NEG_INFINITY, f64::INFINITY));
    }
    let half = t95(trials as f64 - 1.0) * var.sqrt();
    Some((slope, slope - half, slope + half))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::experiment::Experiment;

    /// Rows at round 0 and 1 where Ideal's first-round gain is `√d` times EVR's, with a
    /// per-trial wobble shared by both (paired trials).
    fn rows(dims: &[usize], trials: u64) -> Vec<RoundRow> {
        let mut out = Vec::new();
        for &d in dims {
            for trial in 0..trials {
                let evr_gain = 0.02 * (1.0 + 0.1 * trial as f64);
                for (condition, gain) in [
                    (Condition::Evr, evr_gain),
                    (Condition::Ideal, evr_gain * (d as f64).sqrt()),
                ] {
                    for (round, alignment) in [(0, 0.05), (1, 0.05 + gain)] {
                        out.push(RoundRow::bare(
                            Experiment::Gap,
                            condition,
                            (d, 250 * d),
                            (trial, round),
                            alignment,
                        ));
                    }
                }
            }
        }
        out
    }

    #[test]
    fn the_ratio_is_the_mean_gains_ratio_and_the_slope_one_half() {
        let points: Vec<GapPoint> = first_round_gains(&rows(&[10, 20, 40, 80], 6))
            .into_iter()
            .map(|g| g.4)
            .collect();
        assert_eq!(points.len(), 4);
        for p in &points {
            let want = (p.d as f64).sqrt();
            assert!((p.ratio - want).abs() < 1e-9, "d = {}: {}", p.d, p.ratio);
            // The two gains move together trial by trial, so the ratio is exact and its
            // interval collapses onto it.
            assert!(p.lo <= p.ratio && p.ratio <= p.hi, "{p:?}");
            assert!(p.hi - p.lo < 1e-6, "{p:?}");
            assert_eq!(p.trials, 6);
        }
        let (slope, lo, hi) = slope_interval(&points).expect("four dimensions");
        assert!((slope - 0.5).abs() < 1e-9, "{slope}");
        assert!(lo <= slope && slope <= hi);
        assert_eq!(log_log_slope(&points), Some(slope));
        // One dimension has no slope.
        assert!(slope_interval(&points[..1]).is_none());
    }

    /// Each rule is measured against Ideal on its own: a rule with twice EVR's gain has
    /// half the ratio, and the same slope.
    #[test]
    fn every_rule_has_its_own_ratio_against_ideal() {
        let mut all = rows(&[10, 20, 40], 4);
        let extra: Vec<RoundRow> = all
            .iter()
            .filter(|r| r.condition == Condition::Evr)
            .map(|r| RoundRow {
                condition: Condition::InfoGain,
                alignment: 0.05 + 2.0 * (r.alignment - 0.05),
                ..r.clone()
            })
            .collect();
        all.extend(extra);
        assert_eq!(rules_in(&all), vec![Condition::Evr, Condition::InfoGain]);
        let series = gap_points_by_rule(&all);
        assert_eq!(series.len(), 2);
        for (evr, info) in series[0].1.iter().zip(&series[1].1) {
            assert!(
                (evr.ratio - 2.0 * info.ratio).abs() < 1e-9,
                "{evr:?} {info:?}"
            );
        }
        let (a, b) = (
            log_log_slope(&series[0].1).unwrap(),
            log_log_slope(&series[1].1).unwrap(),
        );
        assert!((a - 0.5).abs() < 1e-9 && (b - 0.5).abs() < 1e-9, "{a} {b}");
    }
}
