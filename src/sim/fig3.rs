//! The paper's Fig. 3 (§4.2, "When the two coincide"), drawn from a real run: mean vs.
//! ToM-2 statements under anisotropic model error at d = 3.
//!
//! A ToM-2 session at d = 3 is played with simulated teachers. At every turn's start where
//! the learner sends a statement, the incoming teacher's model *before* the statement (stale:
//! it has not seen the other teachers' rounds) is conditioned on each of the two statements
//! the learner could send — the mean statement `a = x̄/|x̄|` (eq. 5) and the ToM-2 statement
//! the session sent (eq. 6) — and each conditioned model's error `EMD(model | a ‖ learner)`
//! is measured with one fixed reduction. The scene is the first turn where the mean
//! statement's error exceeds the ToM-2 statement's by the most. The figure shows the sphere
//! seen orthographically from between the two beliefs' means: the learner's belief, the
//! stale model, `x*`, and each statement's plane `a·x = 0` (a disc through the centre, its
//! near rim solid and far rim dashed), with the two errors in the caption.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::core::belief::{Belief, Constraint};
use crate::core::reduction::{model_error, EmdPoints};
use crate::core::statement::{mean_statement, UnderstandingStatement};
use crate::core::transport::{TransportSolver, DECISION_TOLERANCE};

use super::figures::{register_fonts, PALETTE};
use super::projection::{great_circle, Orthographic};
use super::report::ReportError;
use super::session::Cloud;
use super::session::{Event, MetricScope, Response, Session, SessionConfig, SessionError};
use super::Condition;

/// The run behind the figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Fig3Settings {
    pub seed: u64,
    pub particles: usize,
    pub rounds: usize,
    /// The reduction the two model errors are measured with (the reported metric's).
    pub emd_points: EmdPoints,
}

impl Default for Fig3Settings {
    fn default() -> Self {
        Fig3Settings {
            seed: 0,
            particles: 1500,
            rounds: 24,
            emd_points: EmdPoints::Reduced(500),
        }
    }
}

/// The systematic-reduction offset of the two errors (fixed, so they can be recomputed).
pub const FIG3_OFFSET: f64 = 0.5;

/// The moment the figure shows.
#[derive(Debug, Clone)]
pub struct Scene {
    pub settings: Fig3Settings,
    /// The round whose turn started with the statement, and the incoming teacher (from 0).
    pub round: usize,
    pub seat: usize,
    pub seat_name: String,
    pub target: Vec<f64>,
    pub learner: Belief,
    /// The teacher's model before the statement.
    pub model: Belief,
    pub mean: UnderstandingStatement,
    pub tom2: UnderstandingStatement,
    /// `EMD(model ‖ learner)` before any statement, after the mean statement and after the
    /// ToM-2 statement.
    pub error_before: f64,
    pub error_mean: f64,
    pub error_tom2: f64,
}

/// The model error of `model` conditioned on `a·x ≥ 0`, against `learner` (the reduction
/// of [`Fig3Settings::emd_points`] at offset [`FIG3_OFFSET`]).
pub fn error_after(
    model: &Belief,
    learner: &Belief,
    a: &nalgebra::DVector<f64>,
    points: EmdPoints,
    solver: &mut TransportSolver,
) -> Result<f64, SessionError> {
    let mut conditioned = model.clone();
    conditioned.absorb(&Constraint::hard(a.clone())?)?;
    Ok(model_error(
        &conditioned,
        learner,
        points,
        FIG3_OFFSET,
        solver,
    )?)
}

