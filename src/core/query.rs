//! Query construction (paper §4.1): propose halfspace directions, score them by removed
//! mass, pick one.
//!
//! For a constraint `a`, the removed mass is `V(a) = Σ_{i: a·x_i<0} w_i` and one pure
//! reweighting step changes the alignment by exactly (eq. 2)
//!
//! ```text
//!   Δφ = V(a)/(1 − V(a)) · Q(a),   Q(a) = φ − μ⁻(a),   μ⁻(a) = (1/V) Σ_{a·x_i<0} w_i x_i·x*.
//! ```
//!
//! * **EVR** (learner-guided, eq. 3) cannot see `x*`, so it hedges over both answers:
//!   `argmax_a min(V(a), V(−a))` over directions built from its own belief — random
//!   directions, the top-`M` covariance eigenvectors, and bisectors `x_i − x_j` of particle
//!   pairs. The answer then orients it.
//! * **Teacher-guided** (eq. 4) knows `x*`, so the answer is known and it maximises `V(a)`
//!   directly, scored on its *model* of the learner, over counterfactual directions
//!   `a_k = (x* − cf_k)/|x* − cf_k|`, `cf_k ~ model` (Lee et al.), floored with the model's
//!   top-`M` eigenvectors oriented so that `x*` is retained (Appendix D).

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use serde::{Deserialize, Serialize};

use super::belief::Belief;
use super::error::ModelError;
use super::sphere::{normalize, uniform_point};

/// Candidate-set sizes. Settings, not constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct QuerySettings {
    /// EVR: uniformly random directions.
    pub random_directions: usize,
    /// EVR: bisectors of random particle pairs.
    pub particle_pairs: usize,
    /// Both: top-`M` covariance eigenvectors (capped at `d`).
    pub eigenvectors: usize,
    /// Teacher: counterfactual directions toward `x*`.
    pub counterfactuals: usize,
}

impl Default for QuerySettings {
    fn default() -> Self {
        QuerySettings {
            random_directions: 32,
            particle_pairs: 32,
            eigenvectors: 8,
            counterfactuals: 64,
        }
    }
}

/// Where a candidate direction came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    Random,
    ParticlePair,
    Eigenvector,
    Counterfactual,
    /// Written by a person.
    Composed,
}

/// A candidate direction with its score on the belief it was scored against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScoredQuery {
    #[serde(with = "super::sphere::vector_list")]
    pub direction: DVector<f64>,
    /// `V(a)` on the scoring belief.
    pub removed_mass: f64,
    /// The selection score: `min(V(a), V(−a))` for EVR, `V(a)` for a teacher.
    pub score: f64,
    pub origin: Origin,
}

/// Stacks directions as the columns of a `d × C` matrix.
pub fn stack(d: usize, directions: &[DVector<f64>]) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(d, directions.len());
    for (mut col, a) in m.column_iter_mut().zip(directions) {
        col.copy_from(a);
    }
    m
}

/// The EVR candidate set, computed from the belief alone.
pub fn evr_candidates<R: Rng + ?Sized>(
    belief: &Belief,
    settings: &QuerySettings,
    rng: &mut R,
) -> Vec<(DVector<f64>, Origin)> {
    let d = belief.dim();
    let mut out = Vec::new();
    for _ in 0..settings.random_directions {
        out.push((uniform_point(d, rng), Origin::Random));
    }
    for v in belief.top_eigenvectors(settings.eigenvectors.min(d)) {
        out.push((v, Origin::Eigenvector));
    }
    let draws = belief.sampler();
    for _ in 0..settings.particle_pairs {
        let i = draws.draw(rng);
        let j = draws.draw(rng);
        let diff = DVector::from_column_slice(belief.particle(i))
            - DVector::from_column_slice(belief.particle(j));
        if let Ok(a) = normalize(diff) {
            out.push((a, Origin::ParticlePair));
        }
    }
    out
}

