//! Understanding statements (paper §3.3, §4.2): constraints `a·x ≥ 0` the learner sends to a
//! teacher, which the teacher applies to its model of the learner — never to the learner.
//!
//! * **Mean statement** (first order, eq. 5): `a = x̄/|x̄|`, "this is what I believe".
//! * **ToM-2 statement** (second order, eq. 6):
//!   `a = argmin_a D(model | a·x ≥ 0 ‖ learner)`, with `D` the EMD under geodesic cost.
//!
//! # The ToM-2 candidate set
//!
//! The learner does not know `x*`, so it uses the learner-side analogue of the curriculum
//! set, built from *axes* along which the model may hold mass the learner does not — the
//! normalised difference of the two means, both beliefs' top-`M` eigenvectors, and
//! bisectors `l_k − m_k` of random (learner, model) particle pairs — plus the learner's mean
//! direction and the raw mean difference. [`CandidateSet`] says what each axis `u` becomes:
//!
//! * **tilted** (the default): for each of `±u`, the halfspace through the origin whose
//!   normal is `u`'s part orthogonal to the learner's mean direction, rotated toward that
//!   mean until its boundary great circle touches the outermost point of the learner's
//!   reduction (see `tilted`). It keeps every point of the learner's reduction and cuts as
//!   much of the model as it can on the `−u` side.
//! * **raw**: the axis itself, `a = ±u` (the eigenvector and bisector directions themselves).
//! * **both**: the tilted pair and the raw axis.
//!
//! A statement must be true of the learner: each candidate is oriented so the learner keeps
//! the larger share of its mass, and candidates that would cut off more than
//! `max_learner_cut` of it are dropped. Silence is a candidate too: when no statement
//! lowers the scored model error, none is sent (a statement to an exact model can only
//! make it worse).
//!
//! # Scoring
//!
//! Both beliefs are reduced once, with a shared offset ([`super::reduction`]), and one
//! geodesic cost matrix serves every candidate: conditioning the model on `a` only drops
//! its points with `a·m < 0` (the rows of each candidate's problem are a selection of the
//! matrix's rows). Each candidate has two lower bounds on its EMD: the distance between the
//! two means (the geodesic cost dominates the chord, and `W₁ ≥ |E m − E l|`), and the dual
//! objective of the baseline solve's optimal potentials, which stay feasible for every
//! candidate because dual feasibility does not involve the weights. Candidates are scored
//! in increasing order of the larger bound and the rest skipped once it reaches the best
//! score, which leaves the argmin unchanged. Before a candidate is solved, two exact tests
//! may skip it too, neither changing the order nor the outcome: its conditioned model is one
//! already solved (same rows and weights, so the same value, which did not beat the best),
//! or the dual bound refined on its own rows ([`DualBound::refined`]: the column potentials
//! raised where dropped model points held them down, then the row potentials) reaches the
//! best score plus a rounding margin. A candidate that is solved stops as soon as the
//! solver's own dual objective reaches that margin ([`TransportSolver::emd_below`]): weak
//! duality again, so its value could not have beaten the best, and a candidate solved to the
//! end has the same value, to the bit, as a plain solve.
//!
//! Every thread of the pool scores at once: each takes the next candidate in that order
//! with a solver of its own, and all share the least value found. Which candidates are
//! skipped then depends on the timing, but the outcome does not: the least value and every
//! value within the tolerance of it are always solved to the end (`Scoring::values`).
//!
//! # The decision
//!
//! The choice holds to [`DECISION_TOLERANCE`] (1e-9 relative), not to the last bit of an
//! EMD, so that a solver that rounds differently cannot change a statement. With `v_min` the
//! least candidate value and `b` the baseline: a statement is sent only when
//! `v_min < b·(1 − 1e-9)`, and then it is the candidate of lowest index among those with
//! `v ≤ v_min·(1 + 1e-9)`. A decision changes only when a value crosses one of those two
//! thresholds, 1e-9 away from every exact tie. The skips above keep the outcome: a candidate
//! is skipped only when a bound shows its value above `min(v, b·(1 − 1e-9))·(1 + 1e-9)` for
//! the least value `v` found so far, which cannot put it among the chosen.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Mutex;

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::belief::Belief;
use super::error::ModelError;
use super::query::stack;
use super::reduction::{reduce, EmdPoints};
use super::sphere::normalize;
use super::transport::{CostMatrix, DualBound, TransportSolver, DECISION_TOLERANCE};

