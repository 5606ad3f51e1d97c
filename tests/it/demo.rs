//! `tomteach demo`: every seat simulated and playing on its own, the narration line, the
//! demo's keys (next condition, new seed), `--big`, and `--compare A,B` — two sessions on
//! the same seed, target and prior, asserted from their saves.

use crate::util::{drawn, screen};
use tomteach::cli::demo::{compare_setups, demo_setup, DemoArgs};
use tomteach::core::reduction::EmdPoints;
use tomteach::persist::save;
use tomteach::sim::session::SeatKind;
use tomteach::sim::Condition;
use tomteach::tui::app::{App, Mode, Msg};
use tomteach::tui::args::{parse_seats, SessionArgs};
use tomteach::tui::compare::{launch_pair, tick};
use tomteach::tui::keymap::Key;
use tomteach::tui::panes::compare::Compare;
use tomteach::tui::worker::Worker;
use tomteach::tui::{settle, start};

fn args(
    compare: Option<Vec<Condition>>,
    big: bool,
    save_dir: Option<&std::path::Path>,
) -> DemoArgs {
    DemoArgs {
        compare,
        big,
        session: SessionArgs {
            seats: Some(parse_seats("human:Ana,sim,sim").unwrap()),
            dims: Some(3),
            particles: Some(300),
            rounds: Some(10),
            seed: Some(5),
            emd_points: Some(EmdPoints::Reduced(50)),
            save_dir: save_dir.map(std::path::Path::to_path_buf),
            ..SessionArgs::default()
        },
    }
}

fn fast(setup: &mut tomteach::tui::args::ConsoleSetup) {
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    setup.options.no_color = false;
}

fn key(app: &mut App, worker: &mut Worker, name: &str) {
    app.handle(Msg::Key(Key::parse(name).unwrap().event()));
    settle(app, worker);
}

/// Lets the demo play on its own (ticks past the pace, no keys) until round `round`.
fn play_to(app: &mut App, worker: &mut Worker, round: usize) {
    for _ in 0..100 {
        if app.view().round >= round {
            return;
        }
        app.handle(Msg::Tick(10_000));
        settle(app, worker);
    }
    panic!("the demo did not reach round {round}");
}

#[test]
fn the_demo_plays_on_its_own_and_narrates() {
    let (mut setup, save) = demo_setup(&args(None, false, None)).unwrap();
    assert!(save.is_none(), "no autosave without --save-dir");
    fast(&mut setup);
    assert!(setup
        .config
        .seats
        .iter()
        .all(|s| s.kind == SeatKind::Simulated));
    assert_eq!(setup.config.seats[0].name, "Ana");
    let (mut app, mut w) = start(setup).unwrap();
    assert_eq!(app.ui().mode, Mode::Demo);
    assert!(!app.ui().paused && app.ui().demo);
    let s = screen(&app, 120, 40);
    assert!(
        s.contains("round 1/10") && s.contains("Belief map · sphere"),
        "{s}"
    );
    assert!(!s.contains("Next teacher"), "no hand-off card: {s}");
    play_to(&mut app, &mut w, 4);
    let said = app.ui().narration.clone().unwrap();
    assert!(
        said.contains("round 3: T2 taught") || said.contains("round 3:"),
        "{said}"
    );
    assert!(said.contains("model error"), "{said}");
    let s = screen(&app, 120, 40);
    assert!(s.contains("What just happened: round 3"), "{s}");
    insta::assert_snapshot!("demo_120x40", s);
    let small = screen(&app, 80, 24);
    insta::assert_snapshot!("demo_80x24", small);
    // Issue 21, item 18: the demo's own keys are on its key bar.
    let bar = small.lines().nth(23).unwrap();
    assert!(
        bar.contains("C condition") && bar.contains("R reseed") && bar.contains("q quit"),
        "{bar}"
    );

    // C: the next condition, restarted from round 1 on the same seed; R: a new seed.
    assert_eq!(app.config().condition, Condition::Tom2);
    key(&mut app, &mut w, "C");
    assert_eq!(app.config().condition, Condition::Ideal);
    assert_eq!(app.view().condition, Condition::Ideal);
    assert_eq!(app.view().round, 1);
    assert!(app.ui().narration.is_none());
    let target = app.view().target.clone();
    key(&mut app, &mut w, "R");
    assert_eq!(app.config().seed, 6);
    assert_eq!(app.view().condition, Condition::Ideal);
    assert_ne!(app.view().target, target, "a new seed draws a new target");
    play_to(&mut app, &mut w, 2);
}

