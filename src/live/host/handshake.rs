//! A connection's life at the host: its hello (a seat, a watcher, the list), the hello
//! timeout, the heartbeat that detaches a client gone silent, the watchers' screens and the
//! experimenter freeing a seat.

use std::time::Instant;

use super::{Holder, Host};
use crate::live::acceptor::Limits;
use crate::live::conn::ClientId;
use crate::live::protocol::{resolve_seat, SeatScreen, ToClient, Want, VERSION};
use crate::live::record::{clock, now_ms, Record};
use crate::sim::session::Viewer;

/// Why a client that stopped answering was detached (the host record's `why`).
pub const TIMED_OUT: &str = "timed out";

/// What the participant of a seat the experimenter freed is told.
pub const FREED: &str = "the experimenter freed this seat; join again to take it back";

/// When a connection came, was last heard from, and was last pinged.
#[derive(Debug, Clone, Copy)]
pub struct Alive {
    since: Instant,
    heard: Instant,
    pinged: Instant,
}

impl Alive {
    pub fn new() -> Self {
        let now = Instant::now();
        Alive {
            since: now,
            heard: now,
            pinged: now,
        }
    }

    /// A message came from it.
    pub fn heard(&mut self) {
        self.heard = Instant::now();
    }

    /// When [`Host::keep_alive`] next has something to do for it: drop it for want of a
    /// hello, or (attached) ping it or detach it as silent.
    pub fn due(&self, attached: bool, limits: Limits) -> Instant {
        if attached {
            (self.heard + limits.heartbeat).min(self.pinged + limits.ping_every())
        } else {
            self.since + limits.hello
        }
    }
}

impl Host {
    pub(super) fn hello(&mut self, id: ClientId, want: Want) -> bool {
        let roster = self.roster();
        let (wanted, take_over) = match want {
            Want::List => {
                let message = ToClient::Roster {
                    session: self.options.name.clone(),
                    seats: roster,
                };
                self.drop_client(id, "listed", Some(message));
                return false;
            }
            Want::Watch => return self.watch(id),
            Want::Seat { seat, take_over } => (seat, take_over),
        };
        let seat = match resolve_seat(&self.joinable(roster.clone()), &wanted) {
            Ok(s) => s,
            Err(no) => return self.refuse_hello(id, no.code(), no.to_string()),
        };
        if let Some(holder) = self.holders[seat] {
            if !take_over {
                let who = roster[seat].attached.clone();
                let reason = match who {
                    Some(a) => format!(
                        "seat {} is held by uid {}{} since {} (join with --take-over to replace it)",
                        roster[seat].name,
                        a.uid,
                        a.pid.map_or(String::new(), |p| format!(", pid {p}")),
                        clock(a.since_ms)
                    ),
                    None => format!("seat {} is held", roster[seat].name),
                };
                return self.refuse_hello(id, "seat_held", reason);
            }
            let old = holder.client;
            self.holders[seat] = None;
            let peer = self.clients[&id].peer.clone();
            self.record(Record::TakenOver {
                seat,
                uid: peer.uid,
                pid: peer.pid,
            });
            self.drop_client(
                old,
                "taken over",
                Some(ToClient::Ended {
                    message: format!(
                        "another terminal took over seat {}",
                        self.view.seats[seat].name
                    ),
                }),
            );
        }
        self.holders[seat] = Some(Holder {
            client: id,
            since_ms: now_ms(),
        });
        self.seat_taken(seat);
        let peer = self.clients[&id].peer.clone();
        self.record(Record::Attached {
            seat,
            uid: peer.uid,
            pid: peer.pid,
        });
        if let Some(c) = self.clients.get_mut(&id) {
            c.seat = Some(seat);
            c.link.attached();
        }
        self.showings.attached(seat, &self.view);
        self.send_to(
            id,
            &ToClient::Welcome {
                version: VERSION,
                session: self.options.name.clone(),
                seat,
                scenario: Box::new(self.scenario.clone()),
            },
        );
        true
    }

    /// A hello refused: recorded, the client told and disconnected.
    fn refuse_hello(&mut self, id: ClientId, code: &str, reason: String) -> bool {
        let uid = self.clients[&id].peer.uid;
        self.record(Record::Refused {
            seat: None,
            uid,
            why: reason.clone(),
        });
        self.drop_client(id, "refused", Some(ToClient::refused(code, reason)));
        false
    }

