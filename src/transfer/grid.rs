//! The pixel-grid transfer function (THEORY §3): what the DTFT of a *rasterised* PSF must equal.
//!
//! Two independent ways to compute it, both against the analytic model and never against the
//! rasteriser's code:
//! - [`alias_sum`]: `P(f) = Σ_k H((f+k)/p) e^{−j2π(f+k)(o−½)} sinc(f+k)` per axis (`o` the origin in
//!   grid units, `p` the pitch), truncated at `|k| ≤ K` with a bound on the rest from the model's
//!   separable [`Envelope`]. Good where `H` decays fast or is band-limited.
//! - [`exact_weights`]: closed-form cell integrals (Poisson's formula turns the infinite alias sum
//!   into the finite DTFT of these), for the models whose `H` decays too slowly for a useful
//!   truncation bound: straight-line motions with a closed-form position distribution (uniform,
//!   acceleration from rest, whole-period vibration, multiple exposure), the disc (by
//!   Gauss–Legendre quadrature in the angle, independent of `psf`'s overlap formula) and the
//!   Gaussian (products of `erf` cell integrals).

use super::dtft::{cell_frequency, dtft, dtft_on_grid, phasor_error};
use super::{Envelope, Factor, Transfer};
use crate::numeric::{cospi, sinc, sinpi, CompensatedSum};
use ndarray::Array2;
use num_complex::Complex64;
use std::f64::consts::PI;

fn axis_bound(factors: &[Factor], t: f64, pitch: f64) -> f64 {
    factors.iter().map(|f| f.at(t / pitch)).product::<f64>() * sinc(t).abs().min(1.0 / (PI * t.abs()))
}

/// `Σ_{|k|>K} |H_axis((f+k)/p)| |sinc(f+k)|` bound, for `|f| ≤ 1/2`. Infinite when unbounded.
fn axis_tail(factors: &[Factor], k_max: usize, pitch: f64) -> f64 {
    let t = k_max as f64 - 0.5; // |f + k| ≥ k − 1/2 for |k| > K
    let mut c = 1.0;
    let mut beta = 0.0;
    for f in factors {
        match *f {
            Factor::Band { cut } if t / pitch >= cut => return 0.0,
            Factor::Band { .. } => {}
            Factor::Power { c: ci, alpha, from } => {
                if t / pitch < from {
                    return f64::INFINITY;
                }
                c *= ci * pitch.powf(alpha);
                beta += alpha;
            }
        }
    }
    if beta == 0.0 || t <= 0.0 {
        return f64::INFINITY;
    }
    // Σ_{k>K} c (k−½)^{−β} / (π (k−½)) ≤ ∫_{K−½}^∞ c x^{−β−1}/π dx, both signs of k.
    2.0 * c / (PI * beta * t.powf(beta))
}

