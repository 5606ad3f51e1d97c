//! The network simplex for the full weighted beliefs, with costs computed on the fly.
//!
//! Exact transport between two beliefs of thousands of weighted particles: the primal network
//! simplex of Bonneel et al. (2011, the algorithm POT's `ot.emd` wraps, after LEMON's
//! `NetworkSimplex`) with *block pivoting*, on the complete bipartite network of the `n`
//! sources and `m` targets, without a cost matrix: the geodesic cost `c_ij` (the angle
//! between the unit vectors `a_i` and `b_j`, `cost::angle`) is recomputed whenever an arc
//! is priced, so memory is `O((n + m)·d)` instead of the `8·n·m` bytes of a dense matrix.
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
//!   cut-off subtree shifted by `∓r_ij`.
//! - The potentials are recomputed from the tree every [`REFRESH`] pivots and before the
//!   final check, so rounding does not accumulate. When a full pass over all `n·m` arcs finds
//!   no `r_ij < −ε` (ε = [`TOLERANCE`]), the plan is optimal to within `ε` per unit of mass:
//!   for any feasible plan `f*`, `Σ f*c = Σ f*r + Σ_j b_j π_j − Σ_i a_i π_i ≥ −ε + Σ f c`.
//!   A plan still using an artificial arc then, or a pivot count over the limit, is
//!   [`TransportError::NotConverged`], never a value.
//!
//! The value is `Σ f_ij c_ij / S` over the tree arcs, from the integer flows and the costs.
//!
//! # Complexity
//!
//! Each pivot prices at least one block (`√(n·m)` angles, `O(d)` each), walks the cycle
//! (the tree depth) and re-hangs a subtree (its size). The number of pivots is not
//! polynomially bounded in theory; in practice it is a small multiple of `n + m`.

use super::cost::angle;
use super::error::TransportError;

const NONE: usize = usize::MAX;

/// Cost of the artificial arcs `root → j`: above the largest geodesic cost `π`.
const ARTIFICIAL_COST: f64 = 4.0;

/// Reduced costs above `−TOLERANCE` do not enter: the value is optimal to within this (per
/// unit of mass, in radians).
pub(super) const TOLERANCE: f64 = 1e-12;

/// Relative and absolute slack of the chord bound in the pricing, far above the rounding of
/// `2 − 2·x·y` (≈ 1e-15), so no arc that could enter is skipped.
const CHORD_MARGIN: f64 = 1e-9;

/// `x·y` with four independent sums (it vectorises); only used for the pricing bound.
#[inline]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let tail: f64 = xc
        .remainder()
        .iter()
        .zip(yc.remainder())
        .map(|(p, q)| p * q)
        .sum();
    for (p, q) in xc.zip(yc) {
        for k in 0..4 {
            acc[k] += p[k] * q[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// Pivots between two recomputations of the potentials from the tree.
const REFRESH: usize = 1000;

/// How far a solve has got, for progress reports.
#[derive(Debug, Clone, Copy, PartialEq)]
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
    depth: Vec<usize>,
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
            total,
            root,
            parent: vec![root; nodes],
            pred: (0..nodes).map(|u| n * m + u).collect(),
            up: (0..nodes).map(|u| u < n).collect(),
            flow: supply.iter().chain(demand).copied().chain([0]).collect(),
            depth: vec![1; nodes],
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
        s.depth[root] = 0;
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
                        None => break,
                    }
                }
            };
            pivots += 1;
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
        if e < nm {
            let (i, j, d) = (e / self.m, e % self.m, self.d);
            angle(&self.a[i * d..(i + 1) * d], &self.b[j * d..(j + 1) * d])
        } else if e - nm < self.n {
            0.0
        } else {
            ARTIFICIAL_COST
        }
    }

    /// Block search for the entering arc: the most negative reduced cost of the first block
    /// (from where the last search stopped) that has one below `−TOLERANCE`.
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
            let x = &self.a[i * d..(i + 1) * d];
            let pi_i = self.pi[i];
            let pi_t = &self.pi[n + j0..n + j0 + len];
            let points = self.b[j0 * d..(j0 + len) * d].chunks_exact(d);
            for (k, (y, &pj)) in points.zip(pi_t).enumerate() {
                // r < min needs c_ij < t; the chord bounds the angle below (|x − y| ≤ θ),
                // so the angle is only computed where |x − y|² = 2 − 2·x·y allows it.
                let t = pj - pi_i + min;
                if t <= 0.0 || 2.0 - 2.0 * dot(x, y) > t * t * (1.0 + CHORD_MARGIN) + CHORD_MARGIN {
                    continue;
                }
                let r = angle(x, y) + pi_i - pj;
                if r < min {
                    min = r;
                    best = e + k;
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
        let (mut x, mut y) = (s, t);
        while x != y {
            let (dx, dy) = (self.depth[x], self.depth[y]);
            if dx >= dy {
                x = self.parent[x];
            }
            if dy >= dx {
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
        // Reverse the path u_in … out: each node takes the arc (and flow) of its old child.
        let (mut arc, mut flow, mut up, mut parent) = (e, delta, u_in == s, v_in);
        let mut w = u_in;
        loop {
            let old_parent = self.parent[w];
            let (old_arc, old_flow, old_up) = (self.pred[w], self.flow[w], self.up[w]);
            self.detach(w);
            self.parent[w] = parent;
            self.pred[w] = arc;
            self.flow[w] = flow;
            self.up[w] = up;
            self.attach(w, parent);
            if w == out {
                break;
            }
            (arc, flow, up, parent) = (old_arc, old_flow, !old_up, w);
            w = old_parent;
        }
        // Depths and potentials of the re-hung subtree.
        self.stack.push(u_in);
        while let Some(u) = self.stack.pop() {
            self.depth[u] = self.depth[self.parent[u]] + 1;
            self.pi[u] += shift;
            let mut c = self.first_child[u];
            while c != NONE {
                self.stack.push(c);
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
