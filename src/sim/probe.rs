//! Probes of what a teacher believes the learner believes, and when they are put.
//!
//! The paper's variable is the teacher's model of the learner (§4, the explicit model
//! updated as in eqs. 3–4); with people that model is in their heads. A probe asks for it,
//! freeze-probe style (SAGAT: the learner's panes hidden while it is up), and changes no
//! belief. Three kinds:
//!
//! * **weights** — "what does the robot think matters, and which way?": a value from −1 to
//!   +1 per feature; the answer is the direction `ŵ = w/‖w‖` (all zero is refused);
//! * **ranking** — the features ordered by how much the robot thinks each matters: a rank
//!   per feature, 1 for the most, a permutation of `1..=d`;
//! * **prediction** — "which would the robot choose now?" for [`PREDICTION_PAIRS`] seeded
//!   pairs (A, B), each with a confidence from 50 to 100 %.
//!
//! Each answer is scored with the learner's own metric against the learner's belief
//! ([`crate::core::probe`]): the exact point-mass EMD and the angle to the mean, Kendall's
//! `τ_b` against the ranking by `|x̄ᵢ|`, accuracy and the Brier score against the learner's
//! own probability of each choice. Beside it ("modelled" against "measured") the same score
//! of the answer the explicit model the learner keeps of that teacher would give without
//! noise ([`model_answer`]): its mean direction, its ranking, its likelier choices at their
//! probabilities. A simulated teacher answers from its explicit model with noise scaled by
//! its rationality β ([`simulated_answer`]).
//!
//! When ([`Schedule`], written `KIND@WHEN,…`): `handoff` — as a teacher's turn starts,
//! after its hand-off card (their model as they come back to it); `statement` — as a turn
//! starts with a statement just made to that teacher; `every:K` — the teacher of every
//! K-th round, before its step; `end` — every teacher once after the last round.

use std::fmt;
use std::str::FromStr;

use nalgebra::DVector;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::core::belief::Belief;
use crate::core::probe::{
    angle_to_mean, choice_probability, kendall_tau, point_mass_emd, prediction_score,
};
use crate::core::sphere::uniform_point;

/// How many pairs a prediction probe asks about.
pub const PREDICTION_PAIRS: usize = 3;

/// What a probe asks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbeKind {
    Weights,
    Ranking,
    Prediction,
}

impl ProbeKind {
    pub const ALL: [ProbeKind; 3] = [
        ProbeKind::Weights,
        ProbeKind::Ranking,
        ProbeKind::Prediction,
    ];

    pub fn name(self) -> &'static str {
        match self {
            ProbeKind::Weights => "weights",
            ProbeKind::Ranking => "ranking",
            ProbeKind::Prediction => "prediction",
        }
    }
}

/// When a probe is put (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Moment {
    Handoff,
    Statement,
    Every(usize),
    End,
}

impl fmt::Display for Moment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Moment::Handoff => f.write_str("handoff"),
            Moment::Statement => f.write_str("statement"),
            Moment::Every(k) => write!(f, "every:{k}"),
            Moment::End => f.write_str("end"),
        }
    }
}

/// A probe schedule: each kind at each moment it is put, written
/// `weights@handoff,prediction@end,ranking@every:4` (empty: no probes).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Schedule(pub Vec<(ProbeKind, Moment)>);

/// A schedule that cannot be read: the entry and what to write instead.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScheduleError {
    #[error("'{0}' is not KIND@WHEN (e.g. weights@handoff)")]
    Shape(String),
    #[error("'{0}' is not a probe: write weights, ranking or prediction")]
    Kind(String),
    #[error("'{0}' is not a moment: write handoff, statement, every:K (K ≥ 1) or end")]
    Moment(String),
    #[error("'{0}' is listed twice")]
    Twice(String),
}

impl FromStr for Schedule {
    type Err = ScheduleError;

    fn from_str(s: &str) -> Result<Self, ScheduleError> {
        let mut out: Vec<(ProbeKind, Moment)> = Vec::new();
        for entry in s.split(',').map(str::trim).filter(|e| !e.is_empty()) {
            let (kind, at) = entry
                .split_once('@')
                .ok_or_else(|| ScheduleError::Shape(entry.to_string()))?;
            let kind = (ProbeKind::ALL.into_iter())
                .find(|k| k.name() == kind.trim())
                .ok_or_else(|| ScheduleError::Kind(kind.trim().to_string()))?;
            let at = at.trim();
            let moment = match at {
                "handoff" => Moment::Handoff,
                "statement" => Moment::Statement,
                "end" => Moment::End,
                _ => match at.strip_prefix("every:").map(str::parse::<usize>) {
                    Some(Ok(k)) if k >= 1 => Moment::Every(k),
                    _ => return Err(ScheduleError::Moment(at.to_string())),
                },
            };
            if out.contains(&(kind, moment)) {
                return Err(ScheduleError::Twice(entry.to_string()));
            }
            out.push((kind, moment));
        }
        Ok(Schedule(out))
    }
}

