//! The one event loop every screen runs ([`run`]), and what feeds it.
//!
//! Whatever can change a screen arrives as one [`Event`] on one channel ([`Events`]): a key
//! or a resize read from the terminal by a thread of its own ([`TtyReader`](super::terminal::TtyReader)),
//! the terminal hanging up, or a wake-up rung by what the screen's [`Driver`] owns — the
//! session thread with a reply, the host's connections with a message, a joined terminal's
//! socket with something to read ([`Bell`](crate::live::bell::Bell), [`watch_readable`]).
//! Between events the loop blocks: it wakes on its own only when the driver asks
//! ([`Driver::wake_in`]: a simulated seat's pace, a heartbeat, a spinner that is turning),
//! and draws only when something changed.
//!
//! A driver is one way a screen is fed: the console's own session thread
//! ([`super::Console`]), a pair of them side by side ([`super::compare::Paired`]), a host
//! ([`super::hosting::Hosting`]), a joined terminal ([`super::hosting::Joining`]) and its
//! seat picker ([`super::hosting::Picking`]). The loop owns the watchdog's check, the
//! redraw, the keys, time and the order of things: time is told first (so a key's response
//! time counts to the key), then the keys, then what the driver's sources have.

use std::os::fd::{AsFd, OwnedFd};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::backend::Backend;
use ratatui::crossterm::event::KeyEvent;
use ratatui::{Frame, Terminal};
use rustix::event::{PollFd, PollFlags};

/// How a screen's loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    Quit,
    /// SIGHUP, SIGTERM or SIGINT.
    Signal,
    /// The terminal went away.
    HungUp,
    /// The session could not go on (the console's [`App::failure`](super::app::App::failure)
    /// says why), or a joined terminal lost its host.
    Failed,
}

/// What wakes the loop.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Event {
    Key(KeyEvent),
    /// The terminal changed size.
    Resized,
    /// The terminal went away.
    HungUp,
    /// The driver's sources have something ([`Events::ring`]).
    Wake,
}

/// The loop's one channel: keys, resizes and hang-ups sent to it ([`Events::sender`]), and
/// the driver's wake-ups, of which at most one waits at a time however often it is rung.
pub struct Events {
    tx: Sender<Event>,
    rx: Receiver<Event>,
    waking: Arc<AtomicBool>,
}

impl Default for Events {
    fn default() -> Self {
        let (tx, rx) = channel();
        Events {
            tx,
            rx,
            waking: Arc::default(),
        }
    }
}

impl Events {
    /// Where the terminal's reader (or a test's script) sends keys, resizes and hang-ups.
    pub fn sender(&self) -> Sender<Event> {
        self.tx.clone()
    }

    /// What a driver's sources call when they have news: it queues one [`Event::Wake`]
    /// unless one is already waiting.
    pub fn ring(&self) -> impl Fn() + Clone + Send + Sync + 'static {
        let (tx, waking) = (self.tx.clone(), Arc::clone(&self.waking));
        move || {
            if !waking.swap(true, Ordering::SeqCst) {
                let _ = tx.send(Event::Wake);
            }
        }
    }

    /// The next event, waiting at most `timeout` (`None`: until there is one); `None` when
    /// the wait ran out.
    fn next(&self, timeout: Option<Duration>) -> Option<Event> {
        // The channel cannot close: it holds a sender itself.
        let event = match timeout {
            None => self.rx.recv().ok(),
            Some(t) => self.rx.recv_timeout(t).ok(),
        };
        if event == Some(Event::Wake) {
            // What rang is taken next; news after this rings again.
            self.waking.store(false, Ordering::SeqCst);
        }
        event
    }

    /// Every event already waiting, without waiting for more.
    fn queued(&self) -> Vec<Event> {
        let mut queued = Vec::new();
        while let Ok(event) = self.rx.try_recv() {
            if event == Event::Wake {
                self.waking.store(false, Ordering::SeqCst);
            }
            queued.push(event);
        }
        queued
    }
}

/// One way a screen is fed; see the module docs.
pub trait Driver {
    fn draw(&self, frame: &mut Frame);
    /// `ms` of wall time since the last tick.
    fn tick(&mut self, _ms: u64) {}
    fn key(&mut self, key: KeyEvent);
    /// Takes whatever the driver's sources have now, without waiting, and sends what the
    /// screen asked for; returns whether anything changed.
    fn pump(&mut self) -> bool;
    /// How long the loop may sleep before the driver has something to do with no event;
    /// `None` while only an event can change anything.
    fn wake_in(&self) -> Option<Duration>;
    /// Whether the screen moves with time alone (a spinner while something computes): it
    /// is drawn at every wake then.
    fn moving(&self) -> bool;
    /// How the driver ended, once it has.
    fn over(&self) -> Option<Ending>;
}

