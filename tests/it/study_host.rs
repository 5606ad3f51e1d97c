//! A study's team on an in-process host, driven through its socket as participants drive
//! it: a participant who hangs up mid-block is covered by a simulated teacher after the
//! protocol's `after_s` and takes the seat back on rejoining, at the page they left; a
//! declined consent hands the seat to a simulated teacher for the rest of the team; a host
//! stopped mid-block continues from the team's files where it stopped.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tomteach::live::host::HostOptions;
use tomteach::live::protocol::{PageView, SeatScreen};
use tomteach::live::socket::Listening;
use tomteach::live::study::TeamRun;
use tomteach::persist::ledger::{Entry, Ledger, Standing, Team};
use tomteach::persist::protocol::Protocol;
use tomteach::persist::save;
use tomteach::persist::store::Store;
use tomteach::sim::questionnaire::Answer;
use tomteach::sim::session::{SeatKind, SessionView};
use tomteach::sim::walk::Page;
use tomteach::sim::Session;

use crate::util::hosting::{options, start, Running};
use crate::util::read;
use crate::util::study::{jsonl, with_a_simulated_partner};
use crate::util::wire::{assert_private, Held, Raw};

/// The paper's design made small (four rounds a block, a practice of two), `edit` applied.
fn study(tmp: &Path, edit: impl Fn(String) -> String) -> PathBuf {
    crate::util::study::small(tmp, 4, 2, edit)
}

/// Team T01, assigned its slot and started as `study run --team next` does.
fn first_team(dir: &Path) -> Team {
    let p = Protocol::load(dir).unwrap();
    let mut ledger = Ledger::load(dir).unwrap();
    let order: Vec<_> = p.design.order(0).iter().map(|&i| p.conditions[i]).collect();
    let assigned = Entry::Assigned {
        at_ms: 0,
        team: "T01".into(),
        slot: 0,
        order: order.clone(),
        dry_run: false,
    };
    ledger.append(dir, assigned).unwrap();
    ledger
        .append(
            dir,
            Entry::Started {
                at_ms: 0,
                team: "T01".into(),
                protocol_sha256: None,
            },
        )
        .unwrap();
    Team {
        code: "T01".into(),
        slot: 0,
        order,
        dry_run: false,
        standing: Standing::Running,
    }
}

/// What the test sees of the host after every pump: the session's view.
type Seen = Arc<Mutex<Option<SessionView>>>;

/// Everything the host held over the team's blocks.
type Kept = Arc<Mutex<Held>>;

/// Hosts team `team` of the study in `dir` from its files (its walk, its block's save).
fn host(dir: &Path, team: Team, socket: PathBuf) -> (Running, Seen, Kept) {
    host_paced(dir, team, socket, 0)
}

/// As [`host`], the simulated seats' steps `pace_ms` apart.
fn host_paced(dir: &Path, team: Team, socket: PathBuf, pace_ms: u64) -> (Running, Seen, Kept) {
    let p = Protocol::load(dir).unwrap();
    let run = TeamRun::open(dir, p.clone(), team).unwrap();
    let block = run.block_now();
    let path = run.block_save(block.number);
    let session = match path.exists() {
        true => save::load(&path).unwrap().1,
        false => Session::new(run.block_config(&block)).unwrap(),
    };
    let mut store = Store::open(&path).unwrap();
    store
        .record(&session, &p.scenario, session.history())
        .unwrap();
    let log = run.dir().join("host.jsonl");
    let seen: Seen = Arc::default();
    let mine = Arc::clone(&seen);
    let kept: Kept = Arc::default();
    let held = Arc::clone(&kept);
    let listening =
        Listening::bind(&socket, &tomteach::live::access::Access::owner_only()).unwrap();
    let running = Running::spawn(
        socket,
        move || {
            let options = HostOptions {
                pace_ms,
                ..options(false, Some(log))
            };
            let mut host = start(session, p.scenario.clone(), Some(store), listening, options);
            host.run_team(run);
            host
        },
        move |h| {
            *mine.lock().unwrap() = Some(h.view().clone());
            held.lock().unwrap().keep(h.view(), h.shown());
        },
    );
    (running, seen, kept)
}

/// Reads `raw` until its last screen satisfies `done`, within 30 s.
fn until(raw: &mut Raw, what: &str, done: impl Fn(&SeatScreen) -> bool) -> SeatScreen {
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        raw.read(Duration::from_millis(50));
        if let Some(s) = raw.last_screen().filter(|s| done(s)) {
            return s;
        }
        assert!(Instant::now() < deadline, "waited 30 s for {what}");
    }
}

