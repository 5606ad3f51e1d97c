//! A participant's terminal at the byte level on a host's socket, and the walker that looks
//! through everything it was sent (each message's whole JSON tree, so that a field added
//! later is covered too) for any value of another seat or of the learner that the host held
//! at some point: for `tests/it/live_privacy.rs` (a host in the test's process) and
//! `tests/it/live_wire.rs` (the real binary's socket).

use std::collections::HashSet;
use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tomteach::live::protocol::{ToClient, VERSION};
use tomteach::sim::probe::{ProbeAnswer, ProbeKind, ProbeScore};
use tomteach::sim::session::{Event, InboxItem, Pending, Reveal, SessionView, Shown};
use tomteach::sim::Session;

const WAIT: Duration = Duration::from_secs(120);

/// Everything the host held over a session: every full view, every statement of every
/// seat's inbox (with the model errors before and after, which no view holds), and the
/// probes' events of a session's history (the answers and their scores, which no view
/// holds either).
#[derive(Default)]
pub struct Held {
    pub views: Vec<SessionView>,
    pub inbox: Vec<InboxItem>,
    pub probes: Vec<Event>,
}

impl Held {
    /// Keeps what the host holds now (its view and its inbox), where new.
    pub fn keep(&mut self, view: &SessionView, shown: &Shown) {
        if self.views.last() != Some(view) {
            self.views.push(view.clone());
        }
        for item in &shown.inbox {
            if !self.inbox.contains(item) {
                self.inbox.push(item.clone());
            }
        }
    }

    /// Keeps what a session restored from the host's autosave holds: the same beliefs,
    /// and the inbox rebuilt from its history as a host rebuilds it.
    pub fn keep_session(&mut self, session: &Session) {
        let view = SessionView::of(session);
        let mut shown = Shown::default();
        shown.absorb(session.history(), &view);
        self.keep(&view, &shown);
        for e in session.history() {
            let probe = matches!(e, Event::ProbePut { .. } | Event::Probed { .. });
            if probe && !self.probes.contains(e) {
                self.probes.push(e.clone());
            }
        }
    }
}

/// A participant's terminal at the byte level: every line it was sent, as sent.
pub struct Raw {
    stream: UnixStream,
    reader: BufReader<UnixStream>,
    pub seat: usize,
    pub lines: Vec<String>,
}

