//! The pictures a target's renders should be, in closed form (THEORY §10.2), and how far a
//! sampled reference may stray from its own.
//!
//! Every pixel of a render is the mean of `s²` point samples at `((a + ½)/s, (b + ½)/s)` inside
//! it. A sample at signed distance `u` (pixels, along the normal towards the triangle) from the
//! edge at the instant is lit while the edge's displacement along the normal, `g(t) = n·d(t)`, is
//! below `u`: its expected value over the exposure is the shutter's mass of `{t : g(t) < u}`
//! (for a still edge behind a thin lens, the part of the defocus disc beyond the edge). The
//! instantaneous picture is the same sum at `g = 0`; the paper's method's is the instantaneous
//! picture convolved with the model's pixel-cell integrals.

use super::rendered_target::EdgeTarget;
use blurlab::blur::band_lines;
use blurlab::blur::Settings;
use blurlab::error::Result;
use blurlab::psf::{Model, Options, PathSpec, Shutter};
use blurlab::scene::Timing;
use blurlab::transfer::{grid::exact_weights, Transfer};
use ndarray::Array2;

/// A target's closed-form pictures (first band) and the reference's noise bound.
#[derive(Debug, Clone)]
pub struct Expected {
    /// The reference's expectation over its time (and lens) samples.
    pub reference: Array2<f64>,
    /// The paper's method: the instant convolved with the model's cell integrals.
    pub paper: Array2<f64>,
    /// The variance of each pixel of the reference with `time_samples` per point sample (exact,
    /// for independent draws; see `Exposure::lit`).
    pub variance: Array2<f64>,
    /// Monotone pieces of `g` over the exposure (the most times a sample's light can switch).
    pub pieces: usize,
    /// `(g, w)` per interval of the time grid: the displacement along the normal at its middle
    /// and its share of the shutter's mass (exact per piece), from which the reference picture's
    /// own transfer function follows without the model (see [`Expected::reference_transfer`]).
    pub phases: Vec<(f64, f64)>,
    /// Largest change of `g` over one interval of the time grid, pixels.
    pub step: f64,
    /// Defocus disc radius, pixels (0: none).
    pub defocus: f64,
    /// The cell integrals the paper's picture is convolved with.
    pub kernel: Array2<f64>,
    /// Grid position of displacement zero in `kernel`.
    pub origin: [f64; 2],
}

/// The monotone pieces of `g` on the target's time grid, each as the index range of its samples.
fn monotone_pieces(g: &[f64]) -> Vec<(usize, usize)> {
    let mut pieces = vec![];
    let (mut start, mut direction) = (0usize, 0.0f64);
    for i in 0..g.len() - 1 {
        let step = (g[i + 1] - g[i]).signum() * f64::from(g[i + 1] != g[i]);
        if step != 0.0 && direction != 0.0 && step != direction {
            pieces.push((start, i));
            start = i;
        }
        if step != 0.0 {
            direction = step;
        }
    }
    pieces.push((start, g.len() - 1));
    pieces
}

/// When a point sample at distance `u` is lit: `g` between samples is the chord (its departure
/// from the path is at most `max|g''|·Δt²/8`, below 10⁻⁷ px for every built-in target at
/// [`super::rendered_target::TIME_STEPS`]).
struct Exposure<'a> {
    g: Vec<f64>,
    times: &'a [f64],
    pieces: Vec<(usize, usize)>,
    shutter: &'a Shutter,
    total: f64,
    disc: f64,
    /// The reference's samples per point sample.
    draws: f64,
}

