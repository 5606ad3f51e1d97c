//! Metropolis moves on the sphere: the "move" of resample–move ([`super::belief`]).
//!
//! The target is the posterior under the uniform prior on `S^{d-1}`,
//! `π(x) ∝ Π_k P(c_k | a_k·x)`, one factor per absorbed constraint (paper §3.1). A hard
//! factor is `1[a_k·x ≥ 0]`, so in logs
//!
//! ```text
//!   log π(x) = −∞                                  if a_k·x < 0 for some hard k,
//!            = Σ_{soft k} log P(c_k | a_k·x)         otherwise,
//! ```
//!
//! a count of violated hard constraints (branch-free, it vectorises) and a sum over the soft
//! ones only: the hard factors add exactly 0 where they hold.
//!
//! A sweep moves every particle once: it proposes `y` by a tangent-space Gaussian step
//! ([`super::sphere::tangent_direction`]: symmetric, so no Hastings factor) and accepts with
//! probability `min(1, π(y)/π(x))`, i.e. when `ln U < log π(y) − log π(x)`. Where the
//! difference is `≥ 0` the proposal is accepted without drawing `U` (`ln U < 0` for every
//! `U ∈ [0, 1)`), so a target of hard constraints only never draws one; otherwise `U` is drawn
//! then, from the same generator. The proposal is projected before it is normalised
//! (`a·y` has the sign of `a·y/|y|`), and normalised only if it is accepted or a soft
//! constraint needs its projections. After each sweep the step is scaled by
//! `exp(2 (rate − target rate))`.
//!
//! The particles are moved in blocks of [`BLOCK`] columns: the block's normals (one bulk
//! draw, [`super::gaussian`]), its proposals, their projections on every constraint (one
//! matrix product `A Y`, `K × d` by `d × B`) and the acceptances, while the block is in
//! cache. Each block of each sweep has its own generator, so blocks run in parallel and the
//! draws are still a deterministic function of the belief's generator: in a block, the
//! normals, then the uniforms its acceptances need, in particle order.

use multiversion::multiversion;
use nalgebra::DMatrix;
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use super::gaussian::fill_standard_normal;
use super::rng::{mix, rng_from_seed, TeachRng};
use super::sphere::{dot, tangent_direction};

/// Particles moved together: their normals, proposals and projections stay in cache.
pub const BLOCK: usize = 256;

/// `log π` of the module doc, from the constraints' directions and kinds. The hard
/// constraints are kept as the first rows, so their test is one pass over a prefix of each
/// column of projections; the soft ones keep their order, so their sum is the same sum.
pub struct LogTarget<F> {
    /// `K × d`: the directions `a_k`, hard constraints first.
    directions: DMatrix<f64>,
    /// How many of the rows are hard.
    hard: usize,
    /// For each soft row, the constraint it came from.
    soft: Vec<usize>,
    /// `log P(c_k | s)` of soft constraint `k` at the projection `s`.
    log_likelihood: F,
}

impl<F: Fn(usize, f64) -> f64> LogTarget<F> {
    /// The target of constraints `k = 0..K` with directions `direction(k)` (of length `d`);
    /// `hard[k]` says whether constraint `k` is an indicator, and `log_likelihood(k, s)` is
    /// the log-likelihood of the others.
    pub fn new<'a>(
        d: usize,
        direction: impl Fn(usize) -> &'a [f64],
        hard: &[bool],
        log_likelihood: F,
    ) -> Self {
        let (rows_hard, soft): (Vec<usize>, Vec<usize>) = (0..hard.len()).partition(|&k| hard[k]);
        let order: Vec<usize> = rows_hard.iter().chain(&soft).copied().collect();
        let directions = DMatrix::from_fn(order.len(), d, |row, i| direction(order[row])[i]);
        LogTarget {
            directions,
            hard: rows_hard.len(),
            soft,
            log_likelihood,
        }
    }

    /// `log π` of a point `y / ρ` (`ρ > 0`) from the projections `s_k = a_k·y` of `y`
    /// (rows in this target's order): `−∞` if a hard projection is negative or NaN (the sign
    /// of `a_k·y` is that of `a_k·y/ρ`), else the soft log-likelihoods at `s_k / ρ`, summed.
    pub fn at(&self, s: &[f64], rho: f64) -> f64 {
        let (hard, soft) = s.split_at(self.hard);
        let holds = hard.iter().fold(true, |ok, &s| ok & (s >= 0.0));
        if !holds {
            return f64::NEG_INFINITY;
        }
        soft.iter()
            .zip(&self.soft)
            .map(|(&s, &k)| (self.log_likelihood)(k, s / rho))
            .sum()
    }

    /// Whether every constraint is hard (then `log π` is 0 or `−∞`).
    pub fn all_hard(&self) -> bool {
        self.soft.is_empty()
    }

    /// `log π` of every column of `points` (`d × M`, unit vectors), through one matrix
    /// product.
    pub fn of_columns(&self, points: &DMatrix<f64>) -> Vec<f64> {
        let k = self.directions.nrows();
        let s = &self.directions * points;
        (0..points.ncols())
            .map(|j| self.at(&s.as_slice()[j * k..(j + 1) * k], 1.0))
            .collect()
    }
}

