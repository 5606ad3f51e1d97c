//! Probes in a session (`sim::probe`, `Session::probe_up`): put at the schedule's moments,
//! answered by a person through the rulebook or by a simulated teacher from its model,
//! scored against the learner beside the learner's model of that teacher; they change
//! nothing else, survive a save, and are never shown to another seat.

use tomteach::core::probe::point_mass_emd;
use tomteach::core::reduction::EmdPoints;
use tomteach::sim::probe::{Moment, ProbeAnswer, ProbeKind, ProbeScore, Schedule};
use tomteach::sim::session::{
    Acted, Actor, Event, Intent, Preference, Refusal, SeatSpec, SessionView, Viewer,
};
use tomteach::sim::{Condition, Session, SessionConfig};

fn config(condition: Condition, probes: &str, ana: SeatSpec) -> SessionConfig {
    let mut c = SessionConfig {
        d: 3,
        particles: 60,
        rounds: 6,
        rounds_per_turn: 2,
        budget: 1,
        emd_points: EmdPoints::Reduced(20),
        seats: vec![ana, SeatSpec::simulated("T2")],
        probes: probes.parse().unwrap(),
        ..SessionConfig::paper(condition)
    };
    c.statement.scoring_points = EmdPoints::Reduced(20);
    c
}

fn simulated(condition: Condition, probes: &str) -> Session {
    let mut s = Session::new(config(condition, probes, SeatSpec::simulated("T1"))).unwrap();
    s.run_simulated().unwrap();
    assert!(s.is_finished());
    s
}

/// Every event but the probes'.
fn without_probes(events: &[Event]) -> Vec<Event> {
    (events.iter())
        .filter(|e| !matches!(e, Event::ProbePut { .. } | Event::Probed { .. }))
        .cloned()
        .collect()
}

#[test]
fn probes_change_no_step_of_the_session() {
    for condition in [Condition::Tom2, Condition::Mean, Condition::Evr] {
        let schedule = "weights@handoff,ranking@every:3,prediction@end,weights@statement";
        let probed = simulated(condition, schedule);
        let plain = simulated(condition, "");
        assert_eq!(
            without_probes(probed.history()),
            plain.history(),
            "{condition:?}"
        );
        assert_eq!(probed.metrics(), plain.metrics());
        assert_eq!(probed.learner(), plain.learner());
        let put: Vec<(usize, usize, ProbeKind, Moment)> = (probed.history().iter())
            .filter_map(|e| match e {
                Event::ProbePut { probe } => Some((probe.round, probe.seat, probe.kind, probe.at)),
                _ => None,
            })
            .collect();
        // Turns of two rounds: T1 plays 1–2 and 5–6, T2 3–4. Round 3 is also
        // every:3's, whose ranking comes after the hand-off's weights; a statement's weights
        // probe would be a second weights probe at the same start, so it is not put twice.
        // At the end every seat gets the prediction.
        let (w, r, p) = (
            ProbeKind::Weights,
            ProbeKind::Ranking,
            ProbeKind::Prediction,
        );
        assert_eq!(
            put,
            vec![
                (1, 0, w, Moment::Handoff),
                (3, 1, w, Moment::Handoff),
                (3, 1, r, Moment::Every(3)),
                (5, 0, w, Moment::Handoff),
                (6, 0, r, Moment::Every(3)),
                (7, 0, p, Moment::End),
                (7, 1, p, Moment::End),
            ],
            "{condition:?}"
        );
        let answered = (probed.history().iter())
            .filter(|e| {
                matches!(
                    e,
                    Event::Probed {
                        simulated: true,
                        ..
                    }
                )
            })
            .count();
        assert_eq!(answered, put.len());
        // The session says it finished only once the last probe is answered.
        assert!(matches!(
            probed.history().last(),
            Some(Event::Finished { .. })
        ));
        // The learner keeps a model of each teacher in the teacher conditions only.
        let modelled = (probed.history().iter()).any(|e| {
            matches!(
                e,
                Event::Probed {
                    modelled: Some(_),
                    ..
                }
            )
        });
        assert_eq!(modelled, condition != Condition::Evr, "{condition:?}");
    }
}

