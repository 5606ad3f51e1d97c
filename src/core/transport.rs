//! Exact earth mover's distance (optimal transport) between two weighted point sets.
//!
//! # What is computed
//!
//! Given a source distribution with weights `a_1..a_n`, a target distribution with weights
//! `b_1..b_m` and a ground cost `c_ij ≥ 0` (for beliefs on the sphere: the geodesic angle
//! between particle `i` and particle `j`, see [`CostMatrix::geodesic`]), the earth mover's
//! distance is the optimum of the transportation linear programme
//!
//! ```text
//!   minimise    Σ_ij f_ij c_ij
//!   subject to  Σ_j f_ij = a_i   (every source ships its mass)
//!               Σ_i f_ij = b_j   (every target receives its mass)
//!               f_ij ≥ 0
//! ```
//!
//! with both sides normalised to total mass 1 (Rubner's EMD: the optimal cost divided by the
//! total flow). With a metric ground cost this is the Wasserstein-1 distance, a metric on
//! distributions: it is zero exactly for identical distributions, symmetric, and satisfies the
//! triangle inequality.
//!
//! The dual programme is
//!
//! ```text
//!   maximise    Σ_i a_i u_i + Σ_j b_j v_j
//!   subject to  u_i + v_j ≤ c_ij   for all i, j,
//! ```
//!
//! and a feasible flow `f` and feasible duals `(u, v)` are both optimal exactly when they
//! satisfy complementary slackness: `f_ij > 0 ⇒ u_i + v_j = c_ij`. Note that dual
//! feasibility does not involve the weights at all.
//!
//! # Method
//!
//! Both solvers are primal–dual: they keep feasible duals and a flow on *tight* arcs
//! (`c_ij − u_i − v_j = 0`), so complementary slackness holds throughout, and grow the flow
//! along shortest paths in the reduced costs until it is feasible; by LP duality it is then
//! optimal. The result is the exact LP optimum, up to floating-point rounding in the costs
//! (≈ 1e-15 relative), not an approximation as entropic (Sinkhorn) methods give. The value is
//! computed from the costs and the flow, not from the duals, so a plan that only uses
//! zero-cost arcs gives exactly `0.0`: the EMD of a point set with itself is exactly zero.
//!
//! - `transport/cost.rs`: the ground cost, [`CostMatrix`] (geodesic angles on the sphere).
//! - `transport/dual.rs`: lower bounds on the EMD of problems over rows of one cost matrix,
//!   from dual feasible potentials ([`DualBound`]).
//! - `transport/supplies.rs`: the weights as integer supplies with equal totals on both
//!   sides, so that flows are exact integers.
//! - `transport/network.rs`: general weights, by successive shortest paths (the
//!   transportation generalisation of the Jonker–Volgenant assignment algorithm).
//! - `transport/assignment.rs`: equal weights and equal counts on both sides, an assignment
//!   problem, by Jonker–Volgenant's algorithm.
//! - Here, the front: [`TransportSolver`] checks the weights and costs, drops zero-weight rows
//!   and columns (compacting the cost matrix), and picks the solver.
//!
//! **No warm start.** Dual feasibility does not involve the weights, so the potentials of a
//! previous solve on the same cost matrix are a valid start. On the ToM-2 pattern (one
//! 200×200 matrix, sources with 20–60% of the weights zeroed) starting from them made the
//! shortest-path phase scan about 1.4 times more rows than the cold start of the solvers, so
//! the solver always starts cold; it still reuses its buffers.
//!
//! # Complexity
//!
//! With `n` sources and `m` targets, each solve costs `O(n·m)` to start, plus its
//! shortest-path searches (see the two solvers for how many they need and what each costs).
//! Memory is `O(n + m)` besides the cost matrix (plus a compacted copy of it when some weights
//! are zero). Building a geodesic cost matrix in `d` dimensions costs `O(n·m·d)` (see
//! `transport/cost.rs`).

mod assignment;
mod cost;
mod dual;
mod error;
mod network;
mod pricing;
mod simplex;
mod supplies;

pub use cost::CostMatrix;
pub use dual::DualBound;
pub use error::{Side, TransportError};
pub use simplex::SimplexProgress;

use nalgebra::DMatrix;

use assignment::Assignment;
use network::Network;
use supplies::{integer_supplies, integer_total, is_uniform};

