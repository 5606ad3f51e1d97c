//! `tomteach join` without `--seat` while several person seats are free: the seat picker,
//! its keys and its screen (ratatui `TestBackend`).

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use tomteach::live::protocol::{Attachment, SeatStatus};
use tomteach::sim::session::SeatKind;
use tomteach::tui::app::AppOptions;
use tomteach::tui::join::{Picked, SeatPicker};
use tomteach::tui::keymap::Key;

fn seat(name: &str, kind: SeatKind, attached: bool) -> SeatStatus {
    SeatStatus {
        name: name.into(),
        kind,
        attached: attached.then_some(Attachment {
            uid: 1000,
            pid: Some(42),
            since_ms: 0,
        }),
    }
}

/// Ana and Cleo and Dan free, Ben attached, seat 3 simulated.
fn roster() -> Vec<SeatStatus> {
    vec![
        seat("Ana", SeatKind::Human, false),
        seat("Ben", SeatKind::Human, true),
        seat("Sim-3", SeatKind::Simulated, false),
        seat("Cleo", SeatKind::Human, false),
        seat("Dan", SeatKind::Human, false),
    ]
}

fn press(picker: &mut SeatPicker, options: &AppOptions, key: &str) -> Picked {
    picker.key(&options.keymap, &Key::parse(key).unwrap().event())
}

fn screen(picker: &SeatPicker, options: &AppOptions, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| picker.draw(f, &options.theme)).unwrap();
    let buf = t.backend().buffer();
    let mut out = String::new();
    for y in 0..buf.area.height {
        for x in 0..buf.area.width {
            out.push_str(buf[(x, y)].symbol());
        }
        out.push('\n');
    }
    out
}

#[test]
fn the_picker_lists_only_free_person_seats_by_their_numbers() {
    let picker = SeatPicker::new("pilot-3", &roster());
    let names: Vec<(usize, &str)> = picker.free.iter().map(|(i, n)| (*i, n.as_str())).collect();
    assert_eq!(names, [(0, "Ana"), (3, "Cleo"), (4, "Dan")]);
    let options = AppOptions::default();
    insta::assert_snapshot!("seat_picker_80x24", screen(&picker, &options, 80, 24));
}

#[test]
fn arrows_and_numbers_choose_and_enter_takes_the_seat() {
    let options = AppOptions::default();
    let mut picker = SeatPicker::new("pilot-3", &roster());
    assert_eq!(press(&mut picker, &options, "Up"), Picked::Choosing);
    assert_eq!(picker.selected, 0, "the top stays the top");
    press(&mut picker, &options, "Down");
    assert_eq!(picker.free[picker.selected].1, "Cleo");
    press(&mut picker, &options, "5");
    assert_eq!(picker.free[picker.selected].1, "Dan");
    press(&mut picker, &options, "Down");
    assert_eq!(
        picker.free[picker.selected].1, "Dan",
        "the bottom stays the bottom"
    );
    // Ben's seat is held and seat 3 is simulated: their numbers choose nothing.
    press(&mut picker, &options, "2");
    press(&mut picker, &options, "3");
    assert_eq!(picker.free[picker.selected].1, "Dan");
    press(&mut picker, &options, "k");
    let s = screen(&picker, &options, 80, 24);
    assert!(s.contains("4 Cleo"), "{s}");
    assert_eq!(
        press(&mut picker, &options, "Enter"),
        Picked::Seat("Cleo".into())
    );
}

#[test]
fn q_or_esc_leaves_without_a_seat() {
    let options = AppOptions::default();
    for key in ["q", "Esc", "ctrl-c"] {
        let mut picker = SeatPicker::new("pilot-3", &roster());
        press(&mut picker, &options, "Down");
        assert_eq!(press(&mut picker, &options, key), Picked::Left, "{key}");
    }
}
