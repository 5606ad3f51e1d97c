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
//! The solver is a primal–dual *successive shortest path* algorithm (the transportation
//! generalisation of the Jonker–Volgenant assignment algorithm):
//!
//! 1. The weights are scaled to integers that sum to the same total `S` on both sides
//!    (see "Integer supplies" below), so flows are exact integers and every augmentation
//!    moves at least one unit: the algorithm terminates.
//! 2. Start: column reduction `v_j = min_i c_ij`, flow on each column's cheapest arc, then an
//!    *augmenting row reduction* (Jonker–Volgenant's, generalised to supplies) that moves
//!    mass to each source's cheapest target and lowers the potential of a contested target.
//!    The row potentials are then `u_i = min_j (c_ij − v_j)`: the duals are feasible and all
//!    flow is on *tight* arcs (`c_ij − u_i − v_j = 0`), so complementary slackness holds.
//! 3. While a source `s` has mass left to ship, Dijkstra's algorithm on the residual graph
//!    with non-negative reduced costs `r_ij = c_ij − u_i − v_j` (forward arcs `i → j`, every
//!    pair; backward arcs `j → i` wherever `f_ij > 0`, reduced cost 0) finds the nearest
//!    target `t` that still has room. The potentials of the nodes settled before `t` are
//!    shifted by their distance (`u_i += D − d_i`, `v_j −= D − d_j` with `D` the distance of
//!    `t`); this keeps every reduced cost non-negative and makes the whole path tight. The
//!    flow is then augmented along the path by the largest amount the source, the target and
//!    the backward arcs allow.
//! 4. When no mass is left the flow is feasible, the duals are feasible, and complementary
//!    slackness holds: by LP duality the flow is optimal. The result is therefore the exact LP
//!    optimum of the (integer-scaled) problem, up to floating-point rounding in the costs
//!    (≈ 1e-15 relative), not an approximation as entropic (Sinkhorn) methods give.
//!
//! The reported value is `Σ f_ij c_ij / S`, computed from the costs and the integer flows,
//! not from the duals. A transport plan that only uses zero-cost arcs therefore gives exactly
//! `0.0`: the EMD of a point set with itself is exactly zero.
//!
//! **Equal weights.** When both sides have the same number `n` of (positive) weights and all
//! weights are equal, the problem is an assignment problem: the transportation polytope is
//! `1/n` times the Birkhoff polytope, whose vertices are permutation matrices, so the EMD is
//! `1/n` times the cost of an optimal assignment. The reported model error has this form, and
//! it has its own solver, Jonker–Volgenant's algorithm (the same primal–dual method, with
//! unit supplies and one assigned row per column instead of flow lists):
//!
//! 1. Column reduction `v_j = min_i c_ij`, each column assigned to its cheapest row if that
//!    row is still free, and *reduction transfer* (for a row that is the cheapest of exactly
//!    one column `j`, `v_j` is lowered by the row's second-smallest reduced cost).
//! 2. Two passes of augmenting row reduction (as above, with ties resolved by taking the
//!    second-best column and evicting its row), at most [`REDUCTION_STEPS_PER_ROW`]`·n` steps.
//! 3. For each row still free, Dijkstra over dense arrays: the distances of all columns are
//!    relaxed from a scanned row in one branch-free, vectorised pass (settled columns are
//!    masked by a potential of `−∞` rather than skipped), the nearest column is settled and
//!    its row scanned next, until the nearest column is free (preferred among ties). The
//!    settled columns' potentials are shifted and the alternating path flipped;
//!    predecessors are not tracked during the search but recovered for the path's columns
//!    from the scanned rows (the first one whose relaxation gave exactly the column's
//!    distance).
//!
//! The value is `Σ_j c_{σ(j) j} / n` over the assignment, so it is again exactly `0.0` when
//! the assignment uses only zero-cost pairs (identical inputs, repeated points included).
//!
//! **Integer supplies.** A side whose positive weights are all equal (to 1e-12 relative) is
//! treated as exactly uniform. Both uniform with `p` and `q` points: `S = lcm(p, q)` and the
//! supplies are `S/p` and `S/q`, exact. Otherwise `S ≈ 2^40` (a multiple of the count of the
//! uniform side if there is one, so that side stays exact) and non-uniform weights are rounded
//! to `w_i·S` with a largest-remainder correction, so both sides sum to exactly `S`; the
//! relative error per weight is about `1e-12`, so the EMD is within about `π·1e-12` of the
//! unscaled optimum.
//!
//! **No warm start.** Dual feasibility does not involve the weights, so the potentials of a
//! previous solve on the same cost matrix are a valid start. On the ToM-2 pattern (one
//! 200×200 matrix, sources with 20–60% of the weights zeroed) starting from them made the
//! shortest-path phase scan about 1.4 times more rows than the cold start above, so the
//! solver always starts cold; it still reuses its buffers.
//!
//! # Complexity
//!
//! With `n` sources and `m` targets, the initialisation costs `O(n·m)` plus `O(m)` per
//! row-reduction step (at most [`REDUCTION_STEPS_PER_ROW`]`·n` of them), and each shortest-path
//! search costs `O(k·m)`, where `k` is the number of sources it reaches. Equal weights need few
//! searches (a handful for 500 random points; 20–180 on reduced beliefs from real sessions,
//! which are clustered, reaching 50–170 rows each); each reached row costs one vectorised pass
//! over the `m` columns plus a search for the minimum. Unequal weights need about `n + m`
//! augmentations, and as the plan fills up the searches get longer (tens of sources each),
//! so the work grows roughly like `(n + m)·k·m`. The number of augmentations is not
//! polynomially bounded in theory; the iteration limit guards against that. Memory is
//! `O(n + m)` besides the cost matrix (plus a compacted copy of it when some weights are
//! zero). Building a geodesic cost matrix costs one `n×d` by `d×m` matrix product and one
//! (vectorised) arc cosine per entry, plus an `O(d)` recomputation for the pairs within about
//! 5e-3 rad of 0 or π.

