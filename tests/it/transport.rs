//! Tests of the exact EMD solver in `tomteach::core::transport`: its identities and its
//! values against independent solvers (brute force, `lsap`, a linear program, the circle's
//! closed form). Its refusals, zero weights and reuse are in `tests/it/transport_solver.rs`.

use crate::util::sampling;

use std::f64::consts::PI;

use approx::assert_abs_diff_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use rand::rngs::ChaCha8Rng;
use rand::RngExt;
use rand_distr::StandardNormal;
use sampling::{dirichlet, rng, sphere_points, uniform};
use tomteach::core::transport::{emd, CostMatrix, TransportSolver};

/// Reference angle between two unit vectors, stable everywhere.
fn angle(x: &[f64], y: &[f64]) -> f64 {
    let minus: f64 = x.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum();
    let plus: f64 = x.iter().zip(y).map(|(a, b)| (a + b) * (a + b)).sum();
    2.0 * minus.sqrt().atan2(plus.sqrt())
}

fn circle_point(theta: f64) -> [f64; 2] {
    [theta.cos(), theta.sin()]
}

fn circle_points(angles: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(2, angles.len(), |r, c| circle_point(angles[c])[r])
}

/// Optimal assignment cost of a square cost matrix, by the independent `lsap` crate.
fn lsap_cost(cost: &CostMatrix) -> f64 {
    let (n, m) = (cost.rows(), cost.cols());
    let flat = cost.as_slice().to_vec();
    let (rows, cols) = lsap::solve(n, m, &flat, false).expect("lsap solves a square problem");
    rows.iter().zip(&cols).map(|(&i, &j)| cost.get(i, j)).sum()
}

/// Minimum over all permutations of Σ c_{i,π(i)} (n ≤ 7).
fn brute_force_assignment(cost: &CostMatrix) -> f64 {
    fn recurse(cost: &CostMatrix, row: usize, used: &mut [bool], partial: f64, best: &mut f64) {
        let n = cost.rows();
        if row == n {
            *best = best.min(partial);
            return;
        }
        for j in 0..n {
            if !used[j] {
                used[j] = true;
                recurse(cost, row + 1, used, partial + cost.get(row, j), best);
                used[j] = false;
            }
        }
    }
    let mut best = f64::INFINITY;
    recurse(cost, 0, &mut vec![false; cost.rows()], 0.0, &mut best);
    best
}

/// Columns of `points` repeated `counts[k]` times each.
fn replicate(points: &DMatrix<f64>, counts: &[usize]) -> DMatrix<f64> {
    let index: Vec<usize> = counts
        .iter()
        .enumerate()
        .flat_map(|(k, &c)| std::iter::repeat_n(k, c))
        .collect();
    DMatrix::from_fn(points.nrows(), index.len(), |r, c| points[(r, index[c])])
}

/// `parts` non-negative integers (at least `min` each) summing to `total`.
fn random_counts(rng: &mut ChaCha8Rng, parts: usize, total: usize, min: usize) -> Vec<usize> {
    let mut counts = vec![min; parts];
    for _ in 0..total - min * parts {
        counts[rng.random_range(0..parts)] += 1;
    }
    counts
}

// 1. A set against itself is exactly 0.

#[test]
fn self_distance_is_exactly_zero() {
    let mut r = rng(1);
    let base = sphere_points(&mut r, 20, 40);
    // Repeated points: every point appears one to three times.
    let counts: Vec<usize> = (0..40).map(|k| 1 + k % 3).collect();
    let points = replicate(&base, &counts);
    let n = points.ncols();
    let cost = CostMatrix::geodesic(&points, &points);
    for i in 0..n {
        assert_eq!(cost.get(i, i), 0.0);
    }
    let mut solver = TransportSolver::new();
    assert_eq!(solver.emd(&cost, &uniform(n), &uniform(n)), Ok(0.0));
    let w = dirichlet(&mut r, n);
    assert_eq!(solver.emd(&cost, &w, &w), Ok(0.0));
    assert_eq!(emd(&cost, &w, &w), Ok(0.0));
    // Weights with zeros, in a solver reused from the previous solves.
    let mut w = dirichlet(&mut r, n);
    for k in (0..n).step_by(4) {
        w[k] = 0.0;
    }
    assert_eq!(solver.emd(&cost, &w, &w), Ok(0.0));
}

