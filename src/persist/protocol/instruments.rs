//! The instruments a protocol defines in its `[[instrument]]` tables, checked item by item.

use serde::Deserialize;
use toml::Spanned;

use super::{Instrument, Problem};
use crate::sim::questionnaire::{Defined, Item};
use crate::sim::scenario::line_of;

/// An `[[instrument]]` table: a questionnaire the protocol defines.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct InstrumentFile {
    name: Spanned<String>,
    #[serde(default, rename = "item")]
    items: Vec<Spanned<ItemFile>>,
}

/// One `[[instrument.item]]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ItemFile {
    id: String,
    text: Option<String>,
    from: i32,
    to: i32,
    step: Option<i32>,
    low: Option<String>,
    high: Option<String>,
    #[serde(default)]
    reverse: bool,
    required: Option<bool>,
}

/// The instruments the protocol defines, each item checked: an id of lower-case letters,
/// digits and `_`, once; a text; a scale of whole points `from` below `to` in steps that
/// divide it, at most 101 points; the words at each end.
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
            let (Some(low), Some(high)) = (words(&i.low), words(&i.high)) else {
                return Err(bad(
                    "it has no anchors: write `low` and `high`, the words at each end of its scale"
                        .into(),
                ));
            };
            let step = i.step.unwrap_or(1);
            if i.from >= i.to {
                return Err(bad(format!(
                    "its scale runs from {} to {}: `from` must be below `to`",
                    i.from, i.to
                )));
            }
            if step < 1 || (i.to - i.from) % step != 0 {
                return Err(bad(format!(
                    "step {step} does not divide its scale from {} to {}",
                    i.from, i.to
                )));
            }
            if (i.to - i.from) / step + 1 > 101 {
                return Err(bad("its scale has more than 101 points".into()));
            }
            items.push(Item {
                id: i.id.clone().into(),
                text: question.into(),
                from: i.from,
                to: i.to,
                step,
                low: low.into(),
                high: high.into(),
                reverse: i.reverse,
                required: i.required.unwrap_or(true),
            });
        }
        out.push(Instrument::Defined(Box::new(Defined { name, items })));
    }
    Ok(out)
}
