//! Motion PSFs by integrating time into pixels (THEORY §2.2; the paper's (3-9) is the density it integrates): `w[cell] = ∫_{t: x(t) ∈ cell} s(t) dt / E`.
//!
//! The exposure is cut at the shutter's openings, the path's breakpoints and its velocity zeros
//! (closed form per path kind, so every piece is monotone per axis). Sums of paths have no
//! closed-form zeros: their sign changes are bracketed on a grid and bisected, and each piece is
//! halved until every axis is provably monotone on it (Taylor bounds with the path's bounds on
//! `|p''|` and `|p'''|`, see `Splitter::split`). On a monotone piece the times at which the path
//! crosses grid lines are found exactly (in closed form for linear axes, by bisection to one ulp
//! otherwise); between consecutive crossings the path stays in one cell, which receives the
//! shutter's exact integral over that time. Nothing divides by the speed, so speed 0 is exact.
//! Pieces shorter than `1e-14` of the exposure whose monotonicity could not be proven (they hold a
//! velocity zero) are still integrated; their shutter-weighted time is added to the error bound.

use super::path::Path;
use super::raster::{Options, Psf};
use super::shutter::Shutter;
use crate::error::Result;
use crate::numeric::monotone_root;
use ndarray::Array2;

#[derive(Debug, Clone, Copy)]
struct Piece {
    t0: f64,
    t1: f64,
    linear: [bool; 2],
}

struct Splitter<'a> {
    path: &'a Path,
    min_width: f64,
    /// Splits left before every unproven piece is accepted as it is (guards double zeros).
    budget: usize,
    pieces: Vec<Piece>,
    unresolved: Vec<(f64, f64)>,
}

fn linear_axes(path: &Path, t0: f64, t1: f64) -> [bool; 2] {
    let m = path.accel_bound(t0, t1);
    [m[0] == 0.0, m[1] == 0.0]
}

/// Appends the velocity zeros with a sign change in `(a, b)` found on a 1024-interval grid.
fn sign_changes(path: &Path, a: f64, b: f64, out: &mut Vec<f64>) {
    const N: usize = 1024;
    let at = |i: usize| a + (b - a) * i as f64 / N as f64;
    for k in 0..2 {
        let mut prev = path.velocity(at(0))[k];
        for i in 1..=N {
            let (t0, t1) = (at(i - 1), at(i));
            let v = path.velocity(t1)[k];
            if prev * v < 0.0 {
                let sign0 = prev > 0.0;
                out.push(monotone_root(
                    |t| if (path.velocity(t)[k] > 0.0) == sign0 { 0.0 } else { 1.0 },
                    t0,
                    t1,
                    0.5,
                ));
            }
            prev = v;
        }
    }
}

/// Depth limit of the monotonicity proof: past `min_width`, which stops first for any exposure below 2¹⁴ time units.
const MAX_DEPTH: u32 = 60;

impl Splitter<'_> {
    fn split(&mut self, t0: f64, t1: f64, depth: u32) {
        let h = t1 - t0;
        let m = self.path.accel_bound(t0, t1);
        let mid = 0.5 * (t0 + t1);
        let v = self.path.velocity(mid);
        let j = self.path.jerk_bound(t0, t1);
        let am = self.path.acceleration(mid);
        let (v0, a0) = (self.path.velocity(t0), self.path.acceleration(t0));
        let (v1, a1) = (self.path.velocity(t1), self.path.acceleration(t1));
        // Sufficient conditions for v_k to keep its sign on (t0, t1), with |v'| ≤ M, |v''| ≤ J:
        // first order at the midpoint; second order at the midpoint (double zeros nearby); and
        // second order from an end where v is 0 or has the sign of the way it is heading (the
        // zeros found by bisection sit at piece ends).
        let mono = [0, 1].map(|k| {
            let from_left = (v0[k] == 0.0 || v0[k] * a0[k] > 0.0) && a0[k].abs() > 0.5 * j[k] * h;
            let from_right = (v1[k] == 0.0 || v1[k] * a1[k] < 0.0) && a1[k].abs() > 0.5 * j[k] * h;
            m[k] == 0.0
                || v[k].abs() > 0.5 * m[k] * h
                || v[k].abs() > 0.5 * am[k].abs() * h + 0.125 * j[k] * h * h
                || from_left
                || from_right
        });
        let linear = [m[0] == 0.0, m[1] == 0.0];
        if mono[0] && mono[1] {
            self.pieces.push(Piece { t0, t1, linear });
        } else if h <= self.min_width || depth >= MAX_DEPTH || self.budget == 0 || mid <= t0 || mid >= t1 {
            self.pieces.push(Piece { t0, t1, linear });
            self.unresolved.push((t0, t1));
        } else {
            self.budget -= 1;
            self.split(t0, mid, depth + 1);
            self.split(mid, t1, depth + 1);
        }
    }
}

