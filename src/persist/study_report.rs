//! `tomteach study report`: the paper's Fig. 2a from people's data, workload and trust by
//! condition, response times by condition and round, and `claims.md` — all read from the
//! study's data package ([`super::package`]), the tables `study export` writes, so nothing
//! is computed twice in two ways.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::package::{Cell, Package, Table};
use crate::sim::condition::Condition;
use crate::sim::figures::{write_scores, write_study, ScorePanel, StudyCurve, StudyPanel};
use crate::sim::report::{write_atomic, ReportError, Stat};
use crate::sim::stats::t95;
use crate::sim::study_claims::{self, StudyClaim, TeamBlock};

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

/// Mean and half-width of the Student-t 95% interval of `v` over its `n` values (0 with
/// one value: no spread to estimate).
fn mean_ci(v: &[f64]) -> Option<(f64, f64, usize)> {
    let s = Stat::of(v)?;
    let half = match s.n {
        1 => 0.0,
        n => t95((n - 1) as f64) * s.std / (n as f64).sqrt(),
    };
    Some((s.mean, half, s.n))
}

/// `0.512 [0.431, 0.593] (n = 8)`.
fn ci_text(v: &[f64], digits: usize) -> String {
    match mean_ci(v) {
        Some((m, h, n)) if n > 1 => {
            format!(
                "{m:.digits$} [{:.digits$}, {:.digits$}] (n = {n})",
                m - h,
                m + h
            )
        }
        Some((m, _, n)) => format!("{m:.digits$} (n = {n})"),
        None => "—".into(),
    }
}

/// The conditions in the paper's order, then any other.
fn in_order(mut c: Vec<Condition>) -> Vec<Condition> {
    let rank = |c: &Condition| match c {
        Condition::Evr => 0,
        Condition::Uninformed => 1,
        Condition::Mean => 2,
        Condition::Tom2 => 3,
        _ => 4,
    };
    c.sort_by_key(|c| (rank(c), c.name()));
    c.dedup();
    c
}

/// What `study report` wrote.
#[derive(Debug)]
pub struct Written {
    pub files: Vec<PathBuf>,
    pub claims: Vec<StudyClaim>,
    /// Teams completed (analysed) and assigned.
    pub teams: (usize, usize),
}