impl Exposure<'_> {
    /// The lit part of the exposure as intervals of its fraction `q ∈ [0, 1]` (the shutter's
    /// normalised cumulative mass, in which the reference's time strata are equal).
    fn lit_fractions(&self, u: f64) -> Vec<(f64, f64)> {
        let (g, t) = (&self.g, self.times);
        let q = |time: f64| self.shutter.integral(t[0], time) / self.total;
        let mut out = vec![];
        for &(a, b) in &self.pieces {
            let n = b - a + 1;
            // The samples of a piece with g < u: a prefix (rising) or a suffix (falling).
            let (lo, hi) = if g[b] >= g[a] {
                match g[a..=b].partition_point(|&v| v < u) {
                    0 => continue,
                    c if c == n => (t[a], t[b]),
                    c => (t[a], crossing(t, g, a + c - 1, u)),
                }
            } else {
                match g[a..=b].partition_point(|&v| v >= u) {
                    p if p == n => continue,
                    0 => (t[a], t[b]),
                    p => (crossing(t, g, a + p - 1, u), t[b]),
                }
            };
            out.push((q(lo), q(hi)));
        }
        out
    }

    /// `(p, var)`: the expected value of a point sample at `u` (the lit fraction) and the
    /// variance of the reference's estimate of it. Behind a lens, its `N` lens points are
    /// independent uniform draws on the disc: `p(1 − p)/N`. Through a pinhole, its `N` times are
    /// one uniform draw in each of `N` equal strata of `q`: `Σ_k p_k(1 − p_k)/N²`, with `p_k`
    /// the lit share of stratum `k`, non-zero only in strata that hold an end of a lit interval.
    fn lit(&self, u: f64) -> (f64, f64) {
        if self.disc > 0.0 {
            let p = disc_beyond(u, self.disc);
            return (p, p * (1.0 - p) / self.draws);
        }
        let lit = self.lit_fractions(u);
        let p: f64 = lit.iter().map(|(a, b)| b - a).sum();
        let n = self.draws;
        let mut strata: Vec<f64> = lit
            .iter()
            .flat_map(|&(a, b)| [a, b])
            .map(|q| (q * n).floor().clamp(0.0, n - 1.0))
            .collect();
        strata.sort_by(f64::total_cmp);
        strata.dedup();
        let var = strata
            .iter()
            .map(|&k| {
                let (lo, hi) = (k / n, (k + 1.0) / n);
                let share = lit.iter().map(|&(a, b)| (b.min(hi) - a.max(lo)).max(0.0)).sum::<f64>() * n;
                share * (1.0 - share)
            })
            .sum::<f64>()
            / (n * n);
        (p, var.max(0.0))
    }
}

/// Where the chord of `g` between samples `k` and `k + 1` (which straddle `u`) meets `u`.
fn crossing(t: &[f64], g: &[f64], k: usize, u: f64) -> f64 {
    t[k] + (u - g[k]) / (g[k + 1] - g[k]) * (t[k + 1] - t[k])
}

/// The part of a uniform disc of radius `r` beyond a line at signed distance `u` from its
/// centre on the disc's side: `½ + (u√(r² − u²) + r² asin(u/r)) / (π r²)`.
fn disc_beyond(u: f64, r: f64) -> f64 {
    blurlab::numeric::disc_share_below(u / r)
}

