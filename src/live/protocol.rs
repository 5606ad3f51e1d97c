//! The messages between a host and the terminals attached to it, version [`VERSION`].
//!
//! Each message is one JSON object on one line (newline-delimited JSON), tagged by its
//! `"type"`. A client opens with [`ToHost::Hello`], stating the protocol version and what it
//! wants (the list of seats, or a seat); the host answers [`ToClient::Welcome`] (then the
//! seat's [`SeatScreen`] whenever it changes, and [`ToClient::Progress`] while a
//! full-belief EMD is computed for its step), [`ToClient::Roster`], or
//! [`ToClient::Refused`] and closes. A client sends actions ([`Intent`]s), never state: the
//! session's rulebook checks each for the seat the connection holds, and a refusal names
//! its [`Refusal::code`]. Anything the host cannot read gets
//! [`ToClient::Error`] and that client alone is disconnected.
//!
//! A watcher ([`Want::Watch`], a host started with `--clients demo`) is answered
//! [`ToClient::Watching`] and then sent what a demo client sees; it holds no seat and may
//! not act. The host pings every attached client ([`ToClient::Ping`]) and detaches one that
//! has not been heard from (any message, [`ToHost::Pong`] the least) within its heartbeat
//! timeout: a connection that went silent without closing frees its seat.

use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

use crate::core::reduction::EmdRun;
use crate::core::transport::SimplexProgress;
use crate::sim::scenario::Scenario;
#[cfg(test)]
use crate::sim::session::{Given, Preference};
use crate::sim::session::{Intent, Refusal, SeatKind, SessionView, Visible};
pub use crate::sim::walk::PageView;

/// How often a client waiting on a full-belief EMD hears how far it has got.
pub const PROGRESS_EVERY: Duration = Duration::from_millis(250);

/// A full-belief EMD under way ([`EmdRun`]) as it crosses the connection: its clock as the
/// seconds since it started.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EmdProgress {
    pub sources: usize,
    pub targets: usize,
    pub estimate_s: f64,
    pub elapsed_s: f64,
    pub progress: Option<SimplexProgress>,
}

impl EmdProgress {
    pub fn of(run: &EmdRun) -> Self {
        EmdProgress {
            sources: run.sources,
            targets: run.targets,
            estimate_s: run.estimate_s,
            elapsed_s: run.started.elapsed().as_secs_f64(),
            progress: run.progress,
        }
    }

    /// The run again, on this side's clock.
    pub fn run(&self) -> EmdRun {
        let elapsed = Duration::try_from_secs_f64(self.elapsed_s).unwrap_or_default();
        EmdRun {
            sources: self.sources,
            targets: self.targets,
            estimate_s: self.estimate_s,
            started: Instant::now()
                .checked_sub(elapsed)
                .unwrap_or_else(Instant::now),
            progress: self.progress,
        }
    }
}

/// The protocol version a hello must state.
pub const VERSION: u32 = 2;

/// The longest frame (one message, without its newline) either side accepts: 1 MiB.
pub const MAX_FRAME: usize = 1 << 20;

/// From a client to the host.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ToHost {
    /// The first message: the client's protocol version and what it wants.
    Hello { version: u32, want: Want },
    /// An action for the seat this client holds.
    Act { action: Action },
    /// How the client takes its screens, sent after the welcome and whenever it changes:
    /// whether its belief map is on screen (a tab or pane) — the host sends a seat's map
    /// (most of a screen's bytes) only while it is, and none until told — and whether it
    /// takes each screen after the first as a [`ToClient::Patch`]. Optional: a client that
    /// never says gets whole screens without the map.
    Shows {
        map: bool,
        #[serde(default)]
        patches: bool,
    },
    /// In a study: the name the participant would be called by on the others' screens
    /// ("waiting for Ana …"), kept only in the study's key of names, never in its data.
    Name { name: String },
    /// The client is leaving; its seat is freed.
    Bye,
    /// The answer to [`ToClient::Ping`]: this client is still there.
    Pong,
}

/// What a client asks for in its hello.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Want {
    /// The session's seats and who holds them (`tomteach join --list`).
    List,
    /// A person seat, by name or by number from 1; `take_over` replaces a terminal that
    /// holds it.
    Seat { seat: String, take_over: bool },
    /// A read-only viewer of a `--clients demo` session (a classroom): no seat, never
    /// counted as a participant, sent what a demo client sees (`tomteach join --watch`).
    Watch,
}

/// A participant's input for their seat's pending step: the session's own [`Intent`],
/// checked by its rulebook ([`Session::act`](crate::sim::session::Session::act)) for the
/// seat the connection holds.
pub type Action = Intent;

