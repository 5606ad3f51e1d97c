//! Owning the terminal, reading it safely, and leaving it on every way out.
//!
//! * [`TerminalGuard`]: raw mode and the alternate screen on entry, restored when dropped
//!   (quit, error) and by ratatui's panic hook (a panic on the main thread). A panic on the
//!   session thread leaves the terminal alone: the console reports it itself.
//! * [`TtyInput`]: the main loop's input. crossterm 0.29 spins for ever on a tty that has
//!   hung up — its event source retries `read` returning 0 (or `EIO`) without end, so
//!   `event::poll` never returns, whatever its timeout (crossterm issue #793). So the tty
//!   is polled here first (rustix `poll`, which reports `POLLHUP` at once on a hung-up
//!   tty) and crossterm is asked for events only when the tty has bytes and has not hung
//!   up. crossterm keeps doing what it does well — parsing escape sequences into keys — and
//!   never waits on the tty itself. Reading and parsing the bytes here would close the
//!   last, tiny window (the tty hanging up between our poll and crossterm's read) but
//!   means keeping a parser of our own in step with every terminal; the [`Watchdog`]
//!   covers that window instead.
//! * [`Watchdog`]: ends the process on SIGHUP, SIGTERM or SIGINT (a signal thread,
//!   `signal_hook::iterator::Signals`) or when the tty hangs up (a thread blocked in `poll`
//!   on it, which costs nothing while it waits), whatever the main loop is doing — even
//!   stuck inside crossterm. It asks the session thread to stop between commands and
//!   write its final save, waits for that with a bound (the save on disk already holds the
//!   last completed step, so a seat still computing loses nothing but that computation),
//!   tells whoever must be told (a host's clients: [`Watchdog::last_word`], bounded),
//!   takes the store's write lock so no write is cut in half, restores what it can of the
//!   terminal and calls `std::process::exit(130)`: within [`EXIT_WITHIN`] of the signal or
//!   hang-up.

use std::io::{self, Write};
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{self, Event};
use ratatui::DefaultTerminal;
use rustix::event::{PollFd, PollFlags, Timespec};

use crate::live::worker::{self, Stopper};

/// The terminal in raw mode; restored when dropped.
pub struct TerminalGuard {
    pub terminal: DefaultTerminal,
}

impl TerminalGuard {
    /// Enters raw mode and the alternate screen; fails (with nothing changed) when stdout is
    /// not a terminal.
    pub fn enter() -> io::Result<Self> {
        let terminal = ratatui::try_init()?;
        worker::quiet_session_panics();
        Ok(TerminalGuard { terminal })
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        // On a dead connection the writes fail; there is nothing left to restore then.
        let _ = ratatui::try_restore();
    }
}

/// What waiting for input brought.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Polled {
    /// Every event that had arrived, in order.
    Events(Vec<Event>),
    /// Nothing within the timeout.
    Idle,
    /// The terminal has gone away (the tty hung up).
    HungUp,
}

/// Where the main loop's input comes from: the terminal, or a test's script.
pub trait Input {
    /// Waits up to `timeout` for input.
    fn wait(&mut self, timeout: Duration) -> io::Result<Polled>;
}

/// The tty crossterm reads from: stdin if it is a terminal, else `/dev/tty` (as crossterm
/// chooses).
enum Tty {
    Stdin,
    Opened(OwnedFd),
}

impl Tty {
    fn open() -> io::Result<Self> {
        if rustix::termios::isatty(rustix::stdio::stdin()) {
            Ok(Tty::Stdin)
        } else {
            let file = std::fs::File::options()
                .read(true)
                .write(true)
                .open("/dev/tty")?;
            Ok(Tty::Opened(file.into()))
        }
    }

    fn fd(&self) -> BorrowedFd<'_> {
        match self {
            Tty::Stdin => rustix::stdio::stdin(),
            Tty::Opened(fd) => fd.as_fd(),
        }
    }
}

const GONE: PollFlags = PollFlags::HUP.union(PollFlags::ERR).union(PollFlags::NVAL);