/// Relative difference allowed between the source and target totals.
const MASS_TOLERANCE: f64 = 1e-9;

/// Relative tolerance of every decision taken on EMD values (the ToM-2 choice among
/// candidates, anything that compares two EMDs): two values within `1e-9` of the larger are
/// a tie, broken by candidate index, never by their last bits.
///
/// Why: the solvers may round differently from one version to the next (an `f32` first
/// phase, warm starts, another summation order), so a reported EMD may move in its last
/// bits, about `1e-15` relative; a decision that compared the bits would then change a
/// statement, a query and every random draw after it. The tolerance sits far above that
/// rounding and far below any difference that means something (EMDs of beliefs differ by
/// `1e-3` and more), so an exact tie — two candidates whose conditioned models are the same
/// point set, a candidate that cuts nothing and ties the baseline — is decided the same way
/// whatever the rounding.
pub const DECISION_TOLERANCE: f64 = 1e-9;

/// Whether the EMD `a` is below `b` by more than [`DECISION_TOLERANCE`] relative to the
/// larger of the two: a decision prefers `a` only then.
pub fn clearly_below(a: f64, b: f64) -> bool {
    a < b - DECISION_TOLERANCE * a.abs().max(b.abs())
}

/// Whether the EMDs `a` and `b` tie to within [`DECISION_TOLERANCE`] (relative to the larger).
pub fn near_tie(a: f64, b: f64) -> bool {
    !clearly_below(a, b) && !clearly_below(b, a)
}

/// The version of these solvers' arithmetic, recorded in a save's settings
/// (`settings.emd_solver`). It is raised by any change that may move a reported EMD's last
/// bits (an `f32` first phase, warm starts, another summation order), never by one that
/// keeps every bit. A session resumed under the version it was saved with continues bit for
/// bit; under another, every decision is the same (they hold to [`DECISION_TOLERANCE`]) and
/// every EMD agrees to within `1e-9` relative.
///
/// - Version 1: every save before the field (none records it).
/// - Version 2: the points two reduced beliefs share are paired off before their assignment
///   ([`equal_weight_emd`](crate::core::reduction::equal_weight_emd)).
/// - Version 3: the assignment of two reduced beliefs has the more concentrated one as its
///   rows (the cost matrix may be the transpose of version 2's, so the value is summed in
///   another order).
/// - Version 4: an assignment whose column reduction leaves more than half of its rows free
///   starts from the optimal duals of a coarse problem on a share of its rows and columns
///   (`transport/assignment.rs`); where two assignments are optimal to within rounding it
///   may end on the other one.
pub const EMD_SOLVER_VERSION: u32 = 4;

/// A value, and the optimal column potentials of an assignment over every column.
type Optimum<'a> = (f64, Option<&'a [f64]>);

/// The optimum of one transport problem, from [`TransportSolver::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The EMD, as [`TransportSolver::emd`] returns it.
    pub value: f64,
    /// The optimal column potentials `v_j`, one per column of the cost matrix, when the problem
    /// was an equal-weight assignment over every column (otherwise `None`).
    ///
    /// Dual feasibility does not involve the weights, so any `v` bounds the EMD of *any*
    /// problem on rows of the same cost columns from below: with the c-transform
    /// `u_i = min_j (c_ij − v_j)` the pair `(u, v)` is dual feasible, and weak duality gives
    /// `EMD(a, b) ≥ Σ_i a_i u_i + Σ_j b_j v_j` for normalised `a`, `b`. ToM-2 scoring uses it
    /// to skip candidates that cannot beat the best so far.
    pub column_potentials: Option<Vec<f64>>,
}

/// Reusable solver with its workspace.
///
/// Reusing one solver across calls avoids reallocating its buffers. It does not warm-start:
/// starting from the previous call's potentials was measured to make the searches *longer*
/// on the ToM-2 pattern (see the module documentation), so every call starts afresh and the
/// result never depends on earlier calls.
#[derive(Debug, Default, Clone)]
pub struct TransportSolver {
    iteration_limit: Option<usize>,
    /// Set by [`Self::with_perturbed_results`] only.
    perturbation: Option<Perturbation>,
    /// Cost sub-matrix of the positive-weight rows and columns, when some weights are zero.
    compact: Vec<f64>,
    network: Network,
    assignment: Assignment,
}

