//! The setup screen's form: scenario, condition, seats (names, human or simulated).
//! State and key handling only; `panes::setup` draws it.

use ratatui::crossterm::event::{KeyCode, KeyEvent};

use super::args::{seat_specs, SeatArg};
use super::keymap::{Action, KeyMap};
use crate::sim::condition::Condition;
use crate::sim::scenario::{self, Scenario};
use crate::sim::session::{SeatKind, SessionConfig, SessionError, SessionView};

/// The setup form describes a session that cannot start (shown on the form's line).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("setup: {0}")]
pub struct SetupError(#[source] pub SessionError);

pub const MAX_SETUP_SEATS: usize = 8;

#[derive(Debug, Clone, PartialEq)]
pub struct SetupForm {
    /// Built-in scenario names, plus the running scenario if it came from a file.
    pub scenarios: Vec<Scenario>,
    pub scenario: usize,
    pub condition: Condition,
    /// (kind, name) per seat.
    pub seats: Vec<(SeatKind, String)>,
    /// The row under the cursor: 0 scenario, 1 condition, 2 seat count, 3.. seats, then Start.
    pub row: usize,
    /// The human rationality to give human seats.
    pub beta: Option<f64>,
    /// And the tie band ([`SessionConfig::human_tie`]).
    pub tie: f64,
}

pub enum SetupOutcome {
    Stay,
    Cancel,
    Start,
}

impl SetupForm {
    /// The form for starting over from the running session: its scenario (offered beside
    /// the built-in ones), its condition and seats, and the human rationality and tie band
    /// it gives a person.
    pub fn new(running: &Scenario, config: &SessionConfig, view: &SessionView) -> Self {
        let mut scenarios: Vec<Scenario> = scenario::BUILT_IN
            .iter()
            .filter_map(|n| Scenario::built_in(n, None))
            .collect();
        let scenario = match scenarios.iter().position(|s| s.name == running.name) {
            Some(i) if scenarios[i].dim() == running.dim() => i,
            _ => {
                scenarios.push(running.clone());
                scenarios.len() - 1
            }
        };
        SetupForm {
            scenarios,
            scenario,
            condition: view.condition,
            seats: view
                .seats
                .iter()
                .map(|s| (s.kind, s.name.clone()))
                .collect(),
            row: 0,
            beta: config.human_rationality,
            tie: config.human_tie,
        }
    }

    pub fn rows(&self) -> usize {
        3 + self.seats.len() + 1
    }

    pub fn start_row(&self) -> usize {
        self.rows() - 1
    }

    pub fn on_key(&mut self, key: KeyEvent, keymap: &KeyMap) -> SetupOutcome {
        let action = keymap.action(&key);
        let seat_row = self.row.checked_sub(3).filter(|&i| i < self.seats.len());
        match (key.code, action) {
            (KeyCode::Esc, _) => return SetupOutcome::Cancel,
            (KeyCode::Enter, _) => return SetupOutcome::Start,
            (KeyCode::Up, _) => self.row = self.row.saturating_sub(1),
            (KeyCode::Down | KeyCode::Tab, _) => self.row = (self.row + 1).min(self.start_row()),
            (KeyCode::Left | KeyCode::Right, _) => {
                let forward = key.code == KeyCode::Right;
                self.change(forward);
            }
            (KeyCode::Backspace, _) => {
                if let Some(i) = seat_row {
                    self.seats[i].1.pop();
                }
            }
            (KeyCode::Char(c), _) if seat_row.is_some() && !c.is_control() => {
                let i = seat_row.expect("checked");
                if self.seats[i].1.chars().count() < 16 {
                    self.seats[i].1.push(c);
                }
            }
            (_, Some(Action::Quit)) if seat_row.is_none() => return SetupOutcome::Cancel,
            _ => {}
        }
        SetupOutcome::Stay
    }

    fn change(&mut self, forward: bool) {
        let cycle = |i: usize, n: usize| {
            if forward {
                (i + 1) % n
            } else {
                (i + n - 1) % n
            }
        };
        match self.row {
            0 => self.scenario = cycle(self.scenario, self.scenarios.len()),
            1 => {
                let all = Condition::EVERY;
                let i = all.iter().position(|c| *c == self.condition).unwrap_or(0);
                self.condition = all[cycle(i, all.len())];
            }
            2 => {
                if forward && self.seats.len() < MAX_SETUP_SEATS {
                    let n = self.seats.len() + 1;
                    self.seats.push((SeatKind::Simulated, format!("T{n}")));
                } else if !forward && self.seats.len() > 1 {
                    self.seats.pop();
                }
            }
            r if r >= 3 && r - 3 < self.seats.len() => {
                let s = &mut self.seats[r - 3];
                s.0 = s.0.switched();
            }
            _ => {}
        }
    }

    /// The scenario and configuration the form describes (seed and EMD settings kept).
    pub fn config(&self, base: &SessionConfig) -> Result<(Scenario, SessionConfig), SetupError> {
        let scenario = self.scenarios[self.scenario].clone();
        let mut c = scenario.session_config(Some(self.condition));
        if scenario.dim() == base.d {
            c.particles = base.particles;
        }
        c.seed = base.seed;
        c.emd_points = base.emd_points;
        c.statement = base.statement;
        c.query = base.query;
        let args: Vec<SeatArg> = self
            .seats
            .iter()
            .map(|(kind, name)| SeatArg {
                kind: *kind,
                name: Some(name.trim().to_string()).filter(|n| !n.is_empty()),
            })
            .collect();
        c.seats = seat_specs(&args, self.beta, self.tie);
        c.human_rationality = self.beta;
        c.human_tie = self.tie;
        c.validate_new().map_err(SetupError)?;
        Ok((scenario, c))
    }
}
