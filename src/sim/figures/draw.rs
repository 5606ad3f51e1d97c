//! Drawing a [`Figure`] with plotters, as PNG and SVG: the panels, their axes, curves,
//! bands, legends and the gap panel's log–log axes.

use std::path::Path;
use std::sync::Once;

use plotters::coord::combinators::WithKeyPoints;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::sim::condition::Condition;
use crate::sim::gain::GapPoint;
use crate::sim::report::ReportError;

use super::layout::{legend_place, named_ticks, TICK_LINE};

/// Okabe & Ito (2008), colour-blind-safe.
pub const PALETTE: [RGBColor; 7] = [
    RGBColor(0, 114, 178),   // blue
    RGBColor(213, 94, 0),    // vermillion
    RGBColor(0, 158, 115),   // bluish green
    RGBColor(204, 121, 167), // reddish purple
    RGBColor(230, 159, 0),   // orange
    RGBColor(86, 180, 233),  // sky blue
    RGBColor(0, 0, 0),       // black
];

pub(in crate::sim) fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is valid; if registration failed, text drawing would report it.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
        let _ = plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold());
    });
}

/// A curve: mean ± std against rounds (or any x).
#[derive(Debug, Clone)]
pub struct Curve {
    pub label: String,
    pub color: RGBColor,
    pub dashed: bool,
    /// (x, mean, std)
    pub points: Vec<(f64, f64, f64)>,
}

pub(super) fn condition_color(c: Condition) -> RGBColor {
    match c {
        Condition::Evr => PALETTE[6],
        Condition::Ideal => PALETTE[0],
        Condition::Uninformed => PALETTE[1],
        Condition::Mean => PALETTE[4],
        Condition::Tom2 => PALETTE[2],
        // The other rules are drawn only beside EVR and Ideal (the gap figure).
        Condition::InfoGain => PALETTE[1],
        Condition::VolumeRemoval => PALETTE[2],
        Condition::Thompson => PALETTE[3],
        Condition::Disagreement => PALETTE[4],
        Condition::Random => PALETTE[5],
    }
}

pub(super) fn condition_label(c: Condition) -> &'static str {
    match c {
        Condition::Evr => "EVR (learner-guided)",
        Condition::Ideal => "Ideal",
        Condition::Uninformed => "Uninformed",
        Condition::Mean => "Mean-informed",
        Condition::Tom2 => "ToM-2-informed",
        Condition::InfoGain => "Information gain",
        Condition::VolumeRemoval => "Volume removal",
        Condition::Thompson => "Thompson sampling",
        Condition::Disagreement => "Disagreement",
        Condition::Random => "Random queries",
    }
}

pub(super) type Panel<'a, DB> = DrawingArea<DB, Shift>;

/// What [`render`] draws: a [`Figure`] of panels, or another picture of the same style.
pub(super) trait Picture {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &Panel<DB>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>>;
}

impl Picture for Figure {
    fn draw_on<DB: DrawingBackend>(
        &self,
        root: &Panel<DB>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        self.draw(root)
    }
}

/// Ticks at whole rounds: every 1, 2, 5, 10, 20, … rounds, at most about ten of them.
fn integer_ticks(x0: i32, x1: i32) -> Vec<i32> {
    let span = (x1 - x0).max(1);
    let step = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000]
        .into_iter()
        .find(|s| span / s <= 10)
        .unwrap_or(span);
    (x0..=x1).filter(|t| t % step == 0).collect()
}

