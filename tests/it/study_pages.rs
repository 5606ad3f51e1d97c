//! A study's pages on a participant's terminal (`tomteach join`): the app fed a seat's
//! screen carrying a page ([`SeatScreen::page`]) as the host sends it, drawn at 80×24 into
//! a `TestBackend` (insta snapshots of every kind of page), and the page actions each key
//! sequence sends — every one naming the page on screen, a questionnaire's value and item
//! as chosen, the focus on a rejoin at the first unanswered item. A joined terminal sends
//! them to its host as they are (the digits answer, they switch no seat); the
//! experimenter's overview names the team, its stage and each seat's page.

use std::os::unix::net::UnixListener;
use std::sync::mpsc::{channel, Receiver};
use std::time::Duration;

use crate::live_words::JARGON;
use crate::util::{drawn, screen};
use tomteach::core::reduction::EmdPoints;
use tomteach::live::frame::{encode, Decoder};
use tomteach::live::host::{Overview, StudyOverview};
use tomteach::live::protocol::{
    Attachment, PageView, SeatScreen, SeatStatus, ToClient, ToHost, VERSION,
};
use tomteach::sim::questionnaire::{Answer, Instrument};
use tomteach::sim::scenario::Scenario;
use tomteach::sim::session::{Intent, Reveal, SeatKind, Session, SessionView, Shown, Viewer};
use tomteach::sim::walk::{Page, TextKind};
use tomteach::sim::Condition;
use tomteach::tui::app::{App, AppOptions, Msg};
use tomteach::tui::args::{parse_seats, ConsoleSetup, SessionArgs};
use tomteach::tui::hosting::draw_overview;
use tomteach::tui::join::Joined;
use tomteach::tui::keymap::Key;
use tomteach::tui::worker::Command;

fn setup() -> ConsoleSetup {
    let args = SessionArgs {
        seats: Some(parse_seats("human:P1,human:P2").unwrap()),
        condition: Some(Condition::Tom2),
        particles: Some(300),
        rounds: Some(4),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    };
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    setup
}

/// What the host sends seat 0 (P1) of a study: its view as a study seat, and `page`.
fn seat_screen(setup: &ConsoleSetup, page: Option<PageView>) -> SeatScreen {
    let session = Session::new(setup.config.clone()).unwrap();
    let view = SessionView::of(&session);
    let viewer = Viewer::Seat(0, Reveal::default());
    SeatScreen {
        visible: Shown::default().visible(&view, viewer),
        view: view.seen_by(viewer),
        handoff: false,
        paused: false,
        page,
    }
}

/// P1's joined terminal, as `Joined` opens it, showing `page`.
fn participant(page: PageView) -> (App, ConsoleSetup) {
    let setup = setup();
    let screen = seat_screen(&setup, Some(page));
    let mut app = App::new(
        setup.scenario.clone(),
        setup.config.clone(),
        screen.view.clone(),
        AppOptions::default(),
    )
    .into_seat(0, false, false);
    app.show_seat(screen, 0, false);
    (app, setup)
}

/// The next screen from the host: the same seat, another page.
fn show(app: &mut App, setup: &ConsoleSetup, page: PageView) {
    app.show_seat(seat_screen(setup, Some(page)), 0, false);
}

fn press(app: &mut App, keys: &[&str]) {
    for k in keys {
        app.handle(Msg::Key(Key::parse(k).unwrap().event()));
    }
}

/// Each character of `words` typed as its key.
fn type_words(app: &mut App, words: &str) {
    for ch in words.chars() {
        let key = if ch == ' ' {
            "Space".to_string()
        } else {
            ch.to_string()
        };
        press(app, &[&key]);
    }
}

/// The page actions the keys since the last call produced.
fn sent(app: &mut App) -> Vec<Intent> {
    app.take_commands()
        .into_iter()
        .map(|c| match c {
            Command::Act(_, intent) => intent,
            other => panic!("not an action: {other:?}"),
        })
        .collect()
}

