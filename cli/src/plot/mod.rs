//! Charts and colour maps with plotters, text drawn from the Noto Sans font compiled into the binary (no
//! fontconfig or freetype on the machine). Bitmaps are drawn into a buffer and encoded by `io`.

use blurlab::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

mod axes;
mod field_map;
mod maps;
mod psf_map;
mod text;

use axes::Ticks;

pub use field_map::FieldMap;
pub use maps::{Axis, ColourMap, MapScale, Ramp, MAX_MAP_SIDE};
pub use psf_map::heatmap_png;

/// A number for a caption, as briefly as four significant digits allow (`1`, `0.0125`,
/// `3.142e-5`), rather than `1.000e0`.
pub fn number(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        let s = format!("{:.*}", (3 - v.abs().log10().floor() as i64).clamp(0, 6) as usize, v);
        if s.contains('.') {
            return s.trim_end_matches('0').trim_end_matches('.').to_string();
        }
        return s;
    }
    format!("{v:.3e}")
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The bytes are valid TrueType (a build-time constant); failure would be a packaging bug.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, notosans::REGULAR_TTF);
    });
}

/// One curve of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// `(x, y)` points.
    pub points: Vec<(f64, f64)>,
    /// RGB colour.
    pub colour: (u8, u8, u8),
    /// Dashed (drawn as points) instead of a solid line.
    pub dashed: bool,
}

/// An MTF chart: the upper panel shows the curves on a linear scale, the lower panel the
/// log-scale `errors` (e.g. |numeric − grid| and its bound).
#[derive(Debug, Clone)]
pub struct MtfChart {
    /// Title naming the case.
    pub title: String,
    /// Label of the x axis.
    pub x_label: String,
    /// Upper-panel curves.
    pub curves: Vec<Series>,
    /// Lower-panel curves (log scale; values ≤ 0 are drawn at the floor).
    pub errors: Vec<Series>,
}

fn plot_err<E: std::fmt::Debug>(e: E) -> Error {
    Error::Unsupported(format!("plotting failed: {e:?}"))
}

/// Draws into an RGB buffer with the embedded font and encodes it as PNG (plotters' own image
/// saving would pull in a second `image` version).
fn render_png(
    width: u32,
    height: u32,
    draw: impl FnOnce(DrawingArea<text::Glyphs<BitMapBackend<'_>>, Shift>) -> std::result::Result<(), String>,
) -> Result<Vec<u8>> {
    let buf = render_rgb(width, height, draw)?;
    let img =
        image::RgbImage::from_raw(width, height, buf).ok_or_else(|| Error::Unsupported("image buffer size".into()))?;
    blurlab::io::encode_png(&img)
}

/// Draws into an RGB buffer (`width × height × 3` bytes, rows top to bottom), text by
/// [`text::Glyphs`].
fn render_rgb(
    width: u32,
    height: u32,
    draw: impl FnOnce(DrawingArea<text::Glyphs<BitMapBackend<'_>>, Shift>) -> std::result::Result<(), String>,
) -> Result<Vec<u8>> {
    register_font();
    let mut buf = vec![0u8; (width * height * 3) as usize];
    {
        let backend = text::Glyphs::new(BitMapBackend::with_buffer(&mut buf, (width, height)))
            .ok_or_else(|| Error::Unsupported("the embedded font does not parse".into()))?;
        draw(backend.into_drawing_area()).map_err(plot_err)?;
    }
    Ok(buf)
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, chart: &MtfChart) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    root.fill(&WHITE).map_err(e)?;
    let (_, h) = root.dim_in_pixel();
    // The error panel only where there are errors to draw (a model with no closed form has
    // none: its panel had been an empty frame with an empty legend).
    let errors: Vec<&Series> = chart
        .errors
        .iter()
        .filter(|s| s.points.iter().any(|p| p.1 > 0.0))
        .collect();
    let (upper, lower) = if errors.is_empty() {
        (root.clone(), None)
    } else {
        let (u, l) = root.split_vertically(h * 62 / 100);
        (u, Some(l))
    };
    let xmax = chart
        .curves
        .iter()
        .chain(&chart.errors)
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .fold(0.0f64, f64::max)
        .max(1e-9);
    let ymax = chart
        .curves
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .fold(1.0f64, f64::max)
        * 1.05;
    let mut c = ChartBuilder::on(&upper)
        .caption(&chart.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..xmax, 0f64..ymax)
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc("MTF |H|")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    for s in &chart.curves {
        let col = RGBColor(s.colour.0, s.colour.1, s.colour.2);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: false,
            stroke_width: if s.dashed { 1 } else { 2 },
        };
        if s.dashed {
            c.draw_series(s.points.iter().map(|&(x, y)| Circle::new((x, y), 2, style)))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 3, style));
        } else {
            c.draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
    }
    let all: Vec<(f64, f64)> = chart.curves.iter().flat_map(|s| dense(&s.points)).collect();
    let base = c.plotting_area().get_base_pixel();
    let pixels: Vec<(i32, i32)> = all
        .iter()
        .map(|p| {
            let (x, y) = c.backend_coord(p);
            (x - base.0, y - base.1)
        })
        .collect();
    let labels: Vec<&str> = chart.curves.iter().map(|s| s.label.as_str()).collect();
    let corner = best_corner(&pixels, c.plotting_area().dim_in_pixel(), &labels);
    c.configure_series_labels()
        .position(corner)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    if let Some(lower) = lower {
        draw_errors(&lower, &errors, xmax, &chart.x_label)?;
    }
    root.present().map_err(e)?;
    Ok(())
}

