//! Study data from a save: `tomteach inspect` (a short summary, the alignment and every
//! seat's model EMD recomputed from the saved beliefs), `tomteach export --csv` (one
//! row per event, for pandas or R) and `export --probes` (one row per probe answered,
//! [`probes_csv`]).
//!
//! # CSV columns
//!
//! Every row carries what a researcher needs to concatenate sessions: `session` (the
//! save's file name without `.json`, which its event log and host record share),
//! `scenario`, `condition`, `seed`; then `index` (the event's place in the history, from
//! 0), `event` (`turn_started`, `statement_sent`, `statement_withheld`, `query_posed`,
//! `answered`, `constraint_applied`, `round_completed`, `probe_put`, `probed`,
//! `finished`), `round` (0 is the prior; a probe's round, `T + 1` at the end), `seat`
//! (from 0, as in the event log and the host's record) and `seat_name`, `player` (`human`
//! or `simulated`, for answers and probes' answers), `source` (where a query came from:
//! `random`, `particle_pair`, `eigenvector`, `counterfactual`, `composed`; for a
//! statement, `mean` or `tom2`), `direction` (the oriented unit vector, numbers separated
//! by spaces), `answer` (`a`, `b`, `cant_tell`), `agrees_with_target` (`true`/`false`),
//! `response_ms`, `outcome` (`reweighted`, `resampled`, `regenerated`, `rejected`),
//! `recipient` (`learner`, or `model`: the model of the row's seat), for a statement its
//! seat's model error before and after it at the scoring resolution (`model_emd_before`,
//! `model_emd_after`) and as the reported metric measures it (`reported_emd_before`,
//! `reported_emd_after`, when the session reports every seat's), `alignment` (the
//! learner's `x̄·x*` after the event's round) and `model_emd_0` … `model_emd_{S-1}` (each
//! seat's model error after the round, by seat number). Empty cells mean "does not
//! apply".

use std::path::{Path, PathBuf};

use serde::Serialize;

use super::save::SaveFile;
use std::io::IsTerminal;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget};

use crate::core::belief::Belief;
use crate::core::reduction::{full_emd_seconds, full_model_error, model_error, EmdPoints};
use crate::core::transport::TransportSolver;
use crate::sim::probe::ProbeScore;
use crate::sim::probe_rows::{answer_text, asked, score_columns};
use crate::sim::session::{
    event_seat, fold_reported_emd, Event, Recipient, RoundMetrics, SeatKind, Session,
};

/// The reduction offset of recomputed EMDs for a save that does not record the offset of
/// its last measurement (older saves).
pub const RECOMPUTE_OFFSET: f64 = 0.5;

/// One seat in a summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeatSummary {
    pub name: String,
    pub kind: SeatKind,
    /// The recomputed model error (`None` without a model).
    pub model_emd: Option<f64>,
    pub resamples: Option<u64>,
    pub regenerations: Option<u64>,
    /// The probes this seat answered, and of its weights probes the mean model error the
    /// answers show and the mean the learner's model of the seat predicts (as saved).
    pub probes: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probe_emd: Option<ProbeEmd>,
}

/// The means of a seat's weights probes: measured (its answers) and modelled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ProbeEmd {
    pub measured: f64,
    pub modelled: Option<f64>,
}

/// The probes answered by seat `seat` in `history`, and its weights probes' means.
fn probes_of(history: &[Event], seat: usize) -> (usize, Option<ProbeEmd>) {
    let (mut count, mut measured, mut modelled) = (0, Vec::new(), Vec::new());
    for e in history {
        if let Event::Probed {
            seat: s,
            measured: m,
            modelled: o,
            ..
        } = e
        {
            if *s != seat {
                continue;
            }
            count += 1;
            if let ProbeScore::Weights { emd, .. } = m {
                measured.push(*emd);
            }
            if let Some(ProbeScore::Weights { emd, .. }) = o {
                modelled.push(*emd);
            }
        }
    }
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let emd = mean(&measured).map(|measured| ProbeEmd {
        measured,
        modelled: mean(&modelled),
    });
    (count, emd)
}