/// Most turning points (velocity zeros) a path may have in the exposure: each becomes a piece
/// of the rasteriser's work, so a vibration of period 1e-8 over an exposure of 1 is refused up
/// front instead of running out of memory.
pub const MAX_TURNING_POINTS: f64 = 1e6;

/// Refuses a path with more than [`MAX_TURNING_POINTS`] turning points in the open intervals.
fn check_turning_points(path: &Path, shutter: &Shutter) -> Result<()> {
    let n: f64 = shutter
        .open_intervals()
        .iter()
        .map(|&(a, b)| path.turning_count(a, b))
        .sum();
    if n.is_finite() && n <= MAX_TURNING_POINTS {
        return Ok(());
    }
    Err(crate::Error::invalid(
        "motion",
        format!("{n:.3e} turning points in the exposure"),
        format!(
            "at most {MAX_TURNING_POINTS:.0e} (a longer harmonic period, a smaller arc sweep or a shorter exposure)"
        ),
    ))
}

/// Most grid-line crossings (travel in grid cells, both axes) a path may make in the exposure:
/// the rasteriser solves each one, so a 300 px vibration repeated 10⁵ times is refused up front.
pub const MAX_CROSSINGS: f64 = 2e7;

/// Refuses a path that would cross more than [`MAX_CROSSINGS`] grid lines in the open intervals.
fn check_travel(path: &Path, shutter: &Shutter, opts: &Options) -> Result<()> {
    let travel: f64 = shutter
        .open_intervals()
        .iter()
        .map(|&(a, b)| path.travel_bound(a, b))
        .sum();
    let crossings = travel * opts.scale();
    if crossings.is_finite() && crossings <= MAX_CROSSINGS {
        return Ok(());
    }
    Err(crate::Error::invalid(
        "motion",
        format!("{travel:.3e} px of travel in the exposure"),
        format!("at most {MAX_CROSSINGS:.0e} grid-line crossings (a shorter exposure, a smaller amplitude or a longer period)"),
    ))
}

/// The exposure's open intervals cut into pieces on which each axis of the path is monotone
/// (at breakpoints and velocity zeros: closed-form where the path has them, bracketed and
/// bisected for sums), with whatever could not be resolved within the budget.
fn monotone_pieces<'a>(path: &'a Path, shutter: &Shutter) -> Splitter<'a> {
    let (w0, w1) = shutter.window();
    let mut sp = Splitter {
        path,
        min_width: 1e-14 * (w1 - w0).max(f64::MIN_POSITIVE),
        budget: 100_000,
        pieces: vec![],
        unresolved: vec![],
    };
    let mut cuts = vec![];
    for (a, b) in shutter.open_intervals() {
        cuts.clear();
        cuts.push(a);
        path.breakpoints(a, b, &mut cuts);
        cuts.push(b);
        let n = cuts.len();
        let closed_form = path.critical_times(a, b, &mut cuts);
        cuts.sort_by(f64::total_cmp);
        if closed_form {
            for w in cuts.windows(2) {
                if w[1] > w[0] {
                    sp.pieces.push(Piece {
                        t0: w[0],
                        t1: w[1],
                        linear: linear_axes(path, w[0], w[1]),
                    });
                }
            }
        } else {
            // Sums: bracket the velocity's sign changes on a fine grid, cut at the zeros found by
            // bisection, then prove monotonicity with the acceleration bound.
            let mut extra = vec![];
            for w in cuts[..n.min(cuts.len())].windows(2) {
                sign_changes(path, w[0], w[1], &mut extra);
            }
            cuts.extend(extra);
            cuts.sort_by(f64::total_cmp);
            for w in cuts.windows(2) {
                if w[1] > w[0] {
                    sp.split(w[0], w[1], 0);
                }
            }
        }
    }
    sp
}

