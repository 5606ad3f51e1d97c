//! The session flags shared by the console and the headless player (docs/contracts.md), and their
//! resolution into a validated session (flag > scenario default > built-in default).

use std::path::{Path, PathBuf};

use clap::builder::TypedValueParser;
use clap::error::ErrorKind;
use clap::Args;

use super::keymap::KeyMap;
use super::keymap::KeysFileError;
use super::options::{AppOptions, Mode};
use super::theme::ThemeError;
use super::theme::{self, Theme};
use crate::core::reduction::EmdPoints;
use crate::core::statement::{PolicyError, StatementPolicy};
use crate::sim::condition::Condition;
use crate::sim::probe::{Schedule, ScheduleError};
use crate::sim::scenario::{self, Scenario, ScenarioError};
use crate::sim::session::{
    check_tie, SeatKind, SeatSpec, SessionConfig, SessionError, Setting, TieError,
    DEFAULT_HUMAN_RATIONALITY,
};

/// A flag's value that does not parse (clap names the flag and the value before it).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ValueError {
    #[error("must be at least 1, or 'full'")]
    NoPoints,
    #[error("'{0}' is neither a number of points nor 'full'")]
    Points(String),
    #[error("seat '{0}' is neither 'human[:Name]' nor 'sim[:Name]'")]
    SeatKind(String),
    #[error("seat '{0}' has an empty name")]
    SeatName(String),
    #[error("'{0}' is neither a positive number nor 'inf'")]
    Rationality(String),
    #[error("'{0}' is not a number")]
    NotANumber(String),
    #[error("'{0}' is neither 'study' nor 'demo'")]
    Mode(String),
}

/// Session flags that do not make a session ([`SessionArgs::resolve`]); the message names
/// the flag or the file.
#[derive(Debug, thiserror::Error)]
pub enum FlagError {
    #[error(
        "--scenario: unknown scenario '{0}' (built in: {list}; or give a .toml file)",
        list = scenario::BUILT_IN.join(", ")
    )]
    UnknownScenario(String),
    #[error(transparent)]
    ScenarioFile(ScenarioError),
    #[error("--dims: must be at least 2 (got {0})")]
    TooFewDims(usize),
    #[error("--dims {d}: the scenario '{scenario}' has {features} features")]
    DimsMismatch {
        d: usize,
        scenario: String,
        features: usize,
    },
    #[error("--tie: {0}")]
    Tie(#[source] TieError),
    /// The first invalid setting, with the flag behind it (without its dashes).
    #[error("--{flag}: {source}")]
    Setting {
        flag: &'static str,
        source: SessionError,
    },
    #[error("--theme: {0}")]
    Theme(#[source] ThemeError),
    #[error("--keys: cannot read keys file {}: {source}", path.display())]
    KeysUnreadable {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Keys(#[from] KeysFileError),
}

/// The rationality `β` a person's answers get by default (see the README: with unit
/// feature differences, a person who clearly prefers one side — `a·x* ≈ 0.3` — is then
/// believed ~95%, a near tie ~60%, so an honest slip dents the belief instead of cutting it).
pub const DEFAULT_HUMAN_BETA: f64 = DEFAULT_HUMAN_RATIONALITY;

/// `--seats` entries.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SeatArg {
    pub kind: SeatKind,
    pub name: Option<String>,
}

/// `--rationality`: a finite `β`, or noiseless.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rationality {
    Beta(f64),
    Noiseless,
}

/// A whole-number flag: anything that is not a whole number (`-3`, `many`, `1.5`) is
/// refused with a message naming the flag and what it expects ("--rounds expects a whole
/// number ≥ 1, got -3"). Numbers out of range pass on to the settings' own validation,
/// whose messages name the flag too. Such flags also take negative values (so `-3` is a
/// value, not an unknown flag).
#[derive(Debug, Clone, Copy)]
pub struct Whole<T> {
    expects: &'static str,
    _type: std::marker::PhantomData<fn() -> T>,
}

impl<T> Whole<T> {
    /// `expects` completes "a whole number …" ("≥ 1", "from 0 to 64").
    pub const fn new(expects: &'static str) -> Self {
        Whole {
            expects,
            _type: std::marker::PhantomData,
        }
    }
}

impl<T: std::str::FromStr + Clone + Send + Sync + 'static> TypedValueParser for Whole<T> {
    type Value = T;

    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<T, clap::Error> {
        let text = value.to_string_lossy();
        text.parse::<T>().map_err(|_| {
            let flag = arg
                .and_then(clap::Arg::get_long)
                .map_or_else(|| "a flag".to_string(), |l| format!("--{l}"));
            let message = format!("{flag} expects a whole number {}, got {text}", self.expects);
            clap::Error::raw(ErrorKind::ValueValidation, format!("{message}\n")).with_cmd(cmd)
        })
    }
}

