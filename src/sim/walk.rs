//! A team's walk through a study's protocol: its [`Stage`]s in order — pages (consent,
//! instructions, questionnaires, breaks, a debrief) that every participant goes through at
//! their own pace, and blocks (a practice block, the condition blocks in the team's
//! order), each a [`Session`](super::Session) of its own.
//!
//! The [`Walk`] is the study's rulebook, ahead of the session's: [`Walk::act`] decides
//! every participant's action first. A page action (`continue`, `consent`, `respond`) is
//! applied here or refused with a typed [`Refusal`] (a key meant for one page never
//! answers another: each action names the page, [`Walk::number`], that was on screen); a
//! session action passes to the block's session only while a block is being played. A
//! stage of pages ends when every participant still in the team has left its last page;
//! a block ends when its session is finished ([`Walk::block_done`]). Who is shown what
//! ([`Walk::page_for`]) is decided here too: a seat's own page, or whom it waits for.
//!
//! The walk keeps no clock and does no I/O; its [`WalkState`] is plain serde data, saved
//! beside a team's block saves so that a team resumes where it stopped.

use serde::{Deserialize, Serialize};

use super::condition::Condition;
use super::questionnaire::{Answer, Instrument, Unfit};
use super::session::{Actor, Intent, Refusal};

/// A page of text a participant reads and leaves with "continue".
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TextKind {
    Instructions,
    Break,
    Debrief,
}

impl TextKind {
    /// The page's title, in the participant's words.
    pub fn title(self) -> &'static str {
        match self {
            TextKind::Instructions => "Instructions",
            TextKind::Break => "A break",
            TextKind::Debrief => "Thank you",
        }
    }
}

/// One page, as every participant meets it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Page {
    /// Agree to take part, or decline and leave.
    Consent { text: String },
    /// A page of text; with `timeout_s` it moves on by itself that many seconds after it
    /// is shown ([`Walk::time_out`]: a timed break).
    Text {
        text_kind: TextKind,
        text: String,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        timeout_s: Option<u64>,
    },
    /// A questionnaire (handed in once its required items are answered); `block` is the block (numbered from 1) it is
    /// about, if it follows one.
    Questionnaire {
        instrument: Instrument,
        block: Option<usize>,
    },
}

impl Page {
    /// What a participant is doing on it, for "waiting for P2 to finish …".
    pub fn doing(&self) -> &'static str {
        match self {
            Page::Consent { .. } => "the consent form",
            Page::Text { text_kind, .. } => match text_kind {
                TextKind::Instructions => "the instructions",
                TextKind::Break => "the break",
                TextKind::Debrief => "the last page",
            },
            Page::Questionnaire { .. } => "the questionnaire",
        }
    }

    /// The page's name in the data (`consent`, `instructions`, `tlx`, …).
    pub fn name(&self) -> &str {
        match self {
            Page::Consent { .. } => "consent",
            Page::Text { text_kind, .. } => match text_kind {
                TextKind::Instructions => "instructions",
                TextKind::Break => "break",
                TextKind::Debrief => "debrief",
            },
            Page::Questionnaire { instrument, .. } => instrument.name(),
        }
    }
}

/// A block: one session of the team, in one condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Block {
    /// Numbered from 1 over the walk's blocks, the practice block included.
    pub number: usize,
    pub condition: Condition,
    /// A practice block (not analysed).
    pub practice: bool,
    pub rounds: usize,
    /// Its place in the team's order of conditions, from 1 (`None` for practice).
    pub position: Option<usize>,
}

/// A stage of the walk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "stage", rename_all = "snake_case")]
pub enum Stage {
    Pages { pages: Vec<Page> },
    Block(Block),
}

/// What happens to a seat whose participant declines consent.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Declined {
    /// A simulated teacher takes the seat (its rows flagged).
    Simulate,
    /// The team ends (aborted; its order goes to the next team).
    End,
}

/// Where one participant is in the current stage of pages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeatWalk {
    /// The page of the current stage they are on (the stage's length once done with it).
    pub page: usize,
    /// The answers given so far on the questionnaire they are on, one per item.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub answers: Vec<Option<Answer>>,
    /// They declined consent and left the team.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub left: bool,
}

