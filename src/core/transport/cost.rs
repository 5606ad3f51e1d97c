//! The ground cost: a dense cost matrix ([`CostMatrix`]), and the geodesic cost between
//! points on the sphere ([`CostMatrix::geodesic`]), `c_ij` = the angle between the unit
//! vectors `a_i` and `b_j`, in `[0, π]`. The angle is a metric, so the EMD under it is the
//! Wasserstein-1 distance on the sphere.
//!
//! The angle is the arc cosine of the dot product, evaluated with fdlibm's rational
//! approximation of `asin` in branch-free loops that vectorise, except within about 5e-3 rad
//! of 0 or π, where `acos` amplifies the rounding error of the dot product and the angle is
//! recomputed from the chord.
//!
//! # Complexity
//!
//! Building a geodesic cost matrix costs one `n×d` by `d×m` matrix product and one
//! (vectorised) arc cosine per entry, plus an `O(d)` recomputation for the pairs within about
//! 5e-3 rad of 0 or π.

use std::f64::consts::{FRAC_PI_2, PI};

use multiversion::multiversion;
use nalgebra::DMatrix;

/// Dot products beyond this in absolute value (angles within about 5e-3 rad of 0 or π) are
/// recomputed from the two vectors instead of taking the arc cosine: there `acos` amplifies
/// the rounding error of the dot product (≈ 1e-16·√d) by `1/sin θ`; at the threshold the
/// error is still below about 1e-12 rad.
const NEAR_COS: f64 = 0.999_987_5;

/// Dot products tested at once for [`NEAR_COS`] in [`angles`].
const NEAR_BLOCK: usize = 16;

/// Dot products tested at once for the outer formula (`|x| > 1/2`) in [`angles`].
const OUTER_BLOCK: usize = 8;

/// Dense row-major cost matrix, rows = source points, cols = target points.
///
/// The matrix is immutable once built, and remembers the first entry that is negative or not
/// finite (reported by [`TransportSolver::emd`](super::TransportSolver::emd) as
/// [`TransportError::InvalidCost`](super::TransportError::InvalidCost)), so a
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
    /// [`TransportSolver::emd`](super::TransportSolver::emd) rejects.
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
        angles(&mut data, m, d, a.as_slice(), b.as_slice());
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

    /// The matrix of the rows `rows` (in that order, repeats allowed): row `k` of the result
    /// is row `rows[k]` of this one, bit for bit.
    ///
    /// # Panics
    ///
    /// If a row index is out of range.
    pub fn select_rows(&self, rows: &[usize]) -> Self {
        let mut data = Vec::with_capacity(rows.len() * self.cols);
        for &r in rows {
            assert!(r < self.rows, "cost row {r} out of range");
            data.extend_from_slice(&self.data[r * self.cols..(r + 1) * self.cols]);
        }
        Self::from_vec(rows.len(), self.cols, data)
    }

    /// The transposed matrix (targets become sources), e.g. for `emd(B, A)`.
    pub fn transpose(&self) -> Self {
        Self::from_fn(self.cols, self.rows, |i, j| self.data[j * self.cols + i])
    }

    /// The first entry that is negative or not finite, as `(row, col, value)`.
    pub(super) fn first_invalid(&self) -> Option<(usize, usize, f64)> {
        self.first_invalid
    }
}

/// Turns the row-major `n × m` dot products in `data` into angles, in place (see
/// [`CostMatrix::geodesic`]); `a_flat` and `b_flat` hold the points, `d` coordinates each.
/// Compiled for several instruction sets (AVX-512 or AVX2 where the processor has it,
/// chosen at run time): the operations are the same IEEE ones in the same order (no fused
/// multiply-adds are formed), so the same bits, only more of them at once.
#[multiversion(targets("x86_64+avx512f+avx512dq+avx512vl", "x86_64+avx2", "x86_64+avx"))]
fn angles(data: &mut [f64], m: usize, d: usize, a_flat: &[f64], b_flat: &[f64]) {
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
            // The few outer entries patched a block at a time: a branch-free test per
            // block, the outer formula only in blocks that hold one (a patch over the
            // whole row, vectorised with blends, computed it for every entry).
            for (thetas, gs) in row
                .chunks_mut(OUTER_BLOCK)
                .zip(dots_row.chunks(OUTER_BLOCK))
            {
                if !gs.iter().fold(false, |any, g| any | (g.abs() > 0.5)) {
                    continue;
                }
                for (theta, &g) in thetas.iter_mut().zip(gs) {
                    if g.abs() > 0.5 {
                        *theta = acos_outer(g);
                    }
                }
            }
        } else {
            for (theta, &g) in row.iter_mut().zip(&dots_row) {
                *theta = acos(g);
            }
        }
        // The pairs within about 5e-3 rad of 0 or π, found a block at a time by one
        // branch-free test (it vectorises; they are few), recomputed from the chord.
        let x = &a_flat[i * d..(i + 1) * d];
        for (k, (thetas, gs)) in row
            .chunks_mut(NEAR_BLOCK)
            .zip(dots_row.chunks(NEAR_BLOCK))
            .enumerate()
        {
            if !gs.iter().fold(false, |any, g| any | (g.abs() > NEAR_COS)) {
                continue;
            }
            for (l, (theta, &g)) in thetas.iter_mut().zip(gs).enumerate() {
                let y = || {
                    let j = k * NEAR_BLOCK + l;
                    &b_flat[j * d..(j + 1) * d]
                };
                if g > NEAR_COS {
                    *theta = stable_angle_near_zero(x, y());
                } else if g < -NEAR_COS {
                    *theta = stable_angle_near_pi(x, y());
                }
            }
        }
    }
}