/// What `tomteach inspect` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub file: String,
    pub version: u64,
    pub scenario: String,
    pub condition: String,
    pub d: usize,
    pub particles: usize,
    pub rounds: usize,
    pub rounds_played: usize,
    pub finished: bool,
    pub seed: u64,
    pub emd_points: EmdPoints,
    /// The reduction offset of the recomputed EMDs: the session's own (that of its last
    /// measurement) by default, so they equal the saved values exactly.
    pub emd_offset: f64,
    /// `x̄·x*`, recomputed from the saved learner belief and target.
    pub alignment: f64,
    /// Each seat's `EMD(model ‖ learner)`, recomputed, in seat order.
    pub model_emd: Vec<Option<f64>>,
    /// The metrics as saved: the last round's alignment, and each seat's model error as
    /// the console last reported it (the last round's, or after a statement sent since).
    pub saved_alignment: Option<f64>,
    pub saved_model_emd: Vec<Option<f64>>,
    pub resamples: u64,
    pub regenerations: u64,
    pub rejected: u64,
    pub seats: Vec<SeatSummary>,
}

/// The full-belief EMD of one seat, with progress on stderr when it is expected to take over
/// a second: a spinner with the pivots, the mass still unplaced and the estimate when stderr
/// is a terminal, a line before and after otherwise.
fn full_with_progress(
    seat: &str,
    model: &Belief,
    learner: &Belief,
) -> Result<f64, crate::core::error::ModelError> {
    let live = |b: &Belief| b.weights().iter().filter(|&&w| w > 0.0).count();
    let (n, m) = (live(model), live(learner));
    let estimate = full_emd_seconds(n, m);
    if estimate <= 1.0 {
        return full_model_error(model, learner, &mut |_| {});
    }
    let what = format!("{seat}: exact EMD of {n} × {m} particles, about {estimate:.0} s estimated");
    let start = Instant::now();
    let result = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
        bar.set_message(what);
        let message = bar.message();
        let value = full_model_error(model, learner, &mut |p| {
            bar.set_message(format!(
                "{message} · {} pivots, {:.1}% of the mass unplaced, {:.0} s",
                p.pivots,
                100.0 * p.artificial,
                start.elapsed().as_secs_f64()
            ));
            bar.tick();
        });
        bar.finish_and_clear();
        value
    } else {
        crate::errln!("{what}");
        full_model_error(model, learner, &mut |_| {})
    };
    crate::errln!("{seat}: done in {:.1} s", start.elapsed().as_secs_f64());
    result
}

/// A summary whose EMDs could not be recomputed from the saved beliefs; names the save.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct SummaryError {
    pub path: PathBuf,
    #[source]
    pub source: crate::core::error::ModelError,
}

