//! Unit tests of the belief.

use super::*;
use crate::core::sphere::uniform_point;

fn belief(d: usize, n: usize, seed: u64) -> Belief {
    Belief::uniform_prior(d, n, seed, Rejuvenation::default()).unwrap()
}

#[test]
fn construction_is_validated() {
    assert_eq!(
        Belief::uniform_prior(1, 10, 0, Rejuvenation::default()),
        Err(ModelError::Dimension(1))
    );
    assert_eq!(
        Belief::uniform_prior(3, 0, 0, Rejuvenation::default()),
        Err(ModelError::Particles(0))
    );
    assert!(Likelihood::soft(0.0).is_err());
    assert!(Likelihood::soft(f64::NAN).is_err());
    assert!(Likelihood::soft(f64::INFINITY).is_err());
    assert!(Constraint::hard(DVector::zeros(3)).is_err());
}

#[test]
fn systematic_indices_respect_weights() {
    let w = [0.0, 0.5, 0.0, 0.25, 0.25, 0.0];
    let picks = systematic_indices(&w, 8, 0.3);
    assert_eq!(picks, vec![1, 1, 1, 1, 3, 3, 4, 4]);
}

#[test]
fn soft_log_likelihood_is_stable() {
    let l = Likelihood::Soft { beta: 1e6 };
    assert!(l.log_likelihood(-1.0).is_finite());
    assert!((l.log_likelihood(1.0)).abs() < 1e-300);
    let l = Likelihood::Soft { beta: 2.0 };
    let expected = (1.0 / (1.0 + (-2.0f64 * 0.3).exp())).ln();
    assert!((l.log_likelihood(0.3) - expected).abs() < 1e-15);
}

#[test]
fn identical_histories_give_identical_beliefs() {
    let mut a = belief(6, 300, 9);
    let mut b = a.clone();
    let mut rng = rng_from_seed(3);
    let target = uniform_point(6, &mut rng);
    for _ in 0..15 {
        let dir = uniform_point(6, &mut rng);
        let dir = if dir.dot(&target) < 0.0 { -dir } else { dir };
        let c = Constraint::hard(dir).unwrap();
        assert_eq!(a.absorb(&c).unwrap(), b.absorb(&c).unwrap());
    }
    assert_eq!(a, b);
    assert!(a.counters().resamples > 0);
}

#[test]
fn a_contradiction_is_rejected_and_changes_nothing() {
    let mut b = belief(3, 200, 1);
    let c = Constraint::hard(DVector::from_vec(vec![1.0, 0.0, 0.0])).unwrap();
    b.absorb(&c).unwrap();
    let before = b.clone();
    let outcome = b.absorb(&c.reversed()).unwrap();
    assert_eq!(outcome, UpdateOutcome::Rejected);
    assert_eq!(b.counters().rejected, 1);
    assert_eq!(b.particles(), before.particles());
    assert_eq!(b.weights(), before.weights());
}

#[test]
fn a_cut_removing_all_mass_regenerates_inside_the_cone() {
    // Every particle within 0.3 rad of +x, after a constraint x ≥ 0 was absorbed; then
    // a feasible cut −x + 0.2 z ≥ 0 that every particle violates.
    let mut rng = rng_from_seed(5);
    let cols: Vec<DVector<f64>> = (0..300)
        .map(|_| {
            let u = uniform_point(3, &mut rng);
            let x = DVector::from_row_slice(&[1.0, 0.0, 0.0]) + u * 0.25;
            x.normalize()
        })
        .collect();
    let mut b = Belief::from_particles(
        DMatrix::from_columns(&cols),
        vec![1.0; 300],
        7,
        Rejuvenation::default(),
    )
    .unwrap();
    let e = |v: [f64; 3]| Constraint::hard(DVector::from_row_slice(&v)).unwrap();
    let first = e([1.0, 0.0, 0.0]);
    assert_eq!(b.absorb(&first).unwrap(), UpdateOutcome::Reweighted);
    let cut = e([-1.0, 0.0, 0.2]);
    assert!(
        b.projections(&cut.direction).iter().all(|&s| s < 0.0),
        "the cut removes every particle"
    );
    assert_eq!(b.absorb(&cut).unwrap(), UpdateOutcome::Regenerated);
    assert_eq!(b.counters().regenerations, 1);
    assert_eq!(b.constraints().len(), 2, "the cut is recorded");
    assert!(b.weights().iter().all(|&w| w == 1.0 / 300.0));
    // Every regrown particle lies strictly inside the cone of both constraints, and the
    // particles spread out (they are not all the Chebyshev centre).
    for i in 0..b.len() {
        let x = DVector::from_column_slice(b.particle(i));
        for c in b.constraints() {
            assert!(c.direction.dot(&x) > 0.0, "particle {i} outside the cone");
        }
    }
    let spread = (0..b.len())
        .map(|i| (DVector::from_column_slice(b.particle(i)) - b.mean()).norm())
        .fold(0.0, f64::max);
    assert!(spread > 0.05, "regrown particles did not move: {spread}");
}

