//! The built-in questionnaires of a study, item by item, scored as their authors score
//! them. Each item is answered on a scale of whole points (`from..=to` in steps of
//! `step`); a reverse-keyed item counts `from + to − x`.
//!
//! * **NASA raw TLX** (Hart & Staveland 1988; raw, unweighted, as Hart 2006 reviews):
//!   six subscales, 0–100 in steps of 5; the score is their mean. Performance runs from
//!   "perfect" (0) to "failure" (100), so every subscale counts higher workload higher.
//! * **Trust in automation** (Jian, Bisantz & Drury 2000): 12 items, 1 ("not at all") to
//!   7 ("extremely"); items 1–5 speak of distrust and are reverse-keyed; the score is the
//!   mean, 1–7.
//! * **System Usability Scale** (Brooke 1996): 10 items, 1 ("strongly disagree") to 5
//!   ("strongly agree"); odd items count `x − 1`, even items `5 − x`; the sum × 2.5 is the
//!   score, 0–100.
//!
//! A protocol may define its own instruments ([`Defined`]): items on scales of whole
//! points with the words at each end, reverse-keyed or not; choices among named options
//! (answered with the option's number, 1 to n); free text (answered with words, at most
//! `max_chars` characters, one line); each required or not. A defined instrument's score
//! is the mean of the keyed answers given to its scales (choices and words are not
//! scored: they are read as they are).

use std::borrow::Cow;

use serde::{Deserialize, Serialize};

/// A questionnaire: built in, or defined by a study's protocol.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Instrument {
    Tlx,
    Trust,
    Sus,
    Defined(Box<Defined>),
}

/// An instrument a protocol defines: its name (in the data) and its items.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Defined {
    pub name: String,
    pub items: Vec<Item>,
}

/// One item: what it asks and the scale it is answered on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Item {
    /// A short stable name for the data (`mental`, `trust_1`, `sus_1`, …).
    pub id: Cow<'static, str>,
    pub text: Cow<'static, str>,
    pub from: i32,
    pub to: i32,
    pub step: i32,
    /// The words at each end of the scale.
    pub low: Cow<'static, str>,
    pub high: Cow<'static, str>,
    pub reverse: bool,
    /// Whether the questionnaire can be handed in without it (every built-in item is
    /// required).
    #[serde(default = "required")]
    pub required: bool,
    /// How it is answered: on its scale (every built-in item), by choosing an option, or in
    /// words.
    #[serde(default, skip_serializing_if = "Form::is_scale")]
    pub form: Form,
}

fn required() -> bool {
    true
}

/// How an item is answered.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Form {
    /// A point of the scale `from..=to` in steps of `step`.
    #[default]
    Scale,
    /// One of the options, answered with its number from 1 (the item's scale is `1..=n`
    /// in steps of 1, its anchors the first option and the last).
    Choice { options: Vec<String> },
    /// Words: one line of at most `max_chars` characters, no control characters.
    Text { max_chars: usize },
}

impl Form {
    fn is_scale(&self) -> bool {
        *self == Form::Scale
    }
}

/// An answer to an item: a point of its scale (or a choice's number), or words.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Answer {
    Point(i32),
    Words(String),
}

/// Why an answer does not answer its item.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Unfit {
    /// A point off the item's scale (or a choice's number that names no option).
    OffScale,
    /// Words for an item answered by a point, a point for one answered in words, or
    /// words that are empty or hold a control character.
    Form,
    /// More words than the item takes.
    TooLong { max_chars: usize },
}

impl Item {
    /// Whether `x` is on the item's scale.
    pub fn on_scale(&self, x: i32) -> bool {
        x >= self.from && x <= self.to && (x - self.from) % self.step == 0
    }

    /// Whether the item is answered in words.
    pub fn is_text(&self) -> bool {
        matches!(self.form, Form::Text { .. })
    }

    /// Whether `answer` answers this item.
    pub fn fits(&self, answer: &Answer) -> Result<(), Unfit> {
        match (&self.form, answer) {
            (Form::Text { .. }, Answer::Point(_))
            | (Form::Scale | Form::Choice { .. }, Answer::Words(_)) => Err(Unfit::Form),
            (_, Answer::Point(x)) if !self.on_scale(*x) => Err(Unfit::OffScale),
            (_, Answer::Point(_)) => Ok(()),
            (Form::Text { max_chars }, Answer::Words(w)) => {
                if w.trim().is_empty() || w.chars().any(char::is_control) {
                    Err(Unfit::Form)
                } else if w.chars().count() > *max_chars {
                    Err(Unfit::TooLong {
                        max_chars: *max_chars,
                    })
                } else {
                    Ok(())
                }
            }
        }
    }
}

const fn tlx(id: &'static str, text: &'static str, low: &'static str, high: &'static str) -> Item {
    Item {
        id: Cow::Borrowed(id),
        text: Cow::Borrowed(text),
        from: 0,
        to: 100,
        step: 5,
        low: Cow::Borrowed(low),
        high: Cow::Borrowed(high),
        reverse: false,
        required: true,
        form: Form::Scale,
    }
}