#[test]
fn reduced_identical_beliefs_give_exactly_zero() {
    // Two beliefs reduced to the same n points of weight 1/n, repeated points included.
    let mut r = rng(2);
    let base = sphere_points(&mut r, 20, 120);
    let counts = random_counts(&mut r, 120, 200, 0);
    let points = replicate(&base, &counts);
    let cost = CostMatrix::geodesic(&points, &points);
    assert_eq!(emd(&cost, &uniform(200), &uniform(200)), Ok(0.0));
}

// 2. Two point masses.

#[test]
fn point_masses_give_the_geodesic_angle() {
    for theta in [1.234, 1e-7, 2e-3, PI / 2.0, PI - 1e-7, PI - 3e-3, 3.0] {
        let a = circle_points(&[0.3]);
        let b = circle_points(&[0.3 + theta]);
        let cost = CostMatrix::geodesic(&a, &b);
        let value = emd(&cost, &[1.0], &[1.0]).expect("solves");
        assert_abs_diff_eq!(value, theta, epsilon = 1e-12);
    }
    let mut r = rng(3);
    for _ in 0..20 {
        let a = sphere_points(&mut r, 20, 1);
        let b = sphere_points(&mut r, 20, 1);
        let cost = CostMatrix::geodesic(&a, &b);
        let expected = angle(a.as_slice(), b.as_slice());
        assert_abs_diff_eq!(
            emd(&cost, &[1.0], &[1.0]).unwrap(),
            expected,
            epsilon = 1e-12
        );
    }
}

#[test]
fn point_mass_against_a_set_is_the_mean_cost() {
    let mut r = rng(4);
    let a = sphere_points(&mut r, 5, 1);
    let b = sphere_points(&mut r, 5, 9);
    let wb = dirichlet(&mut r, 9);
    let cost = CostMatrix::geodesic(&a, &b);
    let expected: f64 = (0..9).map(|j| wb[j] * cost.get(0, j)).sum();
    assert_abs_diff_eq!(emd(&cost, &[1.0], &wb).unwrap(), expected, epsilon = 1e-12);
    let back = emd(&cost.transpose(), &wb, &[1.0]).unwrap();
    assert_abs_diff_eq!(back, expected, epsilon = 1e-12);
}

#[test]
fn geodesic_costs_match_the_reference_angle() {
    let mut r = rng(5);
    let a = sphere_points(&mut r, 20, 60);
    let mut b = sphere_points(&mut r, 20, 70);
    // Make some columns near-identical, identical and antipodal to columns of `a`.
    for k in 0..10 {
        let mut col = a.column(k).clone_owned();
        col[0] += 1e-9 * (k as f64 - 5.0);
        col.normalize_mut();
        b.set_column(k, &col);
    }
    b.set_column(10, &a.column(10));
    b.set_column(11, &(-a.column(11)));
    let cost = CostMatrix::geodesic(&a, &b);
    assert_eq!((cost.rows(), cost.cols()), (60, 70));
    for i in 0..60 {
        for j in 0..70 {
            let expected = angle(a.column(i).as_slice(), b.column(j).as_slice());
            assert_abs_diff_eq!(cost.get(i, j), expected, epsilon = 1e-12);
        }
    }
    assert_eq!(cost.get(10, 10), 0.0);
    assert_abs_diff_eq!(cost.get(11, 11), PI, epsilon = 1e-15);
}

// 3. Symmetry.

#[test]
fn emd_is_symmetric() {
    let mut r = rng(6);
    for (n, m) in [(15, 15), (20, 35), (40, 25)] {
        let a = sphere_points(&mut r, 8, n);
        let b = sphere_points(&mut r, 8, m);
        let (wa, wb) = (dirichlet(&mut r, n), dirichlet(&mut r, m));
        let cost = CostMatrix::geodesic(&a, &b);
        let ab = emd(&cost, &wa, &wb).unwrap();
        let ba = emd(&cost.transpose(), &wb, &wa).unwrap();
        assert_abs_diff_eq!(ab, ba, epsilon = 1e-12);
        let reverse = CostMatrix::geodesic(&b, &a);
        assert_abs_diff_eq!(ab, emd(&reverse, &wb, &wa).unwrap(), epsilon = 1e-12);
    }
}

