//! Motion PSFs by integrating time into pixels (NOTES §3): `w[cell] = ∫_{t: x(t) ∈ cell} s(t) dt / E`.
//!
//! The exposure is cut at the shutter's openings and the path's breakpoints, then each piece is
//! halved until every axis is provably monotone on it (`|v(mid)| > M h / 2` with `M` the path's
//! bound on `|p''|`, so `v` keeps its sign). On a monotone piece the times at which the path
//! crosses grid lines are found exactly (in closed form for linear axes, by bisection to one ulp
//! otherwise); between consecutive crossings the path stays in one cell, which receives the
//! shutter's exact integral over that time. Nothing divides by the speed, so speed 0 is exact.
//! Pieces shorter than `1e-14` of the exposure whose monotonicity could not be proven (they hold a
//! velocity zero) are still integrated; their shutter-weighted time is added to the error bound.

use super::{Options, Psf};
use crate::error::Result;
use crate::motion::Path;
use crate::numeric::monotone_root;
use crate::shutter::Shutter;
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
    pieces: Vec<Piece>,
    unresolved: Vec<(f64, f64)>,
}

impl Splitter<'_> {
    fn split(&mut self, t0: f64, t1: f64) {
        let h = t1 - t0;
        let m = self.path.accel_bound(t0, t1);
        let mid = 0.5 * (t0 + t1);
        let v = self.path.velocity(mid);
        let mono = [0, 1].map(|k| m[k] == 0.0 || v[k].abs() > 0.5 * m[k] * h);
        let linear = [m[0] == 0.0, m[1] == 0.0];
        if mono[0] && mono[1] {
            self.pieces.push(Piece { t0, t1, linear });
        } else if h <= self.min_width || mid <= t0 || mid >= t1 {
            self.pieces.push(Piece { t0, t1, linear });
            self.unresolved.push((t0, t1));
        } else {
            self.split(t0, mid);
            self.split(mid, t1);
        }
    }
}

/// Rasterises `path` over `shutter`, displacement measured from `path(reference)`.
pub fn rasterise_motion(path: &Path, shutter: &Shutter, reference: f64, opts: &Options) -> Result<Psf> {
    let (w0, w1) = shutter.window();
    let mut sp = Splitter {
        path,
        min_width: 1e-14 * (w1 - w0).max(f64::MIN_POSITIVE),
        pieces: vec![],
        unresolved: vec![],
    };
    let mut cuts = vec![];
    for (a, b) in shutter.open_intervals() {
        cuts.clear();
        cuts.push(a);
        path.breakpoints(a, b, &mut cuts);
        cuts.push(b);
        for w in cuts.windows(2) {
            if w[1] > w[0] {
                sp.split(w[0], w[1]);
            }
        }
    }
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
