//! How a belief keeps its particles healthy under resample–move ([`super::belief`]): when to
//! resample, how many Metropolis sweeps follow, the acceptance rate the step adapts toward,
//! and how the proposals draw their randomness.

use serde::{Deserialize, Serialize};

use super::error::ModelError;

/// How a belief keeps its particles healthy. These are settings, not constants.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rejuvenation {
    /// Resample when the effective sample size falls below this share of `N` (0 disables).
    pub resample_below: f64,
    /// Metropolis sweeps over all particles after each resampling.
    pub sweeps: usize,
    /// Sweeps used to regrow particles from a single interior point.
    pub regeneration_sweeps: usize,
    /// Acceptance rate the step size is adapted toward.
    pub target_acceptance: f64,
    /// How the Metropolis proposals draw their randomness. Settings saved before this
    /// choice existed have none and mean [`Proposals::Sequential`], the way they were played.
    #[serde(default)]
    pub proposals: Proposals,
}

/// How the proposals of the Metropolis sweeps are drawn ([`super::metropolis`]). Both target
/// the same posterior; they differ in the draws, so the same seed gives other particles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Proposals {
    /// Blocks of particles, each block from its own generator, its normals drawn in bulk
    /// ([`super::gaussian`]); blocks run in parallel. Every new belief uses these.
    Blocked,
    /// One particle at a time from the belief's generator, normals by `rand_distr`'s
    /// ziggurat: how beliefs were rejuvenated before blocked proposals, kept so that saves
    /// written then replay and resume bit for bit.
    #[default]
    Sequential,
}

impl Default for Rejuvenation {
    fn default() -> Self {
        Rejuvenation {
            resample_below: 0.5,
            sweeps: 3,
            regeneration_sweeps: 25,
            target_acceptance: 0.3,
            proposals: Proposals::Blocked,
        }
    }
}

impl Rejuvenation {
    pub fn validate(&self) -> Result<(), ModelError> {
        if !(0.0..=1.0).contains(&self.resample_below) {
            return Err(ModelError::Fraction {
                what: "resampling threshold",
                range: "[0, 1]",
                got: self.resample_below,
            });
        }
        if !(self.target_acceptance > 0.0 && self.target_acceptance < 1.0) {
            return Err(ModelError::Fraction {
                what: "target acceptance",
                range: "(0, 1)",
                got: self.target_acceptance,
            });
        }
        Ok(())
    }
}
