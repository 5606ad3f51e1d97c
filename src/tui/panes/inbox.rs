//! Understanding statements received: each is a feature-difference pair the learner
//! already prefers ("I already prefer A over B"), with the change it made in the
//! receiving seat's model error.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

use super::bars::top_features;
use super::{block, signed, Sight};
use crate::core::statement::StatementPolicy;
use crate::tui::app::InboxItem;

pub struct InboxPane<'a> {
    pub sight: &'a Sight<'a>,
    pub bordered: bool,
}

/// A statement `dir` (a difference A − B the learner already prefers) in the scenario's
/// own terms: the feature it favours most over the one it favours least, as in "The
/// learner already prefers “napkin folded” over “clutter”".
pub fn in_words(names: &[&str], dir: &[f64]) -> String {
    let name = |i: usize| names.get(i).copied().unwrap_or("?");
    let by = |a: &usize, b: &usize| dir[*a].total_cmp(&dir[*b]);
    let (Some(most), Some(least)) = ((0..dir.len()).max_by(by), (0..dir.len()).min_by(by)) else {
        return "The learner told you nothing".into();
    };
    match (dir[most] > 0.0, dir[least] < 0.0) {
        (true, true) => format!(
            "The learner already prefers “{}” over “{}”",
            name(most),
            name(least)
        ),
        (true, false) => format!("The learner already prefers more “{}”", name(most)),
        _ => format!("The learner already prefers less “{}”", name(least)),
    }
}

/// An inbox item in a participant's words ([`Audience::plain`](crate::tui::app::Audience::plain)): what the learner
/// prefers, and how far off the participant's picture of the learner is, before and after.
fn participant_lines(sight: &Sight, item: &InboxItem, fresh: bool) -> Vec<Line<'static>> {
    let t = &sight.theme.inbox;
    let names: Vec<&str> = (sight.scenario.features.iter())
        .map(|f| f.name.as_str())
        .collect();
    let head_style = if fresh { t.fresh } else { t.text };
    let new = if fresh { "new · " } else { "" };
    let Some(dir) = &item.direction else {
        // A threshold policy that stops says so in the participant's words, without the
        // learner's numbers.
        let why = match item.policy.as_ref().map(|n| n.policy) {
            Some(StatementPolicy::Threshold { .. }) => "your picture of it is close enough",
            _ => "nothing it could tell you would sharpen your picture of it",
        };
        return vec![Line::from(Span::styled(
            format!("{new}round {}: nothing new — {why}", item.round),
            head_style,
        ))];
    };
    let mut lines = vec![Line::from(Span::styled(
        format!("{new}round {}: {}.", item.round, in_words(&names, dir)),
        head_style,
    ))];
    if let (Some(b), Some(a)) = (item.reported_before, item.reported_after) {
        let better = a <= b;
        lines.push(Line::from(vec![
            Span::styled(
                format!("  your picture of it: off by {b:.3} → {a:.3} "),
                t.text,
            ),
            Span::styled(
                if better { "(closer)" } else { "(further)" },
                if better { t.better } else { t.worse },
            ),
        ]));
    }
    lines
}

/// The lines of one inbox item.
pub fn item_lines(sight: &Sight, item: &InboxItem, fresh: bool) -> Vec<Line<'static>> {
    if sight.audience.plain() {
        return participant_lines(sight, item, fresh);
    }
    let t = &sight.theme.inbox;
    let names: Vec<&str> = sight
        .scenario
        .features
        .iter()
        .map(|f| f.name.as_str())
        .collect();
    let seat = sight
        .view
        .seats
        .get(item.seat)
        .map_or("?".to_string(), |s| s.name.clone());
    let head_style = if fresh { t.fresh } else { t.text };
    let new = if fresh { "new · " } else { "" };
    match &item.direction {
        Some(dir) => {
            // The reported model error (the seat pane's number); a session that did not
            // measure it shows the scoring estimate, labelled as such.
            let (label, before, after) = match (item.reported_before, item.reported_after) {
                (Some(b), Some(a)) => ("model error", b, a),
                _ => (
                    "scoring estimate of the model error",
                    item.emd_before.unwrap_or(0.0),
                    item.emd_after.unwrap_or(0.0),
                ),
            };
            let delta = after - before;
            let mut lines = vec![
                Line::from(Span::styled(
                    format!(
                        "{new}round {} → {seat}: \"I already prefer A over B\"",
                        item.round
                    ),
                    head_style,
                )),
                Line::from(Span::styled(
                    format!("  largest A−B: {}", top_features(&names, dir, 3)),
                    t.text,
                )),
                Line::from(vec![
                    Span::styled(format!("  {label} {before:.3} → {after:.3} "), t.text),
                    Span::styled(
                        format!(
                            "({}{})",
                            signed(delta, 3),
                            if delta <= 0.0 { " better" } else { " worse" }
                        ),
                        if delta <= 0.0 { t.better } else { t.worse },
                    ),
                ]),
            ];
            lines.extend(policy_line(sight, item));
            lines
        }
        None => vec![
            Line::from(Span::styled(
                format!("{new}round {} → {seat}: (no statement)", item.round),
                head_style,
            )),
            policy_line(sight, item).unwrap_or_else(|| silence_line(sight, item)),
        ],
    }
}

/// Why the statement policy sent a statement or stopped, e.g. "threshold:0.5 · model
/// error 0.410 is below the threshold 0.5: no statement".
fn policy_line(sight: &Sight, item: &InboxItem) -> Option<Line<'static>> {
    let note = item.policy.as_ref()?;
    let style = if note.sent {
        sight.theme.inbox.text
    } else {
        sight.theme.inbox.silence
    };
    Some(Line::from(Span::styled(
        format!("  {} · {}", note.policy, note.reason),
        style,
    )))
}

/// Why a silence under `fixed:u`: no statement would help, or none is true yet.
fn silence_line(sight: &Sight, item: &InboxItem) -> Line<'static> {
    let t = &sight.theme.inbox;
    Line::from(Span::styled(
        match (item.emd_before, item.reported_before) {
            (Some(_), Some(e)) => {
                format!("  silence: no statement would lower the model error {e:.3}")
            }
            (Some(_), None) => "  silence: no statement would lower the model error".to_string(),
            (None, _) => "  silence: the mean statement is not yet true of the learner".to_string(),
        },
        t.silence,
    ))
}

impl Widget for InboxPane<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (sight, vis) = (self.sight, self.sight.vis);
        let items = &vis.inbox;
        let round = sight.view.round;
        let mut lines: Vec<Line> = Vec::new();
        if items.is_empty() {
            let why = if sight.audience.plain() {
                "Nothing yet: what the learner tells you arrives at the start of your turn."
            } else if sight.view.condition.statements().is_some() {
                "No statements yet: they arrive at the start of a turn."
            } else {
                "This condition sends no understanding statements."
            };
            lines.push(Line::from(why).style(sight.theme.base.dim));
        }
        for item in items {
            lines.extend(item_lines(sight, item, item.round == round));
        }
        let p = Paragraph::new(lines).wrap(Wrap { trim: false });
        if self.bordered {
            let title = if sight.audience.plain() {
                " Inbox: what the learner tells you "
            } else {
                " Inbox: understanding statements "
            };
            p.block(block(sight.theme, title, false)).render(area, buf);
        } else {
            p.render(area, buf);
        }
    }
}
