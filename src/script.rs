//! The headless player (`tomteach play SCRIPT`): a script drives the console's
//! own state machine ([`crate::tui::app::App`]) and worker through the same key bindings,
//! each frame drawn into an in-memory terminal, with no real terminal involved.
//!
//! * [`parse`] — the script language; the whole script is checked before anything runs;
//! * [`run`] — playing a parsed script;
//! * [`join`] — playing one as a participant against a running host (`play --join`).

pub mod join;
pub mod parse;
pub mod run;
