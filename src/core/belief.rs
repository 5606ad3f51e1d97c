//! The learner's belief — and every teacher's model of it — as weighted particles on the
//! sphere (paper §3.1): `B_t = {(x_i, w_i)}`, `Σ w_i = 1`, updated by halfspace constraints.
//!
//! A preference for A over B is the constraint `a·x ≥ 0` with `a = Δψ/|Δψ|` (§3.1). Its
//! likelihood is either noiseless (hard: `1[a·x ≥ 0]`, the paper's spherical-cap
//! reweighting) or Bradley–Terry with rationality `β` (soft: `σ(β a·x)`, for people).
//!
//! # Where the paper is silent
//!
//! * **Depletion.** Each hard cut removes about half the mass, so a pure reweighting filter
//!   is down to one particle after a dozen rounds. When the effective sample size
//!   `1/Σw²` drops below a share of `N` (default ½), the belief is resampled
//!   systematically and rejuvenated by Metropolis moves on the sphere: a tangent-space
//!   Gaussian step, renormalised, accepted with the likelihood ratio of every constraint
//!   absorbed so far (for hard constraints: only if each still holds). The step size adapts
//!   toward a target acceptance rate.
//! * **Regeneration.** When a hard cut removes all the mass but the hard constraints still
//!   share an interior, the particles are regrown from the cone's Chebyshev centre
//!   ([`super::cone`]) by the same moves. When they do not share an interior, the new
//!   constraint contradicts the old ones: it is rejected, counted, and the belief is left
//!   as it was. No sequence of constraints can leave zero, negative or NaN mass.
//! * **Randomness is a function of history.** A belief's rejuvenation draws come from a
//!   generator seeded by its *history key*: its prior seed folded with every constraint it
//!   has absorbed, in order. Two beliefs that start from the same prior particles and absorb
//!   the same constraints are therefore identical, bit for bit — which is what lets a
//!   teacher's model, started as an exact copy of the common prior, have model error exactly
//!   0 when it is in sync (docs/decisions.md, "What the model error measures").

use multiversion::multiversion;
use nalgebra::{DMatrix, DMatrixView, DVector, SymmetricEigen};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use super::cone::{feasibility, Feasibility};
use super::error::ModelError;
use super::metropolis::{sequential_sweeps, sweep, LogTarget, Moves};
pub use super::rejuvenation::{Proposals, Rejuvenation};
use super::response::{log_sigmoid, log_tie};
use super::rng::{label_hash, mix, rng_from_seed, TeachRng};
use super::sphere::{normalize, uniform_cloud};

/// The response model behind one constraint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Likelihood {
    /// Noiseless: `P(answer | x) = 1[a·x ≥ 0]`.
    Hard,
    /// Bradley–Terry / softmax with rationality `β`: `P(answer | x) = σ(β a·x)`.
    Soft { beta: f64 },
    /// A preference under Bradley–Terry with a tie band `τ` ([`super::response`]):
    /// `P(answer | x) = σ(β (a·x − τ))`.
    Banded { beta: f64, tie: f64 },
    /// "About equal" under the same model (symmetric in `a`).
    Tie { beta: f64, tie: f64 },
}

impl Likelihood {
    /// A soft likelihood, validated (`β` positive and finite).
    pub fn soft(beta: f64) -> Result<Self, ModelError> {
        if beta.is_finite() && beta > 0.0 {
            Ok(Likelihood::Soft { beta })
        } else {
            Err(ModelError::Rationality(beta))
        }
    }

    /// `log P(answer | x)` as a function of the projection `s = a·x`; `-∞` off a hard cut.
    /// The soft case is `−softplus(−β s)`, computed without overflow.
    pub fn log_likelihood(self, s: f64) -> f64 {
        match self {
            Likelihood::Hard => {
                if s >= 0.0 {
                    0.0
                } else {
                    f64::NEG_INFINITY
                }
            }
            Likelihood::Soft { beta } => {
                let z = -beta * s;
                if z > 0.0 {
                    -(z + (-z).exp().ln_1p())
                } else {
                    -z.exp().ln_1p()
                }
            }
            Likelihood::Banded { beta, tie } => log_sigmoid(beta * (s - tie)),
            Likelihood::Tie { beta, tie } => log_tie(beta, tie, s),
        }
    }

