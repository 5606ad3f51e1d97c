//! Scores of what a teacher believes the learner believes, measured by a probe and set
//! against a belief (the learner's own, or the explicit model the learner keeps of that
//! teacher), with the learner's own metric.
//!
//! * **Weights** — the teacher's answer is a direction `ŵ` on the sphere. Its model error
//!   is the exact EMD between a point mass at `ŵ` and the belief (§5, eq. 7's metric). All
//!   of a point mass's mass goes to every particle, so the one feasible plan is optimal and
//!   the EMD is the belief's weighted mean geodesic distance from `ŵ`,
//!   `Σ_i w_i·arccos(ŵ·x_i) / Σ_i w_i`, over every particle: exact, in `O(N·d)`. Beside it,
//!   the angle between `ŵ` and the belief's mean direction `x̄/‖x̄‖` (eq. 1).
//! * **Ranking** — the teacher orders the features by how much the learner thinks each
//!   matters; scored by Kendall's `τ_b` against the ranking by `|x̄_i|`.
//! * **Prediction** — for a pair (A, B), which one the learner would choose now, with a
//!   confidence from 50 to 100 %. The learner's own probability of choosing A is the
//!   belief's mass on the side of the cut where `x·(A − B) > 0` (half the mass on it);
//!   a prediction is right when it names the side that holds more, and its Brier score is
//!   `(c − p)²`, `c` the stated confidence and `p` the learner's probability of the choice
//!   predicted.

use crate::core::belief::Belief;
use crate::core::sphere::geodesic;

/// The exact EMD between a point mass at the unit vector `w` and `belief` (module docs).
///
/// # Panics
///
/// If `w` is not of the belief's dimension.
pub fn point_mass_emd(w: &[f64], belief: &Belief) -> f64 {
    assert_eq!(
        w.len(),
        belief.dim(),
        "a direction of the belief's dimension"
    );
    let total: f64 = belief.weights().iter().sum();
    let spread: f64 = (0..belief.len())
        .map(|i| belief.weights()[i] * geodesic(w, belief.particle(i)))
        .sum();
    spread / total
}

/// The angle between the unit vector `w` and `belief`'s mean direction, in radians; `None`
/// when the mean is zero (a belief with no direction).
pub fn angle_to_mean(w: &[f64], belief: &Belief) -> Option<f64> {
    let mean = belief.mean();
    let norm = mean.norm();
    (norm > 0.0).then(|| geodesic(w, (mean / norm).as_slice()))
}

/// Kendall's `τ_b` between two scorings of the same items (ties allowed on either side):
/// `(C − D) / √((n₀ − t_a)(n₀ − t_b))`, `C` and `D` the concordant and discordant pairs,
/// `n₀` all pairs and `t_a`, `t_b` the pairs tied in each. `None` when either scoring ties
/// every pair.
///
/// # Panics
///
/// If the two scorings are of different lengths.
pub fn kendall_tau(a: &[f64], b: &[f64]) -> Option<f64> {
    assert_eq!(a.len(), b.len(), "two scorings of the same items");
    let (mut concordant, mut discordant, mut tied_a, mut tied_b, mut pairs) = (0, 0, 0, 0, 0);
    for i in 0..a.len() {
        for j in i + 1..a.len() {
            pairs += 1;
            let (da, db) = (a[i] - a[j], b[i] - b[j]);
            match (da == 0.0, db == 0.0) {
                (true, true) => {
                    tied_a += 1;
                    tied_b += 1;
                }
                (true, false) => tied_a += 1,
                (false, true) => tied_b += 1,
                (false, false) if (da > 0.0) == (db > 0.0) => concordant += 1,
                (false, false) => discordant += 1,
            }
        }
    }
    let denominator = (f64::from(pairs - tied_a) * f64::from(pairs - tied_b)).sqrt();
    (denominator > 0.0).then(|| f64::from(concordant - discordant) / denominator)
}

/// The learner's probability of choosing A over B, with `difference = A − B`: the mass
/// where `x·(A − B) > 0`, plus half the mass on the cut (module docs).
pub fn choice_probability(belief: &Belief, difference: &[f64]) -> f64 {
    let total: f64 = belief.weights().iter().sum();
    let mut a = 0.0;
    for i in 0..belief.len() {
        let s: f64 = (belief.particle(i).iter().zip(difference))
            .map(|(x, d)| x * d)
            .sum();
        let w = belief.weights()[i];
        if s > 0.0 {
            a += w;
        } else if s == 0.0 {
            a += w / 2.0;
        }
    }
    a / total
}

