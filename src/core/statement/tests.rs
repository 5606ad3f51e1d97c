//! Unit tests of the understanding statements.

use super::*;
use crate::core::belief::{Constraint, Rejuvenation};
use crate::core::reduction::model_error;
use crate::core::rng::rng_from_seed;
use crate::core::sphere::uniform_point;
use rand::RngExt;

/// A learner that absorbed `k` constraints toward a random target, and a stale model of
/// it that absorbed only every third one (the learner's prior, copied).
fn stale_pair(d: usize, n: usize, k: usize, seed: u64) -> (Belief, Belief) {
    let mut rng = rng_from_seed(1000 + seed);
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

fn settings(points: usize, set: CandidateSet) -> StatementSettings {
    StatementSettings {
        scoring_points: EmdPoints::Reduced(points),
        candidate_set: set,
        ..StatementSettings::default()
    }
}

/// A candidate and its exact conditioned EMD.
type Scored = (DVector<f64>, Option<f64>);

/// Every candidate's exact conditioned EMD, with no pruning: the baseline and the
/// values, in candidate order (`None` for a candidate that would empty the model).
fn brute_force(
    learner: &Belief,
    model: &Belief,
    settings: &StatementSettings,
    offset: f64,
    rng: &mut crate::core::rng::TeachRng,
) -> (f64, Vec<Scored>) {
    let m = reduce(model, settings.scoring_points, offset);
    let l = reduce(learner, settings.scoring_points, offset);
    let candidates = tom2_candidates(learner, &l.points, model, settings, rng);
    let mut solver = TransportSolver::new();
    let cost = CostMatrix::geodesic(&m.points, &l.points);
    let baseline = solver.emd(&cost, &m.weights, &l.weights).unwrap();
    let values = candidates
        .into_iter()
        .map(|(a, _)| {
            let kept: Vec<usize> = (0..m.points.ncols())
                .filter(|&j| m.points.column(j).dot(&a) >= 0.0 && m.weights[j] > 0.0)
                .collect();
            let value = conditioned_points(&kept, &m.weights, settings.scoring_points, offset).map(
                |(rows, w)| {
                    let sub = CostMatrix::geodesic(&m.points.select_columns(&rows), &l.points);
                    solver.emd(&sub, &w, &l.weights).unwrap()
                },
            );
            (a, value)
        })
        .collect();
    (baseline, values)
}

/// Pruning by the two lower bounds returns exactly the choice of scoring every candidate:
/// the lowest-index candidate within the decision tolerance of the minimum, or silence
/// exactly when no candidate is clearly below the baseline.
#[test]
fn pruned_selection_is_the_brute_force_argmin() {
    let (mut sent, mut silent) = (0, 0);
    for case in 0..120u64 {
        let d = [3, 5, 8][case as usize % 3];
        let set = CandidateSet::ALL[(case as usize / 3) % 3];
        let (learner, model) = stale_pair(d, 240, 4 + (case as usize % 7), case);
        let settings = settings(40, set);
        let offset = (case as f64 * 0.377).fract();
        let mut rng = rng_from_seed(case);
        let (baseline, values) = brute_force(&learner, &model, &settings, offset, &mut rng.clone());
        let best = values
            .iter()
            .filter_map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min);
        let choice = tom2_statement(
            &learner,
            &model,
            &settings,
            offset,
            &mut rng,
            &mut TransportSolver::new(),
        )
        .unwrap();
        // The rule of the module doc: send when the least value is clearly below the
        // baseline, the lowest-index candidate within the tolerance of it.
        let expected = (best < baseline - DECISION_TOLERANCE * baseline)
            .then(|| {
                values
                    .iter()
                    .find(|(_, v)| v.is_some_and(|v| v <= best + DECISION_TOLERANCE * best))
            })
            .flatten();
        match (choice, expected) {
            (Tom2Choice::Send(s), Some((a, v))) => {
                sent += 1;
                let (before, after) = s.scored.unwrap();
                assert_eq!(before, baseline, "case {case}");
                assert!(
                    after < baseline,
                    "case {case}: sent a statement that does not help"
                );
                assert!(
                    (after - best).abs() < 1e-12,
                    "case {case}: {after} vs brute force {best}"
                );
                // The direction sent is that candidate, with its exact value.
                assert_eq!(s.direction, *a, "case {case}");
                assert!((after - v.unwrap()).abs() < 1e-12, "case {case}");
            }
            (Tom2Choice::Silence { baseline: b }, None) => {
                silent += 1;
                assert_eq!(b, baseline);
            }
            (choice, expected) => panic!("case {case}: {choice:?}, expected {expected:?}"),
        }
    }
    assert!(
        sent >= 24,
        "only {sent} of 36 cases sent a statement ({silent} silent)"
    );
}

