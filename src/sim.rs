//! The multi-teacher protocol of the paper's §6 on top of [`crate::core`]: conditions,
//! seats, and the step-able [`session::Session`] that the batch runner and the console
//! both drive, and the headless study.
//!
//! No UI here, and the session, the conditions and the study's arithmetic ([`experiment`],
//! [`stats`], [`gain`], [`claims`]) do no I/O. Files are touched only by [`batch`],
//! [`report`] and [`probe_rows`], which write a study directory (`plan.json`, a CSV per run,
//! `rounds.csv`, `summary.csv`, `manifest.json`, with probes `probes.csv`) atomically
//! through [`crate::atomic`] and read it back to resume and merge; by [`figures`] and [`fig3`], which draw their PNGs and SVGs with plotters; and by
//! [`scenario`], which reads scenario TOML files.

pub mod batch;
pub mod claims;
pub mod condition;
pub mod design;
pub mod experiment;
pub mod fig3;
pub mod figures;
pub mod frontier;
pub mod gain;
pub mod noise;
pub mod power;
pub mod probe;
pub mod probe_rows;
pub mod projection;
pub mod questionnaire;
pub mod report;
pub mod scenario;
pub mod session;
pub mod stats;
pub mod study_claims;
pub mod walk;

pub use condition::Condition;
pub use session::{Event, MetricScope, Pending, Response, Session, SessionConfig, SessionError};
