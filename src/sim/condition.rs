//! The five experimental conditions of the paper's §6, and the other belief-only
//! acquisition rules ([`crate::core::acquisition`]) as learner-guided conditions beside
//! EVR.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::core::acquisition::AcquisitionRule;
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
    /// Learner-guided by information gain.
    #[serde(rename = "info-gain")]
    InfoGain,
    /// Learner-guided by expected volume removal.
    #[serde(rename = "volume-removal")]
    VolumeRemoval,
    /// Learner-guided by Thompson sampling (a query splitting two belief samples).
    Thompson,
    /// Learner-guided by query-by-committee disagreement.
    Disagreement,
    /// Learner-guided by uniformly random queries.
    Random,
}

impl Condition {
    pub const ALL: [Condition; 5] = [
        Condition::Evr,
        Condition::Ideal,
        Condition::Uninformed,
        Condition::Mean,
        Condition::Tom2,
    ];

    /// Every condition: the paper's five, then the other learner-guided rules.
    pub const EVERY: [Condition; 10] = [
        Condition::Evr,
        Condition::Ideal,
        Condition::Uninformed,
        Condition::Mean,
        Condition::Tom2,
        Condition::InfoGain,
        Condition::VolumeRemoval,
        Condition::Thompson,
        Condition::Disagreement,
        Condition::Random,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Condition::Ideal => "ideal",
            Condition::Uninformed => "uninformed",
            Condition::Mean => "mean",
            Condition::Tom2 => "tom2",
            c => c.rule().map_or("", AcquisitionRule::name),
        }
    }

    /// The acquisition rule of a learner-guided condition (`None` when teachers choose).
    pub fn rule(self) -> Option<AcquisitionRule> {
        Some(match self {
            Condition::Evr => AcquisitionRule::Evr,
            Condition::InfoGain => AcquisitionRule::InfoGain,
            Condition::VolumeRemoval => AcquisitionRule::VolumeRemoval,
            Condition::Thompson => AcquisitionRule::Thompson,
            Condition::Disagreement => AcquisitionRule::Disagreement,
            Condition::Random => AcquisitionRule::Random,
            Condition::Ideal | Condition::Uninformed | Condition::Mean | Condition::Tom2 => {
                return None
            }
        })
    }

    /// The learner-guided condition of a rule.
    pub fn of_rule(rule: AcquisitionRule) -> Condition {
        Condition::EVERY
            .into_iter()
            .find(|c| c.rule() == Some(rule))
            .expect("every rule is a condition")
    }

    /// Whether teachers choose the queries (and so keep a model of the learner).
    pub fn teacher_guided(self) -> bool {
        self.rule().is_none()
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

/// A name that is none of [`Condition::EVERY`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown condition '{0}' (expected one of: {names})",
    names = Condition::EVERY.map(|c| c.name()).join(", ")
)]
pub struct UnknownCondition(pub String);

impl FromStr for Condition {
    type Err = UnknownCondition;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Condition::EVERY
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| UnknownCondition(s.to_string()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_serialise_alike_and_rules_are_learner_guided() {
        for c in Condition::EVERY {
            assert_eq!(c.name().parse::<Condition>(), Ok(c));
            assert_eq!(
                serde_json::to_string(&c).unwrap(),
                format!("\"{}\"", c.name())
            );
            if let Some(rule) = c.rule() {
                assert!(!c.teacher_guided());
                assert_eq!(Condition::of_rule(rule), c);
                assert_eq!(rule.name(), c.name());
            }
        }
        assert!(Condition::ALL
            .iter()
            .filter(|c| !c.teacher_guided())
            .eq([&Condition::Evr]));
    }
}