/// A model that absorbed every constraint the learner did and a few more (it is ahead of
/// the learner, so many statements cut none of it and tie the baseline exactly).
fn ahead_pair(d: usize, n: usize, k: usize, seed: u64) -> (Belief, Belief) {
    let mut rng = rng_from_seed(2000 + seed);
    let mut learner = Belief::uniform_prior(d, n, seed, Rejuvenation::default()).unwrap();
    let target = uniform_point(d, &mut rng);
    let mut toward = || {
        let a = uniform_point(d, &mut rng);
        Constraint::hard(if a.dot(&target) < 0.0 { -a } else { a }).unwrap()
    };
    for _ in 0..k {
        learner.absorb(&toward()).unwrap();
    }
    let mut model = learner.clone();
    for _ in 0..3 {
        model.absorb(&toward()).unwrap();
    }
    (learner, model)
}

/// Issue 25: the choice holds to the decision tolerance. With every solver result
/// multiplied by `1 ± 1e-12` (a sign per call), the same statement is sent, or none, in
/// every case, including those where candidates tie each other or the baseline exactly.
#[test]
fn perturbed_values_change_no_choice() {
    let mut ties = 0;
    for case in 0..60u64 {
        let d = [3, 5, 8][case as usize % 3];
        let set = CandidateSet::ALL[(case as usize / 3) % 3];
        let (learner, model) = if case % 2 == 0 {
            ahead_pair(d, 240, 3 + (case as usize % 5), case)
        } else {
            stale_pair(d, 240, 4 + (case as usize % 7), case)
        };
        let settings = settings(40, set);
        let offset = (case as f64 * 0.377).fract();
        let choose = |solver: &mut TransportSolver| match tom2_statement(
            &learner,
            &model,
            &settings,
            offset,
            &mut rng_from_seed(case),
            solver,
        )
        .unwrap()
        {
            Tom2Choice::Send(s) => Some(s.direction),
            Tom2Choice::Silence { .. } => None,
        };
        let plain = choose(&mut TransportSolver::new());
        let (_, values) = brute_force(
            &learner,
            &model,
            &settings,
            offset,
            &mut rng_from_seed(case),
        );
        let m = reduce(&model, settings.scoring_points, offset);
        let l = reduce(&learner, settings.scoring_points, offset);
        let baseline = TransportSolver::new()
            .emd(
                &CostMatrix::geodesic(&m.points, &l.points),
                &m.weights,
                &l.weights,
            )
            .unwrap();
        let exact: Vec<f64> = values.iter().filter_map(|(_, v)| *v).collect();
        ties += exact.iter().filter(|&&v| v == baseline).count();
        for stream in 0..4 {
            let mut solver = TransportSolver::new().with_perturbed_results(1e-12, stream);
            assert_eq!(choose(&mut solver), plain, "case {case} stream {stream}");
        }
    }
    assert!(
        ties >= 10,
        "only {ties} candidates tie their baseline exactly"
    );
}

/// A statement to a model that equals the learner can only make it worse: silence.
#[test]
fn an_exact_model_gets_silence() {
    for (seed, set) in [
        (1, CandidateSet::Tilted),
        (2, CandidateSet::Raw),
        (3, CandidateSet::Both),
    ] {
        let (learner, _) = stale_pair(6, 300, 9, seed);
        let model = learner.clone();
        let choice = tom2_statement(
            &learner,
            &model,
            &settings(60, set),
            0.3,
            &mut rng_from_seed(seed),
            &mut TransportSolver::new(),
        )
        .unwrap();
        assert_eq!(choice, Tom2Choice::Silence { baseline: 0.0 }, "{set}");
    }
}

/// Every candidate is oriented to be true of the learner: it cuts off at most
/// `max_learner_cut` of the learner's mass (reported exactly), and less than it keeps.
#[test]
fn every_candidate_is_true_of_the_learner() {
    for case in 0..12u64 {
        let (learner, model) = stale_pair(5, 300, 3 + case as usize, case);
        for set in CandidateSet::ALL {
            let mut s = settings(50, set);
            s.max_learner_cut = [0.0, 0.05, 0.1, 0.3][case as usize % 4];
            let l = reduce(&learner, s.scoring_points, 0.5);
            let candidates =
                tom2_candidates(&learner, &l.points, &model, &s, &mut rng_from_seed(case));
            assert!(!candidates.is_empty(), "case {case} {set}: no candidates");
            assert!(candidates.len() <= s.candidates);
            for (a, cut) in &candidates {
                assert!((a.norm() - 1.0).abs() < 1e-12);
                assert_eq!(*cut, learner.removed_mass(a), "case {case} {set}");
                assert!(*cut <= s.max_learner_cut, "case {case} {set}: cuts {cut}");
                assert!(*cut <= learner.removed_mass(&-a.clone()));
            }
        }
    }
}

