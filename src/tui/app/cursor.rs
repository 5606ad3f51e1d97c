//! This terminal's place on a study page ([`PageCursor`]) and what it needs of a scale,
//! and its draft answer to a probe ([`ProbeCursor`]): kept apart from the app's key
//! handling (`page.rs`, `probing.rs`) so that the console's state ([`super::Ui`]) holds
//! them without importing the app.

use std::cell::Cell;

use crate::sim::probe::{Predicted, Probe, ProbeAnswer, ProbeKind};
use crate::sim::questionnaire::{Answer, Item};

/// This terminal's place on the page on screen: which item has the focus, the values
/// chosen and not yet held by the host, the consent choice, how far a long text is
/// scrolled. Reset whenever another page comes.
#[derive(Debug, Clone, Default)]
pub struct PageCursor {
    /// The page this cursor is for (`None`: no page of one's own on screen).
    pub number: Option<usize>,
    /// The questionnaire's focused item (from 0).
    pub focus: usize,
    /// Answers chosen (or words typed) per item that the host does not hold (yet).
    pub drafts: Vec<Option<Answer>>,
    /// Answers sent per item and not yet held or refused: Enter again sends none twice.
    pub sending: Vec<Option<Answer>>,
    /// Milliseconds the focused item has had the focus (its response time).
    pub focused_ms: u64,
    /// The consent choice highlighted: `Some(true)` "I agree", `Some(false)` "I do not
    /// agree"; none until the participant chooses (Enter alone never consents).
    pub agree: Option<bool>,
    /// "I do not agree" was confirmed once: the next Enter declines (it is final).
    pub confirm_decline: bool,
    /// The first line of a long text shown.
    pub scroll: usize,
    /// How far the text can scroll at the size last drawn (the drawing sets it).
    pub max_scroll: Cell<usize>,
    /// The page was handed in (continue or consent sent) and is still on screen: a second
    /// Enter waits for the host rather than saying the page was left.
    pub sent: bool,
}

/// The scale's points, from its lowest.
pub fn points(item: &Item) -> usize {
    ((item.to - item.from) / item.step.max(1)) as usize + 1
}

/// Where ←/→ start on an unanswered item: the scale's middle, on a step.
pub fn middle(item: &Item) -> i32 {
    item.from + (points(item) as i32 - 1) / 2 * item.step
}

/// The plain words for a page action the host refused (by its code), where the host's
/// own message would name the walk's page numbers.
pub fn plain_refusal(code: &str) -> Option<&'static str> {
    Some(match code {
        "stale_page" => "that key was meant for the page before; nothing was changed",
        "off_scale" => "that answer is not on the scale",
        "answer_form" => "that answer does not fit this question",
        "too_long" => "that answer is too long: shorten it",
        "pages_done" => "you are done with these pages: waiting for the others",
        "left_team" => "you have left the study",
        "page_up" | "no_page" | "not_consent" | "needs_consent" | "not_questionnaire"
        | "item_index" | "persons_page" => "that key does nothing on this page",
        _ => return None,
    })
}

/// This terminal's draft answer to the probe on screen. Reset when another probe comes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ProbeCursor {
    /// The probe this draft is for.
    pub number: usize,
    /// The feature (weights, ranking) or pair (prediction) with the focus.
    pub focus: usize,
    /// Weights: a value per feature, from −1 to +1 in steps of 0.1.
    pub weights: Vec<f64>,
    /// Ranking: the features put in order so far, most first.
    pub order: Vec<usize>,
    /// Prediction: per pair, the choice (`Some(true)`: A) and the confidence (%).
    pub choices: Vec<(Option<bool>, u8)>,
    /// Milliseconds since the probe came on screen (its response time).
    pub ms: u64,
    /// The answer was handed in and the probe is still on screen.
    pub sent: bool,
}

impl ProbeCursor {
    /// A fresh draft for `probe` in `d` features.
    pub fn for_probe(probe: &Probe, d: usize) -> ProbeCursor {
        ProbeCursor {
            number: probe.number,
            weights: vec![0.0; d],
            choices: vec![(None, 50); probe.pairs.len()],
            ..ProbeCursor::default()
        }
    }

    /// The answer drafted, when it is whole (`Err`: what is missing, in words).
    pub fn answer(&self, probe: &Probe, d: usize) -> Result<ProbeAnswer, &'static str> {
        match probe.kind {
            ProbeKind::Weights if self.weights.iter().all(|w| *w == 0.0) => {
                Err("move at least one feature off 0 first (← →)")
            }
            ProbeKind::Weights => Ok(ProbeAnswer::Weights {
                weights: self.weights.clone(),
            }),
            ProbeKind::Ranking if self.order.len() < d => {
                Err("put every feature in order first (its number, or ↑↓ and →)")
            }
            ProbeKind::Ranking => {
                let mut ranks = vec![0; d];
                for (rank, &f) in self.order.iter().enumerate() {
                    ranks[f] = rank + 1;
                }
                Ok(ProbeAnswer::Ranking { ranks })
            }
            ProbeKind::Prediction if self.choices.iter().any(|c| c.0.is_none()) => {
                Err("choose A or B for every pair first (a or b)")
            }
            ProbeKind::Prediction => Ok(ProbeAnswer::Prediction {
                choices: (self.choices.iter())
                    .map(|&(a, confidence)| Predicted {
                        a: a == Some(true),
                        confidence,
                    })
                    .collect(),
            }),
        }
    }
}
