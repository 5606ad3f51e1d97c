//! The multi-teacher protocol of the paper's §6 on top of [`crate::core`]: conditions,
//! seats, and the step-able [`session::Session`] that the batch runner and the console
//! both drive, and the headless study. No UI here; the only files written are the study's
//! outputs: CSVs and manifests ([`batch`], [`report`]) through [`crate::atomic`], and the
//! figures ([`figures`], drawn by plotters into their files).

pub mod batch;
pub mod claims;
pub mod condition;
pub mod experiment;
pub mod figures;
pub mod gain;
pub mod noise;
pub mod report;
pub mod scenario;
pub mod session;
pub mod stats;

pub use condition::Condition;
pub use session::{Event, MetricScope, Pending, Response, Session, SessionConfig, SessionError};
