//! Where a chart's legend goes: the corner of the plotting area that hides the fewest of its
//! points, as matplotlib's `loc="best"`.

use plotters::coord::CoordTranslate;
use plotters::prelude::*;

/// Draws the chart's legend (its series' labels) at the [`best_corner`] for `points`, data
/// coordinates of what the chart drew, and `labels`, the longest entries it may hold.
pub(super) fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate<From = (f64, f64)>>(
    c: &mut ChartContext<'a, DB, CT>,
    points: &[(f64, f64)],
    labels: &[&str],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let base = c.plotting_area().get_base_pixel();
    let pixels: Vec<(i32, i32)> = points
        .iter()
        .map(|p| {
            let (x, y) = c.as_coord_spec().translate(p);
            (x - base.0, y - base.1)
        })
        .collect();
    let corner = best_corner(&pixels, c.plotting_area().dim_in_pixel(), labels);
    c.configure_series_labels()
        .position(corner)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(|e| format!("{e:?}"))
}

/// `points` with eight more along each segment between neighbours, so that a line's legend
/// placement sees the line and not only its vertices.
pub(super) fn dense(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = points.to_vec();
    for w in points.windows(2) {
        for k in 1..9 {
            let t = k as f64 / 9.0;
            out.push((w[0].0 + t * (w[1].0 - w[0].0), w[0].1 + t * (w[1].1 - w[0].1)));
        }
    }
    out
}

/// The place in the plotting area (`area`, pixels) for a legend of `labels` that covers the
/// fewest of `points` (pixels relative to the area): matplotlib's `loc="best"`. The legend's
/// box is estimated as plotters lays it out (7 px a character at 13 px, a 20 px sample, 20 px
/// a row, 5 px from the edges).
pub(super) fn best_corner(points: &[(i32, i32)], area: (u32, u32), labels: &[&str]) -> SeriesLabelPosition {
    use SeriesLabelPosition::*;
    let w = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as i32 * 7 + 45;
    let h = labels.len() as i32 * 20 + 10;
    let (aw, ah) = (area.0 as i32, area.1 as i32);
    let candidates = [
        (UpperRight, aw - w - 5, 5),
        (UpperLeft, 5, 5),
        (LowerRight, aw - w - 5, ah - h - 5),
        (LowerLeft, 5, ah - h - 5),
        (UpperMiddle, (aw - w) / 2, 5),
        (LowerMiddle, (aw - w) / 2, ah - h - 5),
        (MiddleRight, aw - w - 5, (ah - h) / 2),
        (MiddleLeft, 5, (ah - h) / 2),
    ];
    let covered = |x: i32, y: i32| {
        points
            .iter()
            .filter(|p| p.0 >= x - 4 && p.0 <= x + w + 4 && p.1 >= y - 4 && p.1 <= y + h + 4)
            .count()
    };
    candidates
        .into_iter()
        .enumerate()
        .min_by_key(|(i, (_, x, y))| (covered(*x, *y), *i))
        .map_or(UpperRight, |(_, (p, _, _))| p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The legend goes where it hides the fewest points: data crowding the upper right sends it
    /// to the upper left, and data everywhere but the lower left sends it there.
    #[test]
    fn the_legend_avoids_the_data() {
        let area = (600u32, 400u32);
        let upper_right: Vec<(i32, i32)> = (400..600)
            .step_by(5)
            .flat_map(|x| (0..150).step_by(5).map(move |y| (x, y)))
            .collect();
        assert_eq!(
            best_corner(&upper_right, area, &["a label"]),
            SeriesLabelPosition::UpperLeft
        );
        let all_but_lower_left: Vec<(i32, i32)> = (0..600)
            .flat_map(|x| (0..400).map(move |y| (x, y)))
            .filter(|&(x, y)| !(x < 200 && y > 300))
            .step_by(7)
            .collect();
        assert_eq!(
            best_corner(&all_but_lower_left, area, &["a label"]),
            SeriesLabelPosition::LowerLeft
        );
    }
}
