//! The network solver for general weights: successive shortest paths.
//!
//! A primal–dual *successive shortest path* algorithm (the transportation generalisation of
//! the Jonker–Volgenant assignment algorithm):
//!
//! 1. The weights are scaled to integers that sum to the same total `S` on both sides (see
//!    `supplies`), so flows are exact integers and every augmentation moves at least one
//!    unit: the algorithm terminates.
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
//! # Complexity
//!
//! With `n` sources and `m` targets, the initialisation costs `O(n·m)` plus `O(m)` per
//! row-reduction step (at most [`REDUCTION_STEPS_PER_ROW`]`·n` of them), and each
//! shortest-path search costs `O(k·m)`, where `k` is the number of sources it reaches.
//! Unequal weights need about `n + m` augmentations, and as the plan fills up the searches
//! get longer (tens of sources each), so the work grows roughly like `(n + m)·k·m`. The
//! number of augmentations is not polynomially bounded in theory; the iteration limit guards
//! against that.

use std::collections::VecDeque;

use super::assignment::{NONE, REDUCTION_STEPS_PER_ROW};
use super::error::TransportError;

/// The residual network of one (compacted) transportation problem: `n` sources, `m` targets,
/// costs `c[i*m + j]`, potentials, the remaining supplies and demands, and the flow.
#[derive(Debug, Default, Clone)]
pub(super) struct Network {
    n: usize,
    m: usize,
    /// Source potentials `u_i`.
    u: Vec<f64>,
    /// Target potentials `v_j`.
    v: Vec<f64>,
    /// Mass source `i` has still to ship.
    pub(super) supply: Vec<i64>,
    /// Mass target `j` has still to receive.
    pub(super) demand: Vec<i64>,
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
    /// Prepares the workspace for `n` sources and `m` targets; the supplies and demands are
    /// then filled in (zero until then) before [`Self::solve`].
    pub(super) fn reset(&mut self, n: usize, m: usize) {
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

    /// The optimal transport of the `n×m` cost matrix `c` (as set by [`Self::reset`]) with the
    /// integer supplies and demands filled in, both summing to `total`: `Σ f_ij c_ij / total`.
    pub(super) fn solve(
        &mut self,
        c: &[f64],
        total: u64,
        limit: usize,
    ) -> Result<f64, TransportError> {
        let mut steps = 0;
        self.init(c);
        self.reduce_rows(c, &mut steps, limit)?;
        self.set_row_potentials(c);
        self.run(c, &mut steps, limit)?;
        Ok(self.total_cost(c) / total as f64)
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