/// The error panel: `log₁₀` of each value on a linear axis spanning the data's decades, with a
/// tick every decade (see `axes`); an exact zero has no logarithm and is left out (the curve
/// breaks there), as the axis title says.
fn draw_errors<DB: DrawingBackend>(
    lower: &DrawingArea<DB, Shift>,
    errors: &[&Series],
    xmax: f64,
    x_label: &str,
) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    let zeros = errors.iter().any(|s| s.points.iter().any(|p| p.1 == 0.0));
    let y = error_axis(errors);
    let hi = y.range.end;
    let mut c = ChartBuilder::on(lower)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..xmax, y.clone())
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(x_label)
        .y_desc(if zeros {
            "error (exact zeros not drawn)"
        } else {
            "error"
        })
        .y_label_formatter(&|v| y.label(*v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let mut drawn = vec![];
    for s in errors {
        let col = RGBColor(s.colour.0, s.colour.1, s.colour.2);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        // Runs of positive values, each its own line; non-finite values sit at the top.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![vec![]];
        for &(x, v) in &s.points {
            match log_or(v, hi) {
                Some(ly) => runs.last_mut().expect("one run").push((x, ly)),
                None => runs.push(vec![]),
            }
        }
        let mut first = true;
        for run in runs.into_iter().filter(|r| !r.is_empty()) {
            drawn.extend(dense(&run));
            let series = c.draw_series(LineSeries::new(run, style)).map_err(e)?;
            if std::mem::take(&mut first) {
                series
                    .label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
    }
    let base = c.plotting_area().get_base_pixel();
    let pixels: Vec<(i32, i32)> = drawn
        .iter()
        .map(|p| {
            let (x, y) = c.backend_coord(p);
            (x - base.0, y - base.1)
        })
        .collect();
    let labels: Vec<&str> = errors.iter().map(|s| s.label.as_str()).collect();
    let corner = best_corner(&pixels, c.plotting_area().dim_in_pixel(), &labels);
    c.configure_series_labels()
        .position(corner)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    Ok(())
}

/// The error panel's axis: whole decades from the one below the smallest positive value to the
/// one above the largest (at least one decade), in `log₁₀` units.
fn error_axis(errors: &[&Series]) -> Ticks {
    let positive = || {
        errors
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(|v| v.is_finite() && *v > 0.0)
    };
    let lo = positive().fold(f64::INFINITY, f64::min).log10().floor();
    let hi = positive().fold(0.0f64, f64::max).log10().ceil().max(lo + 1.0);
    Ticks::log(10f64.powf(lo), 10f64.powf(hi))
}

/// `log₁₀ y` for a positive value, `top` for a non-finite one, `None` for zero or below.
fn log_or(y: f64, top: f64) -> Option<f64> {
    if !y.is_finite() {
        Some(top)
    } else if y > 0.0 {
        Some(y.log10())
    } else {
        None
    }
}

/// `points` with eight more along each segment between neighbours, so that a line's legend
/// placement sees the line and not only its vertices.
fn dense(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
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
fn best_corner(points: &[(i32, i32)], area: (u32, u32), labels: &[&str]) -> SeriesLabelPosition {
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

impl MtfChart {
    /// Renders to PNG bytes (`width × height` pixels).
    pub fn png(&self, width: u32, height: u32) -> Result<Vec<u8>> {
        render_png(width, height, |root| draw(root, self))
    }

    /// Renders to an SVG document.
    pub fn svg(&self, width: u32, height: u32) -> Result<String> {
        register_font();
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, (width, height)).into_drawing_area();
            draw(root, self).map_err(plot_err)?;
        }
        Ok(s)
    }
}

/// A general chart of several series, optionally on log axes, drawn as lines or points.
#[derive(Debug, Clone)]
pub struct LineChart {
    /// Title.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Series (`dashed` ones are drawn as points only).
    pub series: Vec<Series>,
    /// Log-scale x.
    pub log_x: bool,
    /// Log-scale y.
    pub log_y: bool,
    /// Vertical marks across the plot (Nyquist, MTF50), each labelled at its top.
    pub marks: Vec<Mark>,
}

/// A vertical line across a chart at `x`, labelled.
#[derive(Debug, Clone)]
pub struct Mark {
    /// Where, in data units.
    pub x: f64,
    /// What it marks.
    pub label: String,
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (if log { 1e-3 } else { 0.0 }, 1.0);
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = (hi - lo).abs().max(1e-12) * 0.05;
        (lo - pad, hi + pad)
    }
}

/// A line chart's two axes: each spans its data with a margin (5 % of the span on a linear
/// axis, a factor 1.5 on a log one).
fn line_axes(chart: &LineChart) -> (Ticks, Ticks) {
    let axis = |values: Vec<f64>, log: bool| {
        let (lo, hi) = range(values.into_iter(), log);
        if log {
            Ticks::log(lo, hi)
        } else {
            Ticks::linear(lo, hi, 8)
        }
    };
    let points = || chart.series.iter().flat_map(|s| s.points.iter());
    (
        axis(points().map(|p| p.0).collect(), chart.log_x),
        axis(points().map(|p| p.1).collect(), chart.log_y),
    )
}

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, chart: &LineChart) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    root.fill(&WHITE).map_err(e)?;
    let (x, y) = line_axes(chart);
    let mut c = ChartBuilder::on(&root)
        .caption(&chart.title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(x.clone(), y.clone())
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .x_label_formatter(&|v| x.label(*v))
        .y_label_formatter(&|v| y.label(*v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    let grey = ShapeStyle {
        color: RGBColor(120, 120, 120).to_rgba(),
        filled: false,
        stroke_width: 1,
    };
    for m in &chart.marks {
        let Some(mx) = x.place(m.x).filter(|v| x.range.contains(v)) else {
            continue;
        };
        c.draw_series(DashedLineSeries::new(
            [(mx, y.range.start), (mx, y.range.end)],
            6,
            4,
            grey,
        ))
        .map_err(e)?;
        let (px, py) = c.backend_coord(&(mx, y.range.end));
        root.draw(&Text::new(m.label.as_str(), (px + 4, py + 4), ("sans-serif", 12)))
            .map_err(e)?;
    }
    // Drawn last to first, so that the first series (the measured one) lies on top; a line of
    // many points has no markers, which would hide the curves beneath it.
    let mut drawn = vec![];
    for s in chart.series.iter().rev() {
        let col = RGBColor(s.colour.0, s.colour.1, s.colour.2);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: s.dashed,
            stroke_width: 2,
        };
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter_map(|p| Some((x.place(p.0)?, y.place(p.1)?)))
            .collect();
        drawn.extend(dense(&pts));
        let many = pts.len() > 40;
        let radius = if many { 2 } else { 4 };
        if s.dashed && s.label.is_empty() {
            // A second series of a pair (e.g. an interval's lower edge): no legend entry of its own.
            c.draw_series(pts.iter().map(|&p| Circle::new(p, radius, style)))
                .map_err(e)?;
        } else if s.dashed {
            c.draw_series(pts.iter().map(|&p| Circle::new(p, radius, style)))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
        } else {
            let line = c.draw_series(LineSeries::new(pts.clone(), style)).map_err(e)?;
            if many {
                line.label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            } else {
                c.draw_series(pts.iter().map(|&p| Circle::new(p, 2, style)))
                    .map_err(e)?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
        }
    }
    let base = c.plotting_area().get_base_pixel();
    let pixels: Vec<(i32, i32)> = drawn
        .iter()
        .map(|p| {
            let (px, py) = c.backend_coord(p);
            (px - base.0, py - base.1)
        })
        .collect();
    let labels: Vec<&str> = chart
        .series
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    let corner = best_corner(&pixels, c.plotting_area().dim_in_pixel(), &labels);
    c.configure_series_labels()
        .position(corner)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

impl LineChart {
    /// Renders to PNG bytes.
    pub fn png(&self, width: u32, height: u32) -> Result<Vec<u8>> {
        render_png(width, height, |root| draw_lines(root, self))
    }

    /// Renders to an SVG document.
    pub fn svg(&self, width: u32, height: u32) -> Result<String> {
        register_font();
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, (width, height)).into_drawing_area();
            draw_lines(root, self).map_err(plot_err)?;
        }
        Ok(s)
    }
}

/// A distinct colour per index (tableau 10).
pub fn palette(i: usize) -> (u8, u8, u8) {
    const P: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    P[i % P.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(points: Vec<(f64, f64)>) -> Series {
        Series {
            label: "s".into(),
            points,
            colour: (0, 0, 0),
            dashed: false,
        }
    }

    /// Each chart kind's axes span its data: every point inside, and no more than the stated
    /// margin beyond the data on either side (an error axis had run from 1e-18 to 1 around data
    /// between 1e-6 and 1e-1).
    #[test]
    fn every_chart_kind_s_axes_span_its_data() {
        // The error panel: whole decades around the data, exact zeros left out.
        let errors = series(vec![(0.0, 0.0), (0.1, 3e-6), (0.2, 0.04), (0.3, 0.0)]);
        let axis = error_axis(&[&errors]);
        assert_eq!((axis.range.start, axis.range.end), (-6.0, -1.0));
        // Line charts, linear and log: inside, and within the margin.
        for (log, points) in [
            (false, vec![(0.0, -0.2), (1.0, 1.3), (0.4, 0.5)]),
            (true, vec![(1e-3, 2e-9), (10.0, 4e-2), (0.5, 1e-5)]),
        ] {
            let chart = LineChart {
                title: "t".into(),
                x_label: "x".into(),
                y_label: "y".into(),
                series: vec![series(points.clone())],
                log_x: log,
                log_y: log,
                marks: vec![],
            };
            let (x, y) = line_axes(&chart);
            let xs: Vec<f64> = points.iter().map(|p| p.0).collect();
            let ys: Vec<f64> = points.iter().map(|p| p.1).collect();
            for (axis, values) in [(&x, xs), (&y, ys)] {
                let placed: Vec<f64> = values.iter().filter_map(|v| axis.place(*v)).collect();
                let (lo, hi) = placed
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(*v), a.1.max(*v)));
                let margin = if log {
                    1.5f64.log10() + 1e-9
                } else {
                    0.05 * (hi - lo) + 1e-9
                };
                assert!(
                    axis.range.start <= lo && axis.range.end >= hi,
                    "{axis:?} against {lo}…{hi}"
                );
                assert!(
                    lo - axis.range.start <= margin && axis.range.end - hi <= margin,
                    "{axis:?} against {lo}…{hi}"
                );
            }
        }
    }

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

    /// The error panel draws its curves inside the panel: a constant error of 1e-15 in pure red
    /// must colour pixels of the lower panel's plotting area, not its top edge only.
    #[test]
    fn error_curves_land_inside_the_lower_panel() {
        let flat = |v: f64| (0..50).map(|i| (i as f64 / 100.0, v)).collect::<Vec<_>>();
        let chart = MtfChart {
            title: "t".into(),
            x_label: "u".into(),
            curves: vec![Series {
                label: "c".into(),
                points: flat(0.5),
                colour: (0, 0, 255),
                dashed: false,
            }],
            errors: vec![Series {
                label: "e".into(),
                points: flat(1e-15),
                colour: (255, 0, 0),
                dashed: false,
            }],
        };
        let (w, h) = (400u32, 400u32);
        let img = image::load_from_memory(&chart.png(w, h).unwrap()).unwrap().to_rgb8();
        // The lower panel spans rows 62 %…100 %; its axis runs 1e-18…1e-14, so 1e-15 sits about
        // three quarters of the way up, well inside.
        let red_rows: Vec<u32> = (h * 62 / 100..h)
            // The left 40 %: the legend, with its own red sample line, sits at the right.
            .filter(|&y| (0..w * 2 / 5).any(|x| img.get_pixel(x, y).0 == [255, 0, 0]))
            .collect();
        let (top, bottom) = (h * 62 / 100 + 20, h - 40);
        assert!(red_rows.iter().any(|&y| y > top && y < bottom), "red rows {red_rows:?}");
    }
}