    fn key(self) -> u64 {
        match self {
            Likelihood::Hard => 1,
            Likelihood::Soft { beta } => mix(2, beta.to_bits()),
            Likelihood::Banded { beta, tie } => mix(mix(3, beta.to_bits()), tie.to_bits()),
            Likelihood::Tie { beta, tie } => mix(mix(4, beta.to_bits()), tie.to_bits()),
        }
    }
}

/// A halfspace constraint `a·x ≥ 0` on reward weights, oriented toward the preferred side,
/// with the likelihood it is absorbed under.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Constraint {
    #[serde(with = "super::sphere::vector_list")]
    pub direction: DVector<f64>,
    pub likelihood: Likelihood,
}

impl Constraint {
    /// A constraint along `direction` (normalised here; an error if it is zero or not finite).
    pub fn new(direction: DVector<f64>, likelihood: Likelihood) -> Result<Self, ModelError> {
        Ok(Constraint {
            direction: normalize(direction)?,
            likelihood,
        })
    }

    pub fn hard(direction: DVector<f64>) -> Result<Self, ModelError> {
        Self::new(direction, Likelihood::Hard)
    }

    /// The same constraint with the preference reversed.
    pub fn reversed(&self) -> Self {
        Constraint {
            direction: -&self.direction,
            likelihood: self.likelihood,
        }
    }
}

/// What happened to a belief when it absorbed a constraint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum UpdateOutcome {
    /// Weights were multiplied by the likelihood and renormalised.
    Reweighted,
    /// Reweighted, then resampled and rejuvenated because the ESS was low.
    Resampled,
    /// The cut removed all mass; particles were regrown inside the feasible cone.
    Regenerated,
    /// The constraint contradicts the hard constraints already absorbed; it was not applied.
    Rejected,
}

/// Event counts of one belief.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BeliefCounters {
    pub resamples: u64,
    pub regenerations: u64,
    pub rejected: u64,
    pub proposals: u64,
    pub accepted: u64,
}

/// A weighted particle belief on `S^{d-1}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Belief {
    /// `d × N`; column `i` is particle `x_i` (serialised as a list of unit vectors).
    #[serde(with = "columns")]
    particles: DMatrix<f64>,
    weights: Vec<f64>,
    constraints: Vec<Constraint>,
    history_key: u64,
    step: f64,
    rejuvenation: Rejuvenation,
    counters: BeliefCounters,
}

/// A `d × N` matrix as the list of its `N` columns, for the save format.
mod columns {
    use nalgebra::DMatrix;
    use serde::de::Error;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(
            m.column_iter()
                .map(|c| c.iter().copied().collect::<Vec<f64>>()),
        )
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<DMatrix<f64>, D::Error> {
        let cols: Vec<Vec<f64>> = Vec::deserialize(d)?;
        let dim = cols.first().map_or(0, Vec::len);
        if dim == 0 {
            return Err(D::Error::custom(
                "a belief needs particles of at least one number",
            ));
        }
        if let Some(bad) = cols.iter().position(|c| c.len() != dim) {
            return Err(D::Error::custom(format!(
                "particle {} has {} numbers, not {dim}",
                bad + 1,
                cols[bad].len()
            )));
        }
        Ok(DMatrix::from_iterator(
            dim,
            cols.len(),
            cols.into_iter().flatten(),
        ))
    }
}

impl Belief {
    /// The uniform prior: `n` particles drawn uniformly on `S^{d-1}` from `seed`, equal weights.
    pub fn uniform_prior(
        d: usize,
        n: usize,
        seed: u64,
        rejuvenation: Rejuvenation,
    ) -> Result<Self, ModelError> {
        if d < 2 {
            return Err(ModelError::Dimension(d));
        }
        if n < 1 {
            return Err(ModelError::Particles(n));
        }
        rejuvenation.validate()?;
        let mut rng = rng_from_seed(seed);
        Ok(Belief {
            particles: uniform_cloud(d, n, &mut rng),
            weights: vec![1.0 / n as f64; n],
            constraints: Vec::new(),
            history_key: mix(label_hash("prior"), seed),
            step: 0.5,
            rejuvenation,
            counters: BeliefCounters::default(),
        })
    }

