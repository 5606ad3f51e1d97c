//! Owning the terminal: raw mode and the alternate screen on entry, restored on every way
//! out — quit, error, panic (ratatui's hook) and SIGHUP/SIGTERM (a dropped SSH connection),
//! which set a flag the main loop checks between frames.

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use ratatui::DefaultTerminal;

/// The terminal in raw mode; restored when dropped.
pub struct TerminalGuard {
    pub terminal: DefaultTerminal,
}

impl TerminalGuard {
    /// Enters raw mode and the alternate screen; fails (with nothing changed) when stdout is
    /// not a terminal.
    pub fn enter() -> io::Result<Self> {
        let terminal = ratatui::try_init()?;
        Ok(TerminalGuard { terminal })
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        // On a dead connection the writes fail; there is nothing left to restore then.
        let _ = ratatui::try_restore();
    }
}

/// Set by SIGHUP, SIGTERM or SIGINT.
pub fn hangup_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    for signal in [
        signal_hook::consts::SIGHUP,
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGINT,
    ] {
        // Registration fails only for forbidden signals, which these are not.
        let _ = signal_hook::flag::register(signal, Arc::clone(&flag));
    }
    flag
}

pub fn raised(flag: &AtomicBool) -> bool {
    flag.load(Ordering::Relaxed)
}