pub fn parse_emd_points(s: &str) -> Result<EmdPoints, ValueError> {
    if s == "full" {
        return Ok(EmdPoints::Full);
    }
    match s.parse::<usize>() {
        Ok(0) => Err(ValueError::NoPoints),
        Ok(n) => Ok(EmdPoints::Reduced(n)),
        Err(_) => Err(ValueError::Points(s.to_string())),
    }
}

/// A parsed `--seats` list.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SeatList(pub Vec<SeatArg>);

pub fn parse_seats(s: &str) -> Result<SeatList, ValueError> {
    s.split(',')
        .map(|entry| {
            let entry = entry.trim();
            let (kind, name) = match entry.split_once(':') {
                Some((k, n)) => (k, Some(n.trim())),
                None => (entry, None),
            };
            let kind = match kind {
                "human" | "h" => SeatKind::Human,
                "sim" | "s" | "simulated" => SeatKind::Simulated,
                other => return Err(ValueError::SeatKind(other.to_string())),
            };
            if name.is_some_and(str::is_empty) {
                return Err(ValueError::SeatName(entry.to_string()));
            }
            Ok(SeatArg {
                kind,
                name: name.map(String::from),
            })
        })
        .collect::<Result<Vec<_>, _>>()
        .map(SeatList)
}

pub fn parse_rationality(s: &str) -> Result<Rationality, ValueError> {
    if s == "inf" || s == "noiseless" {
        return Ok(Rationality::Noiseless);
    }
    match s.parse::<f64>() {
        Ok(b) if b.is_finite() && b > 0.0 => Ok(Rationality::Beta(b)),
        _ => Err(ValueError::Rationality(s.to_string())),
    }
}

/// `--tie`: a number (its range is checked with the rationality, [`check_tie`]).
pub fn parse_tie(s: &str) -> Result<f64, ValueError> {
    match s.parse::<f64>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(ValueError::NotANumber(s.to_string())),
    }
}

/// A condition's name (`evr`, `ideal`, `uninformed`, `mean`, `tom2`).
pub fn parse_condition(s: &str) -> Result<Condition, crate::sim::condition::UnknownCondition> {
    s.parse()
}

/// A statement policy (`fixed:U`, `threshold:θ[@U]`, `gain:κ[@U]`).
pub fn parse_statements(s: &str) -> Result<StatementPolicy, PolicyError> {
    s.parse()
}

fn parse_mode(s: &str) -> Result<Mode, ValueError> {
    match s {
        "study" => Ok(Mode::Study),
        "demo" => Ok(Mode::Demo),
        _ => Err(ValueError::Mode(s.to_string())),
    }
}

/// `--probes`' schedule ([`Schedule`]'s syntax).
pub fn parse_probes(s: &str) -> Result<Schedule, ScheduleError> {
    s.parse()
}

