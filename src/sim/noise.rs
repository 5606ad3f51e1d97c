//! The noise experiment's numbers: how each condition degrades as the simulated teachers
//! get noisier (rationality `β` falling, a tie band, skips), for its figure and its
//! claims.
//!
//! A run's generators are seeded without its teacher, so within a trial every teacher
//! faces the same target from the same prior, and each comparison is a mean of per-trial
//! differences of the alignment averaged over rounds `t ≥ 1`, with its Student-t 95%
//! interval ([`super::stats`]):
//!
//! * **Degradation** (per condition): the alignment with the reference teacher (the most
//!   rational, and of those the one with the narrowest tie band and fewest skips) minus
//!   the alignment with each noisier one; judged on the noisiest (the last in the sweep's
//!   order: lowest `β`, widest band, most skips).
//! * **P1 under noise**: every teacher-guided condition above EVR at every teacher, each
//!   comparison on its own 95% interval (not simultaneous ones: with many teachers and
//!   conditions, one INCONCLUSIVE or FAIL line by chance is to be expected).

use std::collections::BTreeMap;
use std::fmt::Write;

use super::claims::{line, Claim};
use super::condition::Condition;
use super::experiment::RoundRow;
use super::report::teacher_key;
use super::stats::{Interval, Verdict};

/// A teacher as `(β, τ, skip)`; `β` is `inf` for the noiseless teacher.
pub type Teacher = [f64; 3];

/// The teachers the rows name, most rational first (descending `β`, then ascending band
/// and skips).
pub fn teachers(rows: &[RoundRow]) -> Vec<Teacher> {
    in_order(
        rows.iter()
            .filter_map(teacher_key)
            .map(|k| k.map(f64::from_bits)),
    )
}

/// Distinct teachers, most rational first (as [`teachers`]).
pub fn in_order(teachers: impl IntoIterator<Item = Teacher>) -> Vec<Teacher> {
    let mut out: Vec<Teacher> = Vec::new();
    for t in teachers {
        if !out.contains(&t) {
            out.push(t);
        }
    }
    out.sort_by(|a, b| {
        b[0].total_cmp(&a[0])
            .then(a[1].total_cmp(&b[1]))
            .then(a[2].total_cmp(&b[2]))
    });
    out
}

/// A teacher in a figure or claim: `β = 5`, with `τ` and `skip` when they are not 0.
pub fn teacher_label(t: &Teacher) -> String {
    let mut s = if t[0].is_finite() {
        format!("β = {}", t[0])
    } else {
        "β = ∞".to_string()
    };
    if t[1] > 0.0 {
        let _ = write!(s, ", τ = {}", t[1]);
    }
    if t[2] > 0.0 {
        let _ = write!(s, ", skip {}", t[2]);
    }
    s
}

/// Per trial: the alignment averaged over rounds `t ≥ 1`, for one condition and teacher.
fn averaged(rows: &[RoundRow], c: Condition, t: &Teacher) -> BTreeMap<u64, f64> {
    let key = t.map(f64::to_bits);
    let mut sums: BTreeMap<u64, (f64, usize)> = BTreeMap::new();
    for r in rows
        .iter()
        .filter(|r| r.condition == c && r.round >= 1 && teacher_key(r) == Some(key))
    {
        let e = sums.entry(r.trial).or_default();
        e.0 += r.alignment;
        e.1 += 1;
    }
    sums.into_iter()
        .map(|(trial, (sum, n))| (trial, sum / n as f64))
        .collect()
}

fn paired(a: &BTreeMap<u64, f64>, b: &BTreeMap<u64, f64>) -> Vec<f64> {
    a.iter().filter_map(|(t, x)| Some(x - b.get(t)?)).collect()
}

/// The conditions the rows hold, in [`Condition::EVERY`] order.
fn conditions(rows: &[RoundRow]) -> Vec<Condition> {
    Condition::EVERY
        .into_iter()
        .filter(|c| rows.iter().any(|r| r.condition == *c))
        .collect()
}