// 4. Triangle inequality.

fn weighted_set(max_points: usize) -> impl Strategy<Value = (DMatrix<f64>, Vec<f64>)> {
    prop::collection::vec(
        (prop::array::uniform3(-1.0..1.0_f64), 0.0..1.0_f64),
        1..=max_points,
    )
    .prop_filter_map("points away from the origin, some mass", |items| {
        let norms: Vec<f64> = items
            .iter()
            .map(|(p, _)| p.iter().map(|x| x * x).sum::<f64>().sqrt())
            .collect();
        let total: f64 = items.iter().map(|(_, w)| w).sum();
        if norms.iter().any(|&n| n < 1e-3) || total < 1e-3 {
            return None;
        }
        let points = DMatrix::from_fn(3, items.len(), |r, c| items[c].0[r] / norms[c]);
        let weights = items.iter().map(|(_, w)| w / total).collect();
        Some((points, weights))
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn triangle_inequality(
        (a, wa) in weighted_set(7),
        (b, wb) in weighted_set(7),
        (c, wc) in weighted_set(7),
    ) {
        let ab = emd(&CostMatrix::geodesic(&a, &b), &wa, &wb).unwrap();
        let bc = emd(&CostMatrix::geodesic(&b, &c), &wb, &wc).unwrap();
        let ac = emd(&CostMatrix::geodesic(&a, &c), &wa, &wc).unwrap();
        prop_assert!(ac <= ab + bc + 1e-9, "{ac} > {ab} + {bc}");
        prop_assert!(ab >= 0.0 && bc >= 0.0 && ac >= 0.0);
    }
}

// 5. Brute force over permutations.

#[test]
fn equal_weights_match_brute_force_permutations() {
    let mut r = rng(7);
    for n in 1..=7 {
        for _ in 0..6 {
            let a = sphere_points(&mut r, 4, n);
            let b = sphere_points(&mut r, 4, n);
            let cost = CostMatrix::geodesic(&a, &b);
            let expected = brute_force_assignment(&cost) / n as f64;
            assert_abs_diff_eq!(
                emd(&cost, &uniform(n), &uniform(n)).unwrap(),
                expected,
                epsilon = 1e-12
            );
        }
    }
    // Costs with many ties (integers), where the assignment heuristics take equal-cost steps.
    for n in 2..=7 {
        let cost = CostMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 4) as f64);
        let expected = brute_force_assignment(&cost) / n as f64;
        assert_abs_diff_eq!(
            emd(&cost, &uniform(n), &uniform(n)).unwrap(),
            expected,
            epsilon = 1e-12
        );
    }
}

// 6. Against the independent lsap assignment solver.

#[test]
fn equal_weights_match_lsap_n200_d20() {
    let mut r = rng(8);
    for _ in 0..2 {
        let a = sphere_points(&mut r, 20, 200);
        let b = sphere_points(&mut r, 20, 200);
        let cost = CostMatrix::geodesic(&a, &b);
        let expected = lsap_cost(&cost) / 200.0;
        let value = emd(&cost, &uniform(200), &uniform(200)).unwrap();
        assert_abs_diff_eq!(value, expected, epsilon = 1e-9);
    }
}

