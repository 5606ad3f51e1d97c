//! The power figure (`power.png`, `power.svg`): each claim's power — the share of
//! simulated studies in which it PASSes — against the number of teams, with its Wilson 95%
//! interval as a band, and the conventional target of 80% dashed. A claim that applies to
//! no simulated study (the workload claim: a simulation has no TLX; a claim about a
//! condition the protocol does not have) is named in the caption, not drawn.

use std::path::Path;

use plotters::prelude::*;

use crate::sim::power::PowerRow;
use crate::sim::report::ReportError;

use super::draw::{render, Panel, Picture, PALETTE};
use super::layout::legend_place;

/// Each claim's legend and colour, by its key (a claim not listed is drawn by its key).
const CLAIMS: [(&str, &str, usize); 5] = [
    ("p1", "P1: teacher-guided > EVR", 0),
    ("order", "Order: ToM-2 > Mean > no statement", 1),
    ("tom2_vs_mean", "ToM-2 vs Mean: lower model error", 2),
    ("workload", "Workload: TLX higher with statements", 3),
    ("position", "Position: last block > first", 4),
];

/// The conventional power a study is planned for.
const TARGET: f64 = 0.8;

/// A drawn claim: its legend, colour and (teams, power, lo, hi) in teams' order.
type Series = (String, RGBColor, Vec<(f64, f64, f64, f64)>);

struct PowerFigure<'a> {
    series: Vec<Series>,
    /// The keys of the claims not drawn.
    not_applicable: Vec<&'a str>,
    title: &'a str,
    sims: usize,
}

/// Draws `power.png` and `power.svg` into `dir` from `rows`, titled `title` (the study's
/// name and the simulated teachers).
pub fn write_power(rows: &[PowerRow], title: &str, dir: &Path) -> Result<(), ReportError> {
    let mut series: Vec<Series> = Vec::new();
    let mut keys: Vec<&str> = Vec::new();
    let mut not_applicable = Vec::new();
    for r in rows {
        if !keys.contains(&r.claim.as_str()) {
            keys.push(&r.claim);
        }
    }
    for (i, key) in keys.iter().enumerate() {
        let points: Vec<(f64, f64, f64, f64)> = (rows.iter())
            .filter(|r| r.claim == *key)
            .filter_map(|r| r.power.map(|(p, lo, hi)| (r.teams as f64, p, lo, hi)))
            .collect();
        if points.is_empty() {
            not_applicable.push(*key);
            continue;
        }
        let (label, colour) = match CLAIMS.iter().find(|(k, _, _)| k == key) {
            Some((_, label, c)) => (label.to_string(), PALETTE[*c]),
            None => (key.to_string(), PALETTE[(5 + i) % PALETTE.len()]),
        };
        series.push((label, colour, points));
    }
    let sims = rows.iter().map(|r| r.sims).max().unwrap_or(0);
    let figure = PowerFigure {
        series,
        not_applicable,
        title,
        sims,
    };
    render(dir, "power", (1000, 640), &figure)
}

/// Claim `k`'s marker: a circle, a square, a triangle or a diamond, so that curves that lie
/// on each other (two claims that never pass) are both seen.
fn mark<DB: DrawingBackend>(k: usize, style: ShapeStyle) -> DynElement<'static, DB, (i32, i32)> {
    match k % 4 {
        0 => Circle::new((0, 0), 5, style).into_dyn(),
        1 => Rectangle::new([(-5, -5), (5, 5)], style).into_dyn(),
        2 => TriangleMarker::new((0, 0), 7, style).into_dyn(),
        _ => Polygon::new(vec![(0, -7), (7, 0), (0, 7), (-7, 0)], style).into_dyn(),
    }
}

impl Picture for PowerFigure<'_> {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &Panel<DB>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let teams = self
            .series
            .iter()
            .flat_map(|(_, _, p)| p.iter().map(|q| q.0));
        let (mut x0, mut x1) = (f64::MAX, f64::MIN);
        for t in teams {
            x0 = x0.min(t);
            x1 = x1.max(t);
        }
        if x0 > x1 {
            (x0, x1) = (0.0, 1.0);
        }
        let pad = ((x1 - x0) * 0.04).max(0.5);
        let caption = match self.not_applicable.is_empty() {
            true => String::new(),
            false => format!(
                "; not applicable, so not drawn: {}",
                self.not_applicable.join(", ")
            ),
        };
        let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 - 34);
        let mut chart = ChartBuilder::on(&top)
            .caption(self.title, ("sans-serif", 22).into_font())
            .margin(12)
            .x_label_area_size(42)
            .y_label_area_size(62)
            .build_cartesian_2d((x0 - pad)..(x1 + pad), -0.02..1.02)?;
        chart
            .configure_mesh()
            .x_desc("teams")
            .y_desc("power: share of simulated studies that PASS")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .label_style(("sans-serif", 15))
            .axis_desc_style(("sans-serif", 17))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for (_, colour, points) in &self.series {
            let band: Vec<(f64, f64)> = (points.iter().map(|&(t, _, _, hi)| (t, hi)))
                .chain(points.iter().rev().map(|&(t, _, lo, _)| (t, lo)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                band,
                colour.mix(0.15).filled(),
            )))?;
        }
        let grey = ShapeStyle::from(&RGBColor(120, 120, 120)).stroke_width(2);
        chart
            .draw_series(DashedLineSeries::new(
                [(x0 - pad, TARGET), (x1 + pad, TARGET)],
                8,
                5,
                grey,
            ))?
            .label("80% power")
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (8, 0)], grey)
                    + PathElement::new(vec![(14, 0), (22, 0)], grey)
            });
        let mut labels = vec!["80% power".to_string()];
        for (k, (label, colour, points)) in self.series.iter().enumerate() {
            let style = ShapeStyle::from(colour).stroke_width(3);
            let line: Vec<(f64, f64)> = points.iter().map(|&(t, p, _, _)| (t, p)).collect();
            chart.draw_series(LineSeries::new(line.clone(), style))?;
            let marker = ShapeStyle::from(colour).filled();
            chart
                .draw_series(
                    line.iter()
                        .map(|&pt| EmptyElement::at(pt) + mark(k, marker)),
                )?
                .label(label.clone())
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (22, 0)], style)
                        + mark(k, marker)
                });
            labels.push(label.clone());
        }
        let plot = chart.plotting_area();
        let (origin, size) = (plot.get_base_pixel(), plot.dim_in_pixel());
        let paths: Vec<Vec<(i32, i32)>> = (self.series.iter())
            .map(|(_, _, points)| {
                (points.iter())
                    .flat_map(|&(t, p, lo, hi)| [(t, p), (t, lo), (t, hi)])
                    .map(|pt| {
                        let (px, py) = chart.backend_coord(&pt);
                        (px - origin.0, py - origin.1)
                    })
                    .collect()
            })
            .collect();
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
        let note = format!(
            "bands: Wilson 95% intervals over {} simulated studies{caption}",
            self.sims
        );
        bottom.draw(&Text::new(
            note,
            (74, 6),
            ("sans-serif", 15).into_font().color(&RGBColor(90, 90, 90)),
        ))?;
        Ok(())
    }
}