/// Log-axis ticks: the values of `preferred` inside `[lo, hi]`, or the ends if none are.
fn log_ticks(lo: f64, hi: f64, preferred: &[f64]) -> Vec<f64> {
    let inside: Vec<f64> = preferred
        .iter()
        .copied()
        .filter(|v| *v >= lo * 0.999 && *v <= hi * 1.001)
        .collect();
    if inside.len() >= 2 {
        inside
    } else {
        vec![lo, hi]
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &Panel<DB>,
    p: &PanelSpec,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (title, x_label, y_label) = (p.title.as_str(), p.x_label.as_str(), p.y_label.as_str());
    let (curves, floor) = (p.curves.as_slice(), p.floor.as_ref());
    let all = curves.iter().chain(floor).flat_map(|c| c.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, m, s) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(m - s);
        y1 = y1.max(m + s);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = ((y1 - y0) * 0.05).max(1e-3);
    let (y0, y1) = (y0.min(0.0) - pad, y1 + pad);
    // Rounds are whole numbers: an integer axis has integer ticks only.
    let (x0, x1) = (x0.floor() as i32, x1.ceil() as i32);
    let x1 = if x1 > x0 { x1 } else { x0 + 1 };
    // Named ticks are drawn below the axis a part per line (`β = 5` / `τ = 0.1` / `skip 0.3`),
    // so that long names stay narrow enough not to run into each other.
    let name_lines: Vec<Vec<&str>> = p.x_names.iter().map(|n| n.split(", ").collect()).collect();
    let extra_lines = name_lines.iter().map(Vec::len).max().unwrap_or(1).max(1) - 1;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22).into_font())
        .margin(12)
        // Room for the last named tick to be centred on its position.
        .margin_right(if p.x_names.is_empty() { 12 } else { 70 })
        .x_label_area_size(42 + TICK_LINE * extra_lines as i32)
        .y_label_area_size(62)
        .build_cartesian_2d((x0..x1).with_key_points(integer_ticks(x0, x1)), y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_label_formatter(&|x| {
            if p.x_names.is_empty() {
                format!("{x}")
            } else {
                String::new()
            }
        })
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    named_ticks(area, &name_lines, |x| {
        (x0..=x1)
            .contains(&x)
            .then(|| chart.backend_coord(&(x, y0)))
    })?;
    for c in curves {
        let band: Vec<(i32, f64)> = c
            .points
            .iter()
            .map(|&(x, m, s)| (x.round() as i32, m + s))
            .chain(
                c.points
                    .iter()
                    .rev()
                    .map(|&(x, m, s)| (x.round() as i32, m - s)),
            )
            .collect();
        chart.draw_series(std::iter::once(Polygon::new(
            band,
            c.color.mix(0.15).filled(),
        )))?;
    }
    for c in curves.iter().chain(floor) {
        let style = ShapeStyle::from(&c.color).stroke_width(if c.dashed { 2 } else { 3 });
        let pts = c.points.iter().map(|&(x, m, _)| (x.round() as i32, m));
        let legend_style = style;
        let anno = if c.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 8, 5, style))?
        } else {
            chart.draw_series(LineSeries::new(pts, style))?
        };
        // Two segments, apart for a dashed curve and touching for a solid one.
        let gap = if c.dashed { (8, 14) } else { (11, 11) };
        anno.label(c.label.clone()).legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (gap.0, 0)], legend_style)
                + PathElement::new(vec![(gap.1, 0), (22, 0)], legend_style)
        });
    }
    // The legend where it hides the least of the curves.
    let plot = chart.plotting_area();
    let (origin, size) = (plot.get_base_pixel(), plot.dim_in_pixel());
    let paths: Vec<Vec<(i32, i32)>> = curves
        .iter()
        .chain(floor)
        .map(|c| {
            c.points
                .iter()
                .map(|&(x, m, _)| {
                    let (px, py) = chart.backend_coord(&(x.round() as i32, m));
                    (px - origin.0, py - origin.1)
                })
                .collect()
        })
        .collect();
    let labels = curves.iter().chain(floor).map(|c| c.label.as_str());
    let place = legend_place(&p.legend, labels, &paths, size);
    chart
        .configure_series_labels()
        .position(place)
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()?;
    Ok(())
}

