use super::*;
use crate::sim::session::Preference;

fn text(kind: TextKind) -> Page {
    Page::Text {
        text_kind: kind,
        text: "Read this.".into(),
        timeout_s: None,
    }
}

fn block(number: usize, condition: Condition) -> Stage {
    Stage::Block(Block {
        number,
        condition,
        practice: false,
        rounds: 2,
        position: Some(number),
    })
}

/// Consent and instructions, a block, a TLX, a block, a debrief.
fn stages() -> Vec<Stage> {
    vec![
        Stage::Pages {
            pages: vec![
                Page::Consent {
                    text: "Agree?".into(),
                },
                text(TextKind::Instructions),
            ],
        },
        block(1, Condition::Mean),
        Stage::Pages {
            pages: vec![Page::Questionnaire {
                instrument: Instrument::Tlx,
                block: Some(1),
            }],
        },
        block(2, Condition::Tom2),
        Stage::Pages {
            pages: vec![text(TextKind::Debrief)],
        },
    ]
}

fn team(declined: Declined) -> Walk {
    let names = vec!["P1".to_string(), "P2".to_string(), "Robo".to_string()];
    Walk::new(stages(), names, &[true, true, false], declined).0
}

fn walked(r: Result<Routed, Refusal>) -> Vec<WalkEvent> {
    match r {
        Ok(Routed::Walked(e)) => e,
        other => panic!("not walked: {other:?}"),
    }
}

fn go(w: &mut Walk, seat: usize) -> Vec<WalkEvent> {
    walked(w.act(Actor::Seat(seat), Intent::Continue { page: None }))
}

fn agree(w: &mut Walk, seat: usize, agree: bool) -> Vec<WalkEvent> {
    walked(w.act(Actor::Seat(seat), Intent::Consent { agree, page: None }))
}

fn respond(item: usize, value: i32) -> Intent {
    Intent::Respond {
        item,
        value: Answer::Point(value),
        response_ms: Some(900),
        page: None,
    }
}

fn answer() -> Intent {
    Intent::Answer {
        preference: Preference::A,
        response_ms: None,
        given: Default::default(),
    }
}

#[test]
fn everyone_enters_the_first_page_and_a_simulated_seat_sees_no_pages() {
    let names = vec!["P1".to_string(), "Robo".to_string()];
    let (w, events) = Walk::new(stages(), names, &[true, false], Declined::End);
    assert_eq!(events, vec![WalkEvent::Entered { seat: 0, page: 0 }]);
    assert!(matches!(
        w.page_for(0),
        Some(PageView::Page {
            number: 0,
            page: Page::Consent { .. },
            ..
        })
    ));
    assert_eq!(w.page_for(1), None);
}

#[test]
fn a_participant_done_first_waits_for_the_other_then_the_block_begins() {
    let mut w = team(Declined::End);
    agree(&mut w, 0, true);
    assert_eq!(go(&mut w, 0), vec![WalkEvent::Left { seat: 0, page: 1 }]);
    assert_eq!(
        w.page_for(0),
        Some(PageView::Waiting {
            for_whom: vec!["P2".into()],
            doing: "the consent form".into()
        })
    );
    // A session's step waits while a page is up, for everyone.
    assert_eq!(w.act(Actor::Seat(0), answer()), Err(Refusal::PageUp));
    assert_eq!(
        w.act(Actor::Experimenter, Intent::Simulate),
        Err(Refusal::PageUp)
    );
    assert_eq!(
        w.act(Actor::Seat(0), Intent::Continue { page: None }),
        Err(Refusal::PagesDone)
    );
    agree(&mut w, 1, true);
    let events = go(&mut w, 1);
    assert_eq!(
        events,
        vec![
            WalkEvent::Left { seat: 1, page: 1 },
            WalkEvent::BlockBegins { number: 1 }
        ]
    );
    assert_eq!(w.block().map(|b| b.condition), Some(Condition::Mean));
    assert_eq!(w.page_for(0), None);
    assert_eq!(
        w.act(Actor::Seat(0), answer()),
        Ok(Routed::Session(answer()))
    );
    assert_eq!(
        w.act(Actor::Seat(0), Intent::Continue { page: None }),
        Err(Refusal::NoPage)
    );
}

