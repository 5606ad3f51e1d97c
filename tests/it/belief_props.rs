//! Invariants of a particle belief under any sequence of updates — hard or soft,
//! consistent, contradictory or infeasible.

use nalgebra::DVector;
use proptest::prelude::*;
use tomteach::core::belief::{Belief, Constraint, Likelihood, Rejuvenation, UpdateOutcome};

#[derive(Debug, Clone)]
enum Op {
    /// A fresh direction with a hard or soft likelihood.
    New { raw: Vec<f64>, beta: Option<f64> },
    /// The reverse of an earlier constraint (a contradiction), hard.
    ReverseEarlier(usize),
}

fn ops(d: usize) -> impl Strategy<Value = Vec<Op>> {
    let new = (
        prop::collection::vec(-1.0f64..1.0, d),
        prop::option::of(0.05f64..80.0),
    )
        .prop_map(|(raw, beta)| Op::New { raw, beta });
    let reverse = (0usize..64).prop_map(Op::ReverseEarlier);
    prop::collection::vec(prop_oneof![4 => new, 1 => reverse], 1..30)
}

fn check_invariants(b: &Belief) -> Result<(), TestCaseError> {
    let total: f64 = b.weights().iter().sum();
    prop_assert!((total - 1.0).abs() < 1e-9, "weights sum to {total}");
    for (i, &w) in b.weights().iter().enumerate() {
        prop_assert!(w.is_finite() && w >= 0.0, "weight {i} = {w}");
        let x = b.particle(i);
        let norm: f64 = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        prop_assert!((norm - 1.0).abs() < 1e-9, "particle {i} has norm {norm}");
        if w > 0.0 {
            for c in b
                .constraints()
                .iter()
                .filter(|c| c.likelihood == Likelihood::Hard)
            {
                let s: f64 = c.direction.iter().zip(x).map(|(a, x)| a * x).sum();
                prop_assert!(s >= -1e-12, "particle {i} violates a hard constraint: {s}");
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn any_update_sequence_keeps_the_belief_valid(
        (d, n, seed, ops) in (2usize..6).prop_flat_map(|d| (Just(d), 1usize..160, any::<u64>(), ops(d)))
    ) {
        let mut b = Belief::uniform_prior(d, n, seed, Rejuvenation::default()).unwrap();
        let mut applied: Vec<Constraint> = Vec::new();
        for op in ops {
            let c = match op {
                Op::New { raw, beta } => {
                    let likelihood = beta.map_or(Likelihood::Hard, |b| Likelihood::soft(b).unwrap());
                    match Constraint::new(DVector::from_vec(raw), likelihood) {
                        Ok(c) => c,
                        Err(_) => continue, // a zero vector is refused up front
                    }
                }
                Op::ReverseEarlier(k) if !applied.is_empty() => {
                    let mut c = applied[k % applied.len()].reversed();
                    c.likelihood = Likelihood::Hard;
                    c
                }
                Op::ReverseEarlier(_) => continue,
            };
            let before = b.constraints().len();
            let outcome = b.absorb(&c).unwrap();
            if outcome == UpdateOutcome::Rejected {
                prop_assert_eq!(b.constraints().len(), before);
            } else {
                prop_assert_eq!(b.constraints().len(), before + 1);
                applied.push(c);
            }
            check_invariants(&b)?;
        }
        let counters = b.counters();
        prop_assert!(counters.accepted <= counters.proposals);
    }
}

/// The property above is only as good as the cases it meets: check that sequences of this
/// kind do reach resampling, regeneration and rejection.
#[test]
fn update_sequences_reach_every_outcome() {
    use tomteach::core::rng::rng_from_seed;
    use tomteach::core::sphere::uniform_point;
    let mut rng = rng_from_seed(17);
    let mut seen = std::collections::HashSet::new();
    for seed in 0..40 {
        let d = 2 + (seed as usize % 4);
        let mut b = Belief::uniform_prior(d, 20, seed, Rejuvenation::default()).unwrap();
        let mut applied: Vec<Constraint> = Vec::new();
        for step in 0..30 {
            let c = if step % 5 == 4 && !applied.is_empty() {
                applied[step % applied.len()].reversed()
            } else {
                Constraint::hard(uniform_point(d, &mut rng)).unwrap()
            };
            let outcome = b.absorb(&c).unwrap();
            if outcome != UpdateOutcome::Rejected {
                applied.push(c);
            }
            seen.insert(format!("{outcome:?}"));
        }
    }
    for outcome in ["Reweighted", "Resampled", "Regenerated", "Rejected"] {
        assert!(seen.contains(outcome), "never saw {outcome}: {seen:?}");
    }
}