/// From the host to a client.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ToClient {
    /// The seat is this client's.
    Welcome {
        version: u32,
        session: String,
        seat: usize,
        /// The task and its features, to draw the seat's screen with.
        scenario: Box<Scenario>,
    },
    /// This client watches the session (the answer to [`Want::Watch`]); its screens
    /// follow.
    Watching {
        version: u32,
        session: String,
        /// The task and its features, to draw the screens with.
        scenario: Box<Scenario>,
    },
    /// Is this client still there? Answered with [`ToHost::Pong`]; sent to every attached
    /// client about every third of the host's heartbeat timeout.
    Ping,
    /// The seats of the session and who holds them (the answer to [`Want::List`]).
    Roster {
        session: String,
        seats: Vec<SeatStatus>,
    },
    /// The seat's view, sent on attaching and after every change.
    Screen { screen: Box<SeatScreen> },
    /// The seat's view as what changed since the last one sent (to a client that takes
    /// patches, [`ToHost::Shows`]): see [`super::patch`].
    Patch { patch: serde_json::Value },
    /// The removed mass of a composed query (the answer to [`Action::Score`]).
    Score {
        direction: Vec<f64>,
        removed_mass: Option<f64>,
    },
    /// An action or a hello that was refused: why, in words, and as a stable snake_case
    /// `code` (an action's is its [`Refusal::code`]). After a refused hello the host closes
    /// the connection; after a refused action the seat stays attached, and `action` names
    /// the refused action's tag (`"answer"`, `"score"`, …) where the host knows it.
    Refused {
        reason: String,
        code: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        action: Option<String>,
    },
    /// The client sent something the host cannot read; the connection is closed.
    Error { message: String },
    /// The session ended (and was saved); the connection is closed.
    Ended { message: String },
    /// The exact full-belief EMD the host is computing for this client's step (`None`:
    /// done), as the host's status line shows it: sent when one starts and ends, and about
    /// every [`PROGRESS_EVERY`] while it runs.
    Progress { emd: Option<EmdProgress> },
}

impl ToClient {
    /// A refused hello, with its code.
    pub fn refused(code: &str, reason: impl Into<String>) -> Self {
        ToClient::Refused {
            reason: reason.into(),
            code: code.to_string(),
            action: None,
        }
    }

    /// A refused action (its tag, where known), as the rulebook refused it.
    pub fn refusal(refusal: &Refusal, action: Option<&str>) -> Self {
        ToClient::Refused {
            reason: refusal.to_string(),
            code: refusal.code().to_string(),
            action: action.map(str::to_string),
        }
    }
}

/// A seat as `join --list` and the experimenter's overview show it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeatStatus {
    pub name: String,
    pub kind: SeatKind,
    /// The terminal attached to it, if any.
    pub attached: Option<Attachment>,
}

/// Who holds a seat, and since when.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Attachment {
    pub uid: u32,
    pub pid: Option<u32>,
    /// Unix time in milliseconds.
    pub since_ms: u64,
}

/// What one seat's terminal is sent: the session as that seat may see it
/// ([`SessionView::seen_by`]) and what the session's events have shown it ([`Visible`]),
/// both computed by `sim` for that seat's viewer, and whether its hand-off card is up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeatScreen {
    pub view: SessionView,
    pub visible: Visible,
    /// "Next teacher: NAME": the seat's turn has come and the card is not yet confirmed.
    pub handoff: bool,
    /// The experimenter has paused play (the simulated seats wait), so that the terminal
    /// says so rather than that something is being computed.
    #[serde(default)]
    pub paused: bool,
    /// In a study ([`crate::sim::walk`]): the page the seat is on, or whom it waits for;
    /// `None` while a block is played (and outside a study).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub page: Option<PageView>,
}

/// A seat that `join --seat` cannot have; `people` are the person seats' names.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NoSeat {
    #[error("no seat \"{wanted}\" in this session (person seats: {})", people.join(", "))]
    Unknown { wanted: String, people: Vec<String> },
    #[error("seat \"{seat}\" is simulated; person seats: {}", people.join(", "))]
    Simulated { seat: String, people: Vec<String> },
}

impl NoSeat {
    /// The `refused` message's code.
    pub fn code(&self) -> &'static str {
        "no_seat"
    }
}

