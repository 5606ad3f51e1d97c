//! The assignment solver for equal weights: Jonker–Volgenant's algorithm.
//!
//! When both sides have the same number `n` of (positive) weights and all weights are equal,
//! the problem is an assignment problem: the transportation polytope is `1/n` times the
//! Birkhoff polytope, whose vertices are permutation matrices, so the EMD is `1/n` times the
//! cost of an optimal assignment. The reported model error has this form, and it has its own
//! solver, Jonker–Volgenant's algorithm (the same primal–dual method as the network solver,
//! with unit supplies and one assigned row per column instead of flow lists):
//!
//! 1. Column reduction `v_j = min_i c_ij`, each column assigned to its cheapest row if that
//!    row is still free, and *reduction transfer* (for a row that is the cheapest of exactly
//!    one column `j`, `v_j` is lowered by the row's second-smallest reduced cost). Where that
//!    leaves more than half of the rows free (from [`COARSE_MIN`] rows), the start is
//!    replaced by one from a *coarse problem*: the optimal duals of the assignment between
//!    a share ([`COARSE_SHARE`]) of the rows and columns, solved the same way, extended to
//!    every column by their c-transform, and each row assigned to its cheapest column under
//!    them if that is still free ([`Assignment::start_from_coarse`]).
//! 2. Two passes of augmenting row reduction (as in the network solver, with ties resolved by
//!    taking the second-best column and evicting its row), at most
//!    [`REDUCTION_STEPS_PER_ROW`]`·n` steps.
//! 3. For each row still free, Dijkstra over dense arrays: the distances of all columns are
//!    relaxed from a scanned row in one branch-free, vectorised pass (settled columns are
//!    masked by a potential of `−∞` rather than skipped), the nearest column is settled and
//!    its row scanned next, until the nearest column is free (preferred among ties). The
//!    settled columns' potentials are shifted and the alternating path flipped;
//!    predecessors are not tracked during the search but recovered for the path's columns
//!    from the scanned rows (the first one whose relaxation gave exactly the column's
//!    distance). A solve with a cutoff checks the dual objective of its feasible duals before
//!    each search and stops once it reaches the cutoff (weak duality: the optimum is at least
//!    that); otherwise it runs exactly as without one.
//!
//! The value is `Σ_j c_{σ(j) j} / n` over the assignment, so it is exactly `0.0` when the
//! assignment uses only zero-cost pairs (identical inputs, repeated points included). The
//! column potentials `v` it ends with are optimal duals (with `u_i = min_j (c_ij − v_j)`).
//!
//! # Kernels
//!
//! Every pass over a row is a branch-free loop that the compiler vectorises (AVX2 where the
//! processor has it). Two traps, measured on an AMD EPYC machine: a minimum stored back where
//! it was read is compiled to a masked store (`vmaskmovpd`, microcoded on AMD processors),
//! so [`relax`] and the column reduction write into a second buffer (the 500-point model
//! error went from 4.9 to 3.4 ms); and one pass keeping the two smallest values with their
//! columns compiles to scalar branches, so the row reduction takes them in four vectorised
//! passes ([`two_smallest`]). A first phase in `f32` finished in `f64` from its duals was
//! tried and left out: 5–7% faster on `sim fig2a` when its duals could be kept, but its
//! duals hold only to `f32` rounding, and making them feasible to the `f64` certificate
//! freed about half of the rows again.
//!
//! # Complexity
//!
//! The initialisation costs `O(n²)` plus `O(n)` per row-reduction step, and each
//! shortest-path search costs `O(k·n)`, where `k` is the number of rows it reaches. Equal
//! weights need few searches (a handful for 500 random points; 20–180 on reduced beliefs from
//! real sessions, which are clustered, reaching 50–170 rows each); each reached row costs one
//! vectorised pass over the `n` columns plus a search for the minimum. A coarse start adds
//! the coarse problem's solve (a `0.4²` share of the matrix, itself perhaps from a coarser
//! one) and about three passes over the matrix (the column reduction it replaces, the
//! c-transform on `0.4·n` rows, each row's least reduced cost and its column); where it is
//! taken it leaves fewer and shorter searches: on the 395 assignments of one `sim fig2a`
//! trial, the slowest went from 34–43 ms to 10–14 ms and the whole set took 29–50% less
//! time (solver version 4).

