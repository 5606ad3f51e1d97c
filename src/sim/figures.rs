//! Figures like the paper's Fig. 2, as PNG and SVG, drawn with plotters.
//!
//! Text is rendered from the DejaVu Sans font compiled into the binary (the `dejavu`
//! crate), so no system fonts are needed. Colours are the Okabe–Ito palette, which stays
//! distinguishable under the common colour-vision deficiencies; curves also differ in line
//! style where colour alone would carry the meaning.
//!
//! This module is the catalogue: which figures each experiment draws and the curves and
//! panels they hold, made from the summary rows; `draw` draws them.

use std::path::Path;

use plotters::prelude::*;

use super::condition::Condition;
use super::experiment::Experiment;
use super::gain::GapPoint;
use super::noise::{in_order, teacher_label, Teacher};
use super::report::{ReportError, SummaryRow};

mod draw;
mod frontier;
mod layout;
mod power;
mod probes;
mod study;
pub(super) use draw::register_fonts;
use draw::{condition_color, condition_label, gap_color, gap_name, render, Figure, PanelSpec};
pub use draw::{Curve, PALETTE};
pub use frontier::write_frontier;
pub use power::write_power;
pub use probes::write_probes;
pub use study::{write_scores, write_study, ScorePanel, StudyCurve, StudyPanel};

fn curve(rows: &[&SummaryRow], label: String, color: RGBColor, dashed: bool, emd: bool) -> Curve {
    Curve {
        label,
        color,
        dashed,
        points: rows
            .iter()
            .filter_map(|r| {
                if emd {
                    Some((
                        r.round as f64,
                        r.model_emd_mean?,
                        r.model_emd_std.unwrap_or(0.0),
                    ))
                } else {
                    Some((r.round as f64, r.alignment_mean, r.alignment_std))
                }
            })
            .collect(),
    }
}

fn floor_curve(rows: &[&SummaryRow]) -> Option<Curve> {
    let mut by_round: std::collections::BTreeMap<usize, (f64, usize)> = Default::default();
    for r in rows.iter().filter(|r| r.model_emd_mean.is_some()) {
        let e = by_round.entry(r.round).or_insert((0.0, 0));
        e.0 += r.floor_mean;
        e.1 += 1;
    }
    (!by_round.is_empty()).then(|| Curve {
        label: "EMD sampling floor".into(),
        color: RGBColor(120, 120, 120),
        dashed: true,
        points: by_round
            .into_iter()
            .map(|(round, (sum, n))| (round as f64, sum / n as f64, 0.0))
            .collect(),
    })
}

/// Groups summary rows into series (condition, d, budget) in order of appearance.
fn series_of(summary: &[SummaryRow]) -> Vec<Vec<&SummaryRow>> {
    let mut keys: Vec<(Condition, usize, usize)> = Vec::new();
    for r in summary {
        let k = (r.condition, r.d, r.budget);
        if !keys.contains(&k) {
            keys.push(k);
        }
    }
    keys.into_iter()
        .map(|k| {
            summary
                .iter()
                .filter(|r| (r.condition, r.d, r.budget) == k)
                .collect()
        })
        .collect()
}

fn budget_label(r: &SummaryRow) -> String {
    match (r.condition, r.budget) {
        (Condition::Ideal, _) => "Ideal".into(),
        (_, 0) => "u = 0 (uninformed)".into(),
        (_, u) => format!("ToM-2, u = {u}"),
    }
}

