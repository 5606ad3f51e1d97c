//! The belief map pane, driven headless: fixed seeds, the pane at 120×40 in demo mode and
//! the Map tab at 80×24, the sphere view at d = 3, the monochrome theme, and study mode
//! (a seat's own model only: no learner, no `x*`).

use ratatui::backend::TestBackend;
use ratatui::style::Color;
use ratatui::Terminal;

use crate::util::screen;
use tomteach::core::reduction::EmdPoints;
use tomteach::sim::Condition;
use tomteach::tui::app::{App, MapPlane, Mode, Msg, Tab};
use tomteach::tui::args::{parse_seats, SessionArgs};
use tomteach::tui::keymap::Key;
use tomteach::tui::worker::Worker;
use tomteach::tui::{settle, start, view};

fn console(seats: &str, dims: Option<usize>, theme: Option<&str>, mode: Mode) -> (App, Worker) {
    let args = SessionArgs {
        seats: Some(parse_seats(seats).unwrap()),
        condition: Some(Condition::Tom2),
        dims,
        particles: Some(300),
        rounds: Some(12),
        seed: Some(7),
        emd_points: Some(EmdPoints::Reduced(50)),
        theme: theme.map(str::to_string),
        mode: Some(mode),
        ..SessionArgs::default()
    };
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    setup.options.no_color = false;
    setup.options.paused = true;
    start(setup).unwrap()
}

fn key(app: &mut App, worker: &mut Worker, name: &str) {
    app.handle(Msg::Key(Key::parse(name).unwrap().event()));
    settle(app, worker);
}

/// Steps simulated seats until round `round` is up.
fn play_to(app: &mut App, worker: &mut Worker, round: usize) {
    while app.view().round < round {
        key(app, worker, "s");
    }
}

fn draw(app: &App, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| view::draw(f, app)).unwrap();
    t
}

/// The map at both sizes: the pane at 120×40, the Map tab at 80×24.
fn snap_map(name: &str, app: &mut App, worker: &mut Worker) {
    insta::assert_snapshot!(format!("{name}_120x40"), screen(app, 120, 40));
    while app.ui().tab != Tab::Map {
        key(app, worker, "Tab");
    }
    insta::assert_snapshot!(format!("{name}_80x24"), screen(app, 80, 24));
}

#[test]
fn the_map_of_a_table_session() {
    let (mut app, mut w) = console("sim,sim,sim,sim", None, None, Mode::Demo);
    play_to(&mut app, &mut w, 6);
    let s = screen(&app, 120, 40);
    assert!(s.contains("Belief map · x*–mean plane"), "{s}");
    for mark in [
        "x*",
        "L",
        "M",
        "learner",
        "model of",
        "query r5",
        "statement r5",
    ] {
        assert!(s.contains(mark), "{mark}:\n{s}");
    }
    snap_map("map_table", &mut app, &mut w);
    key(&mut app, &mut w, "v");
    assert_eq!(app.ui().map.plane, MapPlane::Pca);
    assert!(screen(&app, 80, 24).contains("Belief map · PCA plane"));
}