/// EVR selection (eq. 3): the candidate maximising `min(V(a), V(−a))` on the learner's
/// belief. The returned direction is unoriented: the answer orients it.
pub fn select_evr<R: Rng + ?Sized>(
    belief: &Belief,
    settings: &QuerySettings,
    rng: &mut R,
) -> Result<ScoredQuery, ModelError> {
    let candidates = evr_candidates(belief, settings, rng);
    let d = belief.dim();
    let dirs: Vec<DVector<f64>> = candidates.iter().map(|(a, _)| a.clone()).collect();
    let masses = belief.cut_masses(&stack(d, &dirs));
    candidates
        .into_iter()
        .zip(masses)
        .map(|((direction, origin), (below, above))| ScoredQuery {
            direction,
            removed_mass: below,
            score: below.min(above),
            origin,
        })
        .max_by(|a, b| a.score.total_cmp(&b.score))
        .ok_or(ModelError::Setting {
            what: "evr candidates",
            min: 1,
            got: 0,
        })
}

/// The teacher-guided candidate set from a teacher's model and its target `x*`:
/// counterfactuals toward `x*` plus the model's eigenvector floor, each oriented so that
/// `a·x* ≥ 0`.
pub fn teacher_candidates<R: Rng + ?Sized>(
    model: &Belief,
    target: &DVector<f64>,
    settings: &QuerySettings,
    rng: &mut R,
) -> Vec<(DVector<f64>, Origin)> {
    let d = model.dim();
    let mut out = Vec::new();
    let draws = model.sampler();
    for _ in 0..settings.counterfactuals {
        let cf = DVector::from_column_slice(model.particle(draws.draw(rng)));
        if let Ok(a) = normalize(target - cf) {
            out.push((a, Origin::Counterfactual));
        }
    }
    for v in model.top_eigenvectors(settings.eigenvectors.min(d)) {
        let v = if v.dot(target) < 0.0 { -v } else { v };
        out.push((v, Origin::Eigenvector));
    }
    out
}

/// Scores teacher candidates by `V(a)` on the model; the slate a teacher chooses from,
/// best first.
pub fn teacher_slate<R: Rng + ?Sized>(
    model: &Belief,
    target: &DVector<f64>,
    settings: &QuerySettings,
    rng: &mut R,
) -> Vec<ScoredQuery> {
    let candidates = teacher_candidates(model, target, settings, rng);
    let dirs: Vec<DVector<f64>> = candidates.iter().map(|(a, _)| a.clone()).collect();
    let masses = model.removed_masses(&stack(model.dim(), &dirs));
    let mut slate: Vec<ScoredQuery> = candidates
        .into_iter()
        .zip(masses)
        .map(|((direction, origin), v)| ScoredQuery {
            direction,
            removed_mass: v,
            score: v,
            origin,
        })
        .collect();
    // Stable sort: ties keep candidate order, so selection is deterministic.
    slate.sort_by(|a, b| b.score.total_cmp(&a.score));
    slate
}

/// Teacher-guided selection (eq. 4): `argmax_a V(a)` on the teacher's model.
pub fn select_teacher<R: Rng + ?Sized>(
    model: &Belief,
    target: &DVector<f64>,
    settings: &QuerySettings,
    rng: &mut R,
) -> Result<ScoredQuery, ModelError> {
    teacher_slate(model, target, settings, rng)
        .into_iter()
        .next()
        .ok_or(ModelError::Setting {
            what: "teacher candidates",
            min: 1,
            got: 0,
        })
}

/// Beliefs for the tests of query selection, here and in `acquisition`.
#[cfg(test)]
pub(crate) mod fixtures {
    use nalgebra::DVector;

    use crate::core::belief::{Belief, Constraint, Rejuvenation};
    use crate::core::rng::rng_from_seed;
    use crate::core::sphere::uniform_point;