#[test]
fn a_statement_probe_comes_when_a_statement_was_just_sent() {
    let s = simulated(Condition::Tom2, "ranking@statement");
    let sent: Vec<(usize, usize)> = (s.history().iter())
        .filter_map(|e| match e {
            Event::StatementSent { round, seat, .. } => Some((*round, *seat)),
            _ => None,
        })
        .collect();
    let probed: Vec<(usize, usize)> = (s.history().iter())
        .filter_map(|e| match e {
            Event::ProbePut { probe } => Some((probe.round, probe.seat)),
            _ => None,
        })
        .collect();
    let mut once = sent.clone();
    once.dedup();
    assert!(!once.is_empty(), "ToM-2 sent statements");
    assert_eq!(probed, once);
}

fn ana() -> SeatSpec {
    SeatSpec::human("Ana", Some(8.0))
}

fn weights(w: &[f64]) -> ProbeAnswer {
    ProbeAnswer::Weights {
        weights: w.to_vec(),
    }
}

fn probe(answer: ProbeAnswer, number: Option<usize>) -> Intent {
    Intent::Probe {
        answer,
        response_ms: Some(2400),
        probe: number,
        after_reconnect: false,
    }
}

#[test]
fn a_persons_probe_is_answered_first_and_scored_against_the_learner_and_its_model() {
    let mut s = Session::new(config(Condition::Tom2, "weights@handoff", ana())).unwrap();
    let up = s.probe_up().cloned().expect("Ana's hand-off probe");
    assert_eq!(
        (up.number, up.seat, up.kind, up.round),
        (1, 0, ProbeKind::Weights, 1)
    );
    assert_eq!(s.current_seat(), Some(0));
    let code = |s: &mut Session, actor, intent| s.act(actor, intent).unwrap_err().code();
    let before = s.snapshot();
    // Not before the hand-off card; not from another seat; not a step of the round; not
    // a probe of another kind, length or number.
    let good = probe(weights(&[0.5, -0.5, 1.0]), Some(1));
    assert_eq!(code(&mut s, Actor::Seat(0), good.clone()), "handoff_unread");
    s.act(Actor::Seat(0), Intent::Ready).unwrap();
    assert_eq!(code(&mut s, Actor::Seat(1), good.clone()), "not_your_turn");
    let pick = Intent::Pick {
        index: 0,
        preference: Preference::A,
        response_ms: None,
        given: Default::default(),
    };
    assert_eq!(code(&mut s, Actor::Seat(0), pick.clone()), "probe_up");
    let ranking = ProbeAnswer::Ranking {
        ranks: vec![1, 2, 3],
    };
    assert_eq!(
        code(&mut s, Actor::Seat(0), probe(ranking, None)),
        "bad_probe"
    );
    let short = probe(weights(&[0.5, 1.0]), None);
    assert_eq!(code(&mut s, Actor::Seat(0), short), "bad_probe");
    let zero = probe(weights(&[0.0; 3]), None);
    assert_eq!(code(&mut s, Actor::Seat(0), zero), "bad_probe");
    let stale = probe(weights(&[0.5, -0.5, 1.0]), Some(7));
    assert_eq!(
        s.act(Actor::Seat(0), stale).unwrap_err(),
        Refusal::StaleProbe {
            typed_for: 7,
            now: 1
        }
    );
    assert_eq!(
        code(&mut s, Actor::Experimenter, Intent::Simulate),
        "persons_step"
    );
    assert_eq!(s.snapshot(), before, "every refusal changed nothing");
    // The answer: ŵ = (0.5, −0.5, 1)/‖·‖ against the learner, beside the model's mean.
    let Ok(Acted::Events(events)) = s.act(Actor::Seat(0), good) else {
        panic!()
    };
    let norm = (0.25f64 + 0.25 + 1.0).sqrt();
    let w = [0.5 / norm, -0.5 / norm, 1.0 / norm];
    let Event::Probed {
        measured: ProbeScore::Weights { emd, .. },
        modelled: Some(ProbeScore::Weights { emd: modelled, .. }),
        simulated,
        response_ms,
        ..
    } = &events[0]
    else {
        panic!("{events:?}")
    };
    assert_eq!(*emd, point_mass_emd(&w, s.learner()));
    let model = s.seats()[0].model.as_ref().unwrap();
    let mean = model.mean() / model.mean().norm();
    assert!((modelled - point_mass_emd(mean.as_slice(), s.learner())).abs() < 1e-12);
    assert_eq!((*simulated, *response_ms), (false, Some(2400)));
    assert!(s.probe_up().is_none());
    assert_eq!(
        code(&mut s, Actor::Seat(0), probe(weights(&[1.0; 3]), None)),
        "no_probe"
    );
    // Then the round's step, as without the probe.
    s.act(Actor::Seat(0), pick).unwrap();
    assert_eq!(s.round(), 2);
}

