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
    let (upper, lower) = root.split_vertically(h * 62 / 100);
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
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;

    // The error panel plots log₁₀ of each value on a linear axis with a tick every decade
    // (see `axes`).
    let floor = 1e-18f64;
    let top = chart
        .errors
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(1e-15f64, f64::max)
        .log10()
        .ceil()
        + 1.0;
    let y = Ticks::log(floor, 10f64.powf(top));
    let mut c = ChartBuilder::on(&lower)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..xmax, y.clone())
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc("error")
        .y_label_formatter(&|v| y.label(*v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    for s in &chart.errors {
        let col = RGBColor(s.colour.0, s.colour.1, s.colour.2);
        let style = ShapeStyle {
            color: col.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .map(|&(x, v)| (x, log_or(v, floor.log10(), top)))
            .collect();
        c.draw_series(LineSeries::new(pts, style))
            .map_err(e)?
            .label(s.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    root.present().map_err(e)?;
    Ok(())
}

/// `log₁₀ y`, with values ≤ 0 at `floor` and non-finite ones at `top`.
fn log_or(y: f64, floor: f64, top: f64) -> f64 {
    if !y.is_finite() {
        top
    } else if y > 0.0 {
        y.log10().max(floor)
    } else {
        floor
    }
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

fn draw_lines<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, chart: &LineChart) -> std::result::Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| format!("{x:?}");
    root.fill(&WHITE).map_err(e)?;
    let axis = |values: Vec<f64>, log: bool| {
        let (lo, hi) = range(values.into_iter(), log);
        if log {
            Ticks::log(lo, hi)
        } else {
            Ticks::linear(lo, hi, 8)
        }
    };
    let points = || chart.series.iter().flat_map(|s| s.points.iter());
    let x = axis(points().map(|p| p.0).collect(), chart.log_x);
    let y = axis(points().map(|p| p.1).collect(), chart.log_y);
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
    for s in &chart.series {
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
        if s.dashed && s.label.is_empty() {
            // A second series of a pair (e.g. an interval's lower edge): no legend entry of its own.
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, style)))
                .map_err(e)?;
        } else if s.dashed {
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 4, style)))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, style));
        } else {
            c.draw_series(LineSeries::new(pts.clone(), style)).map_err(e)?;
            c.draw_series(pts.iter().map(|&p| Circle::new(p, 2, style)))
                .map_err(e)?
                .label(s.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
        }
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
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