#[test]
fn the_sphere_view_at_three_dimensions() {
    let (mut app, mut w) = console("sim,sim,sim,sim", Some(3), None, Mode::Demo);
    assert_eq!(app.ui().map.plane, MapPlane::Sphere);
    play_to(&mut app, &mut w, 7);
    // In demo mode the sphere is seen from beside x*, so x* is on the near side.
    let o = app.ui().map.sphere;
    let (_, _, depth) = o.project(&app.view().target);
    assert!(depth > 0.5, "{depth}");
    let title = |o: tomteach::sim::projection::Orthographic| {
        format!(
            "Belief map · sphere, yaw {:.0}° pitch {:.0}°",
            o.yaw.to_degrees(),
            o.pitch.to_degrees()
        )
    };
    let s = screen(&app, 120, 40);
    assert!(s.contains(&title(o)), "{s}");
    assert!(!s.contains("(x*)"), "{s}");
    snap_map("map_sphere", &mut app, &mut w);
    key(&mut app, &mut w, "]");
    key(&mut app, &mut w, "{");
    let turned = app.ui().map.sphere;
    assert!(
        (turned.yaw - (o.yaw + 15f64.to_radians()).rem_euclid(std::f64::consts::TAU)).abs() < 1e-9
    );
    assert!((turned.pitch - (o.pitch + 15f64.to_radians())).abs() < 1e-9);
    let s = screen(&app, 80, 24);
    assert!(s.contains(&title(turned)), "{s}");
    insta::assert_snapshot!("map_sphere_turned_80x24", s);
    // Every d is a belief map; the plane views are there too.
    key(&mut app, &mut w, "v");
    assert!(screen(&app, 80, 24).contains("Belief map · x*–mean plane"));
}

/// In monochrome no map cell carries a colour, and each element still has its own glyph.
#[test]
fn the_monochrome_map_reads_by_glyph() {
    let (mut app, mut w) = console("sim,sim,sim,sim", None, Some("monochrome"), Mode::Demo);
    play_to(&mut app, &mut w, 6);
    snap_map("map_monochrome", &mut app, &mut w);
    let t = draw(&app, 80, 24);
    let buf = t.backend().buffer();
    let mut glyphs = String::new();
    // The Map tab's body: inside the left pane's frame.
    for y in 2..21 {
        for x in 1..45 {
            let cell = &buf[(x, y)];
            assert!(
                matches!(cell.fg, Color::Reset),
                "cell ({x},{y}) '{}' has colour {:?}",
                cell.symbol(),
                cell.fg
            );
            glyphs.push_str(cell.symbol());
        }
    }
    let braille = glyphs
        .chars()
        .any(|c| ('\u{2801}'..='\u{28ff}').contains(&c));
    let shade = glyphs.chars().any(|c| "░▒▓".contains(c));
    assert!(braille && shade, "{glyphs}");
    for mark in ["x*", "L", "M", "·", "+"] {
        assert!(glyphs.contains(mark), "{mark} missing");
    }
}

/// Study mode: the map shows the seat's own model and its own query and statement, never
/// the learner's belief or `x*` (the plane falls back to the model's PCA plane).
#[test]
fn in_study_mode_the_map_shows_only_the_seats_own_model() {
    let (mut app, mut w) = console("human:Ana,sim", None, None, Mode::Study);
    key(&mut app, &mut w, "Enter");
    key(&mut app, &mut w, "a");
    key(&mut app, &mut w, "a");
    // Robo's turn, then Ana's again: she has a statement.
    if app.ui().paused {
        app.toggle_pause();
    }
    for _ in 0..10 {
        if app.human_seat().is_some() {
            break;
        }
        app.handle(Msg::Tick(60_000));
        settle(&mut app, &mut w);
    }
    assert_eq!(app.view().current_seat(), Some(0));
    key(&mut app, &mut w, "Enter");
    while app.ui().tab != Tab::Map {
        key(&mut app, &mut w, "Tab");
    }
    for (wd, ht) in [(80, 24), (120, 40)] {
        let s = screen(&app, wd, ht);
        assert!(
            s.contains("Belief map · PCA plane (x* not shown here)"),
            "{s}"
        );
        assert!(s.contains("M▒ your model"), "{s}");
        assert!(!s.contains("x* target") && !s.contains("L⣿ learner"), "{s}");
        if wd == 80 {
            insta::assert_snapshot!("map_study_80x24", s);
        }
    }
    let map = app
        .view()
        .map_for(tomteach::sim::session::Viewer::of(Some(0)));
    assert!(map.learner.is_none() && map.target.is_none());
    assert!(map.models[1].is_none() && map.models[0].is_some());
    assert!(map.statements[1].is_none());
    assert!(map.query.as_ref().is_none_or(|q| q.seat == 0));
}