    /// A belief from explicit particles (columns, normalised here) and weights
    /// (non-negative, finite, renormalised here). `key` seeds its rejuvenation.
    pub fn from_particles(
        particles: DMatrix<f64>,
        weights: Vec<f64>,
        key: u64,
        rejuvenation: Rejuvenation,
    ) -> Result<Self, ModelError> {
        let (d, n) = particles.shape();
        if d < 2 {
            return Err(ModelError::Dimension(d));
        }
        if n < 1 {
            return Err(ModelError::Particles(n));
        }
        if weights.len() != n {
            return Err(ModelError::WeightCount {
                points: n,
                weights: weights.len(),
            });
        }
        rejuvenation.validate()?;
        let mut normalised = particles;
        for mut col in normalised.column_iter_mut() {
            let unit = normalize(col.clone_owned())?;
            col.copy_from(&unit);
        }
        let mut belief = Belief {
            particles: normalised,
            weights,
            constraints: Vec::new(),
            history_key: key,
            step: 0.5,
            rejuvenation,
            counters: BeliefCounters::default(),
        };
        belief.normalise_weights()?;
        Ok(belief)
    }

    pub fn dim(&self) -> usize {
        self.particles.nrows()
    }

    pub fn len(&self) -> usize {
        self.particles.ncols()
    }

    pub fn is_empty(&self) -> bool {
        self.weights.is_empty()
    }

    /// The particles, one per column.
    pub fn particles(&self) -> &DMatrix<f64> {
        &self.particles
    }

    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    pub fn particle(&self, i: usize) -> &[f64] {
        let d = self.dim();
        &self.particles.as_slice()[i * d..(i + 1) * d]
    }

    /// Every constraint absorbed so far, in order (rejected ones are not here).
    pub fn constraints(&self) -> &[Constraint] {
        &self.constraints
    }

    pub fn counters(&self) -> BeliefCounters {
        self.counters
    }

    pub fn rejuvenation(&self) -> Rejuvenation {
        self.rejuvenation
    }

    /// The current Metropolis step size (radians, roughly).
    pub fn step_size(&self) -> f64 {
        self.step
    }

    /// The hash of the prior and the absorbed constraints that seeds rejuvenation.
    pub fn history_key(&self) -> u64 {
        self.history_key
    }

    /// The (unnormalised) belief mean `x̄ = Σ w_i x_i` (paper eq. 1).
    pub fn mean(&self) -> DVector<f64> {
        &self.particles * DVector::from_column_slice(&self.weights)
    }

    /// Alignment `φ = x̄·x*` with the target (paper eq. 1).
    pub fn alignment(&self, target: &DVector<f64>) -> f64 {
        self.mean().dot(target)
    }

    /// Effective sample size `1 / Σ w_i²`.
    pub fn effective_sample_size(&self) -> f64 {
        1.0 / self.weights.iter().map(|w| w * w).sum::<f64>()
    }

    /// Projections `a·x_i` of every particle on `a`.
    pub fn projections(&self, a: &DVector<f64>) -> DVector<f64> {
        self.particles.tr_mul(a)
    }

    /// Removed mass `V(a) = Σ_{i: a·x_i < 0} w_i` (paper §4.1).
    pub fn removed_mass(&self, a: &DVector<f64>) -> f64 {
        let s = self.projections(a);
        s.iter()
            .zip(&self.weights)
            .filter(|(s, _)| **s < 0.0)
            .map(|(_, w)| w)
            .sum()
    }

    /// Projections `a_c·x_i` of every particle on every column of `directions` (`d × C`),
    /// as a `C × N` matrix (column `i` holds particle `i`'s projections): one matrix
    /// product, `directionsᵀ X`, through the blocked GEMM kernel.
    pub fn projections_many(&self, directions: &DMatrix<f64>) -> DMatrix<f64> {
        directions.transpose() * &self.particles
    }