impl fmt::Display for Schedule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let entries: Vec<String> = (self.0.iter())
            .map(|(k, m)| format!("{}@{m}", k.name()))
            .collect();
        f.write_str(&entries.join(","))
    }
}

impl TryFrom<String> for Schedule {
    type Error = ScheduleError;
    fn try_from(s: String) -> Result<Self, ScheduleError> {
        s.parse()
    }
}

impl From<Schedule> for String {
    fn from(s: Schedule) -> String {
        s.to_string()
    }
}

impl Schedule {
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The kinds due at `moment`, in the schedule's order.
    pub fn due(&self, moment: Moment) -> impl Iterator<Item = ProbeKind> + '_ {
        (self.0.iter())
            .filter(move |(_, m)| *m == moment)
            .map(|(k, _)| *k)
    }
}

/// A probe put to a seat: what, when, in which round, and for a prediction its pairs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    /// The session's probes counted from 1 as they are put (an answer names it, so a key
    /// meant for one probe never answers the next).
    pub number: usize,
    pub seat: usize,
    pub kind: ProbeKind,
    pub at: Moment,
    /// The round it was put in (`rounds + 1` for one at the end).
    pub round: usize,
    /// A prediction's pairs as their differences A − B, at two decimals (the precision a
    /// screen shows, so the record is what was asked).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pairs: Vec<Vec<f64>>,
}

impl Probe {
    /// Probe `number`, of `kind` for `seat`; a prediction's pairs drawn uniformly on the sphere of
    /// dimension `d` from `rng`.
    pub fn new<R: Rng + ?Sized>(
        number: usize,
        seat: usize,
        kind: ProbeKind,
        at: Moment,
        round: usize,
        d: usize,
        rng: &mut R,
    ) -> Probe {
        let mut pairs = Vec::new();
        while kind == ProbeKind::Prediction && pairs.len() < PREDICTION_PAIRS {
            let p: Vec<f64> = (uniform_point(d, rng).iter())
                .map(|x| (x * 100.0).round() / 100.0)
                .collect();
            if p.iter().any(|x| *x != 0.0) {
                pairs.push(p);
            }
        }
        Probe {
            number,
            seat,
            kind,
            at,
            round,
            pairs,
        }
    }
}

/// One predicted choice: A or B, with a confidence from 50 to 100 (%).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Predicted {
    pub a: bool,
    pub confidence: u8,
}

/// A probe's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ProbeAnswer {
    /// A value from −1 to +1 per feature, in the scenario's order.
    Weights { weights: Vec<f64> },
    /// A rank per feature (1 = matters most), in the scenario's order.
    Ranking { ranks: Vec<usize> },
    /// A choice per pair, in the probe's order.
    Prediction { choices: Vec<Predicted> },
}

/// Why an answer does not answer the probe that is up.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Misfit {
    #[error("a {asked} probe is up, not a {given} one")]
    Kind {
        asked: &'static str,
        given: &'static str,
    },
    #[error("{len} values, one per feature ({d}) or pair is needed")]
    Length { len: usize, d: usize },
    #[error("each weight is from −1 to +1, and not all of them 0")]
    Weights,
    #[error("the ranks are not 1 to {d}, each once")]
    Permutation { d: usize },
    #[error("a confidence is from 50 to 100")]
    Confidence,
}

impl ProbeAnswer {
    pub fn kind(&self) -> ProbeKind {
        match self {
            ProbeAnswer::Weights { .. } => ProbeKind::Weights,
            ProbeAnswer::Ranking { .. } => ProbeKind::Ranking,
            ProbeAnswer::Prediction { .. } => ProbeKind::Prediction,
        }
    }

    /// Whether this answers `probe` in `d` features.
    pub fn check(&self, probe: &Probe, d: usize) -> Result<(), Misfit> {
        if self.kind() != probe.kind {
            return Err(Misfit::Kind {
                asked: probe.kind.name(),
                given: self.kind().name(),
            });
        }
        let length = |len: usize, want: usize| {
            (len == want)
                .then_some(())
                .ok_or(Misfit::Length { len, d: want })
        };
        match self {
            ProbeAnswer::Weights { weights } => {
                length(weights.len(), d)?;
                let inside = weights.iter().all(|w| w.is_finite() && w.abs() <= 1.0);
                if !inside || weights.iter().all(|w| *w == 0.0) {
                    return Err(Misfit::Weights);
                }
            }
            ProbeAnswer::Ranking { ranks } => {
                length(ranks.len(), d)?;
                let mut seen = vec![false; d];
                for &r in ranks {
                    match seen.get_mut(r.wrapping_sub(1)) {
                        Some(s) if !*s => *s = true,
                        _ => return Err(Misfit::Permutation { d }),
                    }
                }
            }
            ProbeAnswer::Prediction { choices } => {
                length(choices.len(), probe.pairs.len())?;
                if choices.iter().any(|c| !(50..=100).contains(&c.confidence)) {
                    return Err(Misfit::Confidence);
                }
            }
        }
        Ok(())
    }
}

