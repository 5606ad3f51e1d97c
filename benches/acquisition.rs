//! Benches of the belief-only acquisition rules on one belief (the learner 10 rounds into
//! a seeded EVR session), with the noiseless oracle and a β = 10 teacher with a tie band.
//!
//! `cargo bench --bench acquisition` (add a filter such as `d20` to run one group).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;
use tomteach::core::acquisition::{select, AcquisitionRule};
use tomteach::core::query::QuerySettings;
use tomteach::core::response::ResponseModel;
use tomteach::core::rng::rng_from_seed;
use tomteach::sim::{Condition, Response, Session, SessionConfig};

fn rules(c: &mut Criterion) {
    for (d, n) in [(20, 5000), (40, 10000)] {
        let mut s = Session::new(SessionConfig {
            d,
            particles: n,
            ..SessionConfig::paper(Condition::Evr)
        })
        .expect("valid settings");
        for _ in 0..10 {
            s.submit(Response::Simulated).expect("simulated round");
        }
        let belief = s.learner().clone();
        let settings = QuerySettings::default();
        let noisy = ResponseModel {
            rationality: Some(10.0),
            tie: 0.05,
        };
        let mut group = c.benchmark_group(format!("acquisition/d{d}-n{n}"));
        group.measurement_time(Duration::from_secs(3));
        group.sample_size(20);
        for rule in AcquisitionRule::ALL {
            for (label, response) in [
                ("noiseless", ResponseModel::NOISELESS),
                ("beta10-tie", noisy),
            ] {
                group.bench_function(format!("{rule}/{label}"), |b| {
                    let mut rng = rng_from_seed(7);
                    b.iter(|| {
                        black_box(select(rule, &belief, &response, &settings, &mut rng).unwrap())
                    })
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, rules);
criterion_main!(benches);