const CONSENT: &str = "This study is about teaching a computer what you prefer.\n\n\
    You will teach with one other person, in turns, for about forty minutes. Your answers \
    are stored under a code, never under your name. You may stop at any time without \
    giving a reason.";

fn instructions() -> String {
    let mut text = String::from(
        "The learner wants to know how you like a table to be set. In each round it shows \
         you two settings, A and B, or you show it one of your own.\n\n",
    );
    for i in 1..=24 {
        text.push_str(&format!("- Point {i} of the instructions.\n"));
    }
    text
}

fn text_page(number: usize, text: &str) -> PageView {
    PageView::Page {
        number,
        page: Page::Text {
            text_kind: TextKind::Instructions,
            text: text.into(),
            timeout_s: None,
        },
        answers: Vec::new(),
    }
}

fn consent(number: usize) -> PageView {
    PageView::Page {
        number,
        page: Page::Consent {
            text: CONSENT.into(),
        },
        answers: Vec::new(),
    }
}

fn questionnaire(number: usize, instrument: Instrument, answers: &[Option<i32>]) -> PageView {
    PageView::Page {
        number,
        page: Page::Questionnaire {
            instrument,
            block: Some(2),
        },
        answers: answers.iter().map(|a| a.map(Answer::Point)).collect(),
    }
}

/// An instrument of a protocol's own: a choice, then free text.
fn choice_and_words() -> Instrument {
    use tomteach::sim::questionnaire::{Defined, Form, Item};
    let item = |id: &'static str, text: &'static str, to, form| Item {
        id: id.into(),
        text: text.into(),
        from: 1,
        to,
        step: 1,
        low: "".into(),
        high: "".into(),
        reverse: false,
        required: true,
        form,
    };
    let options = ["the robot's statements", "my partner", "the map", "nothing"];
    Instrument::Defined(Box::new(Defined {
        name: "ours".into(),
        items: vec![
            item(
                "helped",
                "What helped you most?",
                4,
                Form::Choice {
                    options: options.map(String::from).to_vec(),
                },
            ),
            item(
                "comments",
                "Anything else you want to tell us?",
                0,
                Form::Text { max_chars: 120 },
            ),
        ],
    }))
}

fn answered(number: usize, instrument: Instrument, answers: Vec<Option<Answer>>) -> PageView {
    PageView::Page {
        number,
        page: Page::Questionnaire {
            instrument,
            block: None,
        },
        answers,
    }
}

/// Every page kind's screen at 80×24, as P1 sees it.
fn screens() -> Vec<(&'static str, String)> {
    let mut out = Vec::new();
    let (app, _) = participant(consent(0));
    out.push(("consent", screen(&app, 80, 24)));
    let (app, _) = participant(text_page(1, &instructions()));
    out.push(("instructions", screen(&app, 80, 24)));
    let answers = [Some(30), Some(5), None, None, None, None];
    let (mut app, _) = participant(questionnaire(4, Instrument::Tlx, &answers));
    press(&mut app, &["Right", "Right", "Right"]);
    out.push(("tlx_midway", screen(&app, 80, 24)));
    let mut answers = vec![None; 12];
    answers[..4].copy_from_slice(&[Some(2), Some(1), Some(3), Some(2)]);
    let (mut app, _) = participant(questionnaire(7, Instrument::Trust, &answers));
    press(&mut app, &["6"]);
    out.push(("trust_item", screen(&app, 80, 24)));
    let (mut app, _) = participant(questionnaire(3, choice_and_words(), &[]));
    press(&mut app, &["2"]);
    out.push(("choice_item", screen(&app, 80, 24)));
    let typed = vec![Some(Answer::Point(2)), None];
    let (mut app, _) = participant(answered(3, choice_and_words(), typed));
    type_words(&mut app, "The map helped, and my partner's notes");
    out.push(("words_item", screen(&app, 80, 24)));
    let (app, _) = participant(PageView::Waiting {
        for_whom: vec!["P2".into()],
        doing: "the questionnaire".into(),
    });
    out.push(("waiting", screen(&app, 80, 24)));
    let (app, _) = participant(PageView::Left);
    out.push(("left", screen(&app, 80, 24)));
    let (app, _) = participant(PageView::Ended);
    out.push(("ended", screen(&app, 80, 24)));
    let (app, _) = participant(PageView::Finished);
    out.push(("finished", screen(&app, 80, 24)));
    out
}

