//! One terminal's connection, as the host holds it: a reader thread that turns its bytes
//! into messages (or the reason it was dropped), and a writer thread fed by a bounded
//! queue, so a client that stops reading never blocks the host or the others. And the
//! client's end: [`Connection`].

use std::collections::HashMap;
use std::io::{self, Read, Write};
use std::net::Shutdown;
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::mpsc::{sync_channel, Sender, SyncSender, TrySendError};
use std::sync::{Arc, Mutex, TryLockError};
use std::time::{Duration, Instant};

use super::access::Peer;
use super::bell::Bell;
use super::frame::{encode, Decoder, FrameError};
use super::protocol::{ToClient, ToHost};

/// Messages a client may fall behind by before it is disconnected.
pub const QUEUE: usize = 64;
/// How long a client may leave half a message unfinished.
pub const PARTIAL_LIMIT: Duration = Duration::from_secs(10);
/// How long one write to a client may take.
const WRITE_LIMIT: Duration = Duration::from_secs(5);

pub type ClientId = u64;

/// What a connection's reader reports to the host.
#[derive(Debug)]
pub enum Incoming {
    /// A peer that passed the credential rule.
    Connected(ClientId, Link, Peer),
    /// A peer that did not pass the credential rule or found no place at the gate (it was
    /// told and disconnected): why, for the record.
    Denied(Peer, String),
    Message(ClientId, ToHost),
    /// The client hung up between messages.
    Closed(ClientId),
    /// The client sent something unreadable (or stalled mid-message): why.
    Broken(ClientId, String),
}

/// The host's queue of what connections report: each report queued rings the host's
/// [`Bell`], so that its loop sleeps until there is one.
#[derive(Debug, Clone)]
pub struct Reports {
    queue: Sender<Incoming>,
    bell: Bell,
}

impl Reports {
    pub fn new(queue: Sender<Incoming>, bell: Bell) -> Self {
        Reports { queue, bell }
    }

    /// Queues a report and rings; `false` once the host has stopped listening.
    pub fn send(&self, report: Incoming) -> bool {
        let sent = self.queue.send(report).is_ok();
        self.bell.ring();
        sent
    }
}

/// Every client's writing end, so that a process ended from outside (a signal, a
/// hang-up), whose host loop can no longer run, still tells each client why it goes.
#[derive(Debug, Clone, Default)]
pub struct Farewell(Arc<Mutex<HashMap<ClientId, Writer>>>);

impl Farewell {
    fn writers(&self) -> std::sync::MutexGuard<'_, HashMap<ClientId, Writer>> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub fn add(&self, id: ClientId, writer: Writer) {
        self.writers().insert(id, writer);
    }

    pub fn remove(&self, id: ClientId) {
        self.writers().remove(&id);
    }

    /// Tells every client `message` and hangs up on it, returning by `deadline` whatever
    /// the clients do (one thread each, so a client that stopped reading delays no other).
    /// Returns how many were told.
    pub fn say(&self, message: &ToClient, deadline: Instant) -> usize {
        let writers: Vec<Writer> = self.writers().drain().map(|(_, w)| w).collect();
        let (tx, rx) = std::sync::mpsc::channel();
        let mut asked = 0;
        for w in writers {
            let (tx, message) = (tx.clone(), message.clone());
            let spawned = std::thread::Builder::new()
                .name("tomteach-farewell".into())
                .spawn(move || {
                    let _ = tx.send(w.last_word(&message, deadline));
                });
            asked += usize::from(spawned.is_ok());
        }
        let mut told = 0;
        for _ in 0..asked {
            let left = deadline.saturating_duration_since(Instant::now());
            match rx.recv_timeout(left) {
                Ok(written) => told += usize::from(written),
                Err(_) => break,
            }
        }
        told
    }
}

/// The host's end of one client.
#[derive(Debug)]
pub struct Link {
    stream: UnixStream,
    out: Option<SyncSender<Vec<u8>>>,
    writer: Writer,
    /// Its place among the connections not yet attached, until it attaches.
    ticket: Option<Ticket>,
}

/// The writing end of a client's stream, shared by its writer thread (which holds it for
/// one whole message at a time, so messages are never interleaved) and the host's last
/// word when the process is ending ([`Writer::last_word`]).
#[derive(Debug, Clone)]
pub struct Writer(Arc<Mutex<UnixStream>>);

impl Writer {
    /// Writes `message` and hangs up, giving up at `deadline`: waiting for a message
    /// under way to finish, or for a client that stopped reading, never goes past it.
    /// Returns whether the message was written whole.
    pub fn last_word(&self, message: &ToClient, deadline: Instant) -> bool {
        let stream = loop {
            match self.0.try_lock() {
                Ok(s) => break s,
                Err(TryLockError::Poisoned(e)) => break e.into_inner(),
                Err(TryLockError::WouldBlock) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(2));
                }
                Err(TryLockError::WouldBlock) => return false,
            }
        };
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() || stream.set_write_timeout(Some(left)).is_err() {
            return false;
        }
        let written = (&*stream).write_all(&encode(message)).is_ok();
        let _ = stream.shutdown(Shutdown::Both);
        written
    }
}