impl TransportSolver {
    /// A solver with the default iteration limit (`1000·(n + m) + 100 000` for a problem with
    /// `n` sources and `m` targets of positive weight, far above what real problems need).
    pub fn new() -> Self {
        Self::default()
    }

    /// Cap on iterations; exceeding it returns [`TransportError::NotConverged`] (never a
    /// silent value). One iteration is one step of the row reduction or one shortest-path
    /// augmentation.
    pub fn with_iteration_limit(mut self, limit: usize) -> Self {
        self.iteration_limit = Some(limit);
        self
    }

    /// A solver whose every returned value is multiplied by `1 + relative` or `1 − relative`,
    /// the sign drawn afresh for each call from `seed` and the number of calls so far (so the
    /// same sequence of calls is perturbed the same way every time).
    ///
    /// This is how a test shows that decisions hold to [`DECISION_TOLERANCE`]: with
    /// `relative = 1e-12`, far beyond the rounding any solver version may differ by, a
    /// seeded session must take every decision it takes with the plain solver. It is a
    /// public method rather than a test-only one so that integration tests can run whole
    /// sessions with it; nothing else calls it. The column potentials of [`Self::solve`] are
    /// left as they are (they only feed lower bounds, which carry their own margin).
    pub fn with_perturbed_results(mut self, relative: f64, seed: u64) -> Self {
        self.perturbation = Some(Perturbation {
            relative,
            seed,
            calls: 0,
        });
        self
    }

    /// A solver with this one's settings (its iteration limit, and its perturbation as it
    /// stands, [`Self::with_perturbed_results`]) and an empty workspace: for solves run in
    /// parallel, one solver each. A solve never depends on the calls before it, so each
    /// gives the bits the original would — unperturbed: a perturbed copy draws its factors
    /// from the stream where the original stood, so which factor a solve gets depends on
    /// which solver made it (only decisions, which hold to the tolerance, are compared
    /// then).
    pub fn with_same_settings(&self) -> Self {
        Self {
            iteration_limit: self.iteration_limit,
            perturbation: self.perturbation,
            ..Self::default()
        }
    }

    /// Exact optimum of `min Σ f_ij c_ij  s.t.  Σ_j f_ij = wa_i, Σ_i f_ij = wb_j, f ≥ 0`.
    ///
    /// Weights must be finite and non-negative; each side is normalised by its total, and the
    /// two totals must agree to within 1e-9 relative (they should both be 1). Zero-weight rows
    /// and columns are allowed and skipped cheaply.
    pub fn emd(
        &mut self,
        cost: &CostMatrix,
        wa: &[f64],
        wb: &[f64],
    ) -> Result<f64, TransportError> {
        self.optimum(cost, wa, wb).map(|(value, _)| value)
    }

    /// The EMD as [`Self::emd`] computes it, together with the optimal column potentials when
    /// the problem is an equal-weight assignment over every column (see [`Solution`]).
    pub fn solve(
        &mut self,
        cost: &CostMatrix,
        wa: &[f64],
        wb: &[f64],
    ) -> Result<Solution, TransportError> {
        let (value, v) = self.optimum(cost, wa, wb)?;
        Ok(Solution {
            value,
            column_potentials: v.map(<[f64]>::to_vec),
        })
    }

    /// The EMD as [`Self::emd`] computes it (the same bits), for a caller that needs it only
    /// if it is below `bound`: `Ok(None)` when the solve proves first that it is at least
    /// `bound`, and stops there.
    ///
    /// The proof is weak duality. The assignment solver keeps feasible duals throughout: the
    /// column potentials `v`, for each assigned row the reduced cost of its column
    /// `c_{iσ(i)} − v_{σ(i)}` (its row minimum), and for each row still free its row minimum
    /// when the searches began (the searches only lower `v`, so that stays feasible). Their
    /// objective `(Σ_{i assigned} c_{iσ(i)} + Σ_{j free} v_j + Σ_{i free} u_i) / n` is a lower
    /// bound on the EMD that rises to it; it is checked before each augmenting search, and the
    /// solve stops once it reaches `bound`. The duals are feasible up to the rounding of one
    /// subtraction, so `bound` should carry a margin such as [`DualBound::MARGIN`] above the
    /// value the caller must beat. Other problems (unequal weights or counts) are solved in
    /// full.
    pub fn emd_below(
        &mut self,
        cost: &CostMatrix,
        wa: &[f64],
        wb: &[f64],
        bound: f64,
    ) -> Result<Option<f64>, TransportError> {
        Ok(self
            .optimum_until(cost, wa, wb, bound)?
            .map(|(value, _)| value))
    }

