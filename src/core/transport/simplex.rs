//! The network simplex for the full weighted beliefs.
//!
//! Exact transport between two beliefs of thousands of weighted particles: the primal network
//! simplex of Bonneel et al. (2011, the algorithm POT's `ot.emd` wraps, after LEMON's
//! `NetworkSimplex`) with *block pivoting*, on the complete bipartite network of the `n`
//! sources and `m` targets, under the geodesic cost `c_ij` (the angle between the unit
//! vectors `a_i` and `b_j`, `cost::angle`). Pricing reads an `f32` copy of the costs
//! (`transport/pricing.rs`, `4·n·m` bytes: 100 MB for 5000 × 5000); the potentials, the
//! flows and everything the result is made of are exact (`f64` costs computed on the fly,
//! integer flows).
//!
//! # Method
//!
//! - Nodes: the sources (supply `a_i`), the targets (demand `b_j`) and a root. The weights
//!   are integer supplies summing to the same total `S` on both sides (see `supplies`), so
//!   flows are exact integers.
//! - Start: the spanning tree of artificial arcs `i → root` (cost 0, flow `a_i`) and
//!   `root → j` (cost [`ARTIFICIAL_COST`] `> π ≥ c_ij`, flow `b_j`). A plan routing mass
//!   `i → root → j` costs more than the direct arc, so no optimal plan uses the root.
//! - Potentials `π` make every tree arc tight: `c_st + π_s − π_t = 0`. The reduced cost of
//!   a non-tree arc is `r_ij = c_ij + π_i − π_j`.
//! - Block pivoting: the arcs are scanned in blocks of `⌈√(n·m)⌉` in cyclic order, from where
//!   the last search stopped; the most negative `r_ij` of the first block holding one below
//!   `−`[`TOLERANCE`] enters. The flow is pushed around the cycle it closes in the tree; the
//!   leaving arc is the last blocking one in Cunningham's orientation (which keeps the tree
//!   strongly feasible and prevents cycling), the tree is re-hung and the potentials of the
//!   cut-off subtree shifted by `∓r_ij` — or, when that subtree is the larger part, those
//!   of the rest by `±r_ij` (only differences of potentials enter a reduced cost). The
//!   tree keeps each node's subtree size, which finds the cycle's join (an ancestor's
//!   subtree is larger) and which side is smaller.
//! - Two phases. First every cost, in the tree's potentials as in the pricing, is the `f32`
//!   one `c32_ij`: the simplex runs to the optimum of the problem with the rounded costs
//!   (`|c32_ij − c_ij| < 1.2e-7`). Then the *exact phase*: the potentials are recomputed
//!   from the tree with the exact costs, and the simplex goes on from that tree with the
//!   exact reduced costs; an arc is priced exactly (its angle computed) only when its `f32`
//!   reduced cost is below the best so far plus `pricing::SCREEN`, a bound on
//!   `|c32_ij − c_ij|`, so no arc that could enter is passed over. The rounded optimum is a
//!   near-optimal start: the exact phase makes few pivots (none when no two plans differ by
//!   less than the rounding).
//! - The potentials are recomputed from the tree every [`REFRESH`] pivots and before each
//!   final check, so rounding does not accumulate. The solve ends when a full pass of the
//!   exact phase over all `n·m` arcs finds no `r_ij < −ε` (ε = [`TOLERANCE`]); the plan is
//!   then optimal to within `ε` per unit of mass *for the exact costs*: for any feasible plan
//!   `f*`, `Σ f*c = Σ f*r + Σ_j b_j π_j − Σ_i a_i π_i ≥ −ε + Σ f c`. The `f32` costs only
//!   choose the pivots, never the answer. A plan still using an artificial arc then, or a
//!   pivot count over the limit, is [`TransportError::NotConverged`], never a value.
//!
//! The value is `Σ f_ij c_ij / S` over the tree arcs, from the integer flows and the exact
//! costs.
//!
//! # Complexity
//!
//! Building the `f32` costs is one matrix product and `n·m` arc cosines. Each pivot prices
//! at least one block (`√(n·m)` loads), walks the cycle (the tree depth) and re-hangs a
//! subtree, shifting the potentials of the smaller of its two sides. The number of pivots
//! is not polynomially bounded in theory; in practice it is a small multiple of `n + m`
//! (about 15 for two 5000-particle beliefs).