/// An answer's score against a belief (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ProbeScore {
    /// The exact EMD between a point mass at `ŵ` and the belief, and the angle between
    /// `ŵ` and the belief's mean (radians; `None` for a belief with no mean direction).
    Weights { emd: f64, angle: Option<f64> },
    /// Kendall's `τ_b` against the ranking by `|x̄ᵢ|` (`None` when either ties every pair).
    Ranking { tau: Option<f64> },
    /// The share of pairs predicted right among those the belief does not hold even
    /// (`None` if it holds every pair even), and the mean Brier score.
    Prediction { accuracy: Option<f64>, brier: f64 },
}

/// The score of `answer` (checked against `probe`) against `belief`.
pub fn score(answer: &ProbeAnswer, probe: &Probe, belief: &Belief) -> ProbeScore {
    match answer {
        ProbeAnswer::Weights { weights } => {
            let norm = weights.iter().map(|w| w * w).sum::<f64>().sqrt();
            let w: Vec<f64> = weights.iter().map(|x| x / norm).collect();
            ProbeScore::Weights {
                emd: point_mass_emd(&w, belief),
                angle: angle_to_mean(&w, belief),
            }
        }
        ProbeAnswer::Ranking { ranks } => {
            // Rank 1 matters most: scored high, as |x̄ᵢ| is.
            let said: Vec<f64> = ranks.iter().map(|&r| -(r as f64)).collect();
            let held: Vec<f64> = belief.mean().iter().map(|x| x.abs()).collect();
            ProbeScore::Ranking {
                tau: kendall_tau(&said, &held),
            }
        }
        ProbeAnswer::Prediction { choices } => {
            let (mut right, mut counted, mut brier) = (0usize, 0usize, 0.0);
            for (c, pair) in choices.iter().zip(&probe.pairs) {
                let p_a = choice_probability(belief, pair);
                let (r, b) = prediction_score(c.a, f64::from(c.confidence) / 100.0, p_a);
                if let Some(r) = r {
                    counted += 1;
                    right += usize::from(r);
                }
                brier += b;
            }
            ProbeScore::Prediction {
                accuracy: (counted > 0).then(|| right as f64 / counted as f64),
                brier: brier / choices.len().max(1) as f64,
            }
        }
    }
}

/// The answer `model` gives to `probe` without noise: its mean direction (each weight
/// scaled so the largest is ±1), the ranking of `|x̄ᵢ|` (ties by feature order), its
/// likelier choice of each pair at its probability (whole percents, at least 50).
pub fn model_answer(probe: &Probe, model: &Belief) -> ProbeAnswer {
    answer_from(probe, &model.mean(), model)
}

/// A simulated teacher's answer to `probe` from its explicit `model`: [`model_answer`] of
/// the mean direction with Gaussian noise of standard deviation `1/β` on each component
/// (none for a noiseless teacher, `β` `None`), drawn from `rng`.
pub fn simulated_answer<R: Rng + ?Sized>(
    probe: &Probe,
    model: &Belief,
    rationality: Option<f64>,
    rng: &mut R,
) -> ProbeAnswer {
    let mut mean = model.mean();
    let norm = mean.norm();
    if norm > 0.0 {
        mean /= norm;
    }
    if let Some(beta) = rationality {
        for x in mean.iter_mut() {
            let e: f64 = StandardNormal.sample(rng);
            *x += e / beta;
        }
    }
    answer_from(probe, &mean, model)
}

/// The answer of a teacher who believes the learner's mean is `mean` (its predictions'
/// confidence from `model`'s own probability of the side `mean` picks).
fn answer_from(probe: &Probe, mean: &DVector<f64>, model: &Belief) -> ProbeAnswer {
    match probe.kind {
        ProbeKind::Weights => {
            let top = mean.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let weights = if top > 0.0 {
                mean.iter().map(|x| x / top).collect()
            } else {
                // A teacher with no direction in mind says the first feature matters.
                (0..mean.len())
                    .map(|i| f64::from(u8::from(i == 0)))
                    .collect()
            };
            ProbeAnswer::Weights { weights }
        }
        ProbeKind::Ranking => {
            let mut order: Vec<usize> = (0..mean.len()).collect();
            order.sort_by(|&i, &j| mean[j].abs().total_cmp(&mean[i].abs()).then(i.cmp(&j)));
            let mut ranks = vec![0; mean.len()];
            for (rank, &feature) in order.iter().enumerate() {
                ranks[feature] = rank + 1;
            }
            ProbeAnswer::Ranking { ranks }
        }
        ProbeKind::Prediction => {
            let choices = (probe.pairs.iter())
                .map(|pair| {
                    let a = mean.iter().zip(pair).map(|(x, d)| x * d).sum::<f64>() >= 0.0;
                    let p_a = choice_probability(model, pair);
                    let p = if a { p_a } else { 1.0 - p_a };
                    Predicted {
                        a,
                        confidence: (p * 100.0).round().clamp(50.0, 100.0) as u8,
                    }
                })
                .collect();
            ProbeAnswer::Prediction { choices }
        }
    }
}

#[cfg(test)]
mod tests;