    /// For each column `a` of `directions`, the mass strictly below and strictly above the
    /// cut: `(V(a), V(−a))`, the projections summed a block at a time
    /// ([`Self::projection_blocks`]) over the particles in order: the sums of one product,
    /// term for term.
    pub fn cut_masses(&self, directions: &DMatrix<f64>) -> Vec<(f64, f64)> {
        let count = directions.ncols();
        let (mut below, mut above) = (vec![0.0; count], vec![0.0; count]);
        self.projection_blocks(directions, |start, s| {
            let weights = &self.weights[start..start + s.ncols()];
            side_masses(s.as_slice(), count, weights, &mut below, &mut above);
        });
        below.into_iter().zip(above).collect()
    }

    /// [`Self::projections_many`] a block of particles at a time (about 16 Ki
    /// values, so a block is used while it is still in the cache): `each(start, s)` with `s`
    /// the projections of particles `start..start + s.ncols()`, in order. Every entry has
    /// the bits of the whole product: every block is wide enough for the blocked GEMM kernel
    /// (a product of a few columns would not take it, and rounds differently; the last block
    /// takes the remainder), whose entries do not depend on the columns beside them.
    pub fn projection_blocks(
        &self,
        directions: &DMatrix<f64>,
        mut each: impl FnMut(usize, &DMatrix<f64>),
    ) {
        let count = directions.ncols();
        if count == 0 {
            return;
        }
        let n = self.particles.ncols();
        let across = directions.transpose();
        let block = (CUT_BLOCK / count).max(MIN_CUT_BLOCK);
        let mut start = 0;
        while start < n {
            let len = if n - start < 2 * block {
                n - start
            } else {
                block
            };
            let mut s = DMatrix::zeros(count, len);
            s.gemm(1.0, &across, &self.particles.columns(start, len), 0.0);
            each(start, &s);
            start += len;
        }
    }

    /// `V(a_c)` for every column `a_c` of `directions` (`d × C`).
    pub fn removed_masses(&self, directions: &DMatrix<f64>) -> Vec<f64> {
        self.cut_masses(directions)
            .into_iter()
            .map(|(below, _)| below)
            .collect()
    }

    /// Weighted covariance `C = Σ w_i (x_i − x̄)(x_i − x̄)ᵀ`.
    ///
    /// The product `S Sᵀ` (`S` the particles scaled by `√w_i`) reads `Sᵀ` as a strided view
    /// of `S`, not a transposed copy.
    pub fn covariance(&self) -> DMatrix<f64> {
        let mean = self.mean();
        let mut scaled = self.particles.clone();
        for (mut col, w) in scaled.column_iter_mut().zip(&self.weights) {
            col *= w.sqrt();
        }
        let (d, n) = scaled.shape();
        let transposed = DMatrixView::from_slice_with_strides(scaled.as_slice(), n, d, d, 1);
        let mut c = &scaled * transposed;
        c -= &mean * mean.transpose();
        c
    }

    /// The eigenvectors of the covariance with the `m` largest eigenvalues, largest first.
    pub fn top_eigenvectors(&self, m: usize) -> Vec<DVector<f64>> {
        let eig = SymmetricEigen::new(self.covariance());
        let mut order: Vec<usize> = (0..self.dim()).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        order
            .into_iter()
            .take(m)
            .map(|k| eig.eigenvectors.column(k).clone_owned())
            .collect()
    }

    /// Draws particle indices with probability proportional to the weights
    /// ([`IndexSampler`]), for as many draws as the caller makes.
    pub fn sampler(&self) -> IndexSampler {
        let mut acc = 0.0;
        let cumulative = self
            .weights
            .iter()
            .map(|w| {
                acc += w;
                acc
            })
            .collect();
        // Rounding can leave the cumulative sum a hair below 1: a draw above it takes the
        // last live particle.
        let last_live = self.weights.iter().rposition(|&w| w > 0.0).unwrap_or(0);
        IndexSampler {
            cumulative,
            last_live,
        }
    }