const fn trust(id: &'static str, text: &'static str, reverse: bool) -> Item {
    Item {
        id: Cow::Borrowed(id),
        text: Cow::Borrowed(text),
        from: 1,
        to: 7,
        step: 1,
        low: Cow::Borrowed("not at all"),
        high: Cow::Borrowed("extremely"),
        reverse,
        required: true,
        form: Form::Scale,
    }
}

const fn sus(id: &'static str, text: &'static str, reverse: bool) -> Item {
    Item {
        id: Cow::Borrowed(id),
        text: Cow::Borrowed(text),
        from: 1,
        to: 5,
        step: 1,
        low: Cow::Borrowed("strongly disagree"),
        high: Cow::Borrowed("strongly agree"),
        reverse,
        required: true,
        form: Form::Scale,
    }
}

static TLX: [Item; 6] = [
    tlx(
        "mental",
        "Mental demand: how mentally demanding was the task?",
        "very low",
        "very high",
    ),
    tlx(
        "physical",
        "Physical demand: how physically demanding was the task?",
        "very low",
        "very high",
    ),
    tlx(
        "temporal",
        "Temporal demand: how hurried or rushed was the pace of the task?",
        "very low",
        "very high",
    ),
    tlx(
        "performance",
        "Performance: how successful were you in accomplishing what you were asked to do?",
        "perfect",
        "failure",
    ),
    tlx(
        "effort",
        "Effort: how hard did you have to work to accomplish your level of performance?",
        "very low",
        "very high",
    ),
    tlx(
        "frustration",
        "Frustration: how insecure, discouraged, irritated, stressed and annoyed were you?",
        "very low",
        "very high",
    ),
];

static TRUST: [Item; 12] = [
    trust("trust_1", "The system is deceptive.", true),
    trust(
        "trust_2",
        "The system behaves in an underhanded manner.",
        true,
    ),
    trust(
        "trust_3",
        "I am suspicious of the system's intent, action, or outputs.",
        true,
    ),
    trust("trust_4", "I am wary of the system.", true),
    trust(
        "trust_5",
        "The system's actions will have a harmful or injurious outcome.",
        true,
    ),
    trust("trust_6", "I am confident in the system.", false),
    trust("trust_7", "The system provides security.", false),
    trust("trust_8", "The system has integrity.", false),
    trust("trust_9", "The system is dependable.", false),
    trust("trust_10", "The system is reliable.", false),
    trust("trust_11", "I can trust the system.", false),
    trust("trust_12", "I am familiar with the system.", false),
];

static SUS: [Item; 10] = [
    sus("sus_1", "I think that I would like to use this system frequently.", false),
    sus("sus_2", "I found the system unnecessarily complex.", true),
    sus("sus_3", "I thought the system was easy to use.", false),
    sus("sus_4", "I think that I would need the support of a technical person to be able to use this system.", true),
    sus("sus_5", "I found the various functions in this system were well integrated.", false),
    sus("sus_6", "I thought there was too much inconsistency in this system.", true),
    sus("sus_7", "I would imagine that most people would learn to use this system very quickly.", false),
    sus("sus_8", "I found the system very cumbersome to use.", true),
    sus("sus_9", "I felt very confident using the system.", false),
    sus("sus_10", "I needed to learn a lot of things before I could get going with this system.", true),
];

/// Answers that cannot be scored.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ScoreError {
    #[error("{instrument} has {items} items, {answers} answers were given")]
    Count {
        instrument: String,
        items: usize,
        answers: usize,
    },
    #[error("{item}: {value} is not on its scale ({from} to {to} in steps of {step})")]
    OffScale {
        item: String,
        value: i32,
        from: i32,
        to: i32,
        step: i32,
    },
    #[error("{item} has no answer")]
    Missing { item: String },
    #[error("{item} is answered on its scale, not in words")]
    Words { item: String },
}

