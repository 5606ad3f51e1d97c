//! The experimenter's overview (`tomteach host`) drawn headless into a `TestBackend`: it
//! fits 80×24 with four seats, names a small terminal's own size, says whether a filled
//! seat's person is still attached, what the host is computing, and lists the host's keys
//! (not a teacher's) on its key bar and in its help. Snapshots at 80×24 and 120×40.

use crate::util::drawn;
use tomteach::core::reduction::EmdPoints;
use tomteach::live::host::Overview;
use tomteach::live::overview::waiting_for;
use tomteach::live::protocol::{Attachment, EmdProgress, SeatStatus};
use tomteach::sim::session::SeatKind;
use tomteach::sim::Condition;
use tomteach::tui::app::{App, Msg};
use tomteach::tui::args::{parse_seats, SessionArgs};
use tomteach::tui::hosting::draw_overview;
use tomteach::tui::keymap::Key;
use tomteach::tui::start;

/// Ana and Ben are people, T3 and T4 simulated; the overview's app as `run_host` sets it.
fn hosted() -> App {
    let args = SessionArgs {
        seats: Some(parse_seats("human:Ana,human:Ben,sim,sim").unwrap()),
        condition: Some(Condition::Tom2),
        particles: Some(300),
        rounds: Some(8),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    };
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    let (app, _worker) = start(setup).unwrap();
    let mut app = app.into_overview();
    mirror(&mut app, false);
    app
}

/// The overview's app shows the host's session as it stands, `busy` while it computes.
fn mirror(app: &mut App, busy: bool) {
    let (view, shown) = (app.view().clone(), app.shown().clone());
    app.mirror_host(&view, &shown, busy, false, None);
}

fn attached(uid: u32) -> Option<Attachment> {
    Some(Attachment {
        uid,
        pid: Some(4242),
        // 16:03:48 UTC.
        since_ms: 1_766_246_628_000,
    })
}

/// Ana attached; Ben's seat filled with a simulated teacher while his terminal stays.
fn overview(app: &App, waiting: &str) -> Overview {
    let seat = |name: &str, kind, attached| SeatStatus {
        name: name.into(),
        kind,
        attached,
    };
    Overview {
        view: app.view().clone(),
        visible: app.visible(),
        seats: vec![
            seat("Ana", SeatKind::Human, attached(1001)),
            seat("Ben", SeatKind::Simulated, attached(1002)),
            seat("T3", SeatKind::Simulated, None),
            seat("T4", SeatKind::Simulated, None),
        ],
        waiting: Some(waiting.into()),
        paused: false,
        study: None,
    }
}

/// Issue 21, item 10: four seats at 80×24 drew "Terminal too small 80×19".
#[test]
fn the_overview_fits_80x24_with_four_seats() {
    let app = hosted();
    let o = overview(&app, "waiting for Ana");
    for (w, h) in [(80, 24), (120, 40)] {
        let s = screen(&app, &o, w, h);
        assert!(!s.contains("Terminal too small"), "{w}×{h}:\n{s}");
        for name in ["1 Ana: attached", "2 Ben: simulated", "3 T3: simulated"] {
            assert!(s.contains(name), "{w}×{h}: no {name:?}:\n{s}");
        }
        insta::assert_snapshot!(format!("overview_{w}x{h}"), s);
    }
}

/// Issue 21, item 10: the notice names the terminal's size, not the console's area.
#[test]
fn a_small_terminal_is_told_its_own_size() {
    let app = hosted();
    let s = screen(&app, &overview(&app, "waiting for Ana"), 80, 21);
    assert!(s.contains("Terminal too small"), "{s}");
    assert!(
        s.contains("80×21; tomteach needs at least 60×22."),
        "the notice should name the terminal's 80×21:\n{s}"
    );
}

/// Issue 21, item 11: a seat made simulated still shows its person's terminal attached.
#[test]
fn a_filled_seat_shows_its_persons_terminal() {
    let app = hosted();
    let s = screen(&app, &overview(&app, "waiting for Ana"), 120, 40);
    assert!(
        s.contains("2 Ben: simulated; terminal attached (uid 1002) since 16:03:48 UTC"),
        "{s}"
    );
    let s = screen(&app, &overview(&app, "waiting for Ana"), 80, 24);
    assert!(s.contains("2 Ben: simulated; terminal attached"), "{s}");
}

/// Issue 21, item 11: the key bar and the help list the host's keys, not a teacher's.
#[test]
fn the_overview_lists_the_hosts_keys() {
    let mut app = hosted();
    let o = overview(&app, "waiting for Ana");
    let s = screen(&app, &o, 80, 24);
    let bar = s.lines().nth(23).unwrap();
    assert!(bar.contains("1–9 seat ⇄ sim"), "{bar}");
    assert!(bar.contains("p pause"), "{bar}");
    assert!(bar.contains("q quit"), "{bar}");
    for teacher in ["fill in", "step", "pace", " A ", "can't tell"] {
        assert!(
            !bar.contains(teacher),
            "{teacher:?} on the host's bar: {bar}"
        );
    }
    // While the host computes, its progress takes the right of the bar: quitting stays.
    mirror(&mut app, true);
    let busy = screen(&app, &o, 80, 24);
    let bar = busy.lines().nth(23).unwrap();
    assert!(bar.contains("computing") && bar.contains("q quit"), "{bar}");
    mirror(&mut app, false);
    app.handle(Msg::Key(Key::parse("?").unwrap().event()));
    assert!(app.ui().help);
    let s = screen(&app, &o, 120, 40);
    assert!(s.contains("1 … 9"), "{s}");
    assert!(s.contains("end the session"), "{s}");
    for teacher in ["answer / prefer A", "compose your own query", "single step"] {
        assert!(!s.contains(teacher), "{teacher:?} in the host's help:\n{s}");
    }
    insta::assert_snapshot!("overview_help_80x24", screen(&app, &o, 80, 24));
}

/// Issue 21, item 11: while Ana's answer is computed (a full-belief EMD), the overview says
/// the host is computing, with the EMD's progress, not "waiting for Ana".
#[test]
fn a_step_being_computed_is_said_with_its_progress() {
    let app = hosted();
    let emd = EmdProgress {
        sources: 5000,
        targets: 4990,
        estimate_s: 31.6,
        elapsed_s: 12.2,
        progress: None,
    };
    let waiting = waiting_for("Ana", true, true, Some(Some(emd)));
    let s = screen(&app, &overview(&app, &waiting), 80, 24);
    let top = s.lines().next().unwrap();
    assert!(
        top.contains("computing Ana's step — exact EMD 5000×4990, 12 of ~32 s"),
        "{top}"
    );
    assert_eq!(
        waiting_for("Ana", true, true, None),
        "waiting for Ana",
        "nothing computing: the person is waited for"
    );
}

fn screen(app: &App, overview: &Overview, w: u16, h: u16) -> String {
    drawn(w, h, |f| draw_overview(f, app, overview, "pilot"))
}