/// Rasterises `path` over `shutter`, displacement measured from `path(reference)`.
pub(crate) fn rasterise_motion(path: &Path, shutter: &Shutter, reference: f64, opts: &Options) -> Result<Psf> {
    check_turning_points(path, shutter)?;
    let sp = monotone_pieces(path, shutter);
    let p_ref = path.position(reference);
    let disp = |t: f64| {
        let p = path.position(t);
        [p[0] - p_ref[0], p[1] - p_ref[1]]
    };
    // Monotone pieces: the extremes of the displacement are at piece ends.
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in &sp.pieces {
        for t in [p.t0, p.t1] {
            let d = disp(t);
            for k in 0..2 {
                lo[k] = lo[k].min(d[k]);
                hi[k] = hi[k].max(d[k]);
            }
        }
    }
    let (first, count) = opts.layout(lo, hi)?;
    check_travel(path, shutter, opts)?;
    let s = opts.scale();
    let origin = [s * opts.phase[0] - first[0] as f64, s * opts.phase[1] - first[1] as f64];
    let grid = |t: f64, k: usize| -> f64 { origin[k] + s * disp(t)[k] };
    // Crossings are solved relative to the origin (`s·d(t) = line − origin`), where a tiny
    // displacement keeps its full relative precision.
    let rel = |t: f64, k: usize| -> f64 { s * disp(t)[k] };
    let mut w = Array2::<f64>::zeros((count[1], count[0]));
    let total = shutter.total();
    let mut times: [Vec<f64>; 2] = [vec![], vec![]];
    let mut merged = vec![];
    for p in &sp.pieces {
        for k in 0..2 {
            times[k].clear();
            let (a, b) = (grid(p.t0, k), grid(p.t1, k));
            if a == b {
                continue;
            }
            let (lo_k, hi_k) = (a.min(b), a.max(b));
            let ks = (lo_k.floor() as i64 + 1)..=(hi_k.ceil() as i64 - 1);
            let (ra, rb) = (rel(p.t0, k), rel(p.t1, k));
            let push = |times: &mut Vec<f64>, line: f64| {
                let target = line - origin[k];
                let t = if p.linear[k] {
                    p.t0 + (target - ra) / (rb - ra) * (p.t1 - p.t0)
                } else {
                    monotone_root(|t| rel(t, k), p.t0, p.t1, target)
                };
                times.push(t.clamp(p.t0, p.t1));
            };
            if b > a {
                for line in ks {
                    push(&mut times[k], line as f64);
                }
            } else {
                for line in ks.rev() {
                    push(&mut times[k], line as f64);
                }
            }
        }
        merged.clear();
        merged.push(p.t0);
        let (tx, ty) = (&times[0], &times[1]);
        let (mut i, mut j) = (0, 0);
        while i < tx.len() || j < ty.len() {
            if j >= ty.len() || (i < tx.len() && tx[i] <= ty[j]) {
                merged.push(tx[i]);
                i += 1;
            } else {
                merged.push(ty[j]);
                j += 1;
            }
        }
        merged.push(p.t1);
        for seg in merged.windows(2) {
            let (ta, tb) = (seg[0], seg[1].max(seg[0]));
            if tb <= ta {
                continue;
            }
            let weight = shutter.integral(ta, tb);
            if weight == 0.0 {
                continue;
            }
            let tm = 0.5 * (ta + tb);
            let cx = (grid(tm, 0).floor().max(0.0) as usize).min(count[0] - 1);
            let cy = (grid(tm, 1).floor().max(0.0) as usize).min(count[1] - 1);
            w[[cy, cx]] += weight;
        }
    }
    let unresolved = (sp.unresolved.iter().map(|&(a, b)| shutter.integral(a, b)).sum::<f64>() / total).abs();
    Ok(Psf::new(w, origin, 1.0 / s, unresolved))
}
