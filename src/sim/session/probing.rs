//! Probes in a session ([`crate::sim::probe`]): put at the moments the schedule
//! ([`SessionConfig::probes`](super::SessionConfig::probes)) names, one at a time, each
//! answered by its seat — a person's answer through [`Intent::Probe`](super::Intent), a
//! simulated seat's from its explicit model — before the session goes on. A probe changes
//! no belief and draws from generators of its own (named by the seat, the round and the
//! kind), so a session with probes takes the very steps of the same session without them.
//!
//! At a turn's start, after its statements: the `handoff` probes, then (if a statement was
//! just sent to the seat) the `statement` ones, then in every K-th round the `every:K` ones,
//! each kind once. After the last round every seat in turn gets the `end` probes; the
//! session is finished (and says so) once they are answered.

use crate::core::rng::TeachRng;
use crate::sim::probe::{
    model_answer, score, simulated_answer, Misfit, Moment, Probe, ProbeAnswer, ProbeKind,
};

use super::config::SeatKind;
use super::event::Event;
use super::protocol::Session;

impl Session {
    /// The probe up, if any: the session waits for its answer before anything else.
    pub fn probe_up(&self) -> Option<&Probe> {
        self.probes.first()
    }

    /// A generator for `what` of the probe of `kind` put to `seat` in `round`.
    fn probe_rng(&self, what: &str, seat: usize, round: usize, kind: ProbeKind) -> TeachRng {
        let cond = Some(self.config.condition.name());
        let stream = format!("probe-{what}:{seat}:{round}:{}", kind.name());
        self.config.path(cond, &stream).rng()
    }

    /// Puts each of `due` (kind and moment, a kind once) to `seat` in `round`.
    fn put_probes(
        &mut self,
        seat: usize,
        round: usize,
        due: Vec<(ProbeKind, Moment)>,
        events: &mut Vec<Event>,
    ) {
        let mut put: Vec<ProbeKind> = Vec::new();
        for (kind, at) in due {
            if put.contains(&kind) {
                continue;
            }
            put.push(kind);
            let mut rng = self.probe_rng("pairs", seat, round, kind);
            let put_before = (self.history.iter().chain(events.iter()))
                .filter(|e| matches!(e, Event::ProbePut { .. }))
                .count();
            let number = put_before + 1;
            let probe = Probe::new(number, seat, kind, at, round, self.config.d, &mut rng);
            events.push(Event::ProbePut {
                probe: probe.clone(),
            });
            self.probes.push(probe);
        }
    }

    /// The probes of a turn's start in round `round` for `seat` (module docs); `stated`:
    /// a statement was just sent to it.
    pub(super) fn put_turn_probes(
        &mut self,
        round: usize,
        seat: usize,
        turn_starts: bool,
        stated: bool,
        events: &mut Vec<Event>,
    ) {
        let s = &self.config.probes;
        let mut due: Vec<(ProbeKind, Moment)> = Vec::new();
        if turn_starts {
            due.extend(s.due(Moment::Handoff).map(|k| (k, Moment::Handoff)));
        }
        if turn_starts && stated {
            due.extend(s.due(Moment::Statement).map(|k| (k, Moment::Statement)));
        }
        for (kind, at) in &s.0 {
            if let Moment::Every(k) = at {
                if round.is_multiple_of(*k) {
                    due.push((*kind, *at));
                }
            }
        }
        self.put_probes(seat, round, due, events);
    }

    /// The `end` probes, every seat in turn; whether any was put.
    pub(super) fn put_end_probes(&mut self, events: &mut Vec<Event>) -> bool {
        let due: Vec<(ProbeKind, Moment)> = (self.config.probes.due(Moment::End))
            .map(|k| (k, Moment::End))
            .collect();
        for seat in 0..self.seats.len() {
            self.put_probes(seat, self.round, due.clone(), events);
        }
        !self.probes.is_empty()
    }

    /// Answers the probe up with `answer` (checked first: nothing changes if it does not
    /// fit), scored against the learner's belief beside the answer of the seat's explicit
    /// model; the session goes on (finishing if this was the last `end` probe).
    pub(super) fn answer_probe(
        &mut self,
        answer: ProbeAnswer,
        response_ms: Option<u64>,
        simulated: bool,
        after_reconnect: bool,
    ) -> Result<Vec<Event>, Misfit> {
        let Some(probe) = self.probes.first() else {
            return Ok(Vec::new());
        };
        answer.check(probe, self.config.d)?;
        let probe = self.probes.remove(0);
        let measured = score(&answer, &probe, &self.learner);
        let modelled = (self.seats[probe.seat].model.as_ref())
            .map(|m| score(&model_answer(&probe, m), &probe, &self.learner));
        let mut events = vec![Event::Probed {
            round: probe.round,
            seat: probe.seat,
            at: probe.at,
            answer,
            measured,
            modelled,
            simulated,
            response_ms,
            after_reconnect,
        }];
        if self.probes.is_empty() && self.pending.is_finished() {
            events.push(Event::Finished {
                rounds: self.config.rounds,
            });
        }
        self.history.extend(events.iter().cloned());
        Ok(events)
    }

    /// A simulated seat answers the probe up from its explicit model (the learner's belief
    /// where it keeps none, as in `evr`), with its rationality's noise.
    pub(super) fn simulate_probe(&mut self) -> Vec<Event> {
        let Some(probe) = self.probes.first().cloned() else {
            return Vec::new();
        };
        let seat = &self.seats[probe.seat];
        let beta = self.config.response_of(&seat.spec).rationality;
        let model = seat.model.as_ref().unwrap_or(&self.learner);
        let mut rng = self.probe_rng("answer", probe.seat, probe.round, probe.kind);
        let answer = simulated_answer(&probe, model, beta, &mut rng);
        self.answer_probe(answer, None, true, false)
            .expect("a simulated answer fits its probe")
    }

    /// Whether the probe up is a simulated seat's.
    pub(super) fn probe_awaits_simulated(&self) -> Option<bool> {
        (self.probe_up()).map(|p| self.seats[p.seat].spec.kind == SeatKind::Simulated)
    }
}