/// Draws into a PNG and an SVG of the same picture.
pub(super) fn render(
    dir: &Path,
    stem: &str,
    size: (u32, u32),
    figure: &impl Picture,
) -> Result<(), ReportError> {
    register_fonts();
    let png = dir.join(format!("{stem}.png"));
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| ReportError::draw(&png, e))?;
        figure
            .draw_on(&root)
            .map_err(|e| ReportError::draw(&png, e))?;
        root.present().map_err(|e| ReportError::draw(&png, e))?;
    }
    let svg = dir.join(format!("{stem}.svg"));
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| ReportError::draw(&svg, e))?;
        figure
            .draw_on(&root)
            .map_err(|e| ReportError::draw(&svg, e))?;
        root.present().map_err(|e| ReportError::draw(&svg, e))?;
    }
    Ok(())
}

/// A figure's content, independent of the backend.
pub(super) struct Figure {
    pub(super) panels: Vec<PanelSpec>,
}

pub(super) struct PanelSpec {
    /// Where the legend goes if nothing is in the way: away from where the curves end
    /// (otherwise where it hides the least of them, [`legend_place`]).
    pub(super) legend: SeriesLabelPosition,
    pub(super) title: String,
    pub(super) x_label: String,
    pub(super) y_label: String,
    pub(super) curves: Vec<Curve>,
    pub(super) floor: Option<Curve>,
    /// A log–log panel of the gain ratio against `d` instead of curves: each rule's
    /// series.
    pub(super) gap: Option<Vec<(Condition, Vec<GapPoint>)>>,
    /// Names of the whole-number x positions (empty: the numbers themselves).
    pub(super) x_names: Vec<String>,
}

impl Figure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &Panel<DB>,
    ) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
        let areas = root.split_evenly((self.panels.len(), 1));
        for (area, p) in areas.iter().zip(&self.panels) {
            match &p.gap {
                Some(points) => draw_gap_panel(area, p, points)?,
                None => draw_panel(area, p)?,
            }
        }
        Ok(())
    }
}

/// A rule's name in the gap panel.
pub(super) fn gap_name(c: Condition) -> &'static str {
    match c {
        Condition::Evr => "EVR",
        c => condition_label(c),
    }
}

/// A rule's colour in the gap panel (EVR blue; the √d reference is vermillion).
pub(super) fn gap_color(c: Condition) -> RGBColor {
    let k = Condition::EVERY
        .into_iter()
        .filter(|c| !c.teacher_guided())
        .position(|r| r == c)
        .unwrap_or(0);
    PALETTE[[0, 2, 3, 4, 5, 6][k % 6]]
}

