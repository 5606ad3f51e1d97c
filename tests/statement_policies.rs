//! Statement policies (`--statements`): `fixed:u` is the paper's protocol to the byte,
//! `threshold:θ` and `gain:κ` spend the budget where the model error says it pays, and at
//! every hand-off statements sent + withheld is the policy's most.

use tomteach::core::reduction::EmdPoints;
use tomteach::core::statement::StatementPolicy;
use tomteach::sim::session::{Event, RoundMetrics, SeatSpec};
use tomteach::sim::{Condition, Session, SessionConfig};

fn config(condition: Condition, policy: StatementPolicy) -> SessionConfig {
    let mut c = SessionConfig {
        d: 5,
        particles: 300,
        rounds: 16,
        budget: 1,
        emd_points: EmdPoints::Reduced(60),
        seats: (1..=3)
            .map(|i| SeatSpec::simulated(format!("T{i}")))
            .collect(),
        ..SessionConfig::paper(condition)
    };
    c.statement.scoring_points = EmdPoints::Reduced(60);
    c.set_policy(policy);
    c
}

fn played(condition: Condition, policy: &str) -> Session {
    let mut s = Session::new(config(condition, policy.parse().unwrap())).unwrap();
    s.run_simulated().unwrap();
    assert!(s.is_finished());
    s
}

/// What the learner and the models went through, round by round.
fn trace(s: &Session) -> Vec<(f64, Vec<Option<f64>>)> {
    s.metrics()
        .iter()
        .map(|m| (m.alignment, m.model_emd.clone()))
        .collect()
}

fn counts(m: &RoundMetrics) -> (usize, usize) {
    (m.statements_sent, m.statements_withheld)
}

#[test]
fn fixed_u_is_the_budget_u_to_the_byte() {
    for condition in [Condition::Mean, Condition::Tom2] {
        let mut by_budget = config(condition, StatementPolicy::Fixed(1));
        by_budget.budget = 3;
        by_budget.statements = None;
        let by_policy = config(condition, StatementPolicy::Fixed(3));
        assert_eq!(by_policy, by_budget, "fixed:3 is the budget 3");
        let mut a = Session::new(by_budget).unwrap();
        a.run_simulated().unwrap();
        let b = played(condition, "fixed:3");
        assert_eq!(a.history(), b.history());
        let save = serde_json::to_string(&b.snapshot()).unwrap();
        assert_eq!(save, serde_json::to_string(&a.snapshot()).unwrap());
        assert!(!save.contains("\"statements\""), "fixed:u is not written");
    }
    let save =
        serde_json::to_string(&played(Condition::Tom2, "threshold:0.1@2").snapshot()).unwrap();
    assert!(save.contains("\"statements\":\"threshold:0.1@2\""));
}

#[test]
fn a_zero_threshold_is_the_fixed_budget_and_an_unreachable_one_is_no_statement() {
    for condition in [Condition::Mean, Condition::Tom2] {
        let fixed = played(condition, "fixed:2");
        let zero = played(condition, "threshold:0@2");
        assert_eq!(trace(&zero), trace(&fixed), "{condition}");
        let (f, z): (Vec<_>, Vec<_>) = (
            fixed.metrics().iter().map(counts).collect(),
            zero.metrics().iter().map(counts).collect(),
        );
        assert_eq!(z, f, "{condition}: the same statements sent and withheld");

        let none = played(condition, "fixed:0");
        let never = played(condition, "threshold:1000@2");
        assert_eq!(trace(&never), trace(&none), "{condition}");
        for m in never.metrics().iter().skip(1) {
            let starts = never.config().turn_order().starts_turn(m.round);
            assert_eq!(counts(m), if starts { (0, 2) } else { (0, 0) });
        }
        let reasons: Vec<&str> = never
            .history()
            .iter()
            .filter_map(|e| match e {
                Event::StatementWithheld {
                    policy: Some(note),
                    withheld: 2,
                    ..
                } => Some(note.reason.as_str()),
                _ => None,
            })
            .collect();
        assert_eq!(reasons.len(), 8, "one silence per hand-off");
        assert!(
            reasons
                .iter()
                .all(|r| r.contains("is below the threshold 1000: no statement")),
            "{reasons:?}"
        );
    }
}

#[test]
fn a_gain_policy_never_sends_a_statement_that_raises_the_model_error() {
    let mut stopped = 0;
    for condition in [Condition::Mean, Condition::Tom2] {
        for policy in ["gain:0@3", "gain:0.01@3"] {
            let s = played(condition, policy);
            let kappa = match policy.parse().unwrap() {
                StatementPolicy::Gain { kappa, .. } => kappa,
                _ => unreachable!(),
            };
            for e in s.history() {
                match e {
                    Event::StatementSent {
                        model_emd_before,
                        model_emd_after,
                        policy: Some(note),
                        ..
                    } => {
                        assert!(note.sent);
                        assert!(
                            model_emd_after < model_emd_before
                                && model_emd_before - model_emd_after >= kappa,
                            "{condition} {policy}: {model_emd_before} → {model_emd_after}"
                        );
                    }
                    Event::StatementSent { .. } => panic!("a sent statement without its note"),
                    Event::StatementWithheld {
                        policy: Some(note), ..
                    } => {
                        stopped += 1;
                        assert!(!note.sent && note.reason.ends_with("no statement"));
                    }
                    _ => {}
                }
            }
        }
    }
    assert!(stopped > 0, "the gain policies stopped at least once");
}

#[test]
fn statements_sent_plus_withheld_is_the_policys_most_at_every_hand_off() {
    for condition in [Condition::Mean, Condition::Tom2] {
        for (policy, most) in [
            ("threshold:0.05@3", 3),
            ("threshold:0.2", 1),
            ("gain:0.005@4", 4),
            ("fixed:2", 2),
        ] {
            let s = played(condition, policy);
            let mut per_round = vec![(0, 0); s.config().rounds + 1];
            for e in s.history() {
                match e {
                    Event::StatementSent { round, .. } => per_round[*round].0 += 1,
                    Event::StatementWithheld {
                        round, withheld, ..
                    } => per_round[*round].1 += withheld,
                    _ => {}
                }
            }
            for m in s.metrics().iter().skip(1) {
                let starts = s.config().turn_order().starts_turn(m.round);
                let want = if starts { most } else { 0 };
                assert_eq!(
                    m.statements_sent + m.statements_withheld,
                    want,
                    "{condition} {policy}, round {}",
                    m.round
                );
                assert_eq!(per_round[m.round], counts(m), "the events say the same");
            }
        }
    }
}

#[test]
fn a_policys_max_above_the_limit_is_refused() {
    let mut c = config(Condition::Tom2, StatementPolicy::Fixed(1));
    c.statements = Some("gain:0.1@65".parse().unwrap());
    c.budget = 1;
    let e = c.validate().unwrap_err();
    assert!(e.to_string().contains("statement policy"), "{e}");
}
