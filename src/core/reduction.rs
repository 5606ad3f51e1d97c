//! Reducing a belief to a few representative points for the Earth Mover's Distance.
//!
//! Exact transport between two 5000-particle beliefs is a 25-million-arc problem; the
//! reported metric and ToM-2 scoring instead compare `n`-point reductions (defaults 500 and
//! 200). A reduction is systematic resampling with a *shared* offset: both beliefs of a
//! comparison use the same `u ∈ [0,1)`, so two identical beliefs reduce to identical point
//! sets and their distance is exactly 0. Each reduced point carries weight `1/n` (repeats
//! are kept, not merged), so a comparison of two reductions is an assignment problem
//! ([`equal_weight_emd`]; none at all when the two reductions are the same points).

use std::sync::Mutex;
use std::time::Instant;

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use super::belief::{systematic_indices, Belief};
use super::error::ModelError;
use super::transport::{
    emd_geodesic, emd_geodesic_memory, CostMatrix, SimplexProgress, TransportError, TransportSolver,
};

/// How many points per belief the EMD uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EmdPoints {
    /// Systematic reduction to `n` equal-weight points.
    Reduced(usize),
    /// Transport between the full weighted beliefs (slow: `N × N` arcs).
    Full,
}

impl EmdPoints {
    pub fn validate(self) -> Result<Self, ModelError> {
        match self {
            EmdPoints::Reduced(0) => Err(ModelError::Setting {
                what: "emd points",
                min: 1,
                got: 0,
            }),
            other => Ok(other),
        }
    }
}

/// About how many bytes one model error between two `particles`-particle beliefs in `d`
/// dimensions takes with `points`:
///
/// - [`EmdPoints::Reduced`]`(n)`: the two reductions and the dense `n × n` cost matrix
///   (8 bytes an entry) with the solver's `O(n)` workspace ([`dense_emd_memory`]);
/// - [`EmdPoints::Full`]: the two beliefs' positive-weight particles (at most all of them)
///   and what the network simplex allocates for them ([`emd_geodesic_memory`]: `f32` costs,
///   4 bytes an entry, and `O(N·d)` besides). With 50 000 particles that is about 10 GB.
///
/// The sampling floor of a full belief takes nothing ([`sampling_floor`]).
pub fn emd_memory(points: EmdPoints, particles: usize, d: usize) -> u64 {
    match points {
        EmdPoints::Reduced(_) => dense_emd_memory(points, particles, d),
        EmdPoints::Full => {
            let n = particles as u64;
            let reductions = n.saturating_mul(16 * (d as u64 + 1));
            emd_geodesic_memory(particles, particles, d).saturating_add(reductions)
        }
    }
}

/// About how many bytes one EMD by a dense cost matrix takes with `points`, as
/// [`CostMatrix::geodesic`] and [`TransportSolver`] allocate it: the `n × n` matrix (8 bytes
/// an entry, `n` the points per belief, all particles for [`EmdPoints::Full`]) plus the two
/// point sets and the solver's `O(n)` workspace (ToM-2 scoring's path for any `points`).
pub fn dense_emd_memory(points: EmdPoints, particles: usize, d: usize) -> u64 {
    let n = match points {
        EmdPoints::Full => particles,
        EmdPoints::Reduced(k) => k,
    } as u64;
    let matrix = n.saturating_mul(n).saturating_mul(8);
    let points_and_workspace = n.saturating_mul(16 * d as u64 + 128);
    matrix.saturating_add(points_and_workspace)
}

/// Seconds per `n·m·(n + m)` of a full-belief EMD ([`full_model_error`]), measured on a
/// shared 2-core machine: 2.1–3.4 s for 5,000 × 3,522 particles at d = 20 (the upper end).
const FULL_EMD_SECONDS: f64 = 2.3e-11;

