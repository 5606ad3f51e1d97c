//! Saves, the event log and where they live (docs/contracts.md), above [`crate::sim`] and below
//! the console: it never names a UI crate.
//!
//! * [`save`] — the versioned JSON save: the complete session state, written atomically
//!   and refused with a clear message when it is damaged, foreign or too new;
//! * [`log`] — the append-only JSON Lines event log beside each save;
//! * [`paths`] — the default save directory, new save names and `--resume latest`;
//! * [`store`] — a save and its log kept up to date as a session goes;
//! * [`study`] — `inspect` (a summary with recomputed metrics) and `export` (CSV of events);
//! * [`protocol`] — a study's protocol, checked whole before anyone takes part;
//! * [`ledger`] — the study's ledger: which team plays which order, and where each stands;
//! * [`record`] — what the host's record of attaches, detaches and refusals holds;
//! * [`package`] — `study export`: the study's data as a validated data package;
//! * [`study_report`] — `study report`: the package's tables to the claims and figures;
//! * [`study_power`] — `study power`: the claims' power over simulated studies.

pub mod ledger;
pub mod log;
pub mod package;
pub mod paths;
pub mod protocol;
pub mod record;
pub mod save;
pub mod store;
pub mod study;
pub mod study_power;
pub mod study_report;
