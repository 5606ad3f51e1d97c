//! The figures of `study report` (`fig2a`, `questionnaires`, `response_times`): panels of
//! one curve per condition, each point a mean over teams with its 95% interval drawn as
//! a band, in the same style as `sim`'s figures.

use std::path::Path;

use plotters::prelude::*;

use crate::sim::condition::Condition;
use crate::sim::report::ReportError;
use crate::sim::study_claims::label;

use super::draw::{
    condition_color, condition_label, render, Curve, Figure, Panel, PanelSpec, Picture,
};

/// One condition's curve: `(x, mean, half-width of the 95% interval)` per point.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyCurve {
    pub condition: Condition,
    pub points: Vec<(f64, f64, f64)>,
}

/// One panel of a study figure.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPanel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub curves: Vec<StudyCurve>,
    /// Names of the whole-number x positions (the conditions, on a questionnaire's
    /// panel); empty: the numbers themselves (rounds).
    pub x_names: Vec<String>,
}

/// Draws `stem.png` and `stem.svg` into `dir`, one panel above the other.
pub fn write_study(dir: &Path, stem: &str, panels: Vec<StudyPanel>) -> Result<(), ReportError> {
    let n = panels.len().max(1) as u32;
    let figure = Figure {
        panels: (panels.into_iter())
            .map(|p| PanelSpec {
                legend: SeriesLabelPosition::LowerRight,
                title: p.title,
                x_label: p.x_label,
                y_label: p.y_label,
                curves: (p.curves.into_iter())
                    .map(|c| Curve {
                        label: condition_label(c.condition).to_string(),
                        color: condition_color(c.condition),
                        dashed: c.condition == Condition::Evr,
                        points: c.points,
                    })
                    .collect(),
                floor: None,
                gap: None,
                x_names: p.x_names,
            })
            .collect(),
    };
    render(dir, stem, (1000, 450 * n), &figure)
}

/// One questionnaire's panel: each condition's mean score over teams and its 95%
/// interval, as a point with an error bar.
#[derive(Debug, Clone, PartialEq)]
pub struct ScorePanel {
    pub title: String,
    pub y_label: String,
    /// `(condition, mean, half-width)`, in the order drawn.
    pub points: Vec<(Condition, f64, f64)>,
}

struct Scores {
    panels: Vec<ScorePanel>,
}

/// Draws `stem.png` and `stem.svg` into `dir`: a panel per questionnaire asked after the
/// blocks, side by side.
pub fn write_scores(dir: &Path, stem: &str, panels: Vec<ScorePanel>) -> Result<(), ReportError> {
    let n = panels.len().max(1) as u32;
    render(dir, stem, (520 * n, 480), &Scores { panels })
}

impl Picture for Scores {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &Panel<DB>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let areas = root.split_evenly((1, self.panels.len().max(1)));
        for (area, p) in areas.iter().zip(&self.panels) {
            let (mut y0, mut y1) = (f64::MAX, f64::MIN);
            for &(_, m, h) in &p.points {
                let h = if h.is_finite() { h } else { 0.0 };
                y0 = y0.min(m - h);
                y1 = y1.max(m + h);
            }
            if y0 > y1 {
                (y0, y1) = (0.0, 1.0);
            }
            let pad = ((y1 - y0) * 0.15).max(0.5);
            let k = p.points.len() as f64;
            let names: Vec<&str> = p.points.iter().map(|(c, _, _)| label(*c)).collect();
            let mut chart = ChartBuilder::on(area)
                .caption(&p.title, ("sans-serif", 20).into_font())
                .margin(14)
                .x_label_area_size(40)
                .y_label_area_size(62)
                .build_cartesian_2d(0.5..k + 0.5, (y0 - pad)..(y1 + pad))?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(p.points.len())
                .x_label_formatter(&|x| {
                    let i = x.round() as usize;
                    if (x - x.round()).abs() < 1e-6 && (1..=names.len()).contains(&i) {
                        names[i - 1].to_string()
                    } else {
                        String::new()
                    }
                })
                .y_desc(p.y_label.as_str())
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()?;
            for (i, &(c, m, h)) in p.points.iter().enumerate() {
                let x = i as f64 + 1.0;
                let color = condition_color(c);
                let style = ShapeStyle::from(&color).stroke_width(3);
                if h.is_finite() && h > 0.0 {
                    chart.draw_series(std::iter::once(PathElement::new(
                        vec![(x, m - h), (x, m + h)],
                        style,
                    )))?;
                    for y in [m - h, m + h] {
                        chart.draw_series(std::iter::once(PathElement::new(
                            vec![(x - 0.12, y), (x + 0.12, y)],
                            style,
                        )))?;
                    }
                }
                chart.draw_series(std::iter::once(Circle::new((x, m), 7, color.filled())))?;
            }
        }
        Ok(())
    }
}