/// Summarises a loaded save, recomputing the EMDs with the session's own reduction (the
/// offset of its last measurement) and `points` (the session's setting unless overridden).
pub fn summarize(
    path: &Path,
    file: &SaveFile,
    session: &Session,
    points: Option<EmdPoints>,
) -> Result<Summary, SummaryError> {
    let points = points.unwrap_or(session.config().emd_points);
    let offset = session
        .metrics()
        .last()
        .and_then(|m| m.offset)
        .unwrap_or(RECOMPUTE_OFFSET);
    let mut solver = TransportSolver::new();
    let mut seats = Vec::new();
    for (i, seat) in session.seats().iter().enumerate() {
        let model_emd = match &seat.model {
            Some(m) => Some(
                if points == EmdPoints::Full {
                    full_with_progress(&seat.spec.name, m, session.learner())
                } else {
                    model_error(m, session.learner(), points, offset, &mut solver)
                }
                .map_err(|source| SummaryError {
                    path: path.to_path_buf(),
                    source,
                })?,
            ),
            None => None,
        };
        let (probes, probe_emd) = probes_of(session.history(), i);
        seats.push(SeatSummary {
            name: seat.spec.name.clone(),
            kind: seat.spec.kind,
            model_emd,
            resamples: seat.model.as_ref().map(|m| m.counters().resamples),
            regenerations: seat.model.as_ref().map(|m| m.counters().regenerations),
            probes,
            probe_emd,
        });
    }
    let c = session.config();
    let last = session.metrics().last();
    let counters = session.learner().counters();
    let mut saved_model_emd = Vec::new();
    for event in session.history() {
        fold_reported_emd(&mut saved_model_emd, event);
    }
    Ok(Summary {
        file: path.display().to_string(),
        version: file.version,
        scenario: file.scenario.name.clone(),
        condition: c.condition.name().into(),
        d: c.d,
        particles: c.particles,
        rounds: c.rounds,
        rounds_played: session.round().saturating_sub(1).min(c.rounds),
        finished: session.is_finished(),
        seed: c.seed,
        emd_points: points,
        emd_offset: offset,
        alignment: session.learner().alignment(session.target()),
        model_emd: seats.iter().map(|s| s.model_emd).collect(),
        saved_alignment: last.map(|m| m.alignment),
        saved_model_emd,
        resamples: counters.resamples,
        regenerations: counters.regenerations,
        rejected: counters.rejected,
        seats,
    })
}

fn emd_text(v: Option<f64>) -> String {
    v.map_or_else(|| "—".into(), |x| format!("{x:.4}"))
}

/// The human-readable summary.
pub fn summary_text(s: &Summary) -> String {
    let mut out = format!(
        "{}: tomteach save, format version {}\n\
         scenario {} · {} · d = {} · N = {} · seed {}\n\
         rounds played: {} of {}{}\n\
         alignment x̄·x*: {:.4} (recomputed; saved {})\n\
         learner: {} resamples, {} regenerations, {} rejected constraints\n\
         model EMD per seat (recomputed with {} points, reduction offset {:.4}; saved):\n",
        s.file,
        s.version,
        s.scenario,
        s.condition,
        s.d,
        s.particles,
        s.seed,
        s.rounds_played,
        s.rounds,
        if s.finished { " (finished)" } else { "" },
        s.alignment,
        s.saved_alignment
            .map_or_else(|| "—".into(), |a| format!("{a:.4}")),
        s.resamples,
        s.regenerations,
        s.rejected,
        match s.emd_points {
            EmdPoints::Reduced(n) => n.to_string(),
            EmdPoints::Full => "all".into(),
        },
        s.emd_offset,
    );
    for (i, seat) in s.seats.iter().enumerate() {
        let kind = match seat.kind {
            SeatKind::Human => "person",
            SeatKind::Simulated => "simulated",
        };
        out.push_str(&format!(
            "  {} {:<12} {:<9} {}; saved {}",
            i + 1,
            seat.name,
            kind,
            emd_text(seat.model_emd),
            emd_text(s.saved_model_emd.get(i).copied().flatten())
        ));
        if let (Some(r), Some(g)) = (seat.resamples, seat.regenerations) {
            out.push_str(&format!("  ({r} resamples, {g} regenerations)"));
        }
        out.push('\n');
    }
    if s.seats.iter().any(|seat| seat.probes > 0) {
        out.push_str(
            "probes answered per seat (weights: mean model error the answers show; modelled):\n",
        );
        for (i, seat) in s.seats.iter().enumerate() {
            let weights = seat.probe_emd.map_or_else(String::new, |e| {
                format!(" · weights {:.4}; {}", e.measured, emd_text(e.modelled))
            });
            out.push_str(&format!(
                "  {} {:<12} {}{weights}\n",
                i + 1,
                seat.name,
                seat.probes
            ));
        }
    }
    out
}

