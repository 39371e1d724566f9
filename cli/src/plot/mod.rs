//! Charts and colour maps with plotters, text drawn from the Noto Sans font compiled into the binary (no
//! fontconfig or freetype on the machine). Bitmaps are drawn into a buffer and encoded by `io`.

use blurlab::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

mod axes;
mod field_map;
mod legend;
mod line_chart;
mod maps;
mod mtf_chart;
mod psf_map;
mod svg_text;
mod text;

pub use field_map::FieldMap;
pub use line_chart::{LineChart, Mark};
pub use maps::{Axis, ColourMap, MapScale, Ramp, MAX_MAP_SIDE};
pub use mtf_chart::MtfChart;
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

pub(crate) fn register_font() {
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

fn plot_err<E: std::fmt::Debug>(e: E) -> Error {
    Error::Unsupported(format!("plotting failed: {e:?}"))
}

/// Draws into an RGB buffer with the embedded font and encodes it as PNG (plotters' own image
/// saving would pull in a second `image` version).
pub(crate) fn render_png(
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
pub(crate) fn render_rgb(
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