    /// [`Self::emd_below`] on the rows `rows` of `cost` (in that order, repeats allowed; `wa`
    /// has one weight per entry of `rows`): the same bits as
    /// `emd_below(&cost.select_rows(rows), wa, wb, bound)`, but an equal-weight assignment
    /// over every column reads the rows in place instead of copying them (ToM-2 scoring
    /// solves a few hundred rows of one matrix for each candidate). Other problems are
    /// solved on the copied rows.
    ///
    /// # Panics
    ///
    /// If a row index is out of range (as [`CostMatrix::select_rows`]).
    pub fn emd_below_rows(
        &mut self,
        cost: &CostMatrix,
        rows: &[usize],
        wa: &[f64],
        wb: &[f64],
        bound: f64,
    ) -> Result<Option<f64>, TransportError> {
        let factor = self
            .perturbation
            .as_mut()
            .map_or(1.0, Perturbation::next_factor);
        let solved = self.exact_optimum_until(cost, Some(rows), wa, wb, bound)?;
        Ok(solved.map(|(value, _)| value * factor))
    }

    /// The value, and the optimal column potentials of an assignment over every column.
    fn optimum(
        &mut self,
        cost: &CostMatrix,
        wa: &[f64],
        wb: &[f64],
    ) -> Result<Optimum<'_>, TransportError> {
        let solved = self.optimum_until(cost, wa, wb, f64::INFINITY)?;
        Ok(solved.expect("a solve with no bound runs to the end"))
    }

    /// [`Self::optimum`], or `None` once an assignment's dual objective reaches `bound`,
    /// with the value perturbed when [`Self::with_perturbed_results`] asked for it.
    fn optimum_until(
        &mut self,
        cost: &CostMatrix,
        wa: &[f64],
        wb: &[f64],
        bound: f64,
    ) -> Result<Option<Optimum<'_>>, TransportError> {
        let factor = self
            .perturbation
            .as_mut()
            .map_or(1.0, Perturbation::next_factor);
        let solved = self.exact_optimum_until(cost, None, wa, wb, bound)?;
        Ok(solved.map(|(value, v)| (value * factor, v)))
    }

    /// The exact [`Self::optimum_until`], unperturbed, on the rows `picked` of `cost` (`None`:
    /// all of them).
    fn exact_optimum_until(
        &mut self,
        cost: &CostMatrix,
        picked: Option<&[usize]>,
        wa: &[f64],
        wb: &[f64],
        bound: f64,
    ) -> Result<Option<Optimum<'_>>, TransportError> {
        let sources = picked.map_or(cost.rows(), <[usize]>::len);
        let source_total = validate_weights(Side::Source, wa, sources)?;
        let target_total = validate_weights(Side::Target, wb, cost.cols())?;
        if (source_total - target_total).abs() > MASS_TOLERANCE * source_total.max(target_total) {
            return Err(TransportError::MassMismatch {
                source_total,
                target_total,
            });
        }
        if let Some(picked) = picked {
            // In place only where the copy would be solved as it is: an equal-weight
            // assignment over all its rows and columns, with no invalid cost to report.
            let all = |w: &[f64]| (0..w.len()).collect::<Vec<_>>();
            let positive = wa.iter().chain(wb).all(|&w| w > 0.0);
            let in_place = cost.first_invalid().is_none()
                && sources == cost.cols()
                && positive
                && picked.iter().all(|&r| r < cost.rows())
                && is_uniform(&all(wa), wa)
                && is_uniform(&all(wb), wb);
            if !in_place {
                return self.exact_optimum_until(&cost.select_rows(picked), None, wa, wb, bound);
            }
            let (n, data) = (sources, cost.as_slice());
            let c: Vec<&[f64]> = picked.iter().map(|&r| &data[r * n..(r + 1) * n]).collect();
            let limit = self.iteration_limit.unwrap_or(1000 * (n + n) + 100_000);
            let Some((value, v)) = self.assignment.solve(&c, n, limit, bound * n as f64)? else {
                return Ok(None);
            };
            return Ok(Some((value, Some(v))));
        }
        if let Some((row, col, value)) = cost.first_invalid() {
            return Err(TransportError::InvalidCost { row, col, value });
        }

        let rows: Vec<usize> = (0..cost.rows()).filter(|&i| wa[i] > 0.0).collect();
        let cols: Vec<usize> = (0..cost.cols()).filter(|&j| wb[j] > 0.0).collect();
        let (n, m) = (rows.len(), cols.len());
        let data = cost.as_slice();
        let c: &[f64] = if n == cost.rows() && m == cost.cols() {
            data
        } else {
            self.compact.clear();
            for &i in &rows {
                let row = &data[i * cost.cols()..(i + 1) * cost.cols()];
                self.compact.extend(cols.iter().map(|&j| row[j]));
            }
            &self.compact
        };

        let source_uniform = is_uniform(&rows, wa);
        let target_uniform = is_uniform(&cols, wb);
        let limit = self.iteration_limit.unwrap_or(1000 * (n + m) + 100_000);
        if source_uniform && target_uniform && n == m {
            let c: Vec<&[f64]> = c.chunks_exact(n.max(1)).collect();
            let Some((value, v)) = self.assignment.solve(&c, n, limit, bound * n as f64)? else {
                return Ok(None);
            };
            // Potentials of a compacted problem index its columns, not the matrix's.
            return Ok(Some((value, (m == cost.cols()).then_some(v))));
        }
        let total = integer_total(source_uniform.then_some(n), target_uniform.then_some(m));
        let net = &mut self.network;
        net.reset(n, m);
        let (supply, demand) = (&mut net.supply, &mut net.demand);
        integer_supplies(&rows, wa, source_total, source_uniform, total, supply);
        integer_supplies(&cols, wb, target_total, target_uniform, total, demand);
        Ok(Some((net.solve(c, total, limit)?, None)))
    }
}

