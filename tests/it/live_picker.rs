//! `tomteach join` without `--seat` while several person seats are free: the seat picker,
//! its keys and its screen (ratatui `TestBackend`).

use crate::util::drawn;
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

fn screen(picker: &SeatPicker, options: &AppOptions, w: u16, h: u16) -> String {
    drawn(w, h, |f| picker.draw(f, &options.theme))
}

fn press(picker: &mut SeatPicker, options: &AppOptions, key: &str) -> Picked {
    picker.key(&options.keymap, &Key::parse(key).unwrap().event())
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

#[test]
fn the_list_follows_seats_taken_meanwhile_and_a_seat_taken_first_is_said_so() {
    let options = AppOptions::default();
    let mut picker = SeatPicker::new("pilot-3", &roster());
    press(&mut picker, &options, "5");
    assert_eq!(picker.free[picker.selected].1, "Dan");
    // Cleo joined elsewhere: she leaves the list, and Dan stays selected.
    let mut now = roster();
    now[3].attached = roster()[1].attached.clone();
    picker.refresh(&now);
    let names: Vec<&str> = picker.free.iter().map(|(_, n)| n.as_str()).collect();
    assert_eq!(names, ["Ana", "Dan"]);
    assert_eq!(picker.free[picker.selected].1, "Dan");
    // Dan is taken between the choice and the attach.
    assert_eq!(
        press(&mut picker, &options, "Enter"),
        Picked::Seat("Dan".into())
    );
    now[4].attached = roster()[1].attached.clone();
    picker.refused(
        "Dan",
        "seat Dan is held by uid 1000 since 10:00:00 UTC (join with --take-over to replace it)",
        Some(&now),
    );
    assert_eq!(
        picker.notice.as_deref(),
        Some("Dan was taken a moment ago; free seats: Ana")
    );
    let s = screen(&picker, &options, 80, 24);
    assert!(
        s.contains("Dan was taken a moment ago; free seats: Ana") && !s.contains("take-over"),
        "{s}"
    );
    // The picker goes on with what is free.
    assert_eq!(
        press(&mut picker, &options, "Enter"),
        Picked::Seat("Ana".into())
    );
    // Any other refusal is shown as the host gave it.
    picker.refused(
        "Ana",
        "this user may not join this session",
        Some(&roster()),
    );
    assert_eq!(
        picker.notice.as_deref(),
        Some("this user may not join this session")
    );
}