/// Where the walk stands: plain data, saved to resume.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WalkState {
    pub stage: usize,
    /// Each seat of the team: where its participant is (`None` for a simulated seat).
    pub seats: Vec<Option<SeatWalk>>,
    /// Why the team ended early, if it did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ended: Option<String>,
}

/// What the walk did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum WalkEvent {
    /// Seat `seat` is shown page `page` ([`Walk::number`]).
    Entered {
        seat: usize,
        page: usize,
    },
    /// Seat `seat` left page `page`.
    Left {
        seat: usize,
        page: usize,
    },
    Consented {
        seat: usize,
        agree: bool,
    },
    Responded {
        seat: usize,
        page: usize,
        item: usize,
        value: Answer,
        response_ms: Option<u64>,
    },
    /// The experimenter moved seat `seat` on from page `page` ([`Walk::advance`]).
    Advanced {
        seat: usize,
        page: usize,
    },
    /// Page `page`'s time ran out for seat `seat`, which moved on ([`Walk::time_out`]).
    TimedOut {
        seat: usize,
        page: usize,
    },
    /// The participant of seat `seat` left the team (declined consent); a simulated
    /// teacher plays the seat from now ([`Declined::Simulate`]).
    StoodIn {
        seat: usize,
    },
    /// Block `number` begins: its session is played from now.
    BlockBegins {
        number: usize,
    },
    /// Block `number`'s session is finished.
    BlockEnds {
        number: usize,
    },
    /// The team ended early.
    Ended {
        why: String,
    },
    /// The walk is over: every stage done.
    Finished,
}

/// What an accepted action does.
#[derive(Debug, Clone, PartialEq)]
pub enum Routed {
    /// Applied to the walk.
    Walked(Vec<WalkEvent>),
    /// A session action, for the block being played.
    Session(Intent),
}

/// What a seat's terminal shows of the walk.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "show", rename_all = "snake_case")]
pub enum PageView {
    /// Its own page (`number` goes back with every action on it), and for a questionnaire
    /// the answers given so far.
    Page {
        number: usize,
        page: Page,
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        answers: Vec<Option<Answer>>,
    },
    /// Done with this stage's pages; the others are not: who, and on what.
    Waiting {
        for_whom: Vec<String>,
        doing: String,
    },
    /// The participant left the team (declined consent).
    Left,
    /// The team ended early (why is the experimenter's to know, not a participant's: it
    /// may be another participant's choice).
    Ended,
    /// Every stage is done.
    Finished,
}

/// A team's walk through its stages.
#[derive(Debug, Clone)]
pub struct Walk {
    stages: Vec<Stage>,
    names: Vec<String>,
    declined: Declined,
    state: WalkState,
}

impl Walk {
    /// A new walk over `stages` for a team whose seats are `names`, `people[s]` telling
    /// whether seat `s` is a participant's. The first stage is entered at once.
    pub fn new(
        stages: Vec<Stage>,
        names: Vec<String>,
        people: &[bool],
        declined: Declined,
    ) -> (Walk, Vec<WalkEvent>) {
        let seats = people
            .iter()
            .map(|&p| p.then(|| SeatWalk::default_at(0)))
            .collect();
        let mut walk = Walk {
            stages,
            names,
            declined,
            state: WalkState {
                stage: 0,
                seats,
                ended: None,
            },
        };
        let events = walk.enter_stage();
        (walk, events)
    }

    /// The walk from a saved state, checked against its stages and seats.
    pub fn restore(
        stages: Vec<Stage>,
        names: Vec<String>,
        declined: Declined,
        state: WalkState,
    ) -> Result<Walk, String> {
        if state.seats.len() != names.len() {
            return Err(format!(
                "{} seats saved, the team has {}",
                state.seats.len(),
                names.len()
            ));
        }
        if state.stage > stages.len() {
            return Err(format!(
                "stage {} saved, the walk has {}",
                state.stage + 1,
                stages.len()
            ));
        }
        Ok(Walk {
            stages,
            names,
            declined,
            state,
        })
    }