/// Writes the report of `pkg` into `out`: `report.md`, `claims.md`, `claims.csv` and the
/// figures `fig2a`, `questionnaires` (when a questionnaire follows the blocks) and
/// `response_times` (when people answered), each as PNG and SVG.
pub fn write(pkg: &Package, out: &Path) -> Result<Written, ReportError> {
    std::fs::create_dir_all(out).map_err(|e| ReportError::io(out, e))?;
    let teams = pkg.table("teams");
    let done: BTreeSet<String> = (teams.rows.iter())
        .filter(|r| r[teams.column("standing").expect("standing")].as_str() == Some("done"))
        .filter_map(|r| r[0].as_str().map(String::from))
        .collect();
    let dry = (teams.rows.iter())
        .filter(|r| {
            r[0].as_str().is_some_and(|t| done.contains(t))
                && r[teams.column("dry_run").expect("dry_run")].as_bool() == Some(true)
        })
        .count();
    let sha = teams.column("protocol_sha256").expect("protocol_sha256");
    let other_protocol = (teams.rows.iter())
        .filter(|r| r[0].as_str().is_some_and(|t| done.contains(t)))
        .filter(|r| {
            r[sha]
                .as_str()
                .is_some_and(|h| h != pkg.provenance.protocol_sha256)
        })
        .count();
    let blocks = team_blocks(&done, pkg.table("rounds"), Some(pkg.table("scores")));
    let claims = study_claims::check(&blocks);
    let conditions = in_order(blocks.iter().map(|b| b.condition).collect());
    let p = &pkg.provenance;
    let header = format!(
        "Study `{}` (protocol SHA-256 `{}`): {} of {} teams completed and analysed{}; practice blocks and teams not completed are left out.",
        p.study,
        &p.protocol_sha256[..12.min(p.protocol_sha256.len())],
        done.len(),
        teams.rows.len(),
        match dry {
            0 => String::new(),
            n if n == done.len() => " — every one a dry run (bots and simulated teachers, no people)".into(),
            n => format!(", {n} of them dry runs"),
        }
    );
    let header = match other_protocol {
        0 => header,
        n => format!("{header} **{n} of the teams ran under another `protocol.toml` than today's** (`protocol_sha256` in `teams.csv`): check that the edit changed nothing the analysis reads."),
    };
    let mut files = Vec::new();
    let put = |files: &mut Vec<PathBuf>, name: &str, bytes: Vec<u8>| -> Result<(), ReportError> {
        let path = out.join(name);
        write_atomic(&path, &bytes)?;
        files.push(path);
        Ok(())
    };
    put(
        &mut files,
        "claims.md",
        study_claims::markdown(&header, &claims).into_bytes(),
    )?;
    put(
        &mut files,
        "claims.csv",
        study_claims::comparisons_csv(&claims),
    )?;

    // Fig. 2a: alignment and model error by round, a curve per condition.
    let curve = |c: Condition, f: &dyn Fn(&TeamBlock, usize) -> Option<f64>| {
        let mine: Vec<&TeamBlock> = blocks.iter().filter(|b| b.condition == c).collect();
        let rounds = mine.iter().map(|b| b.alignment.len()).max().unwrap_or(0);
        let points = (0..rounds)
            .filter_map(|r| {
                let v: Vec<f64> = mine.iter().filter_map(|b| f(b, r)).collect();
                mean_ci(&v).map(|(m, h, _)| ((r + 1) as f64, m, h))
            })
            .collect();
        StudyCurve {
            condition: c,
            points,
        }
    };
    let align = |b: &TeamBlock, r: usize| b.alignment.get(r).copied();
    let emd = |b: &TeamBlock, r: usize| b.model_error.get(r).copied().flatten();
    let panels = vec![
        StudyPanel {
            title: format!(
                "Learner alignment by round, mean and 95% CI over {} teams{}",
                done.len(),
                if dry > 0 && dry == done.len() {
                    " (dry runs)"
                } else {
                    ""
                }
            ),
            x_label: "round".into(),
            y_label: "alignment  x̄·x*".into(),
            curves: conditions.iter().map(|&c| curve(c, &align)).collect(),
            x_names: Vec::new(),
        },
        StudyPanel {
            title: "Teacher-model error the learner's models show (EMD, mean over seats)".into(),
            x_label: "round".into(),
            y_label: "EMD(model, learner)  [rad]".into(),
            curves: (conditions.iter())
                .map(|&c| curve(c, &emd))
                .filter(|c| !c.points.is_empty())
                .collect(),
            x_names: Vec::new(),
        },
    ];
    write_study(out, "fig2a", panels)?;
    files.extend(["fig2a.png", "fig2a.svg"].map(|f| out.join(f)));

    let mut md = format!("# Study report\n\n{header}\n\n## Claims\n\n");
    for c in &claims {
        let _ = writeln!(md, "- **{}** — {}", c.claim.verdict.label(), c.claim.name);
    }
    md.push_str("\nThe intervals and the teams each comparison counts are in `claims.md` (and `claims.csv`).\n\n");
    md.push_str("## Alignment and model error by condition\n\nEach team's block averaged over rounds 1..T; mean [95% CI] over teams. Figure: `fig2a.png`.\n\n| condition | alignment | model error (rad) |\n|---|---|---|\n");
    for &c in &conditions {
        let mine: Vec<&TeamBlock> = blocks.iter().filter(|b| b.condition == c).collect();
        let a: Vec<f64> = mine.iter().filter_map(|b| mean(&b.alignment)).collect();
        let e: Vec<f64> = (mine.iter())
            .filter_map(|b| b.model_error.iter().copied().collect::<Option<Vec<f64>>>())
            .filter_map(|v| mean(&v))
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} |",
            c.name(),
            ci_text(&a, 3),
            if e.is_empty() {
                "— (no model)".into()
            } else {
                ci_text(&e, 3)
            }
        );
    }

    let (q_md, q_panels) = questionnaires(pkg.table("scores"), &done, &conditions);
    md.push_str(&q_md);
    if !q_panels.is_empty() {
        write_scores(out, "questionnaires", q_panels)?;
        files.extend(["questionnaires.png", "questionnaires.svg"].map(|f| out.join(f)));
    }
    let (rt_md, rt_panel) = response_times(pkg.table("answers"), &done, &conditions);
    md.push_str(&rt_md);
    if let Some(panel) = rt_panel {
        write_study(out, "response_times", vec![panel])?;
        files.extend(["response_times.png", "response_times.svg"].map(|f| out.join(f)));
    }
    md.push_str(&beliefs(pkg.table("probes"), &done, &conditions));
    put(&mut files, "report.md", md.into_bytes())?;
    Ok(Written {
        files,
        claims,
        teams: (done.len(), teams.rows.len()),
    })
}

fn mean(v: &[f64]) -> Option<f64> {
    Stat::of(v).map(|s| s.mean)
}

