//! A study's pages on a participant's terminal ([`crate::sim::walk`]): the page the host
//! last sent for this seat ([`Link::page`](super::Link::page)) and this terminal's own
//! place on it ([`PageCursor`]), and the keys that become page actions.
//!
//! Every page action names the page on screen when its key was typed (the host's
//! `number`), so a key meant for one page never answers another. What is answered is the
//! host's record (the page's `answers`), not this terminal's: a value chosen here is a
//! draft until the host's next screen holds it. On a new page (and on a rejoin, whose
//! first screen is a new page to this terminal) a questionnaire opens at its first
//! unanswered item, so a participant who reconnects goes on where they were. On an item
//! answered in words every character key is typed (`q` and the digits too); Enter, Tab,
//! the arrows and Backspace keep their meaning.

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::cursor::{middle, points, PageCursor};
use super::App;
use crate::live::protocol::PageView;
use crate::live::worker::Command;
use crate::sim::questionnaire::{Answer, Form, Item, Unfit};
use crate::sim::session::{Actor, FlashKind, Intent};
use crate::sim::walk::Page;
use crate::tui::keymap::Action;

/// What a key does on a page.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PageKey {
    Enter,
    Tab,
    BackTab,
    Left,
    Right,
    Up,
    Down,
    PageUp,
    PageDown,
    Home,
    End,
    Esc,
    Digit(u8),
    Yes,
    No,
}

impl App {
    /// The study page the host last sent for this seat, while one is up.
    pub fn page(&self) -> Option<&PageView> {
        self.link.page.as_ref()
    }

    /// This terminal's place on the page on screen.
    pub fn page_cursor(&self) -> &PageCursor {
        &self.ui.page
    }

    /// The host's page for this seat (from its screen): a new page resets the cursor (a
    /// questionnaire at its first unanswered item); the same page keeps it, dropping the
    /// drafts the host now holds.
    pub(super) fn set_page(&mut self, page: Option<PageView>) {
        let number = match &page {
            Some(PageView::Page { number, .. }) => Some(*number),
            _ => None,
        };
        let kind = |p: &Option<PageView>| p.as_ref().map(std::mem::discriminant);
        let same_kind = kind(&page) == kind(&self.link.page);
        if number != self.ui.page.number || !same_kind {
            let answers: &[Option<Answer>] = match &page {
                Some(PageView::Page { answers, .. }) => answers,
                _ => &[],
            };
            let items = match &page {
                Some(PageView::Page {
                    page: Page::Questionnaire { instrument, .. },
                    ..
                }) => instrument.items().len(),
                _ => 0,
            };
            let focus = (0..items)
                .find(|&i| answers.get(i).is_none_or(Option::is_none))
                .unwrap_or(items.saturating_sub(1));
            if self.ui.page.number.is_some() || number.is_some() {
                // A note about the page before does not belong to this one.
                self.link.shown.flash = None;
            }
            self.ui.page = PageCursor {
                number,
                focus,
                drafts: vec![None; items],
                sending: vec![None; items],
                ..PageCursor::default()
            };
        } else if let Some(PageView::Page { answers, .. }) = &page {
            let c = &mut self.ui.page;
            for ((draft, sending), held) in c.drafts.iter_mut().zip(&mut c.sending).zip(answers) {
                if held.is_some() {
                    *sending = None;
                    if draft == held {
                        *draft = None;
                    }
                }
            }
        }
        self.link.page = page;
    }

    /// The host refused a page action: whatever was handed in is on screen again.
    pub(super) fn page_refused(&mut self) {
        self.ui.page.sent = false;
        self.ui.page.sending.iter_mut().for_each(|s| *s = None);
    }

    /// Time passing on a page (the focused item's response time).
    pub(super) fn page_tick(&mut self, ms: u64) {
        if self.ui.page.number.is_some() {
            self.ui.page.focused_ms += ms;
        }
    }

