//! The belief map: the learner's belief and one teacher's model of it, drawn on a plane
//! (the plane of `x*` and the learner's mean, or the beliefs' PCA plane) or, at d = 3, on
//! the sphere itself seen orthographically (the paper's Fig. 3, live). The projection
//! arithmetic is [`crate::sim::projection`]; what may be drawn is the viewer's
//! [`BeliefMap`] (in study mode a seat's own model only, no learner and no `x*`).
//!
//! Each element has its own glyph, so the map reads in monochrome: the learner's points in
//! braille (denser where it holds more weight), the model's mass where it exceeds the
//! learner's as shades `░▒▓` (darker where there is more of it), the marks `x*`, `L`
//! (learner mean) and `M` (model mean), the latest query's boundary traced with `·` and the
//! latest statement's with `+`. On the sphere, what lies on the far side is left out
//! (a mark there is shown in parentheses).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Circle, Context, Points};
use ratatui::widgets::{Paragraph, Widget};

use super::Sight;
use super::{block, fit};
use crate::sim::projection::{great_circle, Orthographic, Plane};
use crate::sim::session::{BeliefMap, Boundary, Viewer};
use crate::tui::app::{MapPlane, MapSettings, Visible};

pub struct MapPane<'a> {
    pub sight: &'a Sight<'a>,
    /// The plane and the sphere's rotation.
    pub settings: MapSettings,
    /// The projector layout's glyphs.
    pub big: bool,
    /// Draw a frame with the title (a tab draws its own).
    pub bordered: bool,
    /// Added to the title (the condition, side by side).
    pub tag: Option<&'a str>,
}

/// How points reach the screen.
enum Projector {
    Plane(Plane),
    Sphere(Orthographic),
}

impl Projector {
    /// Screen position and whether the point is on the near side.
    fn at(&self, x: &[f64]) -> (f64, f64, bool) {
        match self {
            Projector::Plane(p) => {
                let (a, b) = p.project(x);
                (a, b, true)
            }
            Projector::Sphere(o) => {
                let (a, b, depth) = o.project(x);
                (a, b, depth >= 0.0)
            }
        }
    }
}

/// The seat whose model is drawn: the viewer's own, else the seat whose round it is (the
/// last seat to teach once finished).
pub fn shown_seat(sight: &Sight, vis: &Visible) -> Option<usize> {
    vis.viewer
        .or(sight.view.current_seat())
        .or_else(|| sight.view.metrics.last().and_then(|m| m.seat))
}

/// The projection for this map and the title naming it.
fn projector(p: &MapPane, map: &BeliefMap, seat: Option<usize>) -> Option<(Projector, String)> {
    let model = seat
        .and_then(|s| map.models.get(s))
        .and_then(Option::as_ref);
    let plane = match p.settings.plane {
        MapPlane::Sphere if p.sight.view.d == 3 => {
            let o = p.settings.sphere;
            let title = format!(
                "sphere, yaw {:.0}° pitch {:.0}°",
                o.yaw.to_degrees(),
                o.pitch.to_degrees()
            );
            return Some((Projector::Sphere(o), title));
        }
        MapPlane::Sphere | MapPlane::TargetMean => match (&map.target, &map.learner) {
            (Some(t), Some(l)) => Plane::target_mean(t, &l.mean).map(|p| (p, "x*–mean plane")),
            _ => None,
        },
        MapPlane::Pca => None,
    };
    let (plane, name) = match plane {
        Some(p) => p,
        None => {
            let mut clouds: Vec<&[Vec<f64>]> = Vec::new();
            clouds.extend(map.learner.as_ref().map(|c| c.points.as_slice()));
            clouds.extend(model.map(|c| c.points.as_slice()));
            let hidden = p.settings.plane != MapPlane::Pca && map.target.is_none();
            let name = if hidden {
                "PCA plane (x* not shown here)"
            } else {
                "PCA plane"
            };
            (Plane::pca(&clouds)?, name)
        }
    };
    Some((Projector::Plane(plane), name.to_string()))
}

/// Canvas bounds for `w × h` cells that keep circles round (a cell is about twice as tall
/// as it is wide) and the unit disc in view with a margin.
fn bounds(w: u16, h: u16) -> ([f64; 2], [f64; 2]) {
    let r = 1.12;
    let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
    let (mut rx, mut ry) = (r * w / (2.0 * h), r);
    if rx < r {
        rx = r;
        ry = r * 2.0 * h / w;
    }
    ([-rx, rx], [-ry, ry])
}

