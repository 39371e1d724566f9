//! A chart of tilted squares, each with its own blur: sixteen slanted edges whose SFRs are known
//! in closed form, the chart an edge finder is tested on (MTF Mapper's workflow). A pixel is
//! `bright − (bright − dark)·Π` over a square's four sides of the exact pixel mean of that
//! side's blurred half-plane (THEORY §9.1's integral, as for [`super::SlantedEdge`]). Where the other
//! three sides are farther than the blur's reach the product is that one side's mean exactly, so
//! every pixel a measurement of a side's middle uses is exact; near the corners it is not (a
//! product of means is not the mean of a product), and no measurement uses them.

use super::blur::EdgeBlur;
use crate::error::{Error, Result};
use ndarray::Array2;

/// A dark square on the chart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Square {
    /// Centre, pixels (`x`, `y`).
    pub centre: (f64, f64),
    /// Side, pixels.
    pub side: f64,
    /// Tilt, degrees (its sides are `angle_deg` from the vertical and the horizontal).
    pub angle_deg: f64,
    /// The blur across each of its sides.
    pub blur: EdgeBlur,
}

impl Square {
    /// The four sides: each a point on it and its inward unit normal.
    fn sides(&self) -> [((f64, f64), (f64, f64)); 4] {
        let t = self.angle_deg.to_radians();
        let half = self.side / 2.0;
        let (c, s) = (t.cos(), t.sin());
        // Outward normals of the tilted square: (c, s), (−s, c) and their opposites.
        [(c, s), (-s, c), (-c, -s), (s, -c)].map(|(nx, ny)| {
            let on = (self.centre.0 + half * nx, self.centre.1 + half * ny);
            (on, (-nx, -ny))
        })
    }
}

/// The built-in chart of squares for a `size × size` picture: four squares of side `0.234·size`
/// at the quadrants' centres, tilted 5°, 7°, −6° and 9°, blurred across their sides by a 3 px
/// box (uniform motion), a Gaussian of σ 1 px, acceleration from rest over 6 px and a
/// triangle of 2 px boxes; 16 edges, four SFRs.
pub fn four_squares(size: usize) -> Vec<Square> {
    let s = size as f64;
    let blurs = [
        EdgeBlur::BSpline { order: 1, width: 3.0 },
        EdgeBlur::Gaussian { sigma: 1.0 },
        EdgeBlur::Accel { length: 6.0 },
        EdgeBlur::BSpline { order: 2, width: 2.0 },
    ];
    let tilts = [5.0, 7.0, -6.0, 9.0];
    (0..4)
        .map(|k| Square {
            // Off the pixel grid, so the rows' phases do not repeat trivially.
            centre: (
                s * (0.25 + 0.5 * (k % 2) as f64) + 0.31,
                s * (0.25 + 0.5 * (k / 2) as f64) + 0.17,
            ),
            side: 0.234 * s,
            angle_deg: tilts[k],
            blur: blurs[k],
        })
        .collect()
}

/// The `w × h` chart: dark squares on a bright ground, linear light. Refused where a square's
/// sides are within 0.06° of an axis (the pixel integral divides by both normal components, and a
/// slanted-edge measurement needs a slant anyway).
pub fn squares_chart(w: usize, h: usize, squares: &[Square], dark: f64, bright: f64) -> Result<Array2<f64>> {
    crate::budget::check("size", format!("{w}×{h}"), w as f64 * h as f64 * 8.0)?;
    let mut out = Array2::from_elem((h, w), bright);
    for sq in squares {
        let slant = sq.angle_deg.rem_euclid(90.0);
        if !sq.angle_deg.is_finite() || slant.min(90.0 - slant) < 0.06 || sq.side.is_nan() || sq.side <= 0.0 {
            return Err(Error::invalid(
                "square",
                format!("angle {}°, side {}", sq.angle_deg, sq.side),
                "a square of positive side tilted at least 0.06° from the axes",
            ));
        }
        // Only the pixels within the square's circumcircle grown by the blur's reach can differ
        // from the ground.
        let r = sq.side / std::f64::consts::SQRT_2 + sq.blur.reach() + 2.0;
        let span = |c: f64, n: usize| {
            (
                (c - r).floor().max(0.0) as usize,
                ((c + r).ceil().max(0.0) as usize).min(n),
            )
        };
        let ((x0, x1), (y0, y1)) = (span(sq.centre.0, w), span(sq.centre.1, h));
        let g = |s: f64| sq.blur.esf2(s);
        let sides = sq.sides();
        for y in y0..y1 {
            for x in x0..x1 {
                let inside: f64 = sides
                    .iter()
                    .map(|&((px, py), (a, b))| {
                        let s0 = a * (x as f64 - px) + b * (y as f64 - py);
                        (g(s0 + a + b) - g(s0 + a) - g(s0 + b) + g(s0)) / (a * b)
                    })
                    .product();
                out[[y, x]] -= (bright - dark) * inside.clamp(0.0, 1.0);
            }
        }
    }
    Ok(out)
}