#[test]
fn every_kind_of_page_at_80x24() {
    for (name, s) in screens() {
        insta::assert_snapshot!(name, s);
    }
}

#[test]
fn a_page_fits_the_smallest_terminal_and_a_large_one() {
    let mut answers = vec![None; 12];
    answers[..4].copy_from_slice(&[Some(2), Some(1), Some(3), Some(2)]);
    let (mut trust, _) = participant(questionnaire(7, Instrument::Trust, &answers));
    press(&mut trust, &["6"]);
    let (mut tlx, _) = participant(questionnaire(4, Instrument::Tlx, &[]));
    press(&mut tlx, &["Left", "Left"]);
    let (mut agree, _) = participant(consent(0));
    press(&mut agree, &["n", "Enter"]);
    for (w, h) in [(60, 20), (120, 40)] {
        let s = screen(&trust, w, h);
        for want in [
            "Question 5 of 12",
            "not at all",
            "extremely",
            "Your answer: 6",
            "1–7",
        ] {
            assert!(s.contains(want), "{w}×{h}: {want:?} on\n{s}");
        }
        let s = screen(&tlx, w, h);
        for want in ["very low", "very high", "100", "Your answer: 45"] {
            assert!(s.contains(want), "{w}×{h}: {want:?} on\n{s}");
        }
        let s = screen(&agree, w, h);
        for want in [
            "I do not agree",
            "Declining is final",
            "without giving a reason",
        ] {
            assert!(s.contains(want), "{w}×{h}: {want:?} on\n{s}");
        }
    }
}

#[test]
fn no_page_speaks_the_researchers_language_or_says_why_the_session_ended() {
    let extra = ["walk", "stage", "block", "against the target", "declined"];
    for (name, s) in screens() {
        for word in JARGON.iter().chain(&extra) {
            assert!(!s.contains(word), "{name}: {word:?} on\n{s}");
        }
        // The session's own screen is not drawn behind the page.
        for session in ["round 1/4", "Inbox", "Task card", "pick a query"] {
            assert!(!s.contains(session), "{name}: {session:?} on\n{s}");
        }
    }
    let screens = screens();
    let ended = &screens.iter().find(|(n, _)| *n == "ended").unwrap().1;
    assert!(ended.contains("The session has ended. Thank you for taking part."));
    assert!(
        !ended.contains("P2"),
        "another participant's choice:\n{ended}"
    );
}

#[test]
fn a_text_page_continues_once_and_a_long_one_scrolls() {
    let (mut app, setup) = participant(text_page(3, &instructions()));
    let first = screen(&app, 80, 24);
    assert!(first.contains("Press Enter to continue"), "{first}");
    assert!(first.contains("more below"), "{first}");
    press(&mut app, &["PageDown", "PageDown", "PageDown"]);
    let end = screen(&app, 80, 24);
    assert!(end.contains("Point 24 of the instructions."), "{end}");
    assert!(!end.contains("The learner wants"), "{end}");
    // ↑ moves back at once from the end, however often ↓ was pressed past it.
    press(&mut app, &["Down", "Down", "Down", "Up"]);
    let back = screen(&app, 80, 24);
    assert!(!back.contains("Point 24 of the instructions."), "{back}");
    assert_eq!(sent(&mut app), []);
    press(&mut app, &["Enter", "Enter"]);
    assert_eq!(sent(&mut app), [Intent::Continue { page: Some(3) }]);
    // The next page: its own number, nothing left over from the last.
    show(&mut app, &setup, text_page(4, "Short."));
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), [Intent::Continue { page: Some(4) }]);
}

