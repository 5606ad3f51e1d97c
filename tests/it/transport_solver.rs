//! Tests of the exact EMD solver's contract in `tomteach::core::transport`: specific errors
//! for bad input (never a value), tolerances, zero weights, and a solver reused across
//! solves. Its values against independent solvers are in `tests/it/transport.rs`.

use crate::util::sampling;

use approx::assert_abs_diff_eq;
use rand::RngExt;
use sampling::{dirichlet, rng, sphere_points, uniform};
use tomteach::core::transport::{emd, CostMatrix, Side, TransportError, TransportSolver};

// 1. Errors.

#[test]
fn invalid_inputs_give_specific_errors() {
    let cost = CostMatrix::from_fn(2, 3, |i, j| (i + j) as f64);
    let wb = [0.2, 0.3, 0.5];
    assert_eq!(
        emd(&cost, &[1.0], &wb),
        Err(TransportError::WeightCount {
            side: Side::Source,
            expected: 2,
            found: 1
        })
    );
    assert_eq!(
        emd(&cost, &[0.5, 0.5], &[0.5, 0.5]),
        Err(TransportError::WeightCount {
            side: Side::Target,
            expected: 3,
            found: 2
        })
    );
    assert_eq!(
        emd(&cost, &[0.5, 0.5], &[0.6, -0.1, 0.5]),
        Err(TransportError::NegativeWeight {
            side: Side::Target,
            index: 1,
            value: -0.1
        })
    );
    assert!(matches!(
        emd(&cost, &[f64::NAN, 1.0], &wb),
        Err(TransportError::NonFiniteWeight { side: Side::Source, index: 0, value }) if value.is_nan()
    ));
    assert!(matches!(
        emd(&cost, &[0.5, 0.5], &[0.2, f64::INFINITY, 0.5]),
        Err(TransportError::NonFiniteWeight {
            side: Side::Target,
            index: 1,
            ..
        })
    ));
    assert_eq!(
        emd(&cost, &[0.0, 0.0], &wb),
        Err(TransportError::ZeroMass { side: Side::Source })
    );
    assert_eq!(
        emd(&cost, &[0.5, 0.5], &[0.0; 3]),
        Err(TransportError::ZeroMass { side: Side::Target })
    );
    assert!(matches!(
        emd(&cost, &[0.5, 0.6], &wb),
        Err(TransportError::MassMismatch { .. })
    ));
    assert!(matches!(
        emd(&cost, &[f64::MAX, f64::MAX], &wb),
        Err(TransportError::MassOverflow { side: Side::Source })
    ));
    let nan_cost = CostMatrix::from_fn(2, 3, |i, j| if (i, j) == (1, 2) { f64::NAN } else { 1.0 });
    assert!(matches!(
        emd(&nan_cost, &[0.5, 0.5], &wb),
        Err(TransportError::InvalidCost { row: 1, col: 2, .. })
    ));
    let inf_cost = CostMatrix::from_fn(2, 3, |i, _| if i == 0 { f64::INFINITY } else { 1.0 });
    assert!(matches!(
        emd(&inf_cost, &[0.5, 0.5], &wb),
        Err(TransportError::InvalidCost { row: 0, col: 0, .. })
    ));
    let negative_cost = CostMatrix::from_fn(2, 3, |_, j| j as f64 - 1.0);
    assert!(matches!(
        emd(&negative_cost, &[0.5, 0.5], &wb),
        Err(TransportError::InvalidCost { row: 0, col: 0, value }) if value == -1.0
    ));
}

#[test]
fn error_messages_name_the_side_and_index() {
    let cost = CostMatrix::from_fn(2, 3, |i, j| (i + j) as f64);
    let message = emd(&cost, &[0.5, 0.5], &[0.6, -0.1, 0.5])
        .unwrap_err()
        .to_string();
    assert_eq!(message, "target weight at index 1 is negative (-0.1)");
    let message = emd(&cost, &[1.0], &[0.2, 0.3, 0.5])
        .unwrap_err()
        .to_string();
    assert_eq!(
        message,
        "source weights have 1 entries but the cost matrix has 2 rows"
    );
    let message = TransportError::NotConverged { limit: 7 }.to_string();
    assert_eq!(
        message,
        "transport solver did not converge within its limit of 7 iterations"
    );
}

