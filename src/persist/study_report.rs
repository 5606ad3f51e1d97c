//! `tomteach study report`: the paper's Fig. 2a from people's data, workload and trust by
//! condition, response times by condition and round, and `claims.md` — all read from the
//! study's data package ([`super::package`]), the tables `study export` writes, so nothing
//! is computed twice in two ways.

use std::collections::{BTreeMap, BTreeSet};

use super::package::{Cell, Table};
use crate::sim::condition::Condition;
use crate::sim::study_claims::TeamBlock;

/// The condition blocks of the teams in `teams`, from a package's `rounds` table (each
/// round's alignment, and the mean over the seats of their modelled model errors, from
/// round 1) and, where given, its `scores` table (each block's raw TLX, the mean over
/// the participants who handed it in). Practice blocks are left out.
pub fn team_blocks(
    teams: &BTreeSet<String>,
    rounds: &Table,
    scores: Option<&Table>,
) -> Vec<TeamBlock> {
    let col = |t: &Table, name: &str| {
        t.column(name)
            .unwrap_or_else(|| panic!("{}.{name}", t.name))
    };
    let (team, block, condition, position, practice, round, alignment) = (
        col(rounds, "team"),
        col(rounds, "block"),
        col(rounds, "condition"),
        col(rounds, "position"),
        col(rounds, "practice"),
        col(rounds, "round"),
        col(rounds, "alignment"),
    );
    let models: Vec<usize> = (rounds.fields.iter().enumerate())
        .filter(|(_, f)| f.name.starts_with("model_emd_"))
        .map(|(i, _)| i)
        .collect();
    let mut out: BTreeMap<(String, i64), TeamBlock> = BTreeMap::new();
    for r in &rounds.rows {
        let Some(code) = r[team].as_str().filter(|c| teams.contains(*c)) else {
            continue;
        };
        if r[practice].as_bool() != Some(false) || r[round].as_f64().unwrap_or(0.0) < 1.0 {
            continue;
        }
        let (Some(c), Some(p), Cell::Int(b)) = (
            r[condition]
                .as_str()
                .and_then(|c| c.parse::<Condition>().ok()),
            r[position].as_f64(),
            &r[block],
        ) else {
            continue;
        };
        let e = out
            .entry((code.to_string(), *b))
            .or_insert_with(|| TeamBlock {
                team: code.to_string(),
                condition: c,
                position: p as usize,
                alignment: Vec::new(),
                model_error: Vec::new(),
                workload: None,
            });
        e.alignment.push(r[alignment].as_f64().unwrap_or(f64::NAN));
        let m: Vec<f64> = models.iter().filter_map(|&i| r[i].as_f64()).collect();
        e.model_error
            .push((!m.is_empty()).then(|| m.iter().sum::<f64>() / m.len() as f64));
    }
    if let Some(scores) = scores {
        let (team, block, instrument, score) = (
            col(scores, "team"),
            col(scores, "block"),
            col(scores, "instrument"),
            col(scores, "score"),
        );
        let mut tlx: BTreeMap<(String, i64), Vec<f64>> = BTreeMap::new();
        for r in &scores.rows {
            if let (Some(t), Cell::Int(b), Some("tlx"), Some(x)) = (
                r[team].as_str(),
                &r[block],
                r[instrument].as_str(),
                r[score].as_f64(),
            ) {
                tlx.entry((t.to_string(), *b)).or_default().push(x);
            }
        }
        for (key, b) in &mut out {
            if let Some(v) = tlx.get(key) {
                b.workload = Some(v.iter().sum::<f64>() / v.len() as f64);
            }
        }
    }
    out.into_values().collect()
}
