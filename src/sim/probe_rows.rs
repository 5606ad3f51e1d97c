//! `probes.csv` (docs/contracts.md): one row per answered probe ([`Event::Probed`]) of every
//! run of a plan with a probe schedule (`sim … --probes`), beside `rounds.csv`, whose
//! columns stay as they are.
//!
//! A row names its run as `rounds.csv` does (the teacher's and the statement policy's
//! columns where the plan names them), then the probe: its round, seat (from 1), moment and
//! kind, the answer in one column, the scores against the learner's belief of the answer
//! (`measured_*`) and of the answer the learner's model of that teacher gives
//! (`modelled_*`; empty for EVR, which keeps no model), each empty where the kind has none,
//! and whether a simulated teacher answered. Numbers are written in their shortest
//! round-tripping form, as in `rounds.csv`, so a file read back gives the same bits.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::core::statement::StatementPolicy;

use super::condition::Condition;
use super::experiment::{Experiment, Plan, RoundRow, Run};
use super::probe::{Probe, ProbeAnswer, ProbeScore};
use super::report::ReportError;
use super::session::{Event, Session, SessionError};

/// One answered probe of one run. Its fields, in order, are the file's columns
/// ([`probe_columns`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeRow {
    pub experiment: Experiment,
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    pub budget: usize,
    pub trial: u64,
    /// The run's teacher, as in `rounds.csv` (columns only where the plan names teachers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_rationality: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_tie: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_skip: Option<f64>,
    /// The run's statement policy, as in `rounds.csv` (a column only where the plan names
    /// policies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statements: Option<String>,
    /// The round the probe was put in (`T + 1` for one at the end).
    pub round: usize,
    /// The seat probed, from 1.
    pub seat: usize,
    /// `handoff`, `statement`, `every:K` or `end`.
    pub moment: String,
    /// `weights`, `ranking` or `prediction`.
    pub kind: String,
    /// [`answer_text`].
    pub answer: String,
    pub measured_emd: Option<f64>,
    pub measured_angle: Option<f64>,
    pub measured_tau: Option<f64>,
    pub measured_accuracy: Option<f64>,
    pub measured_brier: Option<f64>,
    pub modelled_emd: Option<f64>,
    pub modelled_angle: Option<f64>,
    pub modelled_tau: Option<f64>,
    pub modelled_accuracy: Option<f64>,
    pub modelled_brier: Option<f64>,
    pub simulated: bool,
}

/// A score's five columns: EMD, angle, τ, accuracy, Brier (empty where the kind has none).
pub type Scores = [Option<f64>; 5];

pub fn score_columns(score: Option<&ProbeScore>) -> Scores {
    match score {
        None => [None; 5],
        Some(ProbeScore::Weights { emd, angle }) => [Some(*emd), *angle, None, None, None],
        Some(ProbeScore::Ranking { tau }) => [None, None, *tau, None, None],
        Some(ProbeScore::Prediction { accuracy, brier }) => {
            [None, None, None, *accuracy, Some(*brier)]
        }
    }
}

/// The probe that `history[index]` (a `probed` event) answers, as it was put: the last
/// `probe_put` before it of the same round, seat, moment and kind (`None` for any other
/// event, or a history that lost it).
pub fn asked(history: &[Event], index: usize) -> Option<&Probe> {
    let Some(Event::Probed {
        round,
        seat,
        at,
        answer,
        ..
    }) = history.get(index)
    else {
        return None;
    };
    history[..index].iter().rev().find_map(|e| match e {
        Event::ProbePut { probe }
            if probe.round == *round
                && probe.seat == *seat
                && probe.at == *at
                && probe.kind == answer.kind() =>
        {
            Some(probe)
        }
        _ => None,
    })
}

/// An answer in one column, `;`-joined: a weights answer's values (`1;-0.25;…`, in the
/// scenario's order, shortest round-tripping form), a ranking's ranks (`3;1;2;…`), a
/// prediction's choices with their confidence (`a:80;b:60;…`, in the probe's order).
pub fn answer_text(answer: &ProbeAnswer) -> String {
    let parts: Vec<String> = match answer {
        ProbeAnswer::Weights { weights } => weights.iter().map(|w| format!("{w}")).collect(),
        ProbeAnswer::Ranking { ranks } => ranks.iter().map(|r| r.to_string()).collect(),
        ProbeAnswer::Prediction { choices } => (choices.iter())
            .map(|c| format!("{}:{}", if c.a { "a" } else { "b" }, c.confidence))
            .collect(),
    };
    parts.join(";")
}