/// The canvas's cells: where a world point falls, and a world point inside a cell (the
/// canvas's own label arithmetic, so a printed glyph lands in the cell it was binned in).
struct Cells {
    x: [f64; 2],
    y: [f64; 2],
    w: u16,
    h: u16,
}

impl Cells {
    fn cell(&self, x: f64, y: f64) -> Option<(u16, u16)> {
        let (sx, sy) = (self.x[1] - self.x[0], self.y[1] - self.y[0]);
        if x < self.x[0] || x > self.x[1] || y < self.y[0] || y > self.y[1] {
            return None;
        }
        let c = ((x - self.x[0]) * f64::from(self.w - 1) / sx) as u16;
        let r = ((self.y[1] - y) * f64::from(self.h - 1) / sy) as u16;
        Some((c.min(self.w - 1), r.min(self.h - 1)))
    }

    fn inside(&self, c: u16, r: u16) -> (f64, f64) {
        let (sx, sy) = (self.x[1] - self.x[0], self.y[1] - self.y[0]);
        let x = self.x[0] + (f64::from(c) + 0.25) * sx / f64::from(self.w - 1);
        let y = self.y[1] - (f64::from(r) + 0.25) * sy / f64::from(self.h - 1);
        (x.min(self.x[1]), y.max(self.y[0]))
    }

    fn index(&self, (c, r): (u16, u16)) -> usize {
        usize::from(r) * usize::from(self.w) + usize::from(c)
    }
}

fn colour(style: Style) -> Color {
    style.fg.unwrap_or(Color::Reset)
}

/// Points `(x, y)` along a boundary's trace, near side only, about one per half cell.
fn trace(projector: &Projector, a: &[f64], steps: usize) -> Vec<(f64, f64)> {
    match projector {
        Projector::Plane(p) => p.trace(a).map_or_else(Vec::new, |[e0, e1]| {
            (0..=steps)
                .map(|i| {
                    let s = i as f64 / steps as f64;
                    (e0.0 + s * (e1.0 - e0.0), e0.1 + s * (e1.1 - e0.1))
                })
                .collect()
        }),
        Projector::Sphere(o) => great_circle(a, 2 * steps)
            .iter()
            .map(|x| o.project(x))
            .filter(|q| q.2 >= 0.0)
            .map(|q| (q.0, q.1))
            .collect(),
    }
}

impl Widget for MapPane<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (p, vis) = (&self, self.sight.vis);
        let t = &p.sight.theme;
        let map = p.sight.view.map_for(Viewer::of(vis.viewer));
        let seat = shown_seat(p.sight, vis);
        let found = projector(p, &map, seat);
        let name = found
            .as_ref()
            .map_or("no beliefs to show", |f| f.1.as_str());
        let title = match self.tag {
            // A participant's map is their picture of the learner, not a projection.
            None if p.sight.audience.plain() => {
                "Your picture of what the learner believes".to_string()
            }
            Some(tag) => format!("Belief map · {tag} · {name}"),
            None => format!("Belief map · {name}"),
        };
        let (inner, top) = if self.bordered {
            let b = block(t, format!(" {title} "), false);
            let inner = b.inner(area);
            b.render(area, buf);
            (inner, 0)
        } else {
            let line = Line::styled(fit(&title, area.width as usize), t.base.title);
            buf.set_line(area.x, area.y, &line, area.width);
            (area, 1)
        };
        let Some((projector, _)) = found else {
            return;
        };
        let legend = legend(p, vis, &map, seat, inner.width as usize);
        let below = legend.len() as u16;
        if inner.width < 12 || inner.height < top + below + 3 {
            return;
        }
        let canvas_area = Rect {
            y: inner.y + top,
            height: inner.height - top - below,
            ..inner
        };
        let (x, y) = bounds(canvas_area.width, canvas_area.height);
        let cells = Cells {
            x,
            y,
            w: canvas_area.width,
            h: canvas_area.height,
        };
        draw(p, &map, seat, &projector, &cells, canvas_area, buf);
        Paragraph::new(legend).render(
            Rect {
                y: canvas_area.bottom(),
                height: below,
                ..inner
            },
            buf,
        );
    }
}