/// What a run of sweeps did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moves {
    pub proposals: u64,
    pub accepted: u64,
    /// The step size after adaptation.
    pub step: f64,
}

/// `sweeps` Metropolis sweeps over the columns of `particles` (`d × N`, unit vectors) toward
/// `target`, from the step size `step`; `current[i]` is `log π` of particle `i` and is kept up
/// to date. The step adapts toward `target_acceptance` after each sweep, within `[10⁻⁶, π]`.
///
/// The blocks of a sweep are moved in parallel (rayon, on the pool the caller runs in). Each
/// draws from its own generator, seeded by one draw `σ₀` from `rng` and its place:
/// `(σ₀, sweep, block)`. The result is therefore the same however the blocks are scheduled,
/// on any number of threads.
pub fn sweep<F, R>(
    particles: &mut DMatrix<f64>,
    current: &mut [f64],
    target: &LogTarget<F>,
    step: f64,
    sweeps: usize,
    target_acceptance: f64,
    rng: &mut R,
) -> Moves
where
    F: Fn(usize, f64) -> f64 + Sync,
    R: Rng + ?Sized,
{
    let (d, n) = particles.shape();
    let seed = rng.next_u64();
    let mut moves = Moves {
        proposals: 0,
        accepted: 0,
        step,
    };
    for t in 0..sweeps {
        let sigma = moves.step;
        let accepted: u64 = particles
            .as_mut_slice()
            .par_chunks_mut(d * BLOCK)
            .zip(current.par_chunks_mut(BLOCK))
            .enumerate()
            .map_init(
                || Scratch::new(d, target.directions.nrows()),
                |scratch, (b, (xs, cur))| {
                    let mut rng = rng_from_seed(mix(mix(seed, t as u64), b as u64));
                    move_block(xs, cur, target, sigma, &mut rng, scratch)
                },
            )
            .sum();
        let rate = accepted as f64 / n as f64;
        moves.proposals += n as u64;
        moves.accepted += accepted;
        let scale = (2.0 * (rate - target_acceptance)).exp();
        moves.step = (moves.step * scale).clamp(1e-6, std::f64::consts::PI);
    }
    moves
}

/// Buffers for one block: its normals (and the words they come from), proposals and their
/// projections.
struct Scratch {
    normals: Vec<f64>,
    words: Vec<u32>,
    proposal: DMatrix<f64>,
    projections: DMatrix<f64>,
}

impl Scratch {
    fn new(d: usize, k: usize) -> Self {
        Scratch {
            normals: vec![0.0; d * BLOCK],
            words: Vec::with_capacity(d * BLOCK),
            proposal: DMatrix::zeros(d, BLOCK),
            projections: DMatrix::zeros(k, BLOCK),
        }
    }
}

/// One Metropolis step of every particle of a block (`xs`, `d × m` column-major, with log
/// targets `current`); returns how many moved.
fn move_block<F: Fn(usize, f64) -> f64>(
    xs: &mut [f64],
    current: &mut [f64],
    target: &LogTarget<F>,
    sigma: f64,
    rng: &mut TeachRng,
    scratch: &mut Scratch,
) -> u64 {
    let m = current.len();
    let d = xs.len() / m;
    let k = target.directions.nrows();
    let normals = &mut scratch.normals[..d * m];
    fill_standard_normal(rng, &mut scratch.words, normals);
    propose(
        xs,
        normals,
        sigma,
        d,
        &mut scratch.proposal.as_mut_slice()[..d * m],
    );
    scratch.projections.columns_mut(0, m).gemm(
        1.0,
        &target.directions,
        &scratch.proposal.columns(0, m),
        0.0,
    );
    let ys = scratch.proposal.as_slice();
    let projections = scratch.projections.as_slice();
    if target.all_hard() {
        return accept_feasible(xs, ys, projections, current, d, k);
    }
    let ys = ys.chunks_exact(d);
    let projections = (0..m).map(|j| &projections[j * k..(j + 1) * k]);
    let columns = xs.chunks_exact_mut(d).zip(ys).zip(projections);
    let mut accepted = 0;
    for (((x, y), sy), cur) in columns.zip(current) {
        let rho = dot(y, y).sqrt();
        let lp = target.at(sy, rho);
        let diff = lp - *cur;
        if lp > f64::NEG_INFINITY && (diff >= 0.0 || rng.random::<f64>().ln() < diff) {
            set_normalised(x, y, rho);
            *cur = lp;
            accepted += 1;
        }
    }
    accepted
}

