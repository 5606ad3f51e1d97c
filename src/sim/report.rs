//! Tidy outputs of an experiment: `rounds.csv` (long format, one row per run × round),
//! `summary.csv` (mean, std and n per configuration × round) and `manifest.json`.
//!
//! Floats are written in their shortest round-tripping form, so a CSV read back gives the
//! same bits: merging shards re-reads run files and writes exactly what one run would have.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::condition::Condition;
use super::experiment::{Experiment, PlanSettings, RoundRow};

/// An output problem, naming the file.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: {message}")]
    Format { path: PathBuf, message: String },
    /// A figure that could not be drawn (plotters' error, for a PNG or an SVG).
    #[error("{path}: {source}")]
    Draw {
        path: PathBuf,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl ReportError {
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        ReportError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    pub fn draw(path: &Path, source: impl std::error::Error + Send + Sync + 'static) -> Self {
        ReportError::Draw {
            path: path.to_path_buf(),
            source: Box::new(source),
        }
    }

    pub fn format(path: &Path, message: impl Into<String>) -> Self {
        ReportError::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }
}

/// Writes `bytes` to `path` atomically and durably (see [`crate::atomic::write_atomic`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    crate::atomic::write_atomic(path, bytes).map_err(|e| ReportError::io(path, e))
}

/// Rows as CSV text with a header.
pub fn rows_csv(rows: &[RoundRow]) -> Result<Vec<u8>, ReportError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    if rows.is_empty() {
        w.write_record(ROUND_COLUMNS)
            .map_err(|e| ReportError::format(Path::new("rounds.csv"), e.to_string()))?;
    }
    for row in rows {
        w.serialize(row)
            .map_err(|e| ReportError::format(Path::new("rounds.csv"), e.to_string()))?;
    }
    w.into_inner()
        .map_err(|e| ReportError::format(Path::new("rounds.csv"), e.to_string()))
}

/// The columns of `rounds.csv`, in order.
pub const ROUND_COLUMNS: [&str; 17] = [
    "experiment",
    "condition",
    "d",
    "particles",
    "budget",
    "trial",
    "round",
    "seat",
    "alignment",
    "model_emd",
    "floor",
    "removed_mass",
    "statements_sent",
    "statements_withheld",
    "resamples",
    "regenerations",
    "rejected",
];

/// The columns a plan that names its teachers adds ([`super::experiment::Plan::names_teachers`]).
pub const TEACHER_COLUMNS: [&str; 3] = ["teacher_rationality", "teacher_tie", "teacher_skip"];

/// The column a plan that names its statement policies adds, last
/// ([`super::experiment::Plan::names_policies`]).
pub const POLICY_COLUMN: &str = "statements";

/// Reads rows written by [`rows_csv`].
pub fn read_rows(path: &Path) -> Result<Vec<RoundRow>, ReportError> {
    let mut reader =
        csv::Reader::from_path(path).map_err(|e| ReportError::format(path, e.to_string()))?;
    let headers = reader
        .headers()
        .map_err(|e| ReportError::format(path, e.to_string()))?
        .clone();
    let with_teachers = || ROUND_COLUMNS.iter().chain(&TEACHER_COLUMNS).copied();
    let known = [
        ROUND_COLUMNS.to_vec(),
        with_teachers().collect(),
        ROUND_COLUMNS
            .iter()
            .copied()
            .chain([POLICY_COLUMN])
            .collect(),
        with_teachers().chain([POLICY_COLUMN]).collect::<Vec<_>>(),
    ];
    if !known.iter().any(|k| headers.iter().eq(k.iter().copied())) {
        return Err(ReportError::format(
            path,
            "not a tomteach rounds file (unexpected columns)",
        ));
    }
    reader
        .deserialize()
        .enumerate()
        .map(|(i, r)| r.map_err(|e| ReportError::format(path, format!("row {}: {e}", i + 2))))
        .collect()
}

/// Mean, sample standard deviation and count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Stat {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
}

impl Stat {
    pub fn of(values: &[f64]) -> Option<Stat> {
        let n = values.len();
        if n == 0 {
            return None;
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        Some(Stat {
            mean,
            std: var.sqrt(),
            n,
        })
    }
}

/// One configuration of a plan: what a curve in a figure is.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Series {
    pub experiment: Experiment,
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    pub budget: usize,
    /// The teacher's `(β, τ, skip)` as bits (ordered as the numbers are, all being ≥ 0),
    /// where the rows name it.
    pub teacher: Option<[u64; 3]>,
    /// The statement policy, where the rows name it.
    pub statements: Option<String>,
}

