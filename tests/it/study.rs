//! The simulation study's qualitative results on a small configuration (d = 12, N = 1200,
//! 20 rounds, fixed seed; 24 trials for fig2a, 8 for fig2b), with margins several standard
//! errors wide (the standard errors of these means are about 0.005 for model error and
//! 0.02 for early alignment at these settings). ToM-2 against Mean is checked trial by
//! trial: the conditions of a trial share the target and the prior, so their per-trial
//! differences are paired. Slow in debug builds: `cargo test --release -- --ignored`
//! (about 10 s in release on two cores).

use tomteach::core::reduction::EmdPoints;
use tomteach::sim::condition::Condition;
use tomteach::sim::experiment::{Experiment, Plan, PlanSettings, RoundRow};
use tomteach::sim::stats::Interval;

fn settings(trials: u64, budgets: Vec<usize>) -> PlanSettings {
    PlanSettings {
        trials,
        dims: vec![12],
        particles: vec![1200],
        rounds: 20,
        budgets,
        seed: 3,
        emd_points: EmdPoints::Reduced(150),
        tom2_candidates: Default::default(),
        ..Experiment::Fig2a.defaults()
    }
}

fn rows(experiment: Experiment, trials: u64, budgets: Vec<usize>) -> Vec<RoundRow> {
    let plan = Plan::new(experiment, settings(trials, budgets)).unwrap();
    plan.runs
        .iter()
        .flat_map(|r| plan.play(r).unwrap())
        .collect()
}