/// Why a message could not be queued.
#[derive(Debug, PartialEq, Eq)]
pub enum SendError {
    /// The queue is full: the client stopped reading.
    Behind,
    Gone,
}

impl Link {
    /// Starts the writer and reader threads of an accepted stream and hands the link to
    /// the host (before the reader can report anything of it).
    pub fn open(
        id: ClientId,
        stream: UnixStream,
        peer: Peer,
        ticket: Ticket,
        to_host: Reports,
    ) -> io::Result<()> {
        let reader = stream.try_clone()?;
        let write_end = stream.try_clone()?;
        write_end.set_write_timeout(Some(WRITE_LIMIT))?;
        let writer = Writer(Arc::new(Mutex::new(write_end)));
        let (out, queue) = sync_channel::<Vec<u8>>(QUEUE);
        let w = writer.clone();
        std::thread::Builder::new()
            .name(format!("tomteach-client-{id}-out"))
            .spawn(move || {
                for bytes in queue {
                    let stream = w.0.lock().unwrap_or_else(|e| e.into_inner());
                    if (&*stream).write_all(&bytes).is_err() {
                        break;
                    }
                }
                let _ =
                    w.0.lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .shutdown(Shutdown::Write);
            })?;
        let link = Link {
            stream,
            out: Some(out),
            writer,
            ticket: Some(ticket),
        };
        if !to_host.send(Incoming::Connected(id, link, peer)) {
            return Ok(());
        }
        std::thread::Builder::new()
            .name(format!("tomteach-client-{id}-in"))
            .spawn(move || read_loop(id, reader, &to_host))?;
        Ok(())
    }

    /// Tells a peer it was refused and hangs up, without threads.
    pub fn refuse(mut stream: UnixStream, message: &ToClient) {
        let _ = stream.set_write_timeout(Some(WRITE_LIMIT));
        let _ = stream.write_all(&encode(message));
        let _ = stream.shutdown(Shutdown::Both);
    }

    /// The client has attached (to a seat, or as a watcher): it no longer counts among
    /// the connections that have not.
    pub fn attached(&mut self) {
        self.ticket = None;
    }

    /// Whether the client has attached.
    pub fn is_attached(&self) -> bool {
        self.ticket.is_none()
    }

    /// The writing end, for the host's last word.
    pub fn writer(&self) -> Writer {
        self.writer.clone()
    }

    /// Queues a message without waiting.
    pub fn send(&self, message: &ToClient) -> Result<(), SendError> {
        let out = self.out.as_ref().ok_or(SendError::Gone)?;
        match out.try_send(encode(message)) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(_)) => Err(SendError::Behind),
            Err(TrySendError::Disconnected(_)) => Err(SendError::Gone),
        }
    }

    /// Sends what is queued (and `last`, if there is room), then closes.
    pub fn close(mut self, last: Option<&ToClient>) {
        if let Some(m) = last {
            let _ = self.send(m);
        }
        self.out = None;
        let _ = self.stream.shutdown(Shutdown::Read);
    }

    /// Closes at once, dropping what is queued (a client too far behind).
    pub fn cut(self) {
        let _ = self.stream.shutdown(Shutdown::Both);
    }
}

/// Reads a client's messages until it hangs up, sends something unreadable, or leaves
/// half a message unfinished for [`PARTIAL_LIMIT`]. Between messages it blocks without a
/// timeout (the host wakes it by shutting the stream down when it drops the client); only
/// while a message is unfinished does its read have a deadline.
fn read_loop(id: ClientId, mut stream: UnixStream, to_host: &Reports) {
    let mut decoder = Decoder::new();
    let mut partial_since: Option<Instant> = None;
    let mut timeout: Option<Duration> = None;
    let mut chunk = [0u8; 8192];
    loop {
        let report = match decoder.message::<ToHost>() {
            Ok(Some(m)) => Some(Incoming::Message(id, m)),
            Ok(None) => None,
            Err(e) => Some(Incoming::Broken(id, e.to_string())),
        };
        if let Some(report) = report {
            // The next unfinished message has its own deadline.
            partial_since = None;
            let last = !matches!(report, Incoming::Message(..));
            if !to_host.send(report) || last {
                return;
            }
            continue;
        }
        if !decoder.partial() {
            partial_since = None;
        } else if partial_since.is_none() {
            partial_since = Some(Instant::now());
        }
        let left = partial_since.map(|since| {
            PARTIAL_LIMIT
                .saturating_sub(since.elapsed())
                .max(Duration::from_millis(1))
        });
        if left != timeout {
            if stream.set_read_timeout(left).is_err() {
                let _ = to_host.send(Incoming::Closed(id));
                return;
            }
            timeout = left;
        }
        let report = match stream.read(&mut chunk) {
            Ok(0) if decoder.partial() => Incoming::Broken(id, FrameError::Truncated.to_string()),
            Ok(0) => Incoming::Closed(id),
            Ok(n) => {
                decoder.push(&chunk[..n]);
                continue;
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                if partial_since.is_some_and(|since| since.elapsed() < PARTIAL_LIMIT) {
                    continue;
                }
                Incoming::Broken(id, "half a message, then silence".into())
            }
            Err(_) => Incoming::Closed(id),
        };
        let _ = to_host.send(report);
        return;
    }
}