#[test]
fn clustered_repeated_points_match_lsap() {
    // Like reduced beliefs: clustered points, repeated, both sides drawn from overlapping
    // pools (many zero-cost pairs and ties).
    let mut r = rng(15);
    let centre = sphere_points(&mut r, 20, 1);
    let mut pool = DMatrix::from_fn(20, 90, |k, _| {
        centre[k] + 0.3 * r.sample::<f64, _>(StandardNormal) / 20f64.sqrt()
    });
    for mut column in pool.column_iter_mut() {
        let norm = column.norm();
        column /= norm;
    }
    let n = 180;
    let a = replicate(
        &pool.columns(0, 60).clone_owned(),
        &random_counts(&mut r, 60, n, 1),
    );
    let b = replicate(
        &pool.columns(30, 60).clone_owned(),
        &random_counts(&mut r, 60, n, 1),
    );
    let mut solver = TransportSolver::new();
    for (x, y) in [(&a, &b), (&b, &a), (&a, &a)] {
        let cost = CostMatrix::geodesic(x, y);
        let expected = lsap_cost(&cost) / n as f64;
        let value = solver.emd(&cost, &uniform(n), &uniform(n)).unwrap();
        assert_abs_diff_eq!(value, expected, epsilon = 1e-12);
    }
    assert_eq!(
        solver.emd(&CostMatrix::geodesic(&a, &a), &uniform(n), &uniform(n)),
        Ok(0.0)
    );
}

// 7. A hand-computed weighted case.

#[test]
fn hand_computed_circle_case() {
    // Sources on the unit circle: 0.7 at 0°, 0.3 at 90°. Targets: 0.2 at 0°, 0.5 at 45°,
    // 0.3 at 120°. All points lie within an arc shorter than π, so the geodesic cost is the
    // difference of angles and the problem is one-dimensional: EMD = ∫ |F_a − F_b| dθ with
    // F_a − F_b = 0.5 on [0°, 45°), 0 on [45°, 90°) and 0.3 on [90°, 120°), i.e.
    // 0.5·π/4 + 0.3·π/6 = 7π/40. The optimal plan: 0° → 0° carries 0.2 (cost 0),
    // 0° → 45° carries 0.5 (0.5·π/4) and 90° → 120° carries 0.3 (0.3·π/6).
    let deg = PI / 180.0;
    let a = circle_points(&[0.0, 90.0 * deg]);
    let b = circle_points(&[0.0, 45.0 * deg, 120.0 * deg]);
    let cost = CostMatrix::geodesic(&a, &b);
    let value = emd(&cost, &[0.7, 0.3], &[0.2, 0.5, 0.3]).unwrap();
    assert_abs_diff_eq!(value, 7.0 * PI / 40.0, epsilon = 1e-12);
    // The same with an explicit cost matrix in degrees.
    let angles_a = [0.0_f64, 90.0];
    let angles_b = [0.0, 45.0, 120.0];
    let degrees = CostMatrix::from_fn(2, 3, |i, j| (angles_a[i] - angles_b[j]).abs());
    let value = emd(&degrees, &[0.7, 0.3], &[0.2, 0.5, 0.3]).unwrap();
    assert_abs_diff_eq!(value, 31.5, epsilon = 1e-9);
}

// 8. Unequal counts and weights against an expanded assignment problem.

#[test]
fn unequal_counts_match_expanded_assignment() {
    // Weights that are multiples of 1/L: replicating every point k times turns the weighted
    // problem into an L×L assignment problem with the same optimum (times L).
    let mut r = rng(9);
    let total = 120;
    for (n, m, d) in [(30, 50, 20), (6, 4, 3), (17, 23, 5)] {
        let a = sphere_points(&mut r, d, n);
        let b = sphere_points(&mut r, d, m);
        let ca = random_counts(&mut r, n, total, 1);
        let cb = random_counts(&mut r, m, total, 0);
        let wa: Vec<f64> = ca.iter().map(|&k| k as f64 / total as f64).collect();
        let wb: Vec<f64> = cb.iter().map(|&k| k as f64 / total as f64).collect();
        let value = emd(&CostMatrix::geodesic(&a, &b), &wa, &wb).unwrap();
        let expanded = CostMatrix::geodesic(&replicate(&a, &ca), &replicate(&b, &cb));
        let expected = lsap_cost(&expanded) / total as f64;
        assert_abs_diff_eq!(value, expected, epsilon = 1e-9);
    }
}