/// Mean over trials and the rounds in `range` of a per-row value.
fn mean(
    rows: &[RoundRow],
    keep: impl Fn(&RoundRow) -> bool,
    value: impl Fn(&RoundRow) -> Option<f64>,
) -> f64 {
    let v: Vec<f64> = rows.iter().filter(|r| keep(r)).filter_map(value).collect();
    assert!(!v.is_empty());
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
#[ignore = "statistical; run in release with --ignored"]
fn fig2a_teachers_lead_early_and_tom2_repairs_models() {
    let rows = rows(Experiment::Fig2a, 24, vec![1]);
    let early = |c: Condition| {
        mean(
            &rows,
            |r| r.condition == c && (1..=6).contains(&r.round),
            |r| Some(r.alignment),
        )
    };
    let overall = |c: Condition| {
        mean(
            &rows,
            |r| r.condition == c && r.round >= 1,
            |r| Some(r.alignment),
        )
    };
    let error = |c: Condition| mean(&rows, |r| r.condition == c && r.round >= 1, |r| r.model_emd);
    let evr = early(Condition::Evr);
    for c in [
        Condition::Ideal,
        Condition::Uninformed,
        Condition::Mean,
        Condition::Tom2,
    ] {
        assert!(
            early(c) > evr + 0.05,
            "{c}: early alignment {:.4} vs EVR {evr:.4}",
            early(c)
        );
        if c != Condition::Ideal {
            assert!(
                overall(Condition::Ideal) >= overall(c),
                "Ideal {:.4} below {c} {:.4}",
                overall(Condition::Ideal),
                overall(c)
            );
        }
    }
    let (tom2, uninformed) = (error(Condition::Tom2), error(Condition::Uninformed));
    assert!(
        tom2 < uninformed - 0.02,
        "ToM-2 model error {tom2:.4} vs uninformed {uninformed:.4}"
    );
    assert_eq!(error(Condition::Ideal), 0.0);

    // ToM-2 against Mean, trial by trial: a ToM-2 policy that sent the mean statement
    // would have differences centred on 0. Measured at these settings (seeds 3, 4, 5):
    // model error +0.046…+0.059 at 10–20 standard errors, alignment +0.028…+0.032 at
    // 4.7–5.3 standard errors.
    let per_trial = |c: Condition, value: &dyn Fn(&RoundRow) -> Option<f64>| -> Vec<f64> {
        (0..24)
            .map(|t| {
                mean(
                    &rows,
                    |r| r.condition == c && r.trial == t && r.round >= 1,
                    value,
                )
            })
            .collect()
    };
    let diff = |a: Vec<f64>, b: Vec<f64>| -> Interval {
        Interval::paired(&a.iter().zip(&b).map(|(a, b)| a - b).collect::<Vec<_>>()).unwrap()
    };
    let error_gain = diff(
        per_trial(Condition::Mean, &|r| r.model_emd),
        per_trial(Condition::Tom2, &|r| r.model_emd),
    );
    let alignment_gain = diff(
        per_trial(Condition::Tom2, &|r| Some(r.alignment)),
        per_trial(Condition::Mean, &|r| Some(r.alignment)),
    );
    eprintln!(
        "Mean − ToM-2 model error {}, ToM-2 − Mean alignment {}",
        error_gain.describe(),
        alignment_gain.describe()
    );
    for (what, i) in [("model error", error_gain), ("alignment", alignment_gain)] {
        assert!(
            i.mean > 3.0 * i.se,
            "ToM-2 vs Mean {what}: {} is not 3 standard errors ({:.4}) from 0",
            i.describe(),
            i.se
        );
    }
}

#[test]
#[ignore = "statistical; run in release with --ignored"]
fn fig2b_model_error_decreases_with_the_budget() {
    let rows = rows(Experiment::Fig2b, 8, vec![0, 1, 4]);
    let error = |u: usize| {
        mean(
            &rows,
            |r| r.condition == Condition::Tom2 && r.budget == u && r.round >= 1,
            |r| r.model_emd,
        )
    };
    let (e0, e1, e4) = (error(0), error(1), error(4));
    assert!(
        e0 > e1 + 0.02 && e1 > e4 + 0.02,
        "model error by budget: u=0 {e0:.4}, u=1 {e1:.4}, u=4 {e4:.4}"
    );
}

/// EVR's learning quality, not only its place below the teachers: against a learner that
/// asks uniformly random questions, on common random numbers (the conditions of a trial
/// share the target and the prior), EVR's alignment after `T` rounds is higher trial by
/// trial. A random query cuts an already concentrated belief off-centre and removes little
/// (eq. 2's prefactor `V/(1 − V)` is small); EVR's balanced cut keeps removing about half.
/// A broken EVR selection (the least balanced candidate, or the first) learns no faster
/// than random and fails the margins. Measured at these settings (d = 10, N = 1000, 20
/// rounds, 32 trials): +0.135 with a standard error of 0.013 (10 standard errors), EVR
/// ahead in 31 trials of 32. Fast enough for every run (about 2 s in debug).
#[test]
fn evr_learns_faster_than_random_queries() {
    use tomteach::sim::{Session, SessionConfig};
    let (trials, rounds) = (32u64, 20);
    let last = |condition: Condition, trial: u64| {
        let mut s = Session::new(SessionConfig {
            d: 10,
            particles: 1000,
            rounds,
            trial,
            seed: 5,
            emd_points: EmdPoints::Reduced(20),
            ..tomteach::sim::SessionConfig::paper(condition)
        })
        .unwrap();
        s.run_simulated().unwrap();
        s.metrics().last().unwrap().alignment
    };
    let diffs: Vec<f64> = (0..trials)
        .map(|t| last(Condition::Evr, t) - last(Condition::Random, t))
        .collect();
    let gain = Interval::paired(&diffs).unwrap();
    let wins = diffs.iter().filter(|&&d| d > 0.0).count();
    eprintln!(
        "EVR − random alignment after {rounds} rounds: {}, EVR ahead in {wins} of {trials}",
        gain.describe()
    );
    assert!(
        gain.mean > 0.05 && gain.mean > 4.0 * gain.se,
        "EVR − random alignment {}",
        gain.describe()
    );
    assert!(wins >= 24, "EVR ahead in only {wins} trials of {trials}");
}
