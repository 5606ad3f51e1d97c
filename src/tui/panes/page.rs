//! A study's page on a participant's terminal, full-screen in place of the session's
//! panes: a page of text, the consent form, a questionnaire one item at a time, or what
//! the participant waits for — in the participant's words only. A text longer than the
//! screen scrolls (↑/↓, PgUp/PgDn); the page's keys are on the bottom line, the host's
//! word on the last key (a refusal) above them.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Clear, Paragraph, Widget};

use super::{block, wrap};
use crate::live::protocol::PageView;
use crate::sim::questionnaire::{Answer, Form, Item};
use crate::sim::session::{Flash, FlashKind};
use crate::sim::walk::Page;
use crate::tui::app::{middle, points, PageCursor};
use crate::tui::theme::Theme;

/// The page screen's props: the look, the host's page, this terminal's place on it and
/// the last message.
pub struct PageScreen<'a> {
    pub theme: &'a Theme,
    pub page: &'a PageView,
    pub cursor: &'a PageCursor,
    pub flash: Option<&'a Flash>,
}

/// "Ana", "Ana and Ben", "Ana, Ben and Cem".
pub fn names(names: &[String]) -> String {
    match names {
        [] => "the others".to_string(),
        [one] => one.clone(),
        [rest @ .., last] => format!("{} and {last}", rest.join(", ")),
    }
}

/// The page's heading.
fn heading(view: &PageView) -> &'static str {
    match view {
        PageView::Page { page, .. } => match page {
            Page::Consent { .. } => "Consent",
            Page::Text { text_kind, .. } => text_kind.title(),
            Page::Questionnaire { .. } => "Questionnaire",
        },
        PageView::Waiting { .. } => "Please wait",
        PageView::Left | PageView::Ended | PageView::Finished => "Thank you",
    }
}

/// `s` seconds in words: "90 seconds", "2 minutes", "1 minute 30 seconds".
fn duration_words(s: u64) -> String {
    let unit = |n: u64, one: &str| format!("{n} {one}{}", if n == 1 { "" } else { "s" });
    match (s / 60, s % 60) {
        (0, secs) => unit(secs, "second"),
        (m, 0) => unit(m, "minute"),
        (m, secs) if m < 2 => unit(m * 60 + secs, "second"),
        (m, secs) => format!("{} {}", unit(m, "minute"), unit(secs, "second")),
    }
}

/// A text's lines at `width`: its paragraphs (between blank lines) reflowed and wrapped, so
/// that a text file written at any width reads at this one; a line that starts a list
/// item (`-`, `*`, `•`) starts a line of its own.
fn text_lines(text: &str, width: usize) -> Vec<String> {
    let mut out = Vec::new();
    let mut paragraph = String::new();
    let flush = |paragraph: &mut String, out: &mut Vec<String>| {
        if !paragraph.is_empty() {
            out.extend(wrap(paragraph, width));
            paragraph.clear();
        }
    };
    for line in text.trim_end().lines() {
        let line = line.trim();
        if line.is_empty() {
            flush(&mut paragraph, &mut out);
            out.push(String::new());
            continue;
        }
        if ["- ", "* ", "• "].iter().any(|m| line.starts_with(m)) {
            flush(&mut paragraph, &mut out);
        }
        if !paragraph.is_empty() {
            paragraph.push(' ');
        }
        paragraph.push_str(line);
    }
    flush(&mut paragraph, &mut out);
    out
}

