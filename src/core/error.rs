//! Typed errors of the numerical model. Messages are lowercase and say what was wrong with
//! which value, so the layers above can show them as they are.

use thiserror::Error;

use super::transport::TransportError;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    #[error("dimension d must be at least 2 (got {0})")]
    Dimension(usize),
    #[error("number of particles must be at least 1 (got {0})")]
    Particles(usize),
    #[error("rationality beta must be positive and finite (got {0})")]
    Rationality(f64),
    #[error("vector has length {got} but the belief lives in d = {expected}")]
    Length { expected: usize, got: usize },
    #[error("vector is zero or not finite and cannot be normalised onto the sphere")]
    NotNormalisable,
    #[error("particle set has {points} points but {weights} weights")]
    WeightCount { points: usize, weights: usize },
    #[error("weight {index} is negative or not finite ({value})")]
    Weight { index: usize, value: f64 },
    #[error("weights sum to zero")]
    ZeroMass,
    #[error("{what} must be at least {min} (got {got})")]
    Setting {
        what: &'static str,
        min: usize,
        got: usize,
    },
    #[error("{what} must lie in {range} (got {got})")]
    Fraction {
        what: &'static str,
        range: &'static str,
        got: f64,
    },
    #[error("earth mover's distance: {0}")]
    Transport(#[from] TransportError),
}