impl Raw {
    /// Joins seat `name`. A seat still held by a connection just dropped (the host has
    /// not yet read its end) is asked for again, as a participant would.
    pub fn join(socket: &Path, name: &str) -> Raw {
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            let stream = UnixStream::connect(socket).unwrap();
            let reader = BufReader::new(stream.try_clone().unwrap());
            let mut raw = Raw {
                stream,
                reader,
                seat: usize::MAX,
                lines: Vec::new(),
            };
            raw.send(json!({"type": "hello", "version": VERSION,
                "want": {"kind": "seat", "seat": name, "take_over": false}}));
            raw.read(Duration::from_secs(10));
            let first: Value = serde_json::from_str(&raw.lines[0]).unwrap();
            if first["code"] == "seat_held" && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(50));
                continue;
            }
            raw.seat = first["seat"].as_u64().unwrap_or_else(|| panic!("{first}")) as usize;
            return raw;
        }
    }

    pub fn send(&mut self, message: Value) {
        writeln!(self.stream, "{message}").unwrap();
    }

    /// Reads what arrives, waiting at most `wait` for the first line.
    pub fn read(&mut self, wait: Duration) {
        let mut wait = wait;
        loop {
            self.reader.get_ref().set_read_timeout(Some(wait)).unwrap();
            let mut line = String::new();
            match self.reader.read_line(&mut line) {
                Ok(0) | Err(_) => return,
                Ok(_) => {
                    // The host's heartbeat is answered, as any client answers it.
                    if line.starts_with(r#"{"type":"ping""#) {
                        self.send(json!({"type": "pong"}));
                    }
                    self.lines.push(line.trim_end().to_string())
                }
            }
            wait = Duration::from_millis(1);
        }
    }

    /// The screens and patches sent.
    pub fn screens(&self) -> impl Iterator<Item = &String> {
        self.lines
            .iter()
            .filter(|l| l.starts_with(r#"{"type":"screen""#) || l.starts_with(r#"{"type":"patch""#))
    }

    /// The last screen, rebuilt from the last whole one and the patches since.
    pub fn last_screen(&self) -> Option<tomteach::live::protocol::SeatScreen> {
        let mut screen: Option<Value> = None;
        for line in self.screens() {
            match serde_json::from_str(line).unwrap() {
                ToClient::Screen { screen: s } => screen = Some(serde_json::to_value(s).unwrap()),
                ToClient::Patch { patch } => {
                    tomteach::live::patch::apply(screen.as_mut().unwrap(), &patch).unwrap()
                }
                _ => {}
            }
        }
        Some(serde_json::from_value(screen?).unwrap())
    }

    /// Plays this seat's step if its last screen asks for one; whether it did.
    pub fn play(&mut self) -> bool {
        let Some(screen) = self.last_screen() else {
            return false;
        };
        if screen.view.current_seat() != Some(self.seat) {
            return false;
        }
        let action = if screen.handoff {
            json!({"action": "ready"})
        } else if let Some(probe) = &screen.view.probe {
            // A probe of its own: the first feature matters most, A at 70 % on every pair.
            let d = screen.view.d;
            let answer = match probe.kind {
                ProbeKind::Weights => json!({"kind": "weights", "weights": vec![0.5; d]}),
                ProbeKind::Ranking => {
                    json!({"kind": "ranking", "ranks": (1..=d).collect::<Vec<_>>()})
                }
                ProbeKind::Prediction => json!({"kind": "prediction", "choices":
                    vec![json!({"a": true, "confidence": 70}); probe.pairs.len()]}),
            };
            json!({"action": "probe", "answer": answer, "response_ms": 1500, "probe": probe.number})
        } else {
            match &screen.view.pending {
                Pending::Answer { .. } => {
                    json!({"action": "answer", "preference": "a", "response_ms": 800})
                }
                Pending::Teach { .. } => {
                    json!({"action": "pick", "index": 0, "preference": "b", "response_ms": 900})
                }
                _ => return false,
            }
        };
        self.send(json!({"type": "act", "action": action}));
        true
    }
}

/// Plays a session on `socket` to its end with `seats`' terminals, each showing its
/// belief map (`map`) throughout, and taking patches after the first screen if `patches`;
/// `observe` is called between steps (to keep what the host holds).
pub fn play_out(
    socket: &Path,
    names: &[&str],
    map: bool,
    patches: bool,
    mut observe: impl FnMut(),
) -> Vec<Raw> {
    let mut seats: Vec<Raw> = names.iter().map(|n| Raw::join(socket, n)).collect();
    for s in &mut seats {
        s.send(json!({"type": "shows", "map": map, "patches": patches}));
    }
    let start = Instant::now();
    let done = |s: &Raw| s.last_screen().is_some_and(|s| s.view.finished());
    while !seats.iter().all(done) {
        assert!(start.elapsed() < WAIT, "the session did not finish");
        let before: Vec<usize> = seats.iter().map(|s| s.lines.len()).collect();
        let mut acted = false;
        for s in &mut seats {
            acted |= s.play();
        }
        while acted && seats.iter().map(|s| s.lines.len()).collect::<Vec<_>>() == before {
            for s in &mut seats {
                s.read(Duration::from_millis(20));
            }
            assert!(start.elapsed() < WAIT);
        }
        for s in &mut seats {
            s.read(Duration::from_millis(20));
        }
        observe();
    }
    seats
}

/// Fails if any screen `seat` was sent, rebuilt message by message, carries another
/// seat's probe (whose pairs are at display precision, which no exact-bits comparison
/// catches). Returns the numbers of the probes it was shown (a test asks for some).
pub fn assert_probes_are_own(seat: &Raw) -> std::collections::BTreeSet<u64> {
    let mut own = std::collections::BTreeSet::new();
    let mut screen: Option<Value> = None;
    for line in seat.screens() {
        match serde_json::from_str(line).unwrap() {
            ToClient::Screen { screen: s } => screen = Some(serde_json::to_value(s).unwrap()),
            ToClient::Patch { patch } => {
                tomteach::live::patch::apply(screen.as_mut().unwrap(), &patch).unwrap()
            }
            _ => continue,
        }
        let probe = &screen.as_ref().unwrap()["view"]["probe"];
        if !probe.is_null() {
            assert_eq!(
                probe["seat"], seat.seat,
                "seat {} was sent {probe}",
                seat.seat
            );
            own.insert(probe["number"].as_u64().unwrap());
        }
    }
    own
}

/// A probe score's numbers.
fn score_numbers(score: &ProbeScore) -> Vec<f64> {
    match *score {
        ProbeScore::Weights { emd, angle } => [Some(emd), angle].into_iter().flatten().collect(),
        ProbeScore::Ranking { tau } => tau.into_iter().collect(),
        ProbeScore::Prediction { accuracy, brier } => {
            [accuracy, Some(brier)].into_iter().flatten().collect()
        }
    }
}

/// Every number and string in a JSON tree.
pub fn leaves<'a>(v: &'a Value, numbers: &mut Vec<f64>, strings: &mut Vec<&'a str>) {
    match v {
        Value::Number(n) => numbers.extend(n.as_f64()),
        Value::String(s) => strings.push(s),
        Value::Array(a) => a.iter().for_each(|x| leaves(x, numbers, strings)),
        Value::Object(o) => o.values().for_each(|x| leaves(x, numbers, strings)),
        _ => {}
    }
}