use super::cost::angle;
use super::error::TransportError;
use super::pricing::{f32_costs, run_below, SCREEN};

const NONE: usize = usize::MAX;

/// Cost of the artificial arcs `root → j`: above the largest geodesic cost `π`.
const ARTIFICIAL_COST: f64 = 4.0;

/// Reduced costs above `−TOLERANCE` do not enter: the value is optimal to within this (per
/// unit of mass, in radians).
pub(super) const TOLERANCE: f64 = 1e-12;

/// Pivots between two recomputations of the potentials from the tree.
const REFRESH: usize = 1000;

/// How far a solve has got, for progress reports.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SimplexProgress {
    /// Pivots made so far.
    pub pivots: usize,
    /// Fraction of the mass still routed through the root (1 at the start, 0 once the plan
    /// is feasible; the pivots after that lower the cost).
    pub artificial: f64,
}

/// One network simplex: `n` sources with points `a` (`n·d`, one point after the other) and
/// integer `supply`, `m` targets with points `b` and `demand`, both summing to `total`.
pub(super) struct Simplex<'a> {
    n: usize,
    m: usize,
    d: usize,
    a: &'a [f64],
    b: &'a [f64],
    /// The costs rounded to `f32`, row-major (`pricing`).
    c32: Vec<f32>,
    /// Whether the exact phase has begun (costs on the fly; until then the `f32` ones).
    exact: bool,
    /// Pivots made in the exact phase.
    repairs: usize,
    total: u64,
    root: usize,
    parent: Vec<usize>,
    /// The tree arc joining each node to its parent: `i·m + j` for a real arc, `n·m + u` for
    /// the artificial arc of node `u`.
    pred: Vec<usize>,
    /// Whether the tree arc of a node points from it to its parent.
    up: Vec<bool>,
    /// Flow on the tree arc of each node.
    flow: Vec<i64>,
    /// Nodes in the subtree of each node (itself included).
    size: Vec<usize>,
    /// The path re-hung by a pivot (a buffer).
    path: Vec<usize>,
    pi: Vec<f64>,
    first_child: Vec<usize>,
    next_sibling: Vec<usize>,
    prev_sibling: Vec<usize>,
    next_arc: usize,
    block: usize,
    stack: Vec<usize>,
    artificial_mass: i64,
}

