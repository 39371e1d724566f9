//! Siemens stars: the built-in chart's bright and dark sectors, each pixel the exact share of its
//! square in a bright sector (a wedge is two half-planes, clipped exactly) except where the
//! star's circle crosses a pixel, which is sub-sampled; and ISO 12233's sinusoidal star. Their
//! MTF against direction is measured by [`crate::sfr::measure_star`].

use super::area::{clipped_area, HalfPlane};
use crate::error::{Error, Result};
use ndarray::Array2;

/// Most cycles a turn a star may have (at 720, a 4096 px star's rim is 0.06 cycles per pixel).
pub const MAX_STAR_CYCLES: usize = 720;

/// Sub-samples per side for the pixels that the star's outer circle crosses (the only pixels of
/// the chart not integrated exactly): the area error there is below one sub-sample's share
/// times the samples the arc crosses, `≈ 2·16/16² = 1/8` of a pixel's contrast at most, and
/// confined to the circle, which no measurement uses.
const CIRCLE_SUBSAMPLES: usize = 16;

/// A `size × size` sinusoidal Siemens star (ISO 12233's s-SFR target) of `cycles` cycles a turn,
/// centred, of radius `0.45·size`: `0.5 + 0.4·cos(Nθ)` inside, grey 0.5 outside (linear light).
/// Each pixel is the mean of the pattern over its square by 4 × 4-point Gauss–Legendre
/// quadrature, exact for polynomials of degree 7 in each axis: where the pattern's local
/// frequency is at most ½ cycle per pixel (radii of `N/π` px and more, all that is measured),
/// its error is below 10⁻⁶ of the amplitude. Inside that radius, and on the pixels the circle
/// crosses, the pattern is only approximate. A sinusoid has no harmonics, so its measured
/// fundamental is the MTF alone; a star of bright and dark bars also carries its square wave's
/// odd harmonics, which leak into a fit over a few pixels (THEORY §9.7).
pub fn siemens_star(size: usize, cycles: usize) -> Result<Array2<f64>> {
    if !(8..=4096).contains(&size) {
        return Err(Error::invalid("size", size, "8 to 4096 pixels"));
    }
    if !(2..=MAX_STAR_CYCLES).contains(&cycles) {
        return Err(Error::invalid(
            "cycles",
            cycles,
            format!("2 to {} cycles a turn", MAX_STAR_CYCLES),
        ));
    }
    crate::budget::check("size", size, (size as f64).powi(2) * 8.0)?;
    // Gauss–Legendre on [0, 1]: nodes ½ ± ½·{0.3399810436, 0.8611363116}, weights ½·{0.6521451549, 0.3478548451}.
    let (a, b) = (0.339_981_043_584_856_3, 0.861_136_311_594_052_6);
    let (wa, wb) = (0.652_145_154_862_546_1, 0.347_854_845_137_453_9);
    let nodes = [
        (0.5 - 0.5 * b, 0.5 * wb),
        (0.5 - 0.5 * a, 0.5 * wa),
        (0.5 + 0.5 * a, 0.5 * wa),
        (0.5 + 0.5 * b, 0.5 * wb),
    ];
    let (c, radius) = (0.5 * size as f64, 0.45 * size as f64);
    let n = cycles as f64;
    Ok(Array2::from_shape_fn((size, size), |(y, x)| {
        let mut sum = 0.0;
        for &(u, wu) in &nodes {
            for &(v, wv) in &nodes {
                let (dx, dy) = (x as f64 + u - c, c - (y as f64 + v));
                let value = if dx.hypot(dy) < radius {
                    0.5 + 0.4 * (n * dy.atan2(dx)).cos()
                } else {
                    0.5
                };
                sum += wu * wv * value;
            }
        }
        sum
    }))
}

/// For each pixel of an `h × w` picture: the share of it inside the circle of a star of `sectors`
/// sectors and the share in a bright sector (both exact where the circle does not cross the pixel).
pub(super) fn star_coverage(
    (h, w): (usize, usize),
    (cx, cy, radius): (f64, f64, f64),
    sectors: usize,
) -> Array2<(f64, f64)> {
    let sector = std::f64::consts::TAU / sectors as f64;
    Array2::from_shape_fn((h, w), |(y, x)| {
        let (x0, y0) = (x as f64, y as f64);
        let corners = [(x0, y0), (x0 + 1.0, y0), (x0, y0 + 1.0), (x0 + 1.0, y0 + 1.0)];
        let dist = |(px, py): (f64, f64)| (px - cx).hypot(py - cy);
        let far = corners.iter().map(|&c| dist(c)).fold(0.0, f64::max);
        let near = nearest_distance((x0, y0), (cx, cy));
        let bright_in = |px: f64, py: f64| {
            let a = (py - cy).atan2(px - cx).rem_euclid(std::f64::consts::TAU);
            ((a / sector) as usize).is_multiple_of(2)
        };
        if near >= radius {
            (0.0, 0.0)
        } else if far <= radius {
            // Every bright sector is the wedge between two half-planes through the centre.
            let bright: f64 = (0..sectors)
                .step_by(2)
                .map(|k| {
                    let (a0, a1) = (k as f64 * sector, (k + 1) as f64 * sector);
                    // Angles between a0 and a1: cross(d₀, r) ≥ 0 and cross(r, d₁) ≥ 0.
                    let wedge = [
                        HalfPlane::through((cx, cy), (-a0.sin(), a0.cos())),
                        HalfPlane::through((cx, cy), (a1.sin(), -a1.cos())),
                    ];
                    clipped_area((x0, y0), &wedge)
                })
                .sum();
            (1.0, bright)
        } else {
            let n = CIRCLE_SUBSAMPLES;
            let (mut inside, mut bright) = (0usize, 0usize);
            for v in 0..n {
                for u in 0..n {
                    let (px, py) = (x0 + (u as f64 + 0.5) / n as f64, y0 + (v as f64 + 0.5) / n as f64);
                    if dist((px, py)) < radius {
                        inside += 1;
                        bright += usize::from(bright_in(px, py));
                    }
                }
            }
            let total = (n * n) as f64;
            (inside as f64 / total, bright as f64 / total)
        }
    })
}

/// Distance from `c` to the nearest point of the unit square with top-left corner `corner`.
fn nearest_distance(corner: (f64, f64), c: (f64, f64)) -> f64 {
    let dx = (corner.0 - c.0).max(0.0).max(c.0 - corner.0 - 1.0);
    let dy = (corner.1 - c.1).max(0.0).max(c.1 - corner.1 - 1.0);
    dx.hypot(dy)
}