use std::collections::VecDeque;
use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt;

use nalgebra::DMatrix;

/// Dot products beyond this in absolute value (angles within about 5e-3 rad of 0 or π) are
/// recomputed from the two vectors instead of taking the arc cosine: there `acos` amplifies
/// the rounding error of the dot product (≈ 1e-16·√d) by `1/sin θ`; at the threshold the
/// error is still below about 1e-12 rad.
const NEAR_COS: f64 = 0.999_987_5;

/// Relative spread below which the positive weights of a side are treated as exactly equal.
const UNIFORM_TOLERANCE: f64 = 1e-12;

/// Relative difference allowed between the source and target totals.
const MASS_TOLERANCE: f64 = 1e-9;

/// Total integer mass used when a side is not uniform.
const SCALE: u64 = 1 << 40;

/// Row-reduction steps per source before the solver falls back to shortest paths (the
/// reduction is a heuristic; in floating point it can take tiny steps). Measured best at 4.
const REDUCTION_STEPS_PER_ROW: usize = 4;

/// No row or column.
const NONE: usize = usize::MAX;

/// Dense row-major cost matrix, rows = source points, cols = target points.
///
/// The matrix is immutable once built, and remembers the first entry that is negative or not
/// finite (reported by [`TransportSolver::emd`] as [`TransportError::InvalidCost`]), so a
/// matrix reused for many solves is checked once.
#[derive(Debug, Clone)]
pub struct CostMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
    first_invalid: Option<(usize, usize, f64)>,
}

impl CostMatrix {
    /// Geodesic ground cost between the columns (unit vectors) of `a` (d×n) and `b` (d×m):
    /// `c_ij` = angle between `a_i` and `b_j` in radians, in `[0, π]`.
    ///
    /// The dot products come from one matrix product; the angle is their arc cosine, except
    /// within about 5e-3 rad of 0 or π, where it is recomputed from the chord as
    /// `2·asin(|x − y|/2)` or `π − 2·asin(|x + y|/2)`, which is accurate there and exactly
    /// `0.0` for bitwise-identical columns. A column containing NaN gives NaN costs, which
    /// [`TransportSolver::emd`] rejects.
    ///
    /// # Panics
    ///
    /// If `a` and `b` have different numbers of rows (points of different dimensions).
    pub fn geodesic(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Self {
        assert_eq!(
            a.nrows(),
            b.nrows(),
            "geodesic cost between points of different dimensions ({} and {})",
            a.nrows(),
            b.nrows()
        );
        let (n, m, d) = (a.ncols(), b.ncols(), a.nrows());
        // (bᵀ a) is m×n column-major, i.e. the n×m matrix of dot products in row-major order.
        let dots = b.transpose() * a;
        let mut data: Vec<f64> = dots.data.into();
        let (a_flat, b_flat) = (a.as_slice(), b.as_slice());
        let mut dots_row = vec![0.0; m];
        for (i, row) in data.chunks_exact_mut(m.max(1)).enumerate() {
            dots_row.copy_from_slice(row);
            // Branch-free loops the compiler vectorises: for spread-out points most entries
            // have |dot| ≤ 1/2, so the central formula is computed everywhere and the few
            // others patched; for clustered points (real beliefs) most entries are outer and
            // one formula covering both is cheaper.
            let outer = dots_row.iter().filter(|g| g.abs() > 0.5).count();
            if outer <= m / 8 {
                for (theta, &g) in row.iter_mut().zip(&dots_row) {
                    *theta = acos_central(g);
                }
                for (theta, &g) in row.iter_mut().zip(&dots_row) {
                    if g.abs() > 0.5 {
                        *theta = acos_outer(g);
                    }
                }
            } else {
                for (theta, &g) in row.iter_mut().zip(&dots_row) {
                    *theta = acos(g);
                }
            }
            let x = &a_flat[i * d..(i + 1) * d];
            for (j, (theta, &g)) in row.iter_mut().zip(&dots_row).enumerate() {
                if g.abs() > NEAR_COS {
                    *theta = stable_angle(x, &b_flat[j * d..(j + 1) * d]);
                }
            }
        }
        Self::from_vec(n, m, data)
    }

    /// Cost matrix with entries `f(i, j)` for `i < rows`, `j < cols`.
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> f64) -> Self {
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            for j in 0..cols {
                data.push(f(i, j));
            }
        }
        Self::from_vec(rows, cols, data)
    }

    fn from_vec(rows: usize, cols: usize, data: Vec<f64>) -> Self {
        debug_assert_eq!(data.len(), rows * cols);
        // A branch-free pass first (it vectorises), the position only if something is wrong.
        let valid = |c: &f64| (0.0..=f64::MAX).contains(c);
        let all_valid = data.iter().fold(true, |ok, c| ok & valid(c));
        let first_invalid = if all_valid {
            None
        } else {
            data.iter()
                .position(|c| !valid(c))
                .map(|k| (k / cols, k % cols, data[k]))
        };
        Self {
            rows,
            cols,
            data,
            first_invalid,
        }
    }

    /// Number of rows (source points).
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns (target points).
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// Cost of moving mass from source `i` to target `j`.
    ///
    /// # Panics
    ///
    /// If `i` or `j` is out of range.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        assert!(
            i < self.rows && j < self.cols,
            "cost index ({i}, {j}) out of range"
        );
        self.data[i * self.cols + j]
    }

    /// The entries in row-major order (`c_ij` at `i * cols + j`).
    pub fn as_slice(&self) -> &[f64] {
        &self.data
    }

    /// The transposed matrix (targets become sources), e.g. for `emd(B, A)`.
    pub fn transpose(&self) -> Self {
        Self::from_fn(self.cols, self.rows, |i, j| self.data[j * self.cols + i])
    }
}

