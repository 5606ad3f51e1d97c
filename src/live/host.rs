//! The host: it owns the session (through the [`Worker`], which autosaves) and every
//! connection to it. Clients send actions ([`Intent`]s), never state; each goes to the
//! session's rulebook for the seat the connection holds ([`Actor::Seat`]), whose typed
//! refusal goes back to that client alone, and the host sends every attached seat its
//! own view ([`SeatScreen`], computed by `sim` for that seat) whenever it changes. In
//! study mode nothing of another seat's queries, answers, statements or model error is
//! ever sent to a seat's terminal.
//!
//! [`Host::pump`] does one round of work (accepted connections, messages, the worker's
//! replies, a simulated seat's step) and is called in a loop by whoever shows the
//! experimenter's overview, or by a test. Connections are taken by the
//! [`Acceptor`]; a connection's hello, its hello timeout, the
//! heartbeat and the watchers are in `handshake`.

use std::collections::{HashMap, VecDeque};
use std::path::PathBuf;
use std::sync::mpsc::{channel, Receiver};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::acceptor::{Acceptor, Limits};
use super::access::{Access, Peer};
use super::bell::Bell;
use super::conn::{ClientId, Farewell, Gate, Incoming, Link, Reports, SendError};
use super::overview::waiting_for;
use super::protocol::{
    Attachment, EmdProgress, SeatScreen, SeatStatus, ToClient, ToHost, PROGRESS_EVERY, VERSION,
};
use super::record::{now_ms, HostLog, Record};
use super::showing::Showings;
use super::socket::Listening;
pub use super::study::StudyOverview;
use super::study::TeamRun;
use super::worker::{Command, Reply, SaveFailed, Worker};
use crate::core::reduction::EmdMeter;
use crate::sim::scenario::Scenario;
use crate::sim::session::{
    Actor, Intent, Pacing, Reveal, SeatKind, SessionView, Shown, Viewer, Visible,
};

mod handshake;
mod screens;
mod team;

/// How a host runs.
#[derive(Debug, Clone)]
pub struct HostOptions {
    /// The session's name (its socket is `NAME.sock`).
    pub name: String,
    /// `--clients demo`: every terminal sees everything (a classroom); else study mode.
    pub demo: bool,
    pub access: Access,
    /// Milliseconds between a simulated seat's steps.
    pub pace_ms: u64,
    /// Where attaches, detaches and refusals are recorded (JSON Lines), if anywhere.
    pub log: Option<PathBuf>,
    /// `--max-watchers`: read-only viewers of a `--clients demo` session.
    pub max_watchers: usize,
    /// The hello and heartbeat timeouts and the cap on connections not yet attached.
    pub limits: Limits,
}

struct Client {
    link: Link,
    peer: Peer,
    /// The seat it holds, once its hello was accepted.
    seat: Option<usize>,
    /// The last screen sent, so only changes are sent.
    last: Option<SeatScreen>,
    /// A read-only viewer (no seat).
    watching: bool,
    /// When it connected, was last heard from and last pinged.
    alive: handshake::Alive,
    /// Whether its belief map is on screen, and whether it takes patches
    /// ([`ToHost::Shows`]).
    map: bool,
    patches: bool,
}

/// Who holds a seat.
#[derive(Debug, Clone, Copy)]
struct Holder {
    client: ClientId,
    since_ms: u64,
}

/// What a host is doing, for the experimenter's overview.
#[derive(Debug, Clone, PartialEq)]
pub struct Overview {
    pub view: SessionView,
    pub visible: Visible,
    pub seats: Vec<SeatStatus>,
    /// "waiting for Ana — not connected", when a person's step waits; "computing Ana's
    /// step" (with a full-belief EMD's progress) once they have acted.
    pub waiting: Option<String>,
    pub paused: bool,
    /// In a study: where the team is and each participant's page.
    pub study: Option<StudyOverview>,
}

