//! The ESF on quarter-pixel bins: every pixel projected onto its horizontal distance from the
//! fitted edge, averaged in cells of 1/32 pixel, each bin the exact box average of the
//! piecewise-linear interpolant through the cells' means (THEORY §9.2), with the noise per
//! pixel measured about a line through each cell (THEORY §9.4).

use super::edge::EdgeFit;
use crate::error::{Error, Result};
use ndarray::ArrayView2;

/// Bins per pixel of horizontal distance (ISO 12233's 4× oversampling).
pub const OVERSAMPLING: usize = 4;

/// Fine cells per 1/4-pixel bin: the samples are first averaged in cells of 1/32 pixel, whose
/// means (position and value) are the points the ESF is interpolated through.
const CELLS_PER_BIN: usize = 8;

/// The ESF's bins: for each, the box average over the bin of the piecewise-linear
/// interpolant through the cell means, and how much the noise of that average is (the sum of
/// its weights squared over the cells' counts).
pub(super) struct Bins {
    /// Left edge of bin 0, pixels of horizontal distance from the edge.
    pub(super) first: f64,
    /// Each bin's value (the ESF).
    pub(super) mean: Vec<f64>,
    /// Each bin's value as `Σ a·v_k` over the cell means: `(k, a)`.
    pub(super) weights: Vec<Vec<(usize, f64)>>,
    /// Samples in each cell mean (its noise variance is σ²/n).
    pub(super) counts: Vec<usize>,
    /// Each cell mean's variance from a given per-pixel map, `Σ σ_p² / n²`.
    pub(super) cell_variance: Option<Vec<f64>>,
    /// Noise per pixel, from the spread about a line through each cell.
    pub(super) noise: f64,
    /// Largest gap between neighbouring cell means, pixels (the interpolation's step).
    pub(super) max_gap: f64,
}

/// Projects every pixel of `rows` (whose first row is row `top` of the fitted region) onto its
/// horizontal distance from the edge; averages them in cells of 1/32 pixel; and takes each
/// quarter-pixel bin's value as the exact box average of the piecewise-linear interpolant through
/// the cells' means. Where the rows' phases cluster (a slope near a fraction with a small
/// denominator: 20° is near 4/11), plain bin means would weight the clusters unevenly; the
/// interpolant integrates evenly, with an error of at most `gap²/8 · |E''|` (THEORY §9).
pub(super) fn bin(
    rows: ArrayView2<f64>,
    variance: Option<ArrayView2<f64>>,
    edge: &EdgeFit,
    top: usize,
) -> Result<Bins> {
    let (h, w) = rows.dim();
    let delta = 1.0 / OVERSAMPLING as f64;
    let cell = delta / CELLS_PER_BIN as f64;
    // Keep distances that every row reaches (the band common to all rows), so each bin sees
    // every phase.
    let reach = (0..h)
        .map(|j| edge.at((top + j) as f64 + 0.5))
        .fold((f64::NEG_INFINITY, f64::INFINITY), |(lo, hi), x| {
            (lo.max(0.5 - x), hi.min(w as f64 - 0.5 - x))
        });
    let first = (reach.0 / delta).ceil() * delta;
    let n = ((reach.1 - first) / delta).floor() as usize;
    if n < 4 * OVERSAMPLING {
        return Err(Error::invalid(
            "roi",
            w,
            "a region at least 4 pixels wide on both sides of the edge",
        ));
    }
    let cells = n * CELLS_PER_BIN;
    let (mut sum_d, mut sum_v, mut count) = (vec![0.0; cells], vec![0.0; cells], vec![0usize; cells]);
    // Second moments about the cell's own start (small numbers, no cancellation), for the
    // noise: the spread of the values about a line through each cell's samples.
    let (mut sum_dd, mut sum_dv, mut sum_vv) = (vec![0.0; cells], vec![0.0; cells], vec![0.0; cells]);
    let mut sum_var = vec![0.0; cells];
    for j in 0..h {
        let x_edge = edge.at((top + j) as f64 + 0.5);
        for i in 0..w {
            let d = i as f64 + 0.5 - x_edge - first;
            let k = (d / cell).floor();
            if k >= 0.0 && (k as usize) < cells {
                let (k, v) = (k as usize, rows[[j, i]]);
                sum_d[k] += d;
                sum_v[k] += v;
                count[k] += 1;
                let u = d - k as f64 * cell;
                sum_dd[k] += u * u;
                sum_dv[k] += u * v;
                sum_vv[k] += v * v;
                if let Some(var) = &variance {
                    sum_var[k] += var[[j, i]];
                }
            }
        }
    }
    // The points: (position, value, count) of each non-empty cell, in order.
    let points: Vec<(f64, f64, usize)> = (0..cells)
        .filter(|&k| count[k] > 0)
        .map(|k| (sum_d[k] / count[k] as f64, sum_v[k] / count[k] as f64, count[k]))
        .collect();
    let noise = noise_about_lines(
        &Moments {
            count: &count,
            sum_d: &sum_d,
            sum_v: &sum_v,
            sum_dd: &sum_dd,
            sum_dv: &sum_dv,
            sum_vv: &sum_vv,
        },
        cell,
    );
    let max_gap = points.windows(2).map(|p| p[1].0 - p[0].0).fold(0.0, f64::max);
    if points.len() < 2 || max_gap > delta {
        return Err(Error::invalid(
            "roi",
            format!("a gap of {max_gap:.3} px between the rows' phases"),
            format!("phases no more than {delta} px apart (a taller ROI, or an angle further from a simple fraction)"),
        ));
    }
    let mut bins = Bins {
        first,
        mean: Vec::with_capacity(n),
        weights: Vec::with_capacity(n),
        counts: points.iter().map(|p| p.2).collect(),
        cell_variance: variance.is_some().then(|| {
            (0..cells)
                .filter(|&k| count[k] > 0)
                .map(|k| sum_var[k] / (count[k] * count[k]) as f64)
                .collect()
        }),
        noise,
        max_gap,
    };
    for b in 0..n {
        let (lo, hi) = (b as f64 * delta, (b + 1) as f64 * delta);
        let weights = interpolant_weights(&points, lo, hi);
        bins.mean
            .push(weights.iter().map(|&(k, a)| a * points[k].1).sum::<f64>() / delta);
        bins.weights
            .push(weights.into_iter().map(|(k, a)| (k, a / delta)).collect());
    }
    Ok(bins)
}