impl Expected {
    /// The closed-form pictures of `target`, the reference taken with `time_samples` per point
    /// sample, and stage 2's kernel: the cell integrals of `target.model`'s closed form.
    pub fn of(target: &EdgeTarget, shutter: &Shutter, time_samples: u32) -> Result<Expected> {
        // The instant's edge: under a curtain, each sample's delay moves it (see `Skew`).
        let (n, a0) = target
            .skew
            .map_or((target.normal, target.point), |k| (k.normal, k.point));
        let lag = |x: f64, y: f64| match (target.skew, target.curtain) {
            (Some(k), Some(t)) => (n[0] * k.velocity[0] + n[1] * k.velocity[1]) * t.delay(x, y, None),
            _ => 0.0,
        };
        let g: Vec<f64> = target.displacement.iter().map(|d| n[0] * d[0] + n[1] * d[1]).collect();
        let pieces = monotone_pieces(&g);
        let step = g.windows(2).map(|p| (p[1] - p[0]).abs()).fold(0.0, f64::max);
        let total = shutter.total();
        let phases: Vec<(f64, f64)> = (0..g.len() - 1)
            .map(|k| {
                let (t, next) = (target.times[k], target.times[k + 1]);
                (0.5 * (g[k] + g[k + 1]), shutter.integral(t, next) / total)
            })
            .filter(|p| p.1 > 0.0)
            .collect();
        let exposure = Exposure {
            pieces: pieces.clone(),
            g,
            times: &target.times,
            shutter,
            total,
            disc: target.defocus,
            draws: f64::from(time_samples.max(1)),
        };
        let (w, h, s) = (target.width, target.height, target.samples);
        let (bright, dark) = target.levels;
        let contrast = bright - dark;
        // Sums over a pixel's point samples of `f(u)` (`u` at the instant, less the curtain's
        // lag when `delayed`), for any pixel (inside the frame or not).
        let sample = |i: i64, j: i64, a: usize, b: usize, delayed: bool| {
            let x = i as f64 + (a as f64 + 0.5) / s as f64;
            let y = j as f64 + (b as f64 + 0.5) / s as f64;
            n[0] * (x - a0[0]) + n[1] * (y - a0[1]) - if delayed { lag(x, y) } else { 0.0 }
        };
        let pixel = |i: i64, j: i64, delayed: bool, f: &dyn Fn(f64) -> (f64, f64)| {
            let (mut sum, mut var) = (0.0, 0.0);
            for b in 0..s {
                for a in 0..s {
                    let (p, v) = f(sample(i, j, a, b, delayed));
                    sum += p;
                    var += v;
                }
            }
            let m = (s * s) as f64;
            // The point samples are independent: the mean's variance is Σ var / m².
            (dark + contrast * sum / m, contrast * contrast * var / (m * m))
        };
        let both = Array2::from_shape_fn((h, w), |(j, i)| pixel(i as i64, j as i64, true, &|u| exposure.lit(u)));
        let reference = both.mapv(|p| p.0);
        let variance = both.mapv(|p| p.1);
        let instant = |i: i64, j: i64| pixel(i, j, false, &|u| (f64::from(u > 0.0), 0.0)).0;
        let (kernel, origin) = cell_integrals(&target.model)?;
        let bands = band_kernels(target)?;
        let paper = Array2::from_shape_fn((h, w), |(j, i)| {
            let (kernel, origin) = bands
                .iter()
                .find(|b| {
                    (b.0..b.1).contains(&if target.curtain.is_some_and(|t| t.vertical()) {
                        j
                    } else {
                        i
                    })
                })
                .map_or((&kernel, origin), |b| (&b.2, b.3));
            kernel
                .indexed_iter()
                .filter(|(_, k)| **k != 0.0)
                .map(|((cy, cx), k)| {
                    // Cell centres sit a whole number of pixels from displacement zero.
                    let dx = (cx as f64 + 0.5 - origin[0]).round() as i64;
                    let dy = (cy as f64 + 0.5 - origin[1]).round() as i64;
                    k * instant(i as i64 - dx, j as i64 - dy)
                })
                .sum()
        });
        Ok(Expected {
            reference,
            paper,
            variance,
            pieces: pieces.len(),
            step,
            phases,
            defocus: target.defocus,
            kernel,
            origin,
        })
    }

    /// `|Ĝ(f)|` of the reference picture along the normal, before the aperture: the shutter-
    /// weighted mean of `e^{−2πi f g(t)}` over the time grid (each interval's phase at its middle:
    /// an error of at most [`Expected::phase_error`]), times the defocus disc's `|jinc(2π r f)|`. It comes from the scene's own
    /// motion, not from the model, so the estimator's error measured against it cannot hide a
    /// wrong model.
    pub fn reference_transfer(&self, f: f64) -> f64 {
        let w = -2.0 * std::f64::consts::PI * f;
        let (re, im) = self.phases.iter().fold((0.0, 0.0), |(re, im), (g, m)| {
            (re + m * (w * g).cos(), im + m * (w * g).sin())
        });
        let disc = if self.defocus > 0.0 {
            blurlab::numeric::jinc(2.0 * std::f64::consts::PI * self.defocus * f).abs()
        } else {
            1.0
        };
        re.hypot(im) * disc
    }