/// How often a screen that moves with time alone is drawn.
pub const SPIN: Duration = Duration::from_millis(100);

/// The event loop (see the module docs). Ends when the driver is over, when the terminal
/// hangs up, or when `stopping` says so (then nothing more is drawn).
pub fn run<B: Backend>(
    terminal: &mut Terminal<B>,
    driver: &mut impl Driver,
    events: &Events,
    stopping: impl Fn() -> bool,
) -> std::io::Result<Ending>
where
    B::Error: std::error::Error + Send + Sync + 'static,
{
    let mut last = Instant::now();
    // Whatever came before anyone listened for the driver's bell.
    driver.pump();
    let mut changed = true;
    loop {
        if stopping() {
            return Ok(Ending::Signal);
        }
        if changed {
            terminal
                .draw(|f| driver.draw(f))
                .map_err(std::io::Error::other)?;
            changed = false;
        }
        if let Some(ending) = driver.over() {
            return Ok(ending);
        }
        // Everything that came while the screen was drawn, taken together: its keys before
        // what the driver's sources brought, so that a key typed while a screen was still
        // on the terminal is the key of that screen, however the two arrived.
        let first = events.next(driver.wake_in());
        let timed_out = first.is_none();
        let came: Vec<Event> = first.into_iter().chain(events.queued()).collect();
        if stopping() {
            return Ok(Ending::Signal);
        }
        let ms = last.elapsed().as_millis() as u64;
        if ms > 0 {
            last += Duration::from_millis(ms);
            driver.tick(ms);
        }
        for event in came {
            match event {
                Event::Key(k) => {
                    driver.key(k);
                    changed = true;
                }
                Event::Resized => {
                    terminal.autoresize().map_err(std::io::Error::other)?;
                    changed = true;
                }
                Event::HungUp => return Ok(Ending::HungUp),
                Event::Wake => {}
            }
            if driver.over().is_some() {
                break;
            }
        }
        changed |= driver.pump() || (timed_out && driver.moving());
    }
}

/// Rings `ring` whenever `fd` (a socket) has something to read or has hung up, from a
/// thread that waits in `poll` on it; after a ring it waits until told the reading is done
/// ([`Rearm::done`]), so that it never rings for bytes already being taken. It ends once the
/// descriptor hangs up or the [`Rearm`] is dropped.
pub fn watch_readable(fd: OwnedFd, ring: impl Fn() + Send + 'static) -> std::io::Result<Rearm> {
    let (tx, rx) = channel::<()>();
    let rang = Arc::new(AtomicBool::new(false));
    let rung = Arc::clone(&rang);
    std::thread::Builder::new()
        .name("tomteach-socket".into())
        .spawn(move || loop {
            let mut polls = [PollFd::from_borrowed_fd(fd.as_fd(), PollFlags::IN)];
            let ready = match rustix::event::poll(&mut polls, None) {
                Ok(_) => polls[0].revents(),
                Err(rustix::io::Errno::INTR) => continue,
                Err(_) => PollFlags::HUP,
            };
            rung.store(true, Ordering::SeqCst);
            ring();
            let gone = PollFlags::HUP | PollFlags::ERR | PollFlags::NVAL;
            if ready.intersects(gone) || rx.recv().is_err() {
                return;
            }
        })?;
    Ok(Rearm { tx, rang })
}

/// Tells a [`watch_readable`] thread that what it rang for has been read.
pub struct Rearm {
    tx: Sender<()>,
    rang: Arc<AtomicBool>,
}