/// Polls `fds` for `events` (hang-ups are always reported); `None` waits for ever.
fn poll_fds(fds: &[BorrowedFd<'_>], events: PollFlags, timeout: Option<Duration>) -> PollFlags {
    let deadline = timeout.map(|t| Instant::now() + t);
    loop {
        let mut polls: Vec<PollFd<'_>> = fds
            .iter()
            .map(|fd| PollFd::from_borrowed_fd(*fd, events))
            .collect();
        let left = deadline.map(|d| d.saturating_duration_since(Instant::now()));
        let spec = left.map(|l| Timespec {
            tv_sec: l.as_secs() as _,
            tv_nsec: l.subsec_nanos() as _,
        });
        match rustix::event::poll(&mut polls, spec.as_ref()) {
            Ok(_) => {
                return polls
                    .iter()
                    .fold(PollFlags::empty(), |acc, p| acc | p.revents())
            }
            Err(rustix::io::Errno::INTR) => continue,
            // A poll that cannot be made: treat as gone, not as a busy loop.
            Err(_) => return PollFlags::HUP,
        }
    }
}

/// The terminal's input, read through crossterm only when the tty has bytes for it.
pub struct TtyInput {
    tty: Tty,
}

impl TtyInput {
    pub fn open() -> io::Result<Self> {
        Ok(TtyInput { tty: Tty::open()? })
    }

    /// Whether the tty has hung up (never waits).
    pub fn hung_up(&self) -> bool {
        poll_fds(&[self.tty.fd()], PollFlags::empty(), Some(Duration::ZERO)).intersects(GONE)
    }

    /// Waits up to `timeout` (`None`: for ever) for input, or for `other` (a socket) to
    /// have something to read: one `poll` on both, so that a terminal with nothing to do
    /// sleeps. Returns the input and whether `other` is ready (readable, or hung up).
    pub fn wait_with(
        &mut self,
        other: BorrowedFd<'_>,
        timeout: Option<Duration>,
    ) -> io::Result<(Polled, bool)> {
        let mut polls = [
            PollFd::from_borrowed_fd(self.tty.fd(), PollFlags::IN),
            PollFd::from_borrowed_fd(other, PollFlags::IN),
        ];
        let spec = timeout.map(|l| Timespec {
            tv_sec: l.as_secs() as _,
            tv_nsec: l.subsec_nanos() as _,
        });
        // Once, not again on EINTR: a signal (the terminal resized) ends the wait, and
        // crossterm is asked for its resize event below.
        let ready = match rustix::event::poll(&mut polls, spec.as_ref()) {
            Ok(_) => [polls[0].revents(), polls[1].revents()],
            Err(rustix::io::Errno::INTR) => [PollFlags::empty(); 2],
            Err(_) => [PollFlags::HUP; 2],
        };
        let other = ready[1].intersects(PollFlags::IN | GONE);
        if ready[0].intersects(GONE) {
            return Ok((Polled::HungUp, other));
        }
        let pause = timeout
            .unwrap_or(Duration::MAX)
            .min(Duration::from_millis(50));
        Ok((self.take(ready[0], pause)?, other))
    }

    /// The events crossterm has, once the tty was polled (`ready`).
    fn take(&mut self, ready: PollFlags, pause: Duration) -> io::Result<Polled> {
        // The tty is there: take every event crossterm has now, without letting it wait.
        // This runs even when the tty has no bytes, so that crossterm's resize signal is
        // taken as it comes: its poll is edge-triggered, and when the signal and the tty
        // are reported together it returns the resize and forgets the tty, whose bytes then
        // wait for the next key.
        let mut events = Vec::new();
        while events.len() < 1024 && event::poll(Duration::ZERO)? {
            events.push(event::read()?);
        }
        if events.is_empty() {
            if ready.contains(PollFlags::IN) {
                // Bytes crossterm no longer sees (above): they come with the next key.
                // Don't spin on them meanwhile.
                std::thread::sleep(pause);
            }
            return Ok(Polled::Idle);
        }
        Ok(Polled::Events(events))
    }
}

impl Input for TtyInput {
    fn wait(&mut self, timeout: Duration) -> io::Result<Polled> {
        let ready = poll_fds(&[self.tty.fd()], PollFlags::IN, Some(timeout));
        if ready.intersects(GONE) {
            return Ok(Polled::HungUp);
        }
        self.take(ready, timeout)
    }
}

/// From a signal or a hang-up to the end of the process, at most this long.
pub const EXIT_WITHIN: Duration = Duration::from_millis(1500);
/// How long the session thread has to write its final save.
const SAVE_WAIT: Duration = Duration::from_millis(900);
/// By when the last word (a host telling its clients) must be done.
pub const LAST_WORD_WAIT: Duration = Duration::from_millis(1100);
/// How long a save or log write under way may still take.
const WRITE_WAIT: Duration = Duration::from_millis(1100);
/// How long the main loop has to notice and stand still before the terminal is restored.
const PARK_WAIT: Duration = Duration::from_millis(200);

/// Why the console is ending from outside.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Why {
    Signal(i32),
    HungUp,
}

