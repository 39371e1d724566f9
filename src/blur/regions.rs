//! Which rectangles of a layer are blurred with which image path and circle of confusion: one
//! job for an object that moves as a whole, square regions for a space-variant object or for the
//! stationary layer under a moving camera (parallax), and depth slices of those regions under a
//! thin lens (THEORY §6.2).

use super::settings::{LayerReport, Settings};
use crate::convolve::Rect;
use crate::error::Result;
use crate::render::{Layer, Projector};
use crate::scene::{Lens, Scene};

/// Depth standing for "at infinity" (background pixels), scene units.
pub(crate) const FAR: f64 = 1e9;

/// Narrowest circle-of-confusion bin the stationary layer is split into, pixels.
pub(crate) const COC_STEP: f64 = 0.25;

/// One convolution of a layer: a rectangle (optionally only the pixels of `mask` in it, row-major
/// over the rectangle), the image path its content follows, and its circle of confusion.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Job {
    /// The rectangle of the layer, frame coordinates.
    pub rect: Rect,
    /// Image path `(t, x, y)` of the rectangle's content.
    pub path: Vec<[f64; 3]>,
    /// Circle-of-confusion radius, pixels.
    pub coc: f64,
    /// The rectangle's pixels this job takes (all when `None`).
    pub mask: Option<Vec<bool>>,
    /// Depth slice (signed circle-of-confusion bin) for layered depth of field.
    pub slice: Option<i64>,
    /// How much later than the scene's shutter this job's window opens (a travelling curtain's
    /// band, [`super::bands`]; 0 without one).
    pub delay: f64,
    /// The output lines this job keeps (a curtain's band; all when `None`).
    pub lines: Option<Lines>,
}

/// The output lines a band keeps: rows (`vertical`) or columns `[lo, hi)` of the image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Lines {
    /// First line kept.
    pub lo: usize,
    /// One past the last line kept.
    pub hi: usize,
    /// Rows (true) or columns.
    pub vertical: bool,
}

/// Radius in pixels of the circle of confusion at depth `z` (0 without a lens or at infinity).
pub(crate) fn coc_at(scene: &Scene, z: f64) -> f64 {
    scene.camera.lens.map_or(0.0, |l| {
        if z.is_finite() {
            l.coc_radius_px(z, scene.camera.fov, scene.camera.height)
        } else {
            0.0
        }
    })
}

/// `roi` cut into squares of side `s` (the last row and column narrower).
pub fn tiles(roi: Rect, s: usize) -> Vec<Rect> {
    let mut out = vec![];
    for y0 in (roi.y0..roi.y0 + roi.h).step_by(s) {
        for x0 in (roi.x0..roi.x0 + roi.w).step_by(s) {
            out.push(Rect {
                x0,
                y0,
                w: s.min(roi.x0 + roi.w - x0),
                h: s.min(roi.y0 + roi.h - y0),
            });
        }
    }
    out
}

/// The stationary layer's jobs under a moving camera or a lens: both vary over the image
/// (parallax, depth), so it is always blurred by regions, each with the path and circle of
/// confusion of its own mean surface point, and under a lens split into depth slices. Records
/// the space-variance figure (how far each region's path strays from the first one's) in
/// `report`.
pub(crate) fn stationary_jobs(
    camera: &Projector,
    scene: &Scene,
    layer: &Layer,
    roi: Rect,
    settings: &Settings,
    report: &mut LayerReport,
) -> Result<Vec<Job>> {
    let ((w0, w1), _) = camera.path_window()?;
    let steps = settings.path_steps.max(2);
    // At most ~8 circle-of-confusion bins on either side of the focus plane.
    let widest = layer
        .depth
        .iter()
        .map(|z| coc_at(scene, if z.is_finite() { *z } else { FAR }))
        .fold(0.0, f64::max);
    let coc_step = COC_STEP.max(widest / 8.0);
    let mut jobs = vec![];
    let mut first_path: Option<Vec<[f64; 3]>> = None;
    for tile in tiles(roi, settings.region.max(4)) {
        let (px, py) = (
            tile.x0 as f64 + tile.w as f64 / 2.0,
            tile.y0 as f64 + tile.h as f64 / 2.0,
        );
        let path = if scene.camera.motion.is_some() {
            match camera.surface_path(None, [px, py], tile_depth(layer, tile), steps) {
                Some(p) => p,
                None => continue,
            }
        } else {
            vec![[w0, px, py], [w1, px, py]]
        };
        let first = first_path.get_or_insert_with(|| path.clone());
        report.variance = report.variance.max(path_spread(first, &path));
        match scene.camera.lens {
            Some(lens) => jobs.extend(depth_slices(scene, layer, tile, &path, lens, coc_step)),
            None => jobs.push(Job {
                rect: tile,
                path,
                coc: 0.0,
                mask: None,
                slice: None,
                delay: 0.0,
                lines: None,
            }),
        }
    }
    Ok(jobs)
}

/// The depth standing for a stationary region: the mean of its finite depths, or, where it is
/// mostly background, a point "at infinity" (far enough not to move with a translating camera,
/// and in focus as far as a lens focused nearer allows).
fn tile_depth(layer: &Layer, tile: Rect) -> f64 {
    let depths: Vec<f64> = layer
        .depth
        .slice(ndarray::s![tile.y0..tile.y0 + tile.h, tile.x0..tile.x0 + tile.w])
        .iter()
        .copied()
        .collect();
    let finite: Vec<f64> = depths.iter().copied().filter(|z| z.is_finite()).collect();
    if 2 * finite.len() >= depths.len() {
        finite.iter().sum::<f64>() / finite.len() as f64
    } else {
        FAR
    }
}