    pub fn state(&self) -> &WalkState {
        &self.state
    }

    pub fn stages(&self) -> &[Stage] {
        &self.stages
    }

    /// The block being played, if the current stage is one.
    pub fn block(&self) -> Option<Block> {
        match self.stages.get(self.state.stage)? {
            Stage::Block(b) if self.state.ended.is_none() => Some(*b),
            _ => None,
        }
    }

    /// Whether the walk is over (every stage done, or the team ended).
    pub fn is_over(&self) -> bool {
        self.state.ended.is_some() || self.state.stage >= self.stages.len()
    }

    /// Whether seat `seat`'s participant left the team.
    pub fn has_left(&self, seat: usize) -> bool {
        matches!(self.state.seats.get(seat), Some(Some(w)) if w.left)
    }

    /// Page `index` of stage `stage`'s number, counted over the whole walk from 0: what
    /// every page action names.
    pub fn number(&self, stage: usize, index: usize) -> usize {
        let before: usize = self.stages[..stage.min(self.stages.len())]
            .iter()
            .map(|s| match s {
                Stage::Pages { pages } => pages.len(),
                Stage::Block(_) => 0,
            })
            .sum();
        before + index
    }

    fn pages(&self) -> &[Page] {
        match self.stages.get(self.state.stage) {
            Some(Stage::Pages { pages }) if self.state.ended.is_none() => pages,
            _ => &[],
        }
    }

    /// The page seat `seat` is on, with its number.
    fn page_of(&self, seat: usize) -> Option<(usize, &Page)> {
        let w = self.state.seats.get(seat)?.as_ref().filter(|w| !w.left)?;
        let page = self.pages().get(w.page)?;
        Some((self.number(self.state.stage, w.page), page))
    }

    /// What seat `seat`'s terminal shows of the walk: `None` while a block is played (the
    /// session's screen) or for a simulated seat.
    pub fn page_for(&self, seat: usize) -> Option<PageView> {
        let w = self.state.seats.get(seat)?.as_ref()?;
        if self.state.ended.is_some() {
            return Some(PageView::Ended);
        }
        if w.left {
            return Some(PageView::Left);
        }
        if self.state.stage >= self.stages.len() {
            return Some(PageView::Finished);
        }
        if self.block().is_some() {
            return None;
        }
        if let Some((number, page)) = self.page_of(seat) {
            return Some(PageView::Page {
                number,
                page: page.clone(),
                answers: w.answers.clone(),
            });
        }
        let others: Vec<usize> = (0..self.names.len())
            .filter(|&s| s != seat && self.page_of(s).is_some())
            .collect();
        let doing = others
            .first()
            .and_then(|&s| self.page_of(s))
            .map_or("their pages", |(_, p)| p.doing());
        Some(PageView::Waiting {
            for_whom: others.iter().map(|&s| self.names[s].clone()).collect(),
            doing: doing.to_string(),
        })
    }

    /// What the experimenter's overview says of each seat: its page's name, or `None`
    /// (a simulated seat, or done with this stage).
    pub fn seat_pages(&self) -> Vec<Option<&str>> {
        (0..self.names.len())
            .map(|s| self.page_of(s).map(|(_, p)| p.name()))
            .collect()
    }

