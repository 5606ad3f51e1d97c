//! Driving a session by hand: human answers, slates, composed queries, can't-tell, wrong
//! answers, switching seats between human and simulated, and refusals of the wrong input.

use nalgebra::DVector;
use tomteach::core::query::Origin;
use tomteach::core::reduction::EmdPoints;
use tomteach::sim::session::{Event, Preference, SeatKind, SeatSpec};
use tomteach::sim::{Condition, Pending, Response, Session, SessionConfig, SessionError};

fn config(condition: Condition) -> SessionConfig {
    SessionConfig {
        d: 5,
        particles: 300,
        rounds: 12,
        emd_points: EmdPoints::Reduced(60),
        seats: vec![
            SeatSpec::human("Ana", Some(8.0)),
            SeatSpec::simulated("T2"),
            SeatSpec::simulated("T3"),
        ],
        ..SessionConfig::paper(condition)
    }
}

fn answers(events: &[Event]) -> Vec<(Preference, Option<bool>)> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Answered {
                preference,
                agrees_with_target,
                ..
            } => Some((*preference, *agrees_with_target)),
            _ => None,
        })
        .collect()
}

#[test]
fn a_person_answers_the_learners_queries_in_evr() {
    let mut s = Session::new(config(Condition::Evr)).unwrap();
    assert!(!s.awaits_simulated(), "seat 1 is human and plays first");
    let Pending::Answer { seat: 0, query } = s.pending().clone() else {
        panic!("expected a query for seat 1, got {:?}", s.pending());
    };
    // A wrong answer is accepted and recorded as disagreeing with the target.
    let wrong = if query.direction.dot(s.target()) >= 0.0 {
        Preference::B
    } else {
        Preference::A
    };
    let events = s
        .submit(Response::Answer {
            preference: wrong,
            response_ms: Some(1200),
        })
        .unwrap();
    assert_eq!(answers(&events), vec![(wrong, Some(false))]);
    assert_eq!(s.round(), 2);
    // Can't tell: logged, no constraint.
    let before = s.learner().constraints().len();
    let events = s
        .submit(Response::Answer {
            preference: Preference::CantTell,
            response_ms: None,
        })
        .unwrap();
    assert_eq!(answers(&events), vec![(Preference::CantTell, None)]);
    assert_eq!(s.learner().constraints().len(), before);
    // The wrong kind of response is refused and changes nothing.
    let round = s.round();
    let err = s.submit(Response::Teach {
        direction: DVector::from_element(5, 1.0),
        origin: Origin::Composed,
        preference: Preference::A,
        response_ms: None,
    });
    assert!(
        matches!(err, Err(SessionError::WrongResponse { .. })),
        "{err:?}"
    );
    assert_eq!(s.round(), round);
}

#[test]
fn a_person_teaches_from_the_slate_or_composes_a_query() {
    let mut s = Session::new(config(Condition::Tom2)).unwrap();
    let Pending::Teach { seat: 0, slate } = s.pending().clone() else {
        panic!("expected a slate for seat 1");
    };
    assert!(slate.len() > 10);
    assert!(
        slate
            .windows(2)
            .all(|w| w[0].removed_mass >= w[1].removed_mass),
        "best first"
    );
    let pick = &slate[2];
    s.submit(Response::Teach {
        direction: pick.direction.clone(),
        origin: pick.origin,
        preference: Preference::A,
        response_ms: Some(3000),
    })
    .unwrap();
    // Composed: any non-zero feature difference, normalised by the session.
    let events = s
        .submit(Response::Teach {
            direction: DVector::from_vec(vec![2.0, -1.0, 0.0, 0.5, 0.0]),
            origin: Origin::Composed,
            preference: Preference::B,
            response_ms: None,
        })
        .unwrap();
    assert!(events.iter().any(|e| matches!(
        e,
        Event::Answered {
            origin: Origin::Composed,
            ..
        }
    )));
    assert_eq!(s.learner().constraints().len(), 2);
    let err = s.submit(Response::Teach {
        direction: DVector::zeros(5),
        origin: Origin::Composed,
        preference: Preference::A,
        response_ms: None,
    });
    assert!(err.is_err(), "a zero feature difference is refused");
    // Simulated seats then play until the human seat is up again.
    s.run_simulated().unwrap();
    assert_eq!(s.current_seat(), Some(0));
    assert_eq!(s.round(), 7);
}

#[test]
fn any_seat_can_switch_between_human_and_simulated() {
    let mut s = Session::new(config(Condition::Mean)).unwrap();
    s.set_seat_kind(0, SeatKind::Simulated).unwrap();
    assert!(s.awaits_simulated());
    s.submit(Response::Simulated).unwrap();
    s.set_seat_kind(1, SeatKind::Human).unwrap();
    s.set_seat_kind(0, SeatKind::Human).unwrap();
    assert!(!s.awaits_simulated(), "seat 1 is human again");
    assert_eq!(
        s.set_seat_kind(7, SeatKind::Human),
        Err(SessionError::NoSeat(8))
    );
    for seat in 0..3 {
        s.set_seat_kind(seat, SeatKind::Simulated).unwrap();
    }
    s.run_simulated().unwrap();
    assert!(s.is_finished());
    assert_eq!(s.submit(Response::Simulated), Err(SessionError::Finished));
    assert_eq!(s.metrics().len(), 13);
}

#[test]
fn contradictory_answers_never_break_the_belief() {
    let mut s = Session::new(config(Condition::Evr)).unwrap();
    for round in 0..6 {
        let Pending::Answer { query, .. } = s.pending().clone() else {
            break;
        };
        // Always the answer against the target: a person who has it backwards.
        let pref = if (query.direction.dot(s.target()) >= 0.0) ^ (round % 3 == 2) {
            Preference::B
        } else {
            Preference::A
        };
        s.submit(Response::Answer {
            preference: pref,
            response_ms: None,
        })
        .unwrap();
        s.run_simulated().unwrap();
    }
    let w = s.learner().weights();
    assert!(w.iter().all(|w| w.is_finite() && *w >= 0.0));
    assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-9);
}
