//! Tests of the network simplex for whole beliefs (`tomteach::core::transport::emd_geodesic`,
//! used for the full-belief EMD: `f32` pricing, then an exact phase): its values against the
//! dense network solver and the independent `lsap` assignment solver, on small and medium
//! problems, clustered and spread-out points, uniform and skewed weights, and costs tied
//! below their `f32` rounding.

use crate::util::sampling;

use nalgebra::DMatrix;
use sampling::{dirichlet, rng, sphere_points, uniform};
use tomteach::core::transport::{emd, emd_geodesic, CostMatrix, TransportError};

fn simplex(a: &DMatrix<f64>, wa: &[f64], b: &DMatrix<f64>, wb: &[f64]) -> f64 {
    emd_geodesic(a, wa, b, wb, &mut |_| {}).expect("the simplex converges")
}

/// Points clustered around one direction, as a learned belief's particles are.
fn clustered(seed: u64, d: usize, n: usize, spread: f64) -> DMatrix<f64> {
    let mut r = rng(seed);
    let noise = sphere_points(&mut r, d, n);
    let mut p = DMatrix::from_fn(d, n, |row, c| {
        (if row == 0 { 1.0 } else { 0.0 }) + spread * noise[(row, c)]
    });
    for mut col in p.column_iter_mut() {
        let norm = col.norm();
        col /= norm;
    }
    p
}

/// Points at angle `angle` from `e_1` in the plane of `e_1, e_2`, moved by about `spread`
/// along the other coordinates only: between two such sets every cost is the difference of
/// the angles plus `O(spread²)`, and the `O(spread²)` part is not of the form `u_i + v_j`.
fn off_the_plane(seed: u64, d: usize, n: usize, angle: f64, spread: f64) -> DMatrix<f64> {
    let mut r = rng(seed);
    let noise = sphere_points(&mut r, d, n);
    let mut p = DMatrix::from_fn(d, n, |row, c| match row {
        0 => angle.cos(),
        1 => angle.sin(),
        _ => spread * noise[(row, c)],
    });
    for mut col in p.column_iter_mut() {
        let norm = col.norm();
        col /= norm;
    }
    p
}

/// Costs that differ by less than their `f32` rounding (2 rad ± 1e-8; the rounding is
/// 1.2e-7 there): the simplex prices with `f32` costs, and its exact phase must still reach
/// the exact optimum, which the dense solver and `lsap` (on `f64` costs) find.
#[test]
fn costs_tied_in_f32_still_give_the_exact_optimum() {
    let d = 20;
    for (seed, n, m) in [(17, 80, 120), (18, 150, 150)] {
        let a = off_the_plane(seed, d, n, 0.0, 1e-4);
        let b = off_the_plane(seed + 100, d, m, 2.0, 1e-4);
        let cost = CostMatrix::geodesic(&a, &b);
        let mut r = rng(seed + 200);
        let (wa, wb) = (dirichlet(&mut r, n), dirichlet(&mut r, m));
        let dense = emd(&cost, &wa, &wb).unwrap();
        let ours = simplex(&a, &wa, &b, &wb);
        assert!(
            (ours - dense).abs() < 1e-12,
            "seed {seed}: {ours} vs {dense}"
        );
        if n == m {
            let flat = cost.as_slice().to_vec();
            let (rows, cols) = lsap::solve(n, n, &flat, false).unwrap();
            let reference: f64 = rows
                .iter()
                .zip(&cols)
                .map(|(&i, &j)| cost.get(i, j))
                .sum::<f64>()
                / n as f64;
            let ours = simplex(&a, &uniform(n), &b, &uniform(n));
            assert!((ours - reference).abs() < 1e-12, "{ours} vs {reference}");
            // The optimum is not any plan: the identity assignment is worse by far more.
            let identity: f64 = (0..n).map(|i| cost.get(i, i)).sum::<f64>() / n as f64;
            assert!(identity - reference > 1e-10, "{identity} vs {reference}");
        }
    }
}

#[test]
fn agrees_with_the_dense_network_solver_on_weighted_problems() {
    for (seed, d, n, m) in [(1, 3, 5, 7), (2, 4, 30, 20), (3, 20, 120, 90), (4, 8, 1, 9)] {
        let mut r = rng(seed);
        let a = sphere_points(&mut r, d, n);
        let b = sphere_points(&mut r, d, m);
        let (wa, wb) = (dirichlet(&mut r, n), dirichlet(&mut r, m));
        let dense = emd(&CostMatrix::geodesic(&a, &b), &wa, &wb).unwrap();
        let ours = simplex(&a, &wa, &b, &wb);
        assert!(
            (ours - dense).abs() < 1e-10,
            "seed {seed}: {ours} vs {dense}"
        );
    }
}