pub mod policy;
pub use policy::{PolicyError, PolicyNote, StatementPolicy};

/// Which policy chose a statement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum StatementKind {
    Mean,
    Tom2,
}

/// What the ToM-2 candidate set makes of each axis (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CandidateSet {
    /// Halfspaces rotated toward the learner's mean until they touch its points.
    #[default]
    Tilted,
    /// The axes themselves.
    Raw,
    /// Both of the above.
    Both,
}

impl CandidateSet {
    pub const ALL: [CandidateSet; 3] =
        [CandidateSet::Tilted, CandidateSet::Raw, CandidateSet::Both];

    pub fn name(self) -> &'static str {
        match self {
            CandidateSet::Tilted => "tilted",
            CandidateSet::Raw => "raw",
            CandidateSet::Both => "both",
        }
    }
}

impl std::fmt::Display for CandidateSet {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is none of [`CandidateSet::ALL`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown candidate set '{0}' (expected tilted, raw or both)")]
pub struct UnknownCandidateSet(pub String);

impl std::str::FromStr for CandidateSet {
    type Err = UnknownCandidateSet;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        CandidateSet::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| UnknownCandidateSet(s.to_string()))
    }
}

/// ToM-2 selection settings. Settings, not constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StatementSettings {
    /// Candidate directions in all (the fixed ones first, the rest particle bisectors).
    pub candidates: usize,
    /// Top-`M` eigenvectors taken from each belief.
    pub eigenvectors: usize,
    /// A statement may cut off at most this share of the learner's own mass.
    pub max_learner_cut: f64,
    /// Points per belief when scoring candidates.
    pub scoring_points: EmdPoints,
    /// What each candidate axis becomes (saves written before this setting load as tilted).
    #[serde(default)]
    pub candidate_set: CandidateSet,
}

impl Default for StatementSettings {
    fn default() -> Self {
        StatementSettings {
            candidates: 64,
            eigenvectors: 8,
            max_learner_cut: 0.1,
            scoring_points: EmdPoints::Reduced(200),
            candidate_set: CandidateSet::Tilted,
        }
    }
}

impl StatementSettings {
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(0.0..0.5).contains(&self.max_learner_cut) {
            return Err(ModelError::Fraction {
                what: "largest learner cut of a statement",
                range: "[0, 0.5)",
                got: self.max_learner_cut,
            });
        }
        self.scoring_points.validate()?;
        Ok(())
    }
}

/// A statement the learner sends: "my belief is consistent with `a·x ≥ 0`".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnderstandingStatement {
    pub kind: StatementKind,
    #[serde(with = "super::sphere::vector_list")]
    pub direction: DVector<f64>,
    /// The share of the learner's own mass the statement cuts off (0 for a true one).
    pub learner_removed: f64,
    /// ToM-2 only: the scored model error before and after (scoring reduction).
    pub scored: Option<(f64, f64)>,
}

/// The outcome of ToM-2 selection.
#[derive(Debug, Clone, PartialEq)]
pub enum Tom2Choice {
    Send(UnderstandingStatement),
    /// No candidate lowered the scored model error below `baseline`.
    Silence {
        baseline: f64,
    },
}

/// The mean statement (eq. 5), or `None` when the learner could not say it truthfully:
/// when its mean is zero, or when the halfspace through its mean would cut off more than
/// `max_learner_cut` of its own mass (early on, while the belief is still diffuse, "my belief
/// is consistent with `x̄·x ≥ 0`" is false of about half of it). Statements of either order
/// must be true of the learner.
pub fn mean_statement(learner: &Belief, max_learner_cut: f64) -> Option<UnderstandingStatement> {
    let a = normalize(learner.mean()).ok()?;
    let learner_removed = learner.removed_mass(&a);
    (learner_removed <= max_learner_cut).then_some(UnderstandingStatement {
        kind: StatementKind::Mean,
        direction: a,
        learner_removed,
        scored: None,
    })
}

