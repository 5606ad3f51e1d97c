//! Standard normal draws in blocks, for the Metropolis proposals of resample–move
//! ([`super::metropolis`]): a sweep needs `d × N` of them at once (100 000 at the paper's
//! d = 20, N = 5000), so they are drawn from one bulk fill of the generator and converted in
//! one vectorised pass instead of one call into the generator per draw.
//!
//! # The ziggurat (Marsaglia & Tsang 2000)
//!
//! The half-density `f(x) = exp(−x²/2)` on `x ≥ 0` is covered by 256 layers of equal area
//! `v`: layer `i ≥ 1` is the rectangle `[0, x_i] × [f(x_i), f(x_{i+1})]`, and layer 0 the
//! base strip `[0, r] × [0, f(r)]` plus the tail beyond `r`, drawn as a rectangle of width
//! `x_0 = v/f(r)`. The edges follow from `x_1 = r` and
//! `x_{i+1} = f⁻¹(v/x_i + f(x_i))`, with `x_256 = 0` (the top layer ends at the mode). With
//! `r = 3.6541528853610088` and `v = 0.00492867323399` (the constants of `rand_distr`'s
//! 256-layer table) the top layer's area `x_255 (1 − f(x_255))` is `v` again.
//!
//! One draw: a layer `i` and a signed position `u ∈ (−1, 1)` give the candidate `x = u x_i`.
//! If `|x| < x_{i+1}` it lies under the curve (98.5 % of draws); otherwise layer 0 draws from
//! the tail (`r + ξ`, `ξ` by Marsaglia's exponential rejection) and the other layers accept
//! `x` if a uniform height in `[f(x_i), f(x_{i+1})]` falls below `f(x)`, and draw again if
//! not. Every draw is therefore an exact `N(0, 1)` variate at the resolution of `u`.
//!
//! # Bits per draw
//!
//! The fast path takes one 32-bit word: 8 bits choose the layer and 24 the position, `u` on
//! the symmetric grid of odd multiples of `2^-24` (so `x` and `−x` are equally likely,
//! exactly). That resolves `x` to `x_i 2^-23 ≤ 4.7·10⁻⁷`; a proposal only needs to be
//! symmetric for Metropolis to be exact, and a `10⁻⁷` grid on its Gaussian step is far below
//! anything the belief resolves (`N = 5000` particles resolve `1/√N ≈ 10⁻²`). Half the words
//! of a 64-bit draw halve the generator's work, which is most of the cost. The rare slow
//! paths draw their further randomness from the generator after the block, in order, so the
//! result is a deterministic function of the generator's state.

use std::sync::LazyLock;

use multiversion::multiversion;
use rand::{Rng, RngExt};

const LAYERS: usize = 256;
/// The right edge of the base strip, where the tail begins.
const TAIL: f64 = 3.654_152_885_361_009;
/// The area of each layer.
const AREA: f64 = 0.004_928_673_233_99;

/// The layer edges `x_i` and the density at them, `f(x_i)`, for `i = 0..=256`.
struct Ziggurat {
    x: [f64; LAYERS + 1],
    f: [f64; LAYERS + 1],
}

fn density(x: f64) -> f64 {
    (-0.5 * x * x).exp()
}

static TABLE: LazyLock<Ziggurat> = LazyLock::new(|| {
    let mut x = [0.0; LAYERS + 1];
    x[0] = AREA / density(TAIL);
    x[1] = TAIL;
    for i in 2..LAYERS {
        x[i] = (-2.0 * (AREA / x[i - 1] + density(x[i - 1])).ln()).sqrt();
    }
    x[LAYERS] = 0.0;
    let f = x.map(density);
    Ziggurat { x, f }
});

/// The candidate `u x_i` of one 32-bit word and its layer `i`.
#[inline(always)]
fn candidate(x: &[f64; LAYERS + 1], word: u32) -> (f64, usize) {
    let layer = (word & 0xff) as usize;
    // Bits 8..32 as k, then (2k + 1)·2^-24 − 1: a symmetric grid in (−1, 1).
    let u = f64::from((word >> 7) | 1) * (1.0 / (1u64 << 24) as f64) - 1.0;
    (u * x[layer], layer)
}

