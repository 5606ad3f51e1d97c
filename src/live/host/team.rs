//! A study's team on the host (`tomteach study run`): the team's walk
//! ([`TeamRun`]) decides every participant's action before the session does — a page
//! action is applied by the walk and never reaches the session; a session action passes
//! only while a block is played. Simulated seats step only then too. When a block's
//! session is finished the walk goes on, and the worker starts the next block's session
//! (autosaved as that block's save) while its pages are read.

use std::time::{Duration, Instant};

use super::{ClientId, Command, Host, Record, SeatKind, ToClient};
use crate::live::protocol::SeatStatus;
use crate::live::showing::Showings;
use crate::live::study::TeamRun;
use crate::persist::protocol::Dropout;
use crate::sim::session::{Actor, Intent, Shown};
use crate::sim::walk::{Routed, WalkEvent};

/// Who is away: when each seat's terminal was freed (since it was last attached), and
/// the seats a simulated teacher covers while their participant is away.
#[derive(Debug, Default)]
pub(super) struct Absences {
    since: Vec<Option<Instant>>,
    covered: Vec<bool>,
}

impl Absences {
    fn covering(&self, seat: usize) -> bool {
        self.covered.get(seat).copied().unwrap_or(false)
    }
}

impl Host {
    /// Runs `team` on this host. The worker must hold the session of the team's block
    /// now ([`TeamRun::block_now`]).
    pub fn run_team(&mut self, team: TeamRun) {
        self.held_block = Some(team.block_now().number);
        self.team = Some(team);
        self.changed_team();
        // A team stopped between its block's last step and the walk's record of it goes
        // on now.
        self.block_played();
    }

    /// The study's team this host runs, if it runs one.
    pub fn team(&self) -> Option<&TeamRun> {
        self.team.as_ref()
    }

    /// Whether the team's walk is over (every stage done, or the team ended).
    pub fn team_over(&self) -> bool {
        self.team.as_ref().is_some_and(|t| t.walk().is_over())
    }

    /// The roster as a hello resolves a seat in: in a study, a seat whose participant is
    /// still in the team may be joined while a simulated teacher plays its steps.
    pub(super) fn joinable(&self, mut roster: Vec<SeatStatus>) -> Vec<SeatStatus> {
        if let Some(team) = &self.team {
            for (s, status) in roster.iter_mut().enumerate() {
                if team.joinable(s) {
                    status.kind = SeatKind::Human;
                }
            }
        }
        roster
    }

    /// Whether the session's steps may be played: always outside a study; in one, only
    /// while a block is.
    pub(super) fn playing_block(&self) -> bool {
        (self.team.as_ref()).is_none_or(|t| t.walk().block().is_some())
    }

    /// Seat `seat`'s action, through the walk: `Some` for the session, `None` if the walk
    /// took it (applied, or refused to that client alone).
    pub(super) fn walk(&mut self, id: ClientId, seat: usize, intent: Intent) -> Option<Intent> {
        let Some(team) = self.team.as_mut() else {
            return Some(intent);
        };
        let events = match team.act(Actor::Seat(seat), intent.clone()) {
            Ok(Routed::Session(intent)) => return Some(intent),
            Ok(Routed::Walked(events)) => events,
            Err(refusal) => {
                let uid = self.clients.get(&id).map(|c| c.peer.uid);
                if let Some(uid) = uid {
                    self.record(Record::Refused {
                        seat: Some(seat),
                        uid,
                        why: refusal.to_string(),
                    });
                }
                self.send_to(id, &ToClient::refusal(&refusal, Some(intent.name())));
                return None;
            }
        };
        self.walked(events);
        None
    }

    /// After a step: a finished block's session ends the block.
    pub(super) fn block_played(&mut self) {
        let playing = (self.team.as_ref()).and_then(|t| t.walk().block());
        if !self.view.finished() || playing.map(|b| b.number) != self.held_block {
            return;
        }
        if let Some(Ok(events)) = self.team.as_mut().map(|t| t.block_done()) {
            self.walked(events);
        }
    }

    /// What the walk did: a seat handed to a simulated teacher, the next block's session
    /// started, the team's files broken; every terminal is sent its screen.
    fn walked(&mut self, events: Vec<WalkEvent>) {
        for e in &events {
            match e {
                WalkEvent::StoodIn { seat } => self.set_seat_kind(*seat, SeatKind::Simulated),
                WalkEvent::BlockEnds { .. } => self.next_block(),
                _ => {}
            }
        }
        if let Some(why) = self.team.as_ref().and_then(|t| t.broken()) {
            let why = format!("the study's files cannot be written: {why}");
            self.end(&why);
            return;
        }
        self.changed_team();
    }

    /// Starts the session of the walk's next block, so that it is ready when the pages
    /// before it are done: a new save in the team's directory, and what the last block
    /// showed is forgotten.
    fn next_block(&mut self) {
        let Some(team) = self.team.as_ref().filter(|t| !t.walk().is_over()) else {
            return;
        };
        let block = team.block_now();
        if self.held_block == Some(block.number) {
            return;
        }
        let config = team.block_config(&block);
        let save = team.block_save(block.number);
        let scenario = self.scenario.clone();
        self.held_block = Some(block.number);
        // The new session's seats are the protocol's: a participant still away is covered
        // again once the block is played.
        self.absences.covered.clear();
        self.shown = Shown::default();
        self.showings = Showings::new(self.view.seats.len());
        self.command(
            None,
            Command::Restart(Box::new((scenario, config, Some(save)))),
        );
    }