/// Depth of field: a region's pixels split by circle of confusion into bins of `coc_step` px,
/// one job per bin, each with its own disc. Bins are signed (negative in front of the focus
/// plane), so they sort near to far for the front-to-back merge.
fn depth_slices(scene: &Scene, layer: &Layer, tile: Rect, path: &[[f64; 3]], lens: Lens, coc_step: f64) -> Vec<Job> {
    let mut bins: Vec<(i64, Vec<bool>)> = vec![];
    for y in tile.y0..tile.y0 + tile.h {
        for x in tile.x0..tile.x0 + tile.w {
            let z = layer.depth[[y, x]];
            let z = if z.is_finite() { z } else { FAR };
            let b = (coc_at(scene, z) / coc_step).round() as i64;
            let b = if z < lens.focus_distance { -b } else { b };
            let k = match bins.iter().position(|e| e.0 == b) {
                Some(k) => k,
                None => {
                    bins.push((b, vec![false; tile.w * tile.h]));
                    bins.len() - 1
                }
            };
            bins[k].1[(y - tile.y0) * tile.w + (x - tile.x0)] = true;
        }
    }
    bins.into_iter()
        .map(|(b, mask)| Job {
            rect: tile,
            path: path.to_vec(),
            coc: b.unsigned_abs() as f64 * coc_step,
            mask: Some(mask),
            slice: Some(b),
            delay: 0.0,
            lines: None,
        })
        .collect()
}

/// A moving object's jobs (for a mirror-image layer, along the object's path reflected in the
/// mirror): one for the whole region when its space-variance figure is within
/// [`Settings::max_variance`], else one per square region with the path of the region's own
/// coverage-weighted mean surface point (piecewise space-invariant). Records the figure in
/// `report`.
pub(crate) fn object_jobs(
    camera: &Projector,
    scene: &Scene,
    layer: &Layer,
    object: usize,
    roi: Rect,
    settings: &Settings,
    report: &mut LayerReport,
) -> Result<Vec<Job>> {
    let steps = settings.path_steps.max(2);
    let (path, variance) = camera
        .image_path_in(object, layer.mirror, steps)?
        .unwrap_or((vec![], f64::INFINITY));
    report.variance = variance;
    let z_ref = mean_depth(layer, roi);
    if variance <= settings.max_variance && !path.is_empty() {
        return Ok(vec![Job {
            rect: roi,
            path,
            coc: coc_at(scene, z_ref),
            mask: None,
            slice: None,
            delay: 0.0,
            lines: None,
        }]);
    }
    // A shape with no bounding points (an infinite plane) has no figure from them: its figure is
    // then what its regions' paths measure over its visible part.
    let unbounded = !variance.is_finite();
    if unbounded {
        report.variance = 0.0;
    }
    let mut jobs: Vec<Job> = vec![];
    for tile in tiles(roi, settings.region.max(4)) {
        let (cw, sx, sy, sz) = coverage_moments(layer, tile);
        let has_adjust = layer.gain.iter().chain(&layer.loss).any(|b| {
            b.slice(ndarray::s![tile.y0..tile.y0 + tile.h, tile.x0..tile.x0 + tile.w])
                .iter()
                .any(|v| *v != 0.0)
        });
        let tile_path = if cw > 0.0 {
            camera.surface_path(Some(object), [sx / cw, sy / cw], sz / cw, steps)
        } else if has_adjust {
            Some(path.clone()) // only reflections here: the object's own path
        } else {
            continue;
        };
        let Some(p) = tile_path.filter(|p| !p.is_empty()) else {
            continue;
        };
        let z = if cw > 0.0 { sz / cw } else { z_ref };
        if unbounded {
            let spread = jobs.first().map_or(0.0, |first| path_spread(&first.path, &p));
            report.variance = report.variance.max(spread);
        }
        jobs.push(Job {
            rect: tile,
            path: p,
            coc: coc_at(scene, z),
            mask: None,
            slice: None,
            delay: 0.0,
            lines: None,
        });
    }
    Ok(jobs)
}

/// How far `path` strays from `first` once both start at the same place: the largest distance
/// between their displacements at the same step, pixels (the space-variance figure of two
/// regions).
fn path_spread(first: &[[f64; 3]], path: &[[f64; 3]]) -> f64 {
    let (Some(a), Some(b)) = (first.first(), path.first()) else {
        return 0.0;
    };
    first
        .iter()
        .zip(path)
        .map(|(q, p)| ((p[1] - b[1]) - (q[1] - a[1])).hypot((p[2] - b[2]) - (q[2] - a[2])))
        .fold(0.0, f64::max)
}

/// `(Σc, Σc·x, Σc·y, Σc·z)` over a region's pixels with coverage `c > 0` and a finite depth,
/// at pixel centres: the coverage-weighted mean pixel and depth are the ratios.
fn coverage_moments(layer: &Layer, r: Rect) -> (f64, f64, f64, f64) {
    let (mut cw, mut sx, mut sy, mut sz) = (0.0, 0.0, 0.0, 0.0);
    for y in r.y0..r.y0 + r.h {
        for x in r.x0..r.x0 + r.w {
            let c = layer.coverage[[y, x]];
            if c > 0.0 && layer.depth[[y, x]].is_finite() {
                cw += c;
                sx += c * (x as f64 + 0.5);
                sy += c * (y as f64 + 0.5);
                sz += c * layer.depth[[y, x]];
            }
        }
    }
    (cw, sx, sy, sz)
}

/// Coverage-weighted mean depth over `roi` (+∞ where nothing is covered).
fn mean_depth(layer: &Layer, roi: Rect) -> f64 {
    let (cw, _, _, sz) = coverage_moments(layer, roi);
    if cw > 0.0 {
        sz / cw
    } else {
        f64::INFINITY
    }
}