/// The ToM-2 candidate directions, oriented to be true of the learner and filtered by
/// `max_learner_cut`, with the learner mass each cuts off. `reduced_learner` is the learner's
/// scoring reduction (columns), used to place tilted statements.
pub fn tom2_candidates<R: Rng + ?Sized>(
    learner: &Belief,
    reduced_learner: &DMatrix<f64>,
    model: &Belief,
    settings: &StatementSettings,
    rng: &mut R,
) -> Vec<(DVector<f64>, f64)> {
    let d = learner.dim();
    let m = settings.eigenvectors.min(d);
    let learner_mean = learner.mean();
    let mut dirs: Vec<DVector<f64>> = Vec::with_capacity(settings.candidates);
    let Ok(centre) = normalize(learner_mean.clone()) else {
        return Vec::new(); // a learner with zero mean has nothing to say
    };
    dirs.push(centre.clone());
    let mean_difference = normalize(&learner_mean - model.mean()).ok();
    dirs.extend(mean_difference.clone());
    // Directions along which the model may hold mass the learner does not: the difference
    // of the means, both beliefs' principal axes, then bisectors of random (learner, model)
    // particle pairs (a pair at one point gives none, so the draws are bounded).
    let mut axes: Vec<DVector<f64>> = mean_difference.into_iter().collect();
    axes.extend(model.top_eigenvectors(m));
    axes.extend(learner.top_eigenvectors(m));
    let per_axis = match settings.candidate_set {
        CandidateSet::Tilted => 2,
        CandidateSet::Raw => 1,
        CandidateSet::Both => 3,
    };
    let mut draws = 0;
    let (learner_draws, model_draws) = (learner.sampler(), model.sampler());
    while dirs.len() + per_axis * axes.len() < settings.candidates
        && draws < 4 * settings.candidates
    {
        draws += 1;
        let l = DVector::from_column_slice(learner.particle(learner_draws.draw(rng)));
        let k = DVector::from_column_slice(model.particle(model_draws.draw(rng)));
        axes.extend(normalize(l - k).ok());
    }
    for u in &axes {
        if settings.candidate_set != CandidateSet::Raw {
            for sign in [1.0, -1.0] {
                dirs.extend(tilted(&centre, &(u * sign), reduced_learner));
            }
        }
        if settings.candidate_set != CandidateSet::Tilted {
            dirs.push(u.clone()); // oriented below
        }
    }
    dirs.truncate(settings.candidates);
    let masses = learner.cut_masses(&stack(d, &dirs));
    dirs.into_iter()
        .zip(masses)
        .filter_map(|(a, (below, above))| {
            let (a, cut) = if below <= above {
                (a, below)
            } else {
                (-a, above)
            };
            (cut <= settings.max_learner_cut).then_some((a, cut))
        })
        .collect()
}

/// A candidate's conditioned model: candidate `k`, its rows of the cost matrix and their
/// weights, and the larger of its two lower bounds.
struct Conditioned {
    k: usize,
    rows: Vec<usize>,
    w: Vec<f64>,
    bound: f64,
}

/// What every candidate of one ToM-2 statement is scored against.
struct Scoring<'a> {
    cost: &'a CostMatrix,
    dual: Option<&'a DualBound>,
    learner_weights: &'a [f64],
    /// A statement is sent only when its value is below this: the baseline, less the
    /// tolerance.
    send_below: f64,
}

