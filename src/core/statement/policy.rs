//! Statement policies: how many understanding statements a hand-off sends.
//!
//! The paper sends a fixed number `u` at every hand-off (§4.2, §6) and leaves open when a
//! statement is worth its cost: "each statement adds interruption and workload for the
//! human teacher", while the model error — the EMD `D(model ‖ learner)` of eq. 6 between
//! the explicit model the learner keeps of the incoming teacher and its own belief — is
//! the diagnostic that could decide it. A policy turns that trace into a rule:
//!
//! * `fixed:u` — `u` statements, the paper's protocol;
//! * `threshold:θ[@u]` — the best statement, again and again while the model error is
//!   above `θ` (at least `θ`: `threshold:0@u` is `fixed:u`), at most `u`;
//! * `gain:κ[@u]` — the best statement while it lowers the model error by at least `κ`
//!   (and lowers it at all), at most `u`.
//!
//! Without `@u` the most a policy sends is the session's budget. The text has no commas,
//! so a policy is one entry of a comma-separated list.
//!
//! Both rules decide on EMDs, so both hold to [`DECISION_TOLERANCE`] (1e-9 relative), as
//! the ToM-2 choice does: the error is below `θ` only when clearly below
//! ([`StatementPolicy::below_threshold`]), and a statement lowers the error only when the
//! error after it is clearly below the error before, by at least `κ` less the tolerance
//! ([`StatementPolicy::gains_enough`]). A statement that leaves the model as it was (the
//! same error to the bit) is then never sent by `gain:0`, whatever the solver's last bits.

use serde::{Deserialize, Serialize};

use crate::core::transport::{clearly_below, DECISION_TOLERANCE};

/// How many statements a hand-off sends (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(into = "String", try_from = "String")]
pub enum StatementPolicy {
    Fixed(usize),
    /// Send while the model error is not below `theta`.
    Threshold {
        theta: f64,
        max: Option<usize>,
    },
    /// Send while the statement lowers the model error by at least `kappa`.
    Gain {
        kappa: f64,
        max: Option<usize>,
    },
}

impl StatementPolicy {
    /// `threshold:θ`'s stop: the model error `error` is below `theta` by more than
    /// [`DECISION_TOLERANCE`] (relative to the larger), so an error within the tolerance of
    /// `θ` counts as reaching it ("at least θ") whatever its last bits.
    pub fn below_threshold(error: f64, theta: f64) -> bool {
        clearly_below(error, theta)
    }

    /// `gain:κ`'s keep: the model error `after` the statement is clearly below the error
    /// `before` it ([`clearly_below`]), and the gain `before − after` reaches `kappa` to
    /// within [`DECISION_TOLERANCE`] of the two errors (a gain is a difference of EMDs, so
    /// its last bits are theirs).
    pub fn gains_enough(before: f64, after: f64, kappa: f64) -> bool {
        let slack = DECISION_TOLERANCE * before.abs().max(after.abs());
        clearly_below(after, before) && before - after >= kappa - slack
    }

    /// The most statements a hand-off sends under this policy, `budget` unless it says.
    pub fn max(&self, budget: usize) -> usize {
        match *self {
            StatementPolicy::Fixed(u) => u,
            StatementPolicy::Threshold { max, .. } | StatementPolicy::Gain { max, .. } => {
                max.unwrap_or(budget)
            }
        }
    }

    /// The max the text gives (`fixed:u`'s `u`, `@u`), if any.
    pub fn given_max(&self) -> Option<usize> {
        match *self {
            StatementPolicy::Fixed(u) => Some(u),
            StatementPolicy::Threshold { max, .. } | StatementPolicy::Gain { max, .. } => max,
        }
    }

    /// Whether this is the paper's fixed number of statements.
    pub fn is_fixed(&self) -> bool {
        matches!(self, StatementPolicy::Fixed(_))
    }

    /// The policy's name: `fixed`, `threshold` or `gain`.
    pub fn name(&self) -> &'static str {
        match self {
            StatementPolicy::Fixed(_) => "fixed",
            StatementPolicy::Threshold { .. } => "threshold",
            StatementPolicy::Gain { .. } => "gain",
        }
    }
}