pub struct Host {
    options: HostOptions,
    scenario: Scenario,
    listening: Option<Listening>,
    acceptor: Acceptor,
    worker: Worker,
    view: SessionView,
    shown: Shown,
    holders: Vec<Option<Holder>>,
    /// When each seat's query was first shown (response times across a reconnect).
    showings: Showings,
    clients: HashMap<ClientId, Client>,
    incoming: Receiver<Incoming>,
    /// Who sent each command in flight (`None` for the host's own), oldest first.
    sent_by: VecDeque<Option<ClientId>>,
    paused: bool,
    /// When a simulated seat's next step is due, and when that was last counted.
    pacing: Pacing,
    paced_at: Instant,
    log: HostLog,
    ended: bool,
    farewell: Farewell,
    /// Where the worker's full-belief EMDs report (the app's, [`Host::relay_emd`]).
    emd_meter: Option<Arc<EmdMeter>>,
    /// The client last told of a full-belief EMD under way, and when.
    progress_sent: Option<(ClientId, Instant)>,
    /// What study mode shows a seat of the learner ([`Host::reveal`]).
    reveal: Reveal,
    /// Counts the changes to what the session shows ([`Host::generation`]).
    generation: u64,
    /// Rung by the connections when they report ([`Host::ring_with`]).
    bell: Bell,
    /// A study's team, whose walk decides every participant's action first
    /// ([`Host::run_team`]).
    team: Option<TeamRun>,
    /// The block (its number) whose session the worker holds, in a study.
    held_block: Option<usize>,
    /// In a study: which participants are away, and whose seat a simulated teacher covers.
    absences: team::Absences,
}

/// How long the end waits for its last word to every client ([`Host::end`]).
const FAREWELL_WAIT: Duration = Duration::from_secs(1);

/// What every client is told when the session ends, by whatever means.
pub fn ended_message(saved: bool) -> &'static str {
    if saved {
        "the session ended and was saved; the experimenter can resume it"
    } else {
        "the session ended; the experimenter can resume it from its last autosave"
    }
}

impl Host {
    /// Starts hosting the session `worker` owns on `listening`; `view` is the session as it
    /// stands and `shown` what its history has shown ([`Shown::absorb`]).
    pub fn start(
        options: HostOptions,
        listening: Listening,
        worker: Worker,
        scenario: Scenario,
        view: SessionView,
        mut shown: Shown,
    ) -> std::io::Result<Self> {
        shown.flash = None;
        let (to_host, incoming) = channel();
        let bell = Bell::default();
        let acceptor = Acceptor::spawn(
            listening.listener.try_clone()?,
            options.access,
            options.limits,
            Gate::default(),
            Reports::new(to_host, bell.clone()),
        )?;
        let seats = view.seats.len();
        let names = view.seats.iter().map(|s| s.name.clone()).collect();
        let log = HostLog::open(options.log.as_deref()).with_seat_names(names);
        let mut host = Host {
            options,
            scenario,
            listening: Some(listening),
            acceptor,
            worker,
            view,
            shown,
            holders: vec![None; seats],
            showings: Showings::new(seats),
            clients: HashMap::new(),
            incoming,
            sent_by: VecDeque::new(),
            paused: false,
            pacing: Pacing::default(),
            paced_at: Instant::now(),
            log,
            ended: false,
            farewell: Farewell::default(),
            emd_meter: None,
            progress_sent: None,
            reveal: Reveal::default(),
            generation: 0,
            bell,
            team: None,
            held_block: None,
            absences: team::Absences::default(),
        };
        host.record(Record::Hosting {
            name: host.options.name.clone(),
        });
        Ok(host)
    }

    pub fn view(&self) -> &SessionView {
        &self.view
    }

    /// What the session's events have shown (everything; the overview's).
    pub fn shown(&self) -> &Shown {
        &self.shown
    }

    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    pub fn ended(&self) -> bool {
        self.ended
    }

    pub fn busy(&self) -> bool {
        self.worker.in_flight() > 0
    }