#[test]
fn uniform_sides_of_different_sizes_match_expanded_assignment() {
    // n points of weight 1/n against m of weight 1/m: replicate by m/g and n/g.
    let mut r = rng(10);
    for (n, m) in [(3, 5), (12, 20), (40, 25)] {
        let a = sphere_points(&mut r, 6, n);
        let b = sphere_points(&mut r, 6, m);
        let value = emd(&CostMatrix::geodesic(&a, &b), &uniform(n), &uniform(m)).unwrap();
        let g = (1..=n.min(m))
            .rev()
            .find(|g| n % g == 0 && m % g == 0)
            .unwrap();
        let expanded = CostMatrix::geodesic(
            &replicate(&a, &vec![m / g; n]),
            &replicate(&b, &vec![n / g; m]),
        );
        let expected = lsap_cost(&expanded) / (n * m / g) as f64;
        assert_abs_diff_eq!(value, expected, epsilon = 1e-9);
    }
}

// 9. Irrational (Dirichlet) weights against independent exact methods.

/// The transportation LP `min Σ c_ij x_ij` s.t. `Σ_j x_ij = a_i`, `Σ_i x_ij = b_j`,
/// `x ≥ 0`, solved by a dense two-phase simplex with Bland's rule (which cannot cycle).
/// The last column constraint is implied by the others and dropped.
fn transport_lp(cost: &CostMatrix, a: &[f64], b: &[f64]) -> f64 {
    let (n, m) = (a.len(), b.len());
    let vars = n * m;
    let rows = n + m - 1;
    let width = vars + rows + 1; // x, artificials, right-hand side
    let mut t = vec![vec![0.0; width]; rows];
    for i in 0..n {
        for j in 0..m {
            t[i][i * m + j] = 1.0;
            if j < m - 1 {
                t[n + j][i * m + j] = 1.0;
            }
        }
    }
    for (r, row) in t.iter_mut().enumerate() {
        row[vars + r] = 1.0;
        row[width - 1] = if r < n { a[r] } else { b[r - n] };
    }
    let mut basis: Vec<usize> = (vars..vars + rows).collect();
    let pivot = |t: &mut Vec<Vec<f64>>, basis: &mut Vec<usize>, r: usize, c: usize| {
        let p = t[r][c];
        for v in t[r].iter_mut() {
            *v /= p;
        }
        for k in 0..t.len() {
            if k != r && t[k][c] != 0.0 {
                let f = t[k][c];
                for col in 0..t[k].len() {
                    t[k][col] -= f * t[r][col];
                }
            }
        }
        basis[r] = c;
    };
    // Minimises Σ costs[basis] over the allowed columns.
    let run = |t: &mut Vec<Vec<f64>>, basis: &mut Vec<usize>, costs: &[f64], allowed: usize| {
        for _ in 0..100_000 {
            let reduced = |c: usize, t: &Vec<Vec<f64>>, basis: &Vec<usize>| {
                costs[c] - (0..t.len()).map(|r| costs[basis[r]] * t[r][c]).sum::<f64>()
            };
            let Some(enter) =
                (0..allowed).find(|&c| !basis.contains(&c) && reduced(c, t, basis) < -1e-12)
            else {
                return;
            };
            let mut leave: Option<(f64, usize, usize)> = None;
            for r in 0..t.len() {
                if t[r][enter] > 1e-12 {
                    let ratio = t[r][width - 1] / t[r][enter];
                    let better = match leave {
                        None => true,
                        Some((best, _, idx)) => {
                            ratio < best - 1e-15 || (ratio <= best + 1e-15 && basis[r] < idx)
                        }
                    };
                    if better {
                        leave = Some((ratio, r, basis[r]));
                    }
                }
            }
            let (_, r, _) = leave.expect("the transportation LP is bounded");
            pivot(t, basis, r, enter);
        }
        panic!("simplex did not terminate");
    };
    // Phase 1: drive the artificials out.
    let mut phase1 = vec![0.0; vars + rows];
    phase1[vars..].iter_mut().for_each(|c| *c = 1.0);
    run(&mut t, &mut basis, &phase1, vars + rows);
    let infeasibility: f64 = (0..rows)
        .filter(|&r| basis[r] >= vars)
        .map(|r| t[r][width - 1])
        .sum();
    assert!(infeasibility < 1e-12, "phase 1 left {infeasibility}");
    for r in 0..rows {
        if basis[r] >= vars {
            let c = (0..vars)
                .find(|&c| t[r][c].abs() > 1e-9 && !basis.contains(&c))
                .expect("the constraints are independent");
            pivot(&mut t, &mut basis, r, c);
        }
    }
    // Phase 2 over the transport variables.
    let mut costs = vec![0.0; vars + rows];
    for i in 0..n {
        for j in 0..m {
            costs[i * m + j] = cost.get(i, j);
        }
    }
    run(&mut t, &mut basis, &costs, vars);
    (0..rows).map(|r| costs[basis[r]] * t[r][width - 1]).sum()
}