/// The geodesic cost of one pair, computed on the fly: the angle between the unit vectors
/// `x` and `y` by the same formulas as [`CostMatrix::geodesic`] (the arc cosine of the dot
/// product, or the chord within about 5e-3 rad of 0 or π), so exactly `0.0` for identical
/// vectors and within about 1e-15 of the matrix entry otherwise (the dot product may be
/// summed in another order).
#[inline]
pub(super) fn angle(x: &[f64], y: &[f64]) -> f64 {
    let g = x.iter().zip(y).fold(0.0_f64, |s, (p, q)| s + p * q);
    if g > NEAR_COS {
        stable_angle_near_zero(x, y)
    } else if g < -NEAR_COS {
        stable_angle_near_pi(x, y)
    } else {
        acos(g)
    }
}

/// `asin(s) = s + s·R(s²)` for `0 ≤ s ≤ 1/2`, with fdlibm's rational approximation `R`
/// (error below 1 ulp there). The constants are written as fdlibm publishes them.
#[allow(clippy::excessive_precision)]
#[inline]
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
#[inline]
fn acos_central(x: f64) -> f64 {
    FRAC_PI_2 - asin_small(x)
}

/// `acos(x) = 2·asin(√((1 − |x|)/2))` for `1/2 < |x| ≤ 1`, reflected for negative `x`.
#[inline]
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
#[inline]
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
#[cfg(test)]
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

/// [`stable_angle`] for a pair whose dot product exceeds [`NEAR_COS`]: there
/// `|x − y|² ≈ 2 − 2·x·y < 3e-5` and `|x + y|² ≈ 2 + 2·x·y > 3.9`, so the comparison
/// always takes the chord `|x − y|`, and only that sum is formed (the same operations in the
/// same order, so the same bits).
#[inline]
fn stable_angle_near_zero(x: &[f64], y: &[f64]) -> f64 {
    let minus = x
        .iter()
        .zip(y)
        .fold(0.0_f64, |s, (p, q)| s + (p - q) * (p - q));
    2.0 * asin_small(0.5 * minus.sqrt())
}

/// [`stable_angle`] for a pair whose dot product is below `−`[`NEAR_COS`] (near π): only
/// the chord `|x + y|` is formed.
#[inline]
fn stable_angle_near_pi(x: &[f64], y: &[f64]) -> f64 {
    let plus = x
        .iter()
        .zip(y)
        .fold(0.0_f64, |s, (p, q)| s + (p + q) * (p + q));
    PI - 2.0 * asin_small(0.5 * plus.sqrt())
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

    /// The vectorised passes of [`angles`] (the central formula and its blocked outer
    /// patch, the fused formula, the chord near 0 and π) give, bit for bit, the formula of
    /// each entry applied to the same dot products one at a time, for spread-out points
    /// (mostly central) and clustered ones (mostly outer, some near 0 and π).
    #[test]
    fn the_vectorised_angles_are_the_entrywise_formulas_bit_for_bit() {
        let mut state = 7_u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1_u64 << 53) as f64 - 0.5
        };
        for (d, n, m, spread) in [(20, 37, 203, 1.0), (5, 41, 77, 0.05), (3, 9, 130, 0.3)] {
            let mut points = |count: usize| {
                let mut p = DMatrix::from_fn(d, count, |i, _| if i == 0 { 1.0 } else { 0.0 });
                for mut c in p.column_iter_mut() {
                    for x in c.iter_mut() {
                        *x += spread * next();
                    }
                    let sign = if next() < -0.3 { -1.0 } else { 1.0 };
                    c *= sign / c.norm();
                }
                p
            };
            let (a, b) = (points(n), points(m));
            let b = DMatrix::from_fn(d, m + 1, |i, j| {
                if j < m {
                    b[(i, j)]
                } else {
                    a[(i, 0)] // a point of `a` itself: angle exactly 0
                }
            });
            let cost = CostMatrix::geodesic(&a, &b);
            let dots = b.transpose() * &a;
            for i in 0..n {
                let x: Vec<f64> = a.column(i).iter().copied().collect();
                for j in 0..=m {
                    let y: Vec<f64> = b.column(j).iter().copied().collect();
                    let g = dots[(j, i)];
                    let expected = if g > NEAR_COS {
                        stable_angle_near_zero(&x, &y)
                    } else if g < -NEAR_COS {
                        stable_angle_near_pi(&x, &y)
                    } else if g.abs() > 0.5 {
                        acos_outer(g)
                    } else {
                        acos_central(g)
                    };
                    assert_eq!(
                        cost.get(i, j).to_bits(),
                        expected.to_bits(),
                        "d {d}: entry ({i}, {j}), dot {g}"
                    );
                }
            }
            assert_eq!(cost.get(0, m), 0.0);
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
    fn the_one_sided_stable_angles_are_the_stable_angle_bit_for_bit() {
        let x = [0.6, -0.8, 0.0];
        for theta in [0.0_f64, 1e-12, 1e-7, 1e-4, 4e-3] {
            let (c, s) = (theta.cos(), theta.sin());
            let near = [0.6 * c + 0.8 * s, -0.8 * c + 0.6 * s, 0.0];
            assert_eq!(
                stable_angle_near_zero(&x, &near).to_bits(),
                stable_angle(&x, &near).to_bits()
            );
            let opposite = near.map(|v: f64| -v);
            assert_eq!(
                stable_angle_near_pi(&x, &opposite).to_bits(),
                stable_angle(&x, &opposite).to_bits()
            );
        }
    }
}
