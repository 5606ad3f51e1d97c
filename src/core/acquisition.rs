//! Belief-only acquisition rules: how a learner that cannot see `x*` chooses its next
//! query from its own belief `B = {(x_i, w_i)}` (paper §4.1, Proposition 1 and Remark 1).
//!
//! Every rule but `thompson` and `random` scores the EVR candidate set
//! ([`evr_candidates`]: random directions, the top covariance eigenvectors, bisectors of
//! particle pairs), so the rules differ only in the score. Write `p_i(q) = P(q | x_i)` for
//! the answer `q ∈ {A, B, about equal}` under the teacher's response model
//! ([`super::response`]) and `p̄(q) = Σ_i w_i p_i(q)` for the belief's predicted answer.
//!
//! | rule | score of a candidate `a` | source |
//! |---|---|---|
//! | `evr` | `min(V(a), V(−a))`, the balanced cut (eq. 3) | the paper; Sadigh et al., RSS 2017 |
//! | `info-gain` | `I(q; x) = H(p̄) − Σ_i w_i H(p_i)`, the expected entropy reduction | Bıyık et al., CoRL 2019 |
//! | `volume-removal` | `E_q[1 − p̄(q)] = 1 − Σ_q p̄(q)²`, the expected removed mass | Sadigh et al., RSS 2017; Bıyık & Sadigh, CoRL 2018 |
//! | `disagreement` | `1 − Σ_q Σ_{k≠l} p_k(q) p_l(q) / (K(K−1))`: how often two of a committee of `K` = [`COMMITTEE`] belief samples answer differently | query by committee, Seung, Opper & Sompolinsky, COLT 1992 |
//! | `thompson` | none: two samples `x, y ~ B`, query `a = (x − y)/‖x − y‖`, the one comparison that separates them | double Thompson sampling, Wu & Liu, NeurIPS 2016 |
//! | `random` | none: `a` uniform on the sphere | the usual baseline |
//!
//! **Remark 1.** Under the noiseless oracle `p_i(A) = 1[a·x_i ≥ 0]`, so `p̄ = (1 − V(a),
//! V(a))` and `H(p_i) = 0`: information gain is the binary entropy `H(V(a))` and volume
//! removal `2 V(a)(1 − V(a))`. Both are strictly increasing in `min(V(a), V(−a))`, so
//! on one candidate set they pick EVR's balanced cut. A rule that does not see `x*` picks
//! `a` independently of it, which is why Proposition 1's `Θ(1/√d)` first-round gain binds
//! them all.
//!
//! The teacher's skip probability adds an answer that carries no information whatever
//! `x` is; it scales every rule's score by the same factor and is left out.

use std::fmt;
use std::str::FromStr;

use nalgebra::DVector;
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::belief::Belief;
use super::error::ModelError;
use super::query::{evr_candidates, select_evr, stack, Origin, QuerySettings, ScoredQuery};
use super::response::{entropy, ResponseModel};
use super::sphere::{normalize, uniform_point};

/// The committee size of `disagreement`.
pub const COMMITTEE: usize = 16;

/// Draws of a particle pair `thompson` makes before it falls back to a random direction
/// (a belief whose mass sits on one point has no pair to split).
const THOMPSON_DRAWS: usize = 64;

/// A belief-only acquisition rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AcquisitionRule {
    Evr,
    InfoGain,
    VolumeRemoval,
    Thompson,
    Disagreement,
    Random,
}

impl AcquisitionRule {
    pub const ALL: [AcquisitionRule; 6] = [
        AcquisitionRule::Evr,
        AcquisitionRule::InfoGain,
        AcquisitionRule::VolumeRemoval,
        AcquisitionRule::Thompson,
        AcquisitionRule::Disagreement,
        AcquisitionRule::Random,
    ];

    pub fn name(self) -> &'static str {
        match self {
            AcquisitionRule::Evr => "evr",
            AcquisitionRule::InfoGain => "info-gain",
            AcquisitionRule::VolumeRemoval => "volume-removal",
            AcquisitionRule::Thompson => "thompson",
            AcquisitionRule::Disagreement => "disagreement",
            AcquisitionRule::Random => "random",
        }
    }
}

impl fmt::Display for AcquisitionRule {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is none of [`AcquisitionRule::ALL`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown rule '{0}' (expected one of: {names})",
    names = AcquisitionRule::ALL.map(|r| r.name()).join(", ")
)]
pub struct UnknownRule(pub String);

impl FromStr for AcquisitionRule {
    type Err = UnknownRule;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        AcquisitionRule::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| UnknownRule(s.to_string()))
    }
}