/// A tilted statement keeps every point of the learner's reduction and touches it: the
/// tightest point lies on its boundary.
#[test]
fn a_tilted_statement_keeps_and_touches_the_learners_points() {
    let mut rng = rng_from_seed(77);
    let mut checked = 0;
    for case in 0..10u64 {
        let (learner, _) = stale_pair(6, 300, 6 + case as usize, case);
        let l = reduce(&learner, EmdPoints::Reduced(80), 0.25);
        let centre = normalize(learner.mean()).unwrap();
        for _ in 0..20 {
            let u = uniform_point(6, &mut rng);
            let Some(a) = tilted(&centre, &u, &l.points) else {
                continue;
            };
            checked += 1;
            assert!((a.norm() - 1.0).abs() < 1e-12);
            let lowest = l
                .points
                .column_iter()
                .map(|x| x.dot(&a))
                .fold(f64::INFINITY, f64::min);
            assert!(
                lowest >= -1e-12,
                "a point of the reduction is cut: {lowest}"
            );
            assert!(lowest < 1e-9, "not rotated until it touches: {lowest}");
            // It leans away from the −u side: a lies in the plane of û and the centre.
            let across = normalize(&u - &centre * u.dot(&centre)).unwrap();
            let residual = &a - &across * a.dot(&across) - &centre * a.dot(&centre);
            assert!(residual.norm() < 1e-12);
            assert!(a.dot(&across) > 0.0);
        }
    }
    assert!(checked >= 150, "only {checked} tilted statements");
}

/// The mean statement is `x̄/|x̄|`, reports the learner mass it cuts, and is withheld
/// when that exceeds the limit (a diffuse belief).
#[test]
fn the_mean_statement_is_the_mean_direction_when_true() {
    let prior = Belief::uniform_prior(5, 400, 3, Rejuvenation::default()).unwrap();
    let cut = prior.removed_mass(&normalize(prior.mean()).unwrap());
    assert!(cut > 0.3, "a uniform prior is diffuse ({cut})");
    assert_eq!(mean_statement(&prior, 0.1), None);
    let s = mean_statement(&prior, 0.49).expect("true within 49%");
    assert_eq!(s.direction, normalize(prior.mean()).unwrap());
    assert_eq!(s.learner_removed, cut);
    assert_eq!((s.kind, s.scored), (StatementKind::Mean, None));
    let (learner, _) = stale_pair(5, 400, 14, 5);
    let s = mean_statement(&learner, 0.1).expect("a concentrated belief can say it");
    assert!(s.learner_removed <= 0.1);
    assert_eq!(s.learner_removed, learner.removed_mass(&s.direction));
}

/// Points of a spherical cap around `axis` (d = 3) of angular radius `radius`, on a
/// deterministic golden-angle spiral.
fn cap(axis: [f64; 3], radius: f64, n: usize) -> Vec<DVector<f64>> {
    let z = DVector::from_row_slice(&axis).normalize();
    let helper = if z[0].abs() < 0.9 {
        DVector::from_row_slice(&[1.0, 0.0, 0.0])
    } else {
        DVector::from_row_slice(&[0.0, 1.0, 0.0])
    };
    let e1 = (&helper - &z * helper.dot(&z)).normalize();
    let e2 = z.cross(&e1);
    (0..n)
        .map(|k| {
            let theta = radius * ((k as f64 + 0.5) / n as f64).sqrt();
            let phi = k as f64 * 2.399_963_229_728_653;
            (&z * theta.cos() + (&e1 * phi.cos() + &e2 * phi.sin()) * theta.sin()).normalize()
        })
        .collect()
}

