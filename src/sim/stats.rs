//! The statistics behind `claims.md`: Student-t quantiles and confidence intervals of mean
//! differences over trials.
//!
//! The t distribution's CDF is computed from the regularized incomplete beta function
//! (`P(T ≤ t) = 1 − ½ I_{ν/(ν+t²)}(ν/2, ½)` for `t ≥ 0`), evaluated by Lentz's continued
//! fraction, and the quantile by bisection on it. Accurate to ~1e-10, far beyond what a
//! verdict needs.

/// `ln Γ(x)` for `x > 0` (Lanczos, g = 7, 9 terms; relative error ~1e-15).
fn ln_gamma(x: f64) -> f64 {
    const G: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = G[0];
    let t = x + 7.5;
    for (i, g) in G.iter().enumerate().skip(1) {
        a += g / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The continued fraction of the incomplete beta function (modified Lentz).
fn beta_fraction(a: f64, b: f64, x: f64) -> f64 {
    const TINY: f64 = 1e-300;
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    let mut d = 1.0 - qab * x / qap;
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut h = d;
    for m in 1..=500 {
        let m = m as f64;
        let m2 = 2.0 * m;
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        h *= d * c;
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 + aa * d;
        d = if d.abs() < TINY { TINY } else { d };
        c = 1.0 + aa / c;
        c = if c.abs() < TINY { TINY } else { c };
        d = 1.0 / d;
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h
}

/// The regularized incomplete beta function `I_x(a, b)`, `a, b > 0`, `x ∈ [0, 1]`.
pub fn regularized_beta(a: f64, b: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp();
    if x < (a + 1.0) / (a + b + 2.0) {
        front * beta_fraction(a, b, x) / a
    } else {
        1.0 - front * beta_fraction(b, a, 1.0 - x) / b
    }
}

/// `P(T ≤ t)` for Student's t with `df > 0` degrees of freedom.
pub fn t_cdf(t: f64, df: f64) -> f64 {
    let tail = 0.5 * regularized_beta(df / 2.0, 0.5, df / (df + t * t));
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The `p` quantile of Student's t with `df > 0` degrees of freedom (`p ∈ (0, 1)`).
pub fn t_quantile(p: f64, df: f64) -> f64 {
    if p < 0.5 {
        return -t_quantile(1.0 - p, df);
    }
    let mut hi = 1.0;
    while t_cdf(hi, df) < p && hi < 1e12 {
        hi *= 2.0;
    }
    let mut lo = 0.0;
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 * hi.max(1.0) {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The two-sided 95% critical value `t_{0.975, df}`.
pub fn t95(df: f64) -> f64 {
    t_quantile(0.975, df)
}

/// What an interval says about a claim that the true difference is positive.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verdict {
    /// The interval lies above 0: the claimed side.
    Pass,
    /// The interval lies below 0: the other side.
    Fail,
    /// The interval contains 0 (or there is no spread to estimate from).
    Inconclusive,
    /// The claim does not apply to the run's settings.
    NotApplicable,
}

impl Verdict {
    pub fn label(self) -> &'static str {
        match self {
            Verdict::Pass => "PASS",
            Verdict::Fail => "FAIL",
            Verdict::Inconclusive => "INCONCLUSIVE",
            Verdict::NotApplicable => "NOT APPLICABLE",
        }
    }

    /// The verdict of a claim made of parts that must all hold: FAIL if any part fails,
    /// PASS if every part passes, otherwise INCONCLUSIVE (NOT APPLICABLE parts are ignored;
    /// all of them NOT APPLICABLE is NOT APPLICABLE).
    pub fn all(parts: impl IntoIterator<Item = Verdict>) -> Verdict {
        let parts: Vec<Verdict> = parts
            .into_iter()
            .filter(|v| *v != Verdict::NotApplicable)
            .collect();
        if parts.is_empty() {
            Verdict::NotApplicable
        } else if parts.contains(&Verdict::Fail) {
            Verdict::Fail
        } else if parts.iter().all(|v| *v == Verdict::Pass) {
            Verdict::Pass
        } else {
            Verdict::Inconclusive
        }
    }
}

/// A mean difference with its Student-t 95% confidence interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Trials (paired) or the smaller group (Welch).
    pub n: usize,
    pub mean: f64,
    /// The standard error of `mean` (`NaN` with fewer than two values per group).
    pub se: f64,
    pub df: f64,
    pub lo: f64,
    pub hi: f64,
    /// The standard error `se` would have with `k` values per group is `spread / √k`.
    spread: f64,
    welch: bool,
    /// The confidence level (0.95 unless simultaneous).
    level: f64,
}

fn mean_var(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    (mean, var)
}

impl Interval {
    /// The interval of the mean of paired differences (one per trial), `n − 1` degrees of
    /// freedom. `None` without values.
    pub fn paired(diffs: &[f64]) -> Option<Interval> {
        Interval::paired_at(diffs, 0.95)
    }

    /// As [`Interval::paired`] at confidence `level` (e.g. `1 − 0.05/R` for one of `R`
    /// simultaneous intervals, Bonferroni).
    pub fn paired_at(diffs: &[f64], level: f64) -> Option<Interval> {
        if diffs.is_empty() {
            return None;
        }
        let n = diffs.len();
        let (mean, var) = mean_var(diffs);
        let se = (var / n as f64).sqrt();
        let df = (n - 1) as f64;
        let q = 1.0 - (1.0 - level) / 2.0;
        let half = if n > 1 {
            t_quantile(q, df) * se
        } else {
            f64::INFINITY
        };
        let half = if half.is_nan() { f64::INFINITY } else { half };
        Some(Interval {
            n,
            mean,
            se,
            df,
            lo: mean - half,
            hi: mean + half,
            spread: var.sqrt(),
            welch: false,
            level,
        })
    }

    /// The interval of `mean(a) − mean(b)` for independent groups (Welch, with the
    /// Welch–Satterthwaite degrees of freedom). `None` if a group is empty.
    pub fn welch(a: &[f64], b: &[f64]) -> Option<Interval> {
        if a.is_empty() || b.is_empty() {
            return None;
        }
        let (ma, va) = mean_var(a);
        let (mb, vb) = mean_var(b);
        let (qa, qb) = (va / a.len() as f64, vb / b.len() as f64);
        let se = (qa + qb).sqrt();
        let df = if qa + qb > 0.0 {
            (qa + qb).powi(2)
                / (qa * qa / (a.len() as f64 - 1.0) + qb * qb / (b.len() as f64 - 1.0))
        } else {
            (a.len() + b.len()) as f64 - 2.0
        };
        let half = if se.is_nan() {
            f64::INFINITY
        } else if se == 0.0 {
            0.0
        } else {
            t95(df) * se
        };
        let mean = ma - mb;
        Some(Interval {
            n: a.len().min(b.len()),
            mean,
            se,
            df,
            lo: mean - half,
            hi: mean + half,
            spread: (va + vb).sqrt(),
            welch: true,
            level: 0.95,
        })
    }

    /// PASS above 0, FAIL below, INCONCLUSIVE when the interval contains 0.
    pub fn verdict(&self) -> Verdict {
        if self.lo > 0.0 {
            Verdict::Pass
        } else if self.hi < 0.0 {
            Verdict::Fail
        } else {
            Verdict::Inconclusive
        }
    }

    /// The trials (per group) a decision would take if the mean difference and the spread
    /// stayed as observed: the smallest `k` whose interval excludes 0. `None` when it
    /// cannot be estimated (one trial, or no difference at all).
    pub fn trials_needed(&self) -> Option<usize> {
        if !self.spread.is_finite() || self.mean == 0.0 || self.mean.is_nan() {
            return None;
        }
        if self.spread == 0.0 {
            return Some(2);
        }
        let decided = |k: usize| {
            let df = if self.welch {
                2.0 * k as f64 - 2.0
            } else {
                k as f64 - 1.0
            };
            t_quantile(1.0 - (1.0 - self.level) / 2.0, df) * self.spread / (k as f64).sqrt()
                < self.mean.abs()
        };
        // The half-width shrinks monotonically in k: double, then bisect.
        let mut hi = 2;
        while !decided(hi) {
            hi *= 2;
            if hi > 1 << 30 {
                return None;
            }
        }
        let mut lo = hi / 2;
        while lo + 1 < hi {
            let mid = (lo + hi) / 2;
            if decided(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some(hi.max(2))
    }

    /// `mean +0.0123 (95% CI [lo, hi], n = 50)`.
    pub fn describe(&self) -> String {
        format!(
            "{:+.4} (95% CI [{}, {}], n = {})",
            self.mean,
            bound(self.lo),
            bound(self.hi),
            self.n
        )
    }
}

fn bound(x: f64) -> String {
    if x.is_infinite() {
        if x > 0.0 { "+∞" } else { "−∞" }.into()
    } else {
        format!("{x:.4}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against published tables (e.g. Abramowitz & Stegun, table 26.10).
    #[test]
    fn t_quantiles_match_the_tables() {
        let known = [
            (1.0, 0.975, 12.706_204_736),
            (2.0, 0.975, 4.302_652_730),
            (3.0, 0.975, 3.182_446_305),
            (4.0, 0.975, 2.776_445_105),
            (9.0, 0.975, 2.262_157_163),
            (29.0, 0.975, 2.045_229_642),
            (49.0, 0.975, 2.009_575_237),
            (1.0, 0.95, 6.313_751_515),
            (10.0, 0.995, 3.169_272_673),
            (1e7, 0.975, 1.959_964_085),
        ];
        for (df, p, t) in known {
            let got = t_quantile(p, df);
            assert!(
                (got - t).abs() < 1e-6 * t,
                "t({p}, {df}) = {got}, table {t}"
            );
            assert!((t_quantile(1.0 - p, df) + t).abs() < 1e-6 * t);
        }
        // The Cauchy case in closed form: P(T ≤ t) = ½ + atan(t)/π.
        for t in [-3.0, -0.5, 0.0, 0.7, 10.0] {
            let exact = 0.5 + f64::atan(t) / std::f64::consts::PI;
            assert!((t_cdf(t, 1.0) - exact).abs() < 1e-12);
        }
        // ν = 2 in closed form: P(T ≤ t) = ½ + t / (2 √(2 + t²)).
        for t in [-2.0f64, 0.3, 5.0] {
            let exact = 0.5 + t / (2.0 * (2.0 + t * t).sqrt());
            assert!((t_cdf(t, 2.0) - exact).abs() < 1e-12);
        }
    }

    #[test]
    fn a_clear_difference_passes_or_fails_by_its_sign() {
        let up: Vec<f64> = (0..20)
            .map(|i| 0.1 + 0.01 * ((i * 7 % 5) as f64 - 2.0))
            .collect();
        let i = Interval::paired(&up).unwrap();
        assert_eq!(i.verdict(), Verdict::Pass, "{}", i.describe());
        assert!(i.lo > 0.08 && i.hi < 0.12);
        let down: Vec<f64> = up.iter().map(|x| -x).collect();
        assert_eq!(Interval::paired(&down).unwrap().verdict(), Verdict::Fail);
    }

    #[test]
    fn pure_noise_is_inconclusive_with_a_trial_count() {
        // Mean 0.02, spread ~1: undecidable from 10 trials.
        let noise = [1.2, -0.9, 0.4, -1.5, 0.8, 0.1, -0.3, 1.1, -0.7, 0.0];
        let i = Interval::paired(&noise).unwrap();
        assert!(i.lo < 0.0 && i.hi > 0.0);
        assert_eq!(i.verdict(), Verdict::Inconclusive);
        let k = i.trials_needed().unwrap();
        // At the observed mean and spread, k trials give an interval just excluding 0.
        let (mean, sd) = (i.mean, i.se * (noise.len() as f64).sqrt());
        assert!(t95(k as f64 - 1.0) * sd / (k as f64).sqrt() < mean.abs());
        assert!(t95(k as f64 - 2.0) * sd / ((k - 1) as f64).sqrt() >= mean.abs());
        assert!(k > 1000, "{k}");
        // One trial has no spread to estimate.
        let one = Interval::paired(&[0.3]).unwrap();
        assert_eq!(one.verdict(), Verdict::Inconclusive);
        assert_eq!(one.trials_needed(), None);
    }

    #[test]
    fn welch_matches_a_hand_computation() {
        let a = [1.0, 2.0, 3.0, 4.0];
        let b = [2.0, 2.5, 3.0];
        let i = Interval::welch(&a, &b).unwrap();
        // var a = 5/3, var b = 0.25; se² = 5/12 + 1/12 = 0.5.
        assert!((i.mean - (2.5 - 2.5)).abs() < 1e-15);
        assert!((i.se - 0.5f64.sqrt()).abs() < 1e-15);
        let df = 0.25 / ((5.0f64 / 12.0).powi(2) / 3.0 + (1.0f64 / 12.0).powi(2) / 2.0);
        assert!((i.df - df).abs() < 1e-12);
        assert_eq!(i.verdict(), Verdict::Inconclusive);
    }

    #[test]
    fn verdicts_combine_by_the_weakest_part() {
        use Verdict::*;
        assert_eq!(Verdict::all([Pass, Pass]), Pass);
        assert_eq!(Verdict::all([Pass, Inconclusive]), Inconclusive);
        assert_eq!(Verdict::all([Pass, Inconclusive, Fail]), Fail);
        assert_eq!(Verdict::all([Pass, NotApplicable]), Pass);
        assert_eq!(Verdict::all([NotApplicable]), NotApplicable);
    }
}