/// Writes the experiment's figures into `dir`; returns the file stems written.
pub fn write_figures(
    experiment: Experiment,
    summary: &[SummaryRow],
    gap: Option<&[(Condition, Vec<GapPoint>)]>,
    dir: &Path,
) -> Result<Vec<String>, ReportError> {
    let series = series_of(summary);
    let trials = summary.iter().map(|r| r.n).max().unwrap_or(0);
    let (figure, stem) = match experiment {
        Experiment::Fig2a | Experiment::Fig2b => {
            let d = summary.first().map_or(0, |r| r.d);
            let label = |rows: &[&SummaryRow]| match experiment {
                Experiment::Fig2a => condition_label(rows[0].condition).to_string(),
                _ => budget_label(rows[0]),
            };
            let color = |i: usize, rows: &[&SummaryRow]| match experiment {
                Experiment::Fig2a => condition_color(rows[0].condition),
                _ => PALETTE[i % PALETTE.len()],
            };
            let align: Vec<Curve> = series
                .iter()
                .enumerate()
                .map(|(i, rows)| curve(rows, label(rows), color(i, rows), false, false))
                .collect();
            let emd: Vec<Curve> = series
                .iter()
                .enumerate()
                .map(|(i, rows)| curve(rows, label(rows), color(i, rows), false, true))
                .filter(|c| !c.points.is_empty())
                .collect();
            let all: Vec<&SummaryRow> = summary.iter().collect();
            let what = match experiment {
                Experiment::Fig2a => "Alternating teachers",
                _ => "ToM-2 statement budget",
            };
            (
                Figure {
                    panels: vec![
                        PanelSpec {
                            legend: SeriesLabelPosition::LowerRight,
                            title: format!(
                                "{what} (d = {d}): learner alignment, ±1 std over {}",
                                trials_text(trials)
                            ),
                            x_label: "round".into(),
                            y_label: "alignment  x̄·x*".into(),
                            curves: align,
                            floor: None,
                            gap: None,
                            x_names: Vec::new(),
                        },
                        PanelSpec {
                            legend: SeriesLabelPosition::MiddleRight,
                            title: "Teacher-model error (EMD, geodesic cost)".into(),
                            x_label: "round".into(),
                            y_label: "EMD(model, learner)  [rad]".into(),
                            curves: emd,
                            floor: floor_curve(&all),
                            gap: None,
                            x_names: Vec::new(),
                        },
                    ],
                },
                experiment.name(),
            )
        }
        Experiment::Fig2c | Experiment::Gap => {
            let dims: Vec<usize> = {
                let mut v: Vec<usize> = summary.iter().map(|r| r.d).collect();
                v.dedup();
                v
            };
            // With several rules, one curve per condition at the largest d, coloured by
            // rule as in the gap panel; otherwise colour by d, line style by condition
            // (learner-guided dashed, Ideal solid).
            let mut rules: Vec<Condition> = summary
                .iter()
                .map(|r| r.condition)
                .filter(|c| !c.teacher_guided())
                .collect();
            rules.dedup();
            let largest = dims.iter().copied().max().unwrap_or(0);
            let align: Vec<Curve> = series
                .iter()
                .filter(|rows| rules.len() < 2 || rows[0].d == largest)
                .map(|rows| {
                    let r = rows[0];
                    let i = dims.iter().position(|&d| d == r.d).unwrap_or(0);
                    let color = match (rules.len(), r.condition.teacher_guided()) {
                        (0 | 1, _) => PALETTE[i % PALETTE.len()],
                        (_, true) => PALETTE[1],
                        (_, false) => gap_color(r.condition),
                    };
                    curve(
                        rows,
                        format!("{}, d = {}", condition_label(r.condition), r.d),
                        color,
                        !r.condition.teacher_guided(),
                        false,
                    )
                })
                .collect();
            let mut panels = vec![PanelSpec {
                legend: SeriesLabelPosition::UpperLeft,
                title: format!(
                    "Dimensionality scaling: alignment, ±1 std over {}",
                    trials_text(trials)
                ),
                x_label: "round".into(),
                y_label: "alignment  x̄·x*".into(),
                curves: align,
                floor: None,
                gap: None,
                x_names: Vec::new(),
            }];
            if let Some(points) = gap {
                panels.push(gap_panel(points));
            }
            (Figure { panels }, experiment.name())
        }
        Experiment::Noise => (noise_figure(summary, trials), experiment.name()),
        // Drawn from the trials, not the summary: [`write_frontier`].
        Experiment::Frontier => return Ok(Vec::new()),
    };
    let height = 450 * figure.panels.len() as u32;
    render(dir, stem, (1000, height), &figure)?;
    Ok(vec![stem.to_string()])
}