impl std::fmt::Display for StatementPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            StatementPolicy::Fixed(u) => write!(f, "fixed:{u}"),
            StatementPolicy::Threshold { theta: x, max }
            | StatementPolicy::Gain { kappa: x, max } => {
                write!(f, "{}:{x}", self.name())?;
                match max {
                    Some(u) => write!(f, "@{u}"),
                    None => Ok(()),
                }
            }
        }
    }
}

/// A text that is no policy, with what was wrong.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PolicyError {
    #[error("unknown statement policy '{0}' (expected fixed:U, threshold:θ[@U] or gain:κ[@U])")]
    Unknown(String),
    #[error("'{0}' is not a number of statements (a whole number, 0 or more)")]
    Count(String),
    #[error("the {what} '{got}' is not a number of 0 or more")]
    Level { what: &'static str, got: String },
}

impl std::str::FromStr for StatementPolicy {
    type Err = PolicyError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let unknown = || PolicyError::Unknown(s.to_string());
        let (name, rest) = s.trim().split_once(':').ok_or_else(unknown)?;
        let count = |t: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| PolicyError::Count(t.trim().to_string()))
        };
        let level = |what: &'static str, t: &str| match t.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
            _ => Err(PolicyError::Level {
                what,
                got: t.trim().to_string(),
            }),
        };
        let (x, max) = match rest.split_once('@') {
            Some((x, u)) => (x, Some(count(u)?)),
            None => (rest, None),
        };
        match name.trim() {
            "fixed" if max.is_none() => Ok(StatementPolicy::Fixed(count(x)?)),
            "threshold" => Ok(StatementPolicy::Threshold {
                theta: level("threshold θ", x)?,
                max,
            }),
            "gain" => Ok(StatementPolicy::Gain {
                kappa: level("gain κ", x)?,
                max,
            }),
            _ => Err(unknown()),
        }
    }
}

impl From<StatementPolicy> for String {
    fn from(p: StatementPolicy) -> Self {
        p.to_string()
    }
}

impl TryFrom<String> for StatementPolicy {
    type Error = PolicyError;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

/// Why a policy sent a statement or stopped, at one hand-off: the model error it looked
/// at (at the statement scoring resolution) and, for `gain`, the error after the best
/// statement. Written in the event log beside the statement or silence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyNote {
    pub policy: StatementPolicy,
    /// The incoming teacher's modelled model error before the statement.
    pub model_error: f64,
    /// `gain`: the model error after the best statement (`None`: there was none to send).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after: Option<f64>,
    pub sent: bool,
    /// The same in words ([`PolicyNote::reason`]), for a reader of the log.
    pub reason: String,
}

impl PolicyNote {
    /// The note of a decision; `reason` is filled from the rest.
    pub fn new(policy: StatementPolicy, model_error: f64, after: Option<f64>, sent: bool) -> Self {
        let mut note = PolicyNote {
            policy,
            model_error,
            after,
            sent,
            reason: String::new(),
        };
        note.reason = note.reason();
        note
    }

