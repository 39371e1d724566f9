//! Stage 1's point samples at a moving object's silhouette, swept along its path (THEORY §6.7).
//!
//! Stage 2 convolves a layer with the pixel-integrated PSF, which moves the layer's
//! nearest-neighbour reconstruction along the path: inside each pixel the model holds the pixel's
//! value, where the object really covers only part of it. The error that makes at output pixel
//! `p` is the time average, along `p − Δ(t)`, of `δrgb(z) − δc(z)·S(p)` (`δ` the pixel value minus
//! the truth at sub-pixel point `z`, `S` the stationary light the object hides). It lasts a small
//! share of the exposure, so the probes' few instants mostly miss it; but it is a property of the
//! instant's image alone, so it is measured once, with `m × m` rays in each silhouette pixel, and
//! swept along the path with `m` steps per pixel travelled, which costs array reads, not rays.

use super::Processed;
use crate::error::Result;
use crate::geometry::V3;
use crate::render::{Layer, Renderer};
use crate::scene::Scene;
use ndarray::Array2;

/// Sub-pixel rays per axis in a silhouette pixel.
pub(crate) const DETAIL: usize = 8;

/// Most path steps per object (a path of 512 pixels at [`DETAIL`] steps a pixel).
const MAX_STEPS: usize = 4096;

/// The model's silhouette error `model − truth` (linear RGB) at each listed `(column, row)`
/// pixel, summed over the moving objects.
pub(crate) fn silhouette_error(scene: &Scene, processed: &Processed, pixels: &[(usize, usize)]) -> Result<Vec<V3>> {
    let renderer = Renderer::new(scene);
    let shutter = scene.exposure()?;
    let instant = renderer.camera().instant();
    let (poses, frame) = (renderer.poses(instant), renderer.camera().frame(instant));
    let stationary = &processed.layers[0];
    let mut out = vec![[0.0; 3]; pixels.len()];
    for layer in &processed.layers[1..] {
        let (Some(o), None) = (layer.object, layer.mirror) else {
            continue;
        };
        let detail = Detail::measure(&renderer, layer, o);
        if detail.cells.is_empty() {
            continue;
        }
        let at = |u: f64| renderer.displacement(o, None, shutter.time_at_fraction(u), &poses[o], &frame);
        let path = path_steps(at);
        sweep(&detail, &path, stationary, pixels, &mut out);
    }
    Ok(out)
}

/// The path as the PSF has it, the reference point's displacement at shutter fraction `u`
/// (`at(u)`), at [`DETAIL`] steps per pixel travelled (stratum midpoints of the shutter's weight).
fn path_steps(at: impl Fn(f64) -> Option<[f64; 2]>) -> Vec<[f64; 2]> {
    let coarse: Vec<[f64; 2]> = (0..=64).filter_map(|k| at(k as f64 / 64.0)).collect();
    let travel: f64 = coarse
        .windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum();
    let steps = ((travel * DETAIL as f64).ceil() as usize).clamp(1, MAX_STEPS);
    (0..steps).filter_map(|s| at((s as f64 + 0.5) / steps as f64)).collect()
}

/// Adds to `out` (one entry per listed pixel) each pixel's time average, along `path`, of the
/// silhouette error `δ colour − δ coverage · S` that `detail` holds, `S` the stationary light.
fn sweep(detail: &Detail, path: &[[f64; 2]], stationary: &Layer, pixels: &[(usize, usize)], out: &mut [V3]) {
    // Only pixels whose centre minus some displacement falls in a silhouette pixel can err.
    let (lo, hi) = detail.bounds;
    let (mut d0, mut d1) = ([f64::MAX; 2], [f64::MIN; 2]);
    for d in path {
        for k in 0..2 {
            (d0[k], d1[k]) = (d0[k].min(d[k]), d1[k].max(d[k]));
        }
    }
    let reachable = |x: usize, y: usize| {
        let (cx, cy) = (x as f64 + 0.5, y as f64 + 0.5);
        cx - d1[0] < hi[0] + 1.0 && cx - d0[0] >= lo[0] && cy - d1[1] < hi[1] + 1.0 && cy - d0[1] >= lo[1]
    };
    for (&(x, y), acc) in pixels.iter().zip(out.iter_mut()) {
        if !reachable(x, y) {
            continue;
        }
        let behind = [0, 1, 2].map(|k| stationary.rgb[k][[y, x]]);
        let mut sum = [0.0; 3];
        for d in path {
            let z = [x as f64 + 0.5 - d[0], y as f64 + 0.5 - d[1]];
            if let Some((delta, coverage)) = detail.at(z, stationary.depth[[y, x]]) {
                for k in 0..3 {
                    sum[k] += delta[k] - coverage * behind[k];
                }
            }
        }
        for k in 0..3 {
            acc[k] += sum[k] / path.len().max(1) as f64;
        }
    }
}

