//! Benchmarks of the exact EMD solver: geodesic cost matrices, equal-weight (assignment)
//! and unequal-weight solves, the ToM-2 pattern of 64 solves on one matrix, and the
//! equal-weight solves of seeded sessions.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use nalgebra::DMatrix;
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use rand_distr::{Exp1, StandardNormal};
use tomteach::core::reduction::{reduce, EmdPoints};
use tomteach::core::transport::{emd, emd_geodesic, CostMatrix, TransportSolver};
use tomteach::sim::{Condition, MetricScope, Response, Session, SessionConfig};

const DIM: usize = 20;

fn sphere_points(rng: &mut ChaCha8Rng, d: usize, n: usize) -> DMatrix<f64> {
    let mut points = DMatrix::from_fn(d, n, |_, _| rng.sample::<f64, _>(StandardNormal));
    for mut column in points.column_iter_mut() {
        let norm = column.norm();
        column /= norm;
    }
    points
}

fn dirichlet(rng: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let raw: Vec<f64> = (0..n).map(|_| rng.sample::<f64, _>(Exp1)).collect();
    let total: f64 = raw.iter().sum();
    raw.iter().map(|w| w / total).collect()
}

fn uniform(n: usize) -> Vec<f64> {
    vec![1.0 / n as f64; n]
}

fn geodesic(c: &mut Criterion) {
    let mut group = c.benchmark_group("geodesic_cost_d20");
    for n in [200, 500, 1000] {
        let mut rng = ChaCha8Rng::seed_from_u64(n as u64);
        let a = sphere_points(&mut rng, DIM, n);
        let b = sphere_points(&mut rng, DIM, n);
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
            bench.iter(|| CostMatrix::geodesic(black_box(&a), black_box(&b)))
        });
    }
    group.finish();
}

fn solves(c: &mut Criterion) {
    for (name, equal) in [("emd_equal_weights", true), ("emd_unequal_weights", false)] {
        let mut group = c.benchmark_group(name);
        group
            .sample_size(20)
            .measurement_time(Duration::from_secs(8));
        for n in [200, 500, 1000] {
            let mut rng = ChaCha8Rng::seed_from_u64(1000 + n as u64);
            let cost = CostMatrix::geodesic(
                &sphere_points(&mut rng, DIM, n),
                &sphere_points(&mut rng, DIM, n),
            );
            let (wa, wb) = if equal {
                (uniform(n), uniform(n))
            } else {
                (dirichlet(&mut rng, n), dirichlet(&mut rng, n))
            };
            // A fresh solver per call: no warm start.
            group.bench_with_input(BenchmarkId::from_parameter(n), &n, |bench, _| {
                bench.iter(|| emd(black_box(&cost), &wa, &wb).expect("converges"))
            });
        }
        group.finish();
    }
}

/// The ToM-2 scoring pattern: 64 solves on one 200×200 cost matrix, target weights equal,
/// source weights with 20–60% of the entries zeroed and the rest renormalised.
fn tom2(c: &mut Criterion) {
    let n = 200;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let cost = CostMatrix::geodesic(
        &sphere_points(&mut rng, DIM, n),
        &sphere_points(&mut rng, DIM, n),
    );
    let target = uniform(n);
    let sources: Vec<Vec<f64>> = (0..64)
        .map(|k| {
            let share = 0.2 + 0.4 * k as f64 / 63.0;
            let mut w: Vec<f64> = (0..n)
                .map(|_| {
                    if rng.random::<f64>() < share {
                        0.0
                    } else {
                        1.0
                    }
                })
                .collect();
            let total: f64 = w.iter().sum();
            w.iter_mut().for_each(|x| *x /= total);
            w
        })
        .collect();
    let mut group = c.benchmark_group("tom2_64_solves_200");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(8));
    group.bench_function("reused_solver", |bench| {
        bench.iter(|| {
            let mut solver = TransportSolver::new();
            sources
                .iter()
                .map(|w| solver.emd(&cost, w, &target).expect("converges"))
                .sum::<f64>()
        })
    });
    group.bench_function("fresh_solver", |bench| {
        bench.iter(|| {
            sources
                .iter()
                .map(|w| emd(&cost, w, &target).expect("converges"))
                .sum::<f64>()
        })
    });
    group.finish();
}

