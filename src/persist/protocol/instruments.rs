//! The instruments a protocol defines in its `[[instrument]]` tables, checked item by item.

use serde::Deserialize;
use toml::Spanned;

use super::{Instrument, Problem};
use crate::sim::questionnaire::{Defined, Form, Item};
use crate::sim::scenario::line_of;

/// An `[[instrument]]` table: a questionnaire the protocol defines.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct InstrumentFile {
    name: Spanned<String>,
    #[serde(default, rename = "item")]
    items: Vec<Spanned<ItemFile>>,
}

/// One `[[instrument.item]]`: a scale (`from`, `to`, `step`, `low`, `high`, `reverse`), a
/// choice (`choices`) or free text (`words = true`, `max_chars`).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ItemFile {
    id: String,
    text: Option<String>,
    from: Option<i32>,
    to: Option<i32>,
    step: Option<i32>,
    low: Option<String>,
    high: Option<String>,
    #[serde(default)]
    reverse: bool,
    required: Option<bool>,
    choices: Option<Vec<String>>,
    #[serde(default)]
    words: bool,
    max_chars: Option<usize>,
}

/// The longest free text an item may take, and what it takes unless it says.
const MAX_CHARS: usize = 2000;
const DEFAULT_MAX_CHARS: usize = 500;

/// The instruments the protocol defines, each item checked: an id of lower-case letters,
/// digits and `_`, once; a text; then one of a scale of whole points `from` below `to` in
/// steps that divide it, at most 101 points, with the words at each end; a choice of 2 to
/// 9 named options (chosen with a digit); or words, at most `max_chars` (1 to 2000,
/// 500 unless given).
pub(super) fn defined(
    files: &[Spanned<InstrumentFile>],
    text: &str,
) -> Result<Vec<Instrument>, (Option<usize>, Problem)> {
    let at = |span: std::ops::Range<usize>| Some(line_of(text, span.start));
    let mut out: Vec<Instrument> = Vec::new();
    for f in files {
        let name = f.get_ref().name.get_ref().clone();
        let line = at(f.get_ref().name.span());
        if Instrument::built_in(&name).is_some() {
            return Err((line, Problem::BuiltInName(name)));
        }
        if out.iter().any(|i| i.name() == name) {
            return Err((line, Problem::InstrumentTwice(name)));
        }
        if f.get_ref().items.is_empty() {
            return Err((line, Problem::NoItems(name)));
        }
        let mut items: Vec<Item> = Vec::new();
        for it in &f.get_ref().items {
            let (line, i) = (at(it.span()), it.get_ref());
            let bad = |what: String| {
                let item = i.id.clone();
                let instrument = name.clone();
                (
                    line,
                    Problem::BadItem {
                        instrument,
                        item,
                        what,
                    },
                )
            };
            let id_ok = !i.id.is_empty()
                && (i.id.chars()).all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_');
            if !id_ok {
                return Err(bad(
                    "an item's id is lower-case letters, digits and _".into()
                ));
            }
            if items.iter().any(|x| x.id == i.id) {
                return Err(bad("this id is used twice".into()));
            }
            let words = |w: &Option<String>| {
                w.as_deref()
                    .map(str::trim)
                    .filter(|w| !w.is_empty())
                    .map(String::from)
            };
            let Some(question) = words(&i.text) else {
                return Err(bad("it has no `text`: write the question".into()));
            };
            let required = i.required.unwrap_or(true);
            let scale_keys = i.from.is_some()
                || i.to.is_some()
                || i.step.is_some()
                || i.low.is_some()
                || i.high.is_some()
                || i.reverse;
            let item = |from, to, step, low: String, high: String, form| Item {
                id: i.id.clone().into(),
                text: question.clone().into(),
                from,
                to,
                step,
                low: low.into(),
                high: high.into(),
                reverse: i.reverse,
                required,
                form,
            };
            if i.choices.is_some() && i.words {
                return Err(bad(
                    "it has both `choices` and `words`: an item is one or the other".into(),
                ));
            }
            if let Some(choices) = &i.choices {
                if scale_keys || i.max_chars.is_some() {
                    return Err(bad(
                        "a choice has only `choices`: leave out `from`, `to`, `step`, `low`, `high`, `reverse` and `max_chars`".into(),
                    ));
                }
                let options: Vec<String> = choices
                    .iter()
                    .filter_map(|c| words(&Some(c.clone())))
                    .collect();
                if options.len() != choices.len() {
                    return Err(bad("one of its `choices` is empty".into()));
                }
                if !(2..=9).contains(&options.len()) {
                    return Err(bad(format!(
                        "it has {} choices: write 2 to 9 (each is chosen with its digit)",
                        options.len()
                    )));
                }
                if let Some(o) = (1..options.len()).find(|&k| options[..k].contains(&options[k])) {
                    return Err(bad(format!("the choice '{}' is written twice", options[o])));
                }
                let (low, high) = (options[0].clone(), options[options.len() - 1].clone());
                let n = options.len() as i32;
                items.push(item(1, n, 1, low, high, Form::Choice { options }));
                continue;
            }
            if i.words {
                if scale_keys {
                    return Err(bad(
                        "an item answered in words has no scale: leave out `from`, `to`, `step`, `low`, `high` and `reverse`".into(),
                    ));
                }
                let max_chars = i.max_chars.unwrap_or(DEFAULT_MAX_CHARS);
                if !(1..=MAX_CHARS).contains(&max_chars) {
                    return Err(bad(format!(
                        "max_chars = {max_chars}: write 1 to {MAX_CHARS}"
                    )));
                }
                items.push(item(
                    0,
                    0,
                    1,
                    String::new(),
                    String::new(),
                    Form::Text { max_chars },
                ));
                continue;
            }
            if i.max_chars.is_some() {
                return Err(bad(
                    "`max_chars` is for an item answered in words (`words = true`)".into(),
                ));
            }
            let (Some(from), Some(to)) = (i.from, i.to) else {
                return Err(bad(
                    "it has no scale: write `from` and `to` (a scale), `choices` (a choice) or `words = true` (free text)".into(),
                ));
            };
            let (Some(low), Some(high)) = (words(&i.low), words(&i.high)) else {
                return Err(bad(
                    "it has no anchors: write `low` and `high`, the words at each end of its scale"
                        .into(),
                ));
            };
            let step = i.step.unwrap_or(1);
            if from >= to {
                return Err(bad(format!(
                    "its scale runs from {from} to {to}: `from` must be below `to`"
                )));
            }
            // In i64: the widest i32 scale's span overflows an i32.
            let span = i64::from(to) - i64::from(from);
            if step < 1 || span % i64::from(step) != 0 {
                return Err(bad(format!(
                    "step {step} does not divide its scale from {from} to {to}"
                )));
            }
            if span / i64::from(step) + 1 > 101 {
                return Err(bad("its scale has more than 101 points".into()));
            }
            items.push(item(from, to, step, low, high, Form::Scale));
        }
        out.push(Instrument::Defined(Box::new(Defined { name, items })));
    }
    Ok(out)
}