impl ProbeRow {
    /// The rows of every probe answered in `history`, in order, for `run` with the run's
    /// columns of `like` (any of its `rounds.csv` rows).
    pub fn of_history(run: &Run, like: &RoundRow, history: &[Event]) -> Vec<ProbeRow> {
        (history.iter())
            .filter_map(|e| match e {
                Event::Probed {
                    round,
                    seat,
                    at,
                    answer,
                    measured,
                    modelled,
                    simulated,
                    // A simulated teacher takes no time and never reconnects; `sim` has
                    // no person to time.
                    response_ms: _,
                    after_reconnect: _,
                } => {
                    let [me, ma, mt, mc, mb] = score_columns(Some(measured));
                    let [oe, oa, ot, oc, ob] = score_columns(modelled.as_ref());
                    Some(ProbeRow {
                        experiment: run.experiment,
                        condition: run.condition,
                        d: run.d,
                        particles: run.particles,
                        budget: run.budget,
                        trial: run.trial,
                        teacher_rationality: like.teacher_rationality,
                        teacher_tie: like.teacher_tie,
                        teacher_skip: like.teacher_skip,
                        statements: like.statements.clone(),
                        round: *round,
                        seat: seat + 1,
                        moment: at.to_string(),
                        kind: answer.kind().name().to_string(),
                        answer: answer_text(answer),
                        measured_emd: me,
                        measured_angle: ma,
                        measured_tau: mt,
                        measured_accuracy: mc,
                        measured_brier: mb,
                        modelled_emd: oe,
                        modelled_angle: oa,
                        modelled_tau: ot,
                        modelled_accuracy: oc,
                        modelled_brier: ob,
                        simulated: *simulated,
                    })
                }
                _ => None,
            })
            .collect()
    }
}

impl Plan {
    /// Whether the plan's sessions put probes (and its runs write `probes.csv` rows).
    pub fn probed(&self) -> bool {
        !self.settings.probes.is_empty()
    }

    /// Plays one run to the end and returns its rows, round 0 first, and the rows of the
    /// probes it put, in the order they were answered (none without a schedule).
    pub fn play_probed(&self, run: &Run) -> Result<(Vec<RoundRow>, Vec<ProbeRow>), SessionError> {
        let mut session = Session::new(self.session_config(run))?;
        session.run_simulated()?;
        let named = self.names_teachers().then(|| self.teacher_of(run));
        let policy = self.names_policies().then(|| {
            match (run.condition.statements(), self.policy_of(run)) {
                (None, _) => "none".to_string(),
                (Some(_), Some(p)) => p.to_string(),
                (Some(_), None) => StatementPolicy::Fixed(run.budget).to_string(),
            }
        });
        let rows: Vec<RoundRow> = (session.metrics().iter())
            .map(|m| RoundRow {
                statements: policy.clone(),
                ..RoundRow::new(run, m, named)
            })
            .collect();
        let probes = match rows.first() {
            Some(like) => ProbeRow::of_history(run, like, session.history()),
            None => Vec::new(),
        };
        Ok((rows, probes))
    }

    /// The columns of this plan's `probes.csv`.
    pub fn probe_columns(&self) -> Vec<&'static str> {
        probe_columns(self.names_teachers(), self.names_policies())
    }
}

/// The columns of `probes.csv`: the run's (with the teacher's and the policy's where the
/// plan names them), then the probe's.
pub fn probe_columns(teachers: bool, policies: bool) -> Vec<&'static str> {
    let mut c = vec![
        "experiment",
        "condition",
        "d",
        "particles",
        "budget",
        "trial",
    ];
    if teachers {
        c.extend(super::report::TEACHER_COLUMNS);
    }
    if policies {
        c.push(super::report::POLICY_COLUMN);
    }
    c.extend(PROBE_COLUMNS);
    c
}

/// The probe's own columns of `probes.csv`, after the run's.
pub const PROBE_COLUMNS: [&str; 16] = [
    "round",
    "seat",
    "moment",
    "kind",
    "answer",
    "measured_emd",
    "measured_angle",
    "measured_tau",
    "measured_accuracy",
    "measured_brier",
    "modelled_emd",
    "modelled_angle",
    "modelled_tau",
    "modelled_accuracy",
    "modelled_brier",
    "simulated",
];

fn csv_error(e: impl ToString) -> ReportError {
    ReportError::format(Path::new("probes.csv"), e.to_string())
}