/// `the session is saved in A`, or `the sessions are saved in A and B`.
fn saved_in(paths: &[PathBuf]) -> String {
    let shown: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    match shown.as_slice() {
        [one] => format!("the session is saved in {one}"),
        [first @ .., last] => format!("the sessions are saved in {} and {last}", first.join(", ")),
        [] => "nothing was saved".to_string(),
    }
}

impl Why {
    /// For a record: `stopped by SIGTERM`, `the terminal hung up`.
    pub fn describe(self) -> String {
        match self {
            Why::Signal(signal) => format!("stopped by {}", signal_name(signal)),
            Why::HungUp => "the terminal hung up".to_string(),
        }
    }
}

fn signal_name(signal: i32) -> &'static str {
    match signal {
        signal_hook::consts::SIGHUP => "SIGHUP",
        signal_hook::consts::SIGTERM => "SIGTERM",
        signal_hook::consts::SIGINT => "SIGINT",
        _ => "a signal",
    }
}

/// What the watchdog does once the final save is written (or given up on): told why the
/// process ends ([`Why::describe`]), whether the save was written, and by when to be done.
pub type LastWord = Box<dyn FnOnce(&str, bool, Instant) + Send>;

/// The command that resumes the session saved at a path (printed with the note a signal
/// leaves, as on a quit).
pub type ResumeWith = Box<dyn Fn(&std::path::Path) -> String + Send>;

struct Shared {
    begun: AtomicBool,
    last_word: Mutex<Option<LastWord>>,
    resume_with: Mutex<Option<ResumeWith>>,
    /// The main loop has stopped drawing.
    parked: AtomicBool,
    /// The session threads to stop and save (two for `demo --compare`).
    stoppers: Mutex<Vec<Stopper>>,
}

/// Ends the process on a signal or a hang-up (see the module docs).
#[derive(Clone)]
pub struct Watchdog {
    shared: Arc<Shared>,
}