/// The questionnaires' part of `report.md`, and a panel for each questionnaire asked
/// after the blocks (each team's score in a condition the mean over its participants;
/// mean and 95% CI over teams). A questionnaire asked once (trust, SUS at the end) has
/// no condition: its mean over participants.
fn questionnaires(
    scores: &Table,
    done: &BTreeSet<String>,
    conditions: &[Condition],
) -> (String, Vec<ScorePanel>) {
    let col = |n: &str| scores.column(n).expect("a scores column");
    let (team, condition, practice, instrument, score) = (
        col("team"),
        col("condition"),
        col("practice"),
        col("instrument"),
        col("score"),
    );
    // instrument → condition (None: asked once) → team → scores.
    type ByTeam = BTreeMap<String, Vec<f64>>;
    let mut by: BTreeMap<String, BTreeMap<Option<Condition>, ByTeam>> = BTreeMap::new();
    for r in &scores.rows {
        let (Some(t), Some(i), Some(x)) =
            (r[team].as_str(), r[instrument].as_str(), r[score].as_f64())
        else {
            continue;
        };
        if !done.contains(t) || r[practice].as_bool() == Some(true) {
            continue;
        }
        let c = r[condition]
            .as_str()
            .and_then(|c| c.parse::<Condition>().ok());
        (by.entry(i.to_string()).or_default().entry(c).or_default())
            .entry(t.to_string())
            .or_default()
            .push(x);
    }
    let mut md = String::from("\n## Questionnaires\n\n");
    if by.is_empty() {
        md.push_str("No questionnaire was handed in by a completed team.\n");
    }
    for (name, per) in &by {
        if let Some(once) = per.get(&None) {
            let all: Vec<f64> = once.values().flatten().copied().collect();
            let _ = writeln!(
                md,
                "- `{name}` (asked once, after no block): {} over participants",
                ci_text(&all, 2)
            );
        }
    }
    let mut panels = Vec::new();
    for (name, per) in &by {
        let team_means =
            |teams: &ByTeam| -> Vec<f64> { teams.values().filter_map(|v| mean(v)).collect() };
        let after: Vec<(Condition, Vec<f64>)> = (conditions.iter())
            .filter_map(|&c| per.get(&Some(c)).map(|t| (c, team_means(t))))
            .collect();
        if after.is_empty() {
            continue;
        }
        let _ = writeln!(md, "\n`{name}` after each block, each team's mean over its participants; mean [95% CI] over teams. Figure: `questionnaires.png`.\n\n| condition | {name} |\n|---|---|");
        for (c, v) in &after {
            let _ = writeln!(md, "| {} | {} |", c.name(), ci_text(v, 2));
        }
        panels.push(ScorePanel {
            title: match name.as_str() {
                "tlx" => "Workload (raw NASA-TLX, 0–100)".into(),
                "trust" => "Trust in the robot (1–7)".into(),
                "sus" => "Usability (SUS, 0–100)".into(),
                other => format!("{other} (the protocol's own)"),
            },
            y_label: "score, mean and 95% CI over teams".into(),
            points: (after.iter())
                .filter_map(|(c, v)| mean_ci(v).map(|(m, h, _)| (*c, m, h)))
                .collect(),
        });
    }
    (md, panels)
}