/// The values a seat may not be sent, derived from every full view the host held (each of
/// its fields named, so a field added later must be decided here): the learner's belief
/// (its points and mean), every other seat's model, statements, query, pending step, probe
/// and model error, and — unless `reveal` shows them — the learner's alignment and how its
/// belief took each answer; and from the probes' events, another seat's weights answers
/// and every probe's scores (the learner's measure of an answer, sent to no one). Values
/// the seat legitimately holds (its own model, its own statements, step and answers, `x*`)
/// are taken out, and so are whole numbers (rounds, counts), which any message has.
pub fn forbidden(held: &Held, me: usize, reveal: Reveal) -> HashSet<u64> {
    let mut out: Vec<f64> = Vec::new();
    let mut own: Vec<f64> = Vec::new();
    let cloud = |c: &Option<tomteach::sim::session::Cloud>, to: &mut Vec<f64>| {
        if let Some(c) = c {
            to.extend(c.points.iter().flatten());
            to.extend(&c.mean);
        }
    };
    for i in &held.inbox {
        let to = if i.seat == me { &mut own } else { &mut out };
        to.extend(i.direction.iter().flatten());
        to.extend(
            [
                i.emd_before,
                i.emd_after,
                i.reported_before,
                i.reported_after,
            ]
            .iter()
            .flatten(),
        );
        // A statement policy's reason is the learner's state: not even the seat's own
        // unless the host shows that.
        if let Some(note) = &i.policy {
            let to = if i.seat == me && reveal.learner_state {
                &mut own
            } else {
                &mut out
            };
            to.push(note.model_error);
            to.extend(note.after);
        }
    }
    for v in &held.views {
        let SessionView {
            condition: _,
            d: _,
            particles: _,
            rounds: _,
            rounds_per_turn: _,
            budget: _,
            round: _,
            pending,
            seats: _,
            metrics,
            target,
            map,
            handoff_read: _,
            // A probe's pairs are at the two decimals a screen shows, as every query sent
            // is: [`assert_probes_are_own`] checks them by whose they are.
            probe: _,
        } = v;
        cloud(&map.learner, &mut out);
        for (s, m) in map.models.iter().enumerate() {
            cloud(m, if s == me { &mut own } else { &mut out });
        }
        for b in map.statements.iter().chain([&map.query]).flatten() {
            let to = if b.seat == me { &mut own } else { &mut out };
            to.extend(&b.direction);
        }
        for m in metrics {
            for (s, e) in m.model_emd.iter().enumerate() {
                let to = if s == me { &mut own } else { &mut out };
                to.extend(*e);
            }
            if !reveal.alignment {
                out.push(m.alignment);
            }
            if !reveal.learner_state || m.seat != Some(me) {
                out.extend(m.removed_mass);
            }
            if !reveal.learner_state {
                out.push(m.floor);
            }
        }
        match pending {
            Pending::Answer { seat, query } if *seat == me => {
                own.extend(query.direction.iter());
                if !reveal.learner_state {
                    out.extend([query.removed_mass, query.score]);
                }
            }
            Pending::Teach { seat, slate } if *seat == me => {
                own.extend(slate.iter().flat_map(|q| [q.removed_mass, q.score]));
                own.extend(slate.iter().flat_map(|q| q.direction.iter().copied()));
            }
            Pending::Answer { query, .. } => {
                out.extend(query.direction.iter().copied());
                out.extend([query.removed_mass, query.score]);
            }
            Pending::Teach { slate, .. } => {
                out.extend(slate.iter().flat_map(|q| q.direction.iter().copied()));
            }
            _ => {}
        }
        own.extend(target);
    }
    for e in &held.probes {
        if let Event::Probed {
            seat,
            answer,
            measured,
            modelled,
            ..
        } = e
        {
            if let ProbeAnswer::Weights { weights } = answer {
                (if *seat == me { &mut own } else { &mut out }).extend(weights);
            }
            for score in std::iter::once(measured).chain(modelled) {
                out.extend(score_numbers(score));
            }
        }
    }
    let own: HashSet<u64> = own.iter().map(|x| x.to_bits()).collect();
    out.iter()
        .filter(|x| x.fract() != 0.0)
        .map(|x| x.to_bits())
        .filter(|b| !own.contains(b))
        .collect()
}