/// `1 trial`, `50 trials`.
fn trials_text(trials: usize) -> String {
    match trials {
        1 => "1 trial".to_string(),
        n => format!("{n} trials"),
    }
}

/// The noise sweep: each condition's final-round alignment and model error against the
/// teacher, most rational on the left, ±1 std over trials.
fn noise_figure(summary: &[SummaryRow], trials: usize) -> Figure {
    let teacher = |r: &SummaryRow| -> Option<Teacher> {
        Some([r.teacher_rationality?, r.teacher_tie?, r.teacher_skip?])
    };
    let teachers = in_order(summary.iter().filter_map(teacher));
    let last = summary.iter().map(|r| r.round).max().unwrap_or(0);
    let finals: Vec<&SummaryRow> = summary.iter().filter(|r| r.round == last).collect();
    let mut conditions: Vec<Condition> = finals.iter().map(|r| r.condition).collect();
    conditions.dedup();
    let curves = |emd: bool| -> Vec<Curve> {
        conditions
            .iter()
            .map(|&c| Curve {
                label: condition_label(c).into(),
                color: condition_color(c),
                dashed: !c.teacher_guided(),
                points: finals
                    .iter()
                    .filter(|r| r.condition == c)
                    .filter_map(|r| {
                        let k = teachers.iter().position(|t| Some(*t) == teacher(r))?;
                        let (m, s) = if emd {
                            (r.model_emd_mean?, r.model_emd_std.unwrap_or(0.0))
                        } else {
                            (r.alignment_mean, r.alignment_std)
                        };
                        Some((k as f64, m, s))
                    })
                    .collect(),
            })
            .map(|mut c| {
                c.points.sort_by(|a, b| a.0.total_cmp(&b.0));
                c
            })
            .filter(|c| !c.points.is_empty())
            .collect()
    };
    let names: Vec<String> = teachers.iter().map(teacher_label).collect();
    let d = summary.first().map_or(0, |r| r.d);
    Figure {
        panels: vec![
            PanelSpec {
                legend: SeriesLabelPosition::LowerLeft,
                title: format!(
                    "Noisy teachers (d = {d}): alignment after round {last}, ±1 std over {}",
                    trials_text(trials)
                ),
                x_label: "simulated teacher (noisier to the right)".into(),
                y_label: "alignment  x̄·x*".into(),
                curves: curves(false),
                floor: None,
                gap: None,
                x_names: names.clone(),
            },
            PanelSpec {
                legend: SeriesLabelPosition::UpperLeft,
                title: format!("Teacher-model error after round {last}"),
                x_label: "simulated teacher (noisier to the right)".into(),
                y_label: "EMD(model, learner)  [rad]".into(),
                curves: curves(true),
                floor: None,
                gap: None,
                x_names: names,
            },
        ],
    }
}

fn gap_panel(series: &[(Condition, Vec<GapPoint>)]) -> PanelSpec {
    let y_label = match series {
        [(c, _)] => format!("Ideal / {} first-round gain (log scale)", gap_name(*c)),
        _ => "Ideal / rule first-round gain (log scale)".into(),
    };
    PanelSpec {
        legend: SeriesLabelPosition::UpperLeft,
        title: "Teacher advantage against dimension (log–log), 95% CI".into(),
        x_label: "feature dimension d (log scale)".into(),
        y_label,
        curves: Vec::new(),
        floor: None,
        gap: Some(series.to_vec()),
        x_names: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_trial_is_singular() {
        assert_eq!(trials_text(1), "1 trial");
        assert_eq!(trials_text(50), "50 trials");
    }
}