/// Each rule's gain ratio against `d` on log axes labelled in `d` and in the ratio, with
/// the 95% intervals of `claims.md` as error bars and a √d reference through the first
/// rule's first point.
fn draw_gap_panel<DB: DrawingBackend>(
    area: &Panel<DB>,
    p: &PanelSpec,
    series: &[(Condition, Vec<GapPoint>)],
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let series: Vec<(Condition, Vec<GapPoint>)> = series
        .iter()
        .map(|(c, points)| {
            let valid = points
                .iter()
                .copied()
                .filter(|q| q.ratio.is_finite() && q.ratio > 0.0)
                .collect();
            (*c, valid)
        })
        .collect();
    let first: &[GapPoint] = series.first().map_or(&[], |s| s.1.as_slice());
    let points: Vec<GapPoint> = series.iter().flat_map(|s| s.1.iter().copied()).collect();
    let reference: Vec<(f64, f64)> = first.first().map_or(Vec::new(), |p0| {
        first
            .iter()
            .map(|q| (q.d as f64, p0.ratio * (q.d as f64 / p0.d as f64).sqrt()))
            .collect()
    });
    let interval =
        |q: &GapPoint| (q.lo.is_finite() && q.hi.is_finite() && q.lo > 0.0).then_some((q.lo, q.hi));
    let xs = points.iter().map(|q| q.d as f64);
    let (mut x0, mut x1) = (f64::MAX, f64::MIN);
    for x in xs {
        x0 = x0.min(x);
        x1 = x1.max(x);
    }
    let ys = points
        .iter()
        .flat_map(|q| {
            let (lo, hi) = interval(q).unwrap_or((q.ratio, q.ratio));
            [lo, hi, q.ratio]
        })
        .chain(reference.iter().map(|r| r.1));
    let (mut y0, mut y1) = (f64::MAX, f64::MIN);
    for y in ys {
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 >= x1 {
        (x0, x1) = (x0.min(10.0) * 0.9, x0.max(10.0) * 1.1);
    }
    if y0 >= y1 || !y0.is_finite() {
        (y0, y1) = (1.0, 10.0);
    }
    let (x0, x1) = (x0 / 1.15, x1 * 1.15);
    let (y0, y1) = (y0 / 1.2, y1 * 1.2);
    let dims: Vec<f64> = {
        let mut v = vec![10.0, 20.0, 40.0, 80.0, 160.0];
        v.extend(points.iter().map(|q| q.d as f64));
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let ratios = [
        0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0,
    ];
    let mut chart = ChartBuilder::on(area)
        .caption(p.title.as_str(), ("sans-serif", 22).into_font())
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(62)
        .build_cartesian_2d(
            (x0..x1)
                .log_scale()
                .with_key_points(log_ticks(x0, x1, &dims)),
            (y0..y1)
                .log_scale()
                .with_key_points(log_ticks(y0, y1, &ratios)),
        )?;
    chart
        .configure_mesh()
        .x_desc(p.x_label.as_str())
        .y_desc(p.y_label.as_str())
        .x_label_formatter(&|x| format!("{x:.0}"))
        .y_label_formatter(&|y| format!("{y}"))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    // Several rules at one d are set slightly apart so their error bars stay readable.
    let k = series.len() as f64;
    for (i, (c, points)) in series.iter().enumerate() {
        let dodge = if k > 1.0 {
            1.03f64.powf(i as f64 - (k - 1.0) / 2.0)
        } else {
            1.0
        };
        draw_gap_series(&mut chart, *c, points, dodge)?;
    }
    let dashed = ShapeStyle::from(&PALETTE[1]).stroke_width(2);
    chart
        .draw_series(DashedLineSeries::new(reference, 8, 5, dashed))?
        .label("√d reference (slope ½)")
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (8, 0)], dashed)
                + PathElement::new(vec![(14, 0), (22, 0)], dashed)
        });
    chart
        .configure_series_labels()
        .position(p.legend.clone())
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .draw()?;
    Ok(())
}

type LogLog = Cartesian2d<WithKeyPoints<LogCoord<f64>>, WithKeyPoints<LogCoord<f64>>>;

/// One rule's ratios: a line through the points, circles, and the intervals as error bars
/// with caps a few per cent of `d` wide.
fn draw_gap_series<DB: DrawingBackend>(
    chart: &mut ChartContext<DB, LogLog>,
    c: Condition,
    points: &[GapPoint],
    dodge: f64,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let color = gap_color(c);
    let x = |q: &GapPoint| q.d as f64 * dodge;
    let measured = ShapeStyle::from(&color).stroke_width(3);
    chart
        .draw_series(LineSeries::new(
            points.iter().map(|q| (x(q), q.ratio)),
            measured,
        ))?
        .label(format!("Ideal / {} first-round gain, 95% CI", gap_name(c)))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], measured));
    let bar = color.stroke_width(2);
    for q in points {
        if !(q.lo.is_finite() && q.hi.is_finite() && q.lo > 0.0) {
            continue;
        }
        let (d, lo, hi) = (x(q), q.lo, q.hi);
        let cap = if dodge == 1.0 { 1.04 } else { 1.012 };
        for path in [
            vec![(d, lo), (d, hi)],
            vec![(d / cap, lo), (d * cap, lo)],
            vec![(d / cap, hi), (d * cap, hi)],
        ] {
            chart.draw_series(std::iter::once(PathElement::new(path, bar)))?;
        }
    }
    chart.draw_series(
        points
            .iter()
            .map(|q| Circle::new((x(q), q.ratio), 4, color.filled())),
    )?;
    Ok(())
}
