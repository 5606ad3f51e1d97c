//! The claims' logic on constructed data: a clear pass, a clear fail, pure noise.

use super::*;

/// Rows of a fig2a-like run: `value(condition, trial, round)` is the alignment and
/// `error(...)` the model error.
fn rows(
    conds: &[Condition],
    trials: u64,
    rounds: usize,
    value: impl Fn(Condition, u64, usize) -> f64,
    error: impl Fn(Condition, u64, usize) -> f64,
) -> Vec<RoundRow> {
    let mut out = Vec::new();
    for &condition in conds {
        for trial in 0..trials {
            for round in 0..=rounds {
                out.push(RoundRow {
                    model_emd: (condition != Condition::Evr)
                        .then(|| error(condition, trial, round)),
                    ..RoundRow::bare(
                        Experiment::Fig2a,
                        condition,
                        (20, 100),
                        (trial, round),
                        value(condition, trial, round),
                    )
                });
            }
        }
    }
    out
}

fn rank(c: Condition) -> f64 {
    match c {
        Condition::Evr
        | Condition::InfoGain
        | Condition::VolumeRemoval
        | Condition::Thompson
        | Condition::Disagreement
        | Condition::Random => 0.0,
        Condition::Uninformed => 1.0,
        Condition::Mean => 2.0,
        Condition::Tom2 => 3.0,
        Condition::Ideal => 4.0,
    }
}

/// A deterministic "noise" in [−1, 1] per (trial, round, condition).
fn noise(c: Condition, t: u64, r: usize) -> f64 {
    let h = crate::core::rng::mix(crate::core::rng::mix(t, r as u64), rank(c) as u64);
    (h >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

fn verdicts(rows: &[RoundRow]) -> Vec<(String, Verdict)> {
    check(
        Experiment::Fig2a,
        rows,
        &super::super::report::summarise(rows),
    )
    .into_iter()
    .map(|c| (c.name, c.verdict))
    .collect()
}

#[test]
fn a_clear_effect_passes_every_claim() {
    // Ordered conditions, a small trial-level noise shared by the conditions of a trial
    // and a smaller independent one.
    let rows = rows(
        &Condition::ALL,
        10,
        8,
        |c, t, r| 0.1 * rank(c) + 0.05 * noise(Condition::Evr, t, r) + 0.01 * noise(c, t, r),
        |c, t, r| 1.0 - 0.1 * rank(c) + 0.01 * noise(c, t, r),
    );
    for (name, v) in verdicts(&rows) {
        assert_eq!(v, Verdict::Pass, "{name}");
    }
}

#[test]
fn a_clear_reversal_fails() {
    let rows = rows(
        &Condition::ALL,
        10,
        8,
        |c, t, r| 1.0 - 0.1 * rank(c) + 0.01 * noise(c, t, r),
        |c, t, r| 0.1 * rank(c) + 0.01 * noise(c, t, r) + 0.3,
    );
    let v = verdicts(&rows);
    assert_eq!(v[0].1, Verdict::Fail, "{v:?}"); // P1
    assert_eq!(v[1].1, Verdict::Fail, "{v:?}"); // order
    assert_eq!(v[2].1, Verdict::Fail, "{v:?}"); // ToM-2 vs Mean
                                                // Higher error with lower alignment still tracks: P3 passes on reversed data.
    assert_eq!(v[3].1, Verdict::Pass, "{v:?}");
}

#[test]
fn pure_noise_is_inconclusive_and_says_how_many_trials() {
    let rows = rows(
        &Condition::ALL,
        6,
        8,
        |c, t, r| 0.5 + 0.2 * noise(c, t, r),
        |c, t, r| 0.8 + 0.2 * noise(c, t, r),
    );
    let claims = check(
        Experiment::Fig2a,
        &rows,
        &super::super::report::summarise(&rows),
    );
    for c in &claims {
        assert_ne!(c.verdict, Verdict::Pass, "{}: {}", c.name, c.detail);
    }
    let versus = claims.iter().find(|c| c.name == VERSUS).unwrap();
    assert_eq!(versus.verdict, Verdict::Inconclusive, "{}", versus.detail);
    assert!(versus.detail.contains("95% CI ["), "{}", versus.detail);
    assert!(
        versus.detail.contains("a decision would take about"),
        "{}",
        versus.detail
    );
    let md = markdown(Experiment::Fig2a, "h", &claims);
    assert!(md.contains("## INCONCLUSIVE — ToM-2 vs Mean"), "{md}");
}

#[test]
fn per_round_claims_list_the_rounds_of_each_verdict() {
    // Teachers lead EVR clearly from round 3 on, and not at all before.
    let rows = rows(
        &Condition::ALL,
        12,
        6,
        |c, t, r| {
            let lead = if c == Condition::Evr || r < 3 {
                0.0
            } else {
                0.2
            };
            lead + 0.05 * noise(c, t, r)
        },
        |c, t, r| 0.5 + 0.05 * noise(c, t, r),
    );
    let claims = check(
        Experiment::Fig2a,
        &rows,
        &super::super::report::summarise(&rows),
    );
    let p1 = &claims[0];
    assert_eq!(p1.verdict, Verdict::Inconclusive, "{}", p1.detail);
    assert!(
        p1.detail.contains("PASS at 4/6 rounds (3–6)"),
        "{}",
        p1.detail
    );
    assert!(
        p1.detail.contains("INCONCLUSIVE at 2 (1–2)"),
        "{}",
        p1.detail
    );
}

#[test]
fn p2_does_not_apply_to_an_early_phase_sweep() {
    let mut rows = Vec::new();
    for d in [10, 20] {
        for condition in [Condition::Evr, Condition::Ideal] {
            for trial in 0..3 {
                for round in 0..=2 {
                    let alignment = round as f64
                        * if condition == Condition::Ideal {
                            0.1
                        } else {
                            0.01
                        }
                        + 0.001 * trial as f64;
                    rows.push(RoundRow {
                        budget: 0,
                        ..RoundRow::bare(
                            Experiment::Gap,
                            condition,
                            (d, 10 * d),
                            (trial, round),
                            alignment,
                        )
                    });
                }
            }
        }
    }
    let summary = super::super::report::summarise(&rows);
    let claims = check(Experiment::Gap, &rows, &summary);
    assert_eq!(
        claims[0].verdict,
        Verdict::NotApplicable,
        "{}",
        claims[0].detail
    );
    assert!(
        claims[0].detail.contains("early phase"),
        "{}",
        claims[0].detail
    );
    let md = markdown(Experiment::Gap, "h", &claims);
    assert!(md.contains("## NOT APPLICABLE — P2"), "{md}");
}