/// The paper's Fig. 3 (d = 3): a learner concentrated near `x*`, a stale model holding
/// the same points plus a lobe away from them. The mean statement removes almost none of
/// the model's mass; the ToM-2 statement cuts the stale lobe and lowers the model error
/// by at least 0.3 rad more than the mean statement does.
#[test]
fn fig3_tom2_cuts_the_stale_lobe_the_mean_statement_misses() {
    let pure = Rejuvenation {
        resample_below: 0.0,
        ..Rejuvenation::default()
    };
    let x_star = [0.0, 0.0, 1.0];
    let near = cap(x_star, 0.25, 150);
    let lobe_axis = [1.0f64.sin(), 0.0, 1.0f64.cos()]; // 1 rad from x*, toward +e1
    let lobe = cap(lobe_axis, 0.2, 150);
    let cols = |v: &[DVector<f64>]| DMatrix::from_columns(v);
    let learner = Belief::from_particles(cols(&near), vec![1.0; 150], 1, pure).unwrap();
    let all: Vec<DVector<f64>> = near.iter().chain(&lobe).cloned().collect();
    let model = Belief::from_particles(cols(&all), vec![1.0; 300], 2, pure).unwrap();

    let error = |m: &Belief| {
        model_error(
            m,
            &learner,
            EmdPoints::Reduced(150),
            0.5,
            &mut TransportSolver::new(),
        )
        .unwrap()
    };
    let before = error(&model);
    let after = |a: &DVector<f64>| {
        let mut m = model.clone();
        m.absorb(&Constraint::hard(a.clone()).unwrap()).unwrap();
        error(&m)
    };
    let lobe_cut = |a: &DVector<f64>| lobe.iter().filter(|x| x.dot(a) < 0.0).count();

    let mean = mean_statement(&learner, 0.1).expect("the learner is concentrated");
    let tom2 = match tom2_statement(
        &learner,
        &model,
        &settings(100, CandidateSet::Tilted),
        0.5,
        &mut rng_from_seed(3),
        &mut TransportSolver::new(),
    )
    .unwrap()
    {
        Tom2Choice::Send(s) => s,
        other => panic!("ToM-2 stayed silent: {other:?}"),
    };
    let (gain_mean, gain_tom2) = (
        before - after(&mean.direction),
        before - after(&tom2.direction),
    );
    assert!(before > 0.4, "the stale lobe costs {before:.3} rad");
    assert!(
        model.removed_mass(&mean.direction) < 0.01,
        "the mean statement cuts the model"
    );
    assert!(gain_mean.abs() < 0.01, "mean statement gain {gain_mean:.4}");
    assert!(
        lobe_cut(&tom2.direction) >= 145,
        "ToM-2 cuts {} of 150 lobe points",
        lobe_cut(&tom2.direction)
    );
    assert!(
        tom2.learner_removed <= 0.02,
        "ToM-2 cuts {:.3} of the learner",
        tom2.learner_removed
    );
    assert!(
        gain_tom2 > gain_mean + 0.3,
        "ToM-2 lowers the model error by {gain_tom2:.3}, the mean statement by {gain_mean:.3}"
    );
}

/// The dual bound never exceeds the exact EMD of a conditioned model, so pruning by it
/// cannot change the argmin.
#[test]
fn the_dual_bound_is_a_lower_bound() {
    let mut rng = rng_from_seed(4);
    let mut learner = Belief::uniform_prior(6, 400, 1, Rejuvenation::default()).unwrap();
    let model = learner.clone();
    let target = uniform_point(6, &mut rng);
    for _ in 0..8 {
        let a = uniform_point(6, &mut rng);
        let a = if a.dot(&target) < 0.0 { -a } else { a };
        learner.absorb(&Constraint::hard(a).unwrap()).unwrap();
    }
    let points = EmdPoints::Reduced(60);
    let (m, l) = (reduce(&model, points, 0.4), reduce(&learner, points, 0.4));
    let cost = CostMatrix::geodesic(&m.points, &l.points);
    let mut solver = TransportSolver::new();
    let solution = solver.solve(&cost, &m.weights, &l.weights).unwrap();
    let baseline = solution.value;
    let dual = DualBound::from_potentials(&cost, solution.column_potentials.as_deref(), &l.weights)
        .expect("an equal-weight solve leaves potentials");
    let all: Vec<usize> = (0..60).collect();
    assert!(
        (dual.bound(&all, &m.weights) - baseline).abs() < 1e-9,
        "tight at the baseline"
    );
    for _ in 0..30 {
        let kept: Vec<usize> = (0..60).filter(|_| rng.random::<f64>() < 0.6).collect();
        let Some((rows, w)) = conditioned_points(&kept, &m.weights, points, 0.4) else {
            continue;
        };
        let sub = CostMatrix::from_fn(rows.len(), cost.cols(), |i, j| cost.get(rows[i], j));
        let exact = solver.emd(&sub, &w, &l.weights).unwrap();
        assert!(
            dual.bound(&rows, &w) <= exact + 1e-12,
            "{} > {exact}",
            dual.bound(&rows, &w)
        );
    }
}