/// The acceptances of a block under hard constraints alone: `log π` is 0 where they all
/// hold and `−∞` elsewhere, so a proposal is accepted exactly when it satisfies every one
/// (`ln U < 0 − log π(x)` for every `U ∈ [0, 1)`), and no uniform is drawn.
#[multiversion(targets("x86_64+avx512f+avx512dq+avx512vl", "x86_64+avx2+fma"))]
fn accept_feasible(
    xs: &mut [f64],
    ys: &[f64],
    projections: &[f64],
    current: &mut [f64],
    d: usize,
    k: usize,
) -> u64 {
    let mut accepted = 0;
    let columns = xs.chunks_exact_mut(d).zip(ys.chunks_exact(d));
    for (j, ((x, y), cur)) in columns.zip(current).enumerate() {
        let s = &projections[j * k..(j + 1) * k];
        if s.iter().fold(true, |ok, &s| ok & (s >= 0.0)) {
            set_normalised(x, y, dot(y, y).sqrt());
            *cur = 0.0;
            accepted += 1;
        }
    }
    accepted
}

/// `x = y / ρ`.
#[inline]
fn set_normalised(x: &mut [f64], y: &[f64], rho: f64) {
    let inv = 1.0 / rho;
    for (xi, yi) in x.iter_mut().zip(y) {
        *xi = yi * inv;
    }
}

/// Sweeps with [`super::rejuvenation::Proposals::Sequential`]: one particle at a time, its
/// `d` normals and then its uniform drawn from `rng`, the projections of all proposals one
/// matrix product (`directions` is `d × K`, in the order the constraints were absorbed), and
/// `log π` the sum of every constraint's `log_likelihood(k, s)` in that order. It repeats,
/// operation for operation, how beliefs were moved before blocked proposals, so a session
/// saved then replays bit for bit. `particles` is `d × N`.
pub fn sequential_sweeps<L: Fn(usize, f64) -> f64, R: Rng + ?Sized>(
    particles: &mut DMatrix<f64>,
    directions: &DMatrix<f64>,
    log_likelihood: L,
    step: f64,
    sweeps: usize,
    target_acceptance: f64,
    rng: &mut R,
) -> Moves {
    let (d, n) = particles.shape();
    let log_target = |s: &[f64]| -> f64 {
        let mut total = 0.0;
        for (k, s) in s.iter().enumerate() {
            total += log_likelihood(k, *s);
            if total == f64::NEG_INFINITY {
                break;
            }
        }
        total
    };
    let normals = directions.transpose(); // K × d, so projections are one GEMM
    let current_s = &normals * &*particles; // K × N
    let mut current: Vec<f64> = current_s
        .column_iter()
        .map(|c| log_target(c.as_slice()))
        .collect();
    let mut moves = Moves {
        proposals: 0,
        accepted: 0,
        step,
    };
    let mut proposal = DMatrix::zeros(d, n);
    for _ in 0..sweeps {
        let sources = particles.as_slice().chunks_exact(d);
        for (x, out) in sources.zip(proposal.as_mut_slice().chunks_exact_mut(d)) {
            sequential_tangent_step(x, moves.step, rng, out);
        }
        let s = &normals * &proposal;
        let mut accepted = 0u64;
        for (i, (col, cur)) in s.column_iter().zip(current.iter_mut()).enumerate() {
            let lp = log_target(col.as_slice());
            let u: f64 = rng.random::<f64>();
            if lp > f64::NEG_INFINITY && u.ln() < lp - *cur {
                particles.column_mut(i).copy_from(&proposal.column(i));
                *cur = lp;
                accepted += 1;
            }
        }
        let rate = accepted as f64 / n as f64;
        moves.proposals += n as u64;
        moves.accepted += accepted;
        let scale = (2.0 * (rate - target_acceptance)).exp();
        moves.step = (moves.step * scale).clamp(1e-6, std::f64::consts::PI);
    }
    moves
}