impl Rearm {
    /// Called after each read: the thread waits again if it had rung (and otherwise is
    /// still waiting).
    pub fn done(&self) {
        if self.rang.swap(false, Ordering::SeqCst) {
            let _ = self.tx.send(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::backend::TestBackend;
    use ratatui::crossterm::event::{KeyCode, KeyModifiers};
    use std::cell::Cell;

    /// Counts what the loop does; over after `keys` keys.
    struct Counting {
        keys: usize,
        pumps: Cell<usize>,
        drawn: Cell<usize>,
        ticks: u64,
        wake: Option<Duration>,
    }

    impl Driver for Counting {
        fn draw(&self, _: &mut Frame) {
            self.drawn.set(self.drawn.get() + 1);
        }
        fn tick(&mut self, ms: u64) {
            self.ticks += ms;
        }
        fn key(&mut self, _: KeyEvent) {
            self.keys -= 1;
        }
        fn pump(&mut self) -> bool {
            self.pumps.set(self.pumps.get() + 1);
            false
        }
        fn wake_in(&self) -> Option<Duration> {
            self.wake
        }
        fn moving(&self) -> bool {
            false
        }
        fn over(&self) -> Option<Ending> {
            (self.keys == 0).then_some(Ending::Quit)
        }
    }

    fn key() -> Event {
        Event::Key(KeyEvent::new(KeyCode::Char('x'), KeyModifiers::NONE))
    }

    #[test]
    fn rings_coalesce_and_an_idle_loop_draws_only_for_a_key() {
        let events = Events::default();
        let ring = events.ring();
        for _ in 0..50 {
            ring();
        }
        let tx = events.sender();
        let mut driver = Counting {
            keys: 2,
            pumps: Cell::new(0),
            drawn: Cell::new(0),
            ticks: 0,
            wake: None,
        };
        let sender = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(150));
            tx.send(key()).unwrap();
            std::thread::sleep(Duration::from_millis(50));
            tx.send(key()).unwrap();
        });
        let mut terminal = Terminal::new(TestBackend::new(20, 5)).unwrap();
        let ending = run(&mut terminal, &mut driver, &events, || false).unwrap();
        sender.join().unwrap();
        assert_eq!(ending, Ending::Quit);
        // The loop takes what came before it listened, then fifty rings make one wake and
        // two keys two turns; the screen is drawn at the start and after each key, not
        // while it waited.
        assert_eq!(driver.pumps.get(), 4);
        assert_eq!(driver.drawn.get(), 3);
        assert!(driver.ticks >= 140, "{} ms told", driver.ticks);
    }

    #[test]
    fn a_driver_is_woken_when_it_asks_and_the_loop_ends_on_a_hang_up() {
        let events = Events::default();
        let tx = events.sender();
        let mut driver = Counting {
            keys: 1,
            pumps: Cell::new(0),
            drawn: Cell::new(0),
            ticks: 0,
            wake: Some(Duration::from_millis(20)),
        };
        let sender = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(200));
            tx.send(Event::HungUp).unwrap();
        });
        let mut terminal = Terminal::new(TestBackend::new(20, 5)).unwrap();
        let ending = run(&mut terminal, &mut driver, &events, || false).unwrap();
        sender.join().unwrap();
        assert_eq!(ending, Ending::HungUp);
        let pumps = driver.pumps.get();
        assert!(
            (5..=11).contains(&pumps),
            "{pumps} wakes in 200 ms at 20 ms"
        );
        assert_eq!(
            driver.drawn.get(),
            1,
            "nothing changed, nothing drawn again"
        );
    }

    /// Where the keys and the reply that arrive during the first draw come from.
    type Arriving = Option<(Sender<Event>, Box<dyn Fn()>)>;

    /// Records the order of keys and pumps; while its first screen is drawn, a reply and
    /// then two keys arrive.
    struct Ordered {
        log: Vec<&'static str>,
        arriving: Cell<Arriving>,
    }

    impl Driver for Ordered {
        fn draw(&self, _: &mut Frame) {
            if let Some((keys, ring)) = self.arriving.take() {
                ring();
                keys.send(key()).unwrap();
                keys.send(key()).unwrap();
            }
        }
        fn key(&mut self, _: KeyEvent) {
            self.log.push("key");
        }
        fn pump(&mut self) -> bool {
            self.log.push("pump");
            false
        }
        fn wake_in(&self) -> Option<Duration> {
            None
        }
        fn moving(&self) -> bool {
            false
        }
        fn over(&self) -> Option<Ending> {
            (self.log.iter().filter(|e| **e == "key").count() == 2).then_some(Ending::Quit)
        }
    }

    #[test]
    fn keys_that_came_with_news_are_the_keys_of_the_screen_before_it() {
        let events = Events::default();
        let mut driver = Ordered {
            log: Vec::new(),
            arriving: Cell::new(Some((events.sender(), Box::new(events.ring())))),
        };
        let mut terminal = Terminal::new(TestBackend::new(20, 5)).unwrap();
        run(&mut terminal, &mut driver, &events, || false).unwrap();
        // What came before the loop, then both keys before the reply is taken.
        assert_eq!(driver.log, ["pump", "key", "key", "pump"]);
    }

    #[test]
    fn a_readable_socket_rings_once_until_rearmed() {
        use std::io::Write;
        use std::os::unix::net::UnixStream;
        let (mut a, b) = UnixStream::pair().unwrap();
        let events = Events::default();
        let rearm = watch_readable(OwnedFd::from(b.try_clone().unwrap()), events.ring()).unwrap();
        a.write_all(b"x").unwrap();
        assert_eq!(events.next(Some(Duration::from_secs(5))), Some(Event::Wake));
        // Not read yet and not rearmed: no second ring.
        assert_eq!(events.next(Some(Duration::from_millis(100))), None);
        rearm.done();
        // Still unread: it rings again.
        assert_eq!(events.next(Some(Duration::from_secs(5))), Some(Event::Wake));
        drop(b);
    }
}