/// `asin(s) = s + s·R(s²)` for `0 ≤ s ≤ 1/2`, with fdlibm's rational approximation `R`
/// (error below 1 ulp there). The constants are written as fdlibm publishes them.
#[allow(clippy::excessive_precision)]
fn asin_small(s: f64) -> f64 {
    const P0: f64 = 1.666_666_666_666_666_574_15e-1;
    const P1: f64 = -3.255_658_186_224_009_154_05e-1;
    const P2: f64 = 2.012_125_321_348_629_258_81e-1;
    const P3: f64 = -4.005_553_450_067_941_140_27e-2;
    const P4: f64 = 7.915_349_942_898_145_321_76e-4;
    const P5: f64 = 3.479_331_075_960_211_675_70e-5;
    const Q1: f64 = -2.403_394_911_734_414_218_78;
    const Q2: f64 = 2.020_945_760_233_505_694_71;
    const Q3: f64 = -6.882_839_716_054_532_930_30e-1;
    const Q4: f64 = 7.703_815_055_590_193_527_91e-2;
    let z = s * s;
    let p = z * (P0 + z * (P1 + z * (P2 + z * (P3 + z * (P4 + z * P5)))));
    let q = 1.0 + z * (Q1 + z * (Q2 + z * (Q3 + z * Q4)));
    s + s * (p / q)
}

/// `acos(x) = π/2 − asin(x)` for `|x| ≤ 1/2` (inaccurate outside).
fn acos_central(x: f64) -> f64 {
    FRAC_PI_2 - asin_small(x)
}

/// `acos(x) = 2·asin(√((1 − |x|)/2))` for `1/2 < |x| ≤ 1`, reflected for negative `x`.
fn acos_outer(x: f64) -> f64 {
    let half_angle = 2.0 * asin_small(((1.0 - x.abs()) * 0.5).sqrt());
    if x < 0.0 {
        PI - half_angle
    } else {
        half_angle
    }
}

/// `acos(x)` for `|x| ≤ 1`: [`acos_central`] or [`acos_outer`] as appropriate, with one
/// branch-free evaluation of [`asin_small`] (the same formulas, so the same accuracy).
fn acos(x: f64) -> f64 {
    let outer = x.abs() > 0.5;
    let s = if outer {
        ((1.0 - x.abs()) * 0.5).sqrt()
    } else {
        x
    };
    let r = asin_small(s);
    let half_angle = 2.0 * r;
    let outer_angle = if x < 0.0 { PI - half_angle } else { half_angle };
    if outer {
        outer_angle
    } else {
        FRAC_PI_2 - r
    }
}

/// Angle between unit vectors `x` and `y` near 0 or π: `2·asin(|x − y|/2)` or
/// `π − 2·asin(|x + y|/2)` (the chord is accurate there, unlike the dot product), and
/// exactly 0 for identical vectors.
fn stable_angle(x: &[f64], y: &[f64]) -> f64 {
    let (mut minus, mut plus) = (0.0_f64, 0.0_f64);
    for (p, q) in x.iter().zip(y) {
        minus += (p - q) * (p - q);
        plus += (p + q) * (p + q);
    }
    if minus <= plus {
        2.0 * asin_small(0.5 * minus.sqrt())
    } else {
        PI - 2.0 * asin_small(0.5 * plus.sqrt())
    }
}

/// Which side of the transport problem a weight belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The first distribution (cost-matrix rows).
    Source,
    /// The second distribution (cost-matrix columns).
    Target,
}

impl Side {
    fn axis(self) -> &'static str {
        match self {
            Side::Source => "rows",
            Side::Target => "columns",
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::Source => "source",
            Side::Target => "target",
        })
    }
}

/// Why an EMD could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransportError {
    /// A weight vector does not have one entry per cost-matrix row (source) or column (target).
    #[error("{side} weights have {found} entries but the cost matrix has {expected} {}", .side.axis())]
    WeightCount {
        side: Side,
        expected: usize,
        found: usize,
    },
    /// A weight is negative.
    #[error("{side} weight at index {index} is negative ({value})")]
    NegativeWeight {
        side: Side,
        index: usize,
        value: f64,
    },
    /// A weight is NaN or infinite.
    #[error("{side} weight at index {index} is not finite ({value})")]
    NonFiniteWeight {
        side: Side,
        index: usize,
        value: f64,
    },
    /// All weights of a side are zero (or the side is empty).
    #[error("{side} weights sum to zero: there is no mass to transport")]
    ZeroMass { side: Side },
    /// The weights of a side are finite but their sum overflows.
    #[error("{side} weights sum to infinity; scale them down (they should sum to 1)")]
    MassOverflow { side: Side },
    /// The two sides carry different total mass.
    #[error(
        "source and target weights sum to different totals ({source_total} and {target_total}); \
         they must agree to within 1e-9 relative"
    )]
    MassMismatch {
        source_total: f64,
        target_total: f64,
    },
    /// A cost entry is negative, NaN or infinite.
    #[error("cost at row {row}, column {col} is {value}; costs must be finite and non-negative")]
    InvalidCost { row: usize, col: usize, value: f64 },
    /// The solver hit its iteration limit before reaching the optimum.
    #[error("transport solver did not converge within its limit of {limit} iterations")]
    NotConverged { limit: usize },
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
    /// Cost sub-matrix of the positive-weight rows and columns, when some weights are zero.
    compact: Vec<f64>,
    network: Network,
    assignment: Assignment,
    /// Whether the last solve was an assignment over every column of its cost matrix, so
    /// that [`TransportSolver::column_potentials`] index that matrix's columns.
    potentials_valid: bool,
}