    fn record(&mut self, record: Record) {
        self.log.write(now_ms(), &record);
    }

    /// The seats as `join --list` shows them.
    pub fn roster(&self) -> Vec<SeatStatus> {
        self.view
            .seats
            .iter()
            .zip(&self.holders)
            .map(|(s, h)| SeatStatus {
                name: s.name.clone(),
                kind: s.kind,
                attached: h.and_then(|h| {
                    let peer = &self.clients.get(&h.client)?.peer;
                    Some(Attachment {
                        uid: peer.uid,
                        pid: peer.pid,
                        since_ms: h.since_ms,
                    })
                }),
            })
            .collect()
    }

    /// Everything, for the experimenter.
    pub fn overview(&self) -> Overview {
        // While a study's pages are up the session waits for nobody: the seats' entries say
        // which page each participant is on.
        let waiting = (self.view.current_seat())
            .filter(|_| self.playing_block())
            .filter(|&s| self.view.seats[s].kind == SeatKind::Human)
            .map(|s| {
                let computing = (self.worker.in_flight() > 0).then(|| {
                    let run = self.emd_meter.as_ref().and_then(|m| m.current());
                    run.map(|r| EmdProgress::of(&r))
                });
                let (seat, attached) = (&self.view.seats[s].name, self.holders[s].is_some());
                waiting_for(seat, attached, self.view.handoff_read(s), computing)
            });
        Overview {
            view: self.view.clone(),
            visible: self.shown.visible(&self.view, Viewer::Everyone),
            seats: self.roster(),
            waiting,
            paused: self.paused,
            study: self.team.as_ref().map(|t| t.overview()),
        }
    }

    /// One round of work, waiting at most `wait` for a message: the messages that came,
    /// the worker's replies, a simulated seat's step, and the screens that changed.
    /// Returns whether the host is still running.
    pub fn pump(&mut self, wait: Duration) -> bool {
        if self.ended {
            return false;
        }
        let mut changed = false;
        self.count_pace();
        let mut next = self.incoming.recv_timeout(wait).ok();
        while let Some(m) = next {
            changed |= self.on_incoming(m);
            next = self.incoming.try_recv().ok();
        }
        while let Some(reply) = self.worker.try_recv() {
            changed |= self.on_reply(reply);
            if self.ended {
                return false;
            }
        }
        // Before the screens: a client hears that its run is over before its next screen.
        self.send_progress();
        self.dropouts();
        self.page_timeouts();
        self.step_simulated();
        self.keep_alive();
        if changed {
            self.generation += 1;
            self.send_screens();
            self.send_watch_screens();
        }
        !self.ended
    }

    /// What ringing the host's bell does: the worker rings it with every reply and the
    /// connections with every message, so whoever runs the host's loop waits for that (or
    /// for [`Host::wake_in`]) instead of looking.
    pub fn ring_with(&self, ring: impl Fn() + Clone + Send + Sync + 'static) {
        self.worker.bell().on_ring(ring.clone());
        self.bell.on_ring(ring);
    }

    /// How long the host has nothing to do unless a message or a reply comes: until a
    /// connection's hello or heartbeat is due, a simulated seat's step at the pace, or the
    /// next report of a full-belief EMD's progress; `None` when only a message can change
    /// anything.
    pub fn wake_in(&self) -> Option<Duration> {
        let limits = self.options.limits;
        let alive = (self.clients.values()).map(|c| c.alive.due(c.link.is_attached(), limits));
        let step = (self.may_step()).then(|| {
            self.paced_at + Duration::from_millis(self.pacing.due_in(self.options.pace_ms))
        });
        let progress =
            (self.busy() && self.emd_meter.is_some()).then(|| Instant::now() + PROGRESS_EVERY);
        let due = (alive.chain(step).chain(progress))
            .chain(self.dropout_due())
            .chain(self.page_timeout_due())
            .min()?;
        Some(due.saturating_duration_since(Instant::now()))
    }