/// Pixel-grid transfer function at grid frequency `(f, g)` (cycles per grid cell, `|f|, |g| ≤ ½`)
/// of a PSF whose continuous transfer function is `t`, displacement zero at `origin` (grid units),
/// `pitch` px per cell. Returns the value and a bound on the truncated terms, or `None` without a
/// separable envelope.
pub fn alias_sum(t: &Transfer, origin: [f64; 2], pitch: f64, f: f64, g: f64, k_max: usize) -> Option<(Complex64, f64)> {
    let env: Envelope = t.envelope()?;
    let k = k_max as i64;
    let term_phase = |x: f64, o: f64| Complex64::new(cospi(-2.0 * x * (o - 0.5)), sinpi(-2.0 * x * (o - 0.5)));
    // Exact factor of a delta along an unused axis: one weight at cell ⌊o⌋.
    let delta_axis = |x: f64, o: f64| Complex64::new(cospi(-2.0 * x * o.floor()), sinpi(-2.0 * x * o.floor()));
    // Terms outside a band limit are exactly zero: skip them.
    let range = |used: bool, factors: &[Factor], f: f64| {
        if !used {
            return 0..=0;
        }
        let (mut lo, mut hi) = (-k, k);
        for fac in factors {
            if let Factor::Band { cut } = *fac {
                lo = lo.max((-cut * pitch - f).ceil() as i64);
                hi = hi.min((cut * pitch - f).floor() as i64);
            }
        }
        lo..=hi
    };
    let mut sum = Complex64::new(0.0, 0.0);
    for l in range(env.uses_y, &env.y, g) {
        let gy = g + l as f64;
        let wy = if env.uses_y {
            term_phase(gy, origin[1]) * sinc(gy)
        } else {
            Complex64::new(1.0, 0.0)
        };
        for kk in range(env.uses_x, &env.x, f) {
            let fx = f + kk as f64;
            let wx = if env.uses_x {
                term_phase(fx, origin[0]) * sinc(fx)
            } else {
                Complex64::new(1.0, 0.0)
            };
            let (u, v) = (
                if env.uses_x { fx / pitch } else { 0.0 },
                if env.uses_y { gy / pitch } else { 0.0 },
            );
            sum += t.eval(u, v) * wx * wy;
        }
    }
    if !env.uses_x {
        sum *= delta_axis(f, origin[0]);
    }
    if !env.uses_y {
        sum *= delta_axis(g, origin[1]);
    }
    let bound = match (env.uses_x, env.uses_y) {
        (false, false) => 0.0,
        (true, false) => axis_tail(&env.x, k_max, pitch),
        (false, true) => axis_tail(&env.y, k_max, pitch),
        (true, true) => {
            let (ta, tb) = (axis_tail(&env.x, k_max, pitch), axis_tail(&env.y, k_max, pitch));
            let sa: f64 = (-k..=k).map(|kk| axis_bound(&env.x, f + kk as f64, pitch)).sum();
            let sb: f64 = (-k..=k).map(|l| axis_bound(&env.y, g + l as f64, pitch)).sum();
            ta * (sb + tb) + sa * tb
        }
    };
    Some((sum, bound))
}

/// Gauss–Legendre nodes and weights on `[−1, 1]` (Newton on `P_n`; accurate to a few ulp).
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n];
    for i in 0..n {
        let mut z = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                let dp = {
                    let (mut p0, mut p1) = (1.0, z);
                    for k in 2..=n {
                        let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                        p0 = p1;
                        p1 = p2;
                    }
                    n as f64 * (z * p1 - p0) / (z * z - 1.0)
                };
                x[i] = z;
                w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
                break;
            }
        }
    }
    (x, w)
}