impl TransportSolver {
    /// The optimal column potentials `v_j` of the last solve, when it was an equal-weight
    /// assignment over every column of its cost matrix (otherwise `None`).
    ///
    /// Dual feasibility does not involve the weights, so any `v` bounds the EMD of *any*
    /// problem on rows of the same cost columns from below: with the c-transform
    /// `u_i = min_j (c_ij − v_j)` the pair `(u, v)` is dual feasible, and weak duality gives
    /// `EMD(a, b) ≥ Σ_i a_i u_i + Σ_j b_j v_j` for normalised `a`, `b`. ToM-2 scoring uses it
    /// to skip candidates that cannot beat the best so far.
    pub fn column_potentials(&self) -> Option<&[f64]> {
        self.potentials_valid
            .then_some(self.assignment.v.as_slice())
    }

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
        let source_total = validate_weights(Side::Source, wa, cost.rows)?;
        let target_total = validate_weights(Side::Target, wb, cost.cols)?;
        if (source_total - target_total).abs() > MASS_TOLERANCE * source_total.max(target_total) {
            return Err(TransportError::MassMismatch {
                source_total,
                target_total,
            });
        }
        if let Some((row, col, value)) = cost.first_invalid {
            return Err(TransportError::InvalidCost { row, col, value });
        }

        let rows: Vec<usize> = (0..cost.rows).filter(|&i| wa[i] > 0.0).collect();
        let cols: Vec<usize> = (0..cost.cols).filter(|&j| wb[j] > 0.0).collect();
        let (n, m) = (rows.len(), cols.len());
        let c: &[f64] = if n == cost.rows && m == cost.cols {
            &cost.data
        } else {
            self.compact.clear();
            for &i in &rows {
                let row = &cost.data[i * cost.cols..(i + 1) * cost.cols];
                self.compact.extend(cols.iter().map(|&j| row[j]));
            }
            &self.compact
        };

        let source_uniform = is_uniform(&rows, wa);
        let target_uniform = is_uniform(&cols, wb);
        let limit = self.iteration_limit.unwrap_or(1000 * (n + m) + 100_000);
        self.potentials_valid = false;
        if source_uniform && target_uniform && n == m {
            let value = self.assignment.solve(c, n, limit)?;
            self.potentials_valid = m == cost.cols;
            return Ok(value);
        }
        let total = integer_total(source_uniform.then_some(n), target_uniform.then_some(m));
        let net = &mut self.network;
        net.reset(n, m);
        if source_uniform {
            net.supply.fill((total / n as u64) as i64);
        } else {
            scale_weights(&rows, wa, source_total, total, &mut net.supply);
        }
        if target_uniform {
            net.demand.fill((total / m as u64) as i64);
        } else {
            scale_weights(&cols, wb, target_total, total, &mut net.demand);
        }

        let mut steps = 0;
        net.init(c);
        net.reduce_rows(c, &mut steps, limit)?;
        net.set_row_potentials(c);
        net.run(c, &mut steps, limit)?;
        Ok(net.total_cost(c) / total as f64)
    }
}

/// Convenience: one-off solve with a fresh [`TransportSolver`].
pub fn emd(cost: &CostMatrix, wa: &[f64], wb: &[f64]) -> Result<f64, TransportError> {
    TransportSolver::new().emd(cost, wa, wb)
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

/// Whether the weights at `active` (all positive) are equal to within [`UNIFORM_TOLERANCE`].
fn is_uniform(active: &[usize], w: &[f64]) -> bool {
    let (lo, hi) = active
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(lo, hi), &k| {
            (lo.min(w[k]), hi.max(w[k]))
        });
    hi - lo <= UNIFORM_TOLERANCE * hi
}

/// The integer total mass `S` given the point counts of the uniform sides (see the module
/// documentation): a multiple of each uniform side's count, and about 2^40 unless both sides
/// are uniform. (`lcm(p, q) ≤ p·q`, the number of cost entries, so it cannot overflow.)
fn integer_total(source_uniform: Option<usize>, target_uniform: Option<usize>) -> u64 {
    match (source_uniform, target_uniform) {
        (Some(p), Some(q)) => {
            let (p, q) = (p as u64, q as u64);
            p / gcd(p, q) * q
        }
        (Some(p), None) | (None, Some(p)) => SCALE / p as u64 * p as u64,
        (None, None) => SCALE,
    }
}

fn gcd(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Integer supplies proportional to `w[active]`, summing to exactly `total`: each entry is
/// `⌊w·total/sum⌋`, and the units still missing go to the largest remainders (or, should
/// rounding of the sum overshoot, are taken from the smallest). An entry may round to zero
/// units; the solver then simply never ships from or to it.
fn scale_weights(active: &[usize], w: &[f64], sum: f64, total: u64, out: &mut [i64]) {
    let mut remainders = Vec::with_capacity(active.len());
    let mut assigned: i64 = 0;
    for (k, &idx) in active.iter().enumerate() {
        // Normalise first: w/sum ≤ 1 stays finite however small the sum is.
        let exact = w[idx] / sum * total as f64;
        let units = exact.floor();
        out[k] = units as i64;
        assigned += out[k];
        remainders.push((exact - units, k));
    }
    let mut missing = total as i64 - assigned;
    if missing == 0 {
        return;
    }
    remainders.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)));
    while missing > 0 {
        for &(_, k) in &remainders {
            if missing == 0 {
                break;
            }
            out[k] += 1;
            missing -= 1;
        }
    }
    while missing < 0 {
        for &(_, k) in remainders.iter().rev() {
            if missing == 0 {
                break;
            }
            if out[k] > 0 {
                out[k] -= 1;
                missing += 1;
            }
        }
    }
}

/// Workspace of the assignment solver (equal weights, `n` sources and `n` targets).
#[derive(Debug, Default, Clone)]
struct Assignment {
    /// Column potentials `v_j` (row potentials are implied by the assignment).
    v: Vec<f64>,
    /// Column assigned to each row, or [`NONE`].
    col_of: Vec<usize>,
    /// Row assigned to each column, or [`NONE`].
    row_of: Vec<usize>,
    /// Unassigned rows.
    free: Vec<usize>,
    /// Shortest-path search: tentative distance of each unsettled column, `+∞` once settled.
    dist: Vec<f64>,
    /// `v_j` of each unsettled column, `−∞` once settled (so relaxing it gives `+∞`).
    open_v: Vec<f64>,
    /// Unassigned columns.
    free_cols: Vec<usize>,
    /// Rows scanned by the current search, in order.
    scans: Vec<Scan>,
}