    /// Decides `actor`'s `intent` (see the module docs): a page action is applied or
    /// refused; a session action passes only while a block is played.
    pub fn act(&mut self, actor: Actor, intent: Intent) -> Result<Routed, Refusal> {
        if self.is_over() {
            return Err(Refusal::Finished);
        }
        let page_action = intent.is_page_action();
        let seat = match actor {
            Actor::Seat(s) => s,
            Actor::Experimenter if page_action => return Err(Refusal::PersonsPage),
            Actor::Experimenter => {
                return match self.block() {
                    Some(_) => Ok(Routed::Session(intent)),
                    None => Err(Refusal::PageUp),
                }
            }
        };
        if seat >= self.names.len() {
            return Err(Refusal::NoSeat(seat + 1));
        }
        if self.has_left(seat) {
            return Err(Refusal::LeftTeam);
        }
        if !page_action {
            return match self.block() {
                Some(_) => Ok(Routed::Session(intent)),
                None => Err(Refusal::PageUp),
            };
        }
        let (number, page) = match self.page_of(seat) {
            Some((n, p)) => (n, p.clone()),
            None if self.block().is_some() => return Err(Refusal::NoPage),
            None => return Err(Refusal::PagesDone),
        };
        if let Some(typed_for) = intent.page().filter(|&p| p != number) {
            return Err(Refusal::StalePage {
                typed_for,
                now: number,
            });
        }
        let mut events = Vec::new();
        match (intent, &page) {
            (Intent::Consent { agree, .. }, Page::Consent { .. }) => {
                events.push(WalkEvent::Consented { seat, agree });
                if agree {
                    self.leave_page(seat, number, &mut events);
                } else {
                    events.push(WalkEvent::Left { seat, page: number });
                    self.decline(seat, &mut events);
                }
            }
            (Intent::Continue { .. }, Page::Text { .. }) => {
                self.leave_page(seat, number, &mut events)
            }
            (Intent::Continue { .. }, Page::Questionnaire { instrument, .. }) => {
                let w = self.seat_walk(seat);
                let answers = &w.answers;
                let items = instrument.items();
                let missing = (0..items.len())
                    .find(|&i| items[i].required && answers.get(i).is_none_or(Option::is_none));
                if let Some(item) = missing {
                    return Err(Refusal::Unanswered { item: item + 1 });
                }
                self.leave_page(seat, number, &mut events)
            }
            (
                Intent::Respond {
                    item,
                    value,
                    response_ms,
                    ..
                },
                Page::Questionnaire { instrument, .. },
            ) => {
                let items = instrument.items();
                let it = items.get(item).ok_or(Refusal::ItemIndex {
                    len: items.len(),
                    index: item,
                })?;
                match (it.fits(&value), &value) {
                    (Ok(()), _) => {}
                    (Err(Unfit::OffScale), Answer::Point(x)) => {
                        return Err(Refusal::OffScale {
                            value: *x,
                            from: it.from,
                            to: it.to,
                            step: it.step,
                        })
                    }
                    (Err(Unfit::TooLong { max_chars }), _) => {
                        return Err(Refusal::TooLong { max_chars })
                    }
                    (Err(_), _) => {
                        return Err(Refusal::AnswerForm {
                            words: it.is_text(),
                        })
                    }
                }
                let w = self.seat_walk(seat);
                w.answers.resize(items.len(), None);
                w.answers[item] = Some(value.clone());
                events.push(WalkEvent::Responded {
                    seat,
                    page: number,
                    item,
                    value,
                    response_ms,
                });
            }
            (Intent::Consent { .. }, _) => return Err(Refusal::NotConsent),
            (_, Page::Consent { .. }) => return Err(Refusal::NeedsConsent),
            (_, _) => return Err(Refusal::NotQuestionnaire),
        }
        Ok(Routed::Walked(events))
    }

    /// The block's session is finished: the walk goes on to the next stage. Refused
    /// unless a block is being played.
    pub fn block_done(&mut self) -> Result<Vec<WalkEvent>, Refusal> {
        let block = self.block().ok_or(Refusal::NoPage)?;
        let mut events = vec![WalkEvent::BlockEnds {
            number: block.number,
        }];
        self.state.stage += 1;
        events.extend(self.enter_stage());
        Ok(events)
    }

    /// The experimenter moves every participant on a page of text (instructions, a break,
    /// the debrief) to the next page, as if each had pressed "continue": recorded as
    /// [`WalkEvent::Advanced`]. A consent form or a questionnaire is the participant's own
    /// to answer and is left as it is.
    pub fn advance(&mut self) -> Vec<WalkEvent> {
        let mut events = Vec::new();
        for seat in 0..self.names.len() {
            if let Some((number, Page::Text { .. })) = self.page_of(seat) {
                events.push(WalkEvent::Advanced { seat, page: number });
                self.leave_page(seat, number, &mut events);
            }
        }
        events
    }