#[test]
fn the_big_layout_keeps_the_map_and_the_charts() {
    let (mut setup, _) = demo_setup(&args(None, true, None)).unwrap();
    fast(&mut setup);
    let (mut app, mut w) = start(setup).unwrap();
    play_to(&mut app, &mut w, 4);
    for (wd, ht) in [(120, 40), (80, 24)] {
        let s = screen(&app, wd, ht);
        assert!(
            s.contains("Belief map") && s.contains("Learner alignment"),
            "{s}"
        );
        assert!(!s.contains("Seats") && !s.contains("Inbox"), "{s}");
        // Issue 21, item 18: the key names the `·` and `+` marks the map draws.
        assert!(
            s.contains("· query r") && s.contains("+ statement r") && s.contains("x* target"),
            "every mark in the key: {s}"
        );
        insta::assert_snapshot!(format!("demo_big_{wd}x{ht}"), s);
    }
}

#[test]
fn compare_runs_two_conditions_on_the_same_seed_target_and_prior() {
    let dir = tempfile::tempdir().unwrap();
    let a = args(
        Some(vec![Condition::Mean, Condition::Tom2]),
        false,
        Some(dir.path()),
    );
    let [(mut sa, pa), (mut sb, pb)] =
        compare_setups(&a, &[Condition::Mean, Condition::Tom2]).unwrap();
    fast(&mut sa);
    fast(&mut sb);
    let (pa, pb) = (pa.unwrap(), pb.unwrap());
    assert_ne!(pa, pb, "each session its own save");
    let (mut apps, mut workers) = launch_pair([sa, sb], [Some(&pa), Some(&pb)]).unwrap();

    // The first saves, before anything is played: the same prior particles and target.
    let (_, first_a) = save::load(&pa).unwrap();
    let (_, first_b) = save::load(&pb).unwrap();
    assert_eq!(first_a.learner().particles(), first_b.learner().particles());
    assert_eq!(first_a.learner().weights(), first_b.learner().weights());
    assert_eq!(first_a.target(), first_b.target());

    // They play in step.
    for _ in 0..60 {
        if apps.iter().all(|a| a.view().round >= 5) {
            break;
        }
        tick(&mut apps, 10_000);
        for (app, worker) in apps.iter_mut().zip(workers.iter_mut()) {
            settle(app, worker);
        }
        let r = [apps[0].view().round, apps[1].view().round];
        assert!(r[0].abs_diff(r[1]) <= 1, "in step: {r:?}");
    }
    let s = drawn(120, 40, |f| {
        f.render_widget(Compare([&apps[0], &apps[1]]), f.area())
    });
    assert!(s.contains("mean vs tom2 · seed 5"), "{s}");
    assert!(
        s.contains("Belief map · mean") && s.contains("Belief map · tom2"),
        "{s}"
    );
    assert!(
        s.contains("Alignment x̄·x*  ⣿ mean") && s.contains("• tom2"),
        "{s}"
    );
    insta::assert_snapshot!("compare_120x40", s);

    // The saves after play: the same seed and target, round 0 (the prior) measured alike,
    // and the two conditions.
    for (app, worker) in apps.iter_mut().zip(workers.iter_mut()) {
        app.request_save(None);
        settle(app, worker);
    }
    let (_, a) = save::load(&pa).unwrap();
    let (_, b) = save::load(&pb).unwrap();
    assert_eq!(a.config().seed, b.config().seed);
    assert_eq!(a.target(), b.target());
    assert_eq!(a.metrics()[0].alignment, b.metrics()[0].alignment);
    assert_eq!(
        (a.config().condition, b.config().condition),
        (Condition::Mean, Condition::Tom2)
    );
    assert!(a.round() >= 5 && b.round() >= 5);

    // Keys go to both: q asks once for both, y quits both.
    for (app, worker) in apps.iter_mut().zip(workers.iter_mut()) {
        key(app, worker, "q");
    }
    let s = drawn(120, 40, |f| {
        f.render_widget(Compare([&apps[0], &apps[1]]), f.area())
    });
    assert!(s.contains("Quit this session?"), "{s}");

    let same = compare_setups(&a_args_twice(), &[Condition::Mean, Condition::Mean]);
    assert!(same.is_err_and(|e| e.message.contains("two different conditions")));
}