impl<'a> Simplex<'a> {
    /// The starting tree of artificial arcs (see the module documentation).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        d: usize,
        a: &'a [f64],
        supply: &[i64],
        b: &'a [f64],
        demand: &[i64],
        total: u64,
    ) -> Self {
        let (n, m) = (supply.len(), demand.len());
        let nodes = n + m + 1;
        let root = n + m;
        let mut s = Self {
            n,
            m,
            d,
            a,
            b,
            c32: f32_costs(d, a, b),
            exact: false,
            repairs: 0,
            total,
            root,
            parent: vec![root; nodes],
            pred: (0..nodes).map(|u| n * m + u).collect(),
            up: (0..nodes).map(|u| u < n).collect(),
            flow: supply.iter().chain(demand).copied().chain([0]).collect(),
            size: vec![1; nodes],
            path: Vec::new(),
            pi: (0..nodes)
                .map(|u| {
                    if u < n || u == root {
                        0.0
                    } else {
                        ARTIFICIAL_COST
                    }
                })
                .collect(),
            first_child: vec![NONE; nodes],
            next_sibling: vec![NONE; nodes],
            prev_sibling: vec![NONE; nodes],
            next_arc: 0,
            block: ((n * m) as f64).sqrt().ceil().max(1.0) as usize,
            stack: Vec::new(),
            artificial_mass: 2 * total as i64,
        };
        s.parent[root] = NONE;
        s.size[root] = nodes;
        for u in 0..root {
            s.attach(u, root);
        }
        s
    }

    /// Solves to optimality (see the module documentation); `progress` is called every
    /// [`REFRESH`] pivots.
    pub(super) fn solve(
        &mut self,
        limit: usize,
        progress: &mut dyn FnMut(SimplexProgress),
    ) -> Result<f64, TransportError> {
        let mut pivots = 0;
        loop {
            if pivots % REFRESH == 0 {
                self.refresh();
                progress(SimplexProgress {
                    pivots,
                    artificial: self.artificial_mass as f64 / (2 * self.total) as f64,
                });
            }
            let entering = match self.entering() {
                Some(e) => e,
                None => {
                    self.refresh();
                    match self.entering() {
                        Some(e) => e,
                        None if !self.exact => {
                            // Optimal for the `f32` costs: from here on, the exact ones.
                            self.exact = true;
                            self.refresh();
                            continue;
                        }
                        None => break,
                    }
                }
            };
            pivots += 1;
            self.repairs += usize::from(self.exact);
            if pivots > limit {
                return Err(TransportError::NotConverged { limit });
            }
            self.pivot(entering, limit)?;
        }
        let nm = self.n * self.m;
        let mut value = 0.0;
        for u in 0..self.root {
            let e = self.pred[u];
            if e >= nm {
                if self.flow[u] > 0 {
                    return Err(TransportError::NotConverged { limit });
                }
            } else if self.flow[u] > 0 {
                value += self.flow[u] as f64 * self.cost(e);
            }
        }
        Ok(value / self.total as f64)
    }

    /// Tail and head of arc `e`.
    fn ends(&self, e: usize) -> (usize, usize) {
        let nm = self.n * self.m;
        if e < nm {
            (e / self.m, self.n + e % self.m)
        } else if e - nm < self.n {
            (e - nm, self.root)
        } else {
            (self.root, e - nm)
        }
    }

    /// Cost of arc `e`, computed from the points.
    fn cost(&self, e: usize) -> f64 {
        let nm = self.n * self.m;
        if e < nm && !self.exact {
            self.c32[e] as f64
        } else if e < nm {
            let (i, j, d) = (e / self.m, e % self.m, self.d);
            angle(&self.a[i * d..(i + 1) * d], &self.b[j * d..(j + 1) * d])
        } else if e - nm < self.n {
            0.0
        } else {
            ARTIFICIAL_COST
        }
    }

    /// Block search for the entering arc: the most negative reduced cost of the first block
    /// (from where the last search stopped) that has one below `−TOLERANCE`. Before the exact
    /// phase the reduced costs are those of the `f32` costs; in it they are exact, computed
    /// only for the arcs whose `f32` reduced cost is below the best so far plus [`SCREEN`]
    /// (no other arc can beat it, see `pricing`).
    fn entering(&mut self) -> Option<usize> {
        let (n, m, d) = (self.n, self.m, self.d);
        let total = n * m;
        let (mut min, mut best) = (-TOLERANCE, NONE);
        let mut left_in_block = self.block;
        let mut e = self.next_arc;
        let mut scanned = 0;
        while scanned < total {
            let (i, j0) = (e / m, e % m);
            let len = (m - j0).min(left_in_block).min(total - scanned);
            let pi_i = self.pi[i];
            let pj = &self.pi[n + j0..n + j0 + len];
            let c = &self.c32[e..e + len];
            if !self.exact {
                if let Some((r, k)) = run_below(c, pj, pi_i, min) {
                    (min, best) = (r, e + k);
                }
            } else if run_below(c, pj, pi_i, min + SCREEN).is_some() {
                let x = &self.a[i * d..(i + 1) * d];
                for (k, (&c, &p)) in c.iter().zip(pj).enumerate() {
                    if (c as f64 + pi_i) - p < min + SCREEN {
                        let j = j0 + k;
                        let r = angle(x, &self.b[j * d..(j + 1) * d]) + pi_i - p;
                        if r < min {
                            (min, best) = (r, e + k);
                        }
                    }
                }
            }
            scanned += len;
            e += len;
            if e == total {
                e = 0;
            }
            left_in_block -= len;
            if left_in_block == 0 {
                if best != NONE {
                    break;
                }
                left_in_block = self.block;
            }
        }
        self.next_arc = e;
        (best != NONE).then_some(best)
    }

    /// Pushes flow around the cycle arc `e` closes, drops the leaving arc and re-hangs the
    /// cut-off subtree below the entering arc.
    fn pivot(&mut self, e: usize, limit: usize) -> Result<(), TransportError> {
        let (s, t) = self.ends(e);
        if self.pred[s] == e || self.pred[t] == e {
            // A tree arc priced below −ε by accumulated rounding: recompute, nothing to push.
            self.refresh();
            return Ok(());
        }
        // The join: a node's ancestors have larger subtrees, so the smaller side is not it.
        let (mut x, mut y) = (s, t);
        while x != y {
            if self.size[x] < self.size[y] {
                x = self.parent[x];
            } else {
                y = self.parent[y];
            }
        }
        let join = x;
        // Leaving arc: on the source side the arcs pointing up lose flow, on the target
        // side those pointing down; ties go to the last one in the cycle's orientation.
        let (mut delta, mut out, mut source_side) = (i64::MAX, NONE, true);
        let mut u = s;
        while u != join {
            if self.up[u] && self.flow[u] < delta {
                (delta, out) = (self.flow[u], u);
            }
            u = self.parent[u];
        }
        let mut u = t;
        while u != join {
            if !self.up[u] && self.flow[u] <= delta {
                (delta, out, source_side) = (self.flow[u], u, false);
            }
            u = self.parent[u];
        }
        if out == NONE {
            // An unbounded cycle cannot occur with non-negative costs and finite supplies.
            return Err(TransportError::NotConverged { limit });
        }
        if delta > 0 {
            let nm = self.n * self.m;
            for (start, sign) in [(s, -1), (t, 1)] {
                let mut u = start;
                while u != join {
                    let change = if self.up[u] {
                        sign * delta
                    } else {
                        -sign * delta
                    };
                    if self.pred[u] >= nm {
                        self.artificial_mass += change;
                    }
                    self.flow[u] += change;
                    u = self.parent[u];
                }
            }
        }
        let (u_in, v_in) = if source_side { (s, t) } else { (t, s) };
        let r = self.cost(e) + self.pi[s] - self.pi[t];
        let shift = if u_in == s { -r } else { r };
        // Subtree sizes: the cut-off subtree (of `out`, `moved` nodes) leaves the path from
        // `out`'s parent to the join and joins the one from `v_in` to the join.
        let moved = self.size[out];
        let mut u = self.parent[out];
        while u != join {
            self.size[u] -= moved;
            u = self.parent[u];
        }
        let mut u = v_in;
        while u != join {
            self.size[u] += moved;
            u = self.parent[u];
        }
        // Along the reversed path w_0 = u_in … w_k = out each node loses the subtree of the
        // one before it and gains that of the one after it (its new child).
        self.path.clear();
        let mut w = u_in;
        loop {
            self.path.push(w);
            if w == out {
                break;
            }
            w = self.parent[w];
        }
        let mut below = 0;
        for k in (1..self.path.len()).rev() {
            let (w, before) = (self.path[k], self.path[k - 1]);
            below += self.size[w] - self.size[before];
            self.size[w] = below;
        }
        self.size[u_in] = moved;
        // Reverse the path u_in … out: each node takes the arc (and flow) of its old child.
        let (mut arc, mut flow, mut up, mut parent) = (e, delta, u_in == s, v_in);
        for k in 0..self.path.len() {
            let w = self.path[k];
            let (old_arc, old_flow, old_up) = (self.pred[w], self.flow[w], self.up[w]);
            self.detach(w);
            self.parent[w] = parent;
            self.pred[w] = arc;
            self.flow[w] = flow;
            self.up[w] = up;
            self.attach(w, parent);
            (arc, flow, up, parent) = (old_arc, old_flow, !old_up, w);
        }
        // Potentials: only differences matter, so shift the smaller side, the re-hung
        // subtree by `shift` or the rest of the tree by `−shift`.
        let (start, skip, shift) = if 2 * moved <= self.size[self.root] {
            (u_in, NONE, shift)
        } else {
            (self.root, u_in, -shift)
        };
        self.stack.push(start);
        while let Some(u) = self.stack.pop() {
            self.pi[u] += shift;
            let mut c = self.first_child[u];
            while c != NONE {
                if c != skip {
                    self.stack.push(c);
                }
                c = self.next_sibling[c];
            }
        }
        Ok(())
    }

    /// Recomputes every potential from the tree (`π_root = 0`, tree arcs tight).
    fn refresh(&mut self) {
        self.stack.push(self.root);
        while let Some(u) = self.stack.pop() {
            let mut c = self.first_child[u];
            while c != NONE {
                let cost = self.cost(self.pred[c]);
                self.pi[c] = if self.up[c] {
                    self.pi[u] - cost
                } else {
                    self.pi[u] + cost
                };
                self.stack.push(c);
                c = self.next_sibling[c];
            }
        }
    }

    fn detach(&mut self, u: usize) {
        let (prev, next) = (self.prev_sibling[u], self.next_sibling[u]);
        if prev != NONE {
            self.next_sibling[prev] = next;
        } else {
            self.first_child[self.parent[u]] = next;
        }
        if next != NONE {
            self.prev_sibling[next] = prev;
        }
    }

    fn attach(&mut self, u: usize, parent: usize) {
        let first = self.first_child[parent];
        self.next_sibling[u] = first;
        self.prev_sibling[u] = NONE;
        if first != NONE {
            self.prev_sibling[first] = u;
        }
        self.first_child[parent] = u;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::rng::splitmix64;
    use crate::core::transport::{emd, CostMatrix};
    use nalgebra::DMatrix;

    fn noise(k: u64) -> f64 {
        (splitmix64(k) >> 11) as f64 / (1_u64 << 53) as f64 - 0.5
    }

    /// `count` unit vectors within about `spread` of `centre`, moved off it only along the
    /// coordinates from the third on, one after the other.
    fn near(centre: &[f64], spread: f64, count: usize, seed: u64) -> Vec<f64> {
        let d = centre.len();
        (0..count)
            .flat_map(|i| {
                let mut p: Vec<f64> = (0..d)
                    .map(|k| {
                        let moved = if k >= 2 { spread } else { 0.0 };
                        centre[k] + moved * noise(seed << 32 | (i * d + k) as u64)
                    })
                    .collect();
                let norm = p.iter().map(|x| x * x).sum::<f64>().sqrt();
                p.iter_mut().for_each(|x| *x /= norm);
                p
            })
            .collect()
    }

    #[test]
    fn costs_tied_below_the_f32_rounding_are_repaired_to_the_exact_optimum() {
        // Sources near e1, targets near a point 2 rad away, both moved by about 1e-4 out of
        // the plane of the two: every cost is 2 + O(1e-8), below the f32 rounding (2.4e-7
        // at 2), so the rounded costs tie every plan, while the exact ones differ at second
        // order, `x·y` of the moves (not as `u_i + v_j`, which would tie every plan too).
        let (d, n, m) = (4, 30, 40);
        let a = near(&[1.0, 0.0, 0.0, 0.0], 1e-4, n, 1);
        let b = near(&[2.0_f64.cos(), 2.0_f64.sin(), 0.0, 0.0], 1e-4, m, 2);
        // Uniform weights: S = lcm(30, 40) = 120.
        let mut simplex = Simplex::new(d, &a, &[4; 30], &b, &[3; 40], 120);
        let value = simplex.solve(1_000_000, &mut |_| {}).unwrap();
        let rounded: std::collections::BTreeSet<u32> =
            simplex.c32.iter().map(|c| c.to_bits()).collect();
        assert!(rounded.len() <= 2, "{} distinct f32 costs", rounded.len());
        let cost = CostMatrix::geodesic(
            &DMatrix::from_column_slice(d, n, &a),
            &DMatrix::from_column_slice(d, m, &b),
        );
        let dense = emd(&cost, &[1.0 / n as f64; 30], &[1.0 / m as f64; 40]).unwrap();
        assert!((value - dense).abs() < 1e-13, "{value} vs {dense}");
        assert!(simplex.repairs > 0, "the f32 optimum was already exact");
    }
}