    /// How many watchers are attached.
    pub fn watchers(&self) -> usize {
        self.clients.values().filter(|c| c.watching).count()
    }

    /// A watcher's hello: only a demo session has watchers, and only so many.
    fn watch(&mut self, id: ClientId) -> bool {
        if !self.options.demo {
            return self.refuse_hello(
                id,
                "not_a_classroom",
                "this session is a study (--clients study): only a classroom session (tomteach host --clients demo) can be watched"
                    .into(),
            );
        }
        let max = self.options.max_watchers;
        if self.watchers() >= max {
            return self.refuse_hello(
                id,
                "too_many_watchers",
                format!(
                    "this session already has its {max} watchers (tomteach host --max-watchers)"
                ),
            );
        }
        let peer = self.clients[&id].peer.clone();
        self.record(Record::Watching {
            uid: peer.uid,
            pid: peer.pid,
        });
        if let Some(c) = self.clients.get_mut(&id) {
            c.watching = true;
            c.link.attached();
        }
        self.send_to(
            id,
            &ToClient::Watching {
                version: VERSION,
                session: self.options.name.clone(),
                scenario: Box::new(self.scenario.clone()),
            },
        );
        true
    }

    /// What a watcher is shown: what a demo client sees, with no hand-off card of its own.
    pub fn watch_screen(&self) -> SeatScreen {
        SeatScreen {
            view: self.view.seen_by(Viewer::Everyone),
            visible: self.shown.visible(&self.view, Viewer::Everyone),
            handoff: false,
            paused: self.paused,
            page: None,
        }
    }

    /// Sends every watcher the session's screen, if it changed.
    pub(super) fn send_watch_screens(&mut self) {
        let watchers: Vec<ClientId> = self
            .clients
            .iter()
            .filter(|(_, c)| c.watching)
            .map(|(id, _)| *id)
            .collect();
        if watchers.is_empty() {
            return;
        }
        let screen = self.watch_screen();
        for id in watchers {
            let Some(c) = self.clients.get_mut(&id) else {
                continue;
            };
            if c.last.as_ref() == Some(&screen) {
                continue;
            }
            c.last = Some(screen.clone());
            self.send_to(
                id,
                &ToClient::Screen {
                    screen: Box::new(screen.clone()),
                },
            );
        }
    }

    /// The hello timeout and the heartbeat: a connection that has not said hello in time is
    /// dropped; an attached one that has not been heard from within the heartbeat timeout
    /// is detached (its seat freed, `timed out`); the others are pinged every third of it.
    pub(super) fn keep_alive(&mut self) {
        let limits = self.options.limits;
        let mut late = Vec::new();
        let mut silent = Vec::new();
        let mut ping = Vec::new();
        for (id, c) in &self.clients {
            if !c.link.is_attached() {
                if c.alive.since.elapsed() >= limits.hello {
                    late.push(*id);
                }
            } else if c.alive.heard.elapsed() >= limits.heartbeat {
                silent.push(*id);
            } else if c.alive.pinged.elapsed() >= limits.ping_every() {
                ping.push(*id);
            }
        }
        for id in late {
            let why = format!("no hello within {} s", limits.hello.as_secs_f64());
            self.drop_client(id, &why.clone(), Some(ToClient::Error { message: why }));
        }
        let freed = !silent.is_empty();
        for id in silent {
            self.drop_client(id, TIMED_OUT, None);
        }
        for id in ping {
            if let Some(c) = self.clients.get_mut(&id) {
                c.alive.pinged = Instant::now();
            }
            self.send_to(id, &ToClient::Ping);
        }
        if freed {
            self.send_screens();
        }
    }

    /// The experimenter frees seat `seat`: its terminal (if any) is told and disconnected,
    /// and the seat is free for its participant to join again. Returns whether a terminal
    /// held it.
    pub fn free_seat(&mut self, seat: usize) -> bool {
        let Some(holder) = self.holders.get(seat).copied().flatten() else {
            return false;
        };
        self.drop_client(
            holder.client,
            "freed by the experimenter",
            Some(ToClient::Ended {
                message: FREED.into(),
            }),
        )
    }
}