/// Reduced beliefs from seeded sessions (d = 20, N = 5000, 500 points): the model of the
/// second seat against the learner (`*-model`) and two reductions of one learner belief
/// (`*-floor`), at a few rounds of the ToM-2 and uninformed conditions.
fn session_problems() -> Vec<(String, DMatrix<f64>, DMatrix<f64>)> {
    let mut out = Vec::new();
    for (condition, rounds) in [
        (Condition::Tom2, 10),
        (Condition::Tom2, 30),
        (Condition::Uninformed, 20),
    ] {
        let config = SessionConfig {
            metric_scope: MetricScope::ActiveSeat,
            ..SessionConfig::paper(condition)
        };
        let mut session = Session::new(config).expect("valid settings");
        for _ in 0..rounds {
            session
                .submit(Response::Simulated)
                .expect("simulated round");
        }
        let learner = session.learner();
        let model = session.seats()[1].model.as_ref().expect("teacher model");
        let points = EmdPoints::Reduced(500);
        out.push((
            format!("{condition}-r{rounds}-model"),
            reduce(model, points, 0.3).points,
            reduce(learner, points, 0.3).points,
        ));
        out.push((
            format!("{condition}-r{rounds}-floor"),
            reduce(learner, points, 0.3).points,
            reduce(learner, points, 0.8).points,
        ));
    }
    out
}

/// Equal-weight solves of reduced beliefs from real sessions; the cost matrix and the solve
/// are measured separately.
fn sessions(c: &mut Criterion) {
    let mut cost_group = c.benchmark_group("session_cost");
    let mut problems = Vec::new();
    for (name, a, b) in session_problems() {
        cost_group.bench_function(&name, |bench| {
            bench.iter(|| CostMatrix::geodesic(black_box(&a), black_box(&b)))
        });
        let weights = (uniform(a.ncols()), uniform(b.ncols()));
        problems.push((name, CostMatrix::geodesic(&a, &b), weights));
    }
    cost_group.finish();
    let mut solve_group = c.benchmark_group("session_solve");
    solve_group
        .sample_size(30)
        .measurement_time(Duration::from_secs(5));
    for (name, cost, (wa, wb)) in &problems {
        solve_group.bench_function(name, |bench| {
            bench.iter(|| emd(black_box(cost), wa, wb).expect("converges"))
        });
    }
    solve_group.finish();
}

/// The exact EMD between two full beliefs of a seeded session at the paper's settings
/// (ToM-2, d = 20, N = 5000, all 40 rounds played): the first seat's model against the
/// learner, every positive-weight particle of each (about 5000 × 3500), by the network
/// simplex with geodesic costs (`emd_geodesic`, what `inspect --emd-points full` runs).
fn full_belief(c: &mut Criterion) {
    let mut session = Session::new(SessionConfig::paper(Condition::Tom2)).expect("valid settings");
    while !session.is_finished() {
        session
            .submit(Response::Simulated)
            .expect("simulated round");
    }
    let model = session.seats()[0].model.as_ref().expect("teacher model");
    let a = reduce(model, EmdPoints::Full, 0.0);
    let b = reduce(session.learner(), EmdPoints::Full, 0.0);
    let name = format!("d20_{}x{}", a.weights.len(), b.weights.len());
    let mut group = c.benchmark_group("full_belief_emd");
    group.sample_size(10);
    group.bench_function(&name, |bench| {
        bench.iter(|| {
            emd_geodesic(&a.points, &a.weights, &b.points, &b.weights, &mut |_| {})
                .expect("converges")
        })
    });
    group.finish();
}

criterion_group!(benches, geodesic, solves, tom2, sessions, full_belief);
criterion_main!(benches);
