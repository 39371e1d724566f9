//! Pictures whose SFR is known exactly: straight edges blurred by a closed-form line spread
//! function ([`EdgeBlur`]), each pixel the exact integral of the blurred edge over its square
//! (no point sampling, so the truth is the blur's transfer times the pixel aperture along the
//! normal, [`EdgeBlur::truth`]); and the built-in test chart, area-sampled so that its slanted
//! edge and its star are measurable (THEORY §9.5).

mod area;
mod blur;
mod squares;
mod star;

pub(crate) use area::clipped_area;
pub use area::HalfPlane;
pub use blur::EdgeBlur;
pub use squares::{four_squares, squares_chart, Square};
use star::star_coverage;
pub use star::{siemens_star, MAX_STAR_CYCLES};

use crate::error::{Error, Result};
use crate::io::{Encoding, Picture};
use ndarray::Array2;

/// A straight edge through a picture, dark on the side its normal points away from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlantedEdge {
    /// Angle of the edge from the vertical, degrees (positive: the edge's top leans right).
    pub angle_deg: f64,
    /// A point the edge passes through, pixels (`x`, `y`).
    pub through: (f64, f64),
    /// The blur across the edge.
    pub blur: EdgeBlur,
    /// Value left of the edge (linear light).
    pub dark: f64,
    /// Value right of the edge.
    pub bright: f64,
}

impl SlantedEdge {
    /// An edge through `(w/2 + 0.137, h/2)` of a `w × h` picture (off the pixel grid, so the
    /// rows' phases do not repeat trivially), from 0 to 1.
    pub fn centred(w: usize, h: usize, angle_deg: f64, blur: EdgeBlur) -> SlantedEdge {
        SlantedEdge {
            angle_deg,
            through: (w as f64 / 2.0 + 0.137, h as f64 / 2.0),
            blur,
            dark: 0.0,
            bright: 1.0,
        }
    }

    /// The `w × h` picture: pixel `(i, j)` is `dark + (bright − dark)·[G(s₀+a+b) − G(s₀+a) −
    /// G(s₀+b) + G(s₀)]/(ab)`, with `s = a(x − x₀) + b(y − y₀)` the signed distance from the
    /// edge, `s₀` at the pixel's top-left corner and `G` the blurred step's second
    /// antiderivative: the exact mean of the blurred edge over the pixel's square.
    ///
    /// An edge within 0.06° of an axis is refused (`ab` vanishes there, and a slanted-edge
    /// measurement needs a slant anyway).
    pub fn picture(&self, w: usize, h: usize) -> Result<Array2<f64>> {
        let t = self.angle_deg.to_radians();
        let (a, b) = (t.cos(), -t.sin());
        if !self.angle_deg.is_finite() || a.abs() < 1e-3 || b.abs() < 1e-3 {
            return Err(Error::invalid(
                "angle",
                self.angle_deg,
                "an edge at least 0.06° away from both axes",
            ));
        }
        crate::budget::check("size", format!("{w}×{h}"), w as f64 * h as f64 * 8.0)?;
        let (x0, y0) = self.through;
        let g = |s: f64| self.blur.esf2(s);
        let contrast = self.bright - self.dark;
        Ok(Array2::from_shape_fn((h, w), |(j, i)| {
            let s0 = a * (i as f64 - x0) + b * (j as f64 - y0);
            let mean = (g(s0 + a + b) - g(s0 + a) - g(s0 + b) + g(s0)) / (a * b);
            self.dark + contrast * mean
        }))
    }
}

/// Sectors of the chart's Siemens star (18 bright spokes, 18 dark), 10° each.
pub const STAR_SECTORS: usize = 36;

/// The slanted edge's angle in the chart, degrees from the vertical.
pub const CHART_EDGE_DEG: f64 = 5.0;

/// The built-in test chart in linear light, `size × size`: a 36-sector Siemens star (every
/// orientation and frequency) in the top-left quadrant, a slanted edge 5° from the vertical in
/// the top-right and a coloured checkerboard over the bottom half. Every pixel is the exact
/// mean of the chart over its square (the edge and the star's sectors are half-planes, clipped
/// exactly; the squares are rectangles), except where the star's outer circle crosses a pixel,
/// which is averaged over 16 × 16 sub-samples.
pub fn test_chart(size: usize, encoding: Encoding) -> Result<Picture> {
    let side = size.max(16);
    // Three bands and the star's coverage (two values a pixel over a quarter).
    crate::budget::check("size", side, (side as f64).powi(2) * 8.0 * 3.5)?;
    let s = side as f64;
    let star = star_coverage(
        (side / 2 + 1, side / 2 + 1),
        (0.25 * s, 0.25 * s, 0.23 * s),
        STAR_SECTORS,
    );
    let edge = edge_coverage(side);
    let colours = [[0.7, 0.1, 0.05], [0.05, 0.5, 0.1], [0.1, 0.15, 0.7]];
    let band = |c: usize| {
        Array2::from_shape_fn((side, side), |(y, x)| {
            let (fx, fy) = ((x as f64 + 0.5) / s, (y as f64 + 0.5) / s);
            if fx < 0.5 && fy < 0.5 {
                // A sector's bright share of the pixel, over the grey surround.
                let (inside, bright) = star[[y, x]];
                0.18 * (1.0 - inside) + 0.02 * (inside - bright) + 0.9 * bright
            } else if fx >= 0.5 && fy < 0.5 {
                let bright = edge[[y, x]];
                0.8 * (1.0 - bright) + 0.05 * bright
            } else {
                checker_pixel(x, y, s, |i, j| {
                    ((i + j) % 2 == 0).then(|| colours[(i / 2 + j / 2) % 3][c])
                })
            }
        })
    };
    Ok(Picture {
        bands: crate::bands::Bands::from_fn(3, band)?,
        alpha: None,
        encoding,
    })
}

/// For each pixel of the chart: its share right of the slanted edge through the top-right
/// quadrant's centre, exact.
fn edge_coverage(side: usize) -> Array2<f64> {
    let s = side as f64;
    let t = CHART_EDGE_DEG.to_radians();
    let through = (0.75 * s, 0.25 * s);
    // The edge's normal is (cos t, sin t): its top leans right, and the side the normal points
    // to (the chart's dark 0.05) is on its right.
    let right = HalfPlane::through(through, (t.cos(), t.sin()));
    Array2::from_shape_fn((side, side), |(y, x)| clipped_area((x as f64, y as f64), &[right]))
}

/// A pixel of a checkerboard of 16 squares across a side of `s` pixels: the exact mean of
/// `colour(i, j)` (background 0.03 where `None`) over the pixel's square.
fn checker_pixel(x: usize, y: usize, s: f64, colour: impl Fn(usize, usize) -> Option<f64>) -> f64 {
    let cell = s / 16.0;
    let (x0, y0) = (x as f64, y as f64);
    let span = |lo: f64| ((lo / cell).floor() as usize)..=(((lo + 1.0) / cell).ceil() as usize);
    let mut sum = 0.0;
    for j in span(y0) {
        for i in span(x0) {
            let ox = ((i + 1) as f64 * cell).min(x0 + 1.0) - (i as f64 * cell).max(x0);
            let oy = ((j + 1) as f64 * cell).min(y0 + 1.0) - (j as f64 * cell).max(y0);
            if ox > 0.0 && oy > 0.0 {
                sum += ox * oy * colour(i, j).unwrap_or(0.03);
            }
        }
    }
    sum
}