    /// A key while a page is up. `q` asks before leaving (at once once the study is over
    /// for this participant), ctrl-c leaves; the rest are the page's.
    pub(super) fn page_key(&mut self, key: KeyEvent) {
        if self.typing_key(&key) {
            return;
        }
        let action = self.ui.keymap.action(&key);
        let ctrl_c =
            key.code == KeyCode::Char('c') && key.modifiers.contains(KeyModifiers::CONTROL);
        let Some(pk) = page_key(&key, action) else {
            match action {
                Some(Action::Quit) if ctrl_c => self.quit = true,
                Some(Action::Quit) => match self.link.page {
                    Some(PageView::Page { .. } | PageView::Waiting { .. }) => {
                        self.ui.confirm_quit = true
                    }
                    _ => self.quit = true,
                },
                Some(Action::Theme) => self.next_theme(),
                _ => {}
            }
            return;
        };
        let Some(PageView::Page { number, page, .. }) = self.link.page.clone() else {
            return;
        };
        match page {
            Page::Text { .. } => self.text_key(pk, number),
            Page::Consent { .. } => self.consent_key(pk, number),
            Page::Questionnaire { instrument, .. } => {
                self.questionnaire_key(pk, number, instrument.items())
            }
        }
    }

    fn send_page(&mut self, intent: Intent) {
        if self.failure.is_none() {
            self.link
                .outbox
                .push(Command::Act(Actor::Experimenter, intent));
        }
    }

    /// Scrolling a long text; whether the key was one.
    fn scroll_key(&mut self, pk: PageKey) -> bool {
        let c = &mut self.ui.page;
        let max = c.max_scroll.get();
        c.scroll = match pk {
            PageKey::Up => c.scroll.saturating_sub(1),
            PageKey::Down => c.scroll + 1,
            PageKey::PageUp => c.scroll.saturating_sub(10),
            PageKey::PageDown => c.scroll + 10,
            PageKey::Home => 0,
            PageKey::End => max,
            _ => return false,
        }
        .min(max);
        true
    }

    /// Hands the page in (continue or consent), once.
    fn hand_in(&mut self, intent: Intent) {
        if !std::mem::replace(&mut self.ui.page.sent, true) {
            self.send_page(intent);
        }
    }

    fn text_key(&mut self, pk: PageKey, number: usize) {
        if pk == PageKey::Enter {
            self.hand_in(Intent::Continue { page: Some(number) });
        } else {
            self.scroll_key(pk);
        }
    }

    fn consent_key(&mut self, pk: PageKey, number: usize) {
        if self.scroll_key(pk) {
            return;
        }
        let c = &mut self.ui.page;
        let chosen = match pk {
            PageKey::Left | PageKey::Yes => Some(true),
            PageKey::Right | PageKey::No => Some(false),
            PageKey::Tab | PageKey::BackTab => Some(!c.agree.unwrap_or(false)),
            PageKey::Esc => {
                c.confirm_decline = false;
                return;
            }
            _ => None,
        };
        if let Some(agree) = chosen {
            c.agree = Some(agree);
            c.confirm_decline = false;
            return;
        }
        if pk != PageKey::Enter || c.sent {
            return;
        }
        match (c.agree, c.confirm_decline) {
            (None, _) => self.flash(
                FlashKind::Info,
                "choose \"I agree\" or \"I do not agree\" first (← →, y or n), then press Enter",
            ),
            (Some(false), false) => c.confirm_decline = true,
            (Some(agree), _) => self.hand_in(Intent::Consent {
                agree,
                page: Some(number),
            }),
        }
    }

    /// The focused item of the questionnaire on screen, when it is answered in words.
    fn words_item(&self) -> Option<(usize, Option<Answer>)> {
        let Some(PageView::Page {
            page: Page::Questionnaire { instrument, .. },
            answers,
            ..
        }) = &self.link.page
        else {
            return None;
        };
        let focus = self.ui.page.focus;
        instrument.items().get(focus).filter(|i| i.is_text())?;
        Some((focus, answers.get(focus).cloned().flatten()))
    }