fn page_of(s: &SeatScreen) -> Option<(usize, &Page)> {
    match &s.page {
        Some(PageView::Page { number, page, .. }) => Some((*number, page)),
        _ => None,
    }
}

fn act(raw: &mut Raw, action: Value) {
    raw.send(json!({"type": "act", "action": action}));
}

/// Consent and instructions, as a participant does them.
fn agree_and_read(raw: &mut Raw) {
    let s = until(raw, "the consent form", |s| {
        matches!(page_of(s), Some((_, Page::Consent { .. })))
    });
    let (n, _) = page_of(&s).unwrap();
    act(raw, json!({"action": "consent", "agree": true, "page": n}));
    until(raw, "the instructions", |s| {
        page_of(s).is_some_and(|(m, _)| m == n + 1)
    });
    act(raw, json!({"action": "continue", "page": n + 1}));
}

/// The kind of seat 0 the host's session has, within 10 s of it becoming `kind`.
fn wait_kind(seen: &Seen, kind: SeatKind) {
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        let now = seen.lock().unwrap().as_ref().map(|v| v.seats[0].kind);
        if now == Some(kind) {
            return;
        }
        assert!(Instant::now() < deadline, "seat 0 is not {kind:?}: {now:?}");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn a_participant_who_hangs_up_mid_block_is_covered_after_the_wait_and_takes_the_seat_back() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path(), |t| {
        with_a_simulated_partner(t).replace("after_s = 120", "after_s = 1")
    });
    // Simulated steps 5 s apart: nothing moves while the test looks.
    let (running, seen, _) = host_paced(&dir, first_team(&dir), tmp.path().join("h.sock"), 5000);
    let mut p1 = Raw::join(&running.socket, "P1");
    agree_and_read(&mut p1);
    until(&mut p1, "P1's turn", |s| {
        s.page.is_none() && s.view.current_seat() == Some(0)
    });
    let left = Instant::now();
    drop(p1);
    wait_kind(&seen, SeatKind::Simulated);
    assert!(
        left.elapsed() >= Duration::from_secs(1),
        "covered before the protocol's wait"
    );
    let mut p1 = Raw::join(&running.socket, "P1");
    wait_kind(&seen, SeatKind::Human);
    until(&mut p1, "P1's turn again", |s| {
        s.page.is_none() && s.view.current_seat() == Some(0)
    });
    let record = read(&dir.join("teams/T01/host.jsonl"));
    let kinds: Vec<&str> = record
        .lines()
        .filter(|l| l.contains(r#""event":"seat_kind""#))
        .collect();
    assert_eq!(kinds.len(), 2, "{record}");
    assert!(kinds[0].contains(r#""simulated":true"#) && kinds[1].contains(r#""simulated":false"#));
    running.end();
}

#[test]
fn a_team_plays_on_without_a_participant_away_and_their_questionnaire_waits_at_the_same_item() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path(), |t| {
        with_a_simulated_partner(t).replace("after_s = 120", "after_s = 1")
    });
    let (running, _, _) = host(&dir, first_team(&dir), tmp.path().join("h.sock"));
    let mut p1 = Raw::join(&running.socket, "P1");
    agree_and_read(&mut p1);
    until(&mut p1, "P1's turn", |s| {
        s.page.is_none() && s.view.current_seat() == Some(0)
    });
    drop(p1);
    // The team plays on without P1 to the questionnaire after the first condition block,
    // which waits for them.
    let deadline = Instant::now() + Duration::from_secs(60);
    let team = dir.join("teams/T01");
    while !read(&team.join("pages.jsonl")).contains(r#""event":"block_ends","number":2"#) {
        assert!(
            Instant::now() < deadline,
            "the team did not play on without P1"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // Every answer of P1's seat in the blocks was the simulated teacher's, and flagged.
    for b in 1..=2 {
        let log = jsonl(&team.join(format!("block-{b}.events.jsonl")));
        let own: Vec<&Value> = log
            .iter()
            .filter(|l| l["event"] == "answered" && l["seat"] == 0)
            .collect();
        assert!(!own.is_empty());
        assert!(own.iter().all(|a| a["kind"] == "simulated"), "block {b}");
    }
    let mut p1 = Raw::join(&running.socket, "P1");
    let s = until(&mut p1, "the TLX", |s| {
        matches!(page_of(s), Some((_, Page::Questionnaire { .. })))
    });
    let (n, _) = page_of(&s).unwrap();
    act(
        &mut p1,
        json!({"action": "respond", "item": 0, "value": 35, "response_ms": 1200, "page": n}),
    );
    until(
        &mut p1,
        "the first answer kept",
        |s| matches!(&s.page, Some(PageView::Page { answers, .. }) if answers.first() == Some(&Some(Answer::Point(35)))),
    );
    // Hanging up mid-questionnaire and coming back: the same page, the answer kept.
    drop(p1);
    let mut p1 = Raw::join(&running.socket, "P1");
    let s = until(&mut p1, "the TLX again", |s| {
        page_of(s).is_some_and(|(m, _)| m == n)
    });
    assert!(
        matches!(&s.page, Some(PageView::Page { answers, .. }) if answers.first() == Some(&Some(Answer::Point(35))))
    );
    let pages = jsonl(&team.join("pages.jsonl"));
    let answer = pages.iter().find(|l| l["event"] == "responded").unwrap();
    assert_eq!(
        (
            answer["item"].as_u64(),
            answer["value"].as_i64(),
            answer["response_ms"].as_u64()
        ),
        (Some(0), Some(35), Some(1200))
    );
    running.end();
}

#[test]
fn a_declined_consent_with_simulate_hands_the_seat_to_a_simulated_teacher_for_the_team() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path(), |t| {
        t.replace(r#"declined = "end""#, r#"declined = "simulate""#)
    });
    let (running, _, _) = host(&dir, first_team(&dir), tmp.path().join("h.sock"));
    let mut p1 = Raw::join(&running.socket, "P1");
    let mut p2 = Raw::join(&running.socket, "P2");
    let s = until(&mut p2, "the consent form", |s| page_of(s).is_some());
    let (n, _) = page_of(&s).unwrap();
    act(
        &mut p2,
        json!({"action": "consent", "agree": false, "page": n}),
    );
    until(&mut p2, "having left", |s| s.page == Some(PageView::Left));
    // Refused from now on, in words, and nothing of the session's steps.
    act(&mut p2, json!({"action": "continue", "page": n}));
    p2.read(Duration::from_millis(300));
    assert!(p2.lines.iter().any(|l| l.contains(r#""code":"left_team""#)));
    agree_and_read(&mut p1);
    // P1 plays their own turns; P2's seat is the simulated teacher's throughout.
    let team = dir.join("teams/T01");
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        p1.read(Duration::from_millis(50));
        if let Some(s) = p1.last_screen() {
            if matches!(page_of(&s), Some((_, Page::Questionnaire { .. }))) {
                break;
            }
            if s.page.is_none() {
                p1.play();
            }
        }
        assert!(Instant::now() < deadline, "the first block did not end");
    }
    let log = jsonl(&team.join("block-2.events.jsonl"));
    let kinds = |seat: u64| -> Vec<String> {
        log.iter()
            .filter(|l| l["event"] == "answered" && l["seat"] == seat)
            .map(|l| l["kind"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(kinds(0).iter().all(|k| k != "simulated") && !kinds(0).is_empty());
    assert!(kinds(1).iter().all(|k| k == "simulated") && !kinds(1).is_empty());
    let pages = read(&team.join("pages.jsonl"));
    assert!(pages.contains(r#""event":"stood_in","seat":1"#));
    running.end();
}

#[test]
fn a_host_stopped_mid_block_continues_the_team_where_it_stopped() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path(), |t| {
        with_a_simulated_partner(t).replace(r#"policy = "simulate""#, r#"policy = "wait""#)
    });
    let team = first_team(&dir);
    let (running, seen, _) = host(&dir, team.clone(), tmp.path().join("h.sock"));
    let mut p1 = Raw::join(&running.socket, "P1");
    agree_and_read(&mut p1);
    // An answer into the practice block, then the host stops.
    let mut answered = 0;
    let deadline = Instant::now() + Duration::from_secs(30);
    while answered < 1 {
        p1.read(Duration::from_millis(50));
        if p1
            .last_screen()
            .is_some_and(|s| s.page.is_none() && !s.handoff)
            && p1.play()
        {
            answered += 1;
            p1.read(Duration::from_millis(300));
        } else {
            p1.play();
        }
        assert!(Instant::now() < deadline, "P1 could not answer");
    }
    std::thread::sleep(Duration::from_millis(300));
    let before = seen.lock().unwrap().clone().unwrap();
    running.end();
    drop(p1);
    let walk = read(&dir.join("teams/T01/walk.json"));
    assert!(walk.contains(r#""stage": 1"#), "{walk}");
    // The same team again: the practice block at the round it had reached.
    let (running, seen, _) = host(&dir, team, tmp.path().join("h2.sock"));
    let mut p1 = Raw::join(&running.socket, "P1");
    let s = until(&mut p1, "the block again", |s| s.page.is_none());
    assert_eq!(s.view.round, before.round);
    let after = seen.lock().unwrap().clone().unwrap();
    assert_eq!(after.round, before.round);
    assert_eq!(after.metrics, before.metrics);
    assert_eq!(after.pending, before.pending);
    running.end();
}

#[test]
fn with_dropout_end_a_hang_up_ends_the_team_and_the_others_are_not_told_why() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path(), |t| {
        t.replace(r#"policy = "simulate""#, r#"policy = "end""#)
    });
    let (running, _, _) = host(&dir, first_team(&dir), tmp.path().join("h.sock"));
    let p1 = Raw::join(&running.socket, "P1");
    let mut p2 = Raw::join(&running.socket, "P2");
    until(&mut p2, "the consent form", |s| page_of(s).is_some());
    drop(p1);
    until(&mut p2, "the team's end", |s| {
        s.page == Some(PageView::Ended)
    });
    assert!(
        p2.lines.iter().all(|l| !l.contains("hung up")),
        "P2 was told why the team ended"
    );
    let ledger = Ledger::load(&dir).unwrap();
    assert_eq!(ledger.teams[0].standing, Standing::Aborted);
    assert!(read(&dir.join("ledger.jsonl")).contains(r#""why":"P1 hung up""#));
    running.end();
}

/// A whole team, pages and blocks, captured message by message: nothing of another seat's
/// steps, statements or model error, nor of the learner, in anything a seat was sent; and
/// of the pages only its own (the others' answers never, whom it waits for by name only).
#[test]
fn a_study_seat_is_sent_nothing_of_another_seat_through_the_pages_and_blocks() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path(), |t| {
        t.replace(
            r#"seats = ["person", "person"]"#,
            r#"seats = ["person", "person", "sim"]"#,
        )
        .replace("turns_per_seat = 2", "turns_per_seat = 1")
    });
    let (running, _, kept) = host(&dir, first_team(&dir), tmp.path().join("h.sock"));
    let mut seats = [
        Raw::join(&running.socket, "P1"),
        Raw::join(&running.socket, "P2"),
    ];
    for s in &mut seats {
        s.send(json!({"type": "shows", "map": true, "patches": false}));
    }
    // P1 answers every TLX item 35, P2 70; on the 7- and 5-point scales P1 answers the
    // top, P2 one below.
    let values = [35, 70];
    let deadline = Instant::now() + Duration::from_secs(90);
    let mut acted: [Option<String>; 2] = [None, None];
    while !seats.iter().all(|s| {
        s.last_screen()
            .is_some_and(|s| s.page == Some(PageView::Finished))
    }) {
        assert!(Instant::now() < deadline, "the team did not finish");
        for (i, raw) in seats.iter_mut().enumerate() {
            raw.read(Duration::from_millis(10));
            let Some(screen) = raw.last_screen() else {
                continue;
            };
            let key = serde_json::to_string(&screen).unwrap();
            if acted[i].as_deref() == Some(key.as_str()) {
                continue;
            }
            match &screen.page {
                Some(PageView::Page {
                    number,
                    page,
                    answers,
                }) => {
                    let action = match page {
                        Page::Consent { .. } => {
                            json!({"action": "consent", "agree": true, "page": number})
                        }
                        Page::Text { .. } => json!({"action": "continue", "page": number}),
                        Page::Questionnaire { instrument, .. } => {
                            match (0..instrument.items().len())
                                .find(|&k| answers.get(k).is_none_or(Option::is_none))
                            {
                                Some(item) => {
                                    let it = &instrument.items()[item];
                                    let value = if it.to >= 100 {
                                        values[i]
                                    } else {
                                        it.to - i as i32
                                    };
                                    json!({"action": "respond", "item": item, "value": value, "response_ms": 500, "page": number})
                                }
                                None => json!({"action": "continue", "page": number}),
                            }
                        }
                    };
                    act(raw, action);
                }
                None => {
                    raw.play();
                }
                _ => {}
            }
            acted[i] = Some(key);
        }
    }
    running.end();
    let held = std::mem::take(&mut *kept.lock().unwrap());
    for (i, raw) in seats.iter().enumerate() {
        assert_private(raw, &held, &["P1", "P2", "S1"], Default::default());
        let other = values[1 - i];
        for line in raw.screens() {
            let Ok(tomteach::live::protocol::ToClient::Screen { screen }) =
                serde_json::from_str(line)
            else {
                continue;
            };
            match &screen.page {
                Some(PageView::Page { answers, .. }) => {
                    assert!(
                        !answers.contains(&Some(Answer::Point(other))),
                        "P{} was sent P{}'s answers",
                        i + 1,
                        2 - i
                    )
                }
                Some(PageView::Waiting { for_whom, doing }) => {
                    assert_eq!(for_whom, &vec![format!("P{}", 2 - i)]);
                    assert!(!doing.contains(char::is_numeric), "{doing}");
                }
                _ => {}
            }
        }
    }
}

/// Every file under `dir` but the key of names, with what it holds.
fn files(dir: &Path) -> Vec<(PathBuf, String)> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let path = e.unwrap().path();
        if path.is_dir() {
            out.extend(files(&path));
        } else if path.file_name().unwrap() != "names.json" {
            out.push((
                path.clone(),
                String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned(),
            ));
        }
    }
    out
}

#[test]
fn a_name_given_for_the_screen_is_kept_in_the_key_alone() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path(), |t| t);
    let (running, _, _) = host(&dir, first_team(&dir), tmp.path().join("h.sock"));
    let mut p1 = Raw::join(&running.socket, "P1");
    let mut p2 = Raw::join(&running.socket, "P2");
    p2.send(json!({"type": "name", "name": "Benedikt Quill"}));
    p1.send(json!({"type": "name", "name": "\u{7}bell"}));
    agree_and_read(&mut p1);
    let s = until(&mut p1, "waiting for P2", |s| {
        matches!(s.page, Some(PageView::Waiting { .. }))
    });
    assert_eq!(
        s.page,
        Some(PageView::Waiting {
            for_whom: vec!["Benedikt Quill".into()],
            doing: "the consent form".into()
        })
    );
    assert!(
        p1.lines.iter().any(|l| l.contains(r#""code":"bad_name""#)),
        "a control character was taken"
    );
    agree_and_read(&mut p2);
    until(&mut p1, "the practice block", |s| s.page.is_none());
    running.end();
    let key = dir.join("names.json");
    assert_eq!(
        std::fs::metadata(&key).unwrap().permissions().mode() & 0o777,
        0o600
    );
    assert!(
        read(&key).contains(r#""T01-P2": "Benedikt Quill""#),
        "{}",
        read(&key)
    );
    // The study's data package holds codes only: no file of it names anyone in the key.
    let pkg = tmp.path().join("pkg");
    crate::util::tomteach()
        .args(["study", "export"])
        .arg(&dir)
        .arg("--out")
        .arg(&pkg)
        .assert()
        .success();
    let key: std::collections::BTreeMap<String, String> =
        serde_json::from_str(&read(&key)).unwrap();
    assert!(read(&pkg.join("participants.csv")).contains("T01-P2"));
    for (path, text) in files(&dir).into_iter().chain(files(&pkg)) {
        for name in key.values() {
            assert!(
                !text.contains(name.as_str()) && !text.contains("Benedikt"),
                "{} holds the name {name}",
                path.display()
            );
        }
    }
}

#[test]
fn a_timed_page_moves_on_by_itself_and_the_data_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = study(tmp.path(), |t| {
        with_a_simulated_partner(t).replace(
            "kind = \"instructions\"\n",
            "kind = \"instructions\"\ntimeout_s = 1\n",
        )
    });
    let (running, _, _) = host(&dir, first_team(&dir), tmp.path().join("h.sock"));
    let mut p1 = Raw::join(&running.socket, "P1");
    let s = until(&mut p1, "the consent form", |s| page_of(s).is_some());
    let (n, _) = page_of(&s).unwrap();
    act(
        &mut p1,
        json!({"action": "consent", "agree": true, "page": n}),
    );
    let shown = Instant::now();
    until(&mut p1, "the instructions", |s| {
        page_of(s).is_some_and(|(m, _)| m == n + 1)
    });
    // Nobody presses Enter: the page moves on after its second, to the practice block.
    until(&mut p1, "the practice block", |s| s.page.is_none());
    assert!(
        shown.elapsed() >= Duration::from_millis(900),
        "{:?}",
        shown.elapsed()
    );
    let pages = read(&dir.join("teams/T01/pages.jsonl"));
    assert!(
        pages.contains(&format!(r#""event":"timed_out","seat":0,"page":{}"#, n + 1)),
        "{pages}"
    );
    running.end();
}