impl Assignment {
    /// Optimal assignment of the `n×n` cost matrix `c`, as `1/n` times its cost.
    fn solve(&mut self, c: &[f64], n: usize, limit: usize) -> Result<f64, TransportError> {
        self.v.clear();
        self.v.resize(n, f64::INFINITY);
        self.col_of.clear();
        self.col_of.resize(n, NONE);
        self.row_of.clear();
        self.row_of.resize(n, NONE);
        self.dist.resize(n, 0.0);
        self.open_v.resize(n, 0.0);
        let mut steps = 0;
        self.reduce_columns(c, n);
        self.reduce_rows(c, n, &mut steps, limit)?;
        self.free.clear();
        self.free.extend((0..n).filter(|&i| self.col_of[i] == NONE));
        self.free_cols.clear();
        self.free_cols
            .extend((0..n).filter(|&j| self.row_of[j] == NONE));
        for k in 0..self.free.len() {
            steps += 1;
            if steps > limit {
                return Err(TransportError::NotConverged { limit });
            }
            let f = self.free[k];
            let (end, dist) = self.shortest_path(c, n, f);
            self.augment(c, n, f, (end, dist));
            // Shift the settled columns' potentials: reduced costs stay non-negative and the
            // path becomes tight.
            for scan in &self.scans[1..] {
                self.v[scan.col] += scan.dist - dist;
            }
            self.free_cols.retain(|&j| j != end);
        }
        let total: f64 = (0..n).map(|j| c[self.row_of[j] * n + j]).sum();
        Ok(total / n as f64)
    }

    /// Column reduction `v_j = min_i c_ij`, each column assigned to its cheapest row if that
    /// row is still free, then reduction transfer from the rows assigned once.
    fn reduce_columns(&mut self, c: &[f64], n: usize) {
        // `free` holds the cheapest row of each column for now.
        let argmin = &mut self.free;
        argmin.clear();
        argmin.resize(n, 0);
        for (i, row) in c.chunks_exact(n).enumerate() {
            for ((vj, am), &cij) in self.v.iter_mut().zip(argmin.iter_mut()).zip(row) {
                if cij < *vj {
                    *vj = cij;
                    *am = i;
                }
            }
        }
        // `dist` counts the columns each row is the cheapest for.
        let count = &mut self.dist;
        count.fill(0.0);
        for j in (0..n).rev() {
            let i = argmin[j];
            count[i] += 1.0;
            if self.col_of[i] == NONE {
                self.col_of[i] = j;
                self.row_of[j] = i;
            }
        }
        for i in 0..n {
            let j1 = self.col_of[i];
            if count[i] == 1.0 && n > 1 {
                let row = &c[i * n..(i + 1) * n];
                let mut min = f64::INFINITY;
                for (j, (&cij, &vj)) in row.iter().zip(&self.v).enumerate() {
                    if j != j1 {
                        min = min.min(cij - vj);
                    }
                }
                self.v[j1] -= min;
            }
        }
    }

    /// Jonker–Volgenant's augmenting row reduction, two passes over the free rows.
    fn reduce_rows(
        &mut self,
        c: &[f64],
        n: usize,
        steps: &mut usize,
        limit: usize,
    ) -> Result<(), TransportError> {
        if n < 2 {
            return Ok(());
        }
        self.free.clear();
        self.free.extend((0..n).filter(|&i| self.col_of[i] == NONE));
        let mut budget = REDUCTION_STEPS_PER_ROW * n;
        for _ in 0..2 {
            let (mut k, previous) = (0, self.free.len());
            let mut kept = 0;
            while k < previous {
                if budget == 0 {
                    return Ok(());
                }
                budget -= 1;
                *steps += 1;
                if *steps > limit {
                    return Err(TransportError::NotConverged { limit });
                }
                let i = self.free[k];
                k += 1;
                let row = &c[i * n..(i + 1) * n];
                let (mut u1, mut j1, mut u2, mut j2) = (f64::INFINITY, 0, f64::INFINITY, 0);
                for (j, (&cij, &vj)) in row.iter().zip(&self.v).enumerate() {
                    let h = cij - vj;
                    if h < u2 {
                        if h < u1 {
                            (u2, j2, u1, j1) = (u1, j1, h, j);
                        } else {
                            (u2, j2) = (h, j);
                        }
                    }
                }
                let mut i0 = self.row_of[j1];
                if u1 < u2 {
                    self.v[j1] -= u2 - u1;
                } else if i0 != NONE {
                    j1 = j2;
                    i0 = self.row_of[j2];
                }
                self.col_of[i] = j1;
                self.row_of[j1] = i;
                if i0 != NONE {
                    self.col_of[i0] = NONE;
                    if u1 < u2 {
                        k -= 1;
                        self.free[k] = i0;
                    } else {
                        self.free[kept] = i0;
                        kept += 1;
                    }
                }
            }
            self.free.truncate(kept);
        }
        Ok(())
    }

    /// Dijkstra from the free row `f` over reduced costs, dense over the columns: settles
    /// one column at a time (scanning the row assigned to it) until the nearest column is
    /// free, preferring a free column among ties. Returns that column and its distance; the
    /// rows scanned are left in `scans`.
    fn shortest_path(&mut self, c: &[f64], n: usize, f: usize) -> (usize, f64) {
        self.dist.fill(f64::INFINITY);
        self.open_v.copy_from_slice(&self.v);
        self.scans.clear();
        let mut scan = Scan {
            row: f,
            offset: 0.0,
            col: NONE,
            dist: 0.0,
        };
        loop {
            let best = relax(
                &c[scan.row * n..(scan.row + 1) * n],
                &self.open_v,
                &mut self.dist,
                scan.offset,
            );
            self.scans.push(scan);
            // Free columns are never settled, so they are all in the search.
            let dist = &self.dist;
            if let Some(&end) = self.free_cols.iter().find(|&&j| dist[j] <= best) {
                return (end, dist[end]);
            }
            let col = self
                .dist
                .iter()
                .position(|&d| d == best)
                .expect("the minimum is attained");
            self.dist[col] = f64::INFINITY;
            self.open_v[col] = f64::NEG_INFINITY;
            let row = self.row_of[col];
            scan = Scan {
                row,
                offset: best - (c[row * n + col] - self.v[col]),
                col,
                dist: best,
            };
        }
    }

