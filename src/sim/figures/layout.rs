//! Placing what a panel writes beside its curves: named ticks a part per line, and the
//! legend off the curves.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Pixels between the lines of a named tick.
pub(super) const TICK_LINE: i32 = 17;

/// Draws the named ticks `lines` (tick `k`'s name, a part per line) below the axis of a panel
/// drawn in `area`: centred on `at(k)`, the backend pixel of tick `k` on the axis (`None`
/// for a tick off the axis).
pub(super) fn named_ticks<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    lines: &[Vec<&str>],
    at: impl Fn(i32) -> Option<(i32, i32)>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let base = area.get_base_pixel();
    let style = ("sans-serif", 15)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Top));
    for (k, name) in lines.iter().enumerate() {
        let Some((px, py)) = i32::try_from(k).ok().and_then(&at) else {
            continue;
        };
        for (l, line) in name.iter().enumerate() {
            let xy = (px - base.0, py - base.1 + 8 + TICK_LINE * l as i32);
            area.draw(&Text::new(line.to_string(), xy, style.clone()))?;
        }
    }
    Ok(())
}

/// Where the legend goes: of the eight places along the plot's edges, the one whose box
/// covers the fewest points along the curves (`paths`, in pixels from the plot's top left,
/// sampled every few pixels along each segment), the panel's `preferred` place first among
/// equals. The box's size is estimated as plotters lays it out (15-pixel labels: about
/// 8 pixels a character and 19 a line, plus its 30-pixel key and 10-pixel margins, 5 pixels
/// from the plot's edges).
pub(super) fn legend_place<'a>(
    preferred: &SeriesLabelPosition,
    labels: impl Iterator<Item = &'a str>,
    paths: &[Vec<(i32, i32)>],
    (width, height): (u32, u32),
) -> SeriesLabelPosition {
    use SeriesLabelPosition::*;
    let (mut longest, mut lines) = (0, 0);
    for label in labels {
        longest = longest.max(label.chars().count() as i32);
        lines += 1;
    }
    let (w, h) = (8 * longest + 50, 19 * lines + 20);
    let (area_w, area_h) = (width as i32, height as i32);
    let corner = |place: &SeriesLabelPosition| -> (i32, i32) {
        let x = match place {
            UpperLeft | MiddleLeft | LowerLeft => 5,
            UpperMiddle | MiddleMiddle | LowerMiddle => (area_w - w) / 2,
            _ => area_w - w - 5,
        };
        let y = match place {
            UpperLeft | UpperMiddle | UpperRight => 5,
            MiddleLeft | MiddleMiddle | MiddleRight => (area_h - h) / 2,
            _ => area_h - h - 5,
        };
        (x, y)
    };
    let samples: Vec<(i32, i32)> = paths
        .iter()
        .flat_map(|path| {
            path.windows(2).flat_map(|seg| {
                let ((x0, y0), (x1, y1)) = (seg[0], seg[1]);
                let steps = ((x1 - x0).abs().max((y1 - y0).abs()) / 4).max(1);
                (0..=steps).map(move |k| (x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps))
            })
        })
        .chain(paths.iter().filter(|p| p.len() == 1).map(|p| p[0]))
        .collect();
    let hidden = |place: &SeriesLabelPosition| {
        let (x, y) = corner(place);
        samples
            .iter()
            .filter(|&&(px, py)| (x..=x + w).contains(&px) && (y..=y + h).contains(&py))
            .count()
    };
    let places = [
        UpperLeft,
        UpperRight,
        LowerLeft,
        LowerRight,
        MiddleLeft,
        MiddleRight,
        UpperMiddle,
        LowerMiddle,
    ];
    std::iter::once(preferred.clone())
        .chain(places)
        .min_by_key(hidden)
        .expect("places to choose from")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_legend_keeps_its_place_unless_a_curve_runs_under_it() {
        use SeriesLabelPosition::*;
        let size = (800, 300);
        let labels = || ["Ideal", "ToM-2-informed"].into_iter();
        // A curve along the bottom: the preferred upper left is clear.
        let low = vec![vec![(0, 290), (800, 290)]];
        assert_eq!(legend_place(&UpperLeft, labels(), &low, size), UpperLeft);
        // A curve falling from the upper left to the lower right: the legend moves to a
        // corner it does not cross.
        let falling = vec![vec![(0, 10), (800, 290)]];
        let place = legend_place(&UpperLeft, labels(), &falling, size);
        assert!(matches!(place, UpperRight | LowerLeft), "{place:?}");
        // A single point counts too.
        let dot = vec![vec![(20, 20)]];
        assert_ne!(legend_place(&UpperLeft, labels(), &dot, size), UpperLeft);
    }
}