/// The noise experiment's claims.
pub fn check(rows: &[RoundRow]) -> Vec<Claim> {
    let teachers = teachers(rows);
    let mut claims = Vec::new();
    if teachers.len() < 2 {
        claims.push(Claim {
            name: "Noise: alignment degrades as the teacher gets noisier".into(),
            verdict: Verdict::NotApplicable,
            detail: "- needs at least two teachers (--teacher-rationality, --teacher-tie, --teacher-skip)\n".into(),
        });
    }
    for c in conditions(rows) {
        if teachers.len() < 2 {
            break;
        }
        let reference = averaged(rows, c, &teachers[0]);
        let mut detail = String::new();
        let mut verdict = Verdict::NotApplicable;
        for t in &teachers[1..] {
            let what = format!(
                "{} − {}, alignment averaged over rounds",
                teacher_label(&teachers[0]),
                teacher_label(t)
            );
            if let Some(i) = Interval::paired(&paired(&reference, &averaged(rows, c, t))) {
                let _ = writeln!(detail, "{}", line(&what, &i));
                verdict = i.verdict();
            }
        }
        claims.push(Claim {
            name: format!(
                "Noise ({c}): alignment degrades as the teacher gets noisier (judged at {})",
                teacher_label(teachers.last().expect("two teachers or more"))
            ),
            verdict,
            detail,
        });
    }
    if conditions(rows).contains(&Condition::Evr) {
        let mut detail = String::new();
        let mut verdicts = Vec::new();
        for t in &teachers {
            let evr = averaged(rows, Condition::Evr, t);
            for c in conditions(rows).into_iter().filter(|c| c.teacher_guided()) {
                let what = format!(
                    "{c} − evr at {}, alignment averaged over rounds",
                    teacher_label(t)
                );
                if let Some(i) = Interval::paired(&paired(&averaged(rows, c, t), &evr)) {
                    let _ = writeln!(detail, "{}", line(&what, &i));
                    verdicts.push(i.verdict());
                }
            }
        }
        claims.push(Claim {
            name: "P1 under noise: every teacher-guided condition above EVR at every teacher"
                .into(),
            verdict: Verdict::all(verdicts),
            detail,
        });
    }
    claims
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::experiment::Experiment;

    /// Rows where alignment falls by 0.1 per noise level, with a per-trial wobble shared by
    /// every teacher, and the teacher conditions lead EVR by 0.2.
    fn rows(betas: &[f64], trials: u64) -> Vec<RoundRow> {
        let mut out = Vec::new();
        for (k, &beta) in betas.iter().enumerate() {
            for c in [Condition::Evr, Condition::Tom2] {
                for trial in 0..trials {
                    for round in 0..4 {
                        let lead = if c == Condition::Tom2 { 0.2 } else { 0.0 };
                        let jitter = 0.002 * ((trial * 7 + k as u64 * 3) % 5) as f64;
                        let a = 0.5 + lead - 0.1 * k as f64 + 0.03 * (trial % 3) as f64 + jitter;
                        let mut r =
                            RoundRow::bare(Experiment::Noise, c, (10, 100), (trial, round), a);
                        r.teacher_rationality = Some(beta);
                        r.teacher_tie = Some(0.0);
                        r.teacher_skip = Some(0.0);
                        out.push(r);
                    }
                }
            }
        }
        out
    }

    #[test]
    fn degradation_and_the_teacher_lead_are_judged_per_trial() {
        let rows = rows(&[f64::INFINITY, 10.0, 2.0], 5);
        assert_eq!(
            teachers(&rows),
            vec![[f64::INFINITY, 0.0, 0.0], [10.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
        );
        let claims = check(&rows);
        assert_eq!(claims.len(), 3, "{claims:?}");
        for c in &claims {
            assert_eq!(c.verdict, Verdict::Pass, "{c:?}");
            assert!(c.detail.contains("95% CI ["), "{}", c.detail);
        }
        assert!(claims[0].name.contains("(evr)") && claims[0].name.contains("β = 2"));
        assert!(
            claims[0].detail.contains("β = ∞ − β = 10"),
            "{}",
            claims[0].detail
        );
        // One teacher: nothing to compare.
        let one = check(&rows[..40]);
        assert_eq!(one[0].verdict, Verdict::NotApplicable);
    }

    #[test]
    fn labels_show_only_the_noise_there_is() {
        assert_eq!(teacher_label(&[f64::INFINITY, 0.0, 0.0]), "β = ∞");
        assert_eq!(teacher_label(&[5.0, 0.1, 0.2]), "β = 5, τ = 0.1, skip 0.2");
    }
}