    /// Flips the alternating path from the free row `f` to the free column `col` at distance
    /// `dist` found by the last search (before the potentials are shifted). The predecessor of a column at distance `d` is the first scanned row whose
    /// relaxation gave exactly `d` (the same floating-point expression as in [`relax`], and
    /// only rows scanned before the column was settled qualify).
    fn augment(&mut self, c: &[f64], n: usize, f: usize, (mut col, mut dist): (usize, f64)) {
        let mut before = self.scans.len();
        loop {
            let v = self.v[col];
            let k = self.scans[..before]
                .iter()
                .position(|s| c[s.row * n + col] - v + s.offset == dist)
                .expect("the column was reached from a scanned row");
            let scan = self.scans[k];
            self.row_of[col] = scan.row;
            self.col_of[scan.row] = col;
            if k == 0 {
                debug_assert_eq!(scan.row, f);
                break;
            }
            (col, dist, before) = (scan.col, scan.dist, k);
        }
    }
}

/// One row scanned by a shortest-path search: reached through the settled column `col` at
/// distance `dist` (`NONE` and 0 for the free row the search starts from), its reduced costs
/// shifted by `offset`.
#[derive(Debug, Clone, Copy)]
struct Scan {
    row: usize,
    offset: f64,
    col: usize,
    dist: f64,
}

/// Lanes of the hand-unrolled loop in [`relax`], so that it vectorises.
const LANES: usize = 4;

/// Relaxes the arcs out of one row during a shortest-path search: for every column,
/// `dist_j = min(dist_j, c_j − open_v_j + offset)`, and returns the smallest distance.
/// Branch-free, in lanes, so that it vectorises; predecessors are not recorded here but
/// recovered for the one path that is used (see [`Assignment::augment`]). Not inlined: inlined
/// into the search, the loop was no longer vectorised (2× the instructions).
#[inline(never)]
fn relax(costs: &[f64], open_v: &[f64], dist: &mut [f64], offset: f64) -> f64 {
    let mut best = [f64::INFINITY; LANES];
    let split = costs.len() / LANES * LANES;
    let chunks = costs[..split]
        .chunks_exact(LANES)
        .zip(open_v[..split].chunks_exact(LANES))
        .zip(dist[..split].chunks_exact_mut(LANES));
    for ((c4, v4), d4) in chunks {
        for l in 0..LANES {
            let h = c4[l] - v4[l] + offset;
            let d = if h < d4[l] { h } else { d4[l] };
            d4[l] = d;
            best[l] = if d < best[l] { d } else { best[l] };
        }
    }
    // The same for the last few columns.
    for j in split..costs.len() {
        let d = dist[j].min(costs[j] - open_v[j] + offset);
        dist[j] = d;
        best[0] = best[0].min(d);
    }
    best.into_iter().fold(f64::INFINITY, f64::min)
}

/// The residual network of one (compacted) transportation problem: `n` sources, `m` targets,
/// costs `c[i*m + j]`, potentials, the remaining supplies and demands, and the flow.
#[derive(Debug, Default, Clone)]
struct Network {
    n: usize,
    m: usize,
    /// Source potentials `u_i`.
    u: Vec<f64>,
    /// Target potentials `v_j`.
    v: Vec<f64>,
    /// Mass source `i` has still to ship.
    supply: Vec<i64>,
    /// Mass target `j` has still to receive.
    demand: Vec<i64>,
    /// For each target, the sources sending it flow, with the (positive) amounts.
    flows: Vec<Vec<(usize, i64)>>,
    // Shortest-path search workspace.
    /// Tentative distance of each target.
    dist: Vec<f64>,
    /// Source from which each target was reached.
    pred: Vec<usize>,
    /// Targets: settled `[0, lo)`, at the current minimum `[lo, hi)`, unsettled `[hi, m)`.
    order: Vec<usize>,
    /// Target through which each source was reached (backward arc).
    source_pred: Vec<usize>,
    /// Distance of each reached source.
    source_dist: Vec<f64>,
    /// Search stamp of each source, equal to `stamp` once reached in the current search.
    source_mark: Vec<u64>,
    stamp: u64,
    /// Sources reached in the current search.
    reached: Vec<usize>,
    // Initialisation workspace.
    /// Column-minimum row of each target (initialisation).
    col_argmin: Vec<usize>,
}

impl Network {
    fn reset(&mut self, n: usize, m: usize) {
        self.n = n;
        self.m = m;
        self.u.clear();
        self.u.resize(n, 0.0);
        self.v.clear();
        self.v.resize(m, 0.0);
        self.supply.clear();
        self.supply.resize(n, 0);
        self.demand.clear();
        self.demand.resize(m, 0);
        self.flows.resize_with(m, Vec::new);
        for list in &mut self.flows {
            list.clear();
        }
        self.dist.resize(m, 0.0);
        self.pred.resize(m, 0);
        self.order.resize(m, 0);
        self.source_pred.resize(n, NONE);
        self.source_dist.resize(n, 0.0);
        self.source_mark.clear();
        self.source_mark.resize(n, 0);
        self.stamp = 0;
    }

