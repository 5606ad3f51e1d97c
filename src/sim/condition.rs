//! The five experimental conditions of the paper's §6.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::core::statement::StatementKind;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Condition {
    /// Learner-guided: the learner picks balanced cuts from its own belief (eq. 3); no
    /// teacher model exists.
    Evr,
    /// Teacher-guided with every teacher's model replaced by an exact copy of the learner's
    /// belief each round: the no-drift ceiling.
    Ideal,
    /// Teacher-guided; each model sees only its own teacher's queries; no statements.
    Uninformed,
    /// As uninformed, plus `u` mean statements (eq. 5) at the start of each turn.
    Mean,
    /// As uninformed, plus `u` ToM-2 statements (eq. 6) at the start of each turn.
    Tom2,
}

impl Condition {
    pub const ALL: [Condition; 5] = [
        Condition::Evr,
        Condition::Ideal,
        Condition::Uninformed,
        Condition::Mean,
        Condition::Tom2,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Condition::Evr => "evr",
            Condition::Ideal => "ideal",
            Condition::Uninformed => "uninformed",
            Condition::Mean => "mean",
            Condition::Tom2 => "tom2",
        }
    }

    /// Whether teachers choose the queries (and so keep a model of the learner).
    pub fn teacher_guided(self) -> bool {
        self != Condition::Evr
    }

    /// The statement policy of this condition, if it sends statements.
    pub fn statements(self) -> Option<StatementKind> {
        match self {
            Condition::Mean => Some(StatementKind::Mean),
            Condition::Tom2 => Some(StatementKind::Tom2),
            _ => None,
        }
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Condition {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Condition::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown condition '{s}' (expected one of: evr, ideal, uninformed, mean, tom2)"
                )
            })
    }
}