#[test]
fn dirichlet_weights_match_a_linear_program() {
    let mut r = rng(120);
    for case in 0..40 {
        let d = [3, 20][case % 2];
        let (n, m) = (2 + case % 6, 2 + (case * 5) % 7);
        let (x, y) = (sphere_points(&mut r, d, n), sphere_points(&mut r, d, m));
        let (wa, wb) = (dirichlet(&mut r, n), dirichlet(&mut r, m));
        let cost = CostMatrix::geodesic(&x, &y);
        let lp = transport_lp(&cost, &wa, &wb);
        let got = emd(&cost, &wa, &wb).unwrap();
        assert!(
            (got - lp).abs() < 1e-9,
            "case {case} ({n}×{m}, d = {d}): solver {got}, LP {lp}"
        );
    }
}

/// The exact EMD on the circle with geodesic cost (Rabin, Delon & Gousseau 2011): with
/// `D(θ) = F(θ) − G(θ)` the difference of the two CDFs from angle 0,
/// `W = min_α ∫ |D(θ) − α| dθ`, attained at a weighted median of `D`.
fn circle_emd(ta: &[f64], wa: &[f64], tb: &[f64], wb: &[f64]) -> f64 {
    let mut events: Vec<(f64, f64)> = ta.iter().zip(wa).map(|(t, w)| (*t, *w)).collect();
    events.extend(tb.iter().zip(wb).map(|(t, w)| (*t, -*w)));
    events.sort_by(|p, q| p.0.total_cmp(&q.0));
    // Pieces (length, D) between consecutive angles, wrapping round from the last to 2π.
    let mut pieces = Vec::new();
    let mut level = 0.0;
    for k in 0..events.len() {
        level += events[k].1;
        let next = if k + 1 < events.len() {
            events[k + 1].0
        } else {
            events[0].0 + 2.0 * PI
        };
        pieces.push((next - events[k].0, level));
    }
    let mut sorted = pieces.clone();
    sorted.sort_by(|p, q| p.1.total_cmp(&q.1));
    let total: f64 = sorted.iter().map(|p| p.0).sum();
    let mut acc = 0.0;
    let mut alpha = sorted[0].1;
    for p in &sorted {
        acc += p.0;
        alpha = p.1;
        if acc >= total / 2.0 {
            break;
        }
    }
    pieces
        .iter()
        .map(|(len, dd)| len * (dd - alpha).abs())
        .sum()
}

#[test]
fn dirichlet_weights_on_the_circle_match_the_closed_form() {
    let mut r = rng(121);
    for case in 0..20 {
        let (n, m) = (10 + 3 * case, 40 - case);
        let ta: Vec<f64> = (0..n).map(|_| r.random::<f64>() * 2.0 * PI).collect();
        let tb: Vec<f64> = (0..m)
            .map(|_| (r.random::<f64>() * 1.5 + case as f64 * 0.1) % (2.0 * PI))
            .collect();
        let (wa, wb) = (dirichlet(&mut r, n), dirichlet(&mut r, m));
        let cost = CostMatrix::geodesic(&circle_points(&ta), &circle_points(&tb));
        let exact = circle_emd(&ta, &wa, &tb, &wb);
        let got = emd(&cost, &wa, &wb).unwrap();
        assert!(
            (got - exact).abs() < 1e-9,
            "case {case} ({n}×{m}): solver {got}, closed form {exact}"
        );
    }
}