    /// Starting point: column reduction `v_j = min_i c_ij`, and each column's cheapest arc
    /// filled as far as possible (with `u_i = min_j (c_ij − v_j)` that arc is tight).
    fn init(&mut self, c: &[f64]) {
        let m = self.m;
        self.v.fill(f64::INFINITY);
        self.col_argmin.clear();
        self.col_argmin.resize(m, 0);
        for (i, row) in c.chunks_exact(m).enumerate() {
            for (j, &cij) in row.iter().enumerate() {
                if cij < self.v[j] {
                    self.v[j] = cij;
                    self.col_argmin[j] = i;
                }
            }
        }
        for j in 0..m {
            self.push(self.col_argmin[j], j);
        }
    }

    /// Sends as much as possible (the remaining supply of `i` or demand of `j`, whichever is
    /// smaller) along the arc `i → j`, which must be tight.
    fn push(&mut self, i: usize, j: usize) {
        let amount = self.supply[i].min(self.demand[j]);
        if amount > 0 {
            self.add_flow(i, j, amount);
            self.supply[i] -= amount;
            self.demand[j] -= amount;
        }
    }

    /// Augmenting row reduction (Jonker–Volgenant's, generalised to supplies): a source with
    /// mass left ships it to its cheapest target `j1` (in `c_ij − v_j`). When `j1` is full and
    /// strictly cheapest, its potential drops until the source is indifferent between `j1`
    /// and its second-best target; the other sources' flow into `j1` is then no longer tight
    /// and goes back to them, and the source takes `j1`'s freed capacity. Only column
    /// potentials change (row potentials are implied: `u_i = min_j (c_ij − v_j)`), so
    /// reduced costs stay non-negative and all flow stays on tight arcs. This is a heuristic
    /// that settles most of the mass cheaply; it stops after [`REDUCTION_STEPS_PER_ROW`]
    /// steps per source, or at a source it cannot place, and leaves the rest to the shortest
    /// paths.
    fn reduce_rows(
        &mut self,
        c: &[f64],
        steps: &mut usize,
        limit: usize,
    ) -> Result<(), TransportError> {
        let m = self.m;
        let mut queue: VecDeque<usize> = (0..self.n).filter(|&i| self.supply[i] > 0).collect();
        let mut budget = REDUCTION_STEPS_PER_ROW * self.n;
        while let Some(i) = queue.pop_front() {
            while self.supply[i] > 0 {
                if budget == 0 {
                    return Ok(());
                }
                budget -= 1;
                *steps += 1;
                if *steps > limit {
                    return Err(TransportError::NotConverged { limit });
                }
                let row = &c[i * m..(i + 1) * m];
                let (mut u1, mut j1, mut u2, mut j2) = (f64::INFINITY, 0, f64::INFINITY, 0);
                for (j, (&cij, &vj)) in row.iter().zip(&self.v).enumerate() {
                    let r = cij - vj;
                    if r < u2 {
                        if r < u1 {
                            (u2, j2, u1, j1) = (u1, j1, r, j);
                        } else {
                            (u2, j2) = (r, j);
                        }
                    }
                }
                let mut target = j1;
                if self.demand[j1] == 0 {
                    let others = self.flows[j1].iter().any(|&(r, _)| r != i);
                    if m > 1 && u1 < u2 && others {
                        self.v[j1] -= u2 - u1;
                        let mut k = 0;
                        while k < self.flows[j1].len() {
                            let (r, amount) = self.flows[j1][k];
                            if r == i {
                                k += 1;
                            } else {
                                self.flows[j1].swap_remove(k);
                                self.supply[r] += amount;
                                self.demand[j1] += amount;
                                queue.push_back(r);
                            }
                        }
                    } else if m > 1 && self.demand[j2] > 0 && u2 == u1 {
                        target = j2;
                    } else {
                        // j1 is full (of this source's own flow, or in a tie): stop here.
                        break;
                    }
                }
                self.push(i, target);
            }
        }
        Ok(())
    }

    /// `u_i = min_j (c_ij − v_j)` for every source: the largest row potentials that keep
    /// every reduced cost non-negative (and zero on the flow left by [`Self::reduce_rows`]).
    fn set_row_potentials(&mut self, c: &[f64]) {
        for (u, row) in self.u.iter_mut().zip(c.chunks_exact(self.m)) {
            *u = row
                .iter()
                .zip(&self.v)
                .map(|(cij, vj)| cij - vj)
                .fold(f64::INFINITY, f64::min);
        }
    }

    /// Successive shortest paths until every source has shipped its supply.
    fn run(&mut self, c: &[f64], steps: &mut usize, limit: usize) -> Result<(), TransportError> {
        for s in 0..self.n {
            while self.supply[s] > 0 {
                *steps += 1;
                if *steps > limit {
                    return Err(TransportError::NotConverged { limit });
                }
                let (t, settled) = self.shortest_path(c, s);
                self.update_potentials(t, settled);
                self.augment(s, t);
            }
        }
        Ok(())
    }