#[test]
fn a_questionnaire_takes_every_item_on_its_scale_before_it_is_handed_in() {
    let mut w = team(Declined::End);
    for s in 0..2 {
        agree(&mut w, s, true);
        go(&mut w, s);
    }
    let events = w.block_done().unwrap();
    assert_eq!(
        events,
        vec![
            WalkEvent::BlockEnds { number: 1 },
            WalkEvent::Entered { seat: 0, page: 2 },
            WalkEvent::Entered { seat: 1, page: 2 },
        ]
    );
    assert_eq!(
        w.act(Actor::Seat(0), respond(0, 7)),
        Err(Refusal::OffScale {
            value: 7,
            from: 0,
            to: 100,
            step: 5
        })
    );
    assert_eq!(
        w.act(Actor::Seat(0), respond(6, 5)),
        Err(Refusal::ItemIndex { len: 6, index: 6 })
    );
    assert_eq!(
        w.act(
            Actor::Seat(0),
            Intent::Consent {
                agree: true,
                page: None
            }
        ),
        Err(Refusal::NotConsent)
    );
    for item in 0..5 {
        walked(w.act(Actor::Seat(0), respond(item, 50)));
    }
    assert_eq!(
        w.act(Actor::Seat(0), Intent::Continue { page: None }),
        Err(Refusal::Unanswered { item: 6 })
    );
    // Answers are kept as given, and can be changed before handing in.
    walked(w.act(Actor::Seat(0), respond(5, 100)));
    walked(w.act(Actor::Seat(0), respond(5, 95)));
    match w.page_for(0) {
        Some(PageView::Page { answers, .. }) => {
            assert_eq!(
                answers,
                [50, 50, 50, 50, 50, 95].map(|x| Some(Answer::Point(x)))
            )
        }
        other => panic!("{other:?}"),
    }
    go(&mut w, 0);
    // A key typed for the questionnaire page does not answer a later page.
    for item in 0..6 {
        walked(w.act(Actor::Seat(1), respond(item, 0)));
    }
    go(&mut w, 1);
    assert_eq!(w.block().map(|b| b.number), Some(2));
    assert_eq!(
        w.block_done().unwrap(),
        vec![
            WalkEvent::BlockEnds { number: 2 },
            WalkEvent::Entered { seat: 0, page: 3 },
            WalkEvent::Entered { seat: 1, page: 3 },
        ]
    );
    assert_eq!(
        w.act(Actor::Seat(0), Intent::Continue { page: Some(2) }),
        Err(Refusal::StalePage {
            typed_for: 2,
            now: 3
        })
    );
    walked(w.act(Actor::Seat(0), Intent::Continue { page: Some(3) }));
    let last = go(&mut w, 1);
    assert_eq!(last.last(), Some(&WalkEvent::Finished));
    assert!(w.is_over());
    assert_eq!(w.page_for(0), Some(PageView::Finished));
    assert_eq!(
        w.act(Actor::Seat(0), Intent::Continue { page: None }),
        Err(Refusal::Finished)
    );
}