/// Fails on any value or word of another seat or of the learner in anything `seat` was
/// sent.
/// The seat's own query or slate is sent at display precision (differences to 2
/// decimals), which no exact-bits comparison with another seat's values would catch: so
/// every query or slate a seat's screens carry, rebuilt message by message, must be that
/// seat's own, for the round on screen, each difference within rounding of the exact one
/// the host held. Returns how many screens carried one (a test asks for some).
pub fn assert_pending_is_own(seat: &Raw, held: &Held) -> usize {
    let close = |sent: &tomteach::core::query::ScoredQuery,
                 exact: &tomteach::core::query::ScoredQuery| {
        sent.direction.len() == exact.direction.len()
            && (sent.direction.iter().zip(exact.direction.iter()))
                .all(|(s, e)| (s - e).abs() <= 0.005 + 1e-12)
    };
    let mut screen: Option<Value> = None;
    let mut carried = 0;
    for line in seat.screens() {
        match serde_json::from_str(line).unwrap() {
            ToClient::Screen { screen: s } => screen = Some(serde_json::to_value(s).unwrap()),
            ToClient::Patch { patch } => {
                tomteach::live::patch::apply(screen.as_mut().unwrap(), &patch).unwrap()
            }
            _ => continue,
        }
        let now: tomteach::live::protocol::SeatScreen =
            serde_json::from_value(screen.clone().unwrap()).unwrap();
        let own =
            |h: &&SessionView| h.round == now.view.round && h.pending.seat() == Some(seat.seat);
        let matched = match &now.view.pending {
            Pending::Answer { seat: s, query } => {
                assert_eq!(
                    *s, seat.seat,
                    "seat {} was sent seat {s}'s query",
                    seat.seat
                );
                held.views.iter().filter(own).any(|h| {
                    matches!(&h.pending, Pending::Answer { query: exact, .. } if close(query, exact))
                })
            }
            Pending::Teach { seat: s, slate } => {
                assert_eq!(
                    *s, seat.seat,
                    "seat {} was sent seat {s}'s slate",
                    seat.seat
                );
                held.views.iter().filter(own).any(|h| {
                    matches!(&h.pending, Pending::Teach { slate: exact, .. }
                        if exact.len() == slate.len()
                            && slate.iter().zip(exact).all(|(q, e)| close(q, e)))
                })
            }
            Pending::Hidden { .. } | Pending::Finished => continue,
        };
        assert!(
            matched,
            "seat {} was sent a step for round {} that is not its own as the host held it",
            seat.seat, now.view.round
        );
        carried += 1;
    }
    carried
}

/// The words a seat may not be sent: the reason of every statement policy's decision it
/// may not see (another seat's, or its own unless the host shows the learner's state).
pub fn forbidden_words(held: &Held, me: usize, reveal: Reveal) -> Vec<String> {
    (held.inbox.iter())
        .filter(|i| i.seat != me || !reveal.learner_state)
        .filter_map(|i| i.policy.as_ref().map(|n| n.reason.clone()))
        .collect()
}

pub fn assert_private(seat: &Raw, held: &Held, names: &[&str], reveal: Reveal) {
    let bad = forbidden(held, seat.seat, reveal);
    let words = forbidden_words(held, seat.seat, reveal);
    assert!(bad.len() > 1000, "the session held other seats' data");
    for line in &seat.lines {
        let tree: Value = serde_json::from_str(line).unwrap();
        let (mut numbers, mut strings) = (Vec::new(), Vec::new());
        leaves(&tree, &mut numbers, &mut strings);
        let leaked: Vec<f64> = numbers
            .into_iter()
            .filter(|x| bad.contains(&x.to_bits()))
            .collect();
        assert!(
            leaked.is_empty(),
            "seat {} was sent {} values of another seat or the learner, e.g. {:?}, in {:.300}",
            seat.seat,
            leaked.len(),
            &leaked[..leaked.len().min(5)],
            line
        );
        for s in strings {
            for (other, name) in names.iter().enumerate() {
                assert!(
                    other == seat.seat || !s.contains(&format!("{name} answered")),
                    "seat {} was told {s:?}",
                    seat.seat
                );
            }
            if !reveal.learner_state {
                assert!(!s.contains("learner's belief"), "{s:?}");
            }
            for w in &words {
                assert!(!s.contains(w.as_str()), "seat {} was sent {s:?}", seat.seat);
            }
        }
    }
}