/// Session flags (used when no subcommand is given).
#[derive(Debug, Clone, Default, Args)]
pub struct SessionArgs {
    /// Seats, e.g. `human:Ana,sim,sim,sim` [default: human,sim,sim,sim].
    #[arg(long, value_name = "SPEC", value_parser = parse_seats)]
    pub seats: Option<SeatList>,
    /// evr | ideal | uninformed | mean | tom2, or a learner-guided rule: info-gain | volume-removal | thompson | disagreement | random [default: the scenario's, else tom2].
    #[arg(long, value_name = "COND", value_parser = parse_condition)]
    pub condition: Option<Condition>,
    /// A built-in scenario (table, abstract) or a scenario TOML file [default: table].
    #[arg(long, value_name = "NAME|FILE")]
    pub scenario: Option<String>,
    /// Dimensions (features); alone, it picks the abstract scenario with features f1…fD.
    #[arg(long, value_name = "D", allow_negative_numbers = true, value_parser = Whole::<usize>::new("≥ 2"))]
    pub dims: Option<usize>,
    /// Particles per belief, at least 10·d [default: the scenario's, else 250·d].
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = Whole::<usize>::new("≥ 10·d"))]
    pub particles: Option<usize>,
    /// Rounds, one query each [default: the scenario's, else 24].
    #[arg(long, value_name = "T", allow_negative_numbers = true, value_parser = Whole::<usize>::new("≥ 1"))]
    pub rounds: Option<usize>,
    /// Statements per turn [default: 1].
    #[arg(long, value_name = "U", allow_negative_numbers = true, value_parser = Whole::<usize>::new("from 0 to 64"))]
    pub budget: Option<usize>,
    /// How many statements a hand-off sends (the help text gives the syntax; the README's
    /// "Statement policies" the rules).
    #[arg(
        long,
        value_name = "POLICY",
        value_parser = parse_statements,
        help = "How many statements a hand-off sends: fixed:U (the same as --budget U), threshold:θ[@U] (while the incoming teacher's model error is at least θ) or gain:κ[@U] (while the best statement lowers it by at least κ), at most U [default: --budget's]; see the README's \"Statement policies\""
    )]
    pub statements: Option<StatementPolicy>,
    /// Probes of what each teacher believes the learner believes, and when: KIND@WHEN,…
    /// with KIND weights, ranking or prediction and WHEN handoff, statement, every:K or end
    /// (e.g. weights@handoff,prediction@end) [default: none]; see the README's "Probes".
    #[arg(long, value_name = "KIND@WHEN,…", value_parser = parse_probes)]
    pub probes: Option<Schedule>,
    /// Consecutive rounds per seat's turn [default: 2].
    #[arg(long, value_name = "K", allow_negative_numbers = true, value_parser = Whole::<usize>::new("from 1 to 10000"))]
    pub turns_per_seat: Option<usize>,
    /// Seed of every generator [default: a fresh one for the console and `host`, recorded
    /// in the save; 0 for `play`].
    #[arg(long, value_name = "S", allow_negative_numbers = true, value_parser = Whole::<u64>::new("≥ 0"))]
    pub seed: Option<u64>,
    /// Points per belief for the reported EMD, or 'full' [default: 500].
    #[arg(long, value_name = "N|full", allow_negative_numbers = true, value_parser = parse_emd_points)]
    pub emd_points: Option<EmdPoints>,
    /// Rationality β of human seats, or 'inf' for noiseless [default: 10].
    #[arg(long, value_name = "β|inf", allow_negative_numbers = true, value_parser = parse_rationality)]
    pub rationality: Option<Rationality>,
    /// A person's tie band τ, from 0 to below 1: above 0, people may answer "about equal"
    /// (key d), and every answer is absorbed with the banded model; needs a finite
    /// --rationality [default: 0, no "about equal"].
    #[arg(long, value_name = "τ", allow_negative_numbers = true, value_parser = parse_tie)]
    pub tie: Option<f64>,
    /// A theme in themes/ (default, high-contrast, monochrome, colour-blind) or a theme file.
    #[arg(long, value_name = "NAME|FILE")]
    pub theme: Option<String>,
    /// study (a seat sees only its own turns and statements) or demo (everything).
    #[arg(long, value_name = "MODE", value_parser = parse_mode)]
    pub mode: Option<Mode>,
    /// A keys file rebinding actions (`prefer-a = ["y"]`).
    #[arg(long, value_name = "FILE")]
    pub keys: Option<PathBuf>,
    /// Where saves go [default: the platform data directory, e.g. ~/.local/share/tomteach/saves].
    #[arg(long, value_name = "DIR")]
    pub save_dir: Option<PathBuf>,
    /// Continue a saved session: a save file, or 'latest' in the save directory.
    #[arg(long, value_name = "PATH|latest")]
    pub resume: Option<String>,
}

/// A validated console session: the scenario, the session's configuration, the options.
#[derive(Debug, Clone)]
pub struct ConsoleSetup {
    pub scenario: Scenario,
    pub config: SessionConfig,
    pub options: AppOptions,
}

/// The seats' specs with default names: a lone person is "You", several are P1, P2, …;
/// simulated seats are T1, T2, … by position, as in the paper. People get the rationality
/// `beta` and the tie band `tie`.
pub fn seat_specs(seats: &[SeatArg], beta: Option<f64>, tie: f64) -> Vec<SeatSpec> {
    let humans = seats.iter().filter(|s| s.kind == SeatKind::Human).count();
    let mut h = 0;
    seats
        .iter()
        .enumerate()
        .map(|(i, s)| match s.kind {
            SeatKind::Human => {
                h += 1;
                let name = s.name.clone().unwrap_or_else(|| {
                    if humans == 1 {
                        "You".into()
                    } else {
                        format!("P{h}")
                    }
                });
                SeatSpec {
                    tie,
                    ..SeatSpec::human(name, beta)
                }
            }
            SeatKind::Simulated => {
                SeatSpec::simulated(s.name.clone().unwrap_or_else(|| format!("T{}", i + 1)))
            }
        })
        .collect()
}

