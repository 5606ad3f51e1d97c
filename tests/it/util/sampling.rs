//! Random points on the sphere and random weights, shared by the EMD tests
//! (`tests/it/transport.rs`, `tests/it/transport_solver.rs`).

use nalgebra::DMatrix;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Exp1, StandardNormal};

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// `n` random unit vectors in R^d, as the columns of a d×n matrix.
pub fn sphere_points(rng: &mut ChaCha8Rng, d: usize, n: usize) -> DMatrix<f64> {
    let mut points = DMatrix::from_fn(d, n, |_, _| rng.sample::<f64, _>(StandardNormal));
    for mut column in points.column_iter_mut() {
        let norm = column.norm();
        column /= norm;
    }
    points
}

/// Random weights summing to 1 (a flat Dirichlet draw: normalised exponentials).
pub fn dirichlet(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let raw: Vec<f64> = (0..n).map(|_| rng.sample::<f64, _>(Exp1)).collect();
    let total: f64 = raw.iter().sum();
    raw.iter().map(|w| w / total).collect()
}

pub fn uniform(n: usize) -> Vec<f64> {
    vec![1.0 / n as f64; n]
}