/// A prediction of the learner's choice scored against its probability `p_a` of choosing
/// A: whether it names the likelier side (`None` when the two are even), and the Brier
/// score of the stated `confidence` (0.5 to 1) in the choice predicted.
pub fn prediction_score(predicts_a: bool, confidence: f64, p_a: f64) -> (Option<bool>, f64) {
    let p = if predicts_a { p_a } else { 1.0 - p_a };
    let right = (p != 0.5).then_some(p > 0.5);
    (right, (confidence - p).powi(2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::rejuvenation::Rejuvenation;
    use crate::core::transport::{emd, CostMatrix};
    use nalgebra::DMatrix;

    /// A belief of the unit columns `points` with `weights`.
    fn belief(points: &[&[f64]], weights: &[f64]) -> Belief {
        let d = points[0].len();
        let m = DMatrix::from_fn(d, points.len(), |r, c| points[c][r]);
        Belief::from_particles(m, weights.to_vec(), 0, Rejuvenation::default()).unwrap()
    }

    #[test]
    fn a_point_mass_emd_is_the_mean_distance_and_the_solvers_value() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let pts: [&[f64]; 4] = [
            &[1.0, 0.0, 0.0],
            &[0.0, 1.0, 0.0],
            &[s, s, 0.0],
            &[0.0, 0.0, 1.0],
        ];
        let b = belief(&pts, &[0.25; 4]);
        let w = [1.0, 0.0, 0.0];
        // By hand: distances 0, π/2, π/4, π/2, each a quarter.
        let by_hand = (0.0 + 2.0 * std::f64::consts::FRAC_PI_2 + std::f64::consts::FRAC_PI_4) / 4.0;
        assert!((point_mass_emd(&w, &b) - by_hand).abs() < 1e-15);
        // The assignment solver on one source of all the mass.
        let point = DMatrix::from_column_slice(3, 1, &w);
        let cost = CostMatrix::geodesic(&point, b.particles());
        let solved = emd(&cost, &[1.0], b.weights()).unwrap();
        assert!((point_mass_emd(&w, &b) - solved).abs() < 1e-12, "{solved}");
        // The mean is (1+s, 1+s, 1)/4: 45° from w in the plane, tilted up by the third.
        let angle = angle_to_mean(&w, &b).unwrap();
        let mean = [1.0 + s, 1.0 + s, 1.0];
        let norm = mean.iter().map(|x| x * x).sum::<f64>().sqrt();
        assert!((angle - (mean[0] / norm).acos()).abs() < 1e-12);
    }

    #[test]
    fn kendalls_tau_b_against_hand_computed_values() {
        assert_eq!(
            kendall_tau(&[1.0, 2.0, 3.0, 4.0], &[10.0, 20.0, 30.0, 40.0]),
            Some(1.0)
        );
        assert_eq!(
            kendall_tau(&[1.0, 2.0, 3.0, 4.0], &[4.0, 3.0, 2.0, 1.0]),
            Some(-1.0)
        );
        // One swap among four: C = 5, D = 1 of 6 pairs.
        let t = kendall_tau(&[1.0, 2.0, 3.0, 4.0], &[1.0, 3.0, 2.0, 4.0]).unwrap();
        assert!((t - 4.0 / 6.0).abs() < 1e-15);
        // A tie in b: C = 2, D = 0, t_b = 1 of 3 pairs: 2 / √(3·2).
        let t = kendall_tau(&[1.0, 2.0, 3.0], &[1.0, 2.0, 2.0]).unwrap();
        assert!((t - 2.0 / 6f64.sqrt()).abs() < 1e-15);
        assert_eq!(kendall_tau(&[1.0, 2.0], &[5.0, 5.0]), None);
    }

    #[test]
    fn a_prediction_is_scored_against_the_learners_own_probability() {
        let b = belief(&[&[1.0, 0.0], &[0.0, 1.0], &[-1.0, 0.0]], &[0.5, 0.3, 0.2]);
        // A − B = (1, 0): the first particle for A, the second on the cut, the third for B.
        let p_a = choice_probability(&b, &[1.0, 0.0]);
        assert!((p_a - 0.65).abs() < 1e-15);
        let (right, brier) = prediction_score(true, 0.8, p_a);
        assert_eq!(right, Some(true));
        assert!((brier - 0.15f64.powi(2)).abs() < 1e-15);
        let (right, brier) = prediction_score(false, 0.9, p_a);
        assert_eq!(right, Some(false));
        assert!((brier - 0.55f64.powi(2)).abs() < 1e-15);
        assert_eq!(prediction_score(true, 0.5, 0.5).0, None);
    }
}
