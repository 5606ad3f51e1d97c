//! ToM-2 scoring (eq. 6) against the straightforward path: every candidate conditioned and
//! solved on its rows of the shared cost matrix, no bounds, no skips. The selection must give
//! the same statement and the same numbers, bit for bit.

use nalgebra::DMatrix;
use nalgebra::DVector;
use rand::RngExt;
use tomteach::core::belief::{Belief, Constraint, Rejuvenation};
use tomteach::core::reduction::{model_error, reduce, EmdPoints};
use tomteach::core::rng::rng_from_seed;
use tomteach::core::sphere::uniform_point;
use tomteach::core::statement::{
    tom2_candidates, tom2_statement, CandidateSet, StatementKind, StatementSettings, Tom2Choice,
    UnderstandingStatement,
};
use tomteach::core::transport::{CostMatrix, DualBound, TransportSolver};

/// A learner that absorbed `k` constraints toward a random target, and a stale model of it
/// that absorbed only every third one.
fn stale_pair(d: usize, n: usize, k: usize, seed: u64) -> (Belief, Belief) {
    let mut rng = rng_from_seed(7000 + seed);
    let mut learner = Belief::uniform_prior(d, n, seed, Rejuvenation::default()).unwrap();
    let mut model = learner.clone();
    let target = uniform_point(d, &mut rng);
    for i in 0..k {
        let a = uniform_point(d, &mut rng);
        let a = if a.dot(&target) < 0.0 { -a } else { a };
        let c = Constraint::hard(a).unwrap();
        learner.absorb(&c).unwrap();
        if i % 3 == 0 {
            model.absorb(&c).unwrap();
        }
    }
    (learner, model)
}

/// The model's reduced points kept by `a·m ≥ 0`, resampled systematically with `offset` back
/// to `n` equal-weight rows (the statement module's conditioning, written out again).
fn conditioned_rows(points: &DMatrix<f64>, a: &DVector<f64>, offset: f64) -> Vec<usize> {
    let n = points.ncols();
    let kept: Vec<usize> = (0..n).filter(|&j| points.column(j).dot(a) >= 0.0).collect();
    let k = kept.len();
    (0..n)
        .filter(|_| k > 0)
        .map(|j| kept[(((j as f64 + offset) * k as f64 / n as f64) as usize).min(k - 1)])
        .collect()
}

/// The value sent is bit for bit the least of every candidate's value, the direction the
/// first candidate with that value (candidates with equal bounds keep their order), and
/// silence comes exactly when no candidate beats the baseline.
#[test]
fn the_pruned_selection_is_the_straightforward_one_bit_for_bit() {
    let pools = [1, 4].map(|threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
    });
    let mut sent = 0;
    for case in 0..90u64 {
        let c = case as usize;
        let d = [3, 6, 12][c % 3];
        let (learner, model) = stale_pair(d, 300, 3 + c % 11, case);
        let settings = StatementSettings {
            scoring_points: EmdPoints::Reduced([30, 60, 100][(c / 3) % 3]),
            candidate_set: CandidateSet::ALL[(c / 9) % 3],
            ..StatementSettings::default()
        };
        let offset = (case as f64 * 0.613).fract();
        let rng = rng_from_seed(case);
        let m = reduce(&model, settings.scoring_points, offset);
        let l = reduce(&learner, settings.scoring_points, offset);
        let candidates = tom2_candidates(&learner, &l.points, &model, &settings, &mut rng.clone());
        let cost = CostMatrix::geodesic(&m.points, &l.points);
        let mut solver = TransportSolver::new();
        let baseline = solver.emd(&cost, &m.weights, &l.weights).unwrap();
        let values: Vec<Option<f64>> = candidates
            .iter()
            .map(|(a, _)| {
                let rows = conditioned_rows(&m.points, a, offset);
                let w = vec![1.0 / rows.len().max(1) as f64; rows.len()];
                (!rows.is_empty()).then(|| {
                    solver
                        .emd(&cost.select_rows(&rows), &w, &l.weights)
                        .unwrap()
                })
            })
            .collect();
        let best = values
            .iter()
            .flatten()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let expected = if best < baseline {
            sent += 1;
            let first = values.iter().position(|v| *v == Some(best)).unwrap();
            Tom2Choice::Send(UnderstandingStatement {
                kind: StatementKind::Tom2,
                direction: candidates[first].0.clone(),
                learner_removed: candidates[first].1,
                scored: Some((baseline, best)),
            })
        } else {
            Tom2Choice::Silence { baseline }
        };
        // The candidates are scored on every thread of the pool at once: the same on one
        // thread as on four.
        for pool in &pools {
            let choice = pool.install(|| {
                tom2_statement(
                    &learner,
                    &model,
                    &settings,
                    offset,
                    &mut rng.clone(),
                    &mut TransportSolver::new(),
                )
            });
            let threads = pool.current_num_threads();
            assert_eq!(choice.unwrap(), expected, "case {case}, {threads} threads");
        }
    }
    assert!(sent >= 30, "only {sent} of 90 cases sent a statement");
}