#[test]
fn consent_needs_a_choice_and_declining_is_confirmed() {
    let (mut app, setup) = participant(consent(0));
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), [], "Enter alone never consents");
    assert!(screen(&app, 80, 24).contains("choose \"I agree\" or \"I do not agree\" first"));
    press(&mut app, &["n", "Enter"]);
    assert_eq!(sent(&mut app), [], "declining asks first");
    assert!(screen(&app, 80, 24).contains("Declining is final"));
    press(&mut app, &["Esc"]);
    assert!(!screen(&app, 80, 24).contains("Declining is final"));
    press(&mut app, &["Right", "Enter", "Enter"]);
    assert_eq!(
        sent(&mut app),
        [Intent::Consent {
            agree: false,
            page: Some(0)
        }]
    );
    let (mut app, _) = participant(consent(0));
    press(&mut app, &["Right", "Tab", "Enter"]);
    assert_eq!(
        sent(&mut app),
        [Intent::Consent {
            agree: true,
            page: Some(0)
        }]
    );
    // Choosing "I do not agree" after a first Enter asks again.
    show(&mut app, &setup, consent(1));
    press(&mut app, &["n", "Enter", "Left", "Right", "Enter"]);
    assert_eq!(sent(&mut app), []);
    press(&mut app, &["y", "Enter"]);
    assert_eq!(
        sent(&mut app),
        [Intent::Consent {
            agree: true,
            page: Some(1)
        }]
    );
}

#[test]
fn tlx_items_move_by_steps_from_the_middle_and_ignore_digits() {
    let (mut app, _) = participant(questionnaire(5, Instrument::Tlx, &[]));
    assert_eq!(app.page_cursor().focus, 0);
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), [], "no answer chosen yet");
    press(&mut app, &["3", "7", "Enter"]);
    assert_eq!(sent(&mut app), [], "digits do nothing on a 21-point scale");
    assert_eq!(app.page_cursor().drafts[0], None);
    press(&mut app, &["Right"]);
    assert_eq!(
        app.page_cursor().drafts[0],
        Some(Answer::Point(50)),
        "the scale's middle"
    );
    press(&mut app, &["Right", "Right", "Left"]);
    app.handle(Msg::Tick(1500));
    app.handle(Msg::Tick(250));
    press(&mut app, &["Enter"]);
    assert_eq!(
        sent(&mut app),
        [Intent::Respond {
            item: 0,
            value: Answer::Point(55),
            response_ms: Some(1750),
            page: Some(5)
        }]
    );
    assert_eq!(app.page_cursor().focus, 1);
    // Left from the middle, down to the scale's end and no further; Tab commits too.
    app.handle(Msg::Tick(40));
    let lefts = vec!["Left"; 15];
    press(&mut app, &lefts);
    press(&mut app, &["Tab"]);
    assert_eq!(
        sent(&mut app),
        [Intent::Respond {
            item: 1,
            value: Answer::Point(0),
            response_ms: Some(40),
            page: Some(5)
        }]
    );
    // ↑/↓ and Shift-Tab move without committing.
    assert_eq!(app.page_cursor().focus, 2);
    press(&mut app, &["Right", "Down", "Up", "BackTab"]);
    assert_eq!(sent(&mut app), []);
    assert_eq!(app.page_cursor().focus, 1);
}

#[test]
fn trust_digits_choose_and_the_last_item_hands_in_once_the_host_holds_every_answer() {
    let mut answers = vec![Some(4); 12];
    answers[10] = None;
    answers[11] = None;
    let (mut app, setup) = participant(questionnaire(8, Instrument::Trust, &answers));
    assert_eq!(app.page_cursor().focus, 10, "the first unanswered item");
    press(&mut app, &["9", "Enter"]);
    assert_eq!(sent(&mut app), [], "9 is not on a 7-point scale");
    press(&mut app, &["6", "Enter"]);
    let respond = |item, value| Intent::Respond {
        item,
        value: Answer::Point(value),
        response_ms: Some(0),
        page: Some(8),
    };
    assert_eq!(sent(&mut app), [respond(10, 6)]);
    answers[10] = Some(6);
    show(
        &mut app,
        &setup,
        questionnaire(8, Instrument::Trust, &answers),
    );
    assert_eq!(app.page_cursor().focus, 11);
    press(&mut app, &["2", "Enter"]);
    assert_eq!(sent(&mut app), [respond(11, 2)]);
    // Not handed in until the host's record holds the last answer; nor sent twice.
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), []);
    answers[11] = Some(2);
    show(
        &mut app,
        &setup,
        questionnaire(8, Instrument::Trust, &answers),
    );
    assert!(screen(&app, 80, 24).contains("press Enter to hand in"));
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), [Intent::Continue { page: Some(8) }]);
}