#[derive(Debug, Default)]
struct Counts {
    per_uid: HashMap<u32, usize>,
    total: usize,
}

/// The connections not yet attached, counted as the acceptor admits them and as the host
/// attaches or drops them (each holds a [`Ticket`]).
#[derive(Debug, Clone, Default)]
pub struct Gate(Arc<Mutex<Counts>>);

/// No place at the [`Gate`]: `waiting` connections of the uid, or in all, have not
/// joined yet.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Crowded {
    #[error("too many connections of uid {uid} that have not joined yet ({waiting}); try again in a moment")]
    PerUid { uid: u32, waiting: usize },
    #[error("too many connections that have not joined yet ({waiting}); try again in a moment")]
    Total { waiting: usize },
}

impl Crowded {
    /// The `refused` message's code.
    pub fn code(&self) -> &'static str {
        "too_many_waiting"
    }
}

/// One unattached connection's place at the [`Gate`], given back when it is dropped.
#[derive(Debug)]
pub struct Ticket {
    gate: Gate,
    uid: u32,
}

impl Gate {
    fn counts(&self) -> std::sync::MutexGuard<'_, Counts> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A place for one more unattached connection of `uid`, or why there is none: at most
    /// `per_uid` of one uid, `total` in all.
    pub fn admit(&self, uid: u32, per_uid: usize, total: usize) -> Result<Ticket, Crowded> {
        let mut c = self.counts();
        let mine = c.per_uid.get(&uid).copied().unwrap_or(0);
        if mine >= per_uid {
            return Err(Crowded::PerUid { uid, waiting: mine });
        }
        if c.total >= total {
            return Err(Crowded::Total { waiting: c.total });
        }
        *c.per_uid.entry(uid).or_default() += 1;
        c.total += 1;
        Ok(Ticket {
            gate: self.clone(),
            uid,
        })
    }

    /// Unattached connections now (all uids).
    pub fn unattached(&self) -> usize {
        self.counts().total
    }
}

impl Drop for Ticket {
    fn drop(&mut self) {
        let mut c = self.gate.counts();
        c.total = c.total.saturating_sub(1);
        if let Some(n) = c.per_uid.get_mut(&self.uid) {
            *n = n.saturating_sub(1);
            if *n == 0 {
                c.per_uid.remove(&self.uid);
            }
        }
    }
}

/// A terminal's connection to a host.
#[derive(Debug)]
pub struct Connection {
    stream: UnixStream,
    decoder: Decoder,
}

/// What waiting for the host brought.
#[derive(Debug, PartialEq)]
pub enum Received {
    Message(ToClient),
    /// Nothing within the wait.
    Nothing,
    /// The host closed the connection.
    Closed,
}

impl Connection {
    pub fn connect(path: &Path) -> io::Result<Self> {
        Ok(Connection {
            stream: UnixStream::connect(path)?,
            decoder: Decoder::new(),
        })
    }

    pub fn send(&mut self, message: &ToHost) -> io::Result<()> {
        self.stream.write_all(&encode(message))
    }

    /// The socket, to wait on beside the terminal (`poll`). A message already read whole
    /// waits in the decoder, so wait on it only after [`Connection::recv`] found nothing.
    pub fn fd(&self) -> std::os::fd::BorrowedFd<'_> {
        use std::os::fd::AsFd;
        self.stream.as_fd()
    }

    /// The raw stream (for tests that send bytes no client would).
    pub fn stream(&mut self) -> &mut UnixStream {
        &mut self.stream
    }

    /// The next message, waiting at most `wait`.
    pub fn recv(&mut self, wait: Duration) -> Result<Received, FrameError> {
        if let Some(m) = self.decoder.message()? {
            return Ok(Received::Message(m));
        }
        self.stream
            .set_read_timeout(Some(wait.max(Duration::from_millis(1))))?;
        match self.decoder.read(&mut self.stream) {
            Ok(Some(m)) => Ok(Received::Message(m)),
            Ok(None) => Ok(Received::Closed),
            Err(FrameError::Io(e))
                if matches!(
                    e.kind(),
                    io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                ) =>
            {
                Ok(Received::Nothing)
            }
            Err(FrameError::Io(e)) if e.kind() == io::ErrorKind::ConnectionReset => {
                Ok(Received::Closed)
            }
            Err(e) => Err(e),
        }
    }
}