    /// A key typed on an item answered in words: a character (no ctrl or alt) goes into its
    /// draft, Backspace takes the last one out; whether the key was one of these (every
    /// other key is the page's, so Enter, Tab and the arrows work as on any item).
    fn typing_key(&mut self, key: &KeyEvent) -> bool {
        let Some((focus, held)) = self.words_item() else {
            return false;
        };
        let plain = !key
            .modifiers
            .intersects(KeyModifiers::CONTROL | KeyModifiers::ALT);
        let c = &mut self.ui.page;
        let held_words = || match &held {
            Some(Answer::Words(w)) => w.clone(),
            _ => String::new(),
        };
        let mut words = match c.drafts.get(focus).cloned().flatten() {
            Some(Answer::Words(w)) => w,
            _ => held_words(),
        };
        match key.code {
            KeyCode::Char(ch) if plain && !ch.is_control() => words.push(ch),
            KeyCode::Backspace if plain => {
                words.pop();
            }
            _ => return false,
        }
        if c.drafts.len() <= focus {
            c.drafts.resize(focus + 1, None);
        }
        c.drafts[focus] = Some(Answer::Words(words));
        // A note about the answer before ("write an answer first") is out of date.
        self.link.shown.flash = None;
        true
    }

    fn questionnaire_key(&mut self, pk: PageKey, number: usize, items: &[Item]) {
        let answers = match &self.link.page {
            Some(PageView::Page { answers, .. }) => answers.clone(),
            _ => return,
        };
        let held = |i: usize| answers.get(i).cloned().flatten();
        let n = items.len();
        let c = &mut self.ui.page;
        c.drafts.resize(n, None);
        c.sending.resize(n, None);
        let focus = c.focus.min(n.saturating_sub(1));
        let Some(item) = items.get(focus) else {
            return;
        };
        // Words typed and all taken out again are no answer.
        let empty = |a: &Answer| matches!(a, Answer::Words(w) if w.trim().is_empty());
        let draft_now = c.drafts[focus].clone().filter(|a| !empty(a));
        let shown = draft_now.clone().or(held(focus));
        let refocus = |c: &mut PageCursor, to: usize| {
            if to != c.focus {
                c.focus = to;
                c.focused_ms = 0;
            }
        };
        let mut note = None;
        match pk {
            PageKey::Left | PageKey::Right if !item.is_text() => {
                let step = if pk == PageKey::Left {
                    -item.step
                } else {
                    item.step
                };
                let value = match shown {
                    Some(Answer::Point(v)) => (v + step).clamp(item.from, item.to),
                    _ => middle(item),
                };
                c.drafts[focus] = Some(Answer::Point(value));
            }
            PageKey::Digit(d) if !item.is_text() => {
                let count = points(item);
                if count > 9 {
                    note = Some("on this scale, choose with ← and →".to_string());
                } else if (d as usize) <= count {
                    c.drafts[focus] =
                        Some(Answer::Point(item.from + (i32::from(d) - 1) * item.step));
                } else if matches!(item.form, Form::Choice { .. }) {
                    note = Some(format!("choose 1 to {count}"));
                } else {
                    note = Some(format!("this scale goes from 1 to {count}"));
                }
            }
            PageKey::Up | PageKey::BackTab => refocus(c, focus.saturating_sub(1)),
            PageKey::Down => refocus(c, (focus + 1).min(n - 1)),
            PageKey::Home if !item.is_text() => refocus(c, 0),
            PageKey::End if !item.is_text() => refocus(c, n - 1),
            PageKey::Enter | PageKey::Tab => {
                let draft = draft_now.filter(|v| {
                    Some(v) != held(focus).as_ref() && Some(v) != c.sending[focus].as_ref()
                });
                // Every required item answered (an optional one may be left out).
                let all = (0..n).all(|i| !items[i].required || held(i).is_some());
                // Required, not answered, nor an answer on its way to the host.
                let open: Vec<usize> = (0..n)
                    .filter(|&i| items[i].required && held(i).is_none() && c.sending[i].is_none())
                    .collect();
                if let Some(value) = draft {
                    if let Err(unfit) = item.fits(&value) {
                        note = Some(match unfit {
                            Unfit::TooLong { max_chars } => format!(
                                "that is more than {max_chars} characters: shorten it (Backspace)"
                            ),
                            _ => "that answer does not fit this question".to_string(),
                        });
                    } else {
                        let response_ms = Some(c.focused_ms);
                        c.sending[focus] = Some(value.clone());
                        // The next item, or on the last the first left unanswered.
                        let next = if focus + 1 < n {
                            focus + 1
                        } else {
                            open.iter().copied().find(|&i| i != focus).unwrap_or(focus)
                        };
                        refocus(c, next);
                        self.send_page(Intent::Respond {
                            item: focus,
                            value,
                            response_ms,
                            page: Some(number),
                        });
                    }
                } else if shown.is_none() && item.required {
                    note = Some(answer_keys(item));
                } else if focus + 1 < n {
                    refocus(c, focus + 1);
                } else if pk == PageKey::Enter && all {
                    self.hand_in(Intent::Continue { page: Some(number) });
                } else if let Some(&first) = open.first() {
                    refocus(c, first);
                    note = Some(format!("question {} has no answer yet", first + 1));
                }
            }
            _ => {}
        }
        if let Some(note) = note {
            self.flash(FlashKind::Info, note);
        }
    }
}