    /// Seat `seat`'s terminal was freed: with `[dropout] policy = "end"` the team ends;
    /// otherwise its time away starts.
    pub(super) fn seat_freed(&mut self, seat: usize) {
        if self.ended {
            return;
        }
        let Some(team) = self.team.as_mut().filter(|t| t.joinable(seat)) else {
            return;
        };
        if team.walk().is_over() {
            return;
        }
        let n = self.view.seats.len();
        let a = &mut self.absences;
        a.since.resize(n, None);
        a.since[seat] = Some(Instant::now());
        if team.protocol().dropout == Dropout::End {
            let why = format!("{} hung up", self.view.seats[seat].name);
            let events = team.end(&why);
            self.walked(events);
        }
    }

    /// Seat `seat`'s participant is back: a simulated teacher covering for them hands the
    /// seat back.
    pub(super) fn seat_taken(&mut self, seat: usize) {
        let a = &mut self.absences;
        if let Some(since) = a.since.get_mut(seat) {
            *since = None;
        }
        if a.covering(seat) {
            a.covered[seat] = false;
            self.set_seat_kind(seat, SeatKind::Human);
        }
    }

    /// With `[dropout] policy = "simulate"`: when a block is played, a simulated teacher
    /// takes the seat of each participant away for `after_s` seconds (its steps flagged
    /// `simulated`), until they are back. Pages wait for them: nobody answers a
    /// questionnaire for a person.
    pub(super) fn dropouts(&mut self) {
        let Some(team) = self.team.as_ref() else {
            return;
        };
        let Dropout::Simulate { after_s } = team.protocol().dropout else {
            return;
        };
        if team.walk().block().is_none() {
            return;
        }
        let n = self.view.seats.len();
        let due: Vec<usize> = (0..n)
            .filter(|&s| {
                let away = self.absences.since.get(s).copied().flatten();
                away.is_some_and(|t| t.elapsed() >= Duration::from_secs(after_s))
                    && self.view.seats[s].kind == SeatKind::Human
                    && !self.absences.covering(s)
            })
            .collect();
        for seat in due {
            self.absences.covered.resize(n, false);
            self.absences.covered[seat] = true;
            self.set_seat_kind(seat, SeatKind::Simulated);
        }
    }

    /// Every participant whose page of text ran out of time moves on.
    pub(super) fn page_timeouts(&mut self) {
        let due = (self.team.as_ref()).and_then(|t| t.timeout_due());
        if due.is_some_and(|at| at <= Instant::now()) {
            if let Some(events) = self.team.as_mut().map(|t| t.time_out_due()) {
                self.walked(events);
            }
        }
    }

    /// When a page of text next runs out of time.
    pub(super) fn page_timeout_due(&self) -> Option<Instant> {
        self.team.as_ref()?.timeout_due()
    }

    /// When [`Host::dropouts`] next has a seat to cover.
    pub(super) fn dropout_due(&self) -> Option<Instant> {
        let team = self.team.as_ref()?;
        let Dropout::Simulate { after_s } = team.protocol().dropout else {
            return None;
        };
        team.walk().block()?;
        let n = self.view.seats.len();
        (0..n)
            .filter(|&s| self.view.seats[s].kind == SeatKind::Human && !self.absences.covering(s))
            .filter_map(|s| self.absences.since.get(s).copied().flatten())
            .map(|t| t + Duration::from_secs(after_s))
            .min()
    }

    /// The experimenter moves every participant on a page of text to the next page
    /// ([`crate::sim::walk::Walk::advance`]).
    pub fn advance_team(&mut self) {
        if let Some(events) = self.team.as_mut().map(|t| t.advance()) {
            self.walked(events);
        }
    }

    /// The experimenter ends the team (aborted in the ledger: its slot goes to the next
    /// team); every participant is told it ended.
    pub fn end_team(&mut self, why: &str) {
        if let Some(events) = self.team.as_mut().map(|t| t.end(why)) {
            self.walked(events);
        }
    }

    /// Seat `seat`'s participant would be called `name` on the others' screens: kept in
    /// the study's key of names (outside a study, refused).
    pub(super) fn name_seat(&mut self, id: ClientId, seat: usize, name: &str) -> bool {
        let named = match self.team.as_mut() {
            Some(team) => team.name_seat(seat, name),
            None => Err("a name is kept only in a study (`tomteach study run`)".to_string()),
        };
        match named {
            Ok(()) => {
                self.changed_team();
                false
            }
            Err(why) => {
                self.send_to(id, &ToClient::refused("bad_name", why));
                false
            }
        }
    }

    /// The walk changed: the overview is drawn again and every terminal sent its screen.
    fn changed_team(&mut self) {
        self.generation += 1;
        self.send_screens();
    }
}