/// Plays the run and finds the scene (see the module docs); `None` if no turn had both
/// statements to compare.
pub fn scene(settings: &Fig3Settings) -> Result<Option<Scene>, SessionError> {
    let config = SessionConfig {
        d: 3,
        particles: settings.particles,
        rounds: settings.rounds,
        seed: settings.seed,
        emd_points: settings.emd_points,
        metric_scope: MetricScope::ActiveSeat,
        ..SessionConfig::paper(Condition::Tom2)
    };
    let mut session = Session::new(config)?;
    let mut solver = TransportSolver::new();
    let mut best: Option<(f64, Scene)> = None;
    while !session.is_finished() {
        let before = session.clone();
        let answering = session.current_seat();
        let events = session.submit(Response::Simulated)?;
        for e in &events {
            let Event::StatementSent {
                round,
                seat,
                statement,
                ..
            } = e
            else {
                continue;
            };
            // The stale model is the one before this submit, unless the seat also answered.
            if answering == Some(*seat) {
                continue;
            }
            let Some(model) = before.seats()[*seat].model.clone() else {
                continue;
            };
            let learner = session.learner();
            let Some(mean) = mean_statement(learner, session.config().statement.max_learner_cut)
            else {
                continue;
            };
            let points = settings.emd_points;
            let error_before = model_error(&model, learner, points, FIG3_OFFSET, &mut solver)?;
            let error_mean = error_after(&model, learner, &mean.direction, points, &mut solver)?;
            let error_tom2 =
                error_after(&model, learner, &statement.direction, points, &mut solver)?;
            let gap = error_mean - error_tom2;
            // A later scene replaces the best only with a gap larger by more than the
            // decision tolerance of the EMDs it is the difference of (a near-tie keeps the
            // earlier scene, whatever the solver's last bits).
            let margin = DECISION_TOLERANCE * error_mean.max(error_tom2);
            if best.as_ref().is_none_or(|(g, _)| gap > *g + margin) {
                best = Some((
                    gap,
                    Scene {
                        settings: settings.clone(),
                        round: *round,
                        seat: *seat,
                        seat_name: session.seats()[*seat].spec.name.clone(),
                        target: session.target().iter().copied().collect(),
                        learner: learner.clone(),
                        model,
                        mean,
                        tom2: statement.clone(),
                        error_before,
                        error_mean,
                        error_tom2,
                    },
                ));
            }
        }
    }
    Ok(best.map(|(_, s)| s))
}

/// The figure's caption, with both statements' model errors.
pub fn caption(s: &Scene) -> [String; 3] {
    let points = match s.settings.emd_points {
        EmdPoints::Full => "full beliefs".to_string(),
        EmdPoints::Reduced(n) => format!("{n} points"),
    };
    [
        format!(
            "Mean vs. ToM-2 statement, d = 3, N = {}, seed {}: round {}, teacher {}'s stale model.",
            s.settings.particles, s.settings.seed, s.round, s.seat_name
        ),
        format!(
            "Model error (EMD, {points}): {:.3} before any statement;",
            s.error_before
        ),
        format!(
            "after the mean statement {:.3}; after the ToM-2 statement {:.3}.",
            s.error_mean, s.error_tom2
        ),
    ]
}

/// Plays the run, writes `dir/fig3.png` and `dir/fig3.svg`, and returns the scene drawn.
pub fn write(dir: &Path, settings: &Fig3Settings) -> Result<Scene, ReportError> {
    let scene = scene(settings)
        .map_err(|e| ReportError::format(dir, format!("the fig3 run failed: {e}")))?
        .ok_or_else(|| {
            ReportError::format(
                dir,
                "no turn of the fig3 run had both a mean and a ToM-2 statement (try more --rounds)",
            )
        })?;
    std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
    register_fonts();
    let size = (900, 980);
    let png = dir.join("fig3.png");
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw(&root, &scene).map_err(|e| ReportError::draw(&png, e))?;
        root.present().map_err(|e| ReportError::draw(&png, e))?;
    }
    let svg = dir.join("fig3.svg");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root, &scene).map_err(|e| ReportError::draw(&svg, e))?;
        root.present().map_err(|e| ReportError::draw(&svg, e))?;
    }
    Ok(scene)
}

/// The colours of the paper's caption: learner teal, model red, mean plane blue, ToM-2 plane
/// orange (Okabe–Ito).
const LEARNER: RGBColor = PALETTE[2];
const MODEL: RGBColor = PALETTE[1];
const MEAN: RGBColor = PALETTE[0];
const TOM2: RGBColor = PALETTE[4];

fn unit(v: &[f64]) -> Vec<f64> {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
    v.iter().map(|x| x / n).collect()
}