#[test]
fn a_probe_up_survives_a_save_and_is_answered_after_it_as_before() {
    let mut s = Session::new(config(Condition::Mean, "prediction@handoff", ana())).unwrap();
    let state = s.snapshot();
    let json = serde_json::to_string(&state).unwrap();
    assert!(
        json.contains(r#""probes":"prediction@handoff""#),
        "the settings say so"
    );
    let mut resumed = Session::restore(serde_json::from_str(&json).unwrap()).unwrap();
    assert_eq!(resumed.probe_up(), s.probe_up());
    let pairs = s.probe_up().unwrap().pairs.len();
    let answer = ProbeAnswer::Prediction {
        choices: vec![
            tomteach::sim::probe::Predicted {
                a: true,
                confidence: 70
            };
            pairs
        ],
    };
    for session in [&mut s, &mut resumed] {
        session
            .act(Actor::Experimenter, probe(answer.clone(), Some(1)))
            .unwrap();
    }
    assert_eq!(resumed.snapshot(), s.snapshot());
    // A save without probes writes none of their fields: saves read and write as before.
    let plain = Session::new(config(Condition::Mean, "", ana())).unwrap();
    let json = serde_json::to_string(&plain.snapshot()).unwrap();
    assert!(!json.contains("probe"), "{json}");
}

#[test]
fn another_seats_probe_is_not_in_its_view() {
    let mut c = config(Condition::Tom2, "weights@end", ana());
    c.seats[1] = SeatSpec::human("Ben", Some(8.0));
    c.rounds = 1;
    let mut s = Session::new(c).unwrap();
    s.act(Actor::Seat(0), Intent::Ready).unwrap();
    let pick = Intent::Pick {
        index: 0,
        preference: Preference::A,
        response_ms: None,
        given: Default::default(),
    };
    s.act(Actor::Seat(0), pick).unwrap();
    // The end: Ana's probe first, then Ben's; neither is finished yet.
    assert!(!s.is_finished());
    let view = SessionView::of(&s);
    assert_eq!(view.probe.as_ref().map(|p| p.seat), Some(0));
    let ben = view.seen_by(Viewer::Seat(1, Default::default()));
    assert_eq!(ben.probe, None);
    // Ben waits on Ana, as on her step; his session is not over yet.
    assert_eq!(ben.pending, tomteach::sim::Pending::Hidden { seat: 0 });
    assert!(!ben.finished());
    let json = serde_json::to_string(&ben).unwrap();
    assert!(!json.contains("probe"), "{json}");
    assert!(view
        .seen_by(Viewer::Seat(0, Default::default()))
        .probe
        .is_some());
    // An end probe needs no hand-off card.
    s.act(Actor::Seat(0), probe(weights(&[1.0, 0.0, 0.0]), None))
        .unwrap();
    assert_eq!(s.probe_up().map(|p| p.seat), Some(1));
    s.act(Actor::Seat(1), probe(weights(&[0.0, 1.0, 0.0]), None))
        .unwrap();
    assert!(s.is_finished());
}

#[test]
fn a_schedule_that_cannot_be_read_says_why() {
    let bad: Result<Schedule, _> = "weights@lunch".parse();
    assert!(bad
        .unwrap_err()
        .to_string()
        .contains("handoff, statement, every:K"));
    let json = r#""weights@handoff,ranking@sometimes""#;
    let e = serde_json::from_str::<Schedule>(json)
        .unwrap_err()
        .to_string();
    assert!(e.contains("'sometimes' is not a moment"), "{e}");
}
