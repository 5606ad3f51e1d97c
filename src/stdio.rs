//! Printing to standard output and standard error without panicking. `println!` panics
//! when the other end of a pipe has gone (`tomteach inspect --json save.json | head`), and
//! the program cannot take the Unix default for that (dying of SIGPIPE) because the host
//! and a joined terminal write to sockets whose peers may hang up at any time. So a closed
//! pipe ends the command here, quietly, with the status a shell reports for a command
//! ended by SIGPIPE ([`CLOSED_PIPE`]), as every Unix tool does. Used by every layer that
//! prints, like [`crate::atomic`].

use std::io::{self, Write};

/// The exit status of a command whose reader went away: 128 + SIGPIPE, what a shell shows
/// for a tool the signal ended.
pub const CLOSED_PIPE: i32 = 128 + 13;

/// Ends the process quietly if `result` says the reader closed the pipe; other errors are
/// returned.
fn closed_pipe_ends(result: io::Result<()>) -> io::Result<()> {
    match result {
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => std::process::exit(CLOSED_PIPE),
        other => other,
    }
}

/// Writes `bytes` to standard output and flushes. A closed pipe ends the process
/// ([`CLOSED_PIPE`]); any other failure (a full disk behind a redirection) is returned.
pub fn write_out(bytes: &[u8]) -> io::Result<()> {
    let mut out = io::stdout().lock();
    closed_pipe_ends(out.write_all(bytes).and_then(|()| out.flush()))
}

/// `print!` that never panics: a closed pipe ends the process quietly, and any other
/// failure is reported on standard error (the output is lost; nothing else can be done).
pub fn print(text: &str) {
    if let Err(e) = write_out(text.as_bytes()) {
        eprint(&format!("tomteach: cannot write to standard output: {e}\n"));
    }
}

/// `eprint!` that never panics: a closed pipe ends the process quietly; any other
/// failure loses the message.
pub fn eprint(text: &str) {
    let mut err = io::stderr().lock();
    let _ = closed_pipe_ends(err.write_all(text.as_bytes()).and_then(|()| err.flush()));
}

/// `println!` through [`print()`]: never panics, a closed pipe ends the command quietly.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::stdio::print(&format!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` through [`print()`].
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::stdio::print(&format!($($arg)*))
    };
}

/// `eprintln!` through [`eprint()`]: never panics, a closed pipe ends the command quietly.
#[macro_export]
macro_rules! errln {
    ($($arg:tt)*) => {
        $crate::stdio::eprint(&format!("{}\n", format_args!($($arg)*)))
    };
}
