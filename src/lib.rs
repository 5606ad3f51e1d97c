//! tomteach: a terminal teaching console for preference-based reward learning in
//! human–autonomy teams, after Mirenzi & Admoni, "Synchronizing Beliefs with Second-Order
//! Theory-of-Mind in Human-Autonomy Teams".
//!
//! Layers, each importing only those below it:
//!
//! - [`atomic`]: atomic, durable file writes, used by every layer that writes files.
//! - [`stdio`]: printing that a closed pipe ends quietly instead of panicking.
//! - [`core`]: the numerical model — points on the sphere, particle beliefs, queries,
//!   understanding statements, exact EMD, seeded randomness. No I/O, no UI.
//! - [`sim`]: conditions, teachers and the step-able multi-teacher session used by the
//!   batch runner and the console alike. No UI.
//! - [`persist`]: saves (versioned JSON, atomic, bit-identical resumption), the event log
//!   and where they live. No UI.
//! - [`live`]: several terminals on one session — the protocol, its framing, the socket
//!   and who may attach. No UI.
//! - [`tui`]: the interactive teaching console (ratatui, crossterm).
//!
//! The terminal UI lives above these and is never named by them; a test
//! (`tests/it/layering.rs`) enforces that.

//! No `unsafe` is written here: `#![forbid(unsafe_code)]` holds for every module. The one
//! `unsafe` in the build is what the `multiversion` crate's attribute generates around the
//! vectorised kernels (an unchecked call of a `#[target_feature]` clone after its runtime
//! CPU check): `core::belief` (the cut masses), `core::gaussian` (the ziggurat),
//! `core::metropolis` (the moves' acceptance), `core::transport::cost` (the geodesic
//! angles), `core::transport::assignment` (the searches' relax and reductions),
//! `core::transport::dual` (the dual bounds) and `core::transport::pricing` (the `f32`
//! pricing).

#![forbid(unsafe_code)]

pub mod atomic;
pub mod cli;
pub mod core;
pub mod live;
pub mod persist;
pub mod script;
pub mod sim;
pub mod stdio;
pub mod tui;