/// The key of the marks, in as many lines as the width needs (at most two); when the
/// marks' full names do not fit, their short ones (no round, no seat), so that every mark
/// drawn is named.
fn legend(
    p: &MapPane,
    vis: &Visible,
    map: &BeliefMap,
    seat: Option<usize>,
    width: usize,
) -> Vec<Line<'static>> {
    let full = legend_items(p, vis, map, seat, false);
    legend_lines(&full, width, false).unwrap_or_else(|| {
        let short = legend_items(p, vis, map, seat, true);
        legend_lines(&short, width, true).unwrap_or_default()
    })
}

/// The items in at most two lines of `width`: `None` if they do not fit, unless `cut`
/// (then those that do not are left out).
fn legend_lines(items: &[(String, Style)], width: usize, cut: bool) -> Option<Vec<Line<'static>>> {
    let mut lines: Vec<Vec<Span<'static>>> = vec![Vec::new()];
    let mut used = 0;
    for (text, style) in items {
        let n = text.chars().count() + 2;
        if used > 0 && used + n > width {
            if lines.len() == 2 {
                if cut {
                    break;
                }
                return None;
            }
            lines.push(Vec::new());
            used = 0;
        }
        used += n;
        let last = lines.last_mut().expect("one line");
        last.push(Span::styled(text.clone(), *style));
        last.push(Span::raw("  "));
    }
    Some(lines.into_iter().map(Line::from).collect())
}

/// The marks drawn, named in full or (`short`) briefly.
fn legend_items(
    p: &MapPane,
    vis: &Visible,
    map: &BeliefMap,
    seat: Option<usize>,
    short: bool,
) -> Vec<(String, Style)> {
    let t = &p.sight.theme.map;
    let own = vis.viewer.is_some();
    let plain = p.sight.audience.plain();
    let model_name = match seat {
        Some(_) if own && plain => "your picture of the learner".to_string(),
        Some(_) if own => "your model".to_string(),
        Some(s) => format!(
            "model of {}",
            p.sight.view.seats.get(s).map_or("?", |x| &x.name)
        ),
        None => "model".into(),
    };
    let mut items: Vec<(String, Style)> = Vec::new();
    if map.target.is_some() {
        items.push(("x* target".into(), t.target));
    }
    if map.learner.is_some() {
        let glyph = if p.big { "█" } else { "⣿" };
        items.push((format!("L{glyph} learner"), t.learner_mean));
    }
    if seat
        .and_then(|s| map.models.get(s))
        .is_some_and(Option::is_some)
    {
        let name = if short { "model" } else { &model_name };
        items.push((format!("M▒ {name}"), t.model_mean));
    }
    // The projector layout draws these marks too: its key names them.
    let round = |r: usize| match (short, plain) {
        (true, _) => String::new(),
        (false, true) => format!(", round {r}"),
        (false, false) => format!(" r{r}"),
    };
    if let Some(q) = map.query.as_ref() {
        let what = if plain { "· your answer" } else { "· query" };
        items.push((format!("{what}{}", round(q.round)), t.query));
    }
    if let Some(b) = statement_of(map, seat) {
        let what = if plain {
            "+ what it told you"
        } else {
            "+ statement"
        };
        items.push((format!("{what}{}", round(b.round)), t.statement));
    }
    items
}

/// The latest statement sent to the seat shown.
fn statement_of(map: &BeliefMap, seat: Option<usize>) -> Option<&Boundary> {
    seat.and_then(|s| map.statements.get(s))
        .and_then(Option::as_ref)
}