/// The response times' part of `report.md`, and its panel: the participants' own answers
/// (a simulated teacher's have no time), each team's mean in a condition's round; mean and
/// 95% CI over teams.
fn response_times(
    answers: &Table,
    done: &BTreeSet<String>,
    conditions: &[Condition],
) -> (String, Option<StudyPanel>) {
    let col = |n: &str| answers.column(n).expect("an answers column");
    let (team, condition, practice, round, ms, simulated) = (
        col("team"),
        col("condition"),
        col("practice"),
        col("round"),
        col("response_ms"),
        col("simulated"),
    );
    // condition → round → team → times.
    let mut by: BTreeMap<Condition, BTreeMap<i64, BTreeMap<String, Vec<f64>>>> = BTreeMap::new();
    for r in &answers.rows {
        let (Some(t), Some(c), Cell::Int(k), Some(x)) = (
            r[team].as_str(),
            r[condition]
                .as_str()
                .and_then(|c| c.parse::<Condition>().ok()),
            &r[round],
            r[ms].as_f64(),
        ) else {
            continue;
        };
        if !done.contains(t)
            || r[practice].as_bool() != Some(false)
            || r[simulated].as_bool() != Some(false)
        {
            continue;
        }
        (by.entry(c).or_default().entry(*k).or_default())
            .entry(t.to_string())
            .or_default()
            .push(x);
    }
    let mut md = String::from("\n## Response times\n\n");
    if by.is_empty() {
        md.push_str("No answer was a participant's own (every one a simulated teacher's, which have no time): no figure.\n");
        return (md, None);
    }
    md.push_str("A participant's answers to the queries (from the query's first showing), each team's mean; mean [95% CI] over teams, in seconds. Figure: `response_times.png`.\n\n| condition | all rounds |\n|---|---|\n");
    let mut curves = Vec::new();
    for &c in conditions {
        let Some(rounds) = by.get(&c) else { continue };
        let mut per_team: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
        for teams in rounds.values() {
            for (t, v) in teams {
                per_team
                    .entry(t)
                    .or_default()
                    .extend(v.iter().map(|x| x / 1000.0));
            }
        }
        let overall: Vec<f64> = per_team.values().filter_map(|v| mean(v)).collect();
        let _ = writeln!(md, "| {} | {} |", c.name(), ci_text(&overall, 2));
        curves.push(StudyCurve {
            condition: c,
            points: (rounds.iter())
                .filter_map(|(k, teams)| {
                    let v: Vec<f64> = teams
                        .values()
                        .filter_map(|v| mean(v))
                        .map(|x| x / 1000.0)
                        .collect();
                    mean_ci(&v).map(|(m, h, _)| (*k as f64, m, h))
                })
                .collect(),
        });
    }
    let panel = StudyPanel {
        title: "Response time to a query, mean and 95% CI over teams".into(),
        x_label: "round".into(),
        y_label: "seconds".into(),
        curves,
        x_names: Vec::new(),
    };
    (md, Some(panel))
}

/// The probes' part of `report.md`: what the teachers believe the learner believes, by
/// condition — a weights probe's model error as the answer shows it (`measured_emd`)
/// beside the one the learner's model of that teacher predicts (`modelled_emd`), and a
/// prediction probe's accuracy — each team's mean over its seats' probes (practice left
/// out), mean and 95% CI over teams; with how many answers were a stand-in's.
fn beliefs(probes: &Table, done: &BTreeSet<String>, conditions: &[Condition]) -> String {
    let col = |n: &str| probes.column(n).expect("a probes column");
    let (team, condition, practice, kind, simulated) = (
        col("team"),
        col("condition"),
        col("practice"),
        col("kind"),
        col("simulated"),
    );
    let measures = [
        (
            "weights",
            "measured_emd",
            "weights: model error the answers show (rad)",
        ),
        (
            "weights",
            "modelled_emd",
            "weights: model error the learner's model predicts (rad)",
        ),
        ("prediction", "measured_accuracy", "prediction: accuracy"),
    ];
    // (measure, condition) → team → values.
    let mut by: BTreeMap<(usize, Condition), BTreeMap<String, Vec<f64>>> = BTreeMap::new();
    let (mut answered, mut stand_ins) = (0, 0);
    for r in &probes.rows {
        let (Some(t), Some(c), Some(k)) = (
            r[team].as_str().filter(|t| done.contains(*t)),
            r[condition]
                .as_str()
                .and_then(|c| c.parse::<Condition>().ok()),
            r[kind].as_str(),
        ) else {
            continue;
        };
        if r[practice].as_bool() != Some(false) {
            continue;
        }
        answered += 1;
        stand_ins += usize::from(r[simulated].as_bool() == Some(true));
        for (m, (of, column, _)) in measures.iter().enumerate() {
            if let (true, Some(x)) = (k == *of, r[col(column)].as_f64()) {
                by.entry((m, c))
                    .or_default()
                    .entry(t.to_string())
                    .or_default()
                    .push(x);
            }
        }
    }
    let mut md = String::from("\n## What the teachers believe: probes\n\n");
    if answered == 0 {
        md.push_str("No probe was answered in a completed team's condition block.\n");
        return md;
    }
    let _ = writeln!(
        md,
        "{answered} probes answered in the condition blocks, {stand_ins} of them by a stand-in (a simulated teacher answering from its model). Each team's mean over its seats' probes; mean [95% CI] over teams.\n"
    );
    md.push_str("| condition |");
    for (_, _, title) in &measures {
        let _ = write!(md, " {title} |");
    }
    md.push_str("\n|---|");
    md.push_str(&"---|".repeat(measures.len()));
    md.push('\n');
    for &c in conditions {
        let _ = write!(md, "| {} |", c.name());
        for m in 0..measures.len() {
            let v: Vec<f64> = by
                .get(&(m, c))
                .map(|t| t.values().filter_map(|v| mean(v)).collect())
                .unwrap_or_default();
            let _ = write!(md, " {} |", ci_text(&v, 3));
        }
        md.push('\n');
    }
    md
}
