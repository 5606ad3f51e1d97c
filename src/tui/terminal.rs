//! Owning the terminal, reading it safely, and leaving it on every way out.
//!
//! * [`TerminalGuard`]: raw mode and the alternate screen on entry, restored when dropped
//!   (quit, error) and by ratatui's panic hook (a panic on the main thread). A panic on the
//!   session thread leaves the terminal alone: the console reports it itself.
//! * [`TtyReader`]: the event loop's keys. crossterm 0.29 spins for ever on a tty that has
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

use std::io::{self, Read, Write};
use std::os::fd::{AsFd, BorrowedFd, OwnedFd};
use std::os::unix::net::UnixStream;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{self, Event as CrosstermEvent};
use ratatui::DefaultTerminal;
use rustix::event::{PollFd, PollFlags, Timespec};

use super::driver::{Driver, Ending, Event, Events};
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

/// The real terminal opened for the [event loop](super::driver::run): raw mode and the
/// alternate screen, its keys read on their own thread into the loop's [`Events`], and the
/// [`Watchdog`] (where there is one) told how to wake the loop when the end begins.
pub struct Opened {
    guard: Option<TerminalGuard>,
    reader: TtyReader,
    pub events: Events,
    watchdog: Option<Watchdog>,
}

impl Opened {
    pub fn open(watchdog: Option<&Watchdog>) -> io::Result<Self> {
        let events = Events::default();
        let reader = TtyReader::start(events.sender())?;
        let guard = TerminalGuard::enter()?;
        if let Some(w) = watchdog {
            w.wake_with(events.ring());
        }
        Ok(Opened {
            guard: Some(guard),
            reader,
            events,
            watchdog: watchdog.cloned(),
        })
    }

    /// Runs `driver` on this terminal (see [`driver::run`](super::driver::run)).
    pub fn run(&mut self, driver: &mut impl Driver) -> io::Result<Ending> {
        let Some(guard) = self.guard.as_mut() else {
            return Err(io::Error::other("the terminal is closed"));
        };
        let watchdog = self.watchdog.as_ref();
        super::driver::run(&mut guard.terminal, driver, &self.events, || {
            watchdog.is_some_and(Watchdog::begun)
        })
    }

    /// After the loop: a signal or a hang-up (or a terminal that failed because it went
    /// away) is the watchdog's to end, and this thread stands still for it; otherwise the
    /// terminal is restored.
    pub fn close(&mut self, result: &io::Result<Ending>) {
        if let Some(w) = &self.watchdog {
            match result {
                Ok(Ending::Signal | Ending::HungUp) => w.park(Why::HungUp),
                Err(_) if w.begun() || self.reader.hung_up() => w.park(Why::HungUp),
                _ => {}
            }
        }
        self.guard = None;
    }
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

/// The terminal's keys, resizes and hang-up, read on a thread of its own (see the module
/// docs) and sent to the event loop as they come. The thread waits in one `poll` on the tty
/// and on a pipe that `SIGWINCH` writes to, so it costs nothing while nobody types; it
/// ends when the tty hangs up (after sending [`Event::HungUp`]) or the loop is gone.
pub struct TtyReader {
    tty: Arc<Tty>,
}

impl TtyReader {
    /// Starts reading the terminal for `events`.
    pub fn start(events: Sender<Event>) -> io::Result<Self> {
        let tty = Arc::new(Tty::open()?);
        let (resized, winch) = UnixStream::pair()?;
        resized.set_nonblocking(true)?;
        winch.set_nonblocking(true)?;
        // crossterm's event source (made on its first poll) registers its own SIGWINCH
        // handler; made first, its handler runs before ours (handlers run in the order they
        // were registered), so that when ours wakes the thread crossterm has its resize
        // already. Otherwise crossterm could take its resize with the next key's bytes and,
        // being edge-triggered, forget those bytes until another key comes.
        event::poll(Duration::ZERO)?;
        signal_hook::low_level::pipe::register(signal_hook::consts::SIGWINCH, winch)?;
        let reading = Arc::clone(&tty);
        std::thread::Builder::new()
            .name("tomteach-keys".into())
            .spawn(move || read_terminal(&reading, resized, &events))?;
        Ok(TtyReader { tty })
    }

    /// Whether the tty has hung up (never waits).
    pub fn hung_up(&self) -> bool {
        poll_fds(&[self.tty.fd()], PollFlags::empty(), Some(Duration::ZERO)).intersects(GONE)
    }
}

/// The reading thread of [`TtyReader`].
fn read_terminal(tty: &Tty, mut resized: UnixStream, events: &Sender<Event>) {
    loop {
        let mut polls = [
            PollFd::from_borrowed_fd(tty.fd(), PollFlags::IN),
            PollFd::from_borrowed_fd(resized.as_fd(), PollFlags::IN),
        ];
        let ready = match rustix::event::poll(&mut polls, None) {
            Ok(_) => [polls[0].revents(), polls[1].revents()],
            Err(rustix::io::Errno::INTR) => continue,
            Err(_) => [PollFlags::HUP; 2],
        };
        if ready[0].intersects(GONE) {
            let _ = events.send(Event::HungUp);
            return;
        }
        let mut sent = Ok(());
        if ready[1].contains(PollFlags::IN) {
            let mut drain = [0u8; 64];
            while matches!(resized.read(&mut drain), Ok(n) if n > 0) {}
            sent = events.send(Event::Resized);
        }
        // Every event crossterm has now, without letting it wait. This runs on a resize
        // too, so that crossterm's own resize signal is taken as it comes: its poll is
        // edge-triggered, and when the signal and the tty are reported together it returns
        // the resize and forgets the tty, whose bytes then wait for the next key.
        let mut taken = 0;
        while sent.is_ok() && taken < 1024 {
            match event::poll(Duration::ZERO).and_then(|ready| ready.then(event::read).transpose())
            {
                Ok(Some(CrosstermEvent::Key(k))) => sent = events.send(Event::Key(k)),
                Ok(Some(CrosstermEvent::Resize(..))) => sent = events.send(Event::Resized),
                Ok(Some(_)) => {}
                Ok(None) => break,
                Err(_) => {
                    let _ = events.send(Event::HungUp);
                    return;
                }
            }
            taken += 1;
        }
        if sent.is_err() {
            return;
        }
        if taken == 0 && ready[0].contains(PollFlags::IN) {
            // Bytes crossterm no longer sees (above): they come with the next key. Don't
            // spin on them meanwhile.
            std::thread::sleep(Duration::from_millis(50));
        }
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
    /// Wakes the main loop, so that it notices the end has begun and stops drawing.
    wake: Mutex<Option<Box<dyn Fn() + Send>>>,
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
                wake: Mutex::new(None),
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

    /// How the main loop is woken when the end begins (its [`Events::ring`](super::driver::Events::ring)).
    pub fn wake_with(&self, wake: impl Fn() + Send + 'static) {
        *self.shared.wake.lock().unwrap_or_else(|e| e.into_inner()) = Some(Box::new(wake));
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
        if let Some(wake) = self
            .shared
            .wake
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
        {
            wake();
        }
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