#[test]
fn totals_within_tolerance_are_renormalised() {
    let cost = CostMatrix::from_fn(2, 2, |i, j| if i == j { 0.0 } else { 1.0 });
    let value = emd(&cost, &[0.5, 0.5 + 1e-12], &[0.25, 0.75]).unwrap();
    assert_abs_diff_eq!(value, 0.25, epsilon = 1e-11);
    // Both sides with the same total other than 1: the distance of the normalised weights.
    let value = emd(&cost, &[1.0, 1.0], &[0.5, 1.5]).unwrap();
    assert_abs_diff_eq!(value, 0.25, epsilon = 1e-12);
    let value = emd(&cost, &[1e-300, 1e-300], &[5e-301, 1.5e-300]).unwrap();
    assert_abs_diff_eq!(value, 0.25, epsilon = 1e-12);
}

#[test]
fn iteration_limit_gives_not_converged_never_a_value() {
    let mut r = rng(11);
    // General path (unequal weights and counts).
    let a = sphere_points(&mut r, 10, 30);
    let b = sphere_points(&mut r, 10, 50);
    let cost = CostMatrix::geodesic(&a, &b);
    let (wa, wb) = (dirichlet(&mut r, 30), dirichlet(&mut r, 50));
    let mut solver = TransportSolver::new().with_iteration_limit(1);
    assert_eq!(
        solver.emd(&cost, &wa, &wb),
        Err(TransportError::NotConverged { limit: 1 })
    );
    // Assignment path (equal weights).
    let square = CostMatrix::geodesic(&a, &sphere_points(&mut r, 10, 30));
    assert_eq!(
        solver.emd(&square, &uniform(30), &uniform(30)),
        Err(TransportError::NotConverged { limit: 1 })
    );
    // A failed solve leaves the solver usable, and a generous limit converges.
    let mut solver = solver.with_iteration_limit(100_000);
    assert_abs_diff_eq!(
        solver.emd(&cost, &wa, &wb).unwrap(),
        emd(&cost, &wa, &wb).unwrap(),
        epsilon = 1e-12
    );
}

// 2. Zero weights are the same as deleted points.

#[test]
fn zero_weights_equal_deleted_points() {
    let mut r = rng(12);
    let (n, m) = (40, 45);
    let a = sphere_points(&mut r, 12, n);
    let b = sphere_points(&mut r, 12, m);
    let cost = CostMatrix::geodesic(&a, &b);
    let mut wa = dirichlet(&mut r, n);
    let mut wb = dirichlet(&mut r, m);
    for k in [0, 3, 4, 17, 39] {
        wa[k] = 0.0;
    }
    for k in [1, 2, 29, 44] {
        wb[k] = 0.0;
    }
    for w in [&mut wa, &mut wb] {
        let total: f64 = w.iter().sum();
        w.iter_mut().for_each(|x| *x /= total);
    }
    let keep_a: Vec<usize> = (0..n).filter(|&k| wa[k] > 0.0).collect();
    let keep_b: Vec<usize> = (0..m).filter(|&k| wb[k] > 0.0).collect();
    let reduced = CostMatrix::from_fn(keep_a.len(), keep_b.len(), |i, j| {
        cost.get(keep_a[i], keep_b[j])
    });
    let ra: Vec<f64> = keep_a.iter().map(|&k| wa[k]).collect();
    let rb: Vec<f64> = keep_b.iter().map(|&k| wb[k]).collect();
    let full = emd(&cost, &wa, &wb).unwrap();
    assert_abs_diff_eq!(full, emd(&reduced, &ra, &rb).unwrap(), epsilon = 1e-12);

    // Equal weights on the remaining points take the assignment path in both forms.
    let k = keep_a.len();
    let ua: Vec<f64> = wa
        .iter()
        .map(|&w| if w > 0.0 { 1.0 / k as f64 } else { 0.0 })
        .collect();
    let ub: Vec<f64> = (0..m)
        .map(|j| if j < k { 1.0 / k as f64 } else { 0.0 })
        .collect();
    let square = CostMatrix::from_fn(k, k, |i, j| cost.get(keep_a[i], j));
    let full = emd(&cost, &ua, &ub).unwrap();
    let direct = emd(&square, &uniform(k), &uniform(k)).unwrap();
    assert_abs_diff_eq!(full, direct, epsilon = 1e-12);
}