#[test]
fn a_declined_consent_ends_the_team_or_hands_the_seat_to_a_simulated_teacher() {
    let mut w = team(Declined::End);
    let events = agree(&mut w, 1, false);
    assert_eq!(
        events,
        vec![
            WalkEvent::Consented {
                seat: 1,
                agree: false
            },
            WalkEvent::Left { seat: 1, page: 0 },
            WalkEvent::Ended {
                why: "P2 declined consent".into()
            },
        ]
    );
    assert!(w.is_over());
    // The others are told the team ended, not why (it was another's choice).
    assert_eq!(w.page_for(0), Some(PageView::Ended));
    assert_eq!(w.state().ended.as_deref(), Some("P2 declined consent"));

    let mut w = team(Declined::Simulate);
    let events = agree(&mut w, 1, false);
    assert_eq!(events.last(), Some(&WalkEvent::StoodIn { seat: 1 }));
    assert_eq!(w.page_for(1), Some(PageView::Left));
    assert_eq!(w.act(Actor::Seat(1), answer()), Err(Refusal::LeftTeam));
    agree(&mut w, 0, true);
    let events = go(&mut w, 0);
    assert_eq!(events.last(), Some(&WalkEvent::BlockBegins { number: 1 }));
    // Later pages are the one who stayed's alone.
    let events = w.block_done().unwrap();
    assert_eq!(&events[1..], &[WalkEvent::Entered { seat: 0, page: 2 }]);
}

#[test]
fn a_page_action_is_a_participants_and_a_session_never_takes_one() {
    let mut w = team(Declined::End);
    assert_eq!(
        w.act(Actor::Experimenter, Intent::Continue { page: None }),
        Err(Refusal::PersonsPage)
    );
    assert_eq!(
        w.act(Actor::Seat(5), Intent::Continue { page: None }),
        Err(Refusal::NoSeat(6))
    );
    assert_eq!(
        w.act(Actor::Seat(0), Intent::Continue { page: None }),
        Err(Refusal::NeedsConsent)
    );
    // The simulated seat has no pages.
    assert_eq!(
        w.act(Actor::Seat(2), Intent::Continue { page: None }),
        Err(Refusal::PagesDone)
    );
}

#[test]
fn a_saved_walk_resumes_where_it_stood() {
    let mut w = team(Declined::Simulate);
    agree(&mut w, 0, true);
    walked(w.act(
        Actor::Seat(1),
        Intent::Consent {
            agree: true,
            page: Some(0),
        },
    ));
    let json = serde_json::to_string(w.state()).unwrap();
    let state: WalkState = serde_json::from_str(&json).unwrap();
    let names = vec!["P1".to_string(), "P2".to_string(), "Robo".to_string()];
    let mut back =
        Walk::restore(stages(), names.clone(), Declined::Simulate, state.clone()).unwrap();
    assert_eq!(back.page_for(1), w.page_for(1));
    assert_eq!(go(&mut back, 1), go(&mut w, 1));
    assert!(Walk::restore(stages(), names[..2].to_vec(), Declined::Simulate, state).is_err());
}

#[test]
fn the_experimenter_advances_pages_of_text_but_never_a_participants_own_answers() {
    let mut w = team(Declined::End);
    // P1 on the instructions, P2 still on the consent form.
    agree(&mut w, 0, true);
    let events = w.advance();
    assert_eq!(
        events,
        vec![
            WalkEvent::Advanced { seat: 0, page: 1 },
            WalkEvent::Left { seat: 0, page: 1 },
        ]
    );
    assert!(w.advance().is_empty(), "the consent form is P2's to answer");
    agree(&mut w, 1, true);
    let events = w.advance();
    assert_eq!(events.last(), Some(&WalkEvent::BlockBegins { number: 1 }));
}

#[test]
fn an_optional_item_may_be_left_out_and_a_required_one_may_not() {
    use crate::sim::questionnaire::{Defined, Item};
    let item = |id: &'static str, required| Item {
        id: id.into(),
        text: "How was it?".into(),
        from: 1,
        to: 5,
        step: 1,
        low: "bad".into(),
        high: "good".into(),
        reverse: false,
        required,
        form: Default::default(),
    };
    let instrument = Instrument::Defined(Box::new(Defined {
        name: "ours".into(),
        items: vec![item("first", false), item("second", true)],
    }));
    let stages = vec![Stage::Pages {
        pages: vec![Page::Questionnaire {
            instrument,
            block: None,
        }],
    }];
    let (mut w, _) = Walk::new(stages, vec!["P1".into()], &[true], Declined::End);
    assert_eq!(
        w.act(Actor::Seat(0), Intent::Continue { page: None }),
        Err(Refusal::Unanswered { item: 2 })
    );
    walked(w.act(Actor::Seat(0), respond(1, 4)));
    assert_eq!(go(&mut w, 0).last(), Some(&WalkEvent::Finished));
}