    /// The page of text seat `seat` is on has a time, and it ran out: the seat moves on,
    /// recorded as [`WalkEvent::TimedOut`]. Nothing for any other page (the walk keeps no
    /// clock: the host says when).
    pub fn time_out(&mut self, seat: usize) -> Vec<WalkEvent> {
        let mut events = Vec::new();
        if let Some((
            number,
            Page::Text {
                timeout_s: Some(_), ..
            },
        )) = self.page_of(seat)
        {
            events.push(WalkEvent::TimedOut { seat, page: number });
            self.leave_page(seat, number, &mut events);
        }
        events
    }

    /// The seconds seat `seat`'s page of text may stay up, if it has a time.
    pub fn timeout_s(&self, seat: usize) -> Option<u64> {
        match self.page_of(seat) {
            Some((_, Page::Text { timeout_s, .. })) => *timeout_s,
            _ => None,
        }
    }

    /// The experimenter ends the team.
    pub fn end(&mut self, why: &str) -> Vec<WalkEvent> {
        if self.is_over() {
            return Vec::new();
        }
        self.state.ended = Some(why.to_string());
        vec![WalkEvent::Ended {
            why: why.to_string(),
        }]
    }

    fn seat_walk(&mut self, seat: usize) -> &mut SeatWalk {
        self.state.seats[seat]
            .as_mut()
            .expect("a page action is checked to be a participant's")
    }

    /// Seat `seat` leaves page `number` for the next, and the stage ends if everyone is
    /// done with it.
    fn leave_page(&mut self, seat: usize, number: usize, events: &mut Vec<WalkEvent>) {
        events.push(WalkEvent::Left { seat, page: number });
        let w = self.seat_walk(seat);
        w.page += 1;
        w.answers.clear();
        if self.page_of(seat).is_some() {
            events.push(WalkEvent::Entered {
                seat,
                page: number + 1,
            });
        }
        self.next_stage_if_done(events);
    }

    fn decline(&mut self, seat: usize, events: &mut Vec<WalkEvent>) {
        self.seat_walk(seat).left = true;
        match self.declined {
            Declined::Simulate => {
                events.push(WalkEvent::StoodIn { seat });
                self.next_stage_if_done(events);
            }
            Declined::End => {
                let why = format!("{} declined consent", self.names[seat]);
                events.extend(self.end(&why));
            }
        }
    }

    fn next_stage_if_done(&mut self, events: &mut Vec<WalkEvent>) {
        let done = (0..self.names.len()).all(|s| self.page_of(s).is_none());
        if done && self.block().is_none() && !self.is_over() {
            self.state.stage += 1;
            events.extend(self.enter_stage());
        }
    }

    /// Enters the current stage: every participant to its first page, or the block
    /// begins; a stage of pages with nobody left to read it is passed.
    fn enter_stage(&mut self) -> Vec<WalkEvent> {
        let mut events = Vec::new();
        loop {
            if self.state.stage >= self.stages.len() {
                events.push(WalkEvent::Finished);
                return events;
            }
            if let Some(b) = self.block() {
                events.push(WalkEvent::BlockBegins { number: b.number });
                return events;
            }
            let first = self.number(self.state.stage, 0);
            let mut anyone = false;
            for (s, w) in self.state.seats.iter_mut().enumerate() {
                if let Some(w) = w.as_mut().filter(|w| !w.left) {
                    *w = SeatWalk::default_at(0);
                    events.push(WalkEvent::Entered {
                        seat: s,
                        page: first,
                    });
                    anyone = true;
                }
            }
            if anyone && !self.pages().is_empty() {
                return events;
            }
            self.state.stage += 1;
        }
    }
}

impl SeatWalk {
    fn default_at(page: usize) -> SeatWalk {
        SeatWalk {
            page,
            answers: Vec::new(),
            left: false,
        }
    }
}

#[cfg(test)]
mod tests;