    /// Dijkstra from source `s` over the residual graph with reduced costs (dense over the
    /// targets, in the style of Jonker–Volgenant). Returns the nearest target with demand left
    /// and the number of targets settled before it (`order[..settled]`).
    fn shortest_path(&mut self, c: &[f64], s: usize) -> (usize, usize) {
        let m = self.m;
        self.stamp += 1;
        let stamp = self.stamp;
        self.reached.clear();
        self.reached.push(s);
        self.source_mark[s] = stamp;
        self.source_dist[s] = 0.0;
        let row = &c[s * m..(s + 1) * m];
        let us = self.u[s];
        for (j, (&cij, &vj)) in row.iter().zip(&self.v).enumerate() {
            self.dist[j] = cij - us - vj;
            self.pred[j] = s;
            self.order[j] = j;
        }
        let (mut lo, mut hi) = (0, 0);
        loop {
            if lo == hi {
                // Move the unsettled targets at minimal distance to [lo, hi).
                let mut min = self.dist[self.order[lo]];
                hi = lo + 1;
                for k in lo + 1..m {
                    let j = self.order[k];
                    let dj = self.dist[j];
                    if dj <= min {
                        if dj < min {
                            hi = lo;
                            min = dj;
                        }
                        self.order.swap(k, hi);
                        hi += 1;
                    }
                }
                if let Some(&t) = self.order[lo..hi].iter().find(|&&j| self.demand[j] > 0) {
                    return (t, lo);
                }
            }
            // Settle one target and scan the sources sending it flow (backward arcs).
            let j = self.order[lo];
            lo += 1;
            let dj = self.dist[j];
            for e in 0..self.flows[j].len() {
                let i = self.flows[j][e].0;
                if self.source_mark[i] == stamp {
                    continue;
                }
                self.source_mark[i] = stamp;
                self.source_pred[i] = j;
                self.source_dist[i] = dj;
                self.reached.push(i);
                let row = &c[i * m..(i + 1) * m];
                let ui = self.u[i];
                // Targets moved to [.., hi) during this scan were already scanned, so the
                // range is fixed at its start.
                let unsettled = hi;
                for k in unsettled..m {
                    let jk = self.order[k];
                    let h = dj + (row[jk] - ui - self.v[jk]);
                    if h < self.dist[jk] {
                        self.dist[jk] = h;
                        self.pred[jk] = i;
                        if h <= dj {
                            if self.demand[jk] > 0 {
                                return (jk, lo);
                            }
                            self.order.swap(k, hi);
                            hi += 1;
                        }
                    }
                }
            }
        }
    }

    /// Shifts the potentials of the settled targets and reached sources so that every
    /// reduced cost stays non-negative and the path to `t` becomes tight.
    fn update_potentials(&mut self, t: usize, settled: usize) {
        let d = self.dist[t];
        for &j in &self.order[..settled] {
            self.v[j] += self.dist[j] - d;
        }
        for &i in &self.reached {
            self.u[i] += d - self.source_dist[i];
        }
    }

    /// Augments along the path `s → … → t` recorded by the last search.
    fn augment(&mut self, s: usize, t: usize) {
        let mut amount = self.supply[s].min(self.demand[t]);
        let mut j = t;
        loop {
            let i = self.pred[j];
            if i == s {
                break;
            }
            j = self.source_pred[i];
            amount = amount.min(self.flow(i, j));
        }
        let mut j = t;
        loop {
            let i = self.pred[j];
            self.add_flow(i, j, amount);
            if i == s {
                break;
            }
            j = self.source_pred[i];
            self.add_flow(i, j, -amount);
        }
        self.supply[s] -= amount;
        self.demand[t] -= amount;
    }

    fn flow(&self, i: usize, j: usize) -> i64 {
        self.flows[j].iter().find(|e| e.0 == i).map_or(0, |e| e.1)
    }

    fn add_flow(&mut self, i: usize, j: usize, amount: i64) {
        let list = &mut self.flows[j];
        match list.iter().position(|e| e.0 == i) {
            Some(p) => {
                list[p].1 += amount;
                if list[p].1 == 0 {
                    list.swap_remove(p);
                }
            }
            None => list.push((i, amount)),
        }
    }

    /// `Σ f_ij c_ij` of the current flow.
    fn total_cost(&self, c: &[f64]) -> f64 {
        let m = self.m;
        self.flows
            .iter()
            .enumerate()
            .flat_map(|(j, list)| list.iter().map(move |&(i, f)| f as f64 * c[i * m + j]))
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arc_cosine_pieces_match_the_standard_library() {
        for k in 0..=2000 {
            let x = -1.0 + k as f64 / 1000.0;
            let ours = if x.abs() <= 0.5 {
                acos_central(x)
            } else {
                acos_outer(x)
            };
            assert!(
                (ours - x.acos()).abs() <= 1e-15,
                "acos({x}): {ours} vs {}",
                x.acos()
            );
        }
    }

    #[test]
    fn fused_arc_cosine_matches_the_standard_library() {
        for k in 0..=20_000 {
            let x = -1.0 + k as f64 / 10_000.0;
            let ours = acos(x);
            assert!(
                (ours - x.acos()).abs() <= 1e-15,
                "acos({x}): {ours} vs {}",
                x.acos()
            );
        }
    }

    #[test]
    fn stable_angle_is_accurate_near_both_ends() {
        for theta in [0.0, 1e-12, 1e-7, 1e-4, 4e-3, PI - 4e-3, PI - 1e-7, PI] {
            let x = [1.0, 0.0, 0.0];
            let y = [theta.cos(), theta.sin(), 0.0];
            assert!(
                (stable_angle(&x, &y) - theta).abs() <= 1e-15,
                "angle {theta}"
            );
        }
        let x = [0.6, -0.8];
        assert_eq!(stable_angle(&x, &x), 0.0);
    }

    #[test]
    fn scaled_weights_sum_exactly_to_the_total() {
        let w = [0.1, 0.0, 0.2, 0.3, 0.4 + 1e-13, 1e-15];
        let active: Vec<usize> = (0..w.len()).filter(|&k| w[k] > 0.0).collect();
        let sum: f64 = w.iter().sum();
        let mut out = vec![0; active.len()];
        for total in [SCALE, 7, 1000, SCALE / 3 * 3] {
            scale_weights(&active, &w, sum, total, &mut out);
            assert_eq!(out.iter().sum::<i64>(), total as i64);
            for (k, &idx) in active.iter().enumerate() {
                let exact = w[idx] / sum * total as f64;
                assert!((out[k] as f64 - exact).abs() <= 1.0 + 1e-6 * exact);
            }
        }
    }

    #[test]
    fn integer_totals_keep_uniform_sides_exact() {
        assert_eq!(integer_total(Some(120), Some(200)), 600);
        assert_eq!(integer_total(Some(500), Some(500)), 500);
        assert_eq!(integer_total(Some(3), None) % 3, 0);
        assert_eq!(integer_total(None, Some(7)) % 7, 0);
        assert_eq!(integer_total(None, None), SCALE);
    }
}