impl PageScreen<'_> {
    /// The keys of this page, for the bottom line.
    fn keys(&self) -> Vec<(String, &'static str)> {
        let keys = |ks: &[(&str, &'static str)]| -> Vec<(String, &'static str)> {
            ks.iter().map(|(k, w)| (k.to_string(), *w)).collect()
        };
        match self.page {
            PageView::Page { page, .. } => match page {
                Page::Text { .. } => keys(&[
                    ("Enter", "continue"),
                    ("↑↓ PgUp PgDn", "scroll"),
                    ("q", "leave"),
                ]),
                Page::Consent { .. } => keys(&[
                    ("← → y n", "choose"),
                    ("Enter", "confirm"),
                    ("↑↓", "scroll"),
                    ("q", "leave"),
                ]),
                Page::Questionnaire { instrument, .. } => {
                    let item = instrument.items().get(self.cursor.focus);
                    if item.is_some_and(Item::is_text) {
                        // Letters are typed here: `q` leaves from another question.
                        return keys(&[
                            ("type", "your answer"),
                            ("Backspace", "delete"),
                            ("Enter", "save, next"),
                            ("↑↓", "other question"),
                        ]);
                    }
                    let mut out = keys(&[("← →", "change")]);
                    if let Some(n) = item.map(points).filter(|&n| n <= 9) {
                        out.push((format!("1–{n}"), "choose"));
                    }
                    out.extend(keys(&[
                        ("Enter", "save, next"),
                        ("↑↓", "other question"),
                        ("q", "leave"),
                    ]));
                    out
                }
            },
            PageView::Waiting { .. } => keys(&[("q", "leave")]),
            _ => keys(&[("q", "close")]),
        }
    }

    /// A long text in `area`, scrolled to the cursor, and a note when it does not fit.
    fn scrolled(&self, text: &str, area: Rect, note: Rect, buf: &mut Buffer) {
        let t = self.theme;
        let lines = text_lines(text, area.width as usize);
        let rows = area.height as usize;
        let max = lines.len().saturating_sub(rows);
        self.cursor.max_scroll.set(max);
        let from = self.cursor.scroll.min(max);
        let shown: Vec<Line> = (lines.iter().skip(from).take(rows))
            .map(|l| Line::from(l.as_str()).style(t.base.text))
            .collect();
        Paragraph::new(shown).render(area, buf);
        if max > 0 {
            let to = (from + rows).min(lines.len());
            let more = if to < lines.len() {
                "more below: ↓ or PgDn"
            } else {
                "the end: ↑ or PgUp to go back"
            };
            let said = format!("lines {}–{to} of {} · {more}", from + 1, lines.len());
            Paragraph::new(Line::from(said).style(t.base.dim)).render(note, buf);
        }
    }

    fn text_page(&self, text: &str, timeout_s: Option<u64>, area: Rect, buf: &mut Buffer) {
        let [body, note, _, prompt] = Layout::vertical([
            Constraint::Fill(1),
            Constraint::Length(1),
            Constraint::Length(1),
            Constraint::Length(1),
        ])
        .areas(area);
        self.scrolled(text, body, note, buf);
        let said = match (self.cursor.sent, timeout_s) {
            (true, _) => "One moment…".to_string(),
            (false, None) => "Press Enter to continue".to_string(),
            (false, Some(s)) => format!(
                "Press Enter to continue (this page moves on by itself after {})",
                duration_words(s)
            ),
        };
        Paragraph::new(Line::from(said).style(self.theme.status.key)).render(prompt, buf);
    }

    fn consent(&self, text: &str, area: Rect, buf: &mut Buffer) {
        let t = self.theme;
        let [body, note, _, choices, _, prompt] = Layout::vertical([
            Constraint::Fill(1),
            Constraint::Length(1),
            Constraint::Length(1),
            Constraint::Length(1),
            Constraint::Length(1),
            Constraint::Length(2),
        ])
        .areas(area);
        self.scrolled(text, body, note, buf);
        let c = self.cursor;
        let choice = |label: &str, mine: bool| {
            if c.agree == Some(mine) {
                Span::styled(format!("› {label} ‹"), t.query.selected)
            } else {
                Span::styled(format!("  {label}  "), t.base.text)
            }
        };
        let line = Line::from(vec![
            choice("I agree", true),
            Span::raw("      "),
            choice("I do not agree", false),
        ]);
        Paragraph::new(line).centered().render(choices, buf);
        let (said, style) = match (c.agree, c.confirm_decline) {
            _ if c.sent => ("One moment…", t.status.key),
            (None, _) => (
                "Choose with ← → (or y / n), then press Enter.",
                t.base.text,
            ),
            (Some(true), _) => ("Press Enter to agree and continue.", t.status.key),
            (Some(false), false) => ("Press Enter to decline.", t.status.key),
            (Some(false), true) => (
                "Declining is final: you will leave the study. Press Enter again to leave, or Esc to go back.",
                t.status.busy,
            ),
        };
        let lines: Vec<Line> = wrap(said, prompt.width as usize)
            .into_iter()
            .map(|l| Line::from(l).style(style))
            .collect();
        Paragraph::new(lines).centered().render(prompt, buf);
    }

    fn questionnaire(
        &self,
        items: &[Item],
        answers: &[Option<Answer>],
        area: Rect,
        buf: &mut Buffer,
    ) {
        let t = self.theme;
        let c = self.cursor;
        let n = items.len();
        let focus = c.focus.min(n.saturating_sub(1));
        let Some(item) = items.get(focus) else {
            return;
        };
        let held = |i: usize| answers.get(i).cloned().flatten();
        // Words typed and all taken out again are no answer.
        let draft = |i: usize| {
            (c.drafts.get(i).cloned().flatten())
                .filter(|a| !matches!(a, Answer::Words(w) if w.trim().is_empty()))
        };
        let w = area.width as usize;
        let mut lines = Vec::new();
        // "Question 3 of 12", and a mark for each item: answered ●, chosen ◐, not yet ○.
        let mut marks: Vec<Span> = Vec::new();
        for i in 0..n {
            let mark = match (held(i), draft(i)) {
                (_, Some(d)) if Some(&d) != held(i).as_ref() => "◐",
                (Some(_), _) => "●",
                _ => "○",
            };
            let style = if i == focus {
                t.query.selected
            } else {
                t.base.text
            };
            marks.push(Span::styled(mark, style));
            marks.push(Span::raw(" "));
        }
        let title = format!("Question {} of {n}", focus + 1);
        let gap = w.saturating_sub(title.chars().count() + 2 * n);
        let mut top = vec![
            Span::styled(title, t.help.heading),
            Span::raw(" ".repeat(gap)),
        ];
        top.extend(marks);
        lines.push(Line::from(top));
        lines.push(Line::from(""));
        for l in wrap(&item.text, w) {
            lines.push(Line::from(l).style(t.help.heading));
        }
        lines.push(Line::from(""));
        let value = draft(focus).or(held(focus));
        let unsaved = draft(focus).filter(|d| Some(d) != held(focus).as_ref());
        let said = |v: &Answer| match (&item.form, v) {
            (Form::Choice { options }, Answer::Point(k)) => {
                let k = *k as usize;
                options
                    .get(k.wrapping_sub(1))
                    .map_or(k.to_string(), |o| format!("{k}, {o}"))
            }
            (_, Answer::Point(x)) => x.to_string(),
            (_, Answer::Words(w)) => w.clone(),
        };
        match &item.form {
            Form::Scale => {
                let point = match &value {
                    Some(Answer::Point(x)) => Some(*x),
                    _ => None,
                };
                lines.extend(scale(item, point, w, t));
            }
            Form::Choice { options } => lines.extend(choice(options, value.as_ref(), w, t)),
            Form::Text { max_chars } => {
                // What is typed, the draft even when empty (the cursor at its end).
                let typed = match (c.drafts.get(focus).and_then(Option::as_ref), &value) {
                    (Some(Answer::Words(d)), _) | (None, Some(Answer::Words(d))) => d.as_str(),
                    _ => "",
                };
                lines.extend(words_box(typed, *max_chars, w, t));
            }
        }
        lines.push(Line::from(""));
        let (said, style) = match (&value, &unsaved) {
            (Some(Answer::Words(_)), Some(_)) if c.sending.get(focus) == Some(&unsaved) => {
                ("Saving your answer…".to_string(), t.base.text)
            }
            (Some(Answer::Words(_)), Some(_)) => {
                ("Press Enter to save your answer.".to_string(), t.status.key)
            }
            (Some(Answer::Words(_)), None) => ("Your answer is saved.".to_string(), t.base.text),
            (None, _) if item.is_text() => (
                "No answer yet: type it, then press Enter.".to_string(),
                t.base.text,
            ),
            (None, _) => {
                let start = middle(item);
                let start = match &item.form {
                    Form::Choice { .. } => format!("← or → starts at {start}, or press a digit"),
                    _ => format!("← or → starts at {start}"),
                };
                (format!("No answer yet: {start}."), t.base.text)
            }
            (Some(v), Some(_)) if c.sending.get(focus) == Some(&Some(v.clone())) => {
                (format!("Your answer: {} (saving…)", said(v)), t.base.text)
            }
            (Some(v), Some(_)) => (
                format!("Your answer: {} — press Enter to save it.", said(v)),
                t.status.key,
            ),
            (Some(v), None) => (format!("Your answer: {} (saved)", said(v)), t.base.text),
        };
        for l in wrap(&said, w) {
            lines.push(Line::from(l).style(style));
        }
        if !item.required && value.is_none() {
            lines.push(Line::from("This question is optional: Enter skips it.").style(t.base.text));
        }
        let all = (0..n).all(|i| !items[i].required || held(i).is_some());
        let done = all && focus + 1 == n && unsaved.is_none();
        if done {
            lines.push(Line::from(""));
            let said = if c.sent {
                "One moment…"
            } else if items.iter().all(|i| i.required) {
                "Every question has an answer: press Enter to hand in the questionnaire."
            } else {
                "Every question that needs an answer has one: press Enter to hand in the questionnaire."
            };
            for l in wrap(said, w) {
                lines.push(Line::from(l).style(t.status.key));
            }
        }
        Paragraph::new(lines).render(area, buf);
    }

    /// What a participant with no page of their own is told.
    fn message(&self, area: Rect, buf: &mut Buffer) {
        let t = self.theme;
        let said: Vec<String> = match self.page {
            PageView::Waiting { for_whom, doing } => vec![
                format!("Waiting for {} to finish {doing}.", names(for_whom)),
                String::new(),
                "The study goes on when everyone is ready.".into(),
            ],
            PageView::Left => vec![
                "You have left the study. Thank you.".into(),
                String::new(),
                "You may close this window.".into(),
            ],
            // Not why: that may be another participant's choice.
            PageView::Ended => {
                vec!["The session has ended. Thank you for taking part.".into()]
            }
            PageView::Finished => vec!["The study is over. Thank you for taking part.".into()],
            PageView::Page { .. } => Vec::new(),
        };
        let lines: Vec<Line> = said
            .iter()
            .flat_map(|s| wrap(s, area.width as usize))
            .map(|l| Line::from(l).style(t.help.heading))
            .collect();
        let h = (lines.len() as u16).min(area.height);
        let [_, mid, _] = Layout::vertical([
            Constraint::Fill(1),
            Constraint::Length(h),
            Constraint::Fill(1),
        ])
        .areas(area);
        Paragraph::new(lines).centered().render(mid, buf);
    }
}