/// Fills `out` with independent standard normal draws (the module's ziggurat): one bulk fill
/// of 32-bit words, a vectorised pass that keeps every candidate on the fast path and marks
/// the others, then the marked ones resolved in order with further draws.
pub fn fill_standard_normal<R: Rng + ?Sized>(rng: &mut R, words: &mut Vec<u32>, out: &mut [f64]) {
    words.resize(out.len(), 0);
    rng.fill(&mut words[..]);
    let table = &*TABLE;
    fast_path(&table.x, words, out);
    let mut from = 0;
    while let Some(j) = next_nan(&out[from..]) {
        let at = from + j;
        out[at] = slow_path(table, rng, words[at]);
        from = at + 1;
    }
}

/// The position of the first NaN in `values`. One draw in 70 leaves the fast path, so the
/// search looks inside a chunk of 8 only if the chunk holds one (one vectorised test).
#[multiversion(targets("x86_64+avx512f+avx512dq+avx512vl", "x86_64+avx2+fma"))]
fn next_nan(values: &[f64]) -> Option<usize> {
    let mut base = 0;
    for chunk in values.chunks(8) {
        if chunk.iter().fold(false, |any, v| any | v.is_nan()) {
            return chunk.iter().position(|v| v.is_nan()).map(|j| base + j);
        }
        base += chunk.len();
    }
    None
}

/// `out[j]` = the candidate of `words[j]` where it lies inside its layer's inner rectangle,
/// NaN where it does not. Branch-free, so it vectorises (gathers on AVX-512).
#[multiversion(targets("x86_64+avx512f+avx512dq+avx512vl", "x86_64+avx2+fma"))]
fn fast_path(x: &[f64; LAYERS + 1], words: &[u32], out: &mut [f64]) {
    for (value, &word) in out.iter_mut().zip(words) {
        let (c, layer) = candidate(x, word);
        *value = if c.abs() < x[layer + 1] { c } else { f64::NAN };
    }
}

/// The ziggurat's slow path for a word whose candidate left the inner rectangle.
fn slow_path<R: Rng + ?Sized>(table: &Ziggurat, rng: &mut R, first: u32) -> f64 {
    let mut word = first;
    loop {
        let (c, layer) = candidate(&table.x, word);
        if c.abs() < table.x[layer + 1] {
            return c;
        }
        if layer == 0 {
            return tail(rng, c < 0.0);
        }
        let (low, high) = (table.f[layer], table.f[layer + 1]);
        if low + (high - low) * rng.random::<f64>() < density(c) {
            return c;
        }
        word = rng.next_u32();
    }
}

/// A draw from the normal's tail beyond `TAIL` (Marsaglia 1964): `ξ = −ln(U₁)/r`,
/// `η = −ln(U₂)`, accepted when `2η ≥ ξ²`; the draw is `r + ξ`, negated for the left tail.
fn tail<R: Rng + ?Sized>(rng: &mut R, negative: bool) -> f64 {
    loop {
        let xi = -open_unit(rng).ln() / TAIL;
        let eta = -open_unit(rng).ln();
        if 2.0 * eta >= xi * xi {
            let x = TAIL + xi;
            return if negative { -x } else { x };
        }
    }
}