#[test]
fn agrees_with_lsap_on_assignments() {
    for (seed, d, n) in [(5, 3, 10), (6, 20, 60)] {
        let mut r = rng(seed);
        let a = sphere_points(&mut r, d, n);
        let b = sphere_points(&mut r, d, n);
        let cost = CostMatrix::geodesic(&a, &b);
        let flat = cost.as_slice().to_vec();
        let (rows, cols) = lsap::solve(n, n, &flat, false).unwrap();
        let reference: f64 = rows
            .iter()
            .zip(&cols)
            .map(|(&i, &j)| cost.get(i, j))
            .sum::<f64>()
            / n as f64;
        let ours = simplex(&a, &uniform(n), &b, &uniform(n));
        assert!((ours - reference).abs() < 1e-10, "{ours} vs {reference}");
    }
}

#[test]
fn agrees_on_clustered_beliefs_with_zero_weights() {
    let (d, n, m) = (20, 300, 400);
    let a = clustered(7, d, n, 0.05);
    let b = clustered(8, d, m, 0.08);
    let mut r = rng(9);
    let mut wa = dirichlet(&mut r, n);
    for k in (0..n).step_by(3) {
        wa[k] = 0.0;
    }
    let sum: f64 = wa.iter().sum();
    wa.iter_mut().for_each(|w| *w /= sum);
    let wb = dirichlet(&mut r, m);
    let dense = emd(&CostMatrix::geodesic(&a, &b), &wa, &wb).unwrap();
    let ours = simplex(&a, &wa, &b, &wb);
    assert!((ours - dense).abs() < 1e-10, "{ours} vs {dense}");
}

#[test]
fn a_belief_is_at_distance_zero_from_itself_and_the_distance_is_symmetric() {
    let a = clustered(10, 6, 80, 0.1);
    let mut r = rng(11);
    let w = dirichlet(&mut r, 80);
    assert_eq!(simplex(&a, &w, &a, &w), 0.0);
    let b = clustered(12, 6, 50, 0.2);
    let wb = dirichlet(&mut r, 50);
    let (ab, ba) = (simplex(&a, &w, &b, &wb), simplex(&b, &wb, &a, &w));
    assert!((ab - ba).abs() < 1e-10, "{ab} vs {ba}");
}

#[test]
fn progress_is_reported_and_bad_weights_are_refused() {
    let mut r = rng(13);
    let a = sphere_points(&mut r, 5, 200);
    let b = sphere_points(&mut r, 5, 200);
    let (wa, wb) = (dirichlet(&mut r, 200), dirichlet(&mut r, 200));
    let mut reports = Vec::new();
    emd_geodesic(&a, &wa, &b, &wb, &mut |p| reports.push(p)).unwrap();
    assert!(!reports.is_empty());
    assert_eq!(reports[0].artificial, 1.0);
    let mut bad = wa.clone();
    bad[3] = -0.1;
    assert!(matches!(
        emd_geodesic(&a, &bad, &b, &wb, &mut |_| {}),
        Err(TransportError::NegativeWeight { index: 3, .. })
    ));
    let half: Vec<f64> = wb.iter().map(|w| w / 2.0).collect();
    assert!(matches!(
        emd_geodesic(&a, &wa, &b, &half, &mut |_| {}),
        Err(TransportError::MassMismatch { .. })
    ));
}

/// A medium problem of the full-belief size class (slow in debug builds).
#[test]
#[ignore]
fn agrees_with_the_dense_solver_on_a_medium_problem() {
    let (d, n, m) = (20, 1200, 1500);
    let a = clustered(14, d, n, 0.1);
    let b = clustered(15, d, m, 0.12);
    let mut r = rng(16);
    let (wa, wb) = (dirichlet(&mut r, n), dirichlet(&mut r, m));
    let dense = emd(&CostMatrix::geodesic(&a, &b), &wa, &wb).unwrap();
    let ours = simplex(&a, &wa, &b, &wb);
    assert!((ours - dense).abs() < 1e-10, "{ours} vs {dense}");
}