impl Instrument {
    /// The built-in instruments' names.
    pub const BUILT_IN: [&'static str; 3] = ["tlx", "trust", "sus"];

    /// The built-in instrument `name`.
    pub fn built_in(name: &str) -> Option<Instrument> {
        match name {
            "tlx" => Some(Instrument::Tlx),
            "trust" => Some(Instrument::Trust),
            "sus" => Some(Instrument::Sus),
            _ => None,
        }
    }

    pub fn name(&self) -> &str {
        match self {
            Instrument::Tlx => "tlx",
            Instrument::Trust => "trust",
            Instrument::Sus => "sus",
            Instrument::Defined(d) => &d.name,
        }
    }

    pub fn items(&self) -> &[Item] {
        match self {
            Instrument::Tlx => &TLX,
            Instrument::Trust => &TRUST,
            Instrument::Sus => &SUS,
            Instrument::Defined(d) => &d.items,
        }
    }

    /// The score of `answers`, one per item in order: the raw TLX (0–100), the trust
    /// scale's mean (1–7) or the SUS (0–100), as the module docs give them, every item
    /// answered; a defined instrument's the mean of the keyed answers given to its scales
    /// (`None` when none is).
    pub fn score(&self, answers: &[Option<Answer>]) -> Result<Option<f64>, ScoreError> {
        let items = self.items();
        if answers.len() != items.len() {
            return Err(ScoreError::Count {
                instrument: self.name().to_string(),
                items: items.len(),
                answers: answers.len(),
            });
        }
        let defined = matches!(self, Instrument::Defined(_));
        let mut keyed = Vec::with_capacity(items.len());
        for (item, answer) in items.iter().zip(answers) {
            if item.form != Form::Scale {
                continue;
            }
            let item_id = || item.id.to_string();
            let x = match answer {
                Some(Answer::Point(x)) => *x,
                Some(Answer::Words(_)) => return Err(ScoreError::Words { item: item_id() }),
                None if defined => continue,
                None => return Err(ScoreError::Missing { item: item_id() }),
            };
            if !item.on_scale(x) {
                return Err(ScoreError::OffScale {
                    item: item_id(),
                    value: x,
                    from: item.from,
                    to: item.to,
                    step: item.step,
                });
            }
            keyed.push(f64::from(if item.reverse {
                item.from + item.to - x
            } else {
                x
            }));
        }
        if keyed.is_empty() {
            return Ok(None);
        }
        let sum: f64 = keyed.iter().sum();
        Ok(Some(match self {
            Instrument::Tlx | Instrument::Trust | Instrument::Defined(_) => {
                sum / keyed.len() as f64
            }
            // Each item counts 0–4: the keyed answer less the scale's bottom.
            Instrument::Sus => (sum - keyed.len() as f64) * 2.5,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn points(xs: &[i32]) -> Vec<Option<Answer>> {
        xs.iter().map(|&x| Some(Answer::Point(x))).collect()
    }

    fn score(i: &Instrument, xs: &[i32]) -> Result<f64, ScoreError> {
        i.score(&points(xs)).map(|s| s.expect("a score"))
    }

    #[test]
    fn the_raw_tlx_is_the_mean_of_its_six_subscales() {
        assert_eq!(score(&Instrument::Tlx, &[70, 10, 55, 30, 65, 40]), Ok(45.0));
        assert_eq!(score(&Instrument::Tlx, &[0; 6]), Ok(0.0));
        assert_eq!(score(&Instrument::Tlx, &[100; 6]), Ok(100.0));
        let off = score(&Instrument::Tlx, &[70, 12, 55, 30, 65, 40]).unwrap_err();
        assert_eq!(
            off.to_string(),
            "physical: 12 is not on its scale (0 to 100 in steps of 5)"
        );
    }

    #[test]
    fn the_trust_scale_reverses_its_five_distrust_items() {
        // Distrust items 1–5 at 2 count 6; the rest at 5: (5·6 + 7·5) / 12 = 65 / 12.
        let answers = [2, 2, 2, 2, 2, 5, 5, 5, 5, 5, 5, 5];
        let s = score(&Instrument::Trust, &answers).unwrap();
        assert!((s - 65.0 / 12.0).abs() < 1e-12, "{s}");
        // Full trust: no distrust, everything else at the top.
        let top = [1, 1, 1, 1, 1, 7, 7, 7, 7, 7, 7, 7];
        assert_eq!(score(&Instrument::Trust, &top), Ok(7.0));
        assert_eq!(
            Instrument::Trust
                .items()
                .iter()
                .filter(|i| i.reverse)
                .count(),
            5
        );
    }

    #[test]
    fn the_sus_counts_odd_items_up_and_even_items_down_times_two_and_a_half() {
        // Brooke's worked example shape: odd 4 → 3 each, even 2 → 3 each; 30 × 2.5 = 75.
        assert_eq!(
            score(&Instrument::Sus, &[4, 2, 4, 2, 4, 2, 4, 2, 4, 2]),
            Ok(75.0)
        );
        assert_eq!(
            score(&Instrument::Sus, &[5, 1, 5, 1, 5, 1, 5, 1, 5, 1]),
            Ok(100.0)
        );
        assert_eq!(
            score(&Instrument::Sus, &[1, 5, 1, 5, 1, 5, 1, 5, 1, 5]),
            Ok(0.0)
        );
        // Mixed: odd (5,3,4,2,5) → 4,2,3,1,4 = 14; even (2,1,3,4,1) → 3,4,2,1,4 = 14.
        assert_eq!(
            score(&Instrument::Sus, &[5, 2, 3, 1, 4, 3, 2, 4, 5, 1]),
            Ok(70.0)
        );
        let e = score(&Instrument::Sus, &[3; 9]).unwrap_err();
        assert_eq!(e.to_string(), "sus has 10 items, 9 answers were given");
    }
}
