//! Scenarios: what the features of a session mean to a person (domain data, no UI).
//!
//! A scenario names the `d` features whose differences the queries show, describes them,
//! and may fix the teachers' target weights and the session's defaults. Two are built in —
//! `table` (a human-sized table-setting task, d = 7) and `abstract` (the paper's abstract
//! features `f1…fd`, d = 20 by default, random target) — and any other comes from a TOML
//! file:
//!
//! ```toml
//! name = "Kitchen"
//! description = "Tidy a kitchen counter"
//! task = "You like a clear counter with the kettle near the sink."   # optional
//!
//! [[feature]]
//! name = "kettle near sink"
//! description = "The kettle stands within reach of the tap"
//! target = 0.7            # give a target for every feature or for none (random target)
//!
//! [defaults]              # every field optional
//! condition = "tom2"
//! particles = 1500
//! rounds = 24
//! budget = 1
//! statements = "threshold:0.5@2"   # or fixed:u, gain:κ[@u] (the budget's fixed:u if not given)
//! turns_per_seat = 2
//! ```

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::condition::Condition;
use super::session::{MetricScope, SessionConfig, MAX_BUDGET, MAX_ROUNDS_PER_TURN};
use crate::core::reduction::EmdPoints;
use crate::core::statement::{PolicyError, StatementPolicy};

/// Particles per dimension of a session on a scenario that does not set them (`N = 250·d`).
pub const DEFAULT_PARTICLES_PER_DIM: usize = 250;
/// Rounds of a session on a scenario that does not set them.
pub const DEFAULT_ROUNDS: usize = 24;
/// Points per belief of the model error reported in a session on a scenario.
pub const DEFAULT_EMD_POINTS: usize = 500;

/// One named feature of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Feature {
    pub name: String,
    pub description: String,
}

/// Session defaults a scenario may set; flags override them.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioDefaults {
    pub condition: Option<Condition>,
    pub particles: Option<usize>,
    pub rounds: Option<usize>,
    pub budget: Option<usize>,
    /// `K`, consecutive rounds per turn (the file's `turns_per_seat`).
    #[serde(rename = "turns_per_seat")]
    pub rounds_per_turn: Option<usize>,
    /// The statement policy (`fixed:u`, `threshold:θ[@u]`, `gain:κ[@u]`); the budget's
    /// `fixed:u` when not given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statements: Option<StatementPolicy>,
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    pub name: String,
    pub description: String,
    /// The task card a teacher is given (what they want the learner to learn).
    pub task: String,
    pub features: Vec<Feature>,
    /// Target weights in feature order (not necessarily unit length); `None` draws one.
    pub target: Option<Vec<f64>>,
    pub defaults: ScenarioDefaults,
}

/// A scenario that could not be loaded; the message names the file and, where known, the line.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    #[error("cannot read scenario file {}: {source}", path.display())]
    Unreadable {
        path: PathBuf,
        source: std::io::Error,
    },
    /// What is wrong in the file `origin`, at `line` (from 1) where known.
    #[error(
        "scenario file {origin}{}: {problem}",
        line.map_or_else(String::new, |l| format!(", line {l}"))
    )]
    Invalid {
        origin: String,
        line: Option<usize>,
        problem: ScenarioProblem,
    },
}

/// What is wrong in a scenario file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioProblem {
    #[error("{}", .0.message().trim_end())]
    Toml(Box<toml::de::Error>),
    #[error("`name` is empty")]
    NoName,
    #[error("needs at least 2 [[feature]] entries (found {0})")]
    TooFewFeatures(usize),
    /// Feature `0` (from 1).
    #[error("feature {0} has an empty name")]
    UnnamedFeature(usize),
    #[error(
        "feature name '{name}' is used twice (first at line {first}); feature names must differ"
    )]
    SameName { name: String, first: usize },
    #[error("feature '{0}': target is not finite")]
    TargetNotFinite(String),
    #[error("the target weights are all zero")]
    ZeroTarget,
    #[error("feature '{0}' has no target: give a target for every feature or for none")]
    NoTarget(String),
    /// A `[defaults]` value out of `range` (in words).
    #[error("[defaults] {key} must be {range} (got {got})")]
    Default {
        key: &'static str,
        range: String,
        got: usize,
    },
    #[error("[defaults] statements: {0}")]
    Statements(PolicyError),
}

/// The names of the built-in scenarios.
pub const BUILT_IN: [&str; 2] = ["table", "abstract"];

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioFile {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    task: Option<String>,
    #[serde(rename = "feature")]
    features: Vec<FeatureFile>,
    #[serde(default)]
    defaults: DefaultsFile,
}