/// A belief of `n` particles with uneven weights (some zero), so the sums are not of equal
/// terms.
fn weighted(d: usize, n: usize, seed: u64) -> Belief {
    let prior = belief(d, n, seed);
    let weights: Vec<f64> = (0..n).map(|i| ((i * 7919 + 5) % 13) as f64).collect();
    Belief::from_particles(
        prior.particles().clone(),
        weights,
        0,
        Rejuvenation::default(),
    )
    .unwrap()
}

#[test]
fn projections_and_cut_masses_in_blocks_are_those_of_one_product_to_the_bit() {
    // Blocks of 256 with a remainder of 3 (taken by the last block), of 8 (the fewest) for
    // many directions, a product of fewer columns than the kernel takes, one particle.
    for (d, n, count) in [
        (20, 5000, 64),
        (20, 256 * 4 + 3, 64),
        (12, 100, CUT_BLOCK / 2),
        (5, 333, 3),
        (7, 1, 9),
        (3, 40, CUT_BLOCK + 5),
    ] {
        let b = weighted(d, n, 3);
        let mut rng = rng_from_seed(11);
        let dirs: Vec<DVector<f64>> = (0..count).map(|_| uniform_point(d, &mut rng)).collect();
        let directions = crate::core::query::stack(d, &dirs);
        let s = b.projections_many(&directions);
        let (mut below, mut above) = (vec![0.0; count], vec![0.0; count]);
        side_masses(s.as_slice(), count, b.weights(), &mut below, &mut above);
        let whole: Vec<(f64, f64)> = below.into_iter().zip(above).collect();
        let mut joined = DMatrix::zeros(count, 0);
        b.projection_blocks(&directions, |start, block| {
            assert_eq!(start, joined.ncols());
            joined = DMatrix::from_fn(count, start + block.ncols(), |r, c| {
                if c < start {
                    joined[(r, c)]
                } else {
                    block[(r, c - start)]
                }
            });
        });
        if count > 0 {
            assert!(joined
                .iter()
                .zip(s.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits()));
            assert_eq!(joined.shape(), s.shape());
        }
        let blocks = b.cut_masses(&directions);
        assert_eq!(blocks.len(), count);
        for (x, y) in blocks.iter().zip(&whole) {
            assert_eq!(
                (x.0.to_bits(), x.1.to_bits()),
                (y.0.to_bits(), y.1.to_bits())
            );
        }
    }
    assert!(belief(4, 10, 0)
        .cut_masses(&DMatrix::zeros(4, 0))
        .is_empty());
}

#[test]
fn the_covariance_is_that_of_the_transposed_copy_to_the_bit() {
    for (d, n) in [(20, 5000), (3, 7), (40, 10_000)] {
        let b = weighted(d, n, 5);
        let mut scaled = b.particles().clone();
        for (mut col, w) in scaled.column_iter_mut().zip(b.weights()) {
            col *= w.sqrt();
        }
        let mean = b.mean();
        let expected = &scaled * scaled.transpose() - &mean * mean.transpose();
        let c = b.covariance();
        assert!(c
            .iter()
            .zip(expected.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

/// The index a scan adding the weights one by one stops at, as particle draws were made
/// before [`IndexSampler`].
fn scanned_index(weights: &[f64], u: f64) -> usize {
    let mut acc = 0.0;
    for (i, w) in weights.iter().enumerate() {
        acc += w;
        if u < acc {
            return i;
        }
    }
    weights.iter().rposition(|&w| w > 0.0).unwrap_or(0)
}

#[test]
fn the_sampler_draws_the_index_a_scan_of_the_weights_stops_at() {
    for (n, seed) in [(5000, 1), (13, 2), (1, 3)] {
        let b = weighted(3, n, seed);
        let sampler = b.sampler();
        let mut rng = rng_from_seed(seed);
        let mut twin = rng.clone();
        for _ in 0..2000 {
            let u: f64 = twin.random::<f64>();
            let i = sampler.draw(&mut rng);
            assert_eq!(i, scanned_index(b.weights(), u));
            assert!(b.weights()[i] > 0.0);
        }
    }
    // Above every running sum (rounding can leave the last a hair below 1): the last
    // particle of positive weight.
    assert_eq!(scanned_index(&[0.5, 0.25, 0.0], 0.9), 1);
    let b = Belief::from_particles(
        DMatrix::from_column_slice(2, 3, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
        vec![0.5, 0.5, 0.0],
        0,
        Rejuvenation::default(),
    )
    .unwrap();
    assert_eq!(b.sampler().last_live, 1);
}