/// The tangent step of [`sequential_sweeps`]: the normals drawn one at a time, and the sums
/// of [`tangent_direction`] and of the norm taken in order, one term after another.
fn sequential_tangent_step<R: Rng + ?Sized>(x: &[f64], sigma: f64, rng: &mut R, out: &mut [f64]) {
    let mut radial = 0.0;
    for (o, xi) in out.iter_mut().zip(x) {
        let g: f64 = StandardNormal.sample(rng);
        *o = g;
        radial += g * xi;
    }
    let mut norm2 = 0.0;
    for (o, xi) in out.iter_mut().zip(x) {
        *o = xi + sigma * (*o - radial * xi);
        norm2 += *o * *o;
    }
    let inv = 1.0 / norm2.sqrt();
    for o in out.iter_mut() {
        *o *= inv;
    }
}

/// The tangent steps of a block before normalisation ([`tangent_direction`]): column `j` of
/// `out` from column `j` of `xs` and of `normals` (all `d` rows, column-major).
#[multiversion(targets("x86_64+avx512f+avx512dq+avx512vl", "x86_64+avx2+fma"))]
fn propose(xs: &[f64], normals: &[f64], sigma: f64, d: usize, out: &mut [f64]) {
    let columns = xs.chunks_exact(d).zip(normals.chunks_exact(d));
    for ((x, g), y) in columns.zip(out.chunks_exact_mut(d)) {
        tangent_direction(x, sigma, g, y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::response::log_sigmoid;
    use crate::core::sphere::{normalize, uniform_cloud};
    use nalgebra::DVector;

    /// A hard cut `a·x ≥ 0` and a soft one `σ(3 b·x)` on `S²`.
    fn directions() -> [DVector<f64>; 2] {
        let unit = |v: [f64; 3]| normalize(DVector::from_row_slice(&v)).unwrap();
        [unit([1.0, 0.2, 0.0]), unit([0.0, 1.0, 0.5])]
    }

    fn log_likelihood(k: usize, s: f64) -> f64 {
        if k == 0 {
            if s >= 0.0 {
                0.0
            } else {
                f64::NEG_INFINITY
            }
        } else {
            log_sigmoid(3.0 * s)
        }
    }

    /// The posterior mean by importance sampling: 400 000 uniform points weighted by the
    /// likelihoods.
    fn posterior_mean() -> DVector<f64> {
        let [a, b] = directions();
        let cloud = uniform_cloud(3, 400_000, &mut rng_from_seed(8));
        let (mut mean, mut total) = (DVector::zeros(3), 0.0);
        for x in cloud.column_iter() {
            let w = (log_likelihood(0, a.dot(&x)) + log_likelihood(1, b.dot(&x))).exp();
            mean += x * w;
            total += w;
        }
        mean / total
    }

    /// Both samplers, started with every particle at one feasible point, reach the posterior:
    /// the particles' mean matches the importance-sampled mean within 0.03 per coordinate
    /// (4000 particles: a standard error near 0.01), every particle keeps the hard cut, and
    /// the acceptance rate adapts toward its target.
    #[test]
    fn the_sweeps_sample_the_posterior() {
        let [a, b] = directions();
        let truth = posterior_mean();
        let n = 4000;
        let start = normalize(DVector::from_row_slice(&[1.0, 0.0, 0.0])).unwrap();
        let columns: Vec<DVector<f64>> = vec![start.clone(); n];
        let by_rows = |k: usize| if k == 0 { a.as_slice() } else { b.as_slice() };
        for blocked in [true, false] {
            let mut particles = DMatrix::from_columns(&columns);
            let mut rng = rng_from_seed(21);
            let moves = if blocked {
                let target = LogTarget::new(3, by_rows, &[true, false], log_likelihood);
                let mut current = target.of_columns(&particles);
                sweep(
                    &mut particles,
                    &mut current,
                    &target,
                    0.5,
                    40,
                    0.3,
                    &mut rng,
                )
            } else {
                let directions = DMatrix::from_columns(&[a.clone(), b.clone()]);
                sequential_sweeps(
                    &mut particles,
                    &directions,
                    log_likelihood,
                    0.5,
                    40,
                    0.3,
                    &mut rng,
                )
            };
            let mean = particles.column_mean();
            for i in 0..3 {
                assert!(
                    (mean[i] - truth[i]).abs() < 0.03,
                    "blocked {blocked}: mean {mean} vs posterior {truth}"
                );
            }
            for x in particles.column_iter() {
                assert!(a.dot(&x) >= 0.0);
                assert!((x.norm() - 1.0).abs() < 1e-12);
            }
            let rate = moves.accepted as f64 / moves.proposals as f64;
            assert!(
                rate > 0.15 && rate < 0.6,
                "blocked {blocked}: acceptance {rate}"
            );
        }
    }
}
