//! A study's bot (`tomteach study run --dry-run`): a participant played by a program
//! through the real join protocol. It joins its seat, agrees to consent, reads every page
//! and answers every questionnaire item with a value (or words) drawn from its own seeded generator;
//! a simulated teacher plays its seat's steps in the blocks (the dry run's seats are stood
//! in, and flagged so in the data). It waits for each screen before its next action, as a
//! person would, so each answer names the page it was meant for.

use std::path::Path;
use std::time::{Duration, Instant};

use rand::RngExt;

use super::conn::{Connection, Received};
use super::protocol::{PageView, ToClient, ToHost, Want, VERSION};
use crate::core::rng::rng_from_seed;
use crate::sim::questionnaire::Answer;
use crate::sim::session::Intent;
use crate::sim::walk::Page;

/// How long a bot waits for the host to say anything before it gives up.
const SILENCE: Duration = Duration::from_secs(60);

/// What a bot did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Played {
    /// Actions sent, and refusals heard back (a bot's every action should be accepted).
    pub actions: usize,
    pub refusals: Vec<String>,
}

/// Plays seat `seat` of the session at `socket` until the host ends it or the walk is
/// over; answers are drawn from `seed`.
pub fn play(socket: &Path, seat: &str, seed: u64) -> Result<Played, String> {
    let mut conn = Connection::connect(socket).map_err(|e| format!("connect: {e}"))?;
    let hello = ToHost::Hello {
        version: VERSION,
        want: Want::Seat {
            seat: seat.to_string(),
            take_over: false,
        },
    };
    conn.send(&hello).map_err(|e| format!("hello: {e}"))?;
    let mut rng = rng_from_seed(seed);
    let mut played = Played::default();
    let mut heard = Instant::now();
    // The last page acted on and how many actions it has had: a bot acts once per screen.
    let mut last: Option<(usize, usize)> = None;
    loop {
        let message = match conn.recv(Duration::from_millis(200)) {
            Ok(Received::Message(m)) => m,
            Ok(Received::Nothing) if heard.elapsed() > SILENCE => {
                return Err(format!("{seat}: the host said nothing for {SILENCE:?}"))
            }
            Ok(Received::Nothing) => continue,
            Ok(Received::Closed) => return Ok(played),
            Err(e) => return Err(format!("{seat}: {e}")),
        };
        heard = Instant::now();
        let screen = match message {
            ToClient::Screen { screen } => screen,
            ToClient::Ping => {
                let _ = conn.send(&ToHost::Pong);
                continue;
            }
            ToClient::Refused { reason, .. } => {
                played.refusals.push(reason);
                last = None;
                continue;
            }
            ToClient::Ended { .. } => return Ok(played),
            ToClient::Error { message } => return Err(format!("{seat}: {message}")),
            _ => continue,
        };
        let (number, page, answers) = match screen.page {
            Some(PageView::Page {
                number,
                page,
                answers,
            }) => (number, page, answers),
            Some(PageView::Finished | PageView::Ended | PageView::Left) => {
                let _ = conn.send(&ToHost::Bye);
                return Ok(played);
            }
            _ => continue,
        };
        let done = answers.iter().filter(|a| a.is_some()).count();
        if last == Some((number, done)) {
            continue;
        }
        last = Some((number, done));
        let page_no = Some(number);
        let action = match page {
            Page::Consent { .. } => Intent::Consent {
                agree: true,
                page: page_no,
            },
            Page::Text { .. } => Intent::Continue { page: page_no },
            Page::Questionnaire { instrument, .. } => {
                let items = instrument.items();
                match (0..items.len()).find(|&i| answers.get(i).is_none_or(Option::is_none)) {
                    Some(item) => {
                        let it = &items[item];
                        let points = (it.to - it.from) / it.step;
                        let value = if it.is_text() {
                            Answer::Words(format!(
                                "a dry run's answer {}",
                                rng.random_range(1..=99)
                            ))
                        } else {
                            Answer::Point(it.from + it.step * rng.random_range(0..=points))
                        };
                        Intent::Respond {
                            item,
                            value,
                            response_ms: None,
                            page: page_no,
                        }
                    }
                    None => Intent::Continue { page: page_no },
                }
            }
        };
        conn.send(&ToHost::Act { action })
            .map_err(|e| format!("{seat}: {e}"))?;
        played.actions += 1;
    }
}