    /// Bound on [`Expected::reference_transfer`]'s error at `f`: the phase is taken at each
    /// interval's middle, off by at most `π f Δg` at its ends, and the chord's mean of
    /// `e^{iθ}` over `±θ` is `sinc`-close to 1 within `θ²/6 ≤ (π f Δg)²/6`.
    pub fn phase_error(&self, f: f64) -> f64 {
        (std::f64::consts::PI * f * self.step).powi(2) / 6.0
    }

    /// `|K̂(u, v)|`: the DTFT of the paper's kernel, the paper's picture's transfer function
    /// before the aperture.
    pub fn paper_transfer(&self, u: f64, v: f64) -> f64 {
        let w = -2.0 * std::f64::consts::PI;
        let (re, im) =
            self.kernel
                .indexed_iter()
                .filter(|(_, k)| **k != 0.0)
                .fold((0.0, 0.0), |(re, im), ((cy, cx), k)| {
                    let phase = w * (u * (cx as f64 + 0.5 - self.origin[0]) + v * (cy as f64 + 0.5 - self.origin[1]));
                    (re + k * phase.cos(), im + k * phase.sin())
                });
        re.hypot(im)
    }
}

/// The model's pixel-cell integrals in closed form where [`exact_weights`] has them, else the
/// rasteriser's (trapezoid and multiple-exposure shutters; `validate` holds both against the
/// alias sum of the analytic H), with displacement zero at a pixel centre as stage 2 puts it;
/// and the grid position of displacement zero.
fn cell_integrals(model: &Model) -> Result<(Array2<f64>, [f64; 2])> {
    let opts = Options::default();
    let psf = blurlab::psf::build(model, &opts)?;
    let exact = Transfer::for_model(model).and_then(|t| exact_weights(&t, psf.origin(), psf.pitch(), psf.size()));
    Ok((exact.unwrap_or_else(|| psf.weights().clone()), psf.origin()))
}

/// A band of frame lines `[lo, hi)` and the cell integrals (with their origin) stage 2 blurs it
/// with under a travelling curtain.
type Band = (usize, usize, Array2<f64>, [f64; 2]);

/// Stage 2's bands for a skewed target (none otherwise), laid out as [`blurlab::blur::bands`]
/// lays them over stage 1's margined images: each the uniform motion's cell integrals under
/// the scene's shutter delayed to the band's centre.
fn band_kernels(target: &EdgeTarget) -> Result<Vec<Band>> {
    let (Some(skew), Some(scene_timing)) = (target.skew, target.curtain) else {
        return Ok(vec![]);
    };
    let settings = Settings::default();
    let margin = target.margin;
    let timing = Timing {
        margin: margin as f64,
        ..scene_timing
    };
    let speed = skew.velocity[0].hypot(skew.velocity[1]);
    let lines = band_lines(speed, &timing, &settings);
    let extent = timing.extent as usize + 2 * margin;
    let reference = target.model.reference.unwrap_or(0.0);
    let shutter = target.model.shutter.clone().unwrap_or_default();
    let (w0, w1) = shutter.compile("shutter")?.window();
    let (a, b) = timing.span((extent, extent));
    let at = |t: f64| {
        [
            t,
            skew.velocity[0] * (t - reference),
            skew.velocity[1] * (t - reference),
        ]
    };
    let path = PathSpec::Keyframes {
        points: vec![at(w0 + a - 1.0), at(w1 + b + 1.0)],
    };
    let mut out = vec![];
    let mut start = 0;
    while start < extent {
        let end = if lines == usize::MAX {
            extent
        } else {
            ((start / lines + 1) * lines).min(extent)
        };
        let model = Model {
            motion: Some(path.clone()),
            shutter: Some(shutter.delayed(timing.band_delay(0.5 * (start + end) as f64))),
            ..target.model.clone()
        };
        let (kernel, origin) = cell_integrals(&model)?;
        // Frame lines of this band.
        let (lo, hi) = (start.saturating_sub(margin), end.saturating_sub(margin));
        if hi > lo {
            out.push((lo, hi, kernel, origin));
        }
        start = end;
    }
    Ok(out)
}