/// About how many seconds [`full_model_error`] takes between beliefs of `n` and `m`
/// positive-weight particles (in the paper's d = 20; for the estimates shown before a
/// solve). The pivots grow with `n + m` and each prices `√(n·m)` arcs and re-hangs a
/// subtree, so `n·m·(n + m)` over-counts large problems a little: the estimate errs long.
pub fn full_emd_seconds(n: usize, m: usize) -> f64 {
    let (n, m) = (n as f64, m as f64);
    FULL_EMD_SECONDS * n * m * (n + m)
}

/// A full-belief EMD under way, as an [`EmdMeter`] shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmdRun {
    /// Positive-weight particles of the two beliefs (model, learner).
    pub sources: usize,
    pub targets: usize,
    /// [`full_emd_seconds`] for them.
    pub estimate_s: f64,
    pub started: Instant,
    /// The solver's last report (every thousand pivots), if any yet.
    pub progress: Option<SimplexProgress>,
}

/// Where a full-belief EMD ([`metered_full_model_error`]) reports how far it has got, for
/// another thread to show (the console's status line) while the solve runs: empty between
/// solves.
#[derive(Debug, Default)]
pub struct EmdMeter {
    run: Mutex<Option<EmdRun>>,
}

impl EmdMeter {
    /// The solve under way, if any.
    pub fn current(&self) -> Option<EmdRun> {
        *self.lock()
    }

