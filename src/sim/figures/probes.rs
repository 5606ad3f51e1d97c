//! The probes figure (`probes.png`, `probes.svg`): each weights probe a point at the model
//! error the learner's model of that teacher predicts (x: the EMD to the learner of the
//! answer that model gives) against the model error the teacher's answer shows (y: the EMD
//! of the answer given), coloured by condition, with the identity line. Points on the line
//! are teachers whose belief the learner's model describes; above it, teachers who believe
//! the learner further from where it is than the model says. EVR keeps no model of its
//! teachers, so its probes have no x and are not drawn (the caption counts them).

use std::path::Path;

use plotters::prelude::*;

use crate::sim::condition::Condition;
use crate::sim::probe_rows::ProbeRow;
use crate::sim::report::ReportError;

use super::draw::{condition_color, condition_label, render, Panel, Picture};
use super::layout::legend_place;

struct ProbesFigure {
    /// Each condition's (modelled, measured) EMDs, in the order the conditions first appear.
    series: Vec<(Condition, Vec<(f64, f64)>)>,
    /// Weights probes with no modelled score (EVR's).
    unmodelled: usize,
    d: usize,
}

/// Draws `probes.png` and `probes.svg` into `dir` when `rows` hold weights probes; returns
/// the file stems written (none without them).
pub fn write_probes(rows: &[ProbeRow], dir: &Path) -> Result<Vec<String>, ReportError> {
    let weights: Vec<&ProbeRow> = rows.iter().filter(|r| r.kind == "weights").collect();
    if weights.is_empty() {
        return Ok(Vec::new());
    }
    let mut series: Vec<(Condition, Vec<(f64, f64)>)> = Vec::new();
    let mut unmodelled = 0;
    for r in &weights {
        let (Some(x), Some(y)) = (r.modelled_emd, r.measured_emd) else {
            unmodelled += 1;
            continue;
        };
        match series.iter_mut().find(|(c, _)| *c == r.condition) {
            Some((_, points)) => points.push((x, y)),
            None => series.push((r.condition, vec![(x, y)])),
        }
    }
    let d = weights[0].d;
    let figure = ProbesFigure {
        series,
        unmodelled,
        d,
    };
    render(dir, "probes", (900, 900), &figure)?;
    Ok(vec!["probes".to_string()])
}

impl Picture for ProbesFigure {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &Panel<DB>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let points = || self.series.iter().flat_map(|(_, p)| p.iter());
        let n = points().count();
        // One scale both ways around the points, so the identity line is the diagonal of a
        // square plot.
        let (mut lo, mut hi) = (f64::MAX, 0.0f64);
        for &(x, y) in points() {
            (lo, hi) = (lo.min(x).min(y), hi.max(x).max(y));
        }
        if lo > hi {
            (lo, hi) = (0.0, 1.0);
        }
        let pad = ((hi - lo) * 0.05).max(1e-3);
        let (lo, top) = ((lo - pad).max(0.0), hi + pad);
        let probes = match (n, self.unmodelled) {
            (1, 0) => "1 weights probe".to_string(),
            (n, 0) => format!("{n} weights probes"),
            (n, _) => format!("{n} weights probes drawn"),
        };
        let title = format!(
            "What teachers believe the learner believes (d = {}): {probes}",
            self.d
        );
        let mut chart = ChartBuilder::on(root)
            .caption(title, ("sans-serif", 22).into_font())
            .margin(12)
            .margin_right(30)
            .x_label_area_size(48)
            .y_label_area_size(66)
            .build_cartesian_2d(lo..top, lo..top)?;
        chart
            .configure_mesh()
            .x_desc("model error the learner's model predicts  (EMD of its answer, rad)")
            .y_desc("model error the teacher's answer shows  (EMD, rad)")
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        let identity = ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(2);
        chart
            .draw_series(DashedLineSeries::new(
                [(lo, lo), (top, top)],
                8,
                5,
                identity,
            ))?
            .label("identity: the answer is the model's")
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (8, 0)], identity)
                    + PathElement::new(vec![(14, 0), (22, 0)], identity)
            });
        let mut labels = vec!["identity: the answer is the model's".to_string()];
        for (condition, pts) in &self.series {
            let color = condition_color(*condition);
            let style = color.mix(0.75).filled();
            let label = format!("{} ({})", condition_label(*condition), pts.len());
            chart
                .draw_series(pts.iter().map(|&p| Circle::new(p, 4, style)))?
                .label(label.clone())
                .legend(move |(x, y)| Circle::new((x + 11, y), 4, color.filled()));
            labels.push(label);
        }
        if self.unmodelled > 0 {
            // A legend line without a mark: EVR's probes have no place on the x axis.
            let note = format!(
                "EVR keeps no model: its {} probes not drawn",
                self.unmodelled
            );
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                .label(note.clone())
                .legend(|(x, y)| EmptyElement::at((x, y)));
            labels.push(note);
        }
        let plot = chart.plotting_area();
        let (origin, size) = (plot.get_base_pixel(), plot.dim_in_pixel());
        let mut paths: Vec<Vec<(i32, i32)>> = (self.series.iter())
            .flat_map(|(_, p)| p.iter())
            .map(|p| {
                let (px, py) = chart.backend_coord(p);
                vec![(px - origin.0, py - origin.1)]
            })
            .collect();
        let (a, b) = (
            chart.backend_coord(&(lo, lo)),
            chart.backend_coord(&(top, top)),
        );
        paths.push(vec![
            (a.0 - origin.0, a.1 - origin.1),
            (b.0 - origin.0, b.1 - origin.1),
        ]);
        let place = legend_place(
            &SeriesLabelPosition::LowerRight,
            labels.iter().map(String::as_str),
            &paths,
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
