//! The production baseline: a velocity-buffer post-process blur as game engines and compositors
//! do it, after McGuire, Hennessy, Bukowski and Osman, "A Reconstruction Filter for Plausible
//! Motion Blur" (I3D 2012). Not the paper's method and not exact: one image at mid-exposure, a
//! screen-space velocity per pixel, and a gather along the dominant velocity of the neighbourhood
//! with depth-aware weights. It is here so the speed-against-error report can set the methods
//! users pick instead beside the paper's; written by hand because no maintained crate offers it.
//!
//! Steps: the largest velocity of each `k × k` tile (`k` the largest blur radius, so one tile's
//! neighbours hold every pixel that can reach it), the largest among each tile's 3 × 3
//! neighbours, then per pixel `S` samples along that velocity, each weighted by whether the
//! sample is in front (its own blur cone reaches the pixel) or behind (the pixel's cone reaches
//! it), and by a cylinder term for samples that blur together.

use blurlab::bands::Bands;
use blurlab::render::VelocityBuffer;
use ndarray::Array2;
use rayon::prelude::*;

/// Samples per pixel of the gather (the paper's default is 15).
pub const SAMPLES: usize = 15;

/// Depth range over which a sample counts as partly in front (scene units).
pub const SOFT_DEPTH: f64 = 0.1;

/// Below this speed (pixels) a pixel is left as it is.
const STILL: f64 = 0.5;

/// The reconstruction filter on `buffer`: the blurred R, G, B.
pub fn vector_blur(buffer: &VelocityBuffer) -> Bands {
    let (h, w) = buffer.depth.dim();
    let speed = |y: usize, x: usize| buffer.velocity[0][[y, x]].hypot(buffer.velocity[1][[y, x]]);
    let largest = (0..h)
        .flat_map(|y| (0..w).map(move |x| (y, x)))
        .map(|(y, x)| speed(y, x))
        .fold(0.0, f64::max);
    let k = (largest.ceil() as usize).max(1);
    let neighbour = neighbour_max(buffer, k);
    let rows: Vec<Vec<[f64; 3]>> = (0..h)
        .into_par_iter()
        .map(|y| {
            (0..w)
                .map(|x| gather(buffer, &neighbour[[y / k, x / k]], (x, y)))
                .collect()
        })
        .collect();
    Bands::from_fn(3, |c| Array2::from_shape_fn((h, w), |(y, x)| rows[y][x][c])).expect("three bands of one size")
}

/// Per `k × k` tile, the largest-magnitude velocity among its own and its 3 × 3 neighbours'
/// pixels.
fn neighbour_max(buffer: &VelocityBuffer, k: usize) -> Array2<[f64; 2]> {
    let (h, w) = buffer.depth.dim();
    let (th, tw) = (h.div_ceil(k), w.div_ceil(k));
    let larger = |a: [f64; 2], b: [f64; 2]| if b[0].hypot(b[1]) > a[0].hypot(a[1]) { b } else { a };
    let tile = Array2::from_shape_fn((th, tw), |(ty, tx)| {
        let mut m = [0.0; 2];
        for y in ty * k..((ty + 1) * k).min(h) {
            for x in tx * k..((tx + 1) * k).min(w) {
                m = larger(m, [buffer.velocity[0][[y, x]], buffer.velocity[1][[y, x]]]);
            }
        }
        m
    });
    Array2::from_shape_fn((th, tw), |(ty, tx)| {
        let mut m = [0.0; 2];
        for y in ty.saturating_sub(1)..(ty + 2).min(th) {
            for x in tx.saturating_sub(1)..(tx + 2).min(tw) {
                m = larger(m, tile[[y, x]]);
            }
        }
        m
    })
}

/// One pixel's gather along the neighbourhood's velocity `vn` (McGuire et al.'s algorithm 3),
/// with a fixed jitter per pixel (a hash of its position) so the result is deterministic.
fn gather(b: &VelocityBuffer, vn: &[f64; 2], (x, y): (usize, usize)) -> [f64; 3] {
    let (h, w) = b.depth.dim();
    let colour = |x: usize, y: usize| [b.rgb[0][[y, x]], b.rgb[1][[y, x]], b.rgb[2][[y, x]]];
    let len = |x: usize, y: usize| b.velocity[0][[y, x]].hypot(b.velocity[1][[y, x]]).max(STILL);
    let vn_len = vn[0].hypot(vn[1]);
    if vn_len <= STILL {
        return colour(x, y);
    }
    let (vx, zx) = (len(x, y), b.depth[[y, x]]);
    let mut weight = 1.0 / vx;
    let mut sum = colour(x, y).map(|c| c * weight);
    let jitter = ((x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663)) % 1024) as f64 / 1024.0 - 0.5;
    for i in 0..SAMPLES {
        if i == SAMPLES / 2 {
            continue; // the centre is the pixel itself
        }
        let t = -1.0 + 2.0 * (i as f64 + jitter + 1.0) / (SAMPLES as f64 + 1.0);
        let (sx, sy) = (
            (x as f64 + 0.5 + vn[0] * t).floor(),
            (y as f64 + 0.5 + vn[1] * t).floor(),
        );
        if sx < 0.0 || sy < 0.0 || sx as usize >= w || sy as usize >= h {
            continue;
        }
        let (sx, sy) = (sx as usize, sy as usize);
        let distance = (t * vn_len).abs();
        let (vy, zy) = (len(sx, sy), b.depth[[sy, sx]]);
        let front = soft_depth(zx, zy);
        let back = soft_depth(zy, zx);
        let a = front * cone(distance, vy)
            + back * cone(distance, vx)
            + 2.0 * cylinder(distance, vy) * cylinder(distance, vx);
        weight += a;
        let c = colour(sx, sy);
        for k in 0..3 {
            sum[k] += a * c[k];
        }
    }
    sum.map(|s| s / weight)
}

/// How much `a` is behind `b` (1: `b` in front by at least [`SOFT_DEPTH`]).
fn soft_depth(a: f64, b: f64) -> f64 {
    if a.is_infinite() && b.is_infinite() {
        return 0.0;
    }
    ((a - b) / SOFT_DEPTH + 1.0)
        .clamp(0.0, 1.0)
        .min(if b.is_infinite() { 0.0 } else { 1.0 })
}

/// A sample at `distance` pixels lies in the blur cone of speed `v`.
fn cone(distance: f64, v: f64) -> f64 {
    (1.0 - distance / v).clamp(0.0, 1.0)
}

/// A sample at `distance` pixels lies in the blur cylinder of speed `v` (soft edge).
fn cylinder(distance: f64, v: f64) -> f64 {
    let (lo, hi) = (0.95 * v, 1.05 * v);
    let s = ((distance - lo) / (hi - lo)).clamp(0.0, 1.0);
    1.0 - s * s * (3.0 - 2.0 * s)
}