/// Area of the disc (centre `c`, radius `r`) in `[x0, x1] × [y0, y1]` by quadrature in the angle
/// (`x = cₓ + r sin θ`, which removes the square-root endpoint singularity), split at every kink of
/// the clipped chord so each piece is smooth; 24-point Gauss–Legendre per piece. An independent
/// check of `psf::disc_cell_area`.
pub fn disc_area_quadrature(c: [f64; 2], r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    // A cell wholly inside or wholly outside the disc needs no quadrature (exact either way);
    // only the O(r) cells the circle crosses do, so a disc of radius r costs O(r²) tests and
    // O(r) quadratures, not O(r²) quadratures.
    let far = |a: f64, b: f64, m: f64| (a - m).abs().max((b - m).abs());
    let near = |a: f64, b: f64, m: f64| {
        if m < a {
            a - m
        } else if m > b {
            m - b
        } else {
            0.0
        }
    };
    if far(x0, x1, c[0]).hypot(far(y0, y1, c[1])) <= r {
        return (x1 - x0).max(0.0) * (y1 - y0).max(0.0);
    }
    if near(x0, x1, c[0]).hypot(near(y0, y1, c[1])) >= r {
        return 0.0;
    }
    let th = |x: f64| ((x - c[0]) / r).clamp(-1.0, 1.0).asin();
    let (ta, tb) = (th(x0), th(x1));
    if tb <= ta {
        return 0.0;
    }
    let mut cuts = vec![ta, tb];
    for y in [y0, y1] {
        let q = (y - c[1]).abs() / r;
        if q < 1.0 {
            let a = q.acos();
            for t in [-a, a] {
                if t > ta && t < tb {
                    cuts.push(t);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    static RULE: std::sync::OnceLock<(Vec<f64>, Vec<f64>)> = std::sync::OnceLock::new();
    let (nodes, weights) = RULE.get_or_init(|| gauss_legendre(24));
    let mut area = CompensatedSum::default();
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        for (z, wt) in nodes.iter().zip(weights) {
            let t = mid + half * z;
            let h = r * t.cos();
            let len = ((c[1] + h).min(y1) - (c[1] - h).max(y0)).max(0.0);
            area.add(wt * half * r * t.cos() * len);
        }
    }
    area.value()
}

/// A straight-line position distribution: mass on `start + s·dir`, `s ∈ [0, len]`, with CDF `cdf`.
struct Line<'a> {
    start: [f64; 2],
    dir: [f64; 2],
    len: f64,
    cdf: &'a dyn Fn(f64) -> f64,
    mass: f64,
}

/// Liang–Barsky clip of the line's parameter range to the box; `None` if it misses.
fn clip(line: &Line, x0: f64, x1: f64, y0: f64, y1: f64) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (0.0f64, line.len);
    for (p, d, a, b) in [
        (line.start[0], line.dir[0], x0, x1),
        (line.start[1], line.dir[1], y0, y1),
    ] {
        if d == 0.0 {
            if p < a || p >= b {
                return None;
            }
        } else {
            let (s0, s1) = ((a - p) / d, (b - p) / d);
            lo = lo.max(s0.min(s1));
            hi = hi.min(s0.max(s1));
        }
    }
    (hi > lo).then_some((lo, hi))
}

fn line_weights(lines: &[Line], origin: [f64; 2], pitch: f64, dims: (usize, usize)) -> Array2<f64> {
    let (nx, ny) = dims;
    let mut w = Array2::zeros((ny, nx));
    for line in lines {
        // Work in grid units.
        let g = Line {
            start: [origin[0] + line.start[0] / pitch, origin[1] + line.start[1] / pitch],
            dir: line.dir,
            len: line.len / pitch,
            cdf: line.cdf,
            mass: line.mass,
        };
        if g.len == 0.0 {
            let (i, j) = (g.start[0].floor() as usize, g.start[1].floor() as usize);
            if i < nx && j < ny {
                w[[j, i]] += g.mass;
            }
            continue;
        }
        for j in 0..ny {
            for i in 0..nx {
                if let Some((a, b)) = clip(&g, i as f64, i as f64 + 1.0, j as f64, j as f64 + 1.0) {
                    w[[j, i]] += g.mass * ((g.cdf)(b * pitch / line.len) - (g.cdf)(a * pitch / line.len));
                }
            }
        }
    }
    w
}

fn unit(v: [f64; 2]) -> ([f64; 2], f64) {
    let n = v[0].hypot(v[1]);
    if n == 0.0 {
        ([1.0, 0.0], 0.0)
    } else {
        ([v[0] / n, v[1] / n], n)
    }
}

/// Closed-form cell integrals of the continuous PSF with transfer function `t`, on a grid of
/// `dims = (nx, ny)` cells with displacement zero at `origin` (grid units) and `pitch` px per cell.
/// `None` for models without a closed form here (trapezoid, focal plane, cascades).
pub fn exact_weights(t: &Transfer, origin: [f64; 2], pitch: f64, dims: (usize, usize)) -> Option<Array2<f64>> {
    let (shift, inner) = match t {
        Transfer::Shift { d, inner } => (*d, inner.as_ref()),
        other => ([0.0; 2], other),
    };
    let lin = |s: f64| s.clamp(0.0, 1.0);
    let sqrt_cdf = |s: f64| s.clamp(0.0, 1.0).sqrt();
    let arcsine = |s: f64| 0.5 + (2.0 * s.clamp(0.0, 1.0) - 1.0).asin() / PI;
    let w = match inner {
        Transfer::Delta => line_weights(
            &[Line {
                start: shift,
                dir: [1.0, 0.0],
                len: 0.0,
                cdf: &lin,
                mass: 1.0,
            }],
            origin,
            pitch,
            dims,
        ),
        Transfer::Uniform { a } => {
            let (dir, len) = unit(*a);
            line_weights(
                &[Line {
                    start: shift,
                    dir,
                    len,
                    cdf: &lin,
                    mass: 1.0,
                }],
                origin,
                pitch,
                dims,
            )
        }
        Transfer::AccelFromRest { l } => {
            let (dir, len) = unit(*l);
            line_weights(
                &[Line {
                    start: shift,
                    dir,
                    len,
                    cdf: &sqrt_cdf,
                    mass: 1.0,
                }],
                origin,
                pitch,
                dims,
            )
        }
        Transfer::Harmonic { amp } => {
            let (dir, a) = unit(*amp);
            let start = [shift[0] - amp[0], shift[1] - amp[1]];
            line_weights(
                &[Line {
                    start,
                    dir,
                    len: 2.0 * a,
                    cdf: &arcsine,
                    mass: 1.0,
                }],
                origin,
                pitch,
                dims,
            )
        }
        Transfer::Multi { v, count, period, open } => {
            let (dir, speed) = unit(*v);
            let width = (*count - 1) as f64 * period + open;
            let lines: Vec<Line> = (0..*count)
                .map(|i| {
                    let t0 = -width / 2.0 + i as f64 * period;
                    Line {
                        start: [shift[0] + v[0] * t0, shift[1] + v[1] * t0],
                        dir,
                        len: speed * open,
                        cdf: &lin,
                        mass: 1.0 / *count as f64,
                    }
                })
                .collect();
            line_weights(&lines, origin, pitch, dims)
        }
        Transfer::Disc { radius } => {
            let (nx, ny) = dims;
            let c = [origin[0] + shift[0] / pitch, origin[1] + shift[1] / pitch];
            let r = radius / pitch;
            let mut w = Array2::zeros((ny, nx));
            if r == 0.0 {
                w[[c[1].floor() as usize, c[0].floor() as usize]] = 1.0;
            } else {
                for ((j, i), x) in w.indexed_iter_mut() {
                    *x = disc_area_quadrature(c, r, i as f64, i as f64 + 1.0, j as f64, j as f64 + 1.0) / (PI * r * r);
                }
            }
            w
        }
        Transfer::Gauss { sigma } => {
            let (nx, ny) = dims;
            let c = [origin[0] + shift[0] / pitch, origin[1] + shift[1] / pitch];
            let s = sigma / pitch;
            let axis = |n: usize, c: f64| -> Vec<f64> {
                (0..n)
                    .map(|i| {
                        if s == 0.0 {
                            f64::from(u8::from(c.floor() as usize == i))
                        } else {
                            crate::psf::gauss_interval(i as f64 - c, i as f64 + 1.0 - c, s)
                        }
                    })
                    .collect()
            };
            let (wx, wy) = (axis(nx, c[0]), axis(ny, c[1]));
            Array2::from_shape_fn((ny, nx), |(j, i)| wy[j] * wx[i])
        }
        _ => return None,
    };
    Some(w)
}

/// How a model's pixel-grid transfer function is computed.
#[derive(Debug, Clone)]
pub enum GridTransfer {
    /// DTFT of closed-form cell integrals (a PSF built from [`exact_weights`]).
    Exact {
        /// The closed-form weights on the rasterised PSF's grid.
        weights: crate::psf::Psf,
        /// L1 bound on the closed form's own rounding (`8ε` per cell).
        rounding: f64,
        /// `Σ|w|`, what each term's phasor error is relative to.
        mass: f64,
    },
    /// Truncated alias sum with its tail bound.
    Alias {
        /// The continuous transfer function.
        transfer: Transfer,
        /// Origin in grid units.
        origin: [f64; 2],
        /// Pixels per cell.
        pitch: f64,
        /// Terms per side.
        terms: usize,
    },
    /// Cascade: the product of the components' grid transfer functions (discrete convolution).
    Product(Vec<GridTransfer>),
}

impl GridTransfer {
    /// Chooses the method for `model` rasterised with `opts`: closed-form cell integrals where
    /// implemented, else an alias sum with a finite tail bound, else `None`.
    pub fn for_model(
        model: &crate::psf::spec::Model,
        opts: &crate::psf::Options,
    ) -> crate::Result<Option<GridTransfer>> {
        Self::choose(model, opts, true)
    }

    /// The alias sum alone, never the closed-form cell integrals: a second route to the same
    /// function that shares no code with the rasteriser (the closed-form cells are the
    /// rasteriser's own integrals, so comparing against them cannot catch its errors). `None`
    /// where some factor has no alias sum with a finite tail bound.
    pub fn alias_for_model(
        model: &crate::psf::spec::Model,
        opts: &crate::psf::Options,
    ) -> crate::Result<Option<GridTransfer>> {
        Self::choose(model, opts, false)
    }

    fn choose(
        model: &crate::psf::spec::Model,
        opts: &crate::psf::Options,
        exact: bool,
    ) -> crate::Result<Option<GridTransfer>> {
        let comps = model.components();
        if comps.len() > 1 {
            let mut parts = vec![];
            for (i, c) in comps.iter().enumerate() {
                // Same phase convention as `psf::build`: later factors are cell-centred.
                let o = if i == 0 { *opts } else { opts.centred() };
                match GridTransfer::choose(c, &o, exact)? {
                    Some(g) => parts.push(g),
                    None => return Ok(None),
                }
            }
            return Ok(Some(GridTransfer::Product(parts)));
        }
        let Some(t) = Transfer::for_model(model) else {
            return Ok(None);
        };
        let psf = crate::psf::build(model, opts)?;
        if let Some(w) = exact
            .then(|| exact_weights(&t, psf.origin(), psf.pitch(), psf.size()))
            .flatten()
        {
            let n = w.len() as f64;
            let weights = crate::psf::Psf::new(w, psf.origin(), psf.pitch(), 0.0);
            return Ok(Some(GridTransfer::Exact {
                mass: weights.weights().iter().map(|w| w.abs()).sum(),
                weights,
                rounding: 8.0 * f64::EPSILON * n,
            }));
        }
        // 2D sums cost (2K+1)² terms per frequency; 1D ones 2K+1.
        let both = t.envelope().is_some_and(|e| e.uses_x && e.uses_y);
        let terms = if both { 64 } else { 4096 };
        let g = GridTransfer::Alias {
            transfer: t,
            origin: psf.origin(),
            pitch: psf.pitch(),
            terms,
        };
        // Only keep it if the tail bound is finite at the worst frequency.
        let (_, b) = g.eval(0.5 / psf.pitch(), 0.5 / psf.pitch());
        Ok(b.is_finite().then_some(g))
    }

    /// `(P(u, v), bound)`: the value at `(u, v)` cycles per pixel and a bound on its error from
    /// truncation and the closed form's rounding (not the comparison's FFT rounding).
    pub fn eval(&self, u: f64, v: f64) -> (Complex64, f64) {
        match self {
            GridTransfer::Exact {
                weights,
                rounding,
                mass,
            } => {
                // The sum's rounding (2nε of the weights' mass, at most 1) and each term's phasor's.
                let n = weights.weights().len() as f64;
                let phasor = phasor_error(u, v, weights.pitch(), weights.weights().dim());
                (dtft(weights, u, v), rounding + 2.0 * n * f64::EPSILON + phasor * mass)
            }
            GridTransfer::Alias {
                transfer,
                origin,
                pitch,
                terms,
            } => {
                let (f, g) = (u * pitch, v * pitch);
                let (f, g) = (f - f.round(), g - g.round());
                alias_sum(transfer, *origin, *pitch, f, g, *terms)
                    .unwrap_or((Complex64::new(f64::NAN, 0.0), f64::INFINITY))
            }
            GridTransfer::Product(parts) => parts.iter().fold((Complex64::new(1.0, 0.0), 0.0), |(p, b), g| {
                let (q, c) = g.eval(u, v);
                (p * q, b + c)
            }),
        }
    }

    /// Value and bound at FFT grid index `(kx, ky)` of an `nx × ny` transform (exact integer
    /// twiddles for the closed-form method).
    pub fn eval_on_grid(&self, kx: usize, nx: usize, ky: usize, ny: usize, pitch: f64) -> (Complex64, f64) {
        match self {
            GridTransfer::Exact { weights, rounding, .. } => {
                let n = weights.weights().len() as f64;
                (
                    dtft_on_grid(weights.weights(), kx, nx, ky, ny),
                    rounding + 2.0 * n * f64::EPSILON,
                )
            }
            GridTransfer::Product(parts) => parts.iter().fold((Complex64::new(1.0, 0.0), 0.0), |(p, b), g| {
                let (q, c) = g.eval_on_grid(kx, nx, ky, ny, pitch);
                (p * q, b + c)
            }),
            alias => {
                let f = cell_frequency(kx, nx);
                let g = cell_frequency(ky, ny);
                alias.eval(f / pitch, g / pitch)
            }
        }
    }

    /// A short name of the method, for reports.
    pub fn method(&self) -> String {
        match self {
            GridTransfer::Exact { .. } => "closed-form cell integrals".into(),
            GridTransfer::Alias { terms, .. } => format!("alias sum, k = ±{terms}"),
            GridTransfer::Product(p) => format!(
                "product of [{}]",
                p.iter().map(|g| g.method()).collect::<Vec<_>>().join("; ")
            ),
        }
    }
}