// 3. Repeated solves (the solver does not warm-start; it reuses its workspace).

#[test]
fn repeated_solves_match_fresh_solves() {
    // The ToM-2 pattern: one cost matrix, target weights fixed and equal, source weights with
    // 20–60% of the entries zeroed and the rest renormalised.
    let mut r = rng(13);
    let n = 200;
    let model = sphere_points(&mut r, 20, n);
    let learner = sphere_points(&mut r, 20, n);
    let cost = CostMatrix::geodesic(&model, &learner);
    let target = uniform(n);
    let mut solver = TransportSolver::new();
    for round in 0..64 {
        let zero_share = 0.2 + 0.4 * (round as f64 / 63.0);
        let mut wa = if round % 8 == 7 {
            dirichlet(&mut r, n)
        } else {
            uniform(n)
        };
        for w in wa.iter_mut() {
            if r.random::<f64>() < zero_share {
                *w = 0.0;
            }
        }
        let total: f64 = wa.iter().sum();
        wa.iter_mut().for_each(|w| *w /= total);
        let reused = solver.emd(&cost, &wa, &target).unwrap();
        let fresh = emd(&cost, &wa, &target).unwrap();
        assert_abs_diff_eq!(reused, fresh, epsilon = 1e-12);
        // The same problem transposed is the same distance.
        let back = emd(&cost.transpose(), &target, &wa).unwrap();
        assert_abs_diff_eq!(back, fresh, epsilon = 1e-12);
    }
}

#[test]
fn solver_switches_cost_matrices_safely() {
    let mut r = rng(14);
    let mut solver = TransportSolver::new();
    for _ in 0..5 {
        let (n, m) = (r.random_range(5..40), r.random_range(5..40));
        let cost = CostMatrix::geodesic(&sphere_points(&mut r, 6, n), &sphere_points(&mut r, 6, m));
        let (wa, wb) = (dirichlet(&mut r, n), dirichlet(&mut r, m));
        let clone = cost.clone();
        let first = solver.emd(&cost, &wa, &wb).unwrap();
        let again = solver.emd(&clone, &wa, &wb).unwrap();
        assert_abs_diff_eq!(first, emd(&cost, &wa, &wb).unwrap(), epsilon = 1e-12);
        assert_abs_diff_eq!(again, first, epsilon = 1e-12);
    }
}

#[test]
fn rows_solved_in_place_give_the_copied_rows_bits() {
    // The ToM-2 pattern: candidates are rows of one cost matrix (repeats allowed), solved
    // with and without a bound, and with weights that take the copied path.
    let mut r = rng(15);
    let n = 120;
    let cost = CostMatrix::geodesic(&sphere_points(&mut r, 8, n), &sphere_points(&mut r, 8, n));
    let target = uniform(n);
    let mut solver = TransportSolver::new();
    for round in 0..24 {
        let rows: Vec<usize> = (0..n).map(|_| r.random_range(0..n)).collect();
        let wa = if round % 6 == 5 {
            dirichlet(&mut r, n)
        } else {
            uniform(n)
        };
        let copied = cost.select_rows(&rows);
        let exact = solver.emd(&copied, &wa, &target).unwrap();
        for bound in [f64::INFINITY, exact * 1.5, exact * 0.9] {
            let in_place = solver
                .emd_below_rows(&cost, &rows, &wa, &target, bound)
                .unwrap();
            let from_copy = solver.emd_below(&copied, &wa, &target, bound).unwrap();
            assert_eq!(in_place.map(f64::to_bits), from_copy.map(f64::to_bits));
        }
        assert_eq!(
            solver
                .emd_below_rows(&cost, &rows, &wa, &target, f64::INFINITY)
                .unwrap()
                .map(f64::to_bits),
            Some(exact.to_bits())
        );
    }
    // Bad weights get the same errors as the copied rows.
    let rows = [0, 1, 1];
    assert_eq!(
        solver.emd_below_rows(&cost, &rows, &[0.5, 0.5], &target, f64::INFINITY),
        solver.emd_below(
            &cost.select_rows(&rows),
            &[0.5, 0.5],
            &target,
            f64::INFINITY
        )
    );
}
