//! Several terminals on one session: a host that owns the session listens on a local Unix
//! socket, and each participant's terminal (usually reached through an SSH login) attaches
//! to one seat and is sent that seat's view and nothing else.
//!
//! `protocol` holds the messages (versioned newline-delimited JSON); `frame` encodes them
//! and decodes a byte stream into them, refusing frames over [`protocol::MAX_FRAME`];
//! `access` is the credential rule a peer must pass (`SO_PEERCRED`); `socket` places the
//! socket in the runtime directory with its modes, and tells a stale socket from a live one;
//! `acceptor` takes connections (a blocking `accept`, the cap on connections not yet
//! attached); `conn` is one connection (a reader thread, a writer thread behind a bounded queue) and a
//! client's end of it; `host` owns the session and its connections, checks every action
//! against the seat's pending step and sends each seat its own view; `overview` words what
//! the experimenter's overview says the session waits for; `record` is the host's
//! timestamped record of attaches, detaches and refusals; `worker` is the thread that owns
//! a live session and autosaves it (the console's too); `bell` is how the worker and the
//! connections wake the front end's event loop.
//!
//! This layer sits between persistence and the console: it names `core`, `sim` and
//! `persist`, never a UI crate.

pub mod acceptor;
pub mod access;
pub mod bell;
pub mod bot;
pub mod conn;
pub mod frame;
pub mod host;
pub mod overview;
pub mod patch;
pub mod protocol;
pub mod record;
mod showing;
pub mod socket;
pub mod study;
pub mod worker;