    /// A number that changes whenever what the session shows changes (a step, a reply, a
    /// seat taken or freed), so that the experimenter's overview is drawn only then.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Whether the experimenter paused the simulated seats.
    pub fn paused(&self) -> bool {
        self.paused
    }

    /// Relays the full-belief EMDs reported to `meter` to the client whose step is being
    /// computed, as the host's own status line shows them ([`ToClient::Progress`]).
    pub fn relay_emd(&mut self, meter: Option<Arc<EmdMeter>>) {
        self.emd_meter = meter;
    }

    /// Tells the client whose action is being computed how far a full-belief EMD has got:
    /// when one starts or ends, and every [`PROGRESS_EVERY`] while it runs. Only that client:
    /// the others' terminals do not wait on it (and, in study mode, see nothing of another
    /// seat's step).
    fn send_progress(&mut self) {
        let Some(meter) = &self.emd_meter else {
            return;
        };
        let waiting = self.sent_by.front().copied().flatten();
        let now = waiting.and(meter.current()).map(|r| EmdProgress::of(&r));
        // The client last told of a run hears that it is over (or that its step is).
        if let Some((id, _)) = self.progress_sent {
            if now.is_none() || waiting != Some(id) {
                self.send_to(id, &ToClient::Progress { emd: None });
                self.progress_sent = None;
            }
        }
        let (Some(id), Some(emd)) = (waiting, now) else {
            return;
        };
        if self
            .progress_sent
            .is_none_or(|(_, at)| at.elapsed() >= PROGRESS_EVERY)
        {
            self.send_to(id, &ToClient::Progress { emd: Some(emd) });
            self.progress_sent = Some((id, Instant::now()));
        }
    }

    /// Whether a simulated seat's step could be played now: its round is up, nothing is
    /// computing and play is not paused.
    fn may_step(&self) -> bool {
        !self.paused && !self.busy() && self.view.awaits_simulated() && self.playing_block()
    }

    /// Counts the time since the pace was last counted, as the seats stood in it (it is
    /// counted before anything changes them: at the start of [`Host::pump`], and before a
    /// pause or a switch); returns whether a simulated step is due.
    fn count_pace(&mut self) -> bool {
        let ms = self.paced_at.elapsed().as_millis() as u64;
        self.paced_at += Duration::from_millis(ms);
        self.pacing.pass(ms, self.may_step(), self.options.pace_ms)
    }

    /// The seats changed (a step answered, a pause, a switch): the pace counts from now.
    fn restart_pace(&mut self) {
        self.count_pace();
        self.pacing.restart();
    }

    /// A simulated seat's step, at the pace ([`Pacing`]), when nothing is computing.
    fn step_simulated(&mut self) {
        if self.count_pace() {
            self.pacing.restart();
            self.command(None, Command::Act(Actor::Experimenter, Intent::Simulate));
        }
    }

    fn command(&mut self, from: Option<ClientId>, command: Command) {
        self.sent_by.push_back(from);
        self.worker.send(command);
    }

    fn on_reply(&mut self, reply: Reply) -> bool {
        let from = self.sent_by.pop_front().flatten();
        match reply {
            Reply::Update { events, view } => {
                self.view = *view;
                self.showings.note(&self.view);
                self.shown.absorb(&events, &self.view);
                self.pacing.restart();
                self.block_played();
                true
            }
            Reply::Refused {
                refusal,
                action,
                view,
            } => {
                self.view = *view;
                if let Some(id) = from {
                    let (seat, uid) = match self.clients.get(&id) {
                        Some(c) => (c.seat, c.peer.uid),
                        None => return true,
                    };
                    self.record(Record::Refused {
                        seat,
                        uid,
                        why: refusal.to_string(),
                    });
                    self.send_to(id, &ToClient::refusal(&refusal, Some(action)));
                }
                true
            }
            Reply::Error { message, view } => {
                self.view = *view;
                if let Some(id) = from {
                    self.send_to(id, &ToClient::refused("failed", message));
                }
                true
            }
            Reply::Score {
                direction,
                removed_mass,
                ..
            } => {
                if let Some(id) = from {
                    self.send_to(
                        id,
                        &ToClient::Score {
                            direction,
                            removed_mass,
                        },
                    );
                }
                false
            }
            Reply::Saved(_) => false,
            Reply::Failed(message) => {
                self.end(&format!("the session stopped: {message}"));
                false
            }
        }
    }