/// The perturbation of [`TransportSolver::with_perturbed_results`].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Perturbation {
    relative: f64,
    seed: u64,
    calls: u64,
}

impl Perturbation {
    /// `1 ± relative` for the next call, the sign from a SplitMix64 step of the seed and
    /// the call count.
    fn next_factor(&mut self) -> f64 {
        let mut z = self
            .seed
            .wrapping_add(self.calls.wrapping_mul(0x9E37_79B9_7F4A_7C15));
        self.calls += 1;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        if z & 1 == 0 {
            1.0 + self.relative
        } else {
            1.0 - self.relative
        }
    }
}

/// Convenience: one-off solve with a fresh [`TransportSolver`].
pub fn emd(cost: &CostMatrix, wa: &[f64], wb: &[f64]) -> Result<f64, TransportError> {
    TransportSolver::new().emd(cost, wa, wb)
}

/// The exact EMD between the weighted unit vectors `a` (`d × n`, one point per column, weights
/// `wa`) and `b` (`d × m`, weights `wb`) under the geodesic cost, by the network simplex of
/// `transport/simplex.rs`: it chooses its pivots from the costs rounded to `f32` (an `n × m`
/// matrix of 4 bytes an entry, [`emd_geodesic_memory`]), then finishes on exact `f64` costs
/// computed on the fly, so it scales to full beliefs of thousands of particles and stays
/// exact. The weights are checked as [`TransportSolver::emd`]
/// checks them; the value is optimal to within 1e-12 and agrees with
/// `emd(&CostMatrix::geodesic(a, b), wa, wb)` to about that. `progress` is called every
/// thousand pivots. Exceeding `1000·(n + m) + 100 000` pivots is
/// [`TransportError::NotConverged`].
///
/// # Panics
///
/// If `a` and `b` have different numbers of rows (points of different dimensions).
pub fn emd_geodesic(
    a: &DMatrix<f64>,
    wa: &[f64],
    b: &DMatrix<f64>,
    wb: &[f64],
    progress: &mut dyn FnMut(SimplexProgress),
) -> Result<f64, TransportError> {
    assert_eq!(
        a.nrows(),
        b.nrows(),
        "geodesic cost between points of different dimensions ({} and {})",
        a.nrows(),
        b.nrows()
    );
    let source_total = validate_weights(Side::Source, wa, a.ncols())?;
    let target_total = validate_weights(Side::Target, wb, b.ncols())?;
    if (source_total - target_total).abs() > MASS_TOLERANCE * source_total.max(target_total) {
        return Err(TransportError::MassMismatch {
            source_total,
            target_total,
        });
    }
    let d = a.nrows();
    let invalid =
        |p: &DMatrix<f64>| (0..p.ncols()).find(|&k| p.column(k).iter().any(|x| !x.is_finite()));
    if let Some(row) = invalid(a) {
        return Err(TransportError::InvalidCost {
            row,
            col: 0,
            value: f64::NAN,
        });
    }
    if let Some(col) = invalid(b) {
        return Err(TransportError::InvalidCost {
            row: 0,
            col,
            value: f64::NAN,
        });
    }
    let rows: Vec<usize> = (0..a.ncols()).filter(|&i| wa[i] > 0.0).collect();
    let cols: Vec<usize> = (0..b.ncols()).filter(|&j| wb[j] > 0.0).collect();
    let flat = |p: &DMatrix<f64>, keep: &[usize]| -> Vec<f64> {
        keep.iter()
            .flat_map(|&k| p.column(k).iter().copied().collect::<Vec<_>>())
            .collect()
    };
    let (pa, pb) = (flat(a, &rows), flat(b, &cols));
    let source_uniform = is_uniform(&rows, wa);
    let target_uniform = is_uniform(&cols, wb);
    let (n, m) = (rows.len(), cols.len());
    let total = integer_total(source_uniform.then_some(n), target_uniform.then_some(m));
    let (mut supply, mut demand) = (vec![0; n], vec![0; m]);
    integer_supplies(&rows, wa, source_total, source_uniform, total, &mut supply);
    integer_supplies(&cols, wb, target_total, target_uniform, total, &mut demand);
    let limit = 1000 * (n + m) + 100_000;
    simplex::Simplex::new(d, &pa, &supply, &pb, &demand, total).solve(limit, progress)
}