#[test]
fn a_rejoin_opens_at_the_first_unanswered_item_and_a_key_answers_only_its_page() {
    let answers = [Some(10), Some(20), None, Some(40), None, None];
    let (mut app, setup) = participant(questionnaire(2, Instrument::Tlx, &answers));
    assert_eq!(app.page_cursor().focus, 2);
    assert!(screen(&app, 80, 24).contains("Question 3 of 6"));
    // Every question but one answered, the focus on the last: Enter goes to the missing one.
    let all_but_one = [Some(10), Some(20), None, Some(40), Some(0), Some(5)];
    let (mut app2, _) = participant(questionnaire(2, Instrument::Tlx, &all_but_one));
    press(&mut app2, &["End", "Enter"]);
    assert_eq!(sent(&mut app2), []);
    assert_eq!(app2.page_cursor().focus, 2);
    assert!(screen(&app2, 80, 24).contains("question 3 has no answer yet"));
    // A value chosen on page 2 and not sent does not answer page 3.
    press(&mut app, &["Right"]);
    show(&mut app, &setup, questionnaire(3, Instrument::Sus, &[]));
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), []);
    press(&mut app, &["5", "Enter", "Left", "Tab"]);
    let intents = sent(&mut app);
    assert_eq!(intents.len(), 2, "{intents:?}");
    assert!(
        intents.iter().all(|i| i.page() == Some(3)),
        "every action names the page on screen: {intents:?}"
    );
    // No page of one's own: no page action whatever the key.
    show(
        &mut app,
        &setup,
        PageView::Waiting {
            for_whom: vec!["P2".into(), "P3".into()],
            doing: "the questionnaire".into(),
        },
    );
    assert!(screen(&app, 80, 24).contains("Waiting for P2 and P3 to finish the questionnaire."));
    press(&mut app, &["Enter", "y", "3", "Right", "Tab"]);
    assert_eq!(sent(&mut app), []);
}

#[test]
fn a_refusal_is_said_in_plain_words_and_the_page_can_be_handed_in_again() {
    let answers = [Some(1), Some(2), Some(3), Some(4), Some(5), Some(1)];
    let mut answers = answers.to_vec();
    answers.extend([Some(1); 4]);
    let (mut app, _) = participant(questionnaire(6, Instrument::Sus, &answers));
    press(&mut app, &["End", "Enter", "Enter"]);
    assert_eq!(sent(&mut app), [Intent::Continue { page: Some(6) }]);
    app.host_refused("unanswered", "question 4 has no answer yet".into());
    assert!(screen(&app, 80, 24).contains("question 4 has no answer yet"));
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), [Intent::Continue { page: Some(6) }]);
    app.host_refused(
        "stale_page",
        "an answer for page 6, which was left (page 7 is up)".into(),
    );
    let s = screen(&app, 80, 24);
    assert!(s.contains("that key was meant for the page before"), "{s}");
    assert!(!s.contains("page 7"), "{s}");
}

#[test]
fn q_asks_before_leaving_a_page_and_leaves_at_once_when_the_study_is_over() {
    let (mut app, setup) = participant(consent(0));
    press(&mut app, &["q"]);
    assert!(app.ui().confirm_quit && !app.quit());
    // In the participant's words: they can come back; nothing of where a save is.
    let asked = screen(&app, 80, 24);
    assert!(
        asked.contains("Quit") && asked.contains("You can come back"),
        "{asked}"
    );
    assert!(!asked.contains("saved"), "{asked}");
    press(&mut app, &["y"]);
    assert!(app.quit());
    let (mut app, _) = participant(consent(0));
    press(&mut app, &["ctrl-c"]);
    assert!(app.quit());
    let (mut app, _) = participant(consent(0));
    show(&mut app, &setup, PageView::Finished);
    press(&mut app, &["q"]);
    assert!(app.quit());
    assert_eq!(sent(&mut app), []);
}