    /// Absorbs one constraint: reweight by its likelihood, then resample–move if the effective
    /// sample size fell too low, regenerate if a hard cut removed all the mass, or reject it
    /// if it contradicts the hard constraints already absorbed.
    pub fn absorb(&mut self, constraint: &Constraint) -> Result<UpdateOutcome, ModelError> {
        let d = self.dim();
        if constraint.direction.len() != d {
            return Err(ModelError::Length {
                expected: d,
                got: constraint.direction.len(),
            });
        }
        let s = self.projections(&constraint.direction);
        let log_l: Vec<f64> = s
            .iter()
            .map(|&s| constraint.likelihood.log_likelihood(s))
            .collect();
        // Scale by the largest log-likelihood among live particles, so a soft update can
        // never underflow every weight to zero.
        let top = log_l
            .iter()
            .zip(&self.weights)
            .filter(|(_, &w)| w > 0.0)
            .map(|(l, _)| *l)
            .fold(f64::NEG_INFINITY, f64::max);
        if top == f64::NEG_INFINITY {
            return self.regenerate_or_reject(constraint);
        }
        // `exp(0) = 1` exactly, so the particles at the top (under a hard cut: all that keep
        // it) need no exponential.
        for (w, l) in self.weights.iter_mut().zip(&log_l) {
            let z = l - top;
            *w *= if z == 0.0 { 1.0 } else { z.exp() };
        }
        self.normalise_weights()?;
        self.record(constraint);
        let threshold = self.rejuvenation.resample_below * self.len() as f64;
        if self.effective_sample_size() < threshold {
            self.resample_move();
            Ok(UpdateOutcome::Resampled)
        } else {
            Ok(UpdateOutcome::Reweighted)
        }
    }

    fn record(&mut self, constraint: &Constraint) {
        let mut key = mix(self.history_key, constraint.likelihood.key());
        for v in constraint.direction.iter() {
            key = mix(key, v.to_bits());
        }
        self.history_key = key;
        self.constraints.push(constraint.clone());
    }

    fn regenerate_or_reject(
        &mut self,
        constraint: &Constraint,
    ) -> Result<UpdateOutcome, ModelError> {
        let mut hard: Vec<&[f64]> = self
            .constraints
            .iter()
            .filter(|c| c.likelihood == Likelihood::Hard)
            .map(|c| c.direction.as_slice())
            .collect();
        hard.push(constraint.direction.as_slice());
        match feasibility(&hard, self.dim()) {
            Feasibility::Infeasible => {
                self.counters.rejected += 1;
                Ok(UpdateOutcome::Rejected)
            }
            Feasibility::Interior { direction, margin } => {
                self.record(constraint);
                for mut col in self.particles.column_iter_mut() {
                    col.copy_from(&direction);
                }
                let n = self.len();
                self.weights = vec![1.0 / n as f64; n];
                self.step = self.step.min(margin);
                let mut rng = self.rejuvenation_rng("regenerate");
                // Every particle is the centre: one log target for all.
                let target = self.log_target();
                let centre = DMatrix::from_column_slice(self.dim(), 1, direction.as_slice());
                let mut current = vec![target.of_columns(&centre)[0]; n];
                let sweeps = self.rejuvenation.regeneration_sweeps;
                self.metropolis(&target, &mut current, sweeps, &mut rng);
                self.counters.regenerations += 1;
                Ok(UpdateOutcome::Regenerated)
            }
        }
    }

    fn rejuvenation_rng(&self, purpose: &str) -> TeachRng {
        rng_from_seed(mix(self.history_key, label_hash(purpose)))
    }