/// The seat `wanted` names among `seats`: a name (exact, then ignoring case) or a number
/// from 1. Only person seats may be joined.
pub fn resolve_seat(seats: &[SeatStatus], wanted: &str) -> Result<usize, NoSeat> {
    let found = seats
        .iter()
        .position(|s| s.name == wanted)
        .or_else(|| {
            seats
                .iter()
                .position(|s| s.name.eq_ignore_ascii_case(wanted))
        })
        .or_else(|| {
            wanted
                .parse::<usize>()
                .ok()
                .filter(|n| (1..=seats.len()).contains(n))
                .map(|n| n - 1)
        });
    let people = || {
        seats
            .iter()
            .filter(|s| s.kind == SeatKind::Human)
            .map(|s| s.name.clone())
            .collect()
    };
    match found {
        None => Err(NoSeat::Unknown {
            wanted: wanted.to_string(),
            people: people(),
        }),
        Some(i) if seats[i].kind != SeatKind::Human => Err(NoSeat::Simulated {
            seat: seats[i].name.clone(),
            people: people(),
        }),
        Some(i) => Ok(i),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seats() -> Vec<SeatStatus> {
        [
            ("Ana", SeatKind::Human),
            ("Ben", SeatKind::Human),
            ("T3", SeatKind::Simulated),
        ]
        .into_iter()
        .map(|(n, k)| SeatStatus {
            name: n.into(),
            kind: k,
            attached: None,
        })
        .collect()
    }

    #[test]
    fn a_seat_is_named_or_numbered_and_must_be_a_persons() {
        assert_eq!(resolve_seat(&seats(), "Ben"), Ok(1));
        assert_eq!(resolve_seat(&seats(), "ana"), Ok(0));
        assert_eq!(resolve_seat(&seats(), "2"), Ok(1));
        let e = resolve_seat(&seats(), "T3").unwrap_err();
        assert!(
            matches!(&e, NoSeat::Simulated { seat, .. } if seat == "T3"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "seat \"T3\" is simulated; person seats: Ana, Ben"
        );
        assert!(matches!(
            resolve_seat(&seats(), "4"),
            Err(NoSeat::Unknown { .. })
        ));
        assert_eq!(
            resolve_seat(&seats(), "Cy").unwrap_err().to_string(),
            "no seat \"Cy\" in this session (person seats: Ana, Ben)"
        );
    }

    #[test]
    fn messages_read_as_documented() {
        let hello: ToHost = serde_json::from_str(
            r#"{"type":"hello","version":1,"want":{"kind":"seat","seat":"Ana","take_over":false}}"#,
        )
        .unwrap();
        assert_eq!(
            hello,
            ToHost::Hello {
                version: 1,
                want: Want::Seat {
                    seat: "Ana".into(),
                    take_over: false
                }
            }
        );
        let act: ToHost = serde_json::from_str(
            r#"{"type":"act","action":{"action":"pick","index":2,"preference":"b","response_ms":1200}}"#,
        )
        .unwrap();
        assert_eq!(
            act,
            ToHost::Act {
                action: Action::Pick {
                    index: 2,
                    preference: Preference::B,
                    response_ms: Some(1200),
                    given: Given::default(),
                }
            }
        );
        let watch: ToHost =
            serde_json::from_str(r#"{"type":"hello","version":2,"want":{"kind":"watch"}}"#)
                .unwrap();
        assert_eq!(
            watch,
            ToHost::Hello {
                version: 2,
                want: Want::Watch
            }
        );
        assert_eq!(
            serde_json::to_string(&ToClient::Ping).unwrap(),
            r#"{"type":"ping"}"#
        );
        let pong: ToHost = serde_json::from_str(r#"{"type":"pong"}"#).unwrap();
        assert_eq!(pong, ToHost::Pong);
        // Version 2's additions to an answer are optional and written only when set.
        let act: ToHost = serde_json::from_str(
            r#"{"type":"act","action":{"action":"answer","preference":"a","response_ms":null,"round":3}}"#,
        )
        .unwrap();
        assert_eq!(
            act,
            ToHost::Act {
                action: Action::Answer {
                    preference: Preference::A,
                    response_ms: None,
                    given: Given::round(3),
                }
            }
        );
        let back = serde_json::to_string(&act).unwrap();
        assert_eq!(
            back,
            r#"{"type":"act","action":{"action":"answer","preference":"a","response_ms":null,"round":3}}"#
        );
        let composed = ToHost::Act {
            action: Action::Compose {
                direction: vec![0.1, -0.30000000000000004],
                preference: Preference::A,
                response_ms: Some(5),
                given: Given::default(),
            },
        };
        let text = serde_json::to_string(&composed).unwrap();
        assert_eq!(
            text,
            r#"{"type":"act","action":{"action":"compose","direction":[0.1,-0.30000000000000004],"preference":"a","response_ms":5}}"#
        );
        assert_eq!(serde_json::from_str::<ToHost>(&text).unwrap(), composed);
        let refused =
            serde_json::to_string(&ToClient::refusal(&Refusal::HandoffUnread, Some("pick")))
                .unwrap();
        assert_eq!(
            refused,
            r#"{"type":"refused","reason":"the hand-off card is not yet confirmed","code":"handoff_unread","action":"pick"}"#
        );
    }
}