/// A uniform draw in the open interval `(0, 1)`: `(k + ½)·2^-52` for 52 random bits `k`.
fn open_unit<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    ((rng.next_u64() >> 12) as f64 + 0.5) * (1.0 / (1u64 << 52) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::rng::rng_from_seed;

    /// `Φ(x)` by Simpson's rule on `[−12, x]` (20 000 steps: accurate to about `10⁻¹⁴`).
    fn normal_cdf(x: f64) -> f64 {
        let steps = 20_000;
        let (a, b) = (-12.0_f64, x);
        if b <= a {
            return 0.0;
        }
        let h = (b - a) / steps as f64;
        let mut sum = density(a) + density(b);
        for k in 1..steps {
            let t = a + k as f64 * h;
            sum += if k % 2 == 1 { 4.0 } else { 2.0 } * density(t);
        }
        sum * h / 3.0 / (2.0 * std::f64::consts::PI).sqrt()
    }

    #[test]
    fn the_layers_have_equal_area_and_close_at_the_mode() {
        let t = &*TABLE;
        // The top layer, from x_255 to the mode, has the same area as every other layer.
        let top = t.x[LAYERS - 1] * (1.0 - t.f[LAYERS - 1]);
        assert!((top - AREA).abs() < 1e-9 * AREA, "top layer area {top}");
        for i in 1..LAYERS - 1 {
            let area = t.x[i] * (t.f[i + 1] - t.f[i]);
            assert!((area - AREA).abs() < 1e-12, "layer {i}: {area}");
            assert!(t.x[i + 1] < t.x[i]);
        }
        // The base strip plus the tail is one layer's area too.
        let tail = (1.0 - normal_cdf(TAIL)) * (2.0 * std::f64::consts::PI).sqrt();
        assert!((TAIL * density(TAIL) + tail - AREA).abs() < 1e-9);
    }

    /// A million draws match `N(0, 1)`: the Kolmogorov–Smirnov distance against `Φ` is
    /// below its 1 % critical value (`1.63/√n`), the moments are within 5 standard errors,
    /// and the tails beyond 3 and 4 carry their mass.
    #[test]
    fn the_draws_are_standard_normal() {
        let n = 1_000_000;
        let mut rng = rng_from_seed(11);
        let mut words = Vec::new();
        let mut draws = vec![0.0; n];
        for chunk in draws.chunks_mut(100_000) {
            fill_standard_normal(&mut rng, &mut words, chunk);
        }
        let nf = n as f64;
        let mean = draws.iter().sum::<f64>() / nf;
        let var = draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / nf;
        let kurt = draws.iter().map(|x| (x - mean).powi(4)).sum::<f64>() / nf / (var * var);
        assert!(mean.abs() < 5.0 / nf.sqrt(), "mean {mean}");
        assert!(
            (var - 1.0).abs() < 5.0 * (2.0 / nf).sqrt(),
            "variance {var}"
        );
        assert!(
            (kurt - 3.0).abs() < 5.0 * (24.0 / nf).sqrt(),
            "kurtosis {kurt}"
        );
        for (edge, mass) in [
            (3.0, 2.0 * (1.0 - normal_cdf(3.0))),
            (4.0, 2.0 * (1.0 - normal_cdf(4.0))),
        ] {
            let share = draws.iter().filter(|x| x.abs() > edge).count() as f64 / nf;
            let se = (mass * (1.0 - mass) / nf).sqrt();
            assert!(
                (share - mass).abs() < 5.0 * se,
                "beyond {edge}: {share} vs {mass}"
            );
        }
        draws.sort_by(f64::total_cmp);
        let mut ks: f64 = 0.0;
        for k in (0..n).step_by(997) {
            let cdf = normal_cdf(draws[k]);
            ks = ks
                .max((cdf - k as f64 / nf).abs())
                .max((cdf - (k + 1) as f64 / nf).abs());
        }
        assert!(ks < 1.63 / nf.sqrt(), "Kolmogorov–Smirnov distance {ks}");
    }

    #[test]
    fn draws_are_a_function_of_the_generator_state() {
        let mut words = Vec::new();
        let (mut a, mut b) = (vec![0.0; 3000], vec![0.0; 3000]);
        fill_standard_normal(&mut rng_from_seed(4), &mut words, &mut a);
        fill_standard_normal(&mut rng_from_seed(4), &mut words, &mut b);
        assert_eq!(a, b);
        assert!(a.iter().all(|x| x.is_finite()));
        // Some draws took the slow path (1.5 % of them): they were resolved, not left NaN.
        let mut c = vec![0.0; 3000];
        fill_standard_normal(&mut rng_from_seed(5), &mut words, &mut c);
        assert_ne!(a, c);
    }
}