    /// Systematic resampling (one uniform offset, `N` evenly spaced positions on the
    /// cumulative weights) followed by Metropolis sweeps. Resampling leaves copies of the
    /// same particle side by side, so the log target is computed once per distinct particle
    /// and copied.
    fn resample_move(&mut self) {
        let mut rng = self.rejuvenation_rng("resample");
        let n = self.len();
        let offset: f64 = rng.random::<f64>();
        let picks = systematic_indices(&self.weights, n, offset);
        let d = self.dim();
        let src = self.particles.as_slice();
        let mut distinct = picks.clone();
        distinct.dedup();
        let sources = gather_columns(src, d, &distinct);
        self.particles = gather_columns(src, d, &picks);
        self.weights = vec![1.0 / n as f64; n];
        let target = self.log_target();
        let distinct_log = target.of_columns(&sources);
        // `picks` is non-decreasing, so its runs line up with `distinct`.
        let mut current = Vec::with_capacity(n);
        let mut at = 0;
        for (j, &i) in picks.iter().enumerate() {
            if j > 0 && i != picks[j - 1] {
                at += 1;
            }
            current.push(distinct_log[at]);
        }
        self.metropolis(&target, &mut current, self.rejuvenation.sweeps, &mut rng);
        self.counters.resamples += 1;
    }

    /// The posterior's log density `log Π_j P(c_j | x)` over the constraints absorbed so far
    /// ([`super::metropolis`]).
    fn log_target(&self) -> LogTarget<impl Fn(usize, f64) -> f64> {
        let likelihoods: Vec<Likelihood> = self.constraints.iter().map(|c| c.likelihood).collect();
        let hard: Vec<bool> = likelihoods.iter().map(|l| *l == Likelihood::Hard).collect();
        let direction = |k: usize| self.constraints[k].direction.as_slice();
        LogTarget::new(self.dim(), direction, &hard, move |k, s| {
            likelihoods[k].log_likelihood(s)
        })
    }

    /// Metropolis moves targeting the posterior `∝ Π_j P(c_j | x)` under the uniform prior:
    /// each particle proposes a tangent step and accepts with probability
    /// `min(1, Π_j P(c_j|y) / P(c_j|x))` — for hard constraints, only if all still hold
    /// ([`super::metropolis`]). `current[i]` is the log target of particle `i`. After each
    /// sweep the step is scaled by `exp(2 (rate − target))`.
    fn metropolis<F: Fn(usize, f64) -> f64 + Sync>(
        &mut self,
        target: &LogTarget<F>,
        current: &mut [f64],
        sweeps: usize,
        rng: &mut TeachRng,
    ) {
        if self.constraints.is_empty() || sweeps == 0 {
            return;
        }
        if self.rejuvenation.proposals == Proposals::Sequential {
            let (d, k) = (self.dim(), self.constraints.len());
            let directions = DMatrix::from_fn(d, k, |i, j| self.constraints[j].direction[i]);
            let likelihoods: Vec<Likelihood> =
                self.constraints.iter().map(|c| c.likelihood).collect();
            let log_likelihood = |j: usize, s: f64| likelihoods[j].log_likelihood(s);
            let moves = sequential_sweeps(
                &mut self.particles,
                &directions,
                log_likelihood,
                self.step,
                sweeps,
                self.rejuvenation.target_acceptance,
                rng,
            );
            return self.count(moves);
        }
        let moves = sweep(
            &mut self.particles,
            current,
            target,
            self.step,
            sweeps,
            self.rejuvenation.target_acceptance,
            rng,
        );
        self.count(moves);
    }

    fn count(&mut self, moves: Moves) {
        self.step = moves.step;
        self.counters.proposals += moves.proposals;
        self.counters.accepted += moves.accepted;
    }

    fn normalise_weights(&mut self) -> Result<(), ModelError> {
        let mut total = 0.0;
        for (index, &value) in self.weights.iter().enumerate() {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ModelError::Weight { index, value });
            }
            total += value;
        }
        if total.is_nan() || total <= 0.0 {
            return Err(ModelError::ZeroMass);
        }
        self.weights.iter_mut().for_each(|w| *w /= total);
        Ok(())
    }
}

