//! Identities and behaviours of the model that the paper states or docs/decisions.md decides.

use nalgebra::DVector;
use tomteach::core::belief::{Belief, Constraint, Rejuvenation};
use tomteach::core::reduction::{model_error, EmdPoints};
use tomteach::core::rng::rng_from_seed;
use tomteach::core::sphere::uniform_point;
use tomteach::core::transport::TransportSolver;
use tomteach::sim::session::{Event, SeatSpec};
use tomteach::sim::{Condition, Session, SessionConfig, SessionError};

fn oriented_toward(target: &DVector<f64>, a: DVector<f64>) -> DVector<f64> {
    if a.dot(target) < 0.0 {
        -a
    } else {
        a
    }
}

/// Eq. (2): for a pure reweighting step, `Δφ = V/(1−V) · (φ − μ⁻(a))` exactly.
#[test]
fn the_gain_identity_holds_for_pure_reweighting() {
    let pure = Rejuvenation {
        resample_below: 0.0,
        ..Rejuvenation::default()
    };
    let mut rng = rng_from_seed(11);
    for trial in 0..20 {
        let d = 3 + trial % 7;
        let target = uniform_point(d, &mut rng);
        let mut b = Belief::uniform_prior(d, 2000, trial as u64, pure).unwrap();
        for _ in 0..4 {
            let a = oriented_toward(&target, uniform_point(d, &mut rng));
            // Independent computation of V and μ⁻ from the particles.
            let (mut v, mut removed_alignment) = (0.0, 0.0);
            for (i, &w) in b.weights().iter().enumerate() {
                let x = DVector::from_column_slice(b.particle(i));
                if a.dot(&x) < 0.0 {
                    v += w;
                    removed_alignment += w * x.dot(&target);
                }
            }
            let phi = b.alignment(&target);
            let mu_minus = removed_alignment / v;
            b.absorb(&Constraint::hard(a).unwrap()).unwrap();
            let delta = b.alignment(&target) - phi;
            let predicted = v / (1.0 - v) * (phi - mu_minus);
            assert!(
                (delta - predicted).abs() < 1e-12,
                "Δφ = {delta}, identity gives {predicted}"
            );
        }
    }
}

/// docs/decisions.md: a model that absorbs exactly the learner's constraints, in order, from the
/// common prior is the learner, bit for bit, and its model error is exactly 0.
#[test]
fn a_model_with_the_learners_history_is_the_learner() {
    let d = 8;
    let mut learner = Belief::uniform_prior(d, 600, 5, Rejuvenation::default()).unwrap();
    let mut model = learner.clone();
    let mut rng = rng_from_seed(6);
    let target = uniform_point(d, &mut rng);
    for _ in 0..25 {
        let c = Constraint::hard(oriented_toward(&target, uniform_point(d, &mut rng))).unwrap();
        learner.absorb(&c).unwrap();
        model.absorb(&c).unwrap();
    }
    assert!(learner.counters().resamples > 5);
    assert_eq!(model, learner);
    let mut solver = TransportSolver::new();
    for points in [EmdPoints::Reduced(200), EmdPoints::Reduced(37)] {
        let e = model_error(&model, &learner, points, 0.37, &mut solver).unwrap();
        assert_eq!(e, 0.0);
    }
}

fn small(condition: Condition) -> SessionConfig {
    SessionConfig {
        d: 6,
        particles: 400,
        rounds: 16,
        emd_points: EmdPoints::Reduced(100),
        ..SessionConfig::paper(condition)
    }
}

fn played(config: SessionConfig) -> Session {
    let mut s = Session::new(config).unwrap();
    s.run_simulated().unwrap();
    assert!(s.is_finished());
    s
}

#[test]
fn ideal_model_error_is_exactly_zero_every_round() {
    let s = played(small(Condition::Ideal));
    assert_eq!(s.metrics().len(), 17);
    for m in s.metrics() {
        for e in &m.model_emd {
            assert_eq!(*e, Some(0.0), "round {}", m.round);
        }
    }
}

#[test]
fn uninformed_models_drift_after_the_first_hand_off() {
    let s = played(small(Condition::Uninformed));
    let k = s.config().rounds_per_turn;
    let mut errors = Vec::new();
    let mut floors = Vec::new();
    for m in s.metrics().iter().skip(k + 1) {
        let seat = m.seat.unwrap();
        let e = m.model_emd[seat].unwrap();
        assert!(e > 0.0, "round {}: seat {seat} model error {e}", m.round);
        errors.push(e);
        floors.push(m.floor);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        mean(&errors) > mean(&floors),
        "mean model error {} vs floor {}",
        mean(&errors),
        mean(&floors)
    );
}

#[test]
fn evr_has_no_teacher_models() {
    let s = played(small(Condition::Evr));
    for m in s.metrics() {
        assert!(m.model_emd.iter().all(Option::is_none));
    }
}