/// The scale of `item` in `width` columns: the anchors over its ends, a mark for every
/// point (the value `value` filled), and the points' numbers under them (on a scale of
/// more than 9 points, the ends' and the middle's only).
fn scale(item: &Item, value: Option<i32>, width: usize, t: &Theme) -> Vec<Line<'static>> {
    let n = points(item);
    let (low, high) = (item.low.chars().count(), item.high.chars().count());
    // Each point a cell, wide enough for the anchors to sit side by side, at most 6.
    let fit = (width / n).max(1);
    let cell = fit.min(6.max((low + high + 2).div_ceil(n)));
    let bar_w = cell * n;
    let pad = width.saturating_sub(bar_w) / 2;
    let centre = |i: usize| pad + i * cell + cell / 2;
    let (first, last) = (centre(0), centre(n - 1));
    let at = value.map(|v| ((v - item.from) / item.step.max(1)) as usize);
    // The anchors: the low one from the first point, the high one up to the last.
    let low_at = first.saturating_sub(low.min(cell) / 2);
    let high_end = (last + 1 + high.min(cell) / 2).min(width);
    let high_at = high_end.saturating_sub(high).max(low_at + low + 1);
    let anchors = format!(
        "{}{}{}{}",
        " ".repeat(low_at),
        item.low,
        " ".repeat(high_at - low_at - low),
        item.high
    );
    let mut bar: Vec<Span> = vec![Span::raw(" ".repeat(first))];
    for i in 0..n {
        let style: Style = if Some(i) == at {
            t.query.selected
        } else {
            t.query.axis
        };
        let mark = if Some(i) == at { "●" } else { "┼" };
        bar.push(Span::styled(mark, style));
        if i + 1 < n {
            bar.push(Span::styled("─".repeat(cell - 1), t.query.axis));
        }
    }
    let mut labels = vec![' '; width.max(last + 4)];
    let numbered: Vec<usize> = if n <= 9 {
        (0..n).collect()
    } else {
        vec![0, (n - 1) / 2, n - 1]
    };
    for i in numbered {
        let label = (item.from + i as i32 * item.step).to_string();
        let start = centre(i).saturating_sub((label.len() - 1) / 2);
        for (k, ch) in label.chars().enumerate() {
            if let Some(slot) = labels.get_mut(start + k) {
                *slot = ch;
            }
        }
    }
    let labels: String = labels.into_iter().collect();
    vec![
        Line::from(anchors).style(t.base.text),
        Line::from(bar),
        Line::from(labels.trim_end().to_string()).style(t.base.dim),
    ]
}