impl Scoring<'_> {
    /// The limit above which a candidate cannot be chosen, from the least value found so
    /// far (see "The decision" in the module doc): that value, or the baseline less the
    /// tolerance if lower, plus the tolerance. It only falls as values come in.
    fn limit(&self, least: f64) -> f64 {
        let least = least.min(self.send_below);
        least + DECISION_TOLERANCE * least
    }

    /// The candidates solved to the end, as (candidate index, value), `scored` in
    /// increasing order of their bounds. Every thread of the pool takes the next candidate
    /// in that order and all share the least value found (the caller's solver on this
    /// thread, one with its settings on each other). Which candidates are skipped depends
    /// on the timing, the outcome does not: a candidate is skipped or stopped only above
    /// the limit of the least value found so far, never below the limit of the least value
    /// of all, so every candidate the choice depends on — the least, and every one within
    /// the tolerance of it — is solved to the end, to the bit of a plain solve, on any
    /// thread.
    fn values(
        &self,
        scored: &[Conditioned],
        solver: &mut TransportSolver,
    ) -> Result<Vec<(usize, f64)>, ModelError> {
        let next = AtomicUsize::new(0);
        // Values are non-negative, so their bits order as they do (`+ 0.0` makes `−0` `+0`).
        let least = AtomicU64::new(f64::INFINITY.to_bits());
        let work = |solver: &mut TransportSolver| -> Result<Vec<(usize, f64)>, ModelError> {
            let mut values = Vec::new();
            // Each conditioned model this thread solved, with its value (`None`: stopped
            // above the limit).
            let mut solved: Vec<(&[usize], &[f64], Option<f64>)> = Vec::new();
            while let Some(c) = scored.get(next.fetch_add(1, Ordering::Relaxed)) {
                let limit = self.limit(f64::from_bits(least.load(Ordering::Relaxed)));
                if c.bound >= limit + DualBound::MARGIN {
                    // Every later candidate has a larger bound, and the limit only falls.
                    next.store(scored.len(), Ordering::Relaxed);
                    break;
                }
                // A candidate whose conditioned model is one already solved has its value
                // (or is above the limit as that one was).
                if let Some(&(_, _, value)) = solved
                    .iter()
                    .find(|(r, x, _)| *r == c.rows.as_slice() && *x == c.w.as_slice())
                {
                    values.extend(value.map(|v| (c.k, v)));
                    continue;
                }
                // Skipped without changing the outcome: one whose refined dual bound shows
                // its value above the limit.
                if self.dual.is_some_and(|d| {
                    d.refined(self.cost, &c.rows, &c.w, REFINEMENT_ROUNDS)
                        >= limit + DualBound::MARGIN
                }) {
                    continue;
                }
                // The solve stops once its dual objective shows the value above the limit
                // (the same test as the refined bound's, with the solver's own duals).
                let value = solver.emd_below_rows(
                    self.cost,
                    &c.rows,
                    &c.w,
                    self.learner_weights,
                    limit + DualBound::MARGIN,
                )?;
                solved.push((&c.rows, &c.w, value));
                if let Some(value) = value {
                    values.push((c.k, value));
                    least.fetch_min((value + 0.0).to_bits(), Ordering::Relaxed);
                }
            }
            Ok(values)
        };
        let threads = rayon::current_num_threads().min(scored.len()).max(1);
        let mut others: Vec<TransportSolver> =
            (1..threads).map(|_| solver.with_same_settings()).collect();
        let found = Mutex::new(Vec::with_capacity(threads));
        rayon::scope(|scope| {
            for own in &mut others {
                let (work, found) = (&work, &found);
                scope.spawn(move |_| {
                    let values = work(own);
                    found.lock().unwrap_or_else(|e| e.into_inner()).push(values);
                });
            }
            let values = work(solver);
            found.lock().unwrap_or_else(|e| e.into_inner()).push(values);
        });
        let found = found.into_inner().unwrap_or_else(|e| e.into_inner());
        let mut values = Vec::new();
        for v in found {
            values.extend(v?);
        }
        Ok(values)
    }
}

/// The statement that cuts furthest along `−u` while keeping every point of the learner's
/// reduction: the halfspace `a·x ≥ 0` through the origin with `a = cos α û + sin α c`, where
/// `c` is the learner's mean direction, `û` the part of `u` orthogonal to it, and `α` the
/// smallest tilt toward `c` that keeps all points. A point with `p = c·x > 0`, `q = û·x` is
/// kept when `tan α ≥ −q/p`, so the boundary great circle passes through the learner's
/// outermost point on the `−u` side. (Untilted, `û·x ≥ 0` would pass through `c` and cut
/// the learner in half.) `None` if `u` is parallel to `c` or a point lies behind the mean's
/// hemisphere.
fn tilted(
    centre: &DVector<f64>,
    u: &DVector<f64>,
    reduced_learner: &DMatrix<f64>,
) -> Option<DVector<f64>> {
    let across = normalize(u - centre * u.dot(centre)).ok()?;
    let mut tan_alpha = f64::NEG_INFINITY;
    for x in reduced_learner.column_iter() {
        let p = x.dot(centre);
        if p <= 0.0 {
            return None;
        }
        tan_alpha = tan_alpha.max(-x.dot(&across) / p);
    }
    let alpha = tan_alpha.atan();
    normalize(across * alpha.cos() + centre * alpha.sin()).ok()
}