/// A boundary's trace: its points, its glyph and its style.
type Trace = (Vec<(f64, f64)>, &'static str, Style);

/// The map itself: outline, the two beliefs, the traces and the marks.
fn draw(
    p: &MapPane,
    map: &BeliefMap,
    seat: Option<usize>,
    projector: &Projector,
    cells: &Cells,
    area: Rect,
    buf: &mut Buffer,
) {
    let t = &p.sight.theme.map;
    let n = usize::from(cells.w) * usize::from(cells.h);
    let front = |pts: &[Vec<f64>]| -> Vec<(f64, f64)> {
        pts.iter()
            .map(|x| projector.at(x))
            .filter(|p| p.2)
            .map(|p| (p.0, p.1))
            .collect()
    };
    let learner = map
        .learner
        .as_ref()
        .map_or_else(Vec::new, |c| front(&c.points));
    let model_cloud = seat
        .and_then(|s| map.models.get(s))
        .and_then(Option::as_ref);
    let model = model_cloud.map_or_else(Vec::new, |c| front(&c.points));
    let count = |pts: &[(f64, f64)]| {
        let mut k = vec![0usize; n];
        for p in pts {
            if let Some(c) = cells.cell(p.0, p.1) {
                k[cells.index(c)] += 1;
            }
        }
        k
    };
    let (lk, mk) = (count(&learner), count(&model));
    // The model's mass where it exceeds the learner's, shaded by how much.
    let excess: Vec<usize> = mk
        .iter()
        .zip(&lk)
        .map(|(m, l)| m.saturating_sub(*l))
        .collect();
    let most = excess.iter().copied().max().unwrap_or(0).max(1);
    let learner_shown: Vec<(f64, f64)> = learner
        .iter()
        .copied()
        .filter(|p| {
            cells
                .cell(p.0, p.1)
                .is_none_or(|c| excess[cells.index(c)] == 0)
        })
        .collect();
    let big = p.big;
    let marks = marks(p, map, model_cloud.map(|c| c.mean.as_slice()), projector);
    let traces: Vec<Trace> = [
        map.query.as_ref().map(|q| (q, "·", t.query)),
        statement_of(map, seat).map(|b| (b, "+", t.statement)),
    ]
    .into_iter()
    .flatten()
    .map(|(b, g, s)| {
        (
            trace(projector, &b.direction, usize::from(cells.w) * 2),
            g,
            s,
        )
    })
    .collect();
    let outline = colour(t.outline);
    let learner_colour = colour(t.learner);
    let canvas = Canvas::default()
        .marker(if big {
            Marker::HalfBlock
        } else {
            Marker::Braille
        })
        .x_bounds(cells.x)
        .y_bounds(cells.y)
        .paint(|ctx: &mut Context| {
            ctx.draw(&Circle {
                x: 0.0,
                y: 0.0,
                radius: 1.0,
                color: outline,
            });
            ctx.layer();
            ctx.draw(&Points {
                coords: &learner_shown,
                color: learner_colour,
            });
            ctx.layer();
            for r in 0..cells.h {
                for c in 0..cells.w {
                    let e = excess[cells.index((c, r))];
                    if e > 0 {
                        let shade = ["░", "▒", "▓"][((3 * e).div_ceil(most)).clamp(1, 3) - 1];
                        let (x, y) = cells.inside(c, r);
                        ctx.print(x, y, Span::styled(shade, t.model));
                    }
                }
            }
            for (pts, glyph, style) in &traces {
                let mut seen = vec![false; n];
                for p in pts {
                    if let Some(cell) = cells.cell(p.0, p.1) {
                        let i = cells.index(cell);
                        if !seen[i] {
                            seen[i] = true;
                            let (x, y) = cells.inside(cell.0, cell.1);
                            ctx.print(x, y, Span::styled(*glyph, *style));
                        }
                    }
                }
            }
            for (text, at, style) in &marks {
                if let Some(cell) = cells.cell(at.0, at.1) {
                    let (x, y) = cells.inside(cell.0, cell.1);
                    ctx.print(x, y, Span::styled(text.clone(), *style));
                }
            }
        });
    canvas.render(area, buf);
}

/// The labelled marks `x*`, `L` and `M` with where they are drawn (in parentheses when on
/// the far side of the sphere). Means are drawn at their direction `x̄/|x̄|` on the sphere,
/// and at their projection on a plane.
fn marks(
    p: &MapPane,
    map: &BeliefMap,
    model_mean: Option<&[f64]>,
    projector: &Projector,
) -> Vec<(String, (f64, f64), Style)> {
    let t = &p.sight.theme.map;
    let mut out = Vec::new();
    let mut mark = |label: &str, x: &[f64], style: Style| {
        let x: Vec<f64> = match projector {
            Projector::Sphere(_) => {
                let n = x.iter().map(|v| v * v).sum::<f64>().sqrt();
                if n < 1e-12 {
                    return;
                }
                x.iter().map(|v| v / n).collect()
            }
            Projector::Plane(_) => x.to_vec(),
        };
        let (a, b, near) = projector.at(&x);
        let text = if near {
            label.to_string()
        } else {
            format!("({label})")
        };
        out.push((text, (a, b), style));
    };
    if let Some(m) = model_mean {
        mark("M", m, t.model_mean);
    }
    if let Some(l) = &map.learner {
        mark("L", &l.mean, t.learner_mean);
    }
    if let Some(x) = &map.target {
        mark("x*", x, t.target);
    }
    out
}