#[test]
fn a_choice_takes_an_options_number_and_free_text_takes_one_line_of_words() {
    use crate::sim::questionnaire::{Defined, Form, Item};
    let item = |id: &'static str, to, form| Item {
        id: id.into(),
        text: "What helped?".into(),
        from: 1,
        to,
        step: 1,
        low: String::new().into(),
        high: String::new().into(),
        reverse: false,
        required: true,
        form,
    };
    let choice = Form::Choice {
        options: vec!["statements".into(), "nothing".into()],
    };
    let instrument = Instrument::Defined(Box::new(Defined {
        name: "ours".into(),
        items: vec![
            item("helped", 2, choice),
            item("comments", 0, Form::Text { max_chars: 5 }),
        ],
    }));
    let stages = vec![Stage::Pages {
        pages: vec![Page::Questionnaire {
            instrument,
            block: None,
        }],
    }];
    let (mut w, _) = Walk::new(stages, vec!["P1".into()], &[true], Declined::End);
    let say = |item, value: Answer| Intent::Respond {
        item,
        value,
        response_ms: None,
        page: None,
    };
    let words = |w: &str| Answer::Words(w.into());
    let refused = [
        (say(0, Answer::Point(3)), "off_scale"),
        (say(0, words("statements")), "answer_form"),
        (say(1, Answer::Point(1)), "answer_form"),
        (say(1, words("  ")), "answer_form"),
        (say(1, words("a\nb")), "answer_form"),
        (say(1, words("sixsix")), "too_long"),
    ];
    for (intent, code) in refused {
        let e = w.act(Actor::Seat(0), intent.clone()).unwrap_err();
        assert_eq!(e.code(), code, "{intent:?}");
    }
    assert_eq!(
        Refusal::TooLong { max_chars: 5 }.to_string(),
        "an answer of at most 5 characters"
    );
    walked(w.act(Actor::Seat(0), say(0, Answer::Point(2))));
    // Five characters, not five bytes.
    let events = walked(w.act(Actor::Seat(0), say(1, words("née!!"))));
    assert_eq!(
        events,
        vec![WalkEvent::Responded {
            seat: 0,
            page: 0,
            item: 1,
            value: words("née!!"),
            response_ms: None,
        }]
    );
    let line = serde_json::to_value(&events[0]).unwrap();
    assert_eq!(line["value"], "née!!", "words are a string in the data");
    assert_eq!(go(&mut w, 0).last(), Some(&WalkEvent::Finished));
}

#[test]
fn a_timed_page_of_text_moves_on_when_the_host_says_its_time_ran_out() {
    let timed = Page::Text {
        text_kind: TextKind::Break,
        text: "Rest.".into(),
        timeout_s: Some(60),
    };
    let consent = Page::Consent {
        text: "Agree?".into(),
    };
    let stages = vec![
        Stage::Pages {
            pages: vec![consent, timed],
        },
        block(1, Condition::Mean),
    ];
    let (mut w, _) = Walk::new(stages, vec!["P1".into()], &[true], Declined::End);
    assert_eq!(w.timeout_s(0), None);
    assert!(
        w.time_out(0).is_empty(),
        "a consent form is the participant's to answer"
    );
    agree(&mut w, 0, true);
    assert_eq!(w.timeout_s(0), Some(60));
    assert_eq!(
        w.time_out(0),
        vec![
            WalkEvent::TimedOut { seat: 0, page: 1 },
            WalkEvent::Left { seat: 0, page: 1 },
            WalkEvent::BlockBegins { number: 1 },
        ]
    );
}