use multiversion::multiversion;

use super::dual::{lower_to, min_reduced};
use super::error::TransportError;

/// Row-reduction steps per source before the solver falls back to shortest paths (the
/// reduction is a heuristic; in floating point it can take tiny steps). Measured best at 4.
pub(super) const REDUCTION_STEPS_PER_ROW: usize = 4;

/// No row or column.
pub(super) const NONE: usize = usize::MAX;

/// The smallest problem started from a coarse one ([`Assignment::start_from_coarse`]), when
/// its column reduction leaves more than half of the rows free.
const COARSE_MIN: usize = 100;

/// The coarse problem's share of the rows and columns. Measured on the 395 assignments of
/// one `sim fig2a` trial: 0.2 to 0.5 save about the same.
const COARSE_SHARE: f64 = 0.4;

/// Workspace of the assignment solver (equal weights, `n` sources and `n` targets).
#[derive(Debug, Default, Clone)]
pub(super) struct Assignment {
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
    /// The distances before the last relaxation ([`relax`] reads them here and writes
    /// `dist`; the two are swapped before each one).
    dist_before: Vec<f64>,
    /// `v_j` of each unsettled column, `−∞` once settled (so relaxing it gives `+∞`).
    open_v: Vec<f64>,
    /// Unassigned columns.
    free_cols: Vec<usize>,
    /// Rows scanned by the current search, in order.
    scans: Vec<Scan>,
    /// For a solve with a cutoff: the row minimum `min_j (c_ij − v_j)` of each row left free
    /// by the row reduction, when the searches began (in the order of `free`).
    free_bound: Vec<f64>,
    /// Tests only: never start from a coarse problem (the solver of version 3).
    #[cfg(test)]
    plain_start: bool,
    /// Tests only: whether the last solve started from a coarse problem.
    #[cfg(test)]
    started_coarse: bool,
}

impl Assignment {
    /// Optimal assignment of the `n×n` cost matrix whose rows are `c` (`n` costs each, read
    /// in place, so rows chosen from a larger matrix need no copy): `1/n` times its cost, and the optimal
    /// column potentials `v_j`; or `None` as soon as the dual objective (times `n`) reaches
    /// `cutoff` (`+∞` for none), before an augmenting search (see
    /// [`TransportSolver::emd_below`](super::TransportSolver::emd_below)).
    pub(super) fn solve(
        &mut self,
        c: &[&[f64]],
        n: usize,
        limit: usize,
        cutoff: f64,
    ) -> Result<Option<(f64, &[f64])>, TransportError> {
        self.v.clear();
        self.v.resize(n, f64::INFINITY);
        self.col_of.clear();
        self.col_of.resize(n, NONE);
        self.row_of.clear();
        self.row_of.resize(n, NONE);
        self.dist.resize(n, 0.0);
        self.dist_before.resize(n, 0.0);
        self.open_v.resize(n, 0.0);
        let mut steps = 0;
        self.reduce_columns(c, n);
        let free = self.col_of.iter().filter(|&&j| j == NONE).count();
        let coarse = n >= COARSE_MIN && 2 * free > n;
        #[cfg(test)]
        let coarse = {
            self.started_coarse = coarse && !self.plain_start;
            self.started_coarse
        };
        if coarse {
            self.start_from_coarse(c, n, limit)?;
        }
        self.reduce_rows(c, n, &mut steps, limit)?;
        self.free.clear();
        self.free.extend((0..n).filter(|&i| self.col_of[i] == NONE));
        self.free_cols.clear();
        self.free_cols
            .extend((0..n).filter(|&j| self.row_of[j] == NONE));
        let bounded = cutoff < f64::INFINITY;
        if bounded {
            self.free_bound.clear();
            for &f in &self.free {
                self.free_bound.push(min_reduced(c[f], &self.v));
            }
        }
        for k in 0..self.free.len() {
            if bounded && self.dual_objective(c, n, k) >= cutoff {
                return Ok(None);
            }
            steps += 1;
            if steps > limit {
                return Err(TransportError::NotConverged { limit });
            }
            let f = self.free[k];
            let (end, dist) = self.shortest_path(c, f);
            self.augment(c, f, (end, dist));
            // Shift the settled columns' potentials: reduced costs stay non-negative and the
            // path becomes tight.
            for scan in &self.scans[1..] {
                self.v[scan.col] += scan.dist - dist;
            }
            self.free_cols.retain(|&j| j != end);
        }
        let total: f64 = (0..n).map(|j| c[self.row_of[j]][j]).sum();
        Ok(Some((total / n as f64, &self.v)))
    }