/// The model conditioned on a statement, over its reduced points: the rows `kept` (those
/// with `a·m ≥ 0`) with their weights renormalised. With reduced (equal-weight) points the
/// conditioned set is reduced again to the same count by systematic resampling with the
/// shared `offset`, so every candidate is scored by an equal-weight assignment — the fast
/// case of the solver — and a candidate that cuts nothing reproduces the baseline exactly.
fn conditioned_points(
    kept: &[usize],
    weights: &[f64],
    points: EmdPoints,
    offset: f64,
) -> Option<(Vec<usize>, Vec<f64>)> {
    if kept.is_empty() {
        return None;
    }
    match points {
        EmdPoints::Reduced(_) => {
            let (n, k) = (weights.len(), kept.len());
            let rows = (0..n)
                .map(|j| kept[(((j as f64 + offset) * k as f64 / n as f64) as usize).min(k - 1)])
                .collect();
            Some((rows, vec![1.0 / n as f64; n]))
        }
        EmdPoints::Full => {
            let total: f64 = kept.iter().map(|&j| weights[j]).sum();
            Some((
                kept.to_vec(),
                kept.iter().map(|&j| weights[j] / total).collect(),
            ))
        }
    }
}

/// Rounds of [`DualBound::refined`] spent on a candidate before solving it.
const REFINEMENT_ROUNDS: usize = 2;

/// ToM-2 selection (eq. 6). `offset ∈ [0,1)` is the shared reduction offset. The candidate
/// set is drawn while the baseline is solved (neither needs the other; only the candidates
/// draw from `rng`).
pub fn tom2_statement<R: Rng + Send + ?Sized>(
    learner: &Belief,
    model: &Belief,
    settings: &StatementSettings,
    offset: f64,
    rng: &mut R,
    solver: &mut TransportSolver,
) -> Result<Tom2Choice, ModelError> {
    let (m, l) = rayon::join(
        || reduce(model, settings.scoring_points, offset),
        || reduce(learner, settings.scoring_points, offset),
    );
    let (candidates, baseline) = rayon::join(
        || tom2_candidates(learner, &l.points, model, settings, rng),
        || {
            let cost = CostMatrix::geodesic(&m.points, &l.points);
            solver
                .solve(&cost, &m.weights, &l.weights)
                .map(|solution| (cost, solution))
        },
    );
    let (cost, solution) = baseline?;
    let baseline = solution.value;
    let dual = DualBound::from_potentials(&cost, solution.column_potentials.as_deref(), &l.weights);
    let l_mean = &l.points * DVector::from_column_slice(&l.weights);

    // The conditioned model of each candidate, as rows of the cost matrix with weights,
    // and the mean-distance lower bound of its EMD (one candidate per task; the order of
    // the list is that of the candidates).
    let mut scored: Vec<Conditioned> = candidates
        .par_iter()
        .enumerate()
        .filter_map(|(k, (a, _))| {
            let s = m.points.tr_mul(a);
            let kept: Vec<usize> = (0..s.len())
                .filter(|&j| s[j] >= 0.0 && m.weights[j] > 0.0)
                .collect();
            // None: the statement would leave the teacher's model empty.
            let (rows, w) = conditioned_points(&kept, &m.weights, settings.scoring_points, offset)?;
            let mut mean = DVector::zeros(m.points.nrows());
            for (&r, &w) in rows.iter().zip(&w) {
                mean.axpy(w, &m.points.column(r), 1.0);
            }
            let bound = (mean - &l_mean).norm();
            let bound = dual
                .as_ref()
                .map_or(bound, |d| bound.max(d.bound(&rows, &w)));
            Some(Conditioned { k, rows, w, bound })
        })
        .collect();
    scored.sort_by(|a, b| a.bound.total_cmp(&b.bound));
    let send_below = baseline - DECISION_TOLERANCE * baseline;
    let problem = Scoring {
        cost: &cost,
        dual: dual.as_ref(),
        learner_weights: &l.weights,
        send_below,
    };
    let values = problem.values(&scored, solver)?;
    let least = values.iter().map(|&(_, v)| v).fold(f64::INFINITY, f64::min);
    // Send when the least value is clearly below the baseline: the lowest-index candidate
    // within the tolerance of the least value.
    let chosen = (least < send_below)
        .then(|| {
            values
                .iter()
                .filter(|&&(_, v)| v <= least + DECISION_TOLERANCE * least)
                .min_by_key(|&&(k, _)| k)
        })
        .flatten();
    Ok(match chosen {
        Some(&(k, value)) => {
            let (direction, learner_removed) = candidates[k].clone();
            Tom2Choice::Send(UnderstandingStatement {
                kind: StatementKind::Tom2,
                direction,
                learner_removed,
                scored: Some((baseline, value)),
            })
        }
        None => Tom2Choice::Silence { baseline },
    })
}

#[cfg(test)]
mod tests;
