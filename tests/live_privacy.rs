//! Study mode over the wire: raw clients on a host's socket keep every byte they are sent
//! over a whole session and look, by walking each message's whole JSON tree (so a field
//! added later is covered too), for any value of another seat or of the learner that the
//! session held at some point; and the bytes each participant is sent per state change.

mod hosting;

use std::collections::HashSet;
use std::io::{BufRead, BufReader, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tomteach::core::reduction::EmdPoints;
use tomteach::live::access::Access;
use tomteach::live::protocol::{ToClient, VERSION};
use tomteach::live::socket::Listening;
use tomteach::sim::session::{InboxItem, Pending, Reveal, SessionView};
use tomteach::sim::{Condition, Session};
use tomteach::tui::args::{parse_seats, SessionArgs};

const WAIT: Duration = Duration::from_secs(120);

/// Everything the host held over a session: every full view, and every statement of
/// every seat's inbox (with the model errors before and after, which no view holds).
#[derive(Default)]
struct Held {
    views: Vec<SessionView>,
    inbox: Vec<InboxItem>,
}

/// A study-mode host in this process; what it held is kept in `held`.
struct Running {
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
    socket: PathBuf,
    held: Arc<Mutex<Held>>,
}

impl Running {
    fn end(mut self) -> Held {
        self.stop.store(true, Ordering::SeqCst);
        self.thread.take().unwrap().join().unwrap();
        std::mem::take(&mut *self.held.lock().unwrap())
    }
}

fn host(dir: &Path, args: SessionArgs, reveal: Reveal) -> Running {
    let mut setup = args.resolve().unwrap();
    setup.config.statement.scoring_points = EmdPoints::Reduced(50);
    let socket = dir.join("pilot.sock");
    let listening = Listening::bind(&socket, &Access::owner_only()).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let held = Arc::new(Mutex::new(Held::default()));
    let (flag, kept) = (Arc::clone(&stop), Arc::clone(&held));
    let thread = std::thread::spawn(move || {
        let session = Session::new(setup.config).unwrap();
        let options = hosting::options(false, None);
        let mut host = hosting::start(session, setup.scenario, None, listening, options);
        host.reveal(reveal);
        while host.pump(Duration::from_millis(5)) {
            let mut kept = kept.lock().unwrap();
            if kept.views.last() != Some(host.view()) {
                kept.views.push(host.view().clone());
            }
            for item in &host.shown().inbox {
                if !kept.inbox.contains(item) {
                    kept.inbox.push(item.clone());
                }
            }
            drop(kept);
            if flag.load(Ordering::SeqCst) {
                host.end("test over");
            }
        }
    });
    Running {
        stop,
        thread: Some(thread),
        socket,
        held,
    }
}

/// A participant's terminal at the byte level: every line it was sent, as sent.
struct Raw {
    stream: UnixStream,
    reader: BufReader<UnixStream>,
    seat: usize,
    lines: Vec<String>,
}

impl Raw {
    fn join(socket: &Path, name: &str) -> Raw {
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
        let welcome: Value = serde_json::from_str(&raw.lines[0]).unwrap();
        raw.seat = welcome["seat"].as_u64().unwrap() as usize;
        raw
    }

    fn send(&mut self, message: Value) {
        writeln!(self.stream, "{message}").unwrap();
    }

    /// Reads what arrives, waiting at most `wait` for the first line.
    fn read(&mut self, wait: Duration) {
        let mut wait = wait;
        loop {
            self.reader.get_ref().set_read_timeout(Some(wait)).unwrap();
            let mut line = String::new();
            match self.reader.read_line(&mut line) {
                Ok(0) | Err(_) => return,
                Ok(_) => self.lines.push(line.trim_end().to_string()),
            }
            wait = Duration::from_millis(1);
        }
    }

    /// The screens and patches sent.
    fn screens(&self) -> impl Iterator<Item = &String> {
        self.lines
            .iter()
            .filter(|l| l.starts_with(r#"{"type":"screen""#) || l.starts_with(r#"{"type":"patch""#))
    }

    /// The last screen, rebuilt from the last whole one and the patches since.
    fn last_screen(&self) -> Option<tomteach::live::protocol::SeatScreen> {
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
    fn play(&mut self) -> bool {
        let Some(screen) = self.last_screen() else {
            return false;
        };
        if screen.view.current_seat() != Some(self.seat) {
            return false;
        }
        let action = if screen.handoff {
            json!({"action": "ready"})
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

/// Plays a session to its end with `seats`' terminals, each showing its belief map
/// (`map`) throughout, and taking patches after the first screen if `patches`.
fn play_out(run: &Running, names: &[&str], map: bool, patches: bool) -> Vec<Raw> {
    let mut seats: Vec<Raw> = names.iter().map(|n| Raw::join(&run.socket, n)).collect();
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
    }
    seats
}

/// Every number and string in a JSON tree.
fn leaves<'a>(v: &'a Value, numbers: &mut Vec<f64>, strings: &mut Vec<&'a str>) {
    match v {
        Value::Number(n) => numbers.extend(n.as_f64()),
        Value::String(s) => strings.push(s),
        Value::Array(a) => a.iter().for_each(|x| leaves(x, numbers, strings)),
        Value::Object(o) => o.values().for_each(|x| leaves(x, numbers, strings)),
        _ => {}
    }
}

/// The values a seat may not be sent, derived from every full view the host held: the
/// learner's belief (its points and mean), every other seat's model, statements, query,
/// pending step and model error, and — unless `reveal` shows them — the learner's alignment
/// and how its belief took each answer. Values the seat legitimately holds (its own model,
/// its own statements and step, `x*`) are taken out, and so are whole numbers (rounds,
/// counts), which any message has.
fn forbidden(held: &Held, me: usize, reveal: Reveal) -> HashSet<u64> {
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
    }
    for v in &held.views {
        cloud(&v.map.learner, &mut out);
        for (s, m) in v.map.models.iter().enumerate() {
            cloud(m, if s == me { &mut own } else { &mut out });
        }
        for b in v.map.statements.iter().chain([&v.map.query]).flatten() {
            let to = if b.seat == me { &mut own } else { &mut out };
            to.extend(&b.direction);
        }
        for m in &v.metrics {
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
        match &v.pending {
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
        own.extend(&v.target);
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
fn assert_private(seat: &Raw, held: &Held, names: &[&str], reveal: Reveal) {
    let bad = forbidden(held, seat.seat, reveal);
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
        }
    }
}

fn args(dims: usize, rounds: usize) -> SessionArgs {
    SessionArgs {
        seats: Some(parse_seats("human:Ana,human:Ben,sim").unwrap()),
        condition: Some(Condition::Tom2),
        dims: Some(dims),
        particles: Some(400),
        rounds: Some(rounds),
        turns_per_seat: Some(1),
        emd_points: Some(EmdPoints::Reduced(50)),
        ..SessionArgs::default()
    }
}

#[test]
fn a_study_seat_is_sent_nothing_of_another_seat_or_the_learner() {
    let tmp = tempfile::tempdir().unwrap();
    let run = host(tmp.path(), args(3, 6), Reveal::default());
    let seats = play_out(&run, &["Ana", "Ben"], true, false);
    let held = run.end();
    assert!(
        held.inbox.iter().any(|i| i.emd_before.is_some()),
        "no statement was scored"
    );
    for s in &seats {
        // The map was on screen, and so sent: its own model is there to be found.
        let last = s.last_screen().unwrap();
        assert!(last.view.map.models[s.seat].is_some(), "no map was sent");
        assert_private(s, &held, &["Ana", "Ben", "T3"], Reveal::default());
    }
}

#[test]
fn what_study_mode_reveals_is_the_hosts_setting() {
    let tmp = tempfile::tempdir().unwrap();
    let reveal = Reveal {
        alignment: true,
        learner_state: true,
    };
    let run = host(tmp.path(), args(3, 4), reveal);
    let seats = play_out(&run, &["Ana", "Ben"], false, true);
    let held = run.end();
    let last = held.views.last().unwrap();
    for s in &seats {
        assert_private(s, &held, &["Ana", "Ben", "T3"], reveal);
        let screen = s.last_screen().unwrap();
        assert_eq!(screen.visible.reveal, reveal);
        // The team's alignment, every round of it, is shown.
        let sent: Vec<f64> = screen.view.metrics.iter().map(|m| m.alignment).collect();
        let held: Vec<f64> = last.metrics.iter().map(|m| m.alignment).collect();
        assert_eq!(sent, held);
        // No map was on screen, so none was sent.
        assert_eq!(screen.view.map, Default::default());
    }
}

/// Bytes per state change for each participant at d = 20: whole screens, and patches
/// (what changed since the last screen), each with the belief map off screen (the Turn
/// tab, what 80×24 shows first) and on screen. Taking patches with the map off screen,
/// no message is over 16 KB but the one that brings the seat its own teaching slate
/// (every candidate's 20 differences), and no map is sent.
#[test]
fn bytes_per_state_change_per_participant() {
    for (map, patches) in [(false, false), (true, false), (false, true), (true, true)] {
        let tmp = tempfile::tempdir().unwrap();
        let run = host(tmp.path(), args(20, 6), Reveal::default());
        let seats = play_out(&run, &["Ana", "Ben"], map, patches);
        run.end();
        for s in &seats {
            let sizes: Vec<usize> = s.screens().map(|l| l.len() + 1).collect();
            let max = sizes.iter().max().copied().unwrap_or(0);
            let total: usize = sizes.iter().sum();
            println!(
                "d=20, 6 rounds, map {}, {}: seat {} was sent {} screens, {} bytes, mean {} B, max {} B",
                if map { "shown" } else { "hidden" },
                if patches { "patches" } else { "whole screens" },
                s.seat,
                sizes.len(),
                total,
                total / sizes.len().max(1),
                max
            );
            assert!(s.last_screen().unwrap().view.finished());
            if map || !patches {
                continue;
            }
            let mut slates = 0;
            for line in s.screens() {
                assert!(
                    !line.contains("\"models\":[{"),
                    "a map was sent: {line:.200}"
                );
                if line.len() >= 16 * 1024 {
                    assert!(
                        line.contains("\"slate\""),
                        "{} bytes: {line:.300}",
                        line.len()
                    );
                    slates += 1;
                }
            }
            // Its own turns bring a slate each: 6 rounds, two people and a simulated seat.
            assert!(slates <= 2, "{slates} messages over 16 KB");
        }
    }
}

#[test]
fn show_is_checked_and_named() {
    use assert_cmd::Command;
    use predicates::str::contains;
    let tomteach = || Command::cargo_bin("tomteach").unwrap();
    tomteach()
        .args(["host", "--show", "alignment,beliefs"])
        .assert()
        .code(2)
        .stderr(contains("--show"))
        .stderr(contains(
            "unknown item \"beliefs\" (items: alignment, learner-state)",
        ));
    tomteach()
        .args(["host", "--clients", "demo", "--show", "alignment"])
        .assert()
        .code(2)
        .stderr(contains("--show: only with --clients study"));
    assert_eq!(
        Reveal::parse("learner-state"),
        Ok(Reveal {
            alignment: false,
            learner_state: true
        })
    );
    assert_eq!(Reveal::parse(""), Ok(Reveal::default()));
}
