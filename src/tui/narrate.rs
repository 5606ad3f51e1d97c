//! The "what just happened" line of demo mode: one step's events in plain words — who
//! taught, what the learner's statement said, and how much each model error changed.

use crate::sim::probe::ProbeScore;
use crate::sim::session::{Event, Preference, RoundMetrics, SessionView};
use crate::sim::Condition;

/// The feature of `direction` with the largest difference, as "name +0.42".
fn strongest(direction: &[f64], names: &[String]) -> String {
    let Some((i, v)) = direction
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
    else {
        return String::new();
    };
    let name = names
        .get(i)
        .map_or_else(|| format!("f{}", i + 1), Clone::clone);
    format!("{name} {v:+.2}")
}

/// A probe's scores in words: what was asked, and the answer's score beside the score the
/// learner's model of that teacher predicts.
fn probe_words(measured: &ProbeScore, modelled: &Option<ProbeScore>) -> String {
    let number = |x: Option<f64>| x.map_or("—".to_string(), |x| format!("{x:.2}"));
    let (what, said, model) = match (measured, modelled) {
        (ProbeScore::Weights { emd, .. }, m) => (
            "what the learner thinks matters: model error",
            Some(*emd),
            m.and_then(|m| match m {
                ProbeScore::Weights { emd, .. } => Some(emd),
                _ => None,
            }),
        ),
        (ProbeScore::Ranking { tau }, m) => (
            "how the learner ranks the features: τ",
            *tau,
            m.and_then(|m| match m {
                ProbeScore::Ranking { tau } => tau,
                _ => None,
            }),
        ),
        (ProbeScore::Prediction { brier, .. }, m) => (
            "which the learner would choose: Brier",
            Some(*brier),
            m.and_then(|m| match m {
                ProbeScore::Prediction { brier, .. } => Some(brier),
                _ => None,
            }),
        ),
    };
    match model {
        Some(_) => format!(
            "{what} {} (the learner's model predicts {})",
            number(said),
            number(model)
        ),
        None => format!("{what} {}", number(said)),
    }
}

/// The metrics of round `round` and of the round before it.
fn around(view: &SessionView, round: usize) -> Option<(&RoundMetrics, &RoundMetrics)> {
    let now = view.metrics.iter().position(|m| m.round == round)?;
    Some((view.metrics.get(now.checked_sub(1)?)?, &view.metrics[now]))
}

/// One step's events in words (`None` when nothing worth saying happened). `names` are the
/// scenario's feature names.
pub fn narrate(events: &[Event], view: &SessionView, names: &[String]) -> Option<String> {
    let seat = |s: usize| {
        view.seats
            .get(s)
            .map_or("?".to_string(), |x| x.name.clone())
    };
    let mut parts: Vec<String> = Vec::new();
    for e in events {
        match e {
            Event::Answered {
                round,
                seat: s,
                preference,
                direction,
                ..
            } => {
                // In EVR the learner asks; in the teacher conditions the teacher picks.
                let verb = if view.condition == Condition::Evr {
                    "answered the learner's query"
                } else {
                    "taught"
                };
                let what = match (preference, direction) {
                    (Preference::CantTell, _) | (_, None) => "could not tell".to_string(),
                    (Preference::AboutEqual, _) => format!("{verb}: about equal"),
                    (_, Some(a)) => {
                        let a: Vec<f64> = a.iter().copied().collect();
                        format!("{verb}: prefers {}", strongest(&a, names))
                    }
                };
                let mut text = format!("round {round}: {} {what}", seat(*s));
                if let Some((before, after)) = around(view, *round) {
                    text.push_str(&format!(
                        "; alignment {:+.2} → {:+.2}",
                        before.alignment, after.alignment
                    ));
                    if let (Some(Some(b)), Some(Some(a))) =
                        (before.model_emd.get(*s), after.model_emd.get(*s))
                    {
                        text.push_str(&format!(", {}'s model error {b:.2} → {a:.2}", seat(*s)));
                    }
                }
                parts.push(text);
            }
            Event::StatementSent {
                seat: s,
                statement,
                model_emd_before,
                model_emd_after,
                reported_emd_before,
                reported_emd_after,
                ..
            } => {
                let (b, a) = match (reported_emd_before, reported_emd_after) {
                    (Some(b), Some(a)) => (*b, *a),
                    _ => (*model_emd_before, *model_emd_after),
                };
                let a_dir: Vec<f64> = statement.direction.iter().copied().collect();
                parts.push(format!(
                    "the learner told {} it prefers {}: {}'s model error {b:.2} → {a:.2}",
                    seat(*s),
                    strongest(&a_dir, names),
                    seat(*s)
                ));
            }
            Event::StatementWithheld { seat: s, .. } => {
                parts.push(format!("the learner stayed silent for {}", seat(*s)));
            }
            Event::Probed {
                seat: s,
                measured,
                modelled,
                ..
            } => parts.push(format!(
                "{} was asked {}",
                seat(*s),
                probe_words(measured, modelled)
            )),
            Event::Finished { rounds } => parts.push(format!("finished after {rounds} rounds")),
            _ => {}
        }
    }
    (!parts.is_empty()).then(|| parts.join(". "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::reduction::EmdPoints;
    use crate::sim::session::{Response, Session, SessionConfig};

    fn step(condition: Condition, steps: usize) -> String {
        let mut config = SessionConfig {
            d: 3,
            particles: 60,
            rounds: 6,
            emd_points: EmdPoints::Reduced(30),
            ..SessionConfig::paper(condition)
        };
        config.statement.scoring_points = EmdPoints::Reduced(30);
        let mut session = Session::new(config).unwrap();
        let mut events = Vec::new();
        for _ in 0..steps {
            events = session.submit(Response::Simulated).unwrap();
        }
        let names = ["a".to_string(), "b".into(), "c".into()];
        narrate(&events, &SessionView::of(&session), &names).unwrap()
    }

    #[test]
    fn a_step_in_words() {
        let evr = step(Condition::Evr, 1);
        assert!(
            evr.starts_with("round 1: T1 answered the learner's query: prefers "),
            "{evr}"
        );
        assert!(evr.contains("alignment "), "{evr}");
        // Round 2 ends T1's turn: T2's turn starts with the learner's statement.
        let mean = step(Condition::Mean, 2);
        assert!(mean.starts_with("round 2: T1 taught: prefers "), "{mean}");
        assert!(mean.contains("T1's model error"), "{mean}");
        assert!(
            mean.contains("the learner told T2 it prefers ")
                || mean.contains("the learner stayed silent for T2"),
            "{mean}"
        );
    }
}
