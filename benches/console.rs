//! Console speed: frame render time (80×24, 200×60, the belief map's tab) and key-to-redraw latency while a
//! simulated seat computes at d = 20, N = 5000 (the target is a redraw within 16 ms).

use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use ratatui::backend::TestBackend;
use ratatui::Terminal;

use tomteach::sim::session::{Actor, Intent};
use tomteach::sim::Condition;
use tomteach::tui::app::{App, Msg, Tab};
use tomteach::tui::args::{parse_seats, SessionArgs};
use tomteach::tui::keymap::Key;
use tomteach::tui::worker::{Command, Worker};
use tomteach::tui::{settle, start, view};

fn console(d: usize, n: usize, seats: &str) -> (App, Worker) {
    let args = SessionArgs {
        seats: Some(parse_seats(seats).unwrap()),
        condition: Some(Condition::Tom2),
        scenario: Some("abstract".into()),
        dims: Some(d),
        particles: Some(n),
        rounds: Some(1000),
        ..SessionArgs::default()
    };
    let (mut app, mut w) = start(args.resolve().unwrap()).unwrap();
    app.handle(Msg::Key(Key::parse("Enter").unwrap().event()));
    settle(&mut app, &mut w);
    (app, w)
}

fn render(c: &mut Criterion) {
    let (app, _w) = console(20, 5000, "human,sim,sim,sim");
    let mut group = c.benchmark_group("render");
    for (w, h) in [(80u16, 24u16), (200, 60)] {
        let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
        group.bench_function(format!("{w}x{h}"), |b| {
            b.iter(|| {
                t.draw(|f| view::draw(f, &app)).unwrap();
            })
        });
    }
    // The belief map alone: its tab at 80×24 (projection, binning and the canvas).
    let mut map_app = app.clone();
    while map_app.ui().tab != Tab::Map {
        map_app.handle(Msg::Key(Key::parse("Tab").unwrap().event()));
    }
    let mut t = Terminal::new(TestBackend::new(80, 24)).unwrap();
    group.bench_function("map_tab_80x24", |b| {
        b.iter(|| {
            t.draw(|f| view::draw(f, &map_app)).unwrap();
        })
    });
    group.finish();
}

fn key_to_redraw(c: &mut Criterion) {
    // Every seat simulated: the worker is kept busy with steps while keys arrive.
    let (mut app, mut worker) = console(20, 5000, "sim,sim,sim,sim");
    let mut t = Terminal::new(TestBackend::new(80, 24)).unwrap();
    let tab = Msg::Key(Key::parse("Tab").unwrap().event());
    let mut group = c.benchmark_group("key_to_redraw_while_computing");
    group.bench_function("d20_n5000", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                if worker.in_flight() == 0 {
                    worker.send(Command::Act(Actor::Experimenter, Intent::Simulate));
                }
                let start = Instant::now();
                app.handle(tab.clone());
                t.draw(|f| view::draw(f, &app)).unwrap();
                total += start.elapsed();
                while let Some(r) = worker.try_recv() {
                    app.handle(Msg::Worker(r));
                }
            }
            total
        })
    });
    group.finish();
    worker.wait_idle();
}

criterion_group!(benches, render, key_to_redraw);
criterion_main!(benches);