/// On random sub-selections (with repeats) of the rows of a geodesic matrix, the refined
/// bound lies between the plain bound and the exact EMD, and does not fall with rounds.
#[test]
fn the_refined_bound_is_a_tighter_lower_bound() {
    let mut rng = rng_from_seed(8);
    let mut tighter = 0;
    for case in 0..20 {
        let (d, n) = (3 + case % 4, 30 + case);
        let cols = |rng: &mut _| {
            DMatrix::from_columns(&(0..n).map(|_| uniform_point(d, rng)).collect::<Vec<_>>())
        };
        let (a, b) = (cols(&mut rng), cols(&mut rng));
        let cost = CostMatrix::geodesic(&a, &b);
        let w = vec![1.0 / n as f64; n];
        let mut solver = TransportSolver::new();
        let solution = solver.solve(&cost, &w, &w).unwrap();
        let dual =
            DualBound::from_potentials(&cost, solution.column_potentials.as_deref(), &w).unwrap();
        let kept: Vec<usize> = (0..n).filter(|_| rng.random::<f64>() < 0.5).collect();
        if kept.is_empty() {
            continue;
        }
        let rows: Vec<usize> = (0..n).map(|j| kept[j * kept.len() / n]).collect();
        let exact = solver.emd(&cost.select_rows(&rows), &w, &w).unwrap();
        let plain = dual.bound(&rows, &w);
        let mut last = plain;
        for rounds in 1..4 {
            let refined = dual.refined(&cost, &rows, &w, rounds);
            assert!(refined >= last, "case {case}: {refined} < {last}");
            assert!(refined <= exact + 1e-12, "case {case}: {refined} > {exact}");
            last = refined;
        }
        tighter += usize::from(last > plain + 1e-9);
    }
    assert!(tighter >= 15, "refinement tightened only {tighter} of 20");
}

/// §3.3: a statement is a constraint the teacher applies to its model of the learner, so one
/// worth sending changes that model. On stale models, every ToM-2 statement sent (eq. 6)
/// cuts model mass (`V(a) > 0` on the model: a cut that kept all of it could not lower the
/// scored error it was chosen for), absorbing it moves the model's mean, and the model's
/// error at the scoring resolution falls below the baseline it was scored against. (The mean
/// statement, eq. 5, may cut nothing of a stale model: the paper's Fig. 3 case.)
#[test]
fn a_sent_tom2_statement_cuts_and_changes_the_model_it_is_sent_to() {
    let mut sent = 0;
    for case in 0..24u64 {
        let d = [3, 6, 12][case as usize % 3];
        let (learner, model) = stale_pair(d, 300, 6 + case as usize % 7, case);
        let settings = StatementSettings::default();
        let offset = (case as f64 * 0.377).fract();
        let mut solver = TransportSolver::new();
        let choice = tom2_statement(
            &learner,
            &model,
            &settings,
            offset,
            &mut rng_from_seed(case),
            &mut solver,
        )
        .unwrap();
        let Tom2Choice::Send(s) = choice else {
            continue;
        };
        sent += 1;
        let (baseline, _) = s.scored.unwrap();
        let cut = model.removed_mass(&s.direction);
        assert!(cut > 0.0, "case {case}: the statement cuts no model mass");
        let mut told = model.clone();
        told.absorb(&Constraint::hard(s.direction.clone()).unwrap())
            .unwrap();
        let moved = (told.mean() - model.mean()).norm();
        assert!(moved > 1e-6, "case {case}: the model's mean moved {moved}");
        let after = model_error(
            &told,
            &learner,
            settings.scoring_points,
            offset,
            &mut solver,
        )
        .unwrap();
        assert!(
            after < baseline,
            "case {case}: model error {after} after the statement, {baseline} before"
        );
    }
    assert!(sent >= 16, "only {sent} of 24 cases sent a statement");
}