    fn on_incoming(&mut self, incoming: Incoming) -> bool {
        match incoming {
            Incoming::Connected(id, link, peer) => {
                self.farewell.add(id, link.writer());
                self.clients.insert(
                    id,
                    Client {
                        link,
                        peer,
                        seat: None,
                        last: None,
                        watching: false,
                        alive: handshake::Alive::new(),
                        map: false,
                        patches: false,
                    },
                );
                false
            }
            Incoming::Denied(peer, why) => {
                self.record(Record::Refused {
                    seat: None,
                    uid: peer.uid,
                    why,
                });
                false
            }
            Incoming::Message(id, message) => {
                if let Some(c) = self.clients.get_mut(&id) {
                    c.alive.heard();
                }
                self.on_message(id, message)
            }
            Incoming::Closed(id) => self.drop_client(id, "hung up", None),
            Incoming::Broken(id, why) => {
                let reply = ToClient::Error {
                    message: why.clone(),
                };
                self.drop_client(id, &why, Some(reply))
            }
        }
    }

    /// Removes a client, freeing its seat. Returns whether a seat was freed.
    fn drop_client(&mut self, id: ClientId, why: &str, last: Option<ToClient>) -> bool {
        let Some(client) = self.clients.remove(&id) else {
            return false;
        };
        self.farewell.remove(id);
        let seat = client.seat;
        if matches!(last, Some(ToClient::Error { .. })) || why.contains("behind") {
            self.record(Record::Dropped {
                seat,
                uid: client.peer.uid,
                why: why.to_string(),
            });
        }
        // A client too far behind, or silent, is not reading: what is queued is dropped.
        if why.contains("behind") || why == handshake::TIMED_OUT {
            client.link.cut();
        } else {
            client.link.close(last.as_ref());
        }
        match seat {
            Some(s) if self.holders[s].is_some_and(|h| h.client == id) => {
                self.holders[s] = None;
                self.record(Record::Detached {
                    seat: s,
                    why: why.to_string(),
                });
                self.seat_freed(s);
                true
            }
            _ => false,
        }
    }

    fn send_to(&mut self, id: ClientId, message: &ToClient) {
        let result = match self.clients.get(&id) {
            Some(c) => c.link.send(message),
            None => return,
        };
        match result {
            Ok(()) => {}
            Err(SendError::Behind) => {
                self.drop_client(id, "fell too far behind", None);
            }
            Err(SendError::Gone) => {
                self.drop_client(id, "hung up", None);
            }
        }
    }