    /// A prior of `particles` particles, then the beliefs after 4, 8 and 12 hard
    /// constraints toward a random target, drawn from the generator `stream + seed`.
    pub(crate) fn taught(d: usize, seed: u64, particles: usize, stream: u64) -> Vec<Belief> {
        let mut rng = rng_from_seed(stream + seed);
        let target = uniform_point(d, &mut rng);
        let mut b = Belief::uniform_prior(d, particles, seed, Rejuvenation::default()).unwrap();
        let mut out = vec![b.clone()];
        for k in 1..=12 {
            let a = uniform_point(d, &mut rng);
            let a = if a.dot(&target) < 0.0 { -a } else { a };
            b.absorb(&Constraint::hard(a).unwrap()).unwrap();
            if k % 4 == 0 {
                out.push(b.clone());
            }
        }
        out
    }

    /// `min(V(a), V(−a))`: the mass the worse answer to `a` removes.
    pub(crate) fn balanced(b: &Belief, a: &DVector<f64>) -> f64 {
        b.removed_mass(a).min(b.removed_mass(&-a.clone()))
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::{balanced, taught};
    use super::*;
    use crate::core::rng::rng_from_seed;

    fn beliefs(d: usize, seed: u64) -> Vec<Belief> {
        taught(d, seed, 600, 500)
    }

    /// EVR's query maximises `min(V(a), V(−a))` over its own candidate set.
    #[test]
    fn evr_picks_the_most_balanced_candidate() {
        let settings = QuerySettings::default();
        for seed in 0..6 {
            for b in beliefs([3, 8, 20][seed as usize % 3], seed) {
                let rng = rng_from_seed(seed);
                let candidates = evr_candidates(&b, &settings, &mut rng.clone());
                let best = candidates
                    .iter()
                    .map(|(a, _)| balanced(&b, a))
                    .fold(f64::NEG_INFINITY, f64::max);
                let q = select_evr(&b, &settings, &mut rng.clone()).unwrap();
                assert!(candidates.iter().any(|(a, _)| *a == q.direction));
                assert!((q.score - best).abs() < 1e-12, "{} vs {best}", q.score);
                assert!((q.score - balanced(&b, &q.direction)).abs() < 1e-12);
                assert!((q.removed_mass - b.removed_mass(&q.direction)).abs() < 1e-12);
            }
        }
    }

    /// On a belief that has absorbed constraints, EVR's query splits it far more evenly
    /// than random directions do.
    #[test]
    fn evr_beats_random_directions_on_the_balanced_cut_score() {
        let settings = QuerySettings::default();
        for seed in 0..4 {
            let b = beliefs(10, seed).pop().unwrap();
            let mut rng = rng_from_seed(90 + seed);
            let q = select_evr(&b, &settings, &mut rng).unwrap();
            let mut random: Vec<f64> = (0..200)
                .map(|_| balanced(&b, &uniform_point(10, &mut rng)))
                .collect();
            random.sort_by(f64::total_cmp);
            let (median, p95) = (random[100], random[190]);
            assert!(q.score > 0.4, "EVR's cut is unbalanced: {}", q.score);
            assert!(
                q.score >= p95 && q.score > median + 0.2,
                "EVR {} vs random median {median}, 95th percentile {p95}",
                q.score
            );
        }
    }

    /// The teacher's query maximises `V(a)` on its model over its candidate set, and every
    /// candidate keeps `x*`.
    #[test]
    fn the_teacher_picks_the_largest_removal_keeping_the_target() {
        let settings = QuerySettings::default();
        for seed in 0..4 {
            let mut rng = rng_from_seed(70 + seed);
            let target = uniform_point(8, &mut rng);
            for b in beliefs(8, seed) {
                let candidates = teacher_candidates(&b, &target, &settings, &mut rng.clone());
                assert!(candidates.iter().all(|(a, _)| a.dot(&target) >= 0.0));
                let best = candidates
                    .iter()
                    .map(|(a, _)| b.removed_mass(a))
                    .fold(f64::NEG_INFINITY, f64::max);
                let q = select_teacher(&b, &target, &settings, &mut rng.clone()).unwrap();
                assert!((q.score - best).abs() < 1e-12);
                assert!(q.direction.dot(&target) >= 0.0);
            }
        }
    }
}
