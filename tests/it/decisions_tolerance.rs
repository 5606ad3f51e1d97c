//! Issue 25: every decision taken on an EMD holds to the decision tolerance, not to the
//! EMD's last bits. A seeded session whose solver multiplies every result by `1 ± 1e-12`
//! (the sign drawn per call) takes the same decisions as with the plain solver: the same
//! statements sent or withheld, the same queries, answers and beliefs, the same random
//! streams; only the EMD values themselves may differ, by about that factor.

use serde_json::Value;
use tomteach::core::reduction::EmdPoints;
use tomteach::core::statement::{CandidateSet, StatementPolicy};
use tomteach::core::transport::TransportSolver;
use tomteach::sim::session::SeatSpec;
use tomteach::sim::{Condition, MetricScope, Response, Session, SessionConfig};

use crate::util::decisions::agree;

fn config(condition: Condition, seed: u64, scope: MetricScope) -> SessionConfig {
    let mut c = SessionConfig {
        d: 5,
        particles: 300,
        rounds: 12,
        seed,
        emd_points: EmdPoints::Reduced(60),
        metric_scope: scope,
        seats: vec![
            SeatSpec::simulated("T1"),
            SeatSpec::simulated("T2"),
            SeatSpec::simulated("T3"),
        ],
        ..SessionConfig::paper(condition)
    };
    c.statement.scoring_points = EmdPoints::Reduced(60);
    c
}

/// The session played to its end with `solver`, as its save's JSON.
fn played(config: SessionConfig, solver: TransportSolver) -> Value {
    let mut session = Session::new_with_solver(config, None, solver).unwrap();
    while !session.is_finished() {
        session.submit(Response::Simulated).unwrap();
    }
    serde_json::to_value(session.snapshot()).unwrap()
}

/// How many ToM-2 statements a save's history sent and withheld.
fn statements(save: &Value) -> (usize, usize) {
    let history = save["history"].as_array().unwrap();
    let count = |kind: &str| history.iter().filter(|e| e["event"] == kind).count();
    (count("statement_sent"), count("statement_withheld"))
}

#[test]
fn perturbed_solver_results_change_no_decision() {
    let (mut sent, mut withheld) = (0, 0);
    for seed in 0..3 {
        for (condition, scope) in [
            (Condition::Tom2, MetricScope::AllSeats),
            (Condition::Tom2, MetricScope::ActiveSeat),
            (Condition::Mean, MetricScope::AllSeats),
        ] {
            let plain = played(config(condition, seed, scope), TransportSolver::new());
            let (s, w) = statements(&plain);
            if condition == Condition::Tom2 {
                sent += s;
                withheld += w;
            }
            for (relative, stream) in [(1e-12, 1), (1e-12, 2), (-1e-12, 3)] {
                let solver = TransportSolver::new().with_perturbed_results(relative, stream);
                let perturbed = played(config(condition, seed, scope), solver);
                if let Err(e) = agree(&plain, &perturbed, "save", 1e-10) {
                    panic!("{condition:?} seed {seed} {scope:?} stream {stream}: {e}");
                }
            }
        }
    }
    // The sessions exercise both outcomes of the ToM-2 choice.
    assert!(
        sent >= 6 && withheld >= 1,
        "{sent} statements sent, {withheld} withheld"
    );
}

/// Three ToM-2 statements per hand-off: the second and third are chosen for a model that
/// just absorbed the first, where a candidate may cut none of it, or the same points as
/// another, and tie the baseline or that candidate to the bit. These sessions hold such
/// ties (without the tolerance, the perturbed solver sends a statement the plain one
/// withholds in seed 1 of the first set and seed 0 of the second, as measured when this
/// test was written).
#[test]
fn perturbed_solver_results_change_no_decision_at_exact_ties() {
    for (set, d, particles, seeds) in [
        (CandidateSet::Tilted, 3, 200, 0..3),
        (CandidateSet::Raw, 5, 300, 0..1),
    ] {
        for seed in seeds {
            let config = || {
                let mut c = config(Condition::Tom2, seed, MetricScope::ActiveSeat);
                c.statement.candidate_set = set;
                c.budget = 3;
                c.d = d;
                c.particles = particles;
                c
            };
            let plain = played(config(), TransportSolver::new());
            for (relative, stream) in [(1e-12, 1), (1e-12, 2), (-1e-12, 3)] {
                let solver = TransportSolver::new().with_perturbed_results(relative, stream);
                if let Err(e) = agree(&plain, &played(config(), solver), "save", 1e-10) {
                    panic!("{set:?} d {d} seed {seed} stream {stream}: {e}");
                }
            }
        }
    }
}

/// The statement policies decide on EMDs too (`threshold:θ` on the model error, `gain:κ` on
/// the errors before and after a statement), and hold to the same tolerance. A mean
/// statement repeated to a model that already absorbed it cuts nothing, so the errors
/// before and after tie to the bit: `gain:0` must withhold it however the solver rounds.
#[test]
fn perturbed_solver_results_change_no_policy_decision() {
    let mut ties = 0;
    for seed in 0..2 {
        for (condition, policy) in [
            (Condition::Mean, "gain:0@3"),
            (Condition::Tom2, "gain:0.001@2"),
            (Condition::Mean, "threshold:0.2@2"),
            (Condition::Tom2, "threshold:0.2@2"),
        ] {
            let config = || {
                let mut c = config(condition, seed, MetricScope::AllSeats);
                c.set_policy(policy.parse::<StatementPolicy>().unwrap());
                c
            };
            let plain = played(config(), TransportSolver::new());
            ties += plain["history"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|e| {
                    e["policy"]["reason"]
                        .as_str()
                        .is_some_and(|r| r.contains("would not lower") && r.contains("→"))
                        && e["policy"]["model_error"] == e["policy"]["after"]
                })
                .count();
            for (relative, stream) in [(1e-12, 1), (1e-12, 2), (-1e-12, 3)] {
                let solver = TransportSolver::new().with_perturbed_results(relative, stream);
                let perturbed = played(config(), solver);
                if let Err(e) = agree(&plain, &perturbed, "save", 1e-10) {
                    panic!("{condition:?} {policy} seed {seed} stream {stream}: {e}");
                }
            }
        }
    }
    // The sessions hold exact ties of `gain`'s before and after, which the perturbation
    // would break one way or the other without the tolerance.
    assert!(ties >= 2, "{ties} exact ties of gain's errors");
}

/// The perturbation is real: a perturbed solver's value differs from the plain one by the
/// factor asked for, and the same calls are perturbed the same way every time.
#[test]
fn the_perturbed_solver_moves_each_value_by_its_factor() {
    use tomteach::core::transport::CostMatrix;
    let cost = CostMatrix::from_fn(5, 5, |i, j| ((i * 7 + j * 3) % 5) as f64 + 0.5);
    let w = vec![0.2; 5];
    let exact = TransportSolver::new().emd(&cost, &w, &w).unwrap();
    let run = || {
        let mut solver = TransportSolver::new().with_perturbed_results(1e-12, 9);
        (0..16)
            .map(|_| solver.emd(&cost, &w, &w).unwrap())
            .collect::<Vec<_>>()
    };
    let values = run();
    assert_eq!(values, run());
    let (mut up, mut down) = (0, 0);
    for v in &values {
        let r = v / exact - 1.0;
        assert!((r.abs() - 1e-12).abs() < 1e-14, "{v} vs {exact}");
        if r > 0.0 {
            up += 1;
        } else {
            down += 1;
        }
    }
    assert!(up > 0 && down > 0, "{up} up, {down} down");
}
