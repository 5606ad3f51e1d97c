//! Integer supplies from weights.
//!
//! The network solver works on integer supplies and demands that sum to the same total `S` on
//! both sides, so flows are exact integers and every augmentation moves at least one unit:
//! the algorithm terminates.
//!
//! A side whose positive weights are all equal (to 1e-12 relative) is treated as exactly
//! uniform. Both uniform with `p` and `q` points: `S = lcm(p, q)` and the supplies are `S/p`
//! and `S/q`, exact. Otherwise `S ≈ 2^40` (a multiple of the count of the uniform side if
//! there is one, so that side stays exact) and non-uniform weights are rounded to `w_i·S` with
//! a largest-remainder correction, so both sides sum to exactly `S`; the relative error per
//! weight is about `1e-12`, so the EMD is within about `π·1e-12` of the unscaled optimum.

/// Relative spread below which the positive weights of a side are treated as exactly equal.
const UNIFORM_TOLERANCE: f64 = 1e-12;

/// Total integer mass used when a side is not uniform.
const SCALE: u64 = 1 << 40;

/// The integer supplies of one side, summing to `total`: `total / k` each for a uniform side
/// of `k` positive weights (`total` is a multiple of `k`, see [`integer_total`]), otherwise
/// the weights at `active` (of sum `sum`) scaled by [`scale_weights`].
pub(super) fn integer_supplies(
    active: &[usize],
    w: &[f64],
    sum: f64,
    uniform: bool,
    total: u64,
    out: &mut [i64],
) {
    if uniform {
        out.fill((total / active.len() as u64) as i64);
    } else {
        scale_weights(active, w, sum, total, out);
    }
}

/// Whether the weights at `active` (all positive) are equal to within [`UNIFORM_TOLERANCE`].
pub(super) fn is_uniform(active: &[usize], w: &[f64]) -> bool {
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
pub(super) fn integer_total(source_uniform: Option<usize>, target_uniform: Option<usize>) -> u64 {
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
pub(super) fn scale_weights(active: &[usize], w: &[f64], sum: f64, total: u64, out: &mut [i64]) {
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

#[cfg(test)]
mod tests {
    use super::*;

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