/// A host that welcomes one terminal to seat P1, sends it `screen` and reports every
/// action it sends.
fn fake_host(path: &std::path::Path, scenario: Scenario, screen: SeatScreen) -> Receiver<Intent> {
    let listener = UnixListener::bind(path).unwrap();
    let (tx, rx) = channel();
    std::thread::spawn(move || {
        let (mut stream, _) = listener.accept().unwrap();
        let mut decoder = Decoder::new();
        let hello: Option<ToHost> = decoder.read(&mut stream).unwrap();
        assert!(matches!(hello, Some(ToHost::Hello { .. })), "{hello:?}");
        let welcome = ToClient::Welcome {
            version: VERSION,
            session: "pilot".into(),
            seat: 0,
            scenario: Box::new(scenario),
        };
        let screen = ToClient::Screen {
            screen: Box::new(screen),
        };
        use std::io::Write;
        stream.write_all(&encode(&welcome)).unwrap();
        stream.write_all(&encode(&screen)).unwrap();
        while let Ok(Some(message)) = decoder.read::<ToHost>(&mut stream) {
            if let ToHost::Act { action } = message {
                if tx.send(action).is_err() {
                    return;
                }
            }
        }
    });
    rx
}

#[test]
fn a_joined_terminal_sends_its_page_keys_to_the_host_as_they_are() {
    let setup = setup();
    let dir = tempfile::tempdir().unwrap();
    let socket = dir.path().join("pilot.sock");
    let page = questionnaire(9, Instrument::Trust, &[]);
    let actions = fake_host(
        &socket,
        setup.scenario.clone(),
        seat_screen(&setup, Some(page)),
    );
    let mut joined = Joined::attach(&socket, "P1", false, AppOptions::default()).unwrap();
    assert!(screen(&joined.app, 80, 24).contains("Question 1 of 12"));
    for k in ["3", "Enter", "5"] {
        joined.key(Key::parse(k).unwrap().event()).unwrap();
    }
    let got = actions.recv_timeout(Duration::from_secs(10)).unwrap();
    assert!(
        matches!(
            got,
            Intent::Respond {
                item: 0,
                value: Answer::Point(3),
                page: Some(9),
                ..
            }
        ),
        "{got:?}"
    );
    let s = screen(&joined.app, 80, 24);
    assert!(!s.contains("only the experimenter"), "{s}");
    assert!(
        s.contains("Question 2 of 12") && s.contains("Your answer: 5"),
        "{s}"
    );
    joined.leave();
}

#[test]
fn the_overview_names_the_team_its_stage_and_each_seats_page() {
    let setup = setup();
    let (app, _worker) = tomteach::tui::start(setup).unwrap();
    let mut app = app.into_overview();
    let (view, shown) = (app.view().clone(), app.shown().clone());
    app.mirror_host(&view, &shown, false, false, None);
    let seat = |name: &str| SeatStatus {
        name: name.into(),
        kind: SeatKind::Human,
        attached: Some(Attachment {
            uid: 1001,
            pid: None,
            since_ms: 1_766_246_628_000,
        }),
    };
    let overview = Overview {
        view: app.view().clone(),
        visible: app.visible(),
        seats: vec![seat("P1"), seat("P2")],
        waiting: None,
        paused: false,
        study: Some(StudyOverview {
            team: "T03".into(),
            stage: "pages before block 1 of 5".into(),
            playing: false,
            pages: vec![Some(("consent".into(), 42_000)), None],
        }),
    };
    let s = drawn(80, 24, |f| draw_overview(f, &app, &overview, "pilot"));
    let top = s.lines().next().unwrap();
    assert!(top.contains("team T03 · pages before block 1 of 5"), "{s}");
    // On pages no round is played: the header says none.
    assert!(
        !top.contains("round") && !top.contains("simulated seat"),
        "{s}"
    );
    assert!(
        s.contains("1 P1: attached") && s.contains("consent 0:42"),
        "{s}"
    );
    let p2 = s.lines().find(|l| l.contains("2 P2:")).unwrap();
    assert!(!p2.contains("consent"), "{s}");
    // Outside a study, neither.
    let plain = Overview {
        study: None,
        ..overview
    };
    let s = drawn(80, 24, |f| draw_overview(f, &app, &plain, "pilot"));
    assert!(!s.contains("team") && !s.contains("consent"), "{s}");
}