/// `[defaults]` as written, with where each number stands (to blame its line).
#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct DefaultsFile {
    condition: Option<Condition>,
    particles: Option<Spanned<usize>>,
    rounds: Option<Spanned<usize>>,
    budget: Option<Spanned<usize>>,
    turns_per_seat: Option<Spanned<usize>>,
    statements: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FeatureFile {
    name: Spanned<String>,
    #[serde(default)]
    description: String,
    target: Option<f64>,
}

impl Scenario {
    /// The table-setting scenario: seven features a person can judge at a glance, with the
    /// target a teacher is given on the task card.
    pub fn table() -> Self {
        let f = |name: &str, description: &str, w: f64| {
            (
                Feature {
                    name: name.into(),
                    description: description.into(),
                },
                w,
            )
        };
        let rows = [
            f(
                "plate centred",
                "The plate sits centred on the place mat",
                0.60,
            ),
            f("fork left", "The fork lies to the left of the plate", 0.45),
            f(
                "knife right",
                "The knife lies to the right of the plate",
                0.35,
            ),
            f("mug above plate", "The mug stands above the plate", 0.30),
            f("napkin folded", "The napkin is folded, not crumpled", 0.20),
            f(
                "glass left",
                "The glass stands to the left of the plate",
                -0.30,
            ),
            f(
                "clutter",
                "Extra things on the mat (phone, keys, wrappers)",
                -0.50,
            ),
        ];
        let task = "Set the table the classic way: plate centred above all, fork left and \
                    knife right, the mug above the plate, a folded napkin is a small plus. \
                    No clutter, and the glass does not belong on the left."
            .to_string();
        Scenario {
            name: "table".into(),
            description: "Table setting: teach a robot how you like a place set".into(),
            task,
            features: rows.iter().map(|(f, _)| f.clone()).collect(),
            target: Some(rows.iter().map(|(_, w)| *w).collect()),
            defaults: ScenarioDefaults {
                condition: Some(Condition::Tom2),
                particles: Some(1500),
                rounds: Some(24),
                budget: Some(1),
                rounds_per_turn: Some(2),
                statements: None,
            },
        }
    }

    /// The paper's abstract scenario: features `f1…fd` and a uniformly drawn target.
    pub fn abstract_features(d: usize) -> Self {
        Scenario {
            name: "abstract".into(),
            description: format!("The paper's abstract scenario: {d} unnamed features"),
            task: "Your target weights are drawn at random; the bars show them.".into(),
            features: (1..=d)
                .map(|i| Feature {
                    name: format!("f{i}"),
                    description: format!("Abstract feature {i}"),
                })
                .collect(),
            target: None,
            defaults: ScenarioDefaults::default(),
        }
    }

    /// A built-in scenario by name (`abstract` takes `d`, default 20).
    pub fn built_in(name: &str, d: Option<usize>) -> Option<Self> {
        match name {
            "table" => Some(Scenario::table()),
            "abstract" => Some(Scenario::abstract_features(d.unwrap_or(20))),
            _ => None,
        }
    }

    pub fn dim(&self) -> usize {
        self.features.len()
    }

    /// A session on this scenario: the paper's protocol (see [`SessionConfig::paper`]) in
    /// the scenario's `d` dimensions, towards its target if it has one, with its defaults,
    /// else [`DEFAULT_PARTICLES_PER_DIM`]·d particles, [`DEFAULT_ROUNDS`] rounds, one
    /// statement and two rounds a turn; every seat's model error is reported, measured on
    /// [`DEFAULT_EMD_POINTS`] points. The condition given wins over the scenario's
    /// (default: `tom2`).
    pub fn session_config(&self, condition: Option<Condition>) -> SessionConfig {
        let d = self.dim();
        let def = &self.defaults;
        let mut c = SessionConfig::paper(condition.or(def.condition).unwrap_or(Condition::Tom2));
        c.d = d;
        c.particles = def.particles.unwrap_or(DEFAULT_PARTICLES_PER_DIM * d);
        c.rounds = def.rounds.unwrap_or(DEFAULT_ROUNDS);
        c.budget = def.budget.unwrap_or(1);
        c.rounds_per_turn = def.rounds_per_turn.unwrap_or(2);
        if let Some(policy) = def.statements {
            c.set_policy(policy);
        }
        c.target = self.target.clone();
        c.emd_points = EmdPoints::Reduced(DEFAULT_EMD_POINTS);
        c.metric_scope = MetricScope::AllSeats;
        c
    }