/// The rule's query on the learner's belief, for a teacher answering by `response`. The
/// direction is unoriented: the answer orients it. `score` is the rule's own score (for
/// `thompson` and `random`, the balanced cut `min(V(a), V(−a))`); `evr` is exactly
/// [`select_evr`].
pub fn select<R: Rng + ?Sized>(
    rule: AcquisitionRule,
    belief: &Belief,
    response: &ResponseModel,
    settings: &QuerySettings,
    rng: &mut R,
) -> Result<ScoredQuery, ModelError> {
    match rule {
        AcquisitionRule::Evr => select_evr(belief, settings, rng),
        AcquisitionRule::InfoGain | AcquisitionRule::VolumeRemoval => {
            let candidates = evr_candidates(belief, settings, rng);
            let scores = answer_scores(belief, &candidates, response)
                .into_iter()
                .map(|(mean, noise)| match rule {
                    AcquisitionRule::InfoGain => entropy(&mean) - noise,
                    _ => 1.0 - mean.iter().map(|p| p * p).sum::<f64>(),
                })
                .collect();
            best(belief, candidates, scores)
        }
        AcquisitionRule::Disagreement => {
            let candidates = evr_candidates(belief, settings, rng);
            let draws = belief.sampler();
            let committee: Vec<usize> = (0..COMMITTEE).map(|_| draws.draw(rng)).collect();
            let scores = disagreement(belief, &candidates, &committee, response);
            best(belief, candidates, scores)
        }
        AcquisitionRule::Thompson => {
            let draws = belief.sampler();
            let pair = (0..THOMPSON_DRAWS).find_map(|_| {
                let x = DVector::from_column_slice(belief.particle(draws.draw(rng)));
                let y = DVector::from_column_slice(belief.particle(draws.draw(rng)));
                normalize(x - y).ok()
            });
            let query = match pair {
                Some(a) => (a, Origin::ParticlePair),
                None => (uniform_point(belief.dim(), rng), Origin::Random),
            };
            Ok(balanced(belief, query))
        }
        AcquisitionRule::Random => Ok(balanced(
            belief,
            (uniform_point(belief.dim(), rng), Origin::Random),
        )),
    }
}

/// For each candidate, the predicted answer `p̄` and the expected answer noise
/// `Σ_i w_i H(p_i)`.
fn answer_scores(
    belief: &Belief,
    candidates: &[(DVector<f64>, Origin)],
    response: &ResponseModel,
) -> Vec<([f64; 3], f64)> {
    let dirs: Vec<DVector<f64>> = candidates.iter().map(|(a, _)| a.clone()).collect();
    let s = belief.projections_many(&stack(belief.dim(), &dirs));
    let mut out = vec![([0.0; 3], 0.0); candidates.len()];
    for (col, &w) in s.column_iter().zip(belief.weights()) {
        if w == 0.0 {
            continue;
        }
        for ((mean, noise), &s) in out.iter_mut().zip(col.iter()) {
            let p = response.probabilities(s);
            for (m, p) in mean.iter_mut().zip(p) {
                *m += w * p;
            }
            *noise += w * entropy(&p);
        }
    }
    out
}

/// Query-by-committee disagreement of every candidate (the module's formula).
fn disagreement(
    belief: &Belief,
    candidates: &[(DVector<f64>, Origin)],
    committee: &[usize],
    response: &ResponseModel,
) -> Vec<f64> {
    let k = committee.len() as f64;
    candidates
        .iter()
        .map(|(a, _)| {
            let mut sum = [0.0; 3];
            let mut squares = 0.0;
            for &i in committee {
                let s = a.dot(&DVector::from_column_slice(belief.particle(i)));
                for (t, p) in sum.iter_mut().zip(response.probabilities(s)) {
                    *t += p;
                    squares += p * p;
                }
            }
            let agree = sum.iter().map(|t| t * t).sum::<f64>() - squares;
            1.0 - agree / (k * (k - 1.0))
        })
        .collect()
}

/// The first candidate of the highest score.
fn best(
    belief: &Belief,
    candidates: Vec<(DVector<f64>, Origin)>,
    scores: Vec<f64>,
) -> Result<ScoredQuery, ModelError> {
    let mut top: Option<(usize, f64)> = None;
    for (i, &s) in scores.iter().enumerate() {
        if top.is_none_or(|(_, t)| s > t) {
            top = Some((i, s));
        }
    }
    let (i, score) = top.ok_or(ModelError::Setting {
        what: "query candidates",
        min: 1,
        got: 0,
    })?;
    let (direction, origin) = candidates.into_iter().nth(i).expect("index of a candidate");
    Ok(ScoredQuery {
        removed_mass: belief.removed_mass(&direction),
        direction,
        score,
        origin,
    })
}

/// A query scored by its balanced cut.
fn balanced(belief: &Belief, (direction, origin): (DVector<f64>, Origin)) -> ScoredQuery {
    let below = belief.removed_mass(&direction);
    let above = belief.removed_mass(&-&direction);
    ScoredQuery {
        direction,
        removed_mass: below,
        score: below.min(above),
        origin,
    }
}

#[cfg(test)]
mod tests;