#[test]
fn an_optional_question_is_skipped_with_enter_and_the_rest_hands_in() {
    use tomteach::sim::questionnaire::{Defined, Item};
    let item = |id: &'static str, required| Item {
        id: id.into(),
        text: format!("Question {id}?").into(),
        from: 1,
        to: 5,
        step: 1,
        low: "no".into(),
        high: "yes".into(),
        reverse: false,
        required,
        form: Default::default(),
    };
    let ours = Instrument::Defined(Box::new(Defined {
        name: "ours".into(),
        items: vec![item("first", false), item("second", true)],
    }));
    let (mut app, setup) = participant(questionnaire(4, ours.clone(), &[None, None]));
    assert!(screen(&app, 80, 24).contains("This question is optional: Enter skips it."));
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), [], "skipping sends nothing");
    assert_eq!(app.page_cursor().focus, 1);
    press(&mut app, &["3", "Enter"]);
    let respond = Intent::Respond {
        item: 1,
        value: Answer::Point(3),
        response_ms: Some(0),
        page: Some(4),
    };
    assert_eq!(sent(&mut app), [respond]);
    show(&mut app, &setup, questionnaire(4, ours, &[None, Some(3)]));
    assert!(screen(&app, 80, 24).contains("press Enter to hand in"));
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), [Intent::Continue { page: Some(4) }]);
}

#[test]
fn free_text_takes_every_letter_typed_and_a_choice_its_digit() {
    let (mut app, setup) = participant(answered(6, choice_and_words(), vec![None, None]));
    press(&mut app, &["5"]);
    assert_eq!(sent(&mut app), []);
    assert!(screen(&app, 80, 24).contains("choose 1 to 4"));
    press(&mut app, &["3", "Enter"]);
    let respond = |item, value| Intent::Respond {
        item,
        value,
        response_ms: Some(0),
        page: Some(6),
    };
    assert_eq!(sent(&mut app), [respond(0, Answer::Point(3))]);
    assert_eq!(app.page_cursor().focus, 1);
    show(
        &mut app,
        &setup,
        answered(6, choice_and_words(), vec![Some(Answer::Point(3)), None]),
    );
    // Enter on nothing written says what to do; every key a letter is typed, `q` and the
    // digits too (nothing leaves or chooses); Backspace takes the last one out.
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), []);
    assert!(screen(&app, 80, 24).contains("write an answer first"));
    type_words(&mut app, "quiet 1ynlx");
    press(&mut app, &["Backspace"]);
    assert!(
        !app.quit() && !app.ui().confirm_quit,
        "q was typed, not a quit"
    );
    let s = screen(&app, 80, 24);
    assert!(s.contains("› quiet 1ynl▏"), "{s}");
    assert!(s.contains("10 of at most 120 characters"), "{s}");
    press(&mut app, &["Enter"]);
    assert_eq!(
        sent(&mut app),
        [respond(1, Answer::Words("quiet 1ynl".into()))]
    );
    show(
        &mut app,
        &setup,
        answered(
            6,
            choice_and_words(),
            vec![
                Some(Answer::Point(3)),
                Some(Answer::Words("quiet 1ynl".into())),
            ],
        ),
    );
    assert!(screen(&app, 80, 24).contains("press Enter to hand in"));
    press(&mut app, &["Enter"]);
    assert_eq!(sent(&mut app), [Intent::Continue { page: Some(6) }]);
}