/// Per-round statistics of one series.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    pub experiment: Experiment,
    pub condition: Condition,
    pub d: usize,
    pub particles: usize,
    pub budget: usize,
    pub round: usize,
    pub n: usize,
    pub alignment_mean: f64,
    pub alignment_std: f64,
    pub model_emd_mean: Option<f64>,
    pub model_emd_std: Option<f64>,
    pub floor_mean: f64,
    pub floor_std: f64,
    /// The series' teacher, where the rows name it (as in `rounds.csv`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_rationality: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_tie: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_skip: Option<f64>,
    /// The series' statement policy, where the rows name it (as in `rounds.csv`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub statements: Option<String>,
}

/// A row's teacher as series bits.
pub fn teacher_key(r: &RoundRow) -> Option<[u64; 3]> {
    Some([
        r.teacher_rationality?.to_bits(),
        r.teacher_tie?.to_bits(),
        r.teacher_skip?.to_bits(),
    ])
}

/// Groups rows by series and round (in canonical order) and summarises each group.
pub fn summarise(rows: &[RoundRow]) -> Vec<SummaryRow> {
    let mut groups: BTreeMap<(Series, usize), Vec<&RoundRow>> = BTreeMap::new();
    for r in rows {
        let series = Series {
            experiment: r.experiment,
            condition: r.condition,
            d: r.d,
            particles: r.particles,
            budget: r.budget,
            teacher: teacher_key(r),
            statements: r.statements.clone(),
        };
        groups.entry((series, r.round)).or_default().push(r);
    }
    groups
        .into_iter()
        .map(|((s, round), rs)| {
            let alignment: Vec<f64> = rs.iter().map(|r| r.alignment).collect();
            let emd: Vec<f64> = rs.iter().filter_map(|r| r.model_emd).collect();
            let floor: Vec<f64> = rs.iter().map(|r| r.floor).collect();
            let a = Stat::of(&alignment).expect("a group has rows");
            let f = Stat::of(&floor).expect("a group has rows");
            let e = Stat::of(&emd);
            SummaryRow {
                experiment: s.experiment,
                condition: s.condition,
                d: s.d,
                particles: s.particles,
                budget: s.budget,
                round,
                n: rs.len(),
                alignment_mean: a.mean,
                alignment_std: a.std,
                model_emd_mean: e.map(|e| e.mean),
                model_emd_std: e.map(|e| e.std),
                floor_mean: f.mean,
                floor_std: f.std,
                teacher_rationality: s.teacher.map(|t| f64::from_bits(t[0])),
                teacher_tie: s.teacher.map(|t| f64::from_bits(t[1])),
                teacher_skip: s.teacher.map(|t| f64::from_bits(t[2])),
                statements: s.statements.clone(),
            }
        })
        .collect()
}

pub fn summary_csv(summary: &[SummaryRow]) -> Result<Vec<u8>, ReportError> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for row in summary {
        w.serialize(row)
            .map_err(|e| ReportError::format(Path::new("summary.csv"), e.to_string()))?;
    }
    w.into_inner()
        .map_err(|e| ReportError::format(Path::new("summary.csv"), e.to_string()))
}

/// `manifest.json`: every setting, the seed, the version, and how the run went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub tool: String,
    pub version: String,
    pub experiment: Experiment,
    pub settings: PlanSettings,
    /// `K/N` when this directory holds one shard.
    pub shard: Option<String>,
    pub runs_total: usize,
    pub runs_done: usize,
    pub complete: bool,
    pub wall_time_s: f64,
    pub threads: usize,
    /// The protocol's fixed settings, for the record.
    pub protocol: Protocol,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Protocol {
    pub seats: usize,
    pub turns_per_seat: usize,
    pub statement_scoring_points: String,
    pub model_emd: String,
    pub seeds: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rows_columns_are_the_round_columns_with_or_without_rows() {
        let header = format!("{}\n", ROUND_COLUMNS.join(","));
        let row = RoundRow::bare(Experiment::Gap, Condition::Evr, (10, 2500), (3, 0), 0.25);
        let text = String::from_utf8(rows_csv(&[row]).unwrap()).unwrap();
        assert_eq!(
            text,
            format!("{header}gap,evr,10,2500,1,3,0,,0.25,,0.0,,0,0,0,0,0\n")
        );
        assert_eq!(String::from_utf8(rows_csv(&[]).unwrap()).unwrap(), header);
    }
}
