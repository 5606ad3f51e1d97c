//! Taking connections: a thread blocked in `accept` (it costs nothing while nobody
//! connects, and is woken to stop by shutting the listening socket down), the credential
//! rule applied to each peer, and a cap on the connections that have not yet attached.
//!
//! A connection costs the host two threads from the moment it is accepted, and one that
//! never says hello would hold them for ever; so until a connection has attached (to a
//! seat, or as a watcher) it holds a [`Ticket`](super::conn::Ticket) of the [`Gate`], which admits at most
//! [`Limits::unattached_per_uid`] such connections per uid and [`Limits::unattached`] in
//! all (the gate and its tickets are `conn`'s), and the host drops a connection that has not said hello within [`Limits::hello`].
//! Attached participants and watchers hold no ticket: a shared lab account is one uid for
//! everyone in the room.

use std::os::unix::net::UnixListener;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use super::access::{peer_of, Access};
use super::conn::{ClientId, Gate, Incoming, Link, Reports};
use super::protocol::ToClient;

/// How long a host waits on its connections, and how many unattached ones it takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// A connection that has not said hello within this is dropped.
    pub hello: Duration,
    /// An attached client (or watcher) that has not been heard from within this is
    /// detached, its seat freed (`timed out`); the host pings it every third of it.
    pub heartbeat: Duration,
    /// Connections not yet attached, per uid.
    pub unattached_per_uid: usize,
    /// Connections not yet attached, in all.
    pub unattached: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            // Longer than a message may stay unfinished (`conn::PARTIAL_LIMIT`), so that a
            // client that stalls mid-hello is told that, the more precise of the two.
            hello: Duration::from_secs(15),
            heartbeat: Duration::from_secs(30),
            unattached_per_uid: 16,
            unattached: 64,
        }
    }
}

impl Limits {
    /// How often an attached client is pinged.
    pub fn ping_every(&self) -> Duration {
        self.heartbeat / 3
    }
}

/// The accepting thread; stopped (and woken) when dropped or by [`Acceptor::stop`].
#[derive(Debug)]
pub struct Acceptor {
    listener: UnixListener,
    stop: Arc<AtomicBool>,
}

impl Acceptor {
    /// Accepts connections on `listener` until stopped: each peer is checked against the
    /// credential rule and the [`Gate`]; one that passes gets its threads and is handed to
    /// the host, one that does not is told why (and the host hears of it, to record it).
    pub fn spawn(
        listener: UnixListener,
        access: Access,
        limits: Limits,
        gate: Gate,
        to_host: Reports,
    ) -> std::io::Result<Self> {
        listener.set_nonblocking(false)?;
        let stop = Arc::new(AtomicBool::new(false));
        let acceptor = Acceptor {
            listener: listener.try_clone()?,
            stop: Arc::clone(&stop),
        };
        std::thread::Builder::new()
            .name("tomteach-accept".into())
            .spawn(move || {
                let mut next: ClientId = 0;
                while !stop.load(Ordering::SeqCst) {
                    let stream = match listener.accept() {
                        Ok((stream, _)) => stream,
                        // Out of descriptors and the like: wait, rather than spin, until
                        // some are given back.
                        Err(_) if !stop.load(Ordering::SeqCst) => {
                            std::thread::sleep(Duration::from_millis(50));
                            continue;
                        }
                        Err(_) => break,
                    };
                    if stop.load(Ordering::SeqCst) {
                        break;
                    }
                    let Ok(peer) = peer_of(&stream) else {
                        continue;
                    };
                    next += 1;
                    // `None`: this user may not join at all.
                    let admitted = if access.admits(&peer) {
                        gate.admit(peer.uid, limits.unattached_per_uid, limits.unattached)
                            .map_err(Some)
                    } else {
                        Err(None)
                    };
                    match admitted {
                        Ok(ticket) => {
                            let _ = Link::open(next, stream, peer, ticket, to_host.clone());
                        }
                        Err(Some(crowded)) => {
                            let reason = crowded.to_string();
                            Link::refuse(
                                stream,
                                &ToClient::refused(crowded.code(), reason.clone()),
                            );
                            let _ = to_host.send(Incoming::Denied(peer, reason));
                        }
                        Err(None) => {
                            let reason = "this user may not join this session";
                            Link::refuse(stream, &ToClient::refused("not_permitted", reason));
                            let _ = to_host.send(Incoming::Denied(peer, "credentials".into()));
                        }
                    }
                }
            })?;
        Ok(acceptor)
    }

    /// Stops accepting: the thread blocked in `accept` is woken by shutting the listening
    /// socket down (Linux returns `EINVAL` from `accept` then) and ends.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
        let _ = rustix::net::shutdown(&self.listener, rustix::net::Shutdown::Read);
    }
}

impl Drop for Acceptor {
    fn drop(&mut self) {
        self.stop();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::live::conn::Crowded;

    #[test]
    fn a_stopped_acceptor_wakes_from_accept_and_ends() {
        let tmp = tempfile::tempdir().unwrap();
        let listener = UnixListener::bind(tmp.path().join("s.sock")).unwrap();
        let (tx, rx) = std::sync::mpsc::channel();
        let acceptor = Acceptor::spawn(
            listener,
            Access::owner_only(),
            Limits::default(),
            Gate::default(),
            Reports::new(tx, crate::live::bell::Bell::default()),
        )
        .unwrap();
        // It blocks in accept: nothing comes while nobody connects.
        assert!(rx.recv_timeout(Duration::from_millis(200)).is_err());
        acceptor.stop();
        // The thread ends (and drops its sender) at once.
        assert_eq!(
            rx.recv_timeout(Duration::from_secs(2)).unwrap_err(),
            std::sync::mpsc::RecvTimeoutError::Disconnected
        );
    }

    #[test]
    fn the_gate_counts_unattached_connections_per_uid_and_in_all() {
        let limits = Limits {
            unattached_per_uid: 2,
            unattached: 3,
            ..Limits::default()
        };
        let gate = Gate::default();
        let admit = |uid| gate.admit(uid, limits.unattached_per_uid, limits.unattached);
        let a1 = admit(1000).unwrap();
        let a2 = admit(1000).unwrap();
        let e = admit(1000).unwrap_err();
        assert_eq!(
            e,
            Crowded::PerUid {
                uid: 1000,
                waiting: 2
            }
        );
        assert!(e.to_string().contains("uid 1000"), "{e}");
        let b1 = admit(1001).unwrap();
        let e = admit(1002).unwrap_err();
        assert_eq!(e, Crowded::Total { waiting: 3 });
        assert!(e.to_string().contains("too many connections"), "{e}");
        assert_eq!(gate.unattached(), 3);
        drop(a1);
        assert!(admit(1000).is_ok(), "a place given back is taken again");
        drop((a2, b1));
        assert_eq!(gate.unattached(), 0);
    }
}
