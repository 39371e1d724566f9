//! MTF charts with plotters, text drawn from the Noto Sans font compiled into the binary (no
//! fontconfig or freetype on the machine). Bitmaps are drawn into a buffer and encoded by `io`.

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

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

    let floor = 1e-18;
    let emax = chart
        .errors
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(1e-15f64, f64::max)
        * 10.0;
    let mut c = ChartBuilder::on(&lower)
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0f64..xmax, (floor..emax).log_scale())
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc("error")
        .y_label_formatter(&|v| format!("{v:.0e}"))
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
            .map(|&(x, y)| (x, if y.is_finite() { y.max(floor) } else { emax }))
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

impl MtfChart {
    /// Renders to PNG bytes (`width × height` pixels).
    pub fn png(&self, width: u32, height: u32) -> Result<Vec<u8>> {
        register_font();
        let mut buf = vec![0u8; (width * height * 3) as usize];
        {
            let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
            draw(root, self).map_err(plot_err)?;
        }
        let img = image::RgbImage::from_raw(width, height, buf)
            .ok_or_else(|| Error::Unsupported("image buffer size".into()))?;
        crate::io::encode_png(&img)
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