/// A choice's options, one a line with its digit, the one chosen (`value`) marked.
fn choice(
    options: &[String],
    value: Option<&Answer>,
    width: usize,
    t: &Theme,
) -> Vec<Line<'static>> {
    let chosen = match value {
        Some(Answer::Point(k)) => Some(*k as usize),
        _ => None,
    };
    let mut out = Vec::new();
    for (k, option) in (1..).zip(options) {
        let on = chosen == Some(k);
        let (mark, style) = if on {
            ("●", t.query.selected)
        } else {
            ("○", t.base.text)
        };
        for (i, l) in wrap(option, width.saturating_sub(6).max(1))
            .into_iter()
            .enumerate()
        {
            let lead = if i == 0 {
                format!("  {mark} {k} ")
            } else {
                "      ".to_string()
            };
            out.push(Line::from(vec![
                Span::styled(lead, style),
                Span::styled(l, style),
            ]));
        }
    }
    out
}

/// The most lines of a written answer shown (its end, where the cursor is).
const WORDS_LINES: usize = 5;

/// A written answer in `width` columns, cut into lines as typed (so every space shows),
/// its end and a cursor, and how many characters it may have.
fn words_box(typed: &str, max_chars: usize, width: usize, t: &Theme) -> Vec<Line<'static>> {
    let inner = width.saturating_sub(2).max(1);
    let chars: Vec<char> = typed.chars().chain(['▏']).collect();
    let rows: Vec<String> = chars.chunks(inner).map(|c| c.iter().collect()).collect();
    let skip = rows.len().saturating_sub(WORDS_LINES);
    let mut out: Vec<Line> = rows[skip..]
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let lead = if i == 0 && skip == 0 { "› " } else { "  " };
            Line::from(vec![
                Span::styled(lead, t.base.dim),
                Span::styled(r.clone(), t.query.selected),
            ])
        })
        .collect();
    let count = typed.chars().count();
    let style = if count > max_chars {
        t.status.key
    } else {
        t.base.dim
    };
    out.push(Line::from(format!("  {count} of at most {max_chars} characters")).style(style));
    out
}

