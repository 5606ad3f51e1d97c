//! Pricing for the network simplex of whole beliefs (`transport/simplex.rs`): an `f32` copy
//! of the geodesic costs, and the kernel that finds the most negative reduced cost
//! `r_ij = c_ij + π_i − π_j` along a run of arcs of one source row.
//!
//! # Why an `f32` copy
//!
//! Pricing is most of a solve: each pivot prices at least one block of `√(n·m)` arcs.
//! Computing each cost on the fly is a `d`-term dot product per arc; reading it from a dense
//! matrix is one load. In `f32` the matrix of 5000 × 5000 costs is 100 MB, half the `f64`
//! one, and the kernel below converts each entry to `f64` and adds the `f64` potentials, so
//! the only inexactness is the rounding of the cost itself:
//!
//! `|c32_ij − c_ij| ≤ ½ ulp_f32(π) + |c^matrix_ij − c_ij| ≤ 2⁻²³ + 1e-11 < 1.2e-7`,
//!
//! where `c_ij` is the angle computed on the fly (`cost::angle`) and `c^matrix_ij` the entry
//! of [`CostMatrix::geodesic`] (the same formulas on a dot product summed in another order:
//! at most `2·d·2⁻⁵³` apart in the cosine, amplified by at most `1/sin θ ≤ 200` where the
//! arc cosine is used, so below 1e-11 for `d ≤ 10⁴`). [`SCREEN`] is a bound well above it, so
//! `c32_ij − SCREEN < c_ij < c32_ij + SCREEN` for every arc: the simplex uses it to skip, in
//! its exact phase, every arc whose reduced cost cannot be below a threshold.

use multiversion::multiversion;
use nalgebra::DMatrix;

use super::cost::CostMatrix;

/// A bound on `|c32_ij − c_ij|` (see the module documentation), with a wide margin.
pub(super) const SCREEN: f64 = 1e-6;

/// Most bytes of one block of `f64` costs while the `f32` ones are built.
const BLOCK_BYTES: usize = 1 << 24;

/// Source rows per block of `f64` costs for `m` targets: up to 256, at most
/// [`BLOCK_BYTES`] of them.
fn block_rows(m: usize) -> usize {
    (BLOCK_BYTES / m.max(1).saturating_mul(8)).clamp(1, 256)
}

/// Bytes [`f32_costs`] allocates for `n × m` costs in `d` dimensions: the result (`4·n·m`),
/// a block of `f64` costs and its dot products (twice [`block_rows`]`· m · 8`) and a copy of
/// the target points.
pub(super) fn f32_costs_memory(n: usize, m: usize, d: usize) -> u64 {
    let (n, m, d) = (n as u64, m as u64, d as u64);
    let block = (block_rows(m as usize) as u64)
        .saturating_mul(m)
        .saturating_mul(16);
    n.saturating_mul(m)
        .saturating_mul(4)
        .saturating_add(block)
        .saturating_add(m.saturating_mul(d).saturating_mul(8))
}

/// The `n × m` geodesic costs between the points `a` (`n·d`, one point after the other) and
/// `b` (`m·d`), row-major, rounded to `f32`; built a block of rows at a time with
/// [`CostMatrix::geodesic`], so the `f64` matrix never exists whole.
pub(super) fn f32_costs(d: usize, a: &[f64], b: &[f64]) -> Vec<f32> {
    let (n, m) = (a.len() / d.max(1), b.len() / d.max(1));
    let mut out = Vec::with_capacity(n * m);
    let targets = DMatrix::from_column_slice(d, m, b);
    let step = block_rows(m);
    for start in (0..n).step_by(step) {
        let rows = step.min(n - start);
        let sources = DMatrix::from_column_slice(d, rows, &a[start * d..(start + rows) * d]);
        let block = CostMatrix::geodesic(&sources, &targets);
        out.extend(block.as_slice().iter().map(|&c| c as f32));
    }
    out
}

/// Lanes of the pricing kernel: eight `f64` reduced costs at a time (one AVX-512 register,
/// two AVX2 ones). The lane count, not the instruction set, fixes the result.
const LANES: usize = 8;