/// What to do on a required item with no answer yet.
fn answer_keys(item: &Item) -> String {
    match item.form {
        Form::Text { .. } => "write an answer first (type it, then press Enter)".to_string(),
        _ if points(item) <= 9 => format!("choose an answer first (← → or 1–{})", points(item)),
        _ => "choose an answer first (← →)".to_string(),
    }
}

/// A key as a page reads it: Enter, Tab, the arrows, the page keys, Esc, the digits and
/// `y`/`n` as they are; otherwise what the keymap binds it to (`h`/`l` move the value, `j`/`k`
/// the focus, as elsewhere). `None`: not a page's key.
fn page_key(key: &KeyEvent, action: Option<Action>) -> Option<PageKey> {
    let plain = !key
        .modifiers
        .intersects(KeyModifiers::CONTROL | KeyModifiers::ALT);
    let raw = match key.code {
        KeyCode::Enter => Some(PageKey::Enter),
        KeyCode::Tab if key.modifiers.contains(KeyModifiers::SHIFT) => Some(PageKey::BackTab),
        KeyCode::Tab => Some(PageKey::Tab),
        KeyCode::BackTab => Some(PageKey::BackTab),
        KeyCode::Left => Some(PageKey::Left),
        KeyCode::Right => Some(PageKey::Right),
        KeyCode::Up => Some(PageKey::Up),
        KeyCode::Down => Some(PageKey::Down),
        KeyCode::PageUp => Some(PageKey::PageUp),
        KeyCode::PageDown => Some(PageKey::PageDown),
        KeyCode::Home => Some(PageKey::Home),
        KeyCode::End => Some(PageKey::End),
        KeyCode::Esc => Some(PageKey::Esc),
        KeyCode::Char(c @ '1'..='9') if plain => Some(PageKey::Digit(c as u8 - b'0')),
        KeyCode::Char('y' | 'Y') if plain => Some(PageKey::Yes),
        KeyCode::Char('n' | 'N') if plain => Some(PageKey::No),
        _ => None,
    };
    if raw.is_some() {
        return raw;
    }
    match action? {
        Action::Confirm => Some(PageKey::Enter),
        Action::Increase => Some(PageKey::Right),
        Action::Decrease => Some(PageKey::Left),
        Action::Up => Some(PageKey::Up),
        Action::Down => Some(PageKey::Down),
        Action::Back => Some(PageKey::Esc),
        _ => None,
    }
}
