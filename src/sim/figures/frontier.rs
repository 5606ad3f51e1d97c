//! The frontier figure (`frontier.png`, `frontier.svg`): each statement policy a point at
//! its statements per teacher turn (x) against the learner's alignment at `T` (top) and the
//! mean modelled model error (bottom), with 95% intervals over trials both ways; each
//! policy family joined in the order of its statement count, and the Pareto frontier (the
//! points no other beats with as few statements) drawn as a dashed black line.

use std::path::Path;

use plotters::prelude::*;

use crate::core::statement::StatementPolicy;
use crate::sim::frontier::{Estimate, PolicyPoint};
use crate::sim::report::ReportError;

use super::draw::{render, Panel, Picture, PALETTE};
use super::layout::legend_place;

/// The families, each with its colour and marker size.
const FAMILIES: [(&str, &str, usize); 3] = [
    ("fixed", "fixed u (the paper's budget)", 2),
    ("threshold", "threshold θ: while the model error ≥ θ", 0),
    ("gain", "gain κ: while a statement lowers it by ≥ κ", 1),
];

struct FrontierFigure<'a> {
    points: &'a [PolicyPoint],
    trials: usize,
    d: usize,
}

/// Draws `frontier.png` and `frontier.svg` into `dir`.
pub fn write_frontier(
    points: &[PolicyPoint],
    d: usize,
    dir: &Path,
) -> Result<Vec<String>, ReportError> {
    let trials = points.iter().map(|p| p.trials.len()).max().unwrap_or(0);
    let figure = FrontierFigure { points, trials, d };
    render(dir, "frontier", (1000, 900), &figure)?;
    Ok(vec!["frontier".to_string()])
}

impl Picture for FrontierFigure<'_> {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &Panel<DB>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let areas = root.split_evenly((2, 1));
        let trials = match self.trials {
            1 => "1 trial".to_string(),
            n => format!("{n} trials"),
        };
        let top = format!(
            "Statements against alignment (ToM-2, d = {}): 95% CI over {trials}",
            self.d
        );
        self.panel(&areas[0], &top, "alignment at T  x̄·x*", true)?;
        let bottom = "Statements against the teacher-model error (mean over rounds)";
        self.panel(&areas[1], bottom, "mean EMD(model, learner)  [rad]", false)
    }
}

/// A point's marker: a square for a fixed budget, a circle for an adaptive policy.
fn mark<DB: DrawingBackend>(
    square: bool,
    style: ShapeStyle,
) -> DynElement<'static, DB, (i32, i32)> {
    if square {
        Rectangle::new([(-5, -5), (5, 5)], style).into_dyn()
    } else {
        Circle::new((0, 0), 5, style).into_dyn()
    }
}

impl FrontierFigure<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &Panel<DB>,
        title: &str,
        y_label: &str,
        alignment: bool,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let y = |p: &PolicyPoint| -> Estimate {
            if alignment {
                p.alignment
            } else {
                p.model_emd
            }
        };
        let (mut x1, mut y0, mut y1) = (1.0f64, f64::MAX, f64::MIN);
        for p in self.points {
            x1 = x1.max(p.sent.hi);
            y0 = y0.min(y(p).lo);
            y1 = y1.max(y(p).hi);
        }
        if y0 > y1 {
            (y0, y1) = (0.0, 1.0);
        }
        let pad = ((y1 - y0) * 0.08).max(1e-3);
        let (x0, x1) = (-0.2, x1 + 0.3);
        let (y0, y1) = (y0 - pad, y1 + pad);
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 22).into_font())
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(62)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("statements sent per teacher turn")
            .y_desc(y_label)
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let mut paths = Vec::new();
        let mut labels = Vec::new();
        for (family, label, colour) in FAMILIES {
            let color = PALETTE[colour];
            let mut pts: Vec<&PolicyPoint> = self
                .points
                .iter()
                .filter(|p| p.policy.name() == family)
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|a, b| a.sent.mean.total_cmp(&b.sent.mean));
            let bars = ShapeStyle::from(&color.mix(0.6)).stroke_width(1);
            for p in &pts {
                let (x, e) = (p.sent, y(p));
                chart.draw_series([
                    PathElement::new(vec![(x.mean, e.lo), (x.mean, e.hi)], bars),
                    PathElement::new(vec![(x.lo, e.mean), (x.hi, e.mean)], bars),
                ])?;
            }
            let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.sent.mean, y(p).mean)).collect();
            chart.draw_series(LineSeries::new(
                line.clone(),
                ShapeStyle::from(&color.mix(0.5)).stroke_width(1),
            ))?;
            let marker = ShapeStyle::from(&color).filled();
            let square = family == "fixed";
            let anno = chart.draw_series(
                line.iter()
                    .map(|&(x, v)| EmptyElement::at((x, v)) + mark(square, marker)),
            )?;
            anno.label(label)
                .legend(move |(x, y)| EmptyElement::at((x + 11, y)) + mark(square, marker));
            labels.push(label.to_string());
            paths.push(line);
        }
        // Fixed budgets and sweep points labelled by their setting.
        for p in self.points {
            let text = match p.policy {
                StatementPolicy::Fixed(u) => format!("u={u}"),
                StatementPolicy::Threshold { theta, .. } => format!("θ={theta}"),
                StatementPolicy::Gain { kappa, .. } => format!("κ={kappa}"),
            };
            chart.draw_series(std::iter::once(Text::new(
                text,
                (p.sent.mean + 0.05, y(p).mean),
                ("sans-serif", 12).into_font().color(&RGBColor(90, 90, 90)),
            )))?;
        }
        let mut front: Vec<(f64, f64)> = self
            .points
            .iter()
            .filter(|p| {
                if alignment {
                    p.pareto_alignment
                } else {
                    p.pareto_model_emd
                }
            })
            .map(|p| (p.sent.mean, y(p).mean))
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        let style = ShapeStyle::from(&BLACK).stroke_width(2);
        chart
            .draw_series(DashedLineSeries::new(front.clone(), 8, 5, style))?
            .label("Pareto frontier")
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (8, 0)], style)
                    + PathElement::new(vec![(14, 0), (22, 0)], style)
            });
        labels.push("Pareto frontier".into());
        paths.push(front);
        let plot = chart.plotting_area();
        let (origin, size) = (plot.get_base_pixel(), plot.dim_in_pixel());
        let pixel_paths: Vec<Vec<(i32, i32)>> = paths
            .iter()
            .map(|path| {
                path.iter()
                    .map(|pt| {
                        let (px, py) = chart.backend_coord(pt);
                        (px - origin.0, py - origin.1)
                    })
                    .collect()
            })
            .collect();
        let preferred = if alignment {
            SeriesLabelPosition::LowerRight
        } else {
            SeriesLabelPosition::UpperRight
        };
        let place = legend_place(
            &preferred,
            labels.iter().map(String::as_str),
            &pixel_paths,
            size,
        );
        chart
            .configure_series_labels()
            .position(place)
            .label_font(("sans-serif", 15))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .draw()?;
        Ok(())
    }
}
