//! Why a transport problem could not be solved.

use std::fmt;

/// Which side of the transport problem a weight belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The first distribution (cost-matrix rows).
    Source,
    /// The second distribution (cost-matrix columns).
    Target,
}

impl Side {
    fn axis(self) -> &'static str {
        match self {
            Side::Source => "rows",
            Side::Target => "columns",
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::Source => "source",
            Side::Target => "target",
        })
    }
}

/// Why an EMD could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TransportError {
    /// A weight vector does not have one entry per cost-matrix row (source) or column (target).
    #[error("{side} weights have {found} entries but the cost matrix has {expected} {}", .side.axis())]
    WeightCount {
        side: Side,
        expected: usize,
        found: usize,
    },
    /// A weight is negative.
    #[error("{side} weight at index {index} is negative ({value})")]
    NegativeWeight {
        side: Side,
        index: usize,
        value: f64,
    },
    /// A weight is NaN or infinite.
    #[error("{side} weight at index {index} is not finite ({value})")]
    NonFiniteWeight {
        side: Side,
        index: usize,
        value: f64,
    },
    /// All weights of a side are zero (or the side is empty).
    #[error("{side} weights sum to zero: there is no mass to transport")]
    ZeroMass { side: Side },
    /// The weights of a side are finite but their sum overflows.
    #[error("{side} weights sum to infinity; scale them down (they should sum to 1)")]
    MassOverflow { side: Side },
    /// The two sides carry different total mass.
    #[error(
        "source and target weights sum to different totals ({source_total} and {target_total}); \
         they must agree to within 1e-9 relative"
    )]
    MassMismatch {
        source_total: f64,
        target_total: f64,
    },
    /// A cost entry is negative, NaN or infinite.
    #[error("cost at row {row}, column {col} is {value}; costs must be finite and non-negative")]
    InvalidCost { row: usize, col: usize, value: f64 },
    /// The solver hit its iteration limit before reaching the optimum.
    #[error("transport solver did not converge within its limit of {limit} iterations")]
    NotConverged { limit: usize },
}
