//! Host latency: with 8 clients attached in this process, the time from a state change
//! on the host (a seat switched by the experimenter, which changes every seat's view) to
//! every client having received its new screen and redrawn it (80×24, the console's
//! panes). The target is 50 ms on a 2-core machine. Prints the median and the 99th
//! percentile over the samples besides criterion's estimate.

use std::sync::mpsc::channel;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use ratatui::backend::TestBackend;
use ratatui::Terminal;

use tomteach::core::reduction::EmdPoints;
use tomteach::live::access::Access;
use tomteach::live::host::{Host, HostOptions};
use tomteach::live::socket::Listening;
use tomteach::live::worker::{LiveSession, Worker};
use tomteach::sim::session::{SeatKind, Session, SessionView, Shown};
use tomteach::sim::Condition;
use tomteach::tui::app::AppOptions;
use tomteach::tui::args::{parse_seats, SessionArgs};
use tomteach::tui::join::Joined;
use tomteach::tui::view;

const CLIENTS: usize = 8;

fn host_latency(c: &mut Criterion) {
    let seats: Vec<String> = (1..=CLIENTS).map(|i| format!("human:P{i}")).collect();
    let args = SessionArgs {
        seats: Some(parse_seats(&format!("{},sim", seats.join(","))).unwrap()),
        condition: Some(Condition::Tom2),
        particles: Some(1000),
        emd_points: Some(EmdPoints::Reduced(100)),
        ..SessionArgs::default()
    };
    let setup = args.resolve().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let socket = tmp.path().join("bench.sock");
    let listening = Listening::bind(&socket, &Access::owner_only()).unwrap();
    let session = Session::new(setup.config.clone()).unwrap();
    let view = SessionView::of(&session);
    let mut shown = Shown::default();
    shown.absorb(session.history(), &view);
    let scenario = setup.scenario.clone();
    let worker = Worker::spawn(LiveSession {
        session,
        scenario: setup.scenario,
        store: None,
    });
    let options = HostOptions {
        name: "bench".into(),
        demo: false,
        access: Access::owner_only(),
        pace_ms: 1_000_000,
        log: None,
        max_watchers: 64,
        // The bench's clients answer no pings.
        limits: tomteach::live::acceptor::Limits {
            heartbeat: Duration::from_secs(3600),
            ..tomteach::live::acceptor::Limits::default()
        },
    };
    let mut host = Host::start(options, listening, worker, scenario, view, shown).unwrap();
    // Each client redraws every screen it receives and reports the simulated seat's kind
    // it last drew.
    let (drawn_tx, drawn) = channel::<(usize, SeatKind, Instant)>();
    for i in 0..CLIENTS {
        let socket = socket.clone();
        let tx = drawn_tx.clone();
        std::thread::spawn(move || {
            let mut joined = Joined::attach(
                &socket,
                &format!("P{}", i + 1),
                false,
                AppOptions::default(),
            )
            .unwrap();
            let mut term = Terminal::new(TestBackend::new(80, 24)).unwrap();
            let mut last = None;
            while joined.ended.is_none() {
                joined.receive(Duration::from_millis(50)).unwrap();
                let kind = joined.app.view().seats[CLIENTS].kind;
                if last != Some(kind) {
                    term.draw(|f| view::draw(f, &joined.app)).unwrap();
                    last = Some(kind);
                    if tx.send((i, kind, Instant::now())).is_err() {
                        return;
                    }
                }
            }
        });
    }
    // Everyone attached and drawn once.
    let mut attached = 0;
    while attached < CLIENTS {
        host.pump(Duration::from_millis(5));
        attached += drawn.try_iter().count();
    }
    let mut samples: Vec<Duration> = Vec::new();
    let mut kind = SeatKind::Simulated;
    c.bench_function("host: state change to 8 client redraws", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                kind = match kind {
                    SeatKind::Simulated => SeatKind::Human,
                    SeatKind::Human => SeatKind::Simulated,
                };
                let start = Instant::now();
                host.set_seat_kind(CLIENTS, kind);
                let mut done = 0;
                let mut last = start;
                while done < CLIENTS {
                    host.pump(Duration::from_micros(200));
                    for (_, k, at) in drawn.try_iter() {
                        if k == kind {
                            done += 1;
                            last = last.max(at);
                        }
                    }
                }
                let took = last - start;
                samples.push(took);
                total += took;
            }
            total
        })
    });
    samples.sort();
    let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
    println!(
        "host, {CLIENTS} clients: state change → every client redrawn: median {:.2} ms, p99 {:.2} ms over {} changes",
        at(0.5).as_secs_f64() * 1e3,
        at(0.99).as_secs_f64() * 1e3,
        samples.len()
    );
    host.end("bench over");
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(Duration::from_secs(5));
    targets = host_latency
}
criterion_main!(benches);