    /// `n` times the dual objective before the search from the free row `free[k]`: the cost
    /// of the assigned pairs plus the potentials of the free columns (the assigned rows'
    /// potentials `c_{iσ(i)} − v_{σ(i)}` cancel their columns' `v`), plus the row minima of
    /// the rows still free when the searches began.
    fn dual_objective(&self, c: &[&[f64]], n: usize, k: usize) -> f64 {
        let columns: f64 = (0..n)
            .map(|j| match self.row_of[j] {
                NONE => self.v[j],
                i => c[i][j],
            })
            .sum();
        columns + self.free_bound[k..].iter().sum::<f64>()
    }

    /// Column reduction `v_j = min_i c_ij`, each column assigned to its cheapest row if that
    /// row is still free, then reduction transfer from the rows assigned once.
    fn reduce_columns(&mut self, c: &[&[f64]], n: usize) {
        // `free` holds the cheapest row of each column for now.
        let argmin = &mut self.free;
        argmin.clear();
        argmin.resize(n, 0);
        column_minima(c, n, &mut self.v, argmin);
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
                // The row's least reduced cost off `j1`: the two sides of it, vectorised.
                let (row, v) = (c[i], &self.v);
                let min = min_reduced(&row[..j1], &v[..j1])
                    .min(min_reduced(&row[j1 + 1..], &v[j1 + 1..]));
                self.v[j1] -= min;
            }
        }
    }

    /// Replaces the column reduction's start by one from a coarse problem: the optimal
    /// duals of the assignment between every `n/k`-th row and column (`k =`
    /// [`COARSE_SHARE`]` · n`, solved by this solver, so again from a coarse problem when its
    /// own column reduction leaves most rows free), extended to every column by the
    /// c-transform over the coarse rows, `v_j = min_r (c_{i_r j} − u_r)`, and each row then
    /// assigned to the first column of its least reduced cost `min_j (c_ij − v_j)` if that
    /// column is still free.
    ///
    /// The duals stay feasible with the assigned pairs tight (each assigned row's potential
    /// is its least reduced cost, attained at its column), so the row reduction and the
    /// searches go on from here exactly as from the column reduction, and the optimum is
    /// the same. The coarse rows are a fair sample of the points (a reduction lists them
    /// in no order of place), so their duals are near the whole problem's: where the column
    /// reduction leaves most rows free (a spread-out stale model against a learner that has
    /// learnt), far fewer searches remain, and those reach fewer rows.
    fn start_from_coarse(
        &mut self,
        c: &[&[f64]],
        n: usize,
        limit: usize,
    ) -> Result<(), TransportError> {
        let k = ((n as f64 * COARSE_SHARE) as usize).max(2);
        let picked: Vec<usize> = (0..k).map(|r| r * n / k).collect();
        let costs: Vec<f64> = (picked.iter())
            .flat_map(|&i| picked.iter().map(move |&j| c[i][j]))
            .collect();
        let rows: Vec<&[f64]> = costs.chunks_exact(k).collect();
        let mut coarse = Assignment::default();
        coarse.solve(&rows, k, limit, f64::INFINITY)?;
        self.v.fill(f64::INFINITY);
        let mut lowered = std::mem::take(&mut self.dist_before);
        for (r, &i) in picked.iter().enumerate() {
            let j = coarse.col_of[r];
            let u = rows[r][j] - coarse.v[j];
            lower_to(&self.v, c[i], u, &mut lowered);
            std::mem::swap(&mut self.v, &mut lowered);
        }
        self.dist_before = lowered;
        self.col_of.fill(NONE);
        self.row_of.fill(NONE);
        for (i, &row) in c.iter().enumerate() {
            let u = min_reduced(row, &self.v);
            let j = first_reduced(row, &self.v, u, NONE).expect("the minimum is attained");
            if self.row_of[j] == NONE {
                self.row_of[j] = i;
                self.col_of[i] = j;
            }
        }
        Ok(())
    }

    /// Jonker–Volgenant's augmenting row reduction, two passes over the free rows.
    fn reduce_rows(
        &mut self,
        c: &[&[f64]],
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
                let row = c[i];
                let (u1, mut j1, u2, j2) = two_smallest(row, &self.v);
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
    fn shortest_path(&mut self, c: &[&[f64]], f: usize) -> (usize, f64) {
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
            std::mem::swap(&mut self.dist, &mut self.dist_before);
            let best = relax(
                c[scan.row],
                &self.open_v,
                &self.dist_before,
                &mut self.dist,
                scan.offset,
            );
            self.scans.push(scan);
            // Free columns are never settled, so they are all in the search.
            let dist = &self.dist;
            if let Some(&end) = self.free_cols.iter().find(|&&j| dist[j] <= best) {
                return (end, dist[end]);
            }
            let col = first_equal(&self.dist, best).expect("the minimum is attained");
            self.dist[col] = f64::INFINITY;
            self.open_v[col] = f64::NEG_INFINITY;
            let row = self.row_of[col];
            scan = Scan {
                row,
                offset: best - (c[row][col] - self.v[col]),
                col,
                dist: best,
            };
        }
    }

    /// Flips the alternating path from the free row `f` to the free column `col` at distance
    /// `dist` found by the last search (before the potentials are shifted). The predecessor of a column at distance `d` is the first scanned row whose
    /// relaxation gave exactly `d` (the same floating-point expression as in [`relax`], and
    /// only rows scanned before the column was settled qualify).
    fn augment(&mut self, c: &[&[f64]], f: usize, (mut col, mut dist): (usize, f64)) {
        let mut before = self.scans.len();
        loop {
            let v = self.v[col];
            let k = self.scans[..before]
                .iter()
                .position(|s| c[s.row][col] - v + s.offset == dist)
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

/// Columns compared at once by [`first_equal`].
const BLOCK: usize = 16;

/// The first `j` with `x_j = value`: the same as `x.iter().position(|&d| d == value)`, but
/// blocks of [`BLOCK`] entries are tested with one branch-free (vectorised) comparison each,
/// and only the block that holds a match is searched entry by entry (with AVX2 where the
/// processor has it, as in [`relax`]).
#[multiversion(targets("x86_64+avx2", "x86_64+avx"))]
fn first_equal(x: &[f64], value: f64) -> Option<usize> {
    let split = x.len() / BLOCK * BLOCK;
    let block = x[..split]
        .chunks_exact(BLOCK)
        .position(|b| b.iter().fold(false, |any, &d| any | (d == value)))
        .map_or(split, |k| k * BLOCK);
    x[block..]
        .iter()
        .position(|&d| d == value)
        .map(|j| block + j)
}

/// `v_j = min_i c_ij` and `argmin_j` = the first row attaining it, over the `n` columns of
/// the rows `c` (`v` starts at `+∞`): branch-free, so that it vectorises (with AVX2
/// where the processor has it).
#[multiversion(targets("x86_64+avx2", "x86_64+avx"))]
fn column_minima(c: &[&[f64]], n: usize, v: &mut [f64], argmin: &mut [usize]) {
    // Row by row from one pair of buffers into the other (plain stores: a minimum stored
    // back where it was read becomes a masked store, microcoded on AMD processors; see
    // `relax`), the result copied out at the end.
    let (mut v_in, mut am_in) = (v.to_vec(), argmin.to_vec());
    let (mut v_out, mut am_out) = (vec![0.0; n], vec![0; n]);
    for (i, &row) in c.iter().enumerate() {
        let lanes = v_out
            .iter_mut()
            .zip(am_out.iter_mut())
            .zip(v_in.iter().zip(&am_in));
        for (((vo, ao), (&vj, &aj)), &cij) in lanes.zip(row) {
            let below = cij < vj;
            *vo = if below { cij } else { vj };
            *ao = if below { i } else { aj };
        }
        std::mem::swap(&mut v_in, &mut v_out);
        std::mem::swap(&mut am_in, &mut am_out);
    }
    v.copy_from_slice(&v_in);
    argmin.copy_from_slice(&am_in);
}

/// The smallest and second-smallest reduced costs `h_j = c_j − v_j` of one row with their
/// columns, `(u1, j1, u2, j2)`: `j1` is the first column where the minimum `u1` is attained,
/// and `(u2, j2)` the same for the row without `j1` (so `u2 = u1` when the minimum is
/// attained twice). The row needs at least two columns.
///
/// In four vectorised passes rather than one pass keeping both (whose updates do not
/// vectorise: compiled, they are branches, one element at a time): the minimum
/// ([`min_reduced`]), its first column, the minimum of the row without that column (the
/// two sides of it), and that one's first column. This is the same `(u1, j1, u2, j2)` as one
/// pass keeping the two smallest in column order (the reference in the tests).
fn two_smallest(row: &[f64], v: &[f64]) -> (f64, usize, f64, usize) {
    debug_assert!(row.len() >= 2 && row.len() == v.len());
    let u1 = min_reduced(row, v);
    let j1 = first_reduced(row, v, u1, NONE).expect("the minimum is attained");
    let u2 = min_reduced(&row[..j1], &v[..j1]).min(min_reduced(&row[j1 + 1..], &v[j1 + 1..]));
    let j2 = first_reduced(row, v, u2, j1).expect("the second minimum is attained");
    (u1, j1, u2, j2)
}

/// The first column `j ≠ skip` with `c_j − v_j = value` (the same expression as in
/// [`min_reduced`], so the same bits): blocks of [`BLOCK`] columns are tested with one
/// branch-free comparison each, and only a block with a match is searched one by one.
#[multiversion(targets("x86_64+avx2", "x86_64+avx"))]
fn first_reduced(row: &[f64], v: &[f64], value: f64, skip: usize) -> Option<usize> {
    let hit = |j: usize| row[j] - v[j] == value && j != skip;
    let split = row.len() / BLOCK * BLOCK;
    for start in (0..split).step_by(BLOCK) {
        let (c, w) = (&row[start..start + BLOCK], &v[start..start + BLOCK]);
        let any = c
            .iter()
            .zip(w)
            .fold(false, |any, (&cj, &vj)| any | (cj - vj == value));
        if any {
            if let Some(k) = (start..start + BLOCK).find(|&j| hit(j)) {
                return Some(k);
            }
        }
    }
    (split..row.len()).find(|&j| hit(j))
}

/// Lanes of the hand-unrolled loop in [`relax`], so that it vectorises.
const LANES: usize = 4;

/// Relaxes the arcs out of one row during a shortest-path search: for every column,
/// `dist_j = min(before_j, c_j − open_v_j + offset)`, and returns the smallest distance.
/// Branch-free, in lanes, so that it vectorises; predecessors are not recorded here but
/// recovered for the one path that is used (see [`Assignment::augment`]). Not inlined: inlined
/// into the search, the loop was no longer vectorised (2× the instructions). Compiled for
/// several instruction sets (AVX2 where the processor has it, chosen at run time; the same
/// operations, so the same bits).
///
/// The distances are read from one buffer and written to another: a minimum stored back
/// where it was read is compiled to a masked store (`vmaskmovpd`, only the lanes that
/// changed), which AMD processors execute in microcode, at several times the cost of the
/// rest of the loop; a plain store of every lane is cheap everywhere.
#[multiversion(targets("x86_64+avx2", "x86_64+avx"))]
#[inline(never)]
fn relax(costs: &[f64], open_v: &[f64], before: &[f64], dist: &mut [f64], offset: f64) -> f64 {
    let mut best = [f64::INFINITY; LANES];
    let split = costs.len() / LANES * LANES;
    let chunks = costs[..split]
        .chunks_exact(LANES)
        .zip(open_v[..split].chunks_exact(LANES))
        .zip(before[..split].chunks_exact(LANES))
        .zip(dist[..split].chunks_exact_mut(LANES));
    for (((c4, v4), b4), d4) in chunks {
        for l in 0..LANES {
            let h = c4[l] - v4[l] + offset;
            let d = if h < b4[l] { h } else { b4[l] };
            d4[l] = d;
            best[l] = if d < best[l] { d } else { best[l] };
        }
    }
    // The same for the last few columns.
    for j in split..costs.len() {
        let d = before[j].min(costs[j] - open_v[j] + offset);
        dist[j] = d;
        best[0] = best[0].min(d);
    }
    best.into_iter().fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use nalgebra::DMatrix;

    use super::super::{CostMatrix, DualBound};
    use super::*;

    /// `n` unit vectors in `d` dimensions about the point `tilt` radians from the first axis
    /// toward the second, each coordinate offset by up to `spread / 2` before normalising
    /// (seeded), as the columns of a `d × n` matrix.
    fn points(d: usize, n: usize, spread: f64, tilt: f64, seed: u64) -> DMatrix<f64> {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1_u64 << 53) as f64 - 0.5
        };
        let centre = |i: usize| match i {
            0 => tilt.cos(),
            1 => tilt.sin(),
            _ => 0.0,
        };
        let mut p = DMatrix::from_fn(d, n, |i, _| centre(i));
        for mut column in p.column_iter_mut() {
            for x in column.iter_mut() {
                *x += spread * next();
            }
            column /= column.norm();
        }
        p
    }

    /// The solve of the `n × n` matrix `cost` by `solver` with `cutoff`: its value and
    /// column potentials.
    fn solved(solver: &mut Assignment, cost: &CostMatrix, cutoff: f64) -> Option<(f64, Vec<f64>)> {
        let n = cost.rows();
        let c: Vec<&[f64]> = cost.as_slice().chunks_exact(n).collect();
        let limit = 1000 * 2 * n + 100_000;
        let solved = solver.solve(&c, n, limit, cutoff).unwrap();
        solved.map(|(value, v)| (value, v.to_vec()))
    }

    /// A learner that has learnt (a cluster, the rows) against a stale teacher model spread
    /// wider about another point (the columns): the column reduction leaves most rows free, so the
    /// solve starts from a coarse problem, and it ends at the optimum — the plain start's
    /// (version 3's) within rounding, and that of `lsap`, an independent solver — with optimal
    /// column potentials: the dual objective of them and their c-transform is the value, which
    /// weak duality makes a proof. A solve with a cutoff above the value gives the same bits.
    /// Spread-out points on both sides leave few rows free, and start as before.
    #[test]
    fn a_coarse_start_ends_at_the_optimum_with_optimal_duals() {
        for (d, n, seed) in [(20, 200, 1), (20, 500, 2), (5, 300, 3)] {
            let learner = points(d, n, 0.4, 0.0, seed);
            let cost = CostMatrix::geodesic(&learner, &points(d, n, 1.5, 1.0, !seed));
            let mut coarse = Assignment::default();
            let (value, v) = solved(&mut coarse, &cost, f64::INFINITY).unwrap();
            assert!(coarse.started_coarse, "d {d}, n {n}: started as before");
            let mut plain = Assignment {
                plain_start: true,
                ..Assignment::default()
            };
            let (plain_value, _) = solved(&mut plain, &cost, f64::INFINITY).unwrap();
            assert!(!plain.started_coarse);
            let (rows, cols) = lsap::solve(n, n, &cost.as_slice().to_vec(), false).unwrap();
            let optimum = (rows.iter().zip(&cols))
                .map(|(&i, &j)| cost.get(i, j))
                .sum::<f64>()
                / n as f64;
            let w = vec![1.0 / n as f64; n];
            let all: Vec<usize> = (0..n).collect();
            let dual = DualBound::from_potentials(&cost, Some(&v), &w)
                .expect("finite potentials")
                .bound(&all, &w);
            for (what, other) in [("plain", plain_value), ("lsap", optimum), ("dual", dual)] {
                assert!(
                    (value - other).abs() <= 1e-12 * value,
                    "d {d}, n {n}: {value} against {what} {other}"
                );
            }
            let (bounded, _) = solved(&mut coarse, &cost, 1.1 * value * n as f64).unwrap();
            assert_eq!(bounded.to_bits(), value.to_bits());
        }
        let spread =
            CostMatrix::geodesic(&points(20, 200, 3.0, 0.0, 7), &points(20, 200, 3.0, 0.0, 8));
        let mut solver = Assignment::default();
        solved(&mut solver, &spread, f64::INFINITY).unwrap();
        assert!(!solver.started_coarse);
    }

    /// The two smallest reduced costs in one pass in column order.
    fn two_smallest_in_order(row: &[f64], v: &[f64]) -> (f64, usize, f64, usize) {
        let (mut u1, mut j1, mut u2, mut j2) = (f64::INFINITY, 0, f64::INFINITY, 0);
        for (j, (&cij, &vj)) in row.iter().zip(v).enumerate() {
            let h = cij - vj;
            if h < u2 {
                if h < u1 {
                    (u2, j2, u1, j1) = (u1, j1, h, j);
                } else {
                    (u2, j2) = (h, j);
                }
            }
        }
        (u1, j1, u2, j2)
    }

    #[test]
    fn the_passes_find_the_two_smallest_of_one_pass_in_order() {
        // Few distinct values, so that ties within and across lanes are common.
        let mut state = 12345_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) % 6
        };
        for len in [2, 3, 4, 5, 7, 8, 9, 31, 64, 501] {
            for _ in 0..200 {
                let row: Vec<f64> = (0..len).map(|_| next() as f64).collect();
                let v: Vec<f64> = (0..len).map(|_| next() as f64 * 0.5).collect();
                let passes = two_smallest(&row, &v);
                let reference = two_smallest_in_order(&row, &v);
                assert_eq!(passes, reference, "{row:?} − {v:?}");
            }
        }
    }

    #[test]
    fn first_equal_is_the_first_position_of_the_value() {
        for len in [0, 1, 15, 16, 17, 40, 501] {
            let x: Vec<f64> = (0..len).map(|j| ((j * 7) % 5) as f64).collect();
            for value in [0.0, 1.0, 4.0, 9.0, f64::INFINITY] {
                assert_eq!(
                    first_equal(&x, value),
                    x.iter().position(|&d| d == value),
                    "len {len}, value {value}"
                );
            }
        }
    }
}
