//! Simulated teachers that make mistakes (rationality β, a tie band, skips), absorbed with
//! the matching likelihoods: no belief ever collapses, and the learner still learns.

use tomteach::core::reduction::EmdPoints;
use tomteach::sim::session::{Event, Preference, SimulatedTeacher};
use tomteach::sim::{Condition, Session, SessionConfig};

fn config(condition: Condition, teacher: SimulatedTeacher, rounds: usize) -> SessionConfig {
    SessionConfig {
        d: 6,
        particles: 300,
        rounds,
        emd_points: EmdPoints::Reduced(40),
        teacher,
        ..SessionConfig::paper(condition)
    }
}

fn healthy(weights: &[f64]) -> bool {
    let total: f64 = weights.iter().sum();
    weights.iter().all(|w| w.is_finite() && *w >= 0.0) && (total - 1.0).abs() < 1e-9
}

/// A β = 5 teacher (with and without a tie band and skips) over 200 rounds: after every
/// round the learner's and every model's weights are finite, non-negative and sum to 1, and
/// every alignment is a number.
#[test]
fn a_noisy_teacher_never_collapses_a_belief() {
    let teachers = [
        SimulatedTeacher {
            rationality: Some(5.0),
            tie: 0.0,
            skip: 0.0,
        },
        SimulatedTeacher {
            rationality: Some(5.0),
            tie: 0.1,
            skip: 0.2,
        },
    ];
    for teacher in teachers {
        for condition in [
            Condition::Evr,
            Condition::InfoGain,
            Condition::Uninformed,
            Condition::Tom2,
        ] {
            let mut s = Session::new(config(condition, teacher, 200)).unwrap();
            let mut wrong = 0;
            while !s.is_finished() {
                let events = s.submit(tomteach::sim::Response::Simulated).unwrap();
                assert!(healthy(s.learner().weights()), "{condition} {teacher:?}");
                for seat in s.seats() {
                    if let Some(m) = &seat.model {
                        assert!(healthy(m.weights()), "{condition} {teacher:?}");
                    }
                }
                let m = s.metrics().last().unwrap();
                assert!(m.alignment.is_finite(), "{condition}: {m:?}");
                assert!(m.model_emd.iter().flatten().all(|e| e.is_finite()));
                wrong += events
                    .iter()
                    .filter(|e| {
                        matches!(
                            e,
                            Event::Answered {
                                preference: Preference::A | Preference::B,
                                agrees_with_target: Some(false),
                                ..
                            }
                        )
                    })
                    .count();
            }
            let final_alignment = s.metrics().last().unwrap().alignment;
            eprintln!(
                "{condition} {teacher:?}: {wrong} wrong answers, alignment {final_alignment:.3}"
            );
            assert!(
                wrong > 0,
                "{condition}: a β = 5 teacher never erred in 200 rounds"
            );
            assert!(
                final_alignment > 0.5,
                "{condition}: alignment {final_alignment}"
            );
        }
    }
}

/// The teacher's answers follow its response model: with a tie band some are "about
/// equal", with a skip probability some are skipped (logged as can't tell, no
/// constraint), and each absorbed answer's likelihood is the model's.
#[test]
fn a_noisy_teacher_ties_skips_and_errs() {
    use tomteach::core::belief::Likelihood;
    let teacher = SimulatedTeacher {
        rationality: Some(3.0),
        tie: 0.3,
        skip: 0.3,
    };
    let mut s = Session::new(config(Condition::Evr, teacher, 60)).unwrap();
    let events = s.run_simulated().unwrap();
    let count = |p: Preference| {
        events
            .iter()
            .filter(|e| matches!(e, Event::Answered { preference, .. } if *preference == p))
            .count()
    };
    let (ties, skips) = (count(Preference::AboutEqual), count(Preference::CantTell));
    assert!(ties > 0 && skips > 0, "ties {ties}, skips {skips}");
    assert_eq!(s.learner().constraints().len(), 60 - skips);
    let tied = s
        .learner()
        .constraints()
        .iter()
        .filter(|c| {
            c.likelihood
                == Likelihood::Tie {
                    beta: 3.0,
                    tie: 0.3,
                }
        })
        .count();
    assert_eq!(tied, ties);
    assert!(s
        .learner()
        .constraints()
        .iter()
        .all(|c| c.likelihood != Likelihood::Hard));
}

/// The default teacher is the paper's noiseless one, and a save of it has no `teacher`
/// field; a noiseless tie band and out-of-range settings are refused.
#[test]
fn the_teacher_settings_are_checked_and_default_to_noiseless() {
    let c = config(Condition::Tom2, SimulatedTeacher::default(), 4);
    let json = serde_json::to_value(&c).unwrap();
    assert!(json.get("teacher").is_none());
    let back: SessionConfig = serde_json::from_value(json).unwrap();
    assert_eq!(back, c);
    for (teacher, message) in [
        (
            SimulatedTeacher {
                rationality: None,
                tie: 0.1,
                skip: 0.0,
            },
            "a tie band needs a finite rationality",
        ),
        (
            SimulatedTeacher {
                rationality: Some(-1.0),
                tie: 0.0,
                skip: 0.0,
            },
            "rationality",
        ),
        (
            SimulatedTeacher {
                rationality: None,
                tie: 0.0,
                skip: 1.0,
            },
            "a skip probability is from 0 to below 1",
        ),
    ] {
        let err = config(Condition::Evr, teacher, 4).validate().unwrap_err();
        assert!(err.to_string().contains(message), "{err}");
    }
}

/// The simulated teacher answers by the response model: at rationality `β` and band `τ`,
/// `P(A) = σ(β(s − τ))`, `P(B) = σ(β(−s − τ))` and "about equal" the rest (Bradley–Terry
/// when `τ = 0`), checked against `σ` written out here at two `β`, so a model that drops
/// or squares `β` fails.
#[test]
fn the_response_model_is_bradley_terry_at_its_beta() {
    use tomteach::core::response::ResponseModel;
    let sigmoid = |z: f64| 1.0 / (1.0 + (-z).exp());
    for beta in [0.5, 4.0] {
        for tie in [0.0, 0.2] {
            let model = ResponseModel {
                rationality: Some(beta),
                tie,
            };
            for s in [-0.9, -0.3, -0.05, 0.0, 0.1, 0.4, 1.0] {
                let a = sigmoid(beta * (s - tie));
                let b = sigmoid(beta * (-s - tie));
                let want = [a, b, 1.0 - a - b];
                let got = model.probabilities(s);
                for (g, w) in got.iter().zip(want) {
                    assert!(
                        (g - w).abs() < 1e-12,
                        "β {beta}, τ {tie}, s {s}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }
}