fn cross(a: &[f64], b: &[f64]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Where the sphere is seen from: mostly along the line where the two statements' planes
/// meet (so both planes are seen obliquely, neither face-on), turned toward the two
/// beliefs' means (so both are on the near side). `l` and `m` are the means' directions.
fn viewpoint(s: &Scene, l: &[f64], m: &[f64]) -> Vec<f64> {
    let toward: Vec<f64> = unit(&(0..3).map(|i| l[i] + m[i]).collect::<Vec<_>>());
    let c = unit(&cross(
        s.mean.direction.as_slice(),
        s.tom2.direction.as_slice(),
    ));
    let sign = if c.iter().zip(&toward).map(|(a, b)| a * b).sum::<f64>() < 0.0 {
        -1.0
    } else {
        1.0
    };
    let w: Vec<f64> = (0..3).map(|i| 1.2 * sign * c[i] + toward[i]).collect();
    if w.iter().map(|x| x * x).sum::<f64>() < 1e-6 {
        s.target.clone()
    } else {
        w
    }
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    s: &Scene,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(860);
    // Seen from between the two beliefs' mean directions, a little above and aside.
    let l = unit(s.learner.mean().as_slice());
    let m = unit(s.model.mean().as_slice());
    let view = Orthographic::facing(&viewpoint(s, &l, &m));
    // A square plotting area keeps the sphere round.
    let (pw, ph) = top.dim_in_pixel();
    let (pw, ph) = (f64::from(pw) - 40.0, f64::from(ph) - 80.0);
    let (rx, ry) = (1.15 * (pw / ph).max(1.0), 1.15 * (ph / pw).max(1.0));
    let mut chart = ChartBuilder::on(&top)
        .caption(
            "Mean vs. ToM-2 understanding statements (d = 3)",
            ("sans-serif", 24).into_font(),
        )
        .margin(20)
        .build_cartesian_2d(-rx..rx, -ry..ry)?;
    let at = |x: &[f64]| {
        let (a, b, depth) = view.project(x);
        ((a, b), depth >= 0.0)
    };
    // The sphere's disc and rim.
    let rim: Vec<(f64, f64)> = (0..=180)
        .map(|i| (std::f64::consts::TAU * i as f64 / 180.0).sin_cos())
        .map(|(s, c)| (c, s))
        .collect();
    chart.draw_series(std::iter::once(Polygon::new(
        rim.clone(),
        RGBColor(245, 245, 245).filled(),
    )))?;
    chart.draw_series(std::iter::once(PathElement::new(
        rim,
        RGBColor(120, 120, 120).stroke_width(2),
    )))?;
    // The two beliefs: the far side faint, the near side strong.
    for (belief, colour) in [(&s.model, MODEL), (&s.learner, LEARNER)] {
        let cloud = Cloud::of(belief);
        let (near, far): (Vec<_>, Vec<_>) = cloud.points.iter().map(|x| at(x)).partition(|p| p.1);
        chart.draw_series(
            far.iter()
                .map(|(p, _)| Circle::new(*p, 3, colour.mix(0.15).filled())),
        )?;
        chart.draw_series(
            near.iter()
                .map(|(p, _)| Circle::new(*p, 3, colour.mix(0.6).filled())),
        )?;
    }
    // Each statement's plane a·x = 0: a translucent disc, its near rim solid, far rim dashed.
    for (st, colour) in [(&s.mean, MEAN), (&s.tom2, TOM2)] {
        let circle: Vec<((f64, f64), bool)> = great_circle(st.direction.as_slice(), 240)
            .iter()
            .map(|x| at(x))
            .collect();
        chart.draw_series(std::iter::once(Polygon::new(
            circle.iter().map(|p| p.0).collect::<Vec<_>>(),
            colour.mix(0.12).filled(),
        )))?;
        for k in 0..circle.len() {
            let (a, b) = (circle[k], circle[(k + 1) % circle.len()]);
            let near = a.1 && b.1;
            if near || k % 4 < 2 {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![a.0, b.0],
                    colour.stroke_width(if near { 3 } else { 1 }),
                )))?;
            }
        }
        // The normal a, from the centre: the side the statement keeps.
        let tip = at(&st.direction.iter().map(|x| 0.35 * x).collect::<Vec<_>>()).0;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), tip],
            colour.stroke_width(3),
        )))?;
    }
    // x* and the two means' directions, labelled (in parentheses on the far side).
    let font = ("sans-serif", 20).into_font();
    for (label, x, colour, offset) in [
        ("x*", s.target.clone(), BLACK, (-36, 4)),
        ("learner mean", l.clone(), LEARNER, (9, -24)),
        ("model mean", m.clone(), MODEL, (9, -24)),
    ] {
        let (p, near) = at(&x);
        let text = if near {
            label.to_string()
        } else {
            format!("({label})")
        };
        chart.draw_series(std::iter::once(
            EmptyElement::at(p)
                + Circle::new((0, 0), 6, colour.filled())
                + Text::new(text, offset, font.clone().color(&colour)),
        ))?;
    }
    // The key.
    let key = [
        ("learner belief", LEARNER),
        ("teacher's stale model", MODEL),
        ("mean statement's plane", MEAN),
        ("ToM-2 statement's plane", TOM2),
    ];
    for (i, (label, colour)) in key.iter().enumerate() {
        let y = 70 + 26 * i as i32;
        top.draw(&Rectangle::new(
            [(30, y), (52, y + 16)],
            colour.mix(0.7).filled(),
        ))?;
        top.draw(&Text::new(
            label.to_string(),
            (60, y - 1),
            ("sans-serif", 18).into_font(),
        ))?;
    }
    for (i, line) in caption(s).iter().enumerate() {
        bottom.draw(&Text::new(
            line.clone(),
            (24, 12 + 30 * i as i32),
            ("sans-serif", 19).into_font(),
        ))?;
    }
    Ok(())
}