/// Rows as CSV text under `columns` (the header alone when there are none).
pub fn probes_csv(rows: &[ProbeRow], columns: &[&str]) -> Result<Vec<u8>, ReportError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        w.write_record(columns).map_err(csv_error)?;
    }
    for row in rows {
        w.serialize(row).map_err(csv_error)?;
    }
    w.into_inner().map_err(csv_error)
}

/// Reads rows written by [`probes_csv`] under one of the headers [`probe_columns`] makes.
pub fn read_probe_rows(path: &Path) -> Result<Vec<ProbeRow>, ReportError> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| ReportError::format(path, e.to_string()))?;
    let headers = (reader.headers())
        .map_err(|e| ReportError::format(path, e.to_string()))?
        .clone();
    let known = [(false, false), (true, false), (false, true), (true, true)];
    if !(known.iter()).any(|&(t, p)| headers.iter().eq(probe_columns(t, p))) {
        return Err(ReportError::format(
            path,
            "not a tomteach probes file (unexpected columns)",
        ));
    }
    (reader.deserialize().enumerate())
        .map(|(i, r)| r.map_err(|e| ReportError::format(path, format!("row {}: {e}", i + 2))))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::probe::Predicted;

    #[test]
    fn answers_take_one_column_and_weights_keep_every_bit() {
        let w = 0.1f64 + 0.2;
        let weights = ProbeAnswer::Weights {
            weights: vec![1.0, -0.25, w],
        };
        let text = answer_text(&weights);
        assert_eq!(text, format!("1;-0.25;{w}"));
        let back: Vec<f64> = text.split(';').map(|x| x.parse().unwrap()).collect();
        assert_eq!(back[2].to_bits(), w.to_bits());
        let ranks = ProbeAnswer::Ranking {
            ranks: vec![3, 1, 2],
        };
        assert_eq!(answer_text(&ranks), "3;1;2");
        let choices = ProbeAnswer::Prediction {
            choices: vec![
                Predicted {
                    a: true,
                    confidence: 80,
                },
                Predicted {
                    a: false,
                    confidence: 60,
                },
            ],
        };
        assert_eq!(answer_text(&choices), "a:80;b:60");
    }

    #[test]
    fn each_kind_fills_its_own_score_columns() {
        let weights = ProbeScore::Weights {
            emd: 0.5,
            angle: None,
        };
        assert_eq!(
            score_columns(Some(&weights)),
            [Some(0.5), None, None, None, None]
        );
        let ranking = ProbeScore::Ranking { tau: Some(-1.0) };
        assert_eq!(
            score_columns(Some(&ranking)),
            [None, None, Some(-1.0), None, None]
        );
        let prediction = ProbeScore::Prediction {
            accuracy: Some(1.0),
            brier: 0.04,
        };
        assert_eq!(
            score_columns(Some(&prediction)),
            [None, None, None, Some(1.0), Some(0.04)]
        );
        assert_eq!(score_columns(None), [None; 5]);
    }

    /// A probed plan's rows serialise under the header [`Plan::probe_columns`] names (the
    /// one an empty file gets), and read back to the same rows.
    #[test]
    fn rows_write_the_planned_header_and_read_back() {
        let mut settings = Experiment::Fig2a.defaults();
        (settings.trials, settings.dims, settings.particles) = (1, vec![3], vec![60]);
        (settings.rounds, settings.emd_points) =
            (4, crate::core::reduction::EmdPoints::Reduced(20));
        settings.probes = "weights@handoff,ranking@every:2,prediction@end"
            .parse()
            .unwrap();
        settings.teacher_rationality = vec![Some(5.0)];
        let plan = Plan::new(Experiment::Fig2a, settings).unwrap();
        let run = plan
            .runs
            .iter()
            .find(|r| r.condition == Condition::Tom2)
            .unwrap();
        let (_, rows) = plan.play_probed(run).unwrap();
        assert!(rows.iter().any(|r| r.kind == "weights"));
        let text = probes_csv(&rows, &plan.probe_columns()).unwrap();
        let header = String::from_utf8(text.clone()).unwrap();
        let header = header.lines().next().unwrap().to_string();
        assert_eq!(header, plan.probe_columns().join(","));
        assert!(header.contains("teacher_rationality"), "{header}");
        let empty = probes_csv(&[], &plan.probe_columns()).unwrap();
        assert_eq!(String::from_utf8(empty).unwrap(), format!("{header}\n"));
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.csv");
        std::fs::write(&path, &text).unwrap();
        assert_eq!(read_probe_rows(&path).unwrap(), rows);
    }
}
