//! `tomteach demo`'s own keys: the next condition, and a restart with a new seed (the
//! target and prior drawn from the seed change with it; a scenario's fixed target stays).

use super::{App, FlashKind};
use crate::sim::Condition;
use crate::tui::keymap::Action;

/// The conditions in the order the demo cycles through them.
pub const CONDITIONS: [Condition; 5] = [
    Condition::Evr,
    Condition::Uninformed,
    Condition::Mean,
    Condition::Tom2,
    Condition::Ideal,
];

impl App {
    /// The scenario's feature names, in order.
    pub fn feature_names(&self) -> Vec<String> {
        self.scenario
            .features
            .iter()
            .map(|f| f.name.clone())
            .collect()
    }

    pub(super) fn demo_key(&mut self, action: Action) {
        let mut config = self.config.clone();
        match action {
            Action::NextCondition => {
                let i = CONDITIONS
                    .iter()
                    .position(|c| *c == config.condition)
                    .map_or(0, |i| (i + 1) % CONDITIONS.len());
                config.condition = CONDITIONS[i];
            }
            Action::NewSeed => config.seed = config.seed.wrapping_add(1),
            _ => return,
        }
        let note = format!(
            "restarted: {} condition, seed {}",
            config.condition, config.seed
        );
        self.restart(self.scenario.clone(), config);
        self.flash(FlashKind::Info, note);
    }
}
