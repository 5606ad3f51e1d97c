//! Several terminals on one session: a host that owns the session listens on a local Unix
//! socket, and each participant's terminal (usually reached through an SSH login) attaches
//! to one seat and is sent that seat's view and nothing else.
//!
//! `protocol` holds the messages (versioned newline-delimited JSON); `frame` encodes them
//! and decodes a byte stream into them, refusing frames over [`protocol::MAX_FRAME`];
//! `access` is the credential rule a peer must pass (`SO_PEERCRED`); `socket` places the
//! socket in the runtime directory with its modes, and tells a stale socket from a live one.
//!
//! This layer sits between persistence and the console: it names `core`, `sim` and
//! `persist`, never a UI crate.

pub mod access;
pub mod frame;
pub mod protocol;
pub mod socket;
