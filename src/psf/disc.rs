//! Defocus disc (THEORY §4.2) with exact disc/cell overlap areas, and the between-the-lens shutter's
//! moving defocused point (THEORY §4.1): `∫ s(t) Disc_{R c(t)}(x − d(t)) dt / E`.

use super::path::Path;
use super::raster::{Options, Psf};
use super::shutter::Shutter;
use crate::error::{non_negative, Result};
use ndarray::Array2;
use serde::{Deserialize, Serialize};

/// A uniform defocus disc (circle of confusion) of `radius` pixels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscSpec {
    /// Radius in pixels (0: no defocus).
    pub radius: f64,
}

/// Area of `{x² + y² ≤ r²} ∩ [0, x] × [0, y]` for `x, y ≥ 0`.
fn quadrant(x: f64, y: f64, r: f64) -> f64 {
    let (x, y) = (x.min(r), y.min(r));
    if x * x + y * y <= r * r {
        return x * y;
    }
    // Below height y up to xs = √(r² − y²), under the arc from xs to x.
    let xs = ((r - y) * (r + y)).max(0.0).sqrt();
    let f = |s: f64| 0.5 * (s * ((r - s) * (r + s)).max(0.0).sqrt() + r * r * (s / r).clamp(-1.0, 1.0).asin());
    y * xs + (f(x) - f(xs))
}

fn signed_quadrant(x: f64, y: f64, r: f64) -> f64 {
    x.signum() * y.signum() * quadrant(x.abs(), y.abs(), r)
}

/// Exact area of the disc centred at `c` with radius `r` inside `[x0, x1] × [y0, y1]`
/// (inclusion–exclusion of the signed quadrant areas; absolute error ~ `4ε r²`).
pub(crate) fn disc_cell_area(c: [f64; 2], r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let (a0, a1, b0, b1) = (x0 - c[0], x1 - c[0], y0 - c[1], y1 - c[1]);
    if r <= 0.0 || a0 >= r || a1 <= -r || b0 >= r || b1 <= -r {
        return 0.0;
    }
    let q = |x: f64, y: f64| signed_quadrant(x, y, r);
    (q(a1, b1) - q(a0, b1) - q(a1, b0) + q(a0, b0)).max(0.0)
}

/// Adds `scale ×` (unit-mass disc at grid centre `c`, grid radius `r`) into `w`.
fn splat_disc(w: &mut Array2<f64>, c: [f64; 2], r: f64, scale: f64) {
    let (ny, nx) = w.dim();
    if r <= 0.0 {
        let i = (c[0].floor().max(0.0) as usize).min(nx - 1);
        let j = (c[1].floor().max(0.0) as usize).min(ny - 1);
        w[[j, i]] += scale;
        return;
    }
    // Areas in units of the radius (a unit disc against the cell's corners relative to the
    // centre, divided by r): the fractions are scale-free, so a radius of 1e-158 px, whose
    // square underflows, still splits its mass exactly.
    let norm = scale / std::f64::consts::PI;
    let i0 = ((c[0] - r).floor().max(0.0)) as usize;
    let i1 = ((c[0] + r).floor().max(0.0) as usize).min(nx - 1);
    let j0 = ((c[1] - r).floor().max(0.0)) as usize;
    let j1 = ((c[1] + r).floor().max(0.0) as usize).min(ny - 1);
    for j in j0..=j1 {
        for i in i0..=i1 {
            let (x0, y0) = ((i as f64 - c[0]) / r, (j as f64 - c[1]) / r);
            let (x1, y1) = ((i as f64 + 1.0 - c[0]) / r, (j as f64 + 1.0 - c[1]) / r);
            let a = disc_cell_area([0.0, 0.0], 1.0, x0, x1, y0, y1);
            if a > 0.0 {
                w[[j, i]] += a * norm;
            }
        }
    }
}

impl DiscSpec {
    fn checked_radius(&self) -> Result<f64> {
        non_negative("disc.radius", self.radius)
    }

    /// Rasterises the disc centred on displacement zero, exactly (overlap areas).
    pub fn rasterise(&self, opts: &Options) -> Result<Psf> {
        let r = self.checked_radius()?;
        let (first, count) = opts.layout([-r, -r], [r, r])?;
        let s = opts.scale();
        let origin = [s * opts.phase[0] - first[0] as f64, s * opts.phase[1] - first[1] as f64];
        let mut w = Array2::zeros((count[1], count[0]));
        splat_disc(&mut w, origin, s * r, 1.0);
        Ok(Psf::new(w, origin, 1.0 / s, 0.0))
    }
}

/// Most cell updates the between-the-lens disc's time quadrature may make (seconds of work).
pub const MAX_MOVING_DISC_WORK: f64 = 1e8;