#[test]
fn the_same_seed_gives_the_same_history_on_any_thread() {
    let configs: Vec<SessionConfig> = Condition::ALL
        .into_iter()
        .map(|c| SessionConfig {
            rounds: 8,
            ..small(c)
        })
        .collect();
    let sequential: Vec<Vec<Event>> = configs
        .iter()
        .map(|c| played(c.clone()).history().to_vec())
        .collect();
    let parallel: Vec<Vec<Event>> = std::thread::scope(|scope| {
        let handles: Vec<_> = configs
            .iter()
            .map(|c| scope.spawn(|| played(c.clone()).history().to_vec()))
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(sequential, parallel);
    let other_seed = played(SessionConfig {
        seed: 1,
        ..configs[4].clone()
    });
    assert_ne!(other_seed.history(), sequential[4].as_slice());
}

#[test]
fn bad_settings_are_typed_errors() {
    let cases: Vec<(SessionConfig, &str)> = vec![
        (
            SessionConfig {
                d: 1,
                ..small(Condition::Tom2)
            },
            "dimension d must be at least 2 (got 1)",
        ),
        (
            SessionConfig {
                particles: 0,
                ..small(Condition::Tom2)
            },
            "number of particles must be at least 1 (got 0)",
        ),
        (
            SessionConfig {
                rounds: 0,
                ..small(Condition::Tom2)
            },
            "rounds must be at least 1 (got 0)",
        ),
        (
            SessionConfig {
                rounds_per_turn: 0,
                ..small(Condition::Tom2)
            },
            "turns per seat must be between 1 and 10000 (got 0)",
        ),
        (
            SessionConfig {
                budget: 65,
                ..small(Condition::Tom2)
            },
            "statement budget must be between 0 and 64 (got 65)",
        ),
        (
            SessionConfig {
                seats: vec![],
                ..small(Condition::Tom2)
            },
            "seats must be between 1 and 64 (got 0)",
        ),
        (
            SessionConfig {
                seats: vec![SeatSpec::human("Ana", Some(0.0))],
                ..small(Condition::Tom2)
            },
            "rationality beta must be positive and finite (got 0)",
        ),
        (
            SessionConfig {
                seats: vec![SeatSpec::human("Ana", Some(f64::NAN))],
                ..small(Condition::Tom2)
            },
            "rationality beta must be positive and finite (got NaN)",
        ),
        (
            SessionConfig {
                seats: vec![SeatSpec::simulated(" ")],
                ..small(Condition::Tom2)
            },
            "seat 1 has an empty name",
        ),
        (
            SessionConfig {
                emd_points: EmdPoints::Reduced(0),
                ..small(Condition::Tom2)
            },
            "emd points must be at least 1 (got 0)",
        ),
        (
            SessionConfig {
                target: Some(vec![1.0; 3]),
                ..small(Condition::Tom2)
            },
            "vector has length 3 but the belief lives in d = 6",
        ),
    ];
    for (config, message) in cases {
        let err: SessionError = Session::new(config).unwrap_err();
        assert!(err.to_string().starts_with(message), "{err} ≠ {message}");
    }
}

/// `σ(z) = 1/(1 + e^{−z})`, written out here rather than taken from the crate.
fn sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

/// §3.1 with a Bradley–Terry teacher: absorbing a soft constraint `a` at rationality `β`
/// multiplies each weight by `P(answer | x_i) = σ(β a·x_i)` and renormalises. Checked on
/// explicit particles and unequal weights at two `β`, against the weights computed here
/// from the definition, and for the banded answer `σ(β(a·x − τ))` and the tie
/// `1 − σ(β(a·x − τ)) − σ(β(−a·x − τ))` of [`tomteach::core::response`]: a likelihood that
/// drops `β`, squares it or loses the band moves the weights by far more than the
/// tolerance (at `β` = 0.5 and 4 no such slip leaves `σ` unchanged).
#[test]
fn a_soft_update_weights_the_particles_by_bradley_terry_at_its_beta() {
    use nalgebra::DMatrix;
    use tomteach::core::belief::Likelihood;
    // Never resample: the weights after one update are the reweighting alone.
    let pure = Rejuvenation {
        resample_below: 0.0,
        ..Rejuvenation::default()
    };
    let columns = [
        [1.0, 0.0, 0.0],
        [0.6, 0.8, 0.0],
        [-0.3, 0.2, 0.9],
        [0.0, -1.0, 0.0],
        [-0.7, -0.1, -0.7],
        [0.2, 0.5, -0.8],
    ];
    let prior_weights = [0.1, 0.25, 0.05, 0.2, 0.3, 0.1];
    let points = DMatrix::from_fn(3, columns.len(), |r, c| columns[c][r]);
    let a = DVector::from_vec(vec![0.5, 0.7, -0.2]).normalize();
    let (tie, mut largest_change) = (0.15, 0.0f64);
    for beta in [0.5, 4.0] {
        let likelihoods: [(Likelihood, &dyn Fn(f64) -> f64); 3] = [
            (Likelihood::soft(beta).unwrap(), &|s| sigmoid(beta * s)),
            (Likelihood::Banded { beta, tie }, &|s| {
                sigmoid(beta * (s - tie))
            }),
            (Likelihood::Tie { beta, tie }, &|s| {
                1.0 - sigmoid(beta * (s - tie)) - sigmoid(beta * (-s - tie))
            }),
        ];
        for (likelihood, p) in likelihoods {
            let mut b =
                Belief::from_particles(points.clone(), prior_weights.to_vec(), 3, pure).unwrap();
            b.absorb(&Constraint::new(a.clone(), likelihood).unwrap())
                .unwrap();
            let raw: Vec<f64> = (0..columns.len())
                .map(|i| {
                    let x = DVector::from_column_slice(&columns[i]).normalize();
                    prior_weights[i] * p(a.dot(&x))
                })
                .collect();
            let total: f64 = raw.iter().sum();
            for (i, (got, want)) in b.weights().iter().zip(&raw).enumerate() {
                let want = want / total;
                assert!(
                    (got - want).abs() < 1e-12,
                    "{likelihood:?}, particle {i}: weight {got} vs σ-normalised {want}"
                );
                largest_change = largest_change.max((want - prior_weights[i]).abs());
            }
        }
    }
    // The update is not a no-op at these settings, so the comparison has something to say.
    assert!(largest_change > 0.05, "largest change {largest_change}");
}
