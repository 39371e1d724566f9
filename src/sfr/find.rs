//! Slanted edges found by themselves: in a chart of dark or light squares or bars, every
//! straight, slanted boundary long enough to measure, and a region around the middle of each
//! that holds that edge alone (THEORY §9.6). The picture is split at the level that best
//! separates its two tones (Otsu's), the boundary pixels between the tones are grouped into runs
//! of one normal direction (so a square's outline splits at its corners), each run is fitted by
//! a line, and the region is the run's middle `MIDDLE` of its length, widened across the edge
//! as far as `REACH` pixels while no other boundary enters it.

use super::roi::{Roi, MIN_ROI};
use crate::error::{Error, Result};
use ndarray::Array2;

/// A slanted edge found in a picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FoundEdge {
    /// The region to measure it in.
    pub roi: Roi,
    /// The middle of the boundary run, pixels (`x`, `y`).
    pub centre: (f64, f64),
    /// The boundary's direction, degrees from +x toward +y (y down), in (−90°, 90°].
    pub direction_deg: f64,
    /// Its angle from the nearer axis, degrees (the slant the estimator needs).
    pub slant_deg: f64,
    /// The run's length, pixels.
    pub length: f64,
}

/// Shortest boundary run that is measured, pixels.
pub const MIN_RUN: usize = 24;

/// Share of a run's length, about its middle, that its region spans along the edge (the ends
/// are near a square's corners, where another edge's blur reaches).
pub(crate) const MIDDLE: f64 = 0.7;

/// The most pixels a region reaches to each side of its edge (it reaches less where another
/// boundary is nearer).
pub(crate) const REACH: usize = 24;

/// Fewest pixels a region reaches to each side of its edge.
const MIN_REACH: usize = 8;

/// Slants the estimator can measure, degrees from the nearer axis.
pub const SLANTS: (f64, f64) = (1.5, 43.0);

/// Largest difference between a pixel's normal and its run's mean, degrees: at 20° a
/// point-sampled 5° edge split at its staircase's jogs; a corner is 45° off each side.
const SPREAD: f64 = 30.0;

/// Largest difference between a run's first pixel's normal and its boundary neighbours', degrees.
const STEADY: f64 = 8.0;

/// Largest RMS distance of a run's pixels from its line, pixels (a staircase is about 0.3).
const STRAIGHT: f64 = 0.8;

/// Where to measure a picture's edges when no region is given: one edge whose boundary runs
/// across most of the picture in the whole picture (every row helps against noise); several,
/// each in its own region about its middle; empty where none is found.
pub fn measurement_regions(image: &Array2<f64>) -> Result<Vec<(Roi, FoundEdge)>> {
    let (h, w) = image.dim();
    let found = find_edges(image)?;
    let across = |e: &FoundEdge| {
        let d = e.direction_deg.to_radians();
        let extent = (w as f64 * d.cos().abs()).max(h as f64 * d.sin().abs());
        e.length >= 0.6 * extent
    };
    Ok(match found.as_slice() {
        [one] if across(one) => vec![(Roi::whole(w, h), *one)],
        many => many.iter().map(|e| (e.roi, *e)).collect(),
    })
}

/// Every slanted edge in `image` (linear light, one channel) that a slanted-edge measurement can
/// use, top to bottom and left to right; empty where there is none.
pub fn find_edges(image: &Array2<f64>) -> Result<Vec<FoundEdge>> {
    if let Some(v) = image.iter().find(|v| !v.is_finite()) {
        return Err(Error::invalid("image", v, "finite pixel values"));
    }
    let (h, w) = image.dim();
    if w < MIN_ROI || h < MIN_ROI {
        return Ok(vec![]);
    }
    let Some(level) = otsu(image) else {
        return Ok(vec![]);
    };
    let bright = image.mapv(|v| v > level);
    // Boundary pixels: bright ones with a dark 4-neighbour.
    let boundary = Array2::from_shape_fn((h, w), |(y, x)| {
        bright[[y, x]]
            && [(0, 1), (2, 1), (1, 0), (1, 2)].iter().any(|&(dy, dx)| {
                let (yy, xx) = (y + dy, x + dx);
                (1..=h).contains(&yy) && (1..=w).contains(&xx) && !bright[[yy - 1, xx - 1]]
            })
    });
    let normals = normal_directions(image, &boundary);
    let runs = runs(&boundary, &normals);
    let mut owner = Array2::from_elem((h, w), usize::MAX);
    for (k, run) in runs.iter().enumerate() {
        for &(y, x) in run {
            owner[[y, x]] = k;
        }
    }
    let mut found: Vec<FoundEdge> = runs
        .iter()
        .enumerate()
        .filter_map(|(k, run)| edge_of(run, k, &owner, (w, h)))
        .collect();
    found.sort_by(|a, b| {
        (a.centre.1 / 8.0)
            .floor()
            .total_cmp(&(b.centre.1 / 8.0).floor())
            .then(a.centre.0.total_cmp(&b.centre.0))
    });
    Ok(found)
}