/// About how many bytes [`emd_geodesic`] allocates for `n` sources and `m` targets (of
/// positive weight) in `d` dimensions: the `f32` costs its pricing reads (`4·n·m`, 100 MB
/// for 5000 × 5000; see `transport/simplex.rs`) and the block of `f64` costs they are built
/// from, a copy of the points, and the tree: `O((n + m)·d)` besides the costs.
pub fn emd_geodesic_memory(n: usize, m: usize, d: usize) -> u64 {
    let nodes = (n as u64).saturating_add(m as u64).saturating_add(1);
    // The points (8·d a node), supplies and indices (16), the tree's nine arrays and stack.
    let per_node = 8 * d as u64 + 16 + 8 * 9;
    pricing::f32_costs_memory(n, m, d).saturating_add(nodes.saturating_mul(per_node))
}

/// Checks length and entries of one side's weights and returns their total.
fn validate_weights(side: Side, w: &[f64], expected: usize) -> Result<f64, TransportError> {
    if w.len() != expected {
        return Err(TransportError::WeightCount {
            side,
            expected,
            found: w.len(),
        });
    }
    for (index, &value) in w.iter().enumerate() {
        if !value.is_finite() {
            return Err(TransportError::NonFiniteWeight { side, index, value });
        }
        if value < 0.0 {
            return Err(TransportError::NegativeWeight { side, index, value });
        }
    }
    let total: f64 = w.iter().sum();
    if total == 0.0 {
        Err(TransportError::ZeroMass { side })
    } else if total.is_infinite() {
        Err(TransportError::MassOverflow { side })
    } else {
        Ok(total)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_cost(rows: usize, cols: usize) -> CostMatrix {
        CostMatrix::from_fn(rows, cols, |i, j| ((i * 7 + j * 3) % 5) as f64 + 0.5)
    }

    #[test]
    fn a_solver_with_the_same_settings_solves_as_the_original_would() {
        let cost = grid_cost(7, 7);
        let w = vec![1.0 / 7.0; 7];
        let plain = TransportSolver::new().emd(&cost, &w, &w).unwrap();
        // The iteration limit carries over.
        let limited = TransportSolver::new().with_iteration_limit(1);
        let refused = limited.clone().emd(&cost, &w, &w);
        assert!(matches!(
            refused,
            Err(TransportError::NotConverged { limit: 1 })
        ));
        let copy = limited.with_same_settings().emd(&cost, &w, &w);
        assert_eq!(format!("{copy:?}"), format!("{refused:?}"));
        // The perturbation carries over at the count of calls the original has reached: the
        // copy's next value is the original's next, and both differ from the plain one.
        let mut original = TransportSolver::new().with_perturbed_results(1e-3, 9);
        original.emd(&cost, &w, &w).unwrap();
        let mut copy = original.with_same_settings();
        let next = original.emd(&cost, &w, &w).unwrap();
        assert_eq!(copy.emd(&cost, &w, &w).unwrap().to_bits(), next.to_bits());
        assert_ne!(next, plain);
        assert!((next - plain).abs() <= 1.01e-3 * plain);
    }

    #[test]
    fn an_assignment_returns_its_optimal_column_potentials() {
        let cost = grid_cost(6, 6);
        let w = vec![1.0 / 6.0; 6];
        let solution = TransportSolver::new().solve(&cost, &w, &w).unwrap();
        assert_eq!(
            solution.value.to_bits(),
            emd(&cost, &w, &w).unwrap().to_bits()
        );
        let v = solution
            .column_potentials
            .expect("an assignment has potentials");
        assert_eq!(v.len(), 6);
        // With the c-transform the dual objective reaches the optimum (strong duality).
        let dual: f64 = (0..6)
            .map(|i| {
                let u = (0..6)
                    .map(|j| cost.get(i, j) - v[j])
                    .fold(f64::INFINITY, f64::min);
                (u + v[i]) / 6.0
            })
            .sum();
        assert!(
            (dual - solution.value).abs() < 1e-12,
            "{dual} vs {}",
            solution.value
        );
    }

    /// A solve with a bound gives the plain solve's bits when it runs to the end, and stops
    /// only when the value is at least the bound.
    #[test]
    fn a_bounded_solve_stops_only_above_its_bound() {
        let mut state = 99_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1_u64 << 53) as f64
        };
        let mut solver = TransportSolver::new();
        let mut stopped = 0;
        for n in [1, 2, 5, 17, 40, 90] {
            let w = vec![1.0 / n as f64; n];
            for _ in 0..10 {
                let cost = CostMatrix::from_fn(n, n, |_, _| (next() * 8.0).floor() + next());
                let value = emd(&cost, &w, &w).unwrap();
                for bound in [f64::INFINITY, value + 1e-9, value, 0.9 * value, 0.0] {
                    match solver.emd_below(&cost, &w, &w, bound).unwrap() {
                        Some(v) => assert_eq!(v.to_bits(), value.to_bits(), "n {n}"),
                        None => {
                            stopped += 1;
                            assert!(value >= bound - 1e-12, "n {n}: {value} < {bound}");
                        }
                    }
                }
                let bound = value + 1e-9;
                assert_eq!(solver.emd_below(&cost, &w, &w, bound).unwrap(), Some(value));
            }
        }
        // Of the 120 solves with a bound below the value, at least a tenth stop early (a solve
        // whose row reduction assigns every row has no search to stop before).
        assert!(stopped >= 12, "only {stopped} bounded solves stopped early");
    }

    #[test]
    fn other_problems_return_no_potentials_even_after_an_assignment() {
        let cost = grid_cost(4, 4);
        let uniform = vec![0.25; 4];
        let mut solver = TransportSolver::new();
        assert!(solver
            .solve(&cost, &uniform, &uniform)
            .unwrap()
            .column_potentials
            .is_some());
        // Unequal weights: the network solver.
        let skewed = [0.1, 0.2, 0.3, 0.4];
        let solution = solver.solve(&cost, &skewed, &uniform).unwrap();
        assert!(solution.column_potentials.is_none());
        assert_eq!(
            solution.value.to_bits(),
            emd(&cost, &skewed, &uniform).unwrap().to_bits()
        );
        // An assignment over some of the columns only (zero weights are compacted away).
        let half = [0.5, 0.0, 0.5, 0.0];
        let solution = solver.solve(&cost, &half, &half).unwrap();
        assert!(solution.column_potentials.is_none());
    }
}