/// The between-the-lens shutter's moving defocused point. Time is integrated by adaptive Simpson
/// quadrature of the whole weight array (exact disc areas at every node) until the L1 change
/// estimate `|S₂ − S₁|₁ / 15` is below `1e-9` of the piece's share of the exposure; the sum of
/// those estimates is reported as the PSF's error bound (an estimate, not a proof: the areas are
/// only C¹ in time where the circle touches a grid line).
pub(super) fn rasterise_moving_disc(
    disc: &DiscSpec,
    path: &Path,
    shutter: &Shutter,
    reference: f64,
    opts: &Options,
) -> Result<Psf> {
    let r = disc.checked_radius()?;
    let p_ref = path.position(reference);
    let disp = |t: f64| {
        let p = path.position(t);
        [p[0] - p_ref[0], p[1] - p_ref[1]]
    };
    // Bounding box from dense samples of the path, grown by the radius and one pixel of margin
    // for motion between samples (the rasterised weights never leave the grid: splat clamps).
    let (w0, w1) = shutter.window();
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for i in 0..=4096 {
        let d = disp(w0 + (w1 - w0) * i as f64 / 4096.0);
        for k in 0..2 {
            lo[k] = lo[k].min(d[k] - r - 1.0);
            hi[k] = hi[k].max(d[k] + r + 1.0);
        }
    }
    let (first, count) = opts.layout(lo, hi)?;
    let s = opts.scale();
    let origin = [s * opts.phase[0] - first[0] as f64, s * opts.phase[1] - first[1] as f64];
    let eval = |t: f64, piece: &super::shutter::Piece| -> Array2<f64> {
        let mut w = Array2::zeros((count[1], count[0]));
        let d = disp(t);
        let c = [origin[0] + s * d[0], origin[1] + s * d[1]];
        splat_disc(
            &mut w,
            c,
            s * r * piece.aperture_at(t).max(0.0),
            piece.value(t).max(0.0),
        );
        w
    };
    let total = shutter.total();
    let mut acc = Array2::<f64>::zeros((count[1], count[0]));
    let mut estimate = 0.0;
    // Every quadrature node costs a pass over the whole grid: refuse a disc whose nodes would
    // pass MAX_MOVING_DISC_WORK cells in all, before it runs for minutes.
    let cells = (count[0] * count[1]) as f64;
    let mut nodes = 0.0f64;
    // Memory: each pending interval on the stack holds three weight arrays, and one step makes
    // about ten more (two nodes, the two rules and their products); checked as the stack grows.
    let mut spend = |n: f64, pending: usize| -> Result<()> {
        crate::budget::check("disc.radius", r, (3 * pending + 11) as f64 * cells * 8.0)?;
        nodes += n;
        if nodes * cells > MAX_MOVING_DISC_WORK {
            return Err(crate::Error::invalid(
                "disc.radius",
                r,
                format!(
                    "a between-the-lens disc whose time quadrature stays within {MAX_MOVING_DISC_WORK:.0e} cell updates ({}×{} cells × {nodes:.0} nodes so far; a smaller radius, slower blades or a shorter path)",
                    count[0], count[1]
                ),
            ));
        }
        Ok(())
    };
    for piece in shutter.pieces() {
        spend(3.0, 0)?;
        let tol = 1e-9 * shutter.integral(piece.t0, piece.t1) / total;
        let fa = eval(piece.t0, piece);
        let fb = eval(piece.t1, piece);
        let fm = eval(0.5 * (piece.t0 + piece.t1), piece);
        let mut stack = vec![(piece.t0, piece.t1, fa, fm, fb, tol, 0u32)];
        while let Some((a, b, fa, fm, fb, tol, depth)) = stack.pop() {
            spend(2.0, stack.len() + 1)?;
            let h = b - a;
            let (l, rr) = (0.5 * (a + 0.5 * (a + b)), 0.5 * (0.5 * (a + b) + b));
            let fl = eval(l, piece);
            let fr = eval(rr, piece);
            let coarse = (&fa + &(&fm * 4.0) + &fb) * (h / 6.0);
            let fine = (&fa + &(&fl * 4.0) + &(&fm * 2.0) + &(&fr * 4.0) + &fb) * (h / 12.0);
            let err = (&fine - &coarse).iter().map(|x| x.abs()).sum::<f64>() / 15.0 / total;
            if err <= tol || depth >= 14 {
                acc += &fine;
                estimate += err;
            } else {
                let m = 0.5 * (a + b);
                stack.push((a, m, fa, fl, fm.clone(), tol / 2.0, depth + 1));
                stack.push((m, b, fm, fr, fb, tol / 2.0, depth + 1));
            }
        }
    }
    Ok(Psf::new(acc, origin, 1.0 / s, estimate))
}