/// The name serde gives a unit variant (`counterfactual`, `cant_tell`), as the CSVs write it.
pub(crate) fn name<T: Serialize>(v: &T) -> String {
    match serde_json::to_value(v) {
        Ok(serde_json::Value::String(s)) => s,
        _ => String::new(),
    }
}

/// The columns before the seats' model errors, in order (see the module docs).
pub const CSV_COLUMNS: [&str; 22] = [
    "session",
    "scenario",
    "condition",
    "seed",
    "index",
    "event",
    "round",
    "seat",
    "seat_name",
    "player",
    "source",
    "direction",
    "answer",
    "agrees_with_target",
    "response_ms",
    "outcome",
    "recipient",
    "model_emd_before",
    "model_emd_after",
    "reported_emd_before",
    "reported_emd_after",
    "alignment",
];

/// The session id of a save in the export: its file name without `.json`
/// (`session-1765670000`), the name its event log and host record share.
pub fn session_id(path: &Path) -> String {
    path.file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned())
}

/// The CSV of every event in the save at `path`, columns as in the module docs.
pub fn events_csv(path: &Path, file: &SaveFile) -> Result<Vec<u8>, csv::Error> {
    let seats = file.state.seats.len();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header: Vec<String> = CSV_COLUMNS.iter().map(|s| s.to_string()).collect();
    header.extend((0..seats).map(|i| format!("model_emd_{i}")));
    w.write_record(&header)?;
    let col = |name: &str| {
        CSV_COLUMNS
            .iter()
            .position(|c| *c == name)
            .expect("a CSV column")
    };
    let metrics = |round: usize| -> Option<&RoundMetrics> {
        file.state.metrics.iter().find(|m| m.round == round)
    };
    let vector = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    };
    let number = |v: Option<f64>| v.map_or_else(String::new, |x| x.to_string());
    let session = session_id(path);
    let settings = &file.state.settings;
    for (index, event) in file.state.history.iter().enumerate() {
        let mut row = vec![String::new(); header.len()];
        let mut set = |name: &str, value: String| row[col(name)] = value;
        set("session", session.clone());
        set("scenario", file.scenario.name.clone());
        set("condition", settings.condition.name().to_string());
        set("seed", settings.seed.to_string());
        set("index", index.to_string());
        set("event", event_name(event));
        if let Some(seat) = event_seat(event) {
            set("seat", seat.to_string());
            let name = file.state.seats.get(seat).map(|s| s.spec.name.clone());
            set("seat_name", name.unwrap_or_default());
        }
        let round = match event {
            Event::TurnStarted { round, .. } | Event::StatementWithheld { round, .. } => {
                Some(*round)
            }
            Event::StatementSent {
                round,
                statement,
                outcome,
                model_emd_before,
                model_emd_after,
                reported_emd_before,
                reported_emd_after,
                ..
            } => {
                set("source", name(&statement.kind));
                set("direction", vector(statement.direction.as_slice()));
                set("outcome", name(outcome));
                set("recipient", "model".into());
                set("model_emd_before", model_emd_before.to_string());
                set("model_emd_after", model_emd_after.to_string());
                set("reported_emd_before", number(*reported_emd_before));
                set("reported_emd_after", number(*reported_emd_after));
                Some(*round)
            }
            Event::QueryPosed { round, query, .. } => {
                set("source", name(&query.origin));
                set("direction", vector(query.direction.as_slice()));
                Some(*round)
            }
            Event::Answered {
                round,
                kind,
                preference,
                origin,
                direction,
                agrees_with_target,
                response_ms,
                ..
            } => {
                set("player", name(kind));
                set("source", name(origin));
                set(
                    "direction",
                    direction
                        .as_ref()
                        .map_or_else(String::new, |d| vector(d.as_slice())),
                );
                set("answer", name(preference));
                set(
                    "agrees_with_target",
                    agrees_with_target.map_or_else(String::new, |a| a.to_string()),
                );
                set(
                    "response_ms",
                    response_ms.map_or_else(String::new, |r| r.to_string()),
                );
                Some(*round)
            }
            Event::ConstraintApplied {
                round,
                recipient,
                outcome,
            } => {
                set("outcome", name(outcome));
                let to = match recipient {
                    Recipient::Learner => "learner",
                    Recipient::Model(_) => "model",
                };
                set("recipient", to.into());
                Some(*round)
            }
            Event::RoundCompleted(m) => Some(m.round),
            // When and whose: the answer and its scores are in the event log.
            Event::ProbePut { probe } => Some(probe.round),
            Event::Probed {
                round,
                simulated,
                response_ms,
                ..
            } => {
                set(
                    "player",
                    if *simulated { "simulated" } else { "human" }.into(),
                );
                set(
                    "response_ms",
                    response_ms.map_or_else(String::new, |r| r.to_string()),
                );
                Some(*round)
            }
            Event::Finished { .. } => None,
        };
        if let Some(r) = round {
            set("round", r.to_string());
            if let Some(m) = metrics(r) {
                set("alignment", m.alignment.to_string());
                for (i, e) in m.model_emd.iter().enumerate().take(seats) {
                    row[CSV_COLUMNS.len() + i] = number(*e);
                }
            }
        }
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

/// The columns of `tomteach export --probes`, in order (README, *A session's data*).
pub const PROBE_COLUMNS: [&str; 25] = [
    "session",
    "scenario",
    "condition",
    "seed",
    "index",
    "round",
    "seat",
    "seat_name",
    "moment",
    "kind",
    "pairs",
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
    "player",
    "response_ms",
    "after_reconnect",
];

/// The CSV of every probe answered in the save at `path`, one row per `probed` event, in
/// the order of the history (`index` is its place there): the probe, a prediction's
/// `pairs` as asked (A − B, numbers separated by spaces, pairs by `;`), the answer as
/// `sim`'s `probes.csv` writes it, the scores against the learner's belief
/// (`measured_*`) and of the answer the learner's model of that teacher gives
/// (`modelled_*`), and who answered. Seats from 0, as in the event CSV.
pub fn probes_csv(path: &Path, file: &SaveFile) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(PROBE_COLUMNS)?;
    let settings = &file.state.settings;
    let number = |v: Option<f64>| v.map_or_else(String::new, |x| x.to_string());
    let history = &file.state.history;
    for (index, event) in history.iter().enumerate() {
        let Event::Probed {
            round,
            seat,
            at,
            answer,
            measured,
            modelled,
            simulated,
            response_ms,
            after_reconnect,
        } = event
        else {
            continue;
        };
        let put = asked(history, index);
        let pairs = put.map_or_else(String::new, |p| {
            let pair = |q: &Vec<f64>| {
                q.iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            p.pairs.iter().map(pair).collect::<Vec<_>>().join(";")
        });
        let name = file.state.seats.get(*seat).map(|s| s.spec.name.clone());
        let mut row = vec![
            session_id(path),
            file.scenario.name.clone(),
            settings.condition.name().to_string(),
            settings.seed.to_string(),
            index.to_string(),
            round.to_string(),
            seat.to_string(),
            name.unwrap_or_default(),
            at.to_string(),
            answer.kind().name().to_string(),
            pairs,
            answer_text(answer),
        ];
        row.extend(score_columns(Some(measured)).map(number));
        row.extend(score_columns(modelled.as_ref()).map(number));
        row.push(if *simulated { "simulated" } else { "human" }.into());
        row.push(response_ms.map_or_else(String::new, |r| r.to_string()));
        row.push(after_reconnect.to_string());
        w.write_record(&row)?;
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

fn event_name(event: &Event) -> String {
    match serde_json::to_value(event) {
        Ok(v) => v["event"].as_str().unwrap_or_default().to_string(),
        Err(_) => String::new(),
    }
}