/// The level that best separates the picture's two tones (Otsu's, on 256 bins between its
/// extremes); `None` for a picture with no contrast.
fn otsu(image: &Array2<f64>) -> Option<f64> {
    let (lo, hi) = image
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    if hi - lo <= 1e-9 * hi.abs().max(lo.abs()).max(1e-300) {
        return None;
    }
    let mut hist = [0usize; 256];
    for &v in image {
        hist[(((v - lo) / (hi - lo)) * 255.0).round() as usize] += 1;
    }
    let total = image.len() as f64;
    let sum: f64 = hist.iter().enumerate().map(|(i, &c)| i as f64 * c as f64).sum();
    let (mut below, mut below_sum, mut best) = (0.0, 0.0, (f64::MIN, 0usize));
    for (i, &c) in hist.iter().enumerate().take(255) {
        below += c as f64;
        below_sum += i as f64 * c as f64;
        if below == 0.0 || below == total {
            continue;
        }
        let (m0, m1) = (below_sum / below, (sum - below_sum) / (total - below));
        let between = below * (total - below) * (m0 - m1).powi(2);
        if between > best.0 {
            best = (between, i);
        }
    }
    Some(lo + (best.1 as f64 + 0.5) / 255.0 * (hi - lo))
}

/// The direction of the brightness gradient (Sobel) at every pixel of `at_pixels`, degrees in
/// (−180°, 180°] (0 elsewhere: only the boundary's are used).
fn normal_directions(image: &Array2<f64>, at_pixels: &Array2<bool>) -> Array2<f64> {
    let (h, w) = image.dim();
    let at = |y: usize, x: usize, dy: i64, dx: i64| {
        let yy = (y as i64 + dy).clamp(0, h as i64 - 1) as usize;
        let xx = (x as i64 + dx).clamp(0, w as i64 - 1) as usize;
        image[[yy, xx]]
    };
    Array2::from_shape_fn((h, w), |(y, x)| {
        if !at_pixels[[y, x]] {
            return 0.0;
        }
        let gx = at(y, x, -1, 1) + 2.0 * at(y, x, 0, 1) + at(y, x, 1, 1)
            - at(y, x, -1, -1)
            - 2.0 * at(y, x, 0, -1)
            - at(y, x, 1, -1);
        let gy = at(y, x, 1, -1) + 2.0 * at(y, x, 1, 0) + at(y, x, 1, 1)
            - at(y, x, -1, -1)
            - 2.0 * at(y, x, -1, 0)
            - at(y, x, -1, 1);
        gy.atan2(gx).to_degrees()
    })
}

/// `a − b` wrapped to (−180°, 180°].
fn turn(a: f64, b: f64) -> f64 {
    180.0 - (180.0 - (a - b)).rem_euclid(360.0)
}

/// The boundary pixels grouped into runs: 8-connected pixels whose normal is within `SPREAD`
/// of the run's mean normal so far (so a corner, where the normal turns, ends a run). A run
/// starts only at a pixel whose normal its boundary neighbours share to within `STEADY` (not at
/// a corner, whose normal is between its two sides').
fn runs(boundary: &Array2<bool>, normals: &Array2<f64>) -> Vec<Vec<(usize, usize)>> {
    let (h, w) = boundary.dim();
    let neighbours = |y: usize, x: usize| {
        let mut out = Vec::with_capacity(8);
        for dy in -1i64..=1 {
            for dx in -1i64..=1 {
                let (ny, nx) = (y as i64 + dy, x as i64 + dx);
                if (dy, dx) != (0, 0) && ny >= 0 && nx >= 0 && ny < h as i64 && nx < w as i64 {
                    let (ny, nx) = (ny as usize, nx as usize);
                    if boundary[[ny, nx]] {
                        out.push((ny, nx));
                    }
                }
            }
        }
        out
    };
    let mut taken = Array2::from_elem((h, w), false);
    let mut out = vec![];
    for ((y, x), &b) in boundary.indexed_iter() {
        let steady = || {
            neighbours(y, x)
                .iter()
                .all(|&(ny, nx)| turn(normals[[ny, nx]], normals[[y, x]]).abs() <= STEADY)
        };
        if !b || taken[[y, x]] || !steady() {
            continue;
        }
        // The run's mean normal, as a sum of unit vectors.
        let mut sum = (0.0, 0.0);
        let add = |y: usize, x: usize, sum: &mut (f64, f64)| {
            let a = normals[[y, x]].to_radians();
            *sum = (sum.0 + a.cos(), sum.1 + a.sin());
        };
        let mut run = vec![];
        let mut stack = vec![(y, x)];
        taken[[y, x]] = true;
        add(y, x, &mut sum);
        while let Some((cy, cx)) = stack.pop() {
            run.push((cy, cx));
            let mean = sum.1.atan2(sum.0).to_degrees();
            for (ny, nx) in neighbours(cy, cx) {
                if !taken[[ny, nx]] && turn(normals[[ny, nx]], mean).abs() <= SPREAD {
                    taken[[ny, nx]] = true;
                    add(ny, nx, &mut sum);
                    stack.push((ny, nx));
                }
            }
        }
        if run.len() >= MIN_RUN {
            out.push(run);
        }
    }
    out
}

