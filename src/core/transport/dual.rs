//! Lower bounds on the EMD of problems over rows of one cost matrix, from dual feasible
//! potentials.
//!
//! Dual feasibility `u_i + v_j ≤ c_ij` does not involve the weights, so one pair `(u, v)`
//! bounds every problem whose sources are rows of the matrix: for normalised source weights
//! `a` and target weights `b`, weak duality gives
//!
//! ```text
//!   EMD(a, b) ≥ Σ_i a_i u_i + Σ_j b_j v_j.
//! ```
//!
//! [`DualBound::from_potentials`] starts from column potentials `v` (an optimal solve's, from
//! [`Solution::column_potentials`](super::Solution::column_potentials)) and their c-transform
//! `u_i = min_j (c_ij − v_j)`, which makes the pair feasible. [`DualBound::bound`] is that
//! pair's objective for given rows and weights.
//!
//! [`DualBound::refined`] tightens it for one problem: only the rows `S` with positive weight
//! constrain `v`, so `v` can be raised to `v'_j = min_{i∈S} (c_ij − u_i) ≥ v_j`, and then `u`
//! to `u'_i = min_j (c_ij − v'_j) ≥ u_i` on `S`. Each step keeps the pair feasible and
//! cannot lower the objective (block coordinate ascent of the dual), so every round is a lower
//! bound at least as tight as the one before.
//!
//! # Rounding
//!
//! The computed potentials are feasible up to the rounding of one subtraction (about
//! `2⁻⁵² · max c`), so a computed bound may exceed the exact optimum by about that much plus
//! the rounding of its sums: callers that prune by it compare with a margin of
//! [`DualBound::MARGIN`], far above either.
//!
//! # Complexity
//!
//! Building: `O(n·m)`. [`DualBound::bound`]: `O(rows)`. [`DualBound::refined`] with `k`
//! distinct rows and `r` rounds: `O(r·k·m)`, a small fraction of a solve's `O(n·m)` start.

use multiversion::multiversion;

use super::cost::CostMatrix;

/// Dual feasible potentials of a cost matrix and the target weights they are scored with.
#[derive(Debug, Clone)]
pub struct DualBound {
    /// `u_i = min_j (c_ij − v_j)`, one per row.
    u: Vec<f64>,
    /// The column potentials.
    v: Vec<f64>,
    /// The target weights `b`.
    target: Vec<f64>,
    /// `Σ_j b_j v_j`.
    target_term: f64,
}

impl DualBound {
    /// How far a computed bound may be trusted to exceed the exact optimum by rounding; a
    /// problem may be skipped as unable to beat `x` only when its bound is at least
    /// `x + MARGIN`.
    pub const MARGIN: f64 = 1e-9;

    /// The bound from column potentials `v` and target weights `b` (normalised), or `None`
    /// when `v` is missing, of the wrong length or not finite.
    pub fn from_potentials(cost: &CostMatrix, v: Option<&[f64]>, target: &[f64]) -> Option<Self> {
        let v = v.filter(|v| v.len() == cost.cols() && v.iter().all(|x| x.is_finite()))?;
        let u = cost
            .as_slice()
            .chunks_exact(cost.cols().max(1))
            .take(cost.rows())
            .map(|row| min_reduced(row, v))
            .collect();
        let target_term = target.iter().zip(v).map(|(b, v)| b * v).sum();
        Some(DualBound {
            u,
            v: v.to_vec(),
            target: target.to_vec(),
            target_term,
        })
    }

    /// `Σ_k w_k u_{r_k} + Σ_j b_j v_j` for sources at rows `r_k` with weights `w_k`.
    pub fn bound(&self, rows: &[usize], weights: &[f64]) -> f64 {
        rows.iter()
            .zip(weights)
            .map(|(&r, w)| w * self.u[r])
            .sum::<f64>()
            + self.target_term
    }

