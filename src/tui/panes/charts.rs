//! Learner alignment over rounds, and each teacher model's error (EMD) over rounds with the
//! current seat drawn in braille and bold, the others dotted.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Rect};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Paragraph, Widget};

use super::{block, signed, Sight};

pub struct AlignmentChart<'a>(pub &'a Sight<'a>);
/// Drawn from the viewer's [`Visible`](crate::tui::app::Visible): only the seats the viewer may see.
pub struct EmdChart<'a> {
    pub sight: &'a Sight<'a>,
}

fn x_axis<'a>(sight: &Sight) -> Axis<'a> {
    let n = sight.view.rounds as f64;
    Axis::default()
        .bounds([0.0, n])
        .labels(vec![
            Line::from("0"),
            Line::from(format!("{}", sight.view.rounds)),
        ])
        .style(sight.theme.chart.axis)
}

impl Widget for AlignmentChart<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let sight = self.0;
        let t = &sight.theme;
        let data: Vec<(f64, f64)> = sight
            .view
            .metrics
            .iter()
            .map(|m| (m.round as f64, m.alignment))
            .collect();
        let last = data.last().map_or(0.0, |p| p.1);
        let title = if sight.audience.plain() {
            format!(
                " How close the learner is to your goal  {} ",
                signed(last, 3)
            )
        } else {
            format!(" Learner alignment x̄·x*  {} ", signed(last, 3))
        };
        if area.height < 5 {
            Paragraph::new(title)
                .block(block(t, "", false))
                .render(area, buf);
            return;
        }
        let chart = Chart::new(vec![Dataset::default()
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(t.chart.alignment)
            .data(&data)])
        .block(block(t, title, false))
        .x_axis(x_axis(sight))
        .y_axis(
            Axis::default()
                .bounds([-1.0, 1.0])
                .labels(vec![Line::from("-1"), Line::from("0"), Line::from("1")])
                .style(t.chart.axis),
        )
        .hidden_legend_constraints((Constraint::Length(0), Constraint::Length(0)));
        chart.render(area, buf);
    }
}

impl Widget for EmdChart<'_> {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let (sight, vis) = (self.sight, self.sight.vis);
        let t = &sight.theme;
        let v = &sight.view;
        let current = v.current_seat();
        let series: Vec<(usize, Vec<(f64, f64)>)> = (0..v.seats.len())
            .filter(|s| vis.may_see(*s))
            .map(|s| {
                let pts = vis
                    .metrics
                    .iter()
                    .filter_map(|m| {
                        m.model_emd
                            .get(s)
                            .copied()
                            .flatten()
                            .map(|e| (m.round as f64, e))
                    })
                    .collect();
                (s, pts)
            })
            .collect();
        // The floor is the learner's own reduction noise: drawn only where it is shown.
        let floor: Vec<(f64, f64)> = (v.metrics.iter())
            .filter(|_| vis.reveal.learner_state)
            .map(|m| (m.round as f64, m.floor))
            .collect();
        if !sight.any_modelled() {
            let note = format!(
                "No teacher models in '{}': the learner picks the queries.",
                v.condition
            );
            Paragraph::new(note)
                .style(t.base.dim)
                .wrap(ratatui::widgets::Wrap { trim: true })
                .block(block(t, " Teacher-model error (EMD) ", false))
                .render(area, buf);
            return;
        }
        let max = series
            .iter()
            .flat_map(|(_, p)| p.iter().map(|q| q.1))
            .chain(floor.iter().map(|q| q.1))
            .fold(0.0_f64, f64::max)
            .max(0.05);
        // The viewer's own error (in demo mode, the seat whose round it is), as now.
        let cur = vis
            .viewer
            .or(current)
            .and_then(|s| {
                let e = vis.model_emd.get(s).copied().flatten()?;
                Some(format!("  {} {e:.3}", v.seats[s].name))
            })
            .unwrap_or_default();
        let title = if sight.audience.plain() {
            let own = vis
                .viewer
                .and_then(|s| vis.model_emd.get(s).copied().flatten());
            own.map_or(" How far off you are ".into(), |e| {
                format!(" How far off you are: {e:.3} ")
            })
        } else {
            format!(" Model error (EMD){cur} ")
        };
        if area.height < 5 {
            Paragraph::new(title)
                .block(block(t, "", false))
                .render(area, buf);
            return;
        }
        let mut sets = vec![Dataset::default()
            .marker(Marker::Dot)
            .graph_type(GraphType::Scatter)
            .style(t.chart.floor)
            .data(&floor)];
        // The current seat last, so it draws on top.
        let mut order: Vec<&(usize, Vec<(f64, f64)>)> = series.iter().collect();
        order.sort_by_key(|(s, _)| current == Some(*s));
        for (s, pts) in order {
            let is_current = current == Some(*s);
            sets.push(
                Dataset::default()
                    .marker(if is_current {
                        Marker::Braille
                    } else {
                        Marker::Dot
                    })
                    .graph_type(GraphType::Line)
                    .style(if is_current {
                        t.seat(*s).patch(t.chart.current)
                    } else {
                        t.seat(*s)
                    })
                    .data(pts),
            );
        }
        Chart::new(sets)
            .block(block(t, title, false))
            .x_axis(x_axis(sight))
            .y_axis(
                Axis::default()
                    .bounds([0.0, max])
                    .labels(vec![Line::from("0"), Line::from(format!("{max:.2}"))])
                    .style(t.chart.axis),
            )
            .hidden_legend_constraints((Constraint::Length(0), Constraint::Length(0)))
            .render(area, buf);
    }
}
