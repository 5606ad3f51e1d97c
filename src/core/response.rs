//! How a teacher answers a preference query: the response model `P(answer | x)` behind
//! every likelihood the learner absorbs and every acquisition rule that hedges over the
//! answers.
//!
//! For a query `a` (the feature difference A − B) and reward weights `x`, write
//! `s = a·x`. A teacher with rationality `β` and tie band `τ ≥ 0` answers (Rao & Kupper's
//! 1967 extension of Bradley–Terry to ties; the "about equal" answer of Bıyık et al.,
//! *Asking Easy Questions*, CoRL 2019)
//!
//! ```text
//!   P(A | x)           = σ(β (s − τ))
//!   P(B | x)           = σ(β (−s − τ))
//!   P(about equal | x) = 1 − P(A) − P(B) = σ(β(τ − s)) σ(β(τ + s)) (1 − e^{−2βτ})
//! ```
//!
//! With `τ = 0` this is plain Bradley–Terry, `σ(β s)`; as `β → ∞` it is the noiseless
//! teacher with a tie band: A when `s > τ`, B when `s < −τ`, about equal in between. The
//! noiseless teacher without a band (`β = ∞`, `τ = 0`) is the paper's: A when `s ≥ 0`.
//! The last form of `P(about equal)` follows from `σ(u) − σ(v) = σ(u) σ(−v) (1 − e^{v−u})`
//! and is computed in logs, so it never cancels to 0 or below.

use serde::{Deserialize, Serialize};

/// A teacher's answer to a query.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Answer {
    A,
    B,
    AboutEqual,
}

/// The response model: rationality `β` (`None`: noiseless) and tie band `τ`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResponseModel {
    pub rationality: Option<f64>,
    pub tie: f64,
}

impl ResponseModel {
    /// The paper's teacher: noiseless, never "about equal".
    pub const NOISELESS: ResponseModel = ResponseModel {
        rationality: None,
        tie: 0.0,
    };

    /// `(P(A), P(B), P(about equal))` at `s = a·x`.
    pub fn probabilities(&self, s: f64) -> [f64; 3] {
        let tau = self.tie;
        match self.rationality {
            None if tau > 0.0 && s.abs() < tau => [0.0, 0.0, 1.0],
            None if s >= tau => [1.0, 0.0, 0.0],
            None => [0.0, 1.0, 0.0],
            Some(beta) => {
                let a = log_sigmoid(beta * (s - tau)).exp();
                let b = log_sigmoid(beta * (-s - tau)).exp();
                let tie = if tau > 0.0 {
                    log_tie(beta, tau, s).exp()
                } else {
                    0.0
                };
                [a, b, tie]
            }
        }
    }
}

/// `ln σ(z) = −softplus(−z)`, without overflow.
pub fn log_sigmoid(z: f64) -> f64 {
    if z < 0.0 {
        z - z.exp().ln_1p()
    } else {
        -(-z).exp().ln_1p()
    }
}

/// `ln P(about equal | s)` for rationality `β` and band `τ > 0` (the module's formula).
pub fn log_tie(beta: f64, tie: f64, s: f64) -> f64 {
    log_sigmoid(beta * (tie - s))
        + log_sigmoid(beta * (tie + s))
        + (-(-2.0 * beta * tie).exp_m1()).ln()
}

/// The entropy `−Σ p ln p` of a distribution over answers (nats; `0 ln 0 = 0`).
pub fn entropy(p: &[f64]) -> f64 {
    p.iter().filter(|&&p| p > 0.0).map(|&p| -p * p.ln()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_answers_sum_to_one_and_the_tie_never_vanishes() {
        for beta in [0.5, 5.0, 50.0, 1e4] {
            for tie in [0.0, 0.01, 0.1, 0.5] {
                let m = ResponseModel {
                    rationality: Some(beta),
                    tie,
                };
                for s in [-1.0, -0.3, -0.05, 0.0, 0.02, 0.3, 1.0] {
                    let p = m.probabilities(s);
                    assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{p:?}");
                    assert!(p.iter().all(|&p| (0.0..=1.0).contains(&p)));
                    if tie > 0.0 {
                        assert!(log_tie(beta, tie, s).is_finite(), "β {beta} τ {tie} s {s}");
                    }
                }
            }
        }
        // With a band, a near tie is most likely "about equal" for a rational teacher.
        let m = ResponseModel {
            rationality: Some(200.0),
            tie: 0.1,
        };
        assert!(m.probabilities(0.01)[2] > 0.9);
        assert!(m.probabilities(0.3)[0] > 0.99);
    }

    #[test]
    fn the_noiseless_teacher_is_the_limit() {
        let band = ResponseModel {
            rationality: None,
            tie: 0.1,
        };
        assert_eq!(band.probabilities(0.05), [0.0, 0.0, 1.0]);
        assert_eq!(band.probabilities(0.2), [1.0, 0.0, 0.0]);
        assert_eq!(band.probabilities(-0.2), [0.0, 1.0, 0.0]);
        assert_eq!(ResponseModel::NOISELESS.probabilities(0.0), [1.0, 0.0, 0.0]);
        assert_eq!(
            ResponseModel::NOISELESS.probabilities(-1e-9),
            [0.0, 1.0, 0.0]
        );
        assert!((entropy(&[0.5, 0.5]) - 2f64.ln()).abs() < 1e-15);
    }
}