impl Watchdog {
    /// Starts the signal thread and the hang-up thread.
    pub fn start() -> io::Result<Self> {
        let watchdog = Watchdog {
            shared: Arc::new(Shared {
                begun: AtomicBool::new(false),
                last_word: Mutex::new(None),
                resume_with: Mutex::new(None),
                parked: AtomicBool::new(false),
                stoppers: Mutex::new(Vec::new()),
            }),
        };
        let mut signals = signal_hook::iterator::Signals::new([
            signal_hook::consts::SIGHUP,
            signal_hook::consts::SIGTERM,
            signal_hook::consts::SIGINT,
        ])?;
        let w = watchdog.clone();
        std::thread::Builder::new()
            .name("tomteach-signals".into())
            .spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    w.end(Why::Signal(signal));
                }
            })?;
        let tty = Tty::open()?;
        let w = watchdog.clone();
        std::thread::Builder::new()
            .name("tomteach-hangup".into())
            .spawn(move || {
                // stdout too: the screen may be on another tty than the keys.
                let stdout = rustix::stdio::stdout();
                let mut fds = vec![tty.fd()];
                if rustix::termios::isatty(stdout) {
                    fds.push(stdout);
                }
                // Hang-ups are reported with no events asked for: this waits for one only.
                while !poll_fds(&fds, PollFlags::empty(), None).intersects(GONE) {}
                w.end(Why::HungUp);
            })?;
        Ok(watchdog)
    }

    /// A session thread to stop and save when the end comes (each one watched is).
    pub fn watch(&self, stopper: Stopper) {
        self.shared
            .stoppers
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(stopper);
    }

    /// What to do after the final save, before the process ends (a host tells its
    /// clients); it is given until [`LAST_WORD_WAIT`] after the signal or hang-up.
    pub fn last_word(&self, word: LastWord) {
        *self
            .shared
            .last_word
            .lock()
            .unwrap_or_else(|e| e.into_inner()) = Some(word);
    }

    /// How the session saved at a path is resumed: the note a signal leaves then ends with
    /// `resume it with: COMMAND`.
    pub fn resume_with(&self, resume: ResumeWith) {
        *self
            .shared
            .resume_with
            .lock()
            .unwrap_or_else(|e| e.into_inner()) = Some(resume);
    }

    /// Whether the end has begun (the main loop then stops drawing).
    pub fn begun(&self) -> bool {
        self.shared.begun.load(Ordering::SeqCst)
    }

    /// Called by the main thread: it stands still (for ever) while the end runs; the end is
    /// begun for `why` unless it already was.
    pub fn park(&self, why: Why) -> ! {
        self.shared.parked.store(true, Ordering::SeqCst);
        self.end(why)
    }

    /// Ends the process (status 130) if no other thread is already doing so; else waits
    /// for that.
    fn end(&self, why: Why) -> ! {
        if self.shared.begun.swap(true, Ordering::SeqCst) {
            loop {
                std::thread::park();
            }
        }
        let start = Instant::now();
        let stoppers = self
            .shared
            .stoppers
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone();
        // All asked at once, so that they save side by side within the one wait.
        for s in &stoppers {
            s.request();
        }
        let saved: Vec<_> = stoppers
            .iter()
            .map(|s| s.wait_saved(start + SAVE_WAIT))
            .collect();
        let paths: Option<Vec<PathBuf>> = saved
            .iter()
            .map(|o| o.as_ref().and_then(|r| r.as_ref().ok()).cloned())
            .collect();
        let paths = paths.filter(|p| !p.is_empty());
        let word = self
            .shared
            .last_word
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        if let Some(word) = word {
            word(&why.describe(), paths.is_some(), start + LAST_WORD_WAIT);
        }
        // Held until the process ends: no save or log write can start or be cut short.
        let writes = worker::hold_store_writes(start + WRITE_WAIT);
        while !self.shared.parked.load(Ordering::SeqCst) && start.elapsed() < PARK_WAIT {
            std::thread::sleep(Duration::from_millis(5));
        }
        let resume = match (&paths, self.shared.resume_with.lock()) {
            (Some(paths), Ok(resume)) => match (paths.as_slice(), resume.as_ref()) {
                ([one], Some(resume)) => format!("\nresume it with: {}", resume(one)),
                _ => String::new(),
            },
            _ => String::new(),
        };
        let note = match (why, &paths) {
            (Why::HungUp, _) => None,
            (Why::Signal(signal), Some(paths)) => Some(format!(
                "tomteach: stopped by {}; {}{resume}",
                signal_name(signal),
                saved_in(paths)
            )),
            (Why::Signal(signal), None) => Some(format!(
                "tomteach: stopped by {}; the autosave holds the last completed step",
                signal_name(signal)
            )),
        };
        // Restoring writes to the terminal, which may block on a stalled connection: do it
        // on a thread of its own and wait only so long.
        let (tx, rx) = std::sync::mpsc::channel();
        let _ = std::thread::Builder::new()
            .name("tomteach-restore".into())
            .spawn(move || {
                let _ = ratatui::try_restore();
                if let Some(note) = note {
                    let _ = writeln!(io::stderr(), "{note}");
                }
                let _ = tx.send(());
            });
        let _ = rx.recv_timeout(EXIT_WITHIN.saturating_sub(start.elapsed()));
        std::mem::forget(writes);
        std::process::exit(130)
    }
}
