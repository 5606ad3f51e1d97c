//! The assignment solver on problems made of ties, against the independent `lsap` solver:
//! small-integer costs (so every optimal value is an exact integer and any difference is a
//! wrong answer, not rounding), of sizes around the solver's lane width and block size, and
//! the session pattern of near-identical points (pairs within the chord formula's range of
//! 0 and π).

use nalgebra::DMatrix;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use tomteach::core::transport::{CostMatrix, TransportSolver};

fn lsap_cost(cost: &CostMatrix) -> f64 {
    let (n, m) = (cost.rows(), cost.cols());
    let flat = cost.as_slice().to_vec();
    let (rows, cols) = lsap::solve(n, m, &flat, false).expect("lsap solves a square problem");
    rows.iter().zip(&cols).map(|(&i, &j)| cost.get(i, j)).sum()
}

#[test]
fn integer_costs_full_of_ties_match_lsap_exactly() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let mut solver = TransportSolver::new();
    for n in [2, 3, 4, 5, 7, 15, 16, 17, 33, 64, 101, 250] {
        for levels in [2_u32, 3, 8] {
            let cost = CostMatrix::from_fn(n, n, |_, _| rng.random_range(0..levels) as f64);
            let w = vec![1.0 / n as f64; n];
            let solution = solver.solve(&cost, &w, &w).unwrap();
            // n times the EMD is the integer optimum, up to the one division's rounding.
            let optimum = lsap_cost(&cost);
            assert!(
                (solution.value * n as f64 - optimum).abs() < 1e-9,
                "n {n}, {levels} levels: {} vs {optimum}",
                solution.value * n as f64
            );
        }
    }
}

/// `n` unit vectors in R^d jittered by `spread` around one centre; every fourth a copy of
/// the one before, and every seventh negated (antipodal pairs).
fn jittered(rng: &mut ChaCha8Rng, centre: &[f64], spread: f64, n: usize) -> DMatrix<f64> {
    let d = centre.len();
    let mut points = DMatrix::from_fn(d, n, |k, _| {
        centre[k] + spread * rng.sample::<f64, _>(StandardNormal)
    });
    for mut column in points.column_iter_mut() {
        let norm = column.norm();
        column /= norm;
    }
    for j in 1..n {
        if j % 4 == 0 {
            let previous = points.column(j - 1).clone_owned();
            points.set_column(j, &previous);
        }
        if j % 7 == 0 {
            let flipped = -points.column(j).clone_owned();
            points.set_column(j, &flipped);
        }
    }
    points
}

#[test]
fn near_identical_and_antipodal_points_match_lsap() {
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    let d = 20;
    let centre: Vec<f64> = {
        let raw: Vec<f64> = (0..d).map(|_| rng.sample(StandardNormal)).collect();
        let norm = raw.iter().map(|x| x * x).sum::<f64>().sqrt();
        raw.iter().map(|x| x / norm).collect()
    };
    let mut solver = TransportSolver::new();
    for (n, spread) in [(97, 1e-5), (160, 1e-4), (200, 4e-4)] {
        let a = jittered(&mut rng, &centre, spread, n);
        let b = jittered(&mut rng, &centre, spread, n);
        let cost = CostMatrix::geodesic(&a, &b);
        // The chord formulas apply here (angles below 5e-3 rad or above π − 5e-3).
        let near = cost
            .as_slice()
            .iter()
            .filter(|&&c| !(5e-3..=std::f64::consts::PI - 5e-3).contains(&c))
            .count();
        assert!(near > n * n / 2, "{near} near pairs of {}", n * n);
        let w = vec![1.0 / n as f64; n];
        let value = solver.emd(&cost, &w, &w).unwrap();
        let expected = lsap_cost(&cost) / n as f64;
        assert!(
            (value - expected).abs() <= 1e-12,
            "n {n}: {value} vs {expected}"
        );
    }
}
