//! The multi-teacher protocol of the paper's §6 on top of [`crate::core`]: conditions,
//! seats, and the step-able [`session::Session`] that the batch runner and the console
//! both drive. No I/O and no UI here.

pub mod batch;
pub mod claims;
pub mod condition;
pub mod experiment;
pub mod figures;
pub mod report;
pub mod scenario;
pub mod session;
pub mod stats;

pub use condition::Condition;
pub use session::{Event, MetricScope, Pending, Response, Session, SessionConfig, SessionError};