/// A seed drawn fresh from the operating system (`/dev/urandom`; else the clock and the
/// process id), below 2³² so that it is short to note down and exact in every tool that
/// reads the save or the export.
pub fn fresh_seed() -> u64 {
    use std::io::Read;
    let mut bytes = [0u8; 4];
    let drawn = std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut bytes));
    if drawn.is_ok() {
        return u64::from(u32::from_le_bytes(bytes));
    }
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    (nanos ^ (nanos >> 32) ^ u64::from(std::process::id())) & u64::from(u32::MAX)
}

/// A built-in scenario name or a scenario file.
pub fn load_scenario(name: &str, dims: Option<usize>) -> Result<Scenario, FlagError> {
    if let Some(s) = Scenario::built_in(name, dims) {
        return Ok(s);
    }
    let path = Path::new(name);
    if !path.exists() && !name.contains(['/', '.']) {
        return Err(FlagError::UnknownScenario(name.to_string()));
    }
    Scenario::from_file(path).map_err(FlagError::ScenarioFile)
}

impl SessionArgs {
    /// The flags given that a resumed session ignores: its settings come from the save.
    pub fn ignored_by_resume(&self) -> Vec<&'static str> {
        [
            ("--seats", self.seats.is_some()),
            ("--condition", self.condition.is_some()),
            ("--scenario", self.scenario.is_some()),
            ("--dims", self.dims.is_some()),
            ("--particles", self.particles.is_some()),
            ("--rounds", self.rounds.is_some()),
            ("--budget", self.budget.is_some()),
            ("--statements", self.statements.is_some()),
            ("--probes", self.probes.is_some()),
            ("--turns-per-seat", self.turns_per_seat.is_some()),
            ("--seed", self.seed.is_some()),
            ("--emd-points", self.emd_points.is_some()),
            ("--rationality", self.rationality.is_some()),
            ("--tie", self.tie.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag))
        .collect()
    }

    /// These flags with a seed for a new session: `--seed S` if given, else a fresh one
    /// ([`fresh_seed`]), so that two sessions started with the same flags are not the same
    /// session. A resumed session keeps its save's seed.
    pub fn with_fresh_seed(&self) -> SessionArgs {
        SessionArgs {
            seed: self.seed.or_else(|| self.resume.is_none().then(fresh_seed)),
            ..self.clone()
        }
    }

    /// These flags without those [`SessionArgs::ignored_by_resume`] lists (the theme, the
    /// mode, the keys and the save directory still apply to a resumed session).
    pub fn without_session_settings(&self) -> SessionArgs {
        SessionArgs {
            theme: self.theme.clone(),
            mode: self.mode,
            keys: self.keys.clone(),
            save_dir: self.save_dir.clone(),
            resume: self.resume.clone(),
            ..SessionArgs::default()
        }
    }

    /// Resolves the flags; the message of an error names the flag or file.
    pub fn resolve(&self) -> Result<ConsoleSetup, FlagError> {
        let scenario = match (&self.scenario, self.dims) {
            (Some(name), _) => load_scenario(name, self.dims)?,
            (None, Some(d)) => Scenario::abstract_features(d),
            (None, None) => Scenario::table(),
        };
        if let Some(d) = self.dims {
            if d < 2 {
                return Err(FlagError::TooFewDims(d));
            }
            if d != scenario.dim() {
                return Err(FlagError::DimsMismatch {
                    d,
                    scenario: scenario.name.clone(),
                    features: scenario.dim(),
                });
            }
        }
        let mut c = scenario.session_config(self.condition);
        let beta = match self.rationality {
            None => Some(DEFAULT_HUMAN_BETA),
            Some(Rationality::Beta(b)) => Some(b),
            Some(Rationality::Noiseless) => None,
        };
        let seats = self
            .seats
            .clone()
            .unwrap_or_else(|| parse_seats("human,sim,sim,sim").expect("default seats parse"));
        let tie = self.tie.unwrap_or(0.0);
        check_tie(tie, beta).map_err(FlagError::Tie)?;
        c.seats = seat_specs(&seats.0, beta, tie);
        c.human_rationality = beta;
        c.human_tie = tie;
        if let Some(n) = self.particles {
            c.particles = n;
        }
        if let Some(t) = self.rounds {
            c.rounds = t;
        }
        if let Some(u) = self.budget {
            // `--budget u` is `fixed:u`, over a policy the scenario may set.
            c.set_policy(StatementPolicy::Fixed(u));
        }
        if let Some(p) = self.statements {
            c.set_policy(p);
        }
        if let Some(p) = &self.probes {
            c.probes = p.clone();
        }
        if let Some(k) = self.turns_per_seat {
            c.rounds_per_turn = k;
        }
        if let Some(s) = self.seed {
            c.seed = s;
        }
        if let Some(e) = self.emd_points {
            c.emd_points = e;
        }
        // Name the flag behind the first invalid setting.
        if let Err(e) = c.validate_new() {
            let flag = match e.setting() {
                Some(Setting::Dims) => "dims",
                Some(Setting::Particles) => "particles",
                Some(Setting::Rounds) => "rounds",
                Some(Setting::RoundsPerTurn) => "turns-per-seat",
                Some(Setting::Budget) if self.statements.is_some() => "statements",
                Some(Setting::Budget) => "budget",
                Some(Setting::Seats) => "seats",
                Some(Setting::Rationality) => "rationality",
                Some(Setting::Target) => "scenario",
                Some(Setting::Statements) => "statements",
                None => "settings",
            };
            return Err(FlagError::Setting { flag, source: e });
        }
        let no_color = theme::no_color_requested();
        let (theme, theme_index) = match &self.theme {
            None => (Theme::built_in("default").expect("built in"), Some(0)),
            Some(t) => (
                Theme::resolve(t).map_err(FlagError::Theme)?,
                theme::BUILT_IN.iter().position(|b| b == t),
            ),
        };
        let keymap = match &self.keys {
            None => KeyMap::default(),
            Some(path) => {
                let text =
                    std::fs::read_to_string(path).map_err(|source| FlagError::KeysUnreadable {
                        path: path.clone(),
                        source,
                    })?;
                KeyMap::from_toml(&text, &path.display().to_string())?
            }
        };
        Ok(ConsoleSetup {
            scenario,
            config: c,
            options: AppOptions {
                theme,
                theme_index,
                no_color,
                keymap,
                mode: self.mode.unwrap_or(Mode::Demo),
                ..AppOptions::default()
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_is_one_person_and_three_simulated_seats_on_the_table() {
        let s = SessionArgs::default().resolve().unwrap();
        assert_eq!(s.scenario.name, "table");
        assert_eq!(s.config.condition, Condition::Tom2);
        let kinds: Vec<_> = s.config.seats.iter().map(|s| s.kind).collect();
        assert_eq!(
            kinds,
            [
                SeatKind::Human,
                SeatKind::Simulated,
                SeatKind::Simulated,
                SeatKind::Simulated
            ]
        );
        assert_eq!(s.config.seats[0].rationality, Some(DEFAULT_HUMAN_BETA));
        assert_eq!(s.config.seats[1].rationality, None);
        assert_eq!(s.config.seats[0].name, "You");
        assert_eq!(s.config.seats[2].name, "T3");
    }

    #[test]
    fn seat_specs_parse() {
        let s = parse_seats("human:Ana,sim,human,sim:Robo").unwrap();
        let specs = seat_specs(&s.0, None, 0.0);
        let names: Vec<_> = specs.iter().map(|s| s.name.as_str()).collect();
        assert_eq!(names, ["Ana", "T2", "P2", "Robo"]);
        assert_eq!(
            parse_seats("human,robot"),
            Err(ValueError::SeatKind("robot".into()))
        );
        assert_eq!(
            parse_seats("human:").unwrap_err().to_string(),
            "seat 'human:' has an empty name"
        );
    }

    #[test]
    fn dims_alone_picks_the_abstract_scenario_and_a_mismatch_is_named() {
        let a = SessionArgs {
            dims: Some(5),
            ..SessionArgs::default()
        };
        assert_eq!(a.resolve().unwrap().config.d, 5);
        let b = SessionArgs {
            dims: Some(5),
            scenario: Some("table".into()),
            ..SessionArgs::default()
        };
        let e = b.resolve().unwrap_err();
        assert!(
            matches!(
                &e,
                FlagError::DimsMismatch {
                    d: 5,
                    features: 7,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "--dims 5: the scenario 'table' has 7 features"
        );
        let c = SessionArgs {
            rounds: Some(0),
            ..SessionArgs::default()
        };
        let e = c.resolve().unwrap_err();
        assert!(
            matches!(e, FlagError::Setting { flag: "rounds", .. }),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("--rounds: "), "{e}");
    }
}