/// Each cell's sample count and sums (`d`, `v`, and second moments with `d` measured from the
/// cell's own start).
struct Moments<'a> {
    count: &'a [usize],
    sum_d: &'a [f64],
    sum_v: &'a [f64],
    sum_dd: &'a [f64],
    sum_dv: &'a [f64],
    sum_vv: &'a [f64],
}

/// The noise per pixel: the residual spread of the samples about a least-squares line through
/// each group of cells. Within a cell the ESF still rises by its slope times the cell's width (a
/// sharp edge's values spread by about slope/32/√12 ≈ 4·10⁻³ of the contrast, as much as real
/// noise), and a line takes that out, leaving the curvature's `(slope′·width²)²/180`. Groups are
/// single cells where they hold enough samples (at least 32 degrees of freedom over the ESF),
/// else 2, 4 or 8 cells (a small ROI).
fn noise_about_lines(m: &Moments, cell: f64) -> f64 {
    let mut estimate = 0.0;
    for group in [1usize, 2, 4, 8] {
        let (mut squares, mut dof) = (0.0, 0usize);
        for start in (0..m.count.len()).step_by(group) {
            let cells = start..(start + group).min(m.count.len());
            let n: usize = cells.clone().map(|k| m.count[k]).sum();
            if n < 3 {
                continue;
            }
            // Moments about the group's start: a cell's u = d − k·cell moves by (k − start)·cell.
            let (mut su, mut sv, mut suu, mut suv, mut svv) = (0.0, 0.0, 0.0, 0.0, 0.0);
            for k in cells {
                let (c, shift) = (m.count[k] as f64, (k - start) as f64 * cell);
                let u = m.sum_d[k] - c * k as f64 * cell;
                su += u + c * shift;
                sv += m.sum_v[k];
                suu += m.sum_dd[k] + 2.0 * shift * u + c * shift * shift;
                suv += m.sum_dv[k] + shift * m.sum_v[k];
                svv += m.sum_vv[k];
            }
            let nf = n as f64;
            let (u_mean, v_mean) = (su / nf, sv / nf);
            let (cuu, cuv, cvv) = (
                suu - nf * u_mean * u_mean,
                suv - nf * u_mean * v_mean,
                svv - nf * v_mean * v_mean,
            );
            let line = if cuu > 0.0 { cuv * cuv / cuu } else { 0.0 };
            squares += (cvv - line).max(0.0);
            dof += n - 2;
        }
        estimate = (squares / dof.max(1) as f64).sqrt();
        if dof >= 32 {
            break;
        }
    }
    estimate
}

/// The weights `(point, a)` with `∫_lo^hi I(x) dx = Σ a·v_point` for the piecewise-linear
/// interpolant `I` through `points` (constant beyond the first and the last).
fn interpolant_weights(points: &[(f64, f64, usize)], lo: f64, hi: f64) -> Vec<(usize, f64)> {
    let mut out: Vec<(usize, f64)> = vec![];
    let mut add = |k: usize, a: f64| match out.iter_mut().find(|e| e.0 == k) {
        Some(e) => e.1 += a,
        None => out.push((k, a)),
    };
    let last = points.len() - 1;
    // Before the first point and after the last, the interpolant is constant.
    if lo < points[0].0 {
        add(0, points[0].0.min(hi) - lo);
    }
    if hi > points[last].0 {
        add(last, hi - points[last].0.max(lo));
    }
    for k in 0..last {
        let (x0, x1) = (points[k].0, points[k + 1].0);
        let (a, b) = (x0.max(lo), x1.min(hi));
        if b <= a {
            continue;
        }
        // ∫_a^b of the line through (x0, v0), (x1, v1): weights of v0 and v1 by the segment's
        // barycentric coordinate at the midpoint.
        let t = (0.5 * (a + b) - x0) / (x1 - x0);
        add(k, (b - a) * (1.0 - t));
        add(k + 1, (b - a) * t);
    }
    out
}