/// One layer's silhouette pixels seen in detail: per pixel, per sub-pixel point, the layer's
/// pixel value minus the truth there (premultiplied colour, coverage).
struct Detail {
    /// Index into `cells` per frame pixel (`usize::MAX`: not a silhouette pixel).
    index: Array2<usize>,
    /// Per silhouette pixel: `DETAIL²` pairs `(δ colour, δ coverage)`, and the layer's depth.
    cells: Vec<(Vec<(V3, f64)>, f64)>,
    /// The smallest and largest column and row of the silhouette pixels.
    bounds: ([f64; 2], [f64; 2]),
}

impl Detail {
    /// Traces the silhouette pixels of `layer` (object `o`): those whose coverage differs from a
    /// neighbour's.
    fn measure(renderer: &Renderer, layer: &Layer, o: usize) -> Detail {
        let c = &layer.coverage;
        let (h, w) = c.dim();
        let mut pixels = vec![];
        for ((y, x), &v) in c.indexed_iter() {
            let differs = (y.saturating_sub(1)..(y + 2).min(h))
                .any(|yy| (x.saturating_sub(1)..(x + 2).min(w)).any(|xx| c[[yy, xx]] != v));
            if differs || (v > 0.0 && v < 1.0) {
                pixels.push((x, y));
            }
        }
        let bounds = pixels.iter().fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), &(x, y)| {
            let (x, y) = (x as f64, y as f64);
            ([lo[0].min(x), lo[1].min(y)], [hi[0].max(x), hi[1].max(y)])
        });
        let traced = renderer.object_detail(o, &pixels, DETAIL);
        let mut index = Array2::from_elem((h, w), usize::MAX);
        let cells = pixels
            .iter()
            .zip(traced)
            .enumerate()
            .map(|(n, (&(x, y), rays))| {
                index[[y, x]] = n;
                let value = [0, 1, 2].map(|k| layer.rgb[k][[y, x]]);
                let deltas = rays
                    .iter()
                    .map(|r| match r {
                        Some(rgb) => ([0, 1, 2].map(|k| value[k] - rgb[k]), c[[y, x]] - 1.0),
                        None => (value, c[[y, x]]),
                    })
                    .collect();
                (deltas, layer.depth[[y, x]])
            })
            .collect();
        Detail { index, cells, bounds }
    }

    /// `(δ colour, δ coverage)` at image point `z`, if it falls in a silhouette pixel whose layer
    /// lies in front of the stationary surface at depth `behind`.
    fn at(&self, z: [f64; 2], behind: f64) -> Option<(V3, f64)> {
        let (h, w) = self.index.dim();
        let (fx, fy) = (z[0].floor(), z[1].floor());
        if fx < 0.0 || fy < 0.0 || fx as usize >= w || fy as usize >= h {
            return None;
        }
        let n = self.index[[fy as usize, fx as usize]];
        let (deltas, depth) = self.cells.get(n)?;
        if *depth > behind && depth.is_finite() {
            return None;
        }
        let sx = (((z[0] - fx) * DETAIL as f64) as usize).min(DETAIL - 1);
        let sy = (((z[1] - fy) * DETAIL as f64) as usize).min(DETAIL - 1);
        Some(deltas[sy * DETAIL + sx])
    }
}