    /// The bound after `rounds` rounds of raising `v` on the problem's rows, then `u` (see the
    /// module doc); the largest objective seen, and never below [`Self::bound`]. Rows may
    /// repeat (their weights add up).
    pub fn refined(
        &self,
        cost: &CostMatrix,
        rows: &[usize],
        weights: &[f64],
        rounds: usize,
    ) -> f64 {
        let (n, m) = (cost.rows(), cost.cols());
        let mut mass = vec![0.0; n];
        for (&r, &w) in rows.iter().zip(weights) {
            mass[r] += w;
        }
        let support: Vec<usize> = (0..n).filter(|&i| mass[i] > 0.0).collect();
        let mut u: Vec<f64> = support.iter().map(|&i| self.u[i]).collect();
        let mut v = self.v.clone();
        let data = cost.as_slice();
        let row = |i: usize| &data[i * m..(i + 1) * m];
        let objective = |u: &[f64], v: &[f64]| {
            support
                .iter()
                .zip(u)
                .map(|(&i, u)| mass[i] * u)
                .sum::<f64>()
                + self.target.iter().zip(v).map(|(b, v)| b * v).sum::<f64>()
        };
        let mut best = self.bound(rows, weights);
        let mut lowered = vec![0.0; m];
        for _ in 0..rounds {
            v.fill(f64::INFINITY);
            for (&i, &ui) in support.iter().zip(&u) {
                lower_to(&v, row(i), ui, &mut lowered);
                std::mem::swap(&mut v, &mut lowered);
            }
            best = best.max(objective(&u, &v));
            for (&i, ui) in support.iter().zip(u.iter_mut()) {
                *ui = min_reduced(row(i), &v);
            }
            best = best.max(objective(&u, &v));
        }
        best
    }
}

/// Lanes of [`min_reduced`], so that it vectorises.
const LANES: usize = 4;

/// `min_j (c_j − v_j)` over one row: a minimum in [`LANES`] lanes, branch-free so that it
/// vectorises (with AVX2 where the processor has it). A minimum does not depend on the order
/// it is taken in, so this is the plain fold's value.
#[multiversion(targets("x86_64+avx2", "x86_64+avx"))]
pub(super) fn min_reduced(row: &[f64], v: &[f64]) -> f64 {
    let mut best = [f64::INFINITY; LANES];
    let split = row.len() / LANES * LANES;
    for (c4, v4) in row[..split]
        .chunks_exact(LANES)
        .zip(v[..split].chunks_exact(LANES))
    {
        for l in 0..LANES {
            let h = c4[l] - v4[l];
            best[l] = if h < best[l] { h } else { best[l] };
        }
    }
    for (c, vj) in row[split..].iter().zip(&v[split..]) {
        best[0] = best[0].min(c - vj);
    }
    best.into_iter().fold(f64::INFINITY, f64::min)
}

/// `lowered_j = min(v_j, c_j − u)` for every column, branch-free (it vectorises). Into
/// another buffer, so that the minimum is a plain store: stored back into `v`, it becomes a
/// masked store, microcoded on AMD processors (see `relax` in `transport/assignment.rs`).
#[multiversion(targets("x86_64+avx2", "x86_64+avx"))]
pub(super) fn lower_to(v: &[f64], row: &[f64], u: f64, lowered: &mut [f64]) {
    for ((out, &vj), c) in lowered.iter_mut().zip(v).zip(row) {
        let h = c - u;
        *out = if h < vj { h } else { vj };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Selected rows are the matrix's rows bit for bit, in the order asked, repeats included.
    #[test]
    fn selected_rows_are_copies() {
        let cost = CostMatrix::from_fn(4, 3, |i, j| (i * 3 + j) as f64 * 0.1);
        let sub = cost.select_rows(&[2, 0, 2]);
        assert_eq!((sub.rows(), sub.cols()), (3, 3));
        for (k, &r) in [2, 0, 2].iter().enumerate() {
            for j in 0..3 {
                assert_eq!(sub.get(k, j).to_bits(), cost.get(r, j).to_bits());
            }
        }
    }
}