    /// Shows `run` as the solve under way (`None`: none), as [`metered_full_model_error`]
    /// does.
    pub fn set(&self, run: Option<EmdRun>) {
        *self.lock() = run;
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Option<EmdRun>> {
        // The meter holds plain numbers: a writer that panicked left them whole.
        self.run
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// [`full_model_error`], reporting to `meter` while it runs: the sizes and the estimate when
/// it starts, the solver's progress every thousand pivots, and nothing once it is done
/// (whatever the result).
pub fn metered_full_model_error(
    model: &Belief,
    learner: &Belief,
    meter: &EmdMeter,
) -> Result<f64, ModelError> {
    let live = |b: &Belief| b.weights().iter().filter(|&&w| w > 0.0).count();
    let (sources, targets) = (live(model), live(learner));
    meter.set(Some(EmdRun {
        sources,
        targets,
        estimate_s: full_emd_seconds(sources, targets),
        started: Instant::now(),
        progress: None,
    }));
    let result = full_model_error(model, learner, &mut |p| {
        if let Some(run) = meter.lock().as_mut() {
            run.progress = Some(p);
        }
    });
    meter.set(None);
    result
}

/// A weighted point set standing in for a belief.
#[derive(Debug, Clone, PartialEq)]
pub struct Reduced {
    /// `d × n`, one point per column.
    pub points: DMatrix<f64>,
    pub weights: Vec<f64>,
}

/// Reduces `belief` as `points` says, with systematic offset `offset ∈ [0, 1)`.
pub fn reduce(belief: &Belief, points: EmdPoints, offset: f64) -> Reduced {
    match points {
        EmdPoints::Full => {
            let live: Vec<usize> = (0..belief.len())
                .filter(|&i| belief.weights()[i] > 0.0)
                .collect();
            Reduced {
                points: belief.particles().select_columns(&live),
                weights: live.iter().map(|&i| belief.weights()[i]).collect(),
            }
        }
        EmdPoints::Reduced(n) => {
            let picks = systematic_indices(belief.weights(), n, offset);
            Reduced {
                points: belief.particles().select_columns(&picks),
                weights: vec![1.0 / n as f64; n],
            }
        }
    }
}

/// The teacher-model error `D(model ‖ learner)`: EMD with geodesic ground cost between the
/// two beliefs, reduced with the shared `offset`. With [`EmdPoints::Full`] it is
/// [`full_model_error`] (no progress reports).
pub fn model_error(
    model: &Belief,
    learner: &Belief,
    points: EmdPoints,
    offset: f64,
    solver: &mut TransportSolver,
) -> Result<f64, ModelError> {
    if points == EmdPoints::Full {
        return full_model_error(model, learner, &mut |_| {});
    }
    let b = reduce(learner, points, offset);
    reduced_model_error(model, &b, points, offset, solver)
}

/// [`model_error`] for [`EmdPoints::Reduced`] against the learner's reduction `learner`
/// (`reduce(learner, points, offset)`), made once for every seat of a round: the same
/// reductions and the same solve, so the same bits.
///
/// # Panics
///
/// If `points` is [`EmdPoints::Full`] (a full belief is not reduced).
pub fn reduced_model_error(
    model: &Belief,
    learner: &Reduced,
    points: EmdPoints,
    offset: f64,
    solver: &mut TransportSolver,
) -> Result<f64, ModelError> {
    assert!(
        points != EmdPoints::Full,
        "a full model error is not reduced"
    );
    let a = reduce(model, points, offset);
    Ok(equal_weight_emd(&a.points, &learner.points, solver)?)
}

/// `D(model ‖ learner)` between the full weighted beliefs (their positive-weight particles):
/// the exact EMD by the network simplex ([`emd_geodesic`]: pivots chosen from `f32` costs,
/// an `N × N` matrix of 4 bytes an entry, then an exact phase on `f64` costs, so no `f64`
/// matrix is built); `progress` is called every thousand pivots.
pub fn full_model_error(
    model: &Belief,
    learner: &Belief,
    progress: &mut dyn FnMut(SimplexProgress),
) -> Result<f64, ModelError> {
    let a = reduce(model, EmdPoints::Full, 0.0);
    let b = reduce(learner, EmdPoints::Full, 0.0);
    // The same weighted points (every model at the start of a session): exactly 0, as the
    // solve would give from its plan on zero-cost arcs, without it.
    if a == b && a.weights.iter().all(|w| w.is_finite()) {
        return Ok(0.0);
    }
    Ok(emd_geodesic(
        &a.points, &a.weights, &b.points, &b.weights, progress,
    )?)
}

/// The EMD's sampling floor at this belief: the distance between two independent
/// reductions of the learner's own belief (offsets `offset` and `offset + ½`). A model error
/// at or below it is indistinguishable from sampling noise.
///
/// With [`EmdPoints::Full`] there is no sampling: both "reductions" are the belief itself,
/// and the EMD of a distribution with itself is exactly `0` (it is a metric; the solvers
/// return exactly `0.0` there too, from a plan on zero-cost arcs), so no solve is made.
pub fn sampling_floor(
    learner: &Belief,
    points: EmdPoints,
    offset: f64,
    solver: &mut TransportSolver,
) -> Result<f64, ModelError> {
    if points == EmdPoints::Full {
        return Ok(0.0);
    }
    let a = reduce(learner, points, offset);
    reduced_sampling_floor(learner, &a, points, offset, solver)
}

/// [`sampling_floor`] for [`EmdPoints::Reduced`] with the learner's reduction at `offset`
/// already made (`reduced`, the one its model errors of the round use): the same bits.
///
/// # Panics
///
/// If `points` is [`EmdPoints::Full`].
pub fn reduced_sampling_floor(
    learner: &Belief,
    reduced: &Reduced,
    points: EmdPoints,
    offset: f64,
    solver: &mut TransportSolver,
) -> Result<f64, ModelError> {
    assert!(
        points != EmdPoints::Full,
        "a full belief has no sampling floor"
    );
    let other = (offset + 0.5).fract();
    let b = reduce(learner, points, other);
    Ok(equal_weight_emd(&reduced.points, &b.points, solver)?)
}

/// The EMD under the geodesic cost between two sets of `n` points of weight `1/n` each (the
/// columns of `a` and `b`, repeats allowed), with the points the two share paired off first
/// (bitwise-identical points, each as often as both sides hold it): the exact assignment of
/// the `n'` points left on each side, the more concentrated of the two as its rows
/// (`concentrated_rows`), its value scaled by `n'/n`, and exactly `0.0` with no
/// cost matrix when nothing is left (the same multiset of points, such as every seat's model
/// at the start of a session).
///
/// This is the EMD of the whole sets: the angle is a metric, so by the Kantorovich–Rubinstein
/// duality `W₁(μ, ν)` depends only on `μ − ν`, and the mass the two share stays where it is
/// in an optimal plan: `W₁(μ, ν) = (n'/n)·W₁(μ', ν')` for the normalised rests `μ'`, `ν'`.
/// Pairing off changes the order of the value's sum, so its last bits are not those of the
/// whole assignment (solver version 2; they agree to about `1e-15` relative). Reduced beliefs
/// share points through resampling (a particle drawn twice, a rejected move); on `sim fig2a`
/// 6.7% of the points of a problem are paired off on average, 12% in the half of the problems
/// that share any, and the assignment's cost grows faster than `n'`.
///
/// # Panics
///
/// If `a` and `b` have different shapes.
pub fn equal_weight_emd(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    solver: &mut TransportSolver,
) -> Result<f64, TransportError> {
    assert_eq!(a.shape(), b.shape(), "two point sets of the same shape");
    let n = a.ncols();
    let (rest_a, rest_b) = unshared(a, b);
    let left = rest_a.len();
    if left == 0 {
        return Ok(0.0);
    }
    let w = vec![1.0 / left as f64; left];
    if left == n {
        // Nothing shared: the whole sets, unscaled.
        return solver.emd(&concentrated_rows(a, b), &w, &w);
    }
    let rest = concentrated_rows(&a.select_columns(&rest_a), &b.select_columns(&rest_b));
    Ok(solver.emd(&rest, &w, &w)? * left as f64 / n as f64)
}

/// The geodesic cost matrix between the point sets `a` and `b` with the more concentrated
/// of the two as its rows: `b`'s when its mean point is longer (the mean resultant length
/// `‖Σ_j x_j‖ / n`, 1 for a single point and near 0 for points spread over the sphere), `a`'s
/// otherwise. The EMD is symmetric, so either orientation gives it (solver version 3).
///
/// The assignment solver's column reduction gives each column its cheapest row: with a
/// spread-out set as the columns, their cheapest rows are many different points of the
/// concentrated set (each spread point sees the side of the cluster that faces it), so many
/// columns are assigned at once; the other way round, the whole concentrated set has the same
/// few cheapest rows, and the free rows left to the augmenting searches are several times as
/// many. A stale teacher model against a learner that has learnt is that case. Measured on
/// the 395 assignments of one `sim fig2a` trial, side by side in two runs: 14–17% less solve
/// time with this choice than with `a` always as the rows (the best of the two orientations
/// for each problem would save 21–23%), for `O(n·d)` work.
fn concentrated_rows(a: &DMatrix<f64>, b: &DMatrix<f64>) -> CostMatrix {
    // The two sets have the same number of points: their sums' lengths compare as their means'.
    let resultant = |p: &DMatrix<f64>| p.column_sum().norm();
    if resultant(b) > resultant(a) {
        CostMatrix::geodesic(b, a)
    } else {
        CostMatrix::geodesic(a, b)
    }
}

/// The columns of `a` and of `b` left once the points the two share are paired off, in
/// their order: a point found `r` times in `a` and `s` times in `b` (bitwise-identical
/// finite columns) is paired off `min(r, s)` times, its first copies on each side, so both
/// sides keep the same number of columns. (A point with a coordinate that is not finite is
/// never paired off: its costs reach the solver, which rejects them.) Each side's columns
/// are sorted by a hash of their bits, then by the bits themselves (so equal points are
/// adjacent, in their order), and the two sorted lists are merged.
fn unshared(a: &DMatrix<f64>, b: &DMatrix<f64>) -> (Vec<usize>, Vec<usize>) {
    let d = a.nrows();
    if d == 0 {
        // Points with no coordinates are all the same point.
        return (vec![], vec![]);
    }
    let by_bits =
        |x: &[f64], y: &[f64]| (x.iter().map(|v| v.to_bits())).cmp(y.iter().map(|v| v.to_bits()));
    let hashes = |p: &DMatrix<f64>| {
        (0..p.ncols())
            .map(|j| {
                column(p, d, j)
                    .iter()
                    .fold(0xcbf2_9ce4_8422_2325_u64, |h, v| {
                        (h ^ v.to_bits()).wrapping_mul(0x0000_0100_0000_01b3)
                    })
            })
            .collect::<Vec<u64>>()
    };
    let (ha, hb) = (hashes(a), hashes(b));
    let sorted = |p: &DMatrix<f64>, h: &[u64]| {
        let mut order: Vec<usize> = (0..p.ncols()).collect();
        order.sort_by(|&i, &j| {
            h[i].cmp(&h[j])
                .then_with(|| by_bits(column(p, d, i), column(p, d, j)))
                .then(i.cmp(&j))
        });
        order
    };
    let (sa, sb) = (sorted(a, &ha), sorted(b, &hb));
    let (mut paired_a, mut paired_b) = (vec![false; a.ncols()], vec![false; b.ncols()]);
    let (mut i, mut j) = (0, 0);
    while i < sa.len() && j < sb.len() {
        let (x, y) = (column(a, d, sa[i]), column(b, d, sb[j]));
        match ha[sa[i]].cmp(&hb[sb[j]]).then_with(|| by_bits(x, y)) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                if x.iter().all(|v| v.is_finite()) {
                    paired_a[sa[i]] = true;
                    paired_b[sb[j]] = true;
                }
                i += 1;
                j += 1;
            }
        }
    }
    let rest = |paired: &[bool]| {
        (0..paired.len())
            .filter(|&k| !paired[k])
            .collect::<Vec<_>>()
    };
    (rest(&paired_a), rest(&paired_b))
}

/// Column `j` of the `d`-row matrix `p`, as a slice.
fn column(p: &DMatrix<f64>, d: usize, j: usize) -> &[f64] {
    &p.as_slice()[j * d..(j + 1) * d]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::rng::rng_from_seed;
    use crate::core::sphere::uniform_cloud;
    use proptest::prelude::*;
    use rand::RngExt;

    /// Two sets of `n` points drawn from one pool of `pool` points (so with repeats within a
    /// set and points shared across the sets), or fresh points with probability `fresh`.
    fn overlapping(d: usize, n: usize, pool: usize, fresh: f64, seed: u64) -> [DMatrix<f64>; 2] {
        let mut rng = rng_from_seed(seed);
        let shared = uniform_cloud(d, pool, &mut rng);
        let own = uniform_cloud(d, 2 * n, &mut rng);
        [0, 1].map(|side| {
            let cols: Vec<_> = (0..n)
                .map(|k| {
                    if rng.random::<f64>() < fresh {
                        own.column(side * n + k).into_owned()
                    } else {
                        shared.column(rng.random_range(0..pool)).into_owned()
                    }
                })
                .collect();
            DMatrix::from_columns(&cols)
        })
    }

    /// The EMD of the whole assignment, with no shortcut.
    fn full_assignment(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        let w = vec![1.0 / a.ncols() as f64; a.ncols()];
        TransportSolver::new()
            .emd(&CostMatrix::geodesic(a, b), &w, &w)
            .unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// The value is the full assignment's to within rounding, for sets that share
        /// points, and exactly 0 for a set against a reordering of itself; what is left
        /// shares no point.
        #[test]
        fn the_equal_weight_emd_is_the_full_assignments_value(
            d in 2usize..6,
            n in 1usize..40,
            pool in 1usize..30,
            fresh in 0.0f64..1.0,
            seed in any::<u64>(),
        ) {
            let [a, b] = overlapping(d, n, pool, fresh, seed);
            let mut solver = TransportSolver::new();
            let value = equal_weight_emd(&a, &b, &mut solver).unwrap();
            let full = full_assignment(&a, &b);
            prop_assert!((value - full).abs() <= 1e-14 * full, "{} vs {}", value, full);
            let (rest_a, rest_b) = unshared(&a, &b);
            prop_assert_eq!(rest_a.len(), rest_b.len());
            for &i in &rest_a {
                for &j in &rest_b {
                    prop_assert_ne!(a.column(i), b.column(j));
                }
            }
            let reversed = DMatrix::from_fn(d, n, |i, j| a[(i, n - 1 - j)]);
            prop_assert_eq!(unshared(&a, &reversed), (vec![], vec![]));
            prop_assert_eq!(equal_weight_emd(&a, &reversed, &mut solver).unwrap(), 0.0);
            prop_assert_eq!(full_assignment(&a, &reversed), 0.0);
        }
    }

    /// A cluster against points spread over the sphere: the cluster is the rows whichever
    /// side it is given on, so the EMD is the same to the bit both ways, and it is the whole
    /// assignment's in either orientation to within rounding.
    #[test]
    fn the_more_concentrated_set_is_the_rows() {
        let mut rng = rng_from_seed(11);
        let (d, n) = (6, 60);
        let spread = uniform_cloud(d, n, &mut rng);
        let mut cluster = uniform_cloud(d, n, &mut rng) * 0.2;
        for mut x in cluster.column_iter_mut() {
            x[0] += 1.0;
            x.normalize_mut();
        }
        let entries = |c: &CostMatrix| {
            let bits = c.as_slice().iter().map(|x| x.to_bits());
            ((c.rows(), c.cols()), bits.collect::<Vec<_>>())
        };
        let expected = entries(&CostMatrix::geodesic(&cluster, &spread));
        assert_eq!(entries(&concentrated_rows(&spread, &cluster)), expected);
        assert_eq!(entries(&concentrated_rows(&cluster, &spread)), expected);
        let mut solver = TransportSolver::new();
        let value = equal_weight_emd(&spread, &cluster, &mut solver).unwrap();
        assert_eq!(
            value,
            equal_weight_emd(&cluster, &spread, &mut solver).unwrap()
        );
        for full in [
            full_assignment(&spread, &cluster),
            full_assignment(&cluster, &spread),
        ] {
            assert!((value - full).abs() <= 1e-14 * full, "{value} vs {full}");
        }
    }

    /// Repeats count, and a point is paired off at its first copies on each side.
    #[test]
    fn pairing_off_counts_repeats() {
        let col = |xs: &[f64]| {
            DMatrix::from_iterator(2, xs.len(), xs.iter().flat_map(|&x| [x.cos(), x.sin()]))
        };
        let a = col(&[0.1, 0.1, 0.2]);
        assert_eq!(unshared(&a, &col(&[0.1, 0.2, 0.1])), (vec![], vec![]));
        assert_eq!(unshared(&a, &col(&[0.2, 0.1, 0.2])), (vec![1], vec![2]));
        assert_eq!(
            unshared(&a, &col(&[0.1, 0.1, 0.2 + 1e-16])),
            (vec![2], vec![2])
        );
        let nan = DMatrix::from_row_slice(2, 1, &[f64::NAN, 0.0]);
        assert_eq!(unshared(&nan, &nan), (vec![0], vec![0]));
        assert!(equal_weight_emd(&nan, &nan, &mut TransportSolver::new()).is_err());
    }

    #[test]
    fn the_memory_estimate_is_the_cost_matrix_and_a_little() {
        // A full 50 000-particle EMD asks for ~10 GB of f32 costs (the network simplex);
        // the dense f64 cost matrix of the same problem would be ~20 GB.
        let full = emd_memory(EmdPoints::Full, 50_000, 20);
        assert!((10.0e9..10.1e9).contains(&(full as f64)), "{full}");
        let dense = dense_emd_memory(EmdPoints::Full, 50_000, 20);
        assert!((20.0e9..20.1e9).contains(&(dense as f64)), "{dense}");
        // A 200-point reduction is a few hundred kB whatever the particle count.
        let reduced = emd_memory(EmdPoints::Reduced(200), 50_000, 20);
        assert!(reduced < 1_000_000, "{reduced}");
        assert_eq!(emd_memory(EmdPoints::Full, usize::MAX, 20), u64::MAX);
        assert_eq!(
            emd_memory(EmdPoints::Reduced(200), 5000, 20),
            dense_emd_memory(EmdPoints::Reduced(200), 5000, 20)
        );
    }

    #[test]
    fn a_full_model_error_is_metered_and_zero_for_the_belief_itself() {
        use crate::core::belief::{Belief, Rejuvenation};
        let a = Belief::uniform_prior(3, 120, 1, Rejuvenation::default()).unwrap();
        let b = Belief::uniform_prior(3, 90, 2, Rejuvenation::default()).unwrap();
        let meter = EmdMeter::default();
        let plain = full_model_error(&a, &b, &mut |_| {}).unwrap();
        assert!(plain > 0.0);
        assert_eq!(metered_full_model_error(&a, &b, &meter).unwrap(), plain);
        assert_eq!(
            meter.current(),
            None,
            "the meter is empty once the solve is done"
        );
        // The belief against itself: 0 without a solve, the solver's own value there.
        assert_eq!(
            full_model_error(&a, &a, &mut |_| panic!("no solve")).unwrap(),
            0.0
        );
        let full = reduce(&a, EmdPoints::Full, 0.0);
        let value = emd_geodesic(
            &full.points,
            &full.weights,
            &full.points,
            &full.weights,
            &mut |_| {},
        );
        assert_eq!(value.unwrap(), 0.0);
    }

    /// A learner reduction made once for a round gives every seat's model error and the
    /// floor to the bit, as reducing the learner for each of them does.
    #[test]
    fn a_shared_learner_reduction_gives_the_same_bits() {
        use crate::core::belief::{Belief, Rejuvenation};
        let learner = Belief::uniform_prior(5, 400, 7, Rejuvenation::default()).unwrap();
        let models = [11, 12]
            .map(|seed| Belief::uniform_prior(5, 300, seed, Rejuvenation::default()).unwrap());
        let mut solver = TransportSolver::new();
        for offset in [0.0, 0.37, 0.9] {
            let points = EmdPoints::Reduced(60);
            let shared = reduce(&learner, points, offset);
            for model in models.iter().chain([&learner]) {
                let alone = model_error(model, &learner, points, offset, &mut solver).unwrap();
                let reused =
                    reduced_model_error(model, &shared, points, offset, &mut solver).unwrap();
                assert_eq!(alone.to_bits(), reused.to_bits());
            }
            let alone = sampling_floor(&learner, points, offset, &mut solver).unwrap();
            let reused =
                reduced_sampling_floor(&learner, &shared, points, offset, &mut solver).unwrap();
            assert_eq!(alone.to_bits(), reused.to_bits());
            assert!(alone > 0.0);
        }
    }

    #[test]
    fn the_floor_of_a_full_belief_is_zero_without_a_solve() {
        use crate::core::belief::{Belief, Rejuvenation};
        let belief = Belief::uniform_prior(4, 200, 3, Rejuvenation::default()).unwrap();
        let mut solver = TransportSolver::new();
        assert_eq!(
            sampling_floor(&belief, EmdPoints::Full, 0.3, &mut solver).unwrap(),
            0.0
        );
        // It is what the solvers give for the belief against itself.
        let full = reduce(&belief, EmdPoints::Full, 0.0);
        let cost = CostMatrix::geodesic(&full.points, &full.points);
        assert_eq!(
            solver.emd(&cost, &full.weights, &full.weights).unwrap(),
            0.0
        );
        assert!(sampling_floor(&belief, EmdPoints::Reduced(50), 0.3, &mut solver).unwrap() > 0.0);
    }
}