    /// Reads a scenario file; errors name the file and, for syntax and type errors, the line.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Unreadable {
            path: path.to_path_buf(),
            source,
        })?;
        Scenario::from_toml(&text, &path.display().to_string())
    }

    /// Parses scenario TOML; `origin` names the source in messages.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let invalid = |line: Option<usize>, problem| ScenarioError::Invalid {
            origin: origin.to_string(),
            line,
            problem,
        };
        let file: ScenarioFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| line_of(text, s.start));
            invalid(line, ScenarioProblem::Toml(Box::new(e)))
        })?;
        let bad = |problem| invalid(None, problem);
        if file.name.trim().is_empty() {
            return Err(bad(ScenarioProblem::NoName));
        }
        if file.features.len() < 2 {
            return Err(bad(ScenarioProblem::TooFewFeatures(file.features.len())));
        }
        let at = |span: std::ops::Range<usize>, problem: ScenarioProblem| {
            invalid(Some(line_of(text, span.start)), problem)
        };
        for (i, f) in file.features.iter().enumerate() {
            let name = f.name.get_ref().trim();
            if name.is_empty() {
                return Err(bad(ScenarioProblem::UnnamedFeature(i + 1)));
            }
            if let Some(first) = file.features[..i]
                .iter()
                .find(|g| g.name.get_ref().trim().eq_ignore_ascii_case(name))
            {
                return Err(at(
                    f.name.span(),
                    ScenarioProblem::SameName {
                        name: name.to_string(),
                        first: line_of(text, first.name.span().start),
                    },
                ));
            }
            if let Some(t) = f.target {
                if !t.is_finite() {
                    return Err(bad(ScenarioProblem::TargetNotFinite(name.to_string())));
                }
            }
        }
        let defaults = file.defaults.check(file.features.len(), &at)?;
        let given = file.features.iter().filter(|f| f.target.is_some()).count();
        let target = if given == 0 {
            None
        } else if given == file.features.len() {
            let t: Vec<f64> = file.features.iter().filter_map(|f| f.target).collect();
            if t.iter().all(|w| *w == 0.0) {
                return Err(bad(ScenarioProblem::ZeroTarget));
            }
            Some(t)
        } else {
            let missing = file
                .features
                .iter()
                .find(|f| f.target.is_none())
                .map(|f| f.name.get_ref().clone())
                .unwrap_or_default();
            return Err(bad(ScenarioProblem::NoTarget(missing)));
        };
        let task = file.task.unwrap_or_else(|| {
            if target.is_some() {
                "Teach the learner the target weights shown on your card.".into()
            } else {
                "Your target weights are drawn at random; the bars show them.".into()
            }
        });
        Ok(Scenario {
            name: file.name,
            description: file.description,
            task,
            features: file
                .features
                .into_iter()
                .map(|f| Feature {
                    name: f.name.into_inner(),
                    description: f.description,
                })
                .collect(),
            target,
            defaults,
        })
    }
}

impl DefaultsFile {
    /// The defaults, if each would make a valid session with `d` features; an error names
    /// the line of the first that would not (`at` turns a span and a message into it).
    fn check(
        self,
        d: usize,
        at: &dyn Fn(std::ops::Range<usize>, ScenarioProblem) -> ScenarioError,
    ) -> Result<ScenarioDefaults, ScenarioError> {
        let min_particles = SessionConfig::min_particles(d);
        // (key, value, min, max, the range in words)
        type Check<'a> = (
            &'static str,
            &'a Option<Spanned<usize>>,
            usize,
            usize,
            String,
        );
        let checks: [Check; 4] = [
            (
                "particles",
                &self.particles,
                min_particles,
                usize::MAX,
                format!("at least 10·d = {min_particles} (d = {d} features)"),
            ),
            ("rounds", &self.rounds, 1, usize::MAX, "at least 1".into()),
            (
                "budget",
                &self.budget,
                0,
                MAX_BUDGET,
                format!("between 0 and {MAX_BUDGET}"),
            ),
            (
                "turns_per_seat",
                &self.turns_per_seat,
                1,
                MAX_ROUNDS_PER_TURN,
                format!("between 1 and {MAX_ROUNDS_PER_TURN}"),
            ),
        ];
        for (key, value, min, max, range) in checks {
            if let Some(v) = value {
                let got = *v.get_ref();
                if got < min || got > max {
                    return Err(at(v.span(), ScenarioProblem::Default { key, range, got }));
                }
            }
        }
        let statements = match &self.statements {
            Some(s) => Some(
                (s.get_ref().parse()).map_err(|e| at(s.span(), ScenarioProblem::Statements(e)))?,
            ),
            None => None,
        };
        let plain = |v: Option<Spanned<usize>>| v.map(Spanned::into_inner);
        Ok(ScenarioDefaults {
            condition: self.condition,
            particles: plain(self.particles),
            rounds: plain(self.rounds),
            budget: plain(self.budget),
            rounds_per_turn: plain(self.turns_per_seat),
            statements,
        })
    }
}

