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
fn a_person_with_a_tie_band_may_answer_about_equal_and_one_without_may_not() {
    use tomteach::core::belief::Likelihood;
    // Without a band: refused, with the seat's name and the flag, and nothing changes.
    let mut s = Session::new(config(Condition::Evr)).unwrap();
    let (round, history) = (s.round(), s.history().len());
    let err = s
        .submit(Response::Answer {
            preference: Preference::AboutEqual,
            response_ms: None,
        })
        .unwrap_err();
    assert!(matches!(err, SessionError::PersonTie(_)), "{err:?}");
    assert!(
        err.to_string().contains("Ana") && err.to_string().contains("--tie"),
        "{err}"
    );
    assert_eq!((s.round(), s.history().len()), (round, history));
    assert!(s.learner().constraints().is_empty());
    // With one: "about equal" is the tie's likelihood, a side the banded one.
    let mut c = config(Condition::Evr);
    c.seats[0].tie = 0.1;
    c.human_tie = 0.1;
    let mut s = Session::new(c.clone()).unwrap();
    for (preference, tie) in [(Preference::AboutEqual, true), (Preference::A, false)] {
        while s.awaits_simulated() {
            s.submit(Response::Simulated).unwrap();
        }
        let Pending::Answer { query, .. } = s.pending().clone() else {
            panic!("expected a query for Ana");
        };
        let along = query.direction.dot(s.target());
        let events = s
            .submit(Response::Answer {
                preference,
                response_ms: None,
            })
            .unwrap();
        // Agreement with the target: inside Ana's own band for "about equal".
        let agrees = if tie { along.abs() < 0.1 } else { along >= 0.0 };
        assert_eq!(answers(&events)[0], (preference, Some(agrees)));
        let last = s.learner().constraints().last().unwrap();
        let expected = if tie {
            Likelihood::Tie {
                beta: 8.0,
                tie: 0.1,
            }
        } else {
            Likelihood::Banded {
                beta: 8.0,
                tie: 0.1,
            }
        };
        assert_eq!(last.likelihood, expected);
    }
    // The band is checked with the rest of the settings.
    for (tie, rationality) in [(1.0, Some(8.0)), (-0.1, Some(8.0)), (0.1, None)] {
        let mut bad = c.clone();
        bad.seats[0].tie = tie;
        bad.seats[0].rationality = rationality;
        let err = Session::new(bad).unwrap_err();
        assert!(matches!(err, SessionError::PersonTie(_)), "{tie}: {err:?}");
    }
    // A seat made a person mid-session gets the session's band.
    s.set_seat_kind(1, SeatKind::Human).unwrap();
    assert_eq!(s.seats()[1].spec.tie, 0.1);
    assert!(s.seats()[1].spec.can_tie());
    s.set_seat_kind(1, SeatKind::Simulated).unwrap();
    assert_eq!(s.seats()[1].spec.tie, 0.0);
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

/// The seat view is the session's rule: in study mode a seat sees its own statements, model
/// error and answers and no other seat's; the experimenter sees everything; the view crosses
/// a JSON boundary unchanged.
#[test]
fn a_seats_view_shows_only_its_own_statements_errors_and_answers() {
    use tomteach::sim::session::{SessionView, Shown, Viewer, Visible};
    let mut c = config(Condition::Tom2);
    c.seats = vec![SeatSpec::human("Ana", None), SeatSpec::human("Ben", None)];
    c.rounds_per_turn = 1;
    let mut s = Session::new(c).unwrap();
    let mut shown = Shown::default();
    shown.absorb(s.history(), &SessionView::of(&s));
    for _ in 0..4 {
        let Pending::Teach { slate, .. } = s.pending().clone() else {
            panic!("a teacher condition asks for a teaching query");
        };
        let events = s
            .submit(Response::Teach {
                direction: slate[0].direction.clone(),
                origin: slate[0].origin,
                preference: Preference::A,
                response_ms: Some(900),
            })
            .unwrap();
        shown.absorb(&events, &SessionView::of(&s));
    }
    let view = SessionView::of(&s);
    assert!(shown.inbox.iter().any(|i| i.seat == 0) && shown.inbox.iter().any(|i| i.seat == 1));
    let everyone = shown.visible(&view, Viewer::Everyone);
    assert_eq!(everyone.inbox.len(), shown.inbox.len());
    for seat in 0..2 {
        let v = shown.visible(&view, Viewer::of(Some(seat)));
        assert!(v.inbox.iter().all(|i| i.seat == seat));
        assert!(!v.inbox.is_empty());
        assert_eq!(v.model_emd[1 - seat], None);
        assert!(v.metrics.iter().all(|m| m.model_emd[1 - seat].is_none()));
        assert!(v
            .flash
            .as_ref()
            .is_none_or(|f| f.seat.is_none_or(|s| s == seat)));
        assert_eq!(v.step, view.current_seat() == Some(seat));
        let json = serde_json::to_string(&v).unwrap();
        assert_eq!(serde_json::from_str::<Visible>(&json).unwrap(), v);
        // What a joined terminal holds of it shows it the same again.
        let held = Shown::seen(v.clone(), None);
        assert_eq!(held.visible(&view, Viewer::of(Some(seat))), v);
    }
    // Seen whole, it is the session's own.
    let held = Shown::seen(everyone.clone(), None);
    assert_eq!(held.inbox, shown.inbox);
    // Round 5 is Ana's: Ben is shown whose step it is, not its slate; Ana sees it whole.
    assert_eq!(view.current_seat(), Some(0));
    let for_ben = view.seen_by(Viewer::of(Some(1)));
    assert_eq!(for_ben.pending, Pending::Hidden { seat: 0 });
    assert!(for_ben.metrics.iter().all(|m| m.model_emd[0].is_none()));
    assert_eq!(view.seen_by(Viewer::of(Some(0))).pending, view.pending);
    assert_eq!(view.seen_by(Viewer::Everyone), view);
    // The last answer was Ben's (round 4): his message, which Ana does not see.
    assert_eq!(everyone.flash.as_ref().and_then(|f| f.seat), Some(1));
    assert!(shown.visible(&view, Viewer::of(Some(0))).flash.is_none());
}

fn simulated(condition: Condition, budget: usize) -> SessionConfig {
    SessionConfig {
        budget,
        seats: vec![
            SeatSpec::simulated("T1"),
            SeatSpec::simulated("T2"),
            SeatSpec::simulated("T3"),
        ],
        ..config(condition)
    }
}

/// §3.3: an understanding statement is applied by the teacher to its model of the learner.
/// Over seeded mean and ToM-2 sessions, every round's events are replayed on copies of the
/// models from before it (the answer on the answering seat's model, each statement as a hard
/// cut on its recipient's): the result is every seat's model after the round, bit for bit.
/// So a statement changes exactly the model it is sent to (which the test also sees differ
/// from before), never another seat's and never the learner (which absorbs the answer alone).
#[test]
fn a_sent_statement_changes_the_model_it_is_sent_to_and_no_other() {
    use tomteach::core::belief::{Constraint, UpdateOutcome};
    use tomteach::sim::session::Recipient;
    for condition in [Condition::Mean, Condition::Tom2] {
        let mut s = Session::new(simulated(condition, 2)).unwrap();
        let mut sent = 0;
        while !s.is_finished() {
            let models: Vec<_> = s.seats().iter().map(|x| x.model.clone().unwrap()).collect();
            let learned = s.learner().constraints().len();
            let events = s.submit(Response::Simulated).unwrap();
            assert_eq!(s.learner().constraints().len(), learned + 1, "{condition}");
            let answer = s.learner().constraints().last().unwrap().clone();
            let mut expected = models.clone();
            let mut told = Vec::new();
            for e in &events {
                match e {
                    Event::ConstraintApplied {
                        recipient: Recipient::Model(seat),
                        ..
                    } => {
                        expected[*seat].absorb(&answer).unwrap();
                    }
                    Event::StatementSent {
                        seat,
                        statement,
                        outcome,
                        ..
                    } => {
                        assert_ne!(*outcome, UpdateOutcome::Rejected);
                        let cut = Constraint::hard(statement.direction.clone()).unwrap();
                        expected[*seat].absorb(&cut).unwrap();
                        told.push(*seat);
                        sent += 1;
                    }
                    _ => {}
                }
            }
            for (seat, want) in expected.iter().enumerate() {
                let got = s.seats()[seat].model.as_ref().unwrap();
                assert!(
                    got == want,
                    "{condition}, round {}: seat {seat}'s model is not its model before \
                     the round with the round's answer and statements applied",
                    s.round() - 1
                );
            }
            for seat in told {
                assert_ne!(
                    s.seats()[seat].model.as_ref(),
                    Some(&models[seat]),
                    "{condition}: seat {seat} was sent a statement and its model is as before"
                );
            }
        }
        assert!(sent >= 6, "{condition}: only {sent} statements sent");
    }
}

/// The per-turn invariant of §6 (Fig. 2b's budget `u`): at the start of every turn the
/// learner spends its whole budget, each of the `u` statements sent or withheld, and sends
/// none between turns. Checked on the rounds' metrics and on the events, for mean and
/// ToM-2 over several budgets (ToM-2 withholds once it has nothing left to correct, so both
/// kinds occur).
#[test]
fn statements_sent_plus_withheld_is_the_budget_at_every_turn() {
    let (mut sent, mut withheld) = (0, 0);
    for condition in [Condition::Mean, Condition::Tom2] {
        for budget in [0, 1, 3, 5] {
            let mut s = Session::new(simulated(condition, budget)).unwrap();
            s.run_simulated().unwrap();
            assert!(s.is_finished());
            let k = s.config().rounds_per_turn;
            for m in s.metrics().iter().skip(1) {
                let want = if (m.round - 1) % k == 0 { budget } else { 0 };
                assert_eq!(
                    m.statements_sent + m.statements_withheld,
                    want,
                    "{condition}, u = {budget}, round {}: {} sent, {} withheld",
                    m.round,
                    m.statements_sent,
                    m.statements_withheld
                );
            }
            // The events say the same, round by round.
            let mut per_round = vec![(0, 0); s.config().rounds + 1];
            for e in s.history() {
                match e {
                    Event::StatementSent { round, .. } => per_round[*round].0 += 1,
                    Event::StatementWithheld { round, .. } => per_round[*round].1 += 1,
                    _ => {}
                }
            }
            for m in s.metrics().iter().skip(1) {
                assert_eq!(
                    per_round[m.round],
                    (m.statements_sent, m.statements_withheld),
                    "{condition}, u = {budget}, round {}",
                    m.round
                );
                sent += m.statements_sent;
                withheld += m.statements_withheld;
            }
        }
    }
    assert!(sent > 0 && withheld > 0, "{sent} sent, {withheld} withheld");
}

/// §3.1: the answer orients the constraint. From one session state, answering B instead of
/// A applies the opposite cut `−a` (same likelihood) to the learner and, where there are
/// models, to the answering seat's, and removes `V(−a)` rather than `V(a)` — in every
/// condition, the paper's five and the other belief-only rules.
#[test]
fn answer_b_orients_the_cut_opposite_to_answer_a_in_every_condition() {
    for condition in Condition::EVERY {
        let mut s = Session::new(config(condition)).unwrap();
        // One answer first, so the state is not the prior.
        s.submit(answer_or_teach(&s, Preference::A)).unwrap();
        assert_eq!(s.current_seat(), Some(0), "{condition}: round 2 is Ana's");
        let before = s.learner().clone();
        let mut applied = Vec::new();
        for preference in [Preference::A, Preference::B] {
            let mut one = s.clone();
            let events = one.submit(answer_or_teach(&one, preference)).unwrap();
            let oriented = events.iter().find_map(|e| match e {
                Event::Answered { direction, .. } => direction.clone(),
                _ => None,
            });
            let constraint = one.learner().constraints().last().unwrap().clone();
            let off = (oriented.unwrap() - &constraint.direction).norm();
            assert!(
                off < 1e-12,
                "{condition}: the answer's cut is the applied one ({off})"
            );
            assert_eq!(
                one.metrics().last().unwrap().removed_mass,
                Some(before.removed_mass(&constraint.direction)),
                "{condition}"
            );
            if condition.teacher_guided() {
                let model = one.seats()[0].model.as_ref().unwrap();
                assert_eq!(
                    model.constraints().last(),
                    Some(&constraint),
                    "{condition}: the seat's model takes the constraint the learner took"
                );
            }
            applied.push(constraint);
        }
        let query = match s.pending() {
            Pending::Answer { query, .. } => query.direction.clone(),
            Pending::Teach { slate, .. } => slate[0].direction.clone(),
            other => panic!("{condition}: {other:?}"),
        };
        // (The session normalises the direction it is given: equal up to rounding.)
        let off = (&applied[0].direction - &query).norm();
        assert!(off < 1e-12, "{condition}: A keeps the query's side ({off})");
        assert_eq!(
            applied[1],
            applied[0].reversed(),
            "{condition}: B is A reversed"
        );
    }
}

/// Seat 1's answer `preference` to the pending step: to the learner's query, or the best of
/// its slate.
fn answer_or_teach(s: &Session, preference: Preference) -> Response {
    match s.pending() {
        Pending::Answer { .. } => Response::Answer {
            preference,
            response_ms: None,
        },
        Pending::Teach { slate, .. } => Response::Teach {
            direction: slate[0].direction.clone(),
            origin: slate[0].origin,
            preference,
            response_ms: None,
        },
        other => panic!("expected a step for seat 1, got {other:?}"),
    }
}

/// The model errors and the sampling floor of a round are solved in parallel, each with its
/// own solver: a seeded session whose every seat is measured gives the same events and the
/// same metrics, bit for bit, on one thread as on three.
#[test]
fn a_rounds_emds_are_the_same_on_one_thread_as_on_three() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut s = Session::new(SessionConfig {
                metric_scope: tomteach::sim::MetricScope::AllSeats,
                ..simulated(Condition::Tom2, 2)
            })
            .unwrap();
            while !s.is_finished() {
                s.submit(Response::Simulated).unwrap();
            }
            s
        })
    };
    let (one, three) = (run(1), run(3));
    let bits = |s: &Session| -> Vec<(Vec<Option<u64>>, u64)> {
        (s.metrics().iter())
            .map(|m| {
                let errors = m.model_emd.iter().map(|e| e.map(f64::to_bits)).collect();
                (errors, m.floor.to_bits())
            })
            .collect()
    };
    assert_eq!(bits(&one), bits(&three));
    assert_eq!(
        format!("{:?}", one.history()),
        format!("{:?}", three.history())
    );
    let measured = one
        .metrics()
        .last()
        .unwrap()
        .model_emd
        .iter()
        .flatten()
        .count();
    assert_eq!(measured, 3, "every seat is measured");
}