/// A screen of the participant's own in place of every pane (a study page, a probe): its
/// title on the top line and round a box at most 80 wide, the last message and the keys
/// on the bottom lines. Returns the box's inside, for the content.
pub fn full_screen(
    t: &Theme,
    title: &str,
    flash: Option<&Flash>,
    keys: &[(String, &str)],
    area: Rect,
    buf: &mut Buffer,
) -> Rect {
    Clear.render(area, buf);
    let [top, body, said, key_line] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Min(0),
        Constraint::Length(1),
        Constraint::Length(1),
    ])
    .areas(area);
    Paragraph::new(format!(" tomteach · {title}"))
        .style(t.banner.text)
        .render(top, buf);
    let [_, mid, _] = Layout::horizontal([
        Constraint::Fill(1),
        Constraint::Max(80),
        Constraint::Fill(1),
    ])
    .areas(body);
    let b = block(t, format!(" {title} "), true);
    let inner = b.inner(mid);
    b.render(mid, buf);
    if let Some(f) = flash {
        let style = match f.kind {
            FlashKind::Info => t.status.flash,
            FlashKind::Warning => t.status.busy,
            FlashKind::Error => t.status.error,
        };
        Paragraph::new(Line::from(format!(" {}", f.text)).style(style)).render(said, buf);
    }
    let mut hint = vec![Span::raw(" ")];
    for (key, what) in keys {
        hint.push(Span::styled(key.clone(), t.status.key));
        hint.push(Span::styled(format!(" {what}   "), t.status.text));
    }
    Paragraph::new(Line::from(hint)).render(key_line, buf);
    Rect {
        x: inner.x + 1,
        width: inner.width.saturating_sub(2),
        ..inner
    }
}

impl Widget for PageScreen<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let title = heading(self.page);
        let content = full_screen(self.theme, title, self.flash, &self.keys(), area, buf);
        match self.page {
            PageView::Page { page, answers, .. } => match page {
                Page::Text {
                    text, timeout_s, ..
                } => self.text_page(text, *timeout_s, content, buf),
                Page::Consent { text } => self.consent(text, content, buf),
                Page::Questionnaire { instrument, .. } => {
                    self.questionnaire(instrument.items(), answers, content, buf)
                }
            },
            _ => self.message(content, buf),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::text_lines;

    #[test]
    fn a_texts_paragraphs_reflow_at_the_screens_width_and_its_list_items_keep_their_lines() {
        let text = "One two\nthree four.\n\n- first\n- second\nwrapped\n";
        assert_eq!(
            text_lines(text, 80),
            ["One two three four.", "", "- first", "- second wrapped"]
        );
        assert_eq!(text_lines("one two three", 7), ["one two", "three"]);
    }

    #[test]
    fn a_pages_time_is_said_in_words() {
        use super::duration_words;
        assert_eq!(duration_words(1), "1 second");
        assert_eq!(duration_words(90), "90 seconds");
        assert_eq!(duration_words(120), "2 minutes");
        assert_eq!(duration_words(150), "2 minutes 30 seconds");
    }
}