/// The 1-based line of a byte offset.
pub fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn built_ins_have_named_features_and_a_target() {
        let t = Scenario::table();
        assert_eq!(t.dim(), 7);
        assert_eq!(t.target.as_ref().map(Vec::len), Some(7));
        let a = Scenario::built_in("abstract", Some(5)).unwrap();
        assert_eq!(a.features[4].name, "f5");
        assert!(a.target.is_none());
    }

    #[test]
    fn a_file_parses_with_defaults() {
        let s = Scenario::from_toml(
            "name = \"k\"\n[[feature]]\nname = \"a\"\ntarget = 1.0\n[[feature]]\nname = \"b\"\ntarget = -0.5\n[defaults]\nrounds = 8\ncondition = \"evr\"\n",
            "k.toml",
        )
        .unwrap();
        assert_eq!(s.target, Some(vec![1.0, -0.5]));
        assert_eq!(s.defaults.rounds, Some(8));
        assert_eq!(s.defaults.condition, Some(Condition::Evr));
    }

    #[test]
    fn malformed_files_name_the_file_and_line() {
        let e = Scenario::from_toml("name = \"k\"\n[[feature]]\nname = 3\n", "k.toml").unwrap_err();
        assert!(
            matches!(
                &e,
                ScenarioError::Invalid {
                    line: Some(3),
                    problem: ScenarioProblem::Toml(_),
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(
            e.to_string().starts_with("scenario file k.toml, line 3:"),
            "{e}"
        );
        let e = Scenario::from_toml(
            "name = \"k\"\n[[feature]]\nname = \"a\"\ntarget = 1\n[[feature]]\nname = \"b\"\n",
            "k.toml",
        )
        .unwrap_err();
        assert!(
            matches!(&e, ScenarioError::Invalid { line: None, problem: ScenarioProblem::NoTarget(b), .. } if b == "b"),
            "{e:?}"
        );
        assert!(e.to_string().contains("feature 'b' has no target"), "{e}");
        let e = Scenario::from_toml("name = \"k\"\ncolour = 1\n", "k.toml").unwrap_err();
        assert!(e.to_string().contains("line 2"), "{e}");
    }

    #[test]
    fn a_scenario_sets_its_statement_policy_and_the_budget_overrides_it() {
        let text = "name = \"k\"\n[[feature]]\nname = \"a\"\n[[feature]]\nname = \"b\"\n\
                    [defaults]\nbudget = 3\nstatements = \"threshold:0.5\"\n";
        let s = Scenario::from_toml(text, "k.toml").unwrap();
        let c = s.session_config(None);
        let threshold = StatementPolicy::Threshold {
            theta: 0.5,
            max: None,
        };
        assert_eq!((c.statements, c.budget), (Some(threshold), 3));
        // A fixed policy is the budget alone, as `--statements fixed:u` is.
        let fixed = text.replace("threshold:0.5", "fixed:2");
        let c = Scenario::from_toml(&fixed, "k.toml")
            .unwrap()
            .session_config(None);
        assert_eq!((c.statements, c.budget), (None, 2));
    }

    #[test]
    fn bad_defaults_and_duplicate_features_name_their_line() {
        let two = "name = \"k\"\n[[feature]]\nname = \"a\"\n[[feature]]\nname = \"b\"\n";
        for (defaults, message) in [
            (
                "[defaults]\nrounds = 0\n",
                "scenario file k.toml, line 7: [defaults] rounds must be at least 1 (got 0)",
            ),
            (
                "[defaults]\ncondition = \"evr\"\nparticles = 19\n",
                "scenario file k.toml, line 8: [defaults] particles must be at least 10·d = 20 (d = 2 features) (got 19)",
            ),
            (
                "[defaults]\nbudget = 65\n",
                "scenario file k.toml, line 7: [defaults] budget must be between 0 and 64 (got 65)",
            ),
            (
                "[defaults]\nbudget = 2\nstatements = \"often\"\n",
                "scenario file k.toml, line 8: [defaults] statements: unknown statement policy 'often' (expected fixed:U, threshold:θ[@U] or gain:κ[@U])",
            ),
            (
                "[defaults]\nturns_per_seat = 0\n",
                "scenario file k.toml, line 7: [defaults] turns_per_seat must be between 1 and 10000 (got 0)",
            ),
        ] {
            let e = Scenario::from_toml(&format!("{two}{defaults}"), "k.toml").unwrap_err();
            assert_eq!(e.to_string(), message);
        }
        let e = Scenario::from_toml(&format!("{two}[[feature]]\nname = \" A \"\n"), "k.toml")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "scenario file k.toml, line 7: feature name 'A' is used twice (first at line 3); feature names must differ"
        );
    }
}