    /// The decision in words, e.g. "scored model error 0.410 is below the threshold 0.5:
    /// no statement" ("scored": at the statement scoring resolution, as the inbox's
    /// "scoring estimate", which may differ from the reported metric a little).
    pub fn reason(&self) -> String {
        let e = self.model_error;
        let outcome = if self.sent {
            "statement sent"
        } else {
            "no statement"
        };
        match (self.policy, self.after) {
            (StatementPolicy::Threshold { theta, .. }, _) => {
                // The words follow the decision's tolerance: "at" within it.
                let side = if StatementPolicy::below_threshold(e, theta) {
                    "below"
                } else if clearly_below(theta, e) {
                    "above"
                } else {
                    "at"
                };
                format!("scored model error {e:.3} is {side} the threshold {theta}: {outcome}")
            }
            (StatementPolicy::Gain { .. }, Some(a)) if !clearly_below(a, e) => format!(
                "the best statement would not lower the model error ({e:.3} → {a:.3}): {outcome}"
            ),
            (StatementPolicy::Gain { kappa, .. }, Some(a)) => {
                let by = if StatementPolicy::gains_enough(e, a, kappa) {
                    "at least"
                } else {
                    "less than"
                };
                format!(
                    "the best statement lowers the model error by {:.3} ({e:.3} → {a:.3}), {by} the gain {kappa}: {outcome}",
                    e - a
                )
            }
            (StatementPolicy::Gain { .. }, None) => {
                format!("no statement would lower the model error {e:.3}: {outcome}")
            }
            (StatementPolicy::Fixed(u), _) => format!("a fixed {u} per hand-off: {outcome}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policies_read_and_write_the_same_text() {
        for text in [
            "fixed:0",
            "fixed:6",
            "threshold:0.5",
            "threshold:0.25@3",
            "gain:0.01@2",
            "gain:0",
        ] {
            let p: StatementPolicy = text.parse().unwrap();
            assert_eq!(p.to_string(), text);
        }
        assert_eq!(
            "threshold:0.5@3".parse::<StatementPolicy>().unwrap(),
            StatementPolicy::Threshold {
                theta: 0.5,
                max: Some(3)
            }
        );
        assert_eq!(
            "threshold:0.5".parse::<StatementPolicy>().unwrap().max(2),
            2
        );
        assert_eq!("gain:0.1@4".parse::<StatementPolicy>().unwrap().max(2), 4);
    }

    #[test]
    fn bad_policies_say_what_is_wrong() {
        let err = |s: &str| s.parse::<StatementPolicy>().unwrap_err().to_string();
        assert!(err("often:3").contains("unknown statement policy 'often:3'"));
        assert!(err("fixed").contains("unknown statement policy"));
        assert!(err("fixed:2@3").contains("unknown statement policy"));
        assert!(err("fixed:-1").contains("'-1' is not a number of statements"));
        assert!(err("threshold:-0.1").contains("threshold θ '-0.1' is not a number of 0 or more"));
        assert!(err("gain:-1@2").contains("gain κ '-1'"));
        assert!(err("gain:0.1@-1").contains("'-1' is not a number of statements"));
        assert!(err("threshold:nan").contains("threshold θ"));
    }

    #[test]
    fn the_policies_decide_to_the_tolerance_not_the_last_bit() {
        let (e, up, down) = (0.4, 0.4 * (1.0 + 1e-12), 0.4 * (1.0 - 1e-12));
        // An error a last bit below θ reaches it; one clearly below does not.
        assert!(!StatementPolicy::below_threshold(down, e));
        assert!(StatementPolicy::below_threshold(0.4 * (1.0 - 1e-6), e));
        assert!(!StatementPolicy::below_threshold(0.0, 0.0));
        // A statement that leaves the error as it was, to the last bits, gains nothing,
        // whichever way the bits fall; one that lowers it clearly gains.
        for after in [e, up, down] {
            assert!(!StatementPolicy::gains_enough(e, after, 0.0));
            assert!(!StatementPolicy::gains_enough(up, after, 0.0));
        }
        assert!(StatementPolicy::gains_enough(e, 0.4 * (1.0 - 1e-6), 0.0));
        // A gain of κ to its last bits reaches κ.
        let (before, after) = (0.5, 0.25);
        assert!(StatementPolicy::gains_enough(before, after, 0.25));
        assert!(StatementPolicy::gains_enough(
            before,
            after,
            0.25 * (1.0 + 1e-12)
        ));
        assert!(!StatementPolicy::gains_enough(
            before,
            after,
            0.25 * (1.0 + 1e-6)
        ));
        let t = StatementPolicy::Threshold {
            theta: 0.4,
            max: None,
        };
        assert!(PolicyNote::new(t, down, None, true)
            .reason
            .contains("is at the threshold 0.4: statement sent"));
    }

    #[test]
    fn a_note_says_why() {
        let t = StatementPolicy::Threshold {
            theta: 0.5,
            max: None,
        };
        assert_eq!(
            PolicyNote::new(t, 0.41, None, false).reason,
            "scored model error 0.410 is below the threshold 0.5: no statement"
        );
        assert_eq!(
            PolicyNote::new(t, 0.62, None, true).reason,
            "scored model error 0.620 is above the threshold 0.5: statement sent"
        );
        let g = StatementPolicy::Gain {
            kappa: 0.01,
            max: None,
        };
        assert!(PolicyNote::new(g, 0.4, Some(0.395), false)
            .reason
            .contains("by 0.005 (0.400 → 0.395), less than the gain 0.01: no statement"));
        assert!(PolicyNote::new(g, 0.4, Some(0.41), false)
            .reason
            .contains("would not lower"));
    }
}