    fn on_message(&mut self, id: ClientId, message: ToHost) -> bool {
        let Some(client) = self.clients.get(&id) else {
            return false;
        };
        let seat = client.seat;
        let uid = client.peer.uid;
        let (attached, watching) = (client.link.is_attached(), client.watching);
        match (message, seat) {
            (ToHost::Hello { .. }, _) if attached => {
                let why = "a second hello".to_string();
                self.drop_client(id, &why.clone(), Some(ToClient::Error { message: why }))
            }
            (ToHost::Hello { version, want }, _) => {
                if version != VERSION {
                    let why = format!("protocol version {version}; this host speaks {VERSION}");
                    return self.drop_client(
                        id,
                        &why.clone(),
                        Some(ToClient::Error { message: why }),
                    );
                }
                self.hello(id, want)
            }
            (ToHost::Pong, _) => false,
            (ToHost::Act { .. }, None) if watching => {
                let reason = "a watcher cannot act: this terminal only watches".to_string();
                self.record(Record::Refused {
                    seat: None,
                    uid,
                    why: reason.clone(),
                });
                self.send_to(id, &ToClient::refused("watcher", reason));
                false
            }
            (ToHost::Act { .. }, None) => {
                let why = "an action before a hello".to_string();
                self.drop_client(id, &why.clone(), Some(ToClient::Error { message: why }))
            }
            (ToHost::Act { action }, Some(s)) => {
                self.act(id, s, action);
                false
            }
            (ToHost::Shows { map, patches }, _) => self.shows(id, map, patches),
            (ToHost::Name { name }, Some(s)) => self.name_seat(id, s, &name),
            (ToHost::Name { .. }, None) => {
                let why = "a name before a hello".to_string();
                self.drop_client(id, &why.clone(), Some(ToClient::Error { message: why }))
            }
            (ToHost::Bye, _) => self.drop_client(id, "left", None),
        }
    }

    /// A participant's action for seat `seat`, for the session's rulebook. An answer that
    /// names no round answers the round the host last showed; one given after a re-attach
    /// is timed from the query's first showing.
    fn act(&mut self, id: ClientId, seat: usize, intent: Intent) {
        let Some(mut intent) = self.walk(id, seat, intent) else {
            return;
        };
        let round = self.view.round;
        if let Some((_, given)) = intent.timing_mut() {
            let round = *given.round.get_or_insert(round);
            self.showings.stamp(seat, round, &mut intent);
        } else if matches!(intent, Intent::Probe { .. }) {
            self.showings.stamp(seat, round, &mut intent);
        }
        self.command(Some(id), Command::Act(Actor::Seat(seat), intent));
    }

    /// Every client's writing end, for a last word when the process ends from outside.
    pub fn farewell(&self) -> Farewell {
        self.farewell.clone()
    }

    /// The host's record, for a process ended from outside to record its end in.
    pub fn log(&self) -> HostLog {
        self.log.clone()
    }

    /// The experimenter fills seat `seat` with a simulated teacher, or takes it back.
    pub fn set_seat_kind(&mut self, seat: usize, kind: SeatKind) {
        if seat < self.view.seats.len() {
            self.command(
                None,
                Command::Act(Actor::Experimenter, Intent::SetSeatKind { seat, kind }),
            );
            self.record(Record::SeatKind {
                seat,
                simulated: kind == SeatKind::Simulated,
            });
        }
    }

    /// Pauses or resumes the simulated seats; every terminal is told at once.
    pub fn toggle_pause(&mut self) {
        self.restart_pace();
        self.paused = !self.paused;
        self.send_screens();
    }

    /// Ends the session: stops the worker with a final save, tells every client (before
    /// returning), closes.
    /// Returns the final save's outcome (`None` if it did not finish in time).
    pub fn end(&mut self, why: &str) -> Option<Result<PathBuf, SaveFailed>> {
        if self.ended {
            return None;
        }
        self.ended = true;
        let stopper = self.worker.stopper();
        stopper.request();
        let saved = stopper.wait_saved(Instant::now() + Duration::from_secs(10));
        let message = match self.team_over() {
            true => "the study is over: thank you for taking part",
            false => ended_message(matches!(saved, Some(Ok(_)))),
        };
        let ended = ToClient::Ended {
            message: message.to_string(),
        };
        // Written to each client at once and waited for (bounded, a thread each), not
        // queued: the process may exit right after this, and take a queued message with it.
        self.farewell.say(&ended, Instant::now() + FAREWELL_WAIT);
        let ids: Vec<ClientId> = self.clients.keys().copied().collect();
        for id in ids {
            self.drop_client(id, "the session ended", None);
        }
        // Last: the record closes after it.
        self.record(Record::Ended {
            why: why.to_string(),
        });
        self.acceptor.stop();
        self.listening = None;
        saved
    }
}
