//! The numerical model of the paper: reward weights on the unit sphere `S^{d-1}`, particle
//! beliefs updated by halfspace constraints, query construction (EVR and teacher-guided),
//! understanding statements (mean and ToM-2) and the exact Earth Mover's Distance used to
//! measure a teacher's model error.
//!
//! This layer does no I/O and knows nothing of sessions, files or terminals. Every random
//! function takes its generator explicitly.

pub mod acquisition;
pub mod belief;
pub mod cone;
pub mod error;
pub mod gaussian;
pub mod metropolis;
pub mod probe;
pub mod query;
pub mod reduction;
pub mod rejuvenation;
pub mod response;
pub mod rng;
pub mod sphere;
pub mod statement;
pub mod transport;

pub use belief::{Belief, Constraint, Likelihood, UpdateOutcome};
pub use error::ModelError;
pub use rng::{SeedPath, TeachRng};