/// Issue 21, item 18: at 80×24 the comparison's banner says the round once (it read
/// `round 5/10 · round 5/10`, and `finished · finished`), and its chart titles keep both
/// values instead of being cut.
#[test]
fn the_comparison_reads_at_80x24() {
    let a = args(Some(vec![Condition::Mean, Condition::Tom2]), false, None);
    let [(mut sa, _), (mut sb, _)] =
        compare_setups(&a, &[Condition::Mean, Condition::Tom2]).unwrap();
    fast(&mut sa);
    fast(&mut sb);
    let (mut apps, mut workers) = launch_pair([sa, sb], [None, None]).unwrap();
    let play_until =
        |apps: &mut [App; 2], workers: &mut [Worker; 2], done: &dyn Fn(&App) -> bool| {
            for _ in 0..200 {
                if apps.iter().all(done) {
                    return;
                }
                tick(apps, 10_000);
                for (app, worker) in apps.iter_mut().zip(workers.iter_mut()) {
                    settle(app, worker);
                }
            }
            panic!("the pair did not get there");
        };
    play_until(&mut apps, &mut workers, &|a: &App| a.view().round >= 5);
    let draw = |apps: &[App; 2], w, h| {
        drawn(w, h, |f| {
            f.render_widget(Compare([&apps[0], &apps[1]]), f.area())
        })
    };
    let s = draw(&apps, 80, 24);
    let banner = s.lines().next().unwrap();
    assert_eq!(banner.matches("round ").count(), 1, "{banner}");
    assert!(banner.contains("round 5/10"), "{banner}");
    let titles: Vec<&str> = s.lines().filter(|l| l.contains("⣿ mean")).collect();
    assert_eq!(titles.len(), 1, "one line of chart titles: {s}");
    assert_eq!(
        titles[0].matches("• tom2").count(),
        2,
        "both values, twice: {s}"
    );
    assert!(!titles[0].contains('…'), "a title was cut: {}", titles[0]);
    // Both narrations are whole: the second's last words were cut.
    for app in &apps {
        let said = app.ui().narration.as_deref().unwrap();
        let flat = s.split_whitespace().collect::<Vec<_>>().join(" ");
        assert!(flat.contains(said), "{said:?} cut:\n{s}");
    }
    insta::assert_snapshot!("compare_80x24", s);
    play_until(&mut apps, &mut workers, &|a: &App| a.view().finished());
    let s = draw(&apps, 80, 24);
    let banner = s.lines().next().unwrap();
    assert_eq!(banner.matches("finished").count(), 1, "{banner}");
}

fn a_args_twice() -> DemoArgs {
    args(Some(vec![Condition::Mean, Condition::Mean]), false, None)
}

/// Bad demo flags exit 2 with a message naming the flag, before the terminal is touched.
#[test]
fn bad_demo_flags_are_refused() {
    for (flags, message) in [
        (
            vec!["--compare", "mean"],
            "--compare: two conditions, e.g. mean,tom2 (got 1)",
        ),
        (
            vec!["--compare", "mean,mean"],
            "--compare: two different conditions",
        ),
        (vec!["--compare", "mean,nope"], "--compare"),
        (
            vec!["--resume", "latest"],
            "--resume: a demo starts a fresh session",
        ),
        (vec!["--mode", "study"], "--mode: a demo shows everything"),
    ] {
        crate::util::tomteach()
            .arg("demo")
            .args(&flags)
            .assert()
            .code(2)
            .stderr(predicates::str::contains(message));
    }
}