/// Systematic resampling: the indices hit by the `n` positions `(k + offset)/n`,
/// `k = 0..n`, on the cumulative weights (`offset ∈ [0, 1)`). Every particle of weight `w`
/// is picked `⌊n w⌋` or `⌈n w⌉` times; a particle of zero weight never is.
pub fn systematic_indices(weights: &[f64], n: usize, offset: f64) -> Vec<usize> {
    let mut picks = Vec::with_capacity(n);
    let last_live = weights.iter().rposition(|&w| w > 0.0).unwrap_or(0);
    let mut i = 0;
    let mut acc = weights.first().copied().unwrap_or(0.0);
    for k in 0..n {
        let pos = (k as f64 + offset) / n as f64;
        while pos >= acc && i < last_live {
            i += 1;
            acc += weights[i];
        }
        picks.push(i);
    }
    picks
}

/// The columns `picks` of the column-major `d × ·` matrix `src`, as a `d × picks.len()`
/// matrix (copied four numbers at a time: a copy of one short column through `memcpy` costs
/// more than the copy).
fn gather_columns(src: &[f64], d: usize, picks: &[usize]) -> DMatrix<f64> {
    let mut out = DMatrix::zeros(d, picks.len());
    for (col, &i) in out.as_mut_slice().chunks_exact_mut(d).zip(picks) {
        let from = &src[i * d..(i + 1) * d];
        let (head, tail) = col.split_at_mut(d - d % 4);
        for (o, s) in head.chunks_exact_mut(4).zip(from.chunks_exact(4)) {
            o.copy_from_slice(s);
        }
        tail.copy_from_slice(&from[d - d % 4..]);
    }
    out
}

/// Particle indices drawn with probability proportional to the weights: the running sums
/// `acc_i = w_0 + … + w_i`, added once in order, and for a draw `u ~ U[0, 1)` the first `i`
/// with `u < acc_i`, found by bisection (the sums do not decrease), so a draw costs
/// `log N`, not a scan of the weights. It is the index a scan adding the weights one by one
/// would stop at, the same sums bit for bit.
#[derive(Debug, Clone)]
pub struct IndexSampler {
    cumulative: Vec<f64>,
    last_live: usize,
}

impl IndexSampler {
    /// One draw, one number from `rng`.
    pub fn draw<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        let u: f64 = rng.random::<f64>();
        let i = self.cumulative.partition_point(|&acc| acc <= u);
        if i < self.cumulative.len() {
            i
        } else {
            self.last_live
        }
    }
}

/// How many projections [`Belief::projection_blocks`] makes at a time: 128 KiB, well inside a core's
/// second-level cache, where the whole `C × N` product (2.5 MB for 64 directions and 5000
/// particles) went out to memory and back.
const CUT_BLOCK: usize = 16 * 1024;

/// The fewest particles in a block of [`Belief::projection_blocks`]: nalgebra multiplies a matrix of
/// at most 5 columns by its own loops, not by the blocked kernel of the whole product, and
/// their sums round differently.
const MIN_CUT_BLOCK: usize = 8;

/// Adds each particle's weight `w_i` to `below[c]` where its projection `s_ci` on direction
/// `c` is negative and to `above[c]` where it is positive; `s` is the `C × N` projection
/// matrix in column-major order (column `i` = particle `i`). Branch-free sums (they
/// vectorise; the signs are random, so branches would mispredict): adding `+0.0` leaves a sum
/// of non-negative weights unchanged, so these are the sums of the weights on each side, term
/// for term. Particles of zero weight add nothing and are skipped. Compiled for several
/// instruction sets (AVX2 where the processor has it, chosen at run time).
#[multiversion(targets("x86_64+avx2", "x86_64+avx"))]
fn side_masses(s: &[f64], count: usize, weights: &[f64], below: &mut [f64], above: &mut [f64]) {
    if count == 0 {
        return;
    }
    for (col, &w) in s.chunks_exact(count).zip(weights) {
        if w == 0.0 {
            continue;
        }
        for ((lo, hi), &p) in below.iter_mut().zip(above.iter_mut()).zip(col) {
            *lo += if p < 0.0 { w } else { 0.0 };
            *hi += if p > 0.0 { w } else { 0.0 };
        }
    }
}

#[cfg(test)]
mod tests;
