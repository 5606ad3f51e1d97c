//! Benches of the engine's hot paths, grouped by (d, N): belief update, resample–move,
//! EVR and teacher selection, mean and ToM-2 statements, the reported model error, and one
//! whole round of each condition. States are taken 10 rounds into a seeded session. The
//! `scaling` group times one round from 1 000 to 50 000 particles and from 10 to 160
//! dimensions.
//!
//! `cargo bench --bench core` (add a filter such as `d20` or `scaling` to run one group).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use nalgebra::DVector;
use std::hint::black_box;
use std::time::Duration;
use tomteach::core::belief::{Belief, Constraint};
use tomteach::core::query::{select_evr, select_teacher, QuerySettings};
use tomteach::core::reduction::{model_error, EmdPoints};
use tomteach::core::rng::rng_from_seed;
use tomteach::core::sphere::uniform_point;
use tomteach::core::statement::{mean_statement, tom2_statement, StatementSettings};
use tomteach::core::transport::TransportSolver;
use tomteach::sim::{Condition, MetricScope, Response, Session, SessionConfig};

fn session_at(
    condition: Condition,
    d: usize,
    n: usize,
    rounds_played: usize,
    scope: MetricScope,
) -> Session {
    let config = SessionConfig {
        d,
        particles: n,
        metric_scope: scope,
        ..SessionConfig::paper(condition)
    };
    let mut s = Session::new(config).expect("valid settings");
    for _ in 0..rounds_played {
        s.submit(Response::Simulated).expect("simulated round");
    }
    s
}

fn oriented(target: &DVector<f64>, a: DVector<f64>) -> Constraint {
    let a = if a.dot(target) < 0.0 { -a } else { a };
    Constraint::hard(a).expect("unit direction")
}

fn bench_dimension(c: &mut Criterion, d: usize, n: usize) {
    let mut group = c.benchmark_group(format!("d{d}_n{n}"));
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));

    let tom2 = session_at(Condition::Tom2, d, n, 10, MetricScope::AllSeats);
    let learner: Belief = tom2.learner().clone();
    let model: Belief = tom2.seats()[1].model.clone().expect("teacher model");
    let target = tom2.target().clone();
    let mut rng = rng_from_seed(1);
    let query = QuerySettings::default();
    let statements = StatementSettings::default();

    let cut = oriented(&target, uniform_point(d, &mut rng));
    let mut no_resample = learner.clone();
    let mut pure = no_resample.rejuvenation();
    pure.resample_below = 0.0;
    no_resample = Belief::from_particles(
        no_resample.particles().clone(),
        no_resample.weights().to_vec(),
        no_resample.history_key(),
        pure,
    )
    .expect("valid belief");
    group.bench_function("belief_reweight", |b| {
        b.iter_batched(
            || no_resample.clone(),
            |mut bel| black_box(bel.absorb(&cut)),
            BatchSize::LargeInput,
        )
    });
    let mut always = learner.rejuvenation();
    always.resample_below = 1.0;
    let mut resampling = Belief::from_particles(
        learner.particles().clone(),
        learner.weights().to_vec(),
        learner.history_key(),
        always,
    )
    .expect("valid belief");
    // Rejuvenation checks every absorbed constraint: give it the learner's 10 rounds' worth.
    for c in learner.constraints() {
        resampling.absorb(c).expect("consistent");
    }
    group.bench_function("belief_resample_move", |b| {
        b.iter_batched(
            || resampling.clone(),
            |mut bel| black_box(bel.absorb(&cut)),
            BatchSize::LargeInput,
        )
    });
    group.bench_function("select_evr", |b| {
        b.iter(|| black_box(select_evr(&learner, &query, &mut rng)))
    });
    group.bench_function("select_teacher", |b| {
        b.iter(|| black_box(select_teacher(&model, &target, &query, &mut rng)))
    });
    group.bench_function("statement_mean", |b| {
        b.iter(|| black_box(mean_statement(&learner, statements.max_learner_cut)))
    });
    let mut solver = TransportSolver::new();
    group.bench_function("statement_tom2", |b| {
        b.iter(|| {
            black_box(tom2_statement(
                &learner,
                &model,
                &statements,
                0.3,
                &mut rng,
                &mut solver,
            ))
        })
    });
    for points in [200, 500, 1000] {
        group.bench_function(format!("model_error_{points}"), |b| {
            b.iter(|| {
                black_box(model_error(
                    &model,
                    &learner,
                    EmdPoints::Reduced(points),
                    0.3,
                    &mut solver,
                ))
            })
        });
    }
    // Round 11 starts a turn, so it includes the turn's statements. "all_seats" measures
    // every seat's model error (the console); "active_seat" only the teaching seat's (the
    // batch experiments).
    for (scope, label) in [
        (MetricScope::ActiveSeat, "active_seat"),
        (MetricScope::AllSeats, "all_seats"),
    ] {
        for condition in Condition::ALL {
            let s = session_at(condition, d, n, 10, scope);
            group.bench_function(format!("round_{condition}_{label}"), |b| {
                b.iter_batched(
                    || s.clone(),
                    |mut s| black_box(s.submit(Response::Simulated)),
                    BatchSize::LargeInput,
                )
            });
        }
    }
    group.finish();
}

/// How one round grows: a ToM-2 round of the active seat (the batch experiments' setting),
/// 10 rounds into a seeded session, at N = 1 000 … 50 000 particles (d = 20) and at
/// d = 10 … 160 (N = 250·d). `cargo bench --bench core -- scaling`.
fn scaling(c: &mut Criterion) {
    let mut group = c.benchmark_group("scaling");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    let sizes = [
        (20, 1_000),
        (20, 5_000),
        (20, 20_000),
        (20, 50_000),
        (10, 2_500),
        (40, 10_000),
        (80, 20_000),
        (160, 40_000),
    ];
    for (d, n) in sizes {
        let s = session_at(Condition::Tom2, d, n, 10, MetricScope::ActiveSeat);
        group.bench_function(format!("round_tom2_d{d}_n{n}"), |b| {
            b.iter_batched(
                || s.clone(),
                |mut s| black_box(s.submit(Response::Simulated)),
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

fn benches(c: &mut Criterion) {
    bench_dimension(c, 20, 5000);
    bench_dimension(c, 40, 10000);
    scaling(c);
}

criterion_group!(core, benches);
criterion_main!(core);