/// The edge a run is, if it is straight, long and slanted enough and a region around its middle
/// holds no other run (`owner`: which run each boundary pixel belongs to).
fn edge_of(run: &[(usize, usize)], k: usize, owner: &Array2<usize>, (w, h): (usize, usize)) -> Option<FoundEdge> {
    let n = run.len() as f64;
    let (mx, my) = run
        .iter()
        .fold((0.0, 0.0), |(a, b), &(y, x)| (a + x as f64 + 0.5, b + y as f64 + 0.5));
    let centre = (mx / n, my / n);
    let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
    for &(y, x) in run {
        let (dx, dy) = (x as f64 + 0.5 - centre.0, y as f64 + 0.5 - centre.1);
        sxx += dx * dx;
        syy += dy * dy;
        sxy += dx * dy;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (dir, across) = ((theta.cos(), theta.sin()), (-theta.sin(), theta.cos()));
    let (mut lo, mut hi, mut spread) = (f64::MAX, f64::MIN, 0.0);
    for &(y, x) in run {
        let (dx, dy) = (x as f64 + 0.5 - centre.0, y as f64 + 0.5 - centre.1);
        let t = dx * dir.0 + dy * dir.1;
        lo = lo.min(t);
        hi = hi.max(t);
        spread += (dx * across.0 + dy * across.1).powi(2);
    }
    let length = hi - lo + 1.0;
    let direction_deg = theta.to_degrees();
    let slant = direction_deg.abs().min(90.0 - direction_deg.abs());
    if (spread / n).sqrt() > STRAIGHT || !(SLANTS.0..=SLANTS.1).contains(&slant) {
        return None;
    }
    // The middle of the run, widened across as far as no other run enters.
    let mid = (lo + hi) / 2.0;
    let (a, b) = (mid - MIDDLE * length / 2.0, mid + MIDDLE * length / 2.0);
    let ends = [
        (centre.0 + a * dir.0, centre.1 + a * dir.1),
        (centre.0 + b * dir.0, centre.1 + b * dir.1),
    ];
    let vertical = dir.1.abs() > dir.0.abs();
    let mut reach = REACH;
    while reach >= MIN_REACH {
        if let Some(roi) = region(ends, vertical, reach as f64, (w, h)) {
            let alone = (roi.y..roi.y + roi.h)
                .all(|y| (roi.x..roi.x + roi.w).all(|x| owner[[y, x]] == usize::MAX || owner[[y, x]] == k));
            if alone && roi.w >= MIN_ROI && roi.h >= MIN_ROI {
                return Some(FoundEdge {
                    roi,
                    centre: (centre.0 + mid * dir.0, centre.1 + mid * dir.1),
                    direction_deg,
                    slant_deg: slant,
                    length,
                });
            }
        }
        reach -= 4;
    }
    None
}

/// The axis-aligned rectangle spanning the edge between `ends` and `reach` pixels to each side
/// of it (across x for a near-vertical edge, across y for a near-horizontal one), if it lies
/// inside the picture.
fn region(ends: [(f64, f64); 2], vertical: bool, reach: f64, (w, h): (usize, usize)) -> Option<Roi> {
    let (xs, ys) = ((ends[0].0, ends[1].0), (ends[0].1, ends[1].1));
    let span = |p: (f64, f64), grow: f64| (p.0.min(p.1) - grow, p.0.max(p.1) + grow);
    let ((x0, x1), (y0, y1)) = if vertical {
        (span(xs, reach), span(ys, 0.0))
    } else {
        (span(xs, 0.0), span(ys, reach))
    };
    let (x0, y0) = (x0.ceil(), y0.ceil());
    let (x1, y1) = (x1.floor(), y1.floor());
    if x0 < 0.0 || y0 < 0.0 || x1 > w as f64 || y1 > h as f64 || x1 <= x0 || y1 <= y0 {
        return None;
    }
    Some(Roi {
        x: x0 as usize,
        y: y0 as usize,
        w: (x1 - x0) as usize,
        h: (y1 - y0) as usize,
    })
}