/// The least reduced cost `(c[k] + π_i) − π_j[k]` over the run (`c` the `f32` costs, `pj`
/// the target potentials) and the first `k` attaining it, if it is below `threshold`.
///
/// A branch-free pass finds the least value (eight lanes, each its own minimum, merged at
/// the end: the minimum of a set does not depend on the order), and only a run that holds
/// one below `threshold`, a few per block, is scanned again for its first position, with the
/// same operations, so the same bits.
#[multiversion(targets("x86_64+avx512f", "x86_64+avx2", "x86_64+avx"))]
pub(super) fn run_below(c: &[f32], pj: &[f64], pi_i: f64, threshold: f64) -> Option<(f64, usize)> {
    let len = c.len().min(pj.len());
    let (c, pj) = (&c[..len], &pj[..len]);
    let reduced = |k: usize| (c[k] as f64 + pi_i) - pj[k];
    let mut lanes = [f64::INFINITY; LANES];
    let body = len - len % LANES;
    for (cs, ps) in c[..body]
        .chunks_exact(LANES)
        .zip(pj[..body].chunks_exact(LANES))
    {
        for k in 0..LANES {
            let r = (cs[k] as f64 + pi_i) - ps[k];
            lanes[k] = if r < lanes[k] { r } else { lanes[k] };
        }
    }
    let min = (body..len).fold(lanes.into_iter().fold(f64::INFINITY, f64::min), |m, k| {
        m.min(reduced(k))
    });
    if min < threshold {
        (0..len).find(|&k| reduced(k) == min).map(|k| (min, k))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::transport::cost::angle;

    /// Unit vectors at angles `θ` from `e_1` in the plane of `e_1, e_2`, in `d` dimensions.
    fn at_angles(d: usize, angles: &[f64]) -> Vec<f64> {
        angles
            .iter()
            .flat_map(|&t| {
                let mut p = vec![0.0; d];
                p[0] = t.cos();
                p[1] = t.sin();
                p
            })
            .collect()
    }

    #[test]
    fn the_f32_costs_are_within_the_screen_of_the_exact_angles() {
        let d = 5;
        // Near 0, near π, at the switch between the formulas (about 5e-3 rad) and between.
        let thetas: Vec<f64> = [
            0.0,
            1e-9,
            4.9e-3,
            5.1e-3,
            0.3,
            1.0,
            2.0,
            3.1,
            std::f64::consts::PI - 5e-3,
        ]
        .into_iter()
        .chain((0..40).map(|k| k as f64 * 0.0785))
        .collect();
        let a = at_angles(d, &thetas);
        let b = at_angles(d, &[0.0, 0.7, std::f64::consts::PI]);
        let c32 = f32_costs(d, &a, &b);
        assert_eq!(c32.len(), thetas.len() * 3);
        for i in 0..thetas.len() {
            for j in 0..3 {
                let exact = angle(&a[i * d..(i + 1) * d], &b[j * d..(j + 1) * d]);
                let gap = (c32[i * 3 + j] as f64 - exact).abs();
                assert!(gap < 1.2e-7, "({i}, {j}): {gap}");
            }
        }
    }

    #[test]
    fn the_run_minimum_is_the_first_least_reduced_cost_below_the_threshold() {
        // Ties on both sides of a lane boundary and in the tail: the first one wins.
        for len in [0, 3, 8, 29, 64] {
            let c: Vec<f32> = (0..len).map(|k| ((k * 7) % 5) as f32).collect();
            let pj: Vec<f64> = (0..len)
                .map(|k| if k % 9 == 4 { 3.0 } else { 0.0 })
                .collect();
            let plain = (0..len)
                .map(|k| (c[k] as f64 + 0.5) - pj[k])
                .enumerate()
                .fold(None, |best: Option<(f64, usize)>, (k, r)| match best {
                    Some((m, _)) if m <= r => best,
                    _ => Some((r, k)),
                });
            assert_eq!(run_below(&c, &pj, 0.5, f64::INFINITY), plain, "{len}");
            let below = plain.filter(|&(m, _)| m < -1.0);
            assert_eq!(run_below(&c, &pj, 0.5, -1.0), below, "{len}");
        }
        assert_eq!(
            run_below(&[1.0; 3], &[0.0, 2.0, 2.0], 0.0, 0.0),
            Some((-1.0, 1))
        );
        assert_eq!(run_below(&[1.0; 3], &[0.0, 2.0, 2.0], 0.0, -1.0), None);
    }
}
