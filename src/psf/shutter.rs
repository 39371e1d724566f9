//! Shutter transmittance `s(t) ∈ [0, 1]` over the exposure (THEORY §4.1, the paper's section 3.2).
//!
//! Every shutter compiles to pieces on which `s` is a polynomial of degree ≤ 2 (box, trapezoid,
//! multiple exposure and tabulated curves are piecewise linear; the between-the-lens shutter's
//! transmittance is the open area, `∝ c(t)²` with `c` piecewise linear). Integrals of `s` are
//! therefore exact closed forms, which is what makes motion PSFs exact (see `psf::motion`).
//! The focal-plane shutter is not a transmittance in time; it is the PSF component
//! `psf::focal_plane` and the transfer function `transfer::Transfer::FocalPlane`.

use crate::error::{non_negative, positive, Error, Result};
use serde::{Deserialize, Serialize};

/// Most openings a multiple-exposure shutter may have (each is a piece of every PSF's work).
pub const MAX_OPENINGS: u32 = 100_000;

/// A shutter as written in a spec. Times are in the exposure's units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum ShutterSpec {
    /// Fully open on `[start, start + length]`.
    Box {
        /// Opening time (default 0).
        start: Option<f64>,
        /// Exposure length (default 1).
        length: Option<f64>,
    },
    /// Linear opening ramp `open`, fully open, linear closing ramp `close` (`ramp` sets both).
    Trapezoid {
        /// Start of the opening ramp (default 0).
        start: Option<f64>,
        /// Total length including ramps (default 1).
        length: Option<f64>,
        /// Both ramps' length.
        ramp: Option<f64>,
        /// Opening ramp length.
        open: Option<f64>,
        /// Closing ramp length.
        close: Option<f64>,
    },
    /// `count` openings of length `open`, one every `period`, the first at `start`
    /// (paper figure 7d: `count = 5, period = 0.4, open = 0.2` within an exposure of 2).
    Multi {
        /// First opening (default 0).
        start: Option<f64>,
        /// Number of openings `K ≥ 1`.
        count: u32,
        /// Time between openings `Δ`.
        period: f64,
        /// Length of each opening `τ ≤ Δ`.
        open: f64,
    },
    /// Piecewise-linear curve through `points = [[t, s], …]`, `t` strictly increasing, `s ∈ [0, 1]`
    /// (as Cycles' and Arnold's shutter curves); 0 outside.
    Table {
        /// Samples `[t, s]`.
        points: Vec<[f64; 2]>,
    },
    /// Between-the-lens shutter: blades open a circular aperture linearly over `open`, hold it,
    /// close it over `close`. Transmittance is the open area, `(c(t)/c_max)²`; a defocus disc in the
    /// same PSF scales its radius by `c(t)/c_max`.
    BetweenLens {
        /// Start of opening (default 0).
        start: Option<f64>,
        /// Total length (default 1).
        length: Option<f64>,
        /// Opening time.
        open: f64,
        /// Closing time.
        close: f64,
    },
}

impl Default for ShutterSpec {
    fn default() -> Self {
        ShutterSpec::Box {
            start: None,
            length: None,
        }
    }
}

/// One piece of a compiled shutter on `[t0, t1]`: `s(t) = c0 + c1 τ + c2 τ²`, `τ = t − t0`, and the
/// relative aperture radius `c(t) = a0 + a1 τ` (1 for shutters without blades).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Start time.
    pub t0: f64,
    /// End time.
    pub t1: f64,
    /// Polynomial coefficients of `s` in `τ`.
    pub c: [f64; 3],
    /// Linear coefficients of the relative aperture radius in `τ`.
    pub aperture: [f64; 2],
}

impl Piece {
    fn linear(t0: f64, t1: f64, s0: f64, s1: f64) -> Piece {
        let slope = if t1 > t0 { (s1 - s0) / (t1 - t0) } else { 0.0 };
        Piece {
            t0,
            t1,
            c: [s0, slope, 0.0],
            aperture: [1.0, 0.0],
        }
    }

    fn blades(t0: f64, t1: f64, r0: f64, r1: f64) -> Piece {
        let slope = if t1 > t0 { (r1 - r0) / (t1 - t0) } else { 0.0 };
        Piece {
            t0,
            t1,
            c: [r0 * r0, 2.0 * r0 * slope, slope * slope],
            aperture: [r0, slope],
        }
    }

    /// `∫_{t0}^{t} s` for `t` in the piece.
    fn primitive(&self, t: f64) -> f64 {
        let x = t - self.t0;
        x * (self.c[0] + x * (self.c[1] / 2.0 + x * self.c[2] / 3.0))
    }

    /// Transmittance at `t` (inside the piece).
    pub fn value(&self, t: f64) -> f64 {
        let x = t - self.t0;
        self.c[0] + x * (self.c[1] + x * self.c[2])
    }

    /// Relative aperture radius at `t` (inside the piece).
    pub(crate) fn aperture_at(&self, t: f64) -> f64 {
        self.aperture[0] + (t - self.t0) * self.aperture[1]
    }
}

/// A validated shutter: sorted, non-overlapping pieces where `s > 0` somewhere.
#[derive(Debug, Clone, PartialEq)]
pub struct Shutter {
    pieces: Vec<Piece>,
    window: (f64, f64),
    total: f64,
    has_blades: bool,
}

fn opt(field: String, v: Option<f64>, default: f64) -> Result<f64> {
    match v {
        None => Ok(default),
        Some(x) if x.is_finite() => Ok(x),
        Some(x) => Err(Error::invalid(field, x, "a finite number")),
    }
}

/// Opening ramp `open`, flat top, closing ramp `close` on `[t0, t0 + len]`, each piece made by
/// `piece(t0, t1, value at t0, value at t1)` (transmittance or aperture radius). `both`: the
/// user gave one `ramp` for the two, so a refusal names that key.
#[allow(clippy::too_many_arguments)]
fn ramps(
    f: &dyn Fn(&str) -> String,
    t0: f64,
    len: f64,
    open: f64,
    close: f64,
    both: bool,
    piece: fn(f64, f64, f64, f64) -> Piece,
) -> Result<Vec<Piece>> {
    let key = |name: &str| f(if both { "ramp" } else { name });
    let o = non_negative(&key("open"), open)?;
    let c = non_negative(&key("close"), close)?;
    // A ramp's slope is 1/ramp: one far shorter than the exposure overflows it (1e-320 gives
    // ∞) and differs from a box by less than rounding anyway.
    for (name, r) in [("open", o), ("close", c)] {
        if r > 0.0 && r < 1e-9 * len {
            return Err(Error::invalid(
                key(name),
                r,
                format!("0 (a box) or at least 1e-9 of the length {len}"),
            ));
        }
    }
    if o + c > len * (1.0 + 1e-12) {
        let half = format!("a ramp ≤ half the length {len} (one opens, one closes)");
        return Err(if both {
            Error::invalid(key("open"), o, half)
        } else {
            let keys = format!("{} + {}", f("open"), f("close"));
            Error::invalid(keys, format!("{o} + {c}"), format!("open + close ≤ length = {len}"))
        });
    }
    let (a, b) = (t0 + o, (t0 + len - c).max(t0 + o));
    let mut p = vec![];
    if o > 0.0 {
        p.push(piece(t0, a, 0.0, 1.0));
    }
    if b > a {
        p.push(piece(a, b, 1.0, 1.0));
    }
    if c > 0.0 {
        p.push(piece(b, t0 + len, 1.0, 0.0));
    }
    Ok(p)
}

/// Shortest accepted exposure, period or opening, in the exposure's units: the slopes of ramps
/// (at least 1e-9 of a length) and the densities `1/duration` must stay finite, and 1e-100 keeps
/// them below 1e109.
pub(crate) const MIN_DURATION: f64 = 1e-100;

/// Checks a duration: finite, and at least [`MIN_DURATION`].
fn duration(field: &str, value: f64) -> Result<f64> {
    let v = positive(field, value)?;
    if v < MIN_DURATION {
        return Err(Error::invalid(
            field,
            v,
            format!("a duration of at least {MIN_DURATION:e}"),
        ));
    }
    Ok(v)
}

/// A tabulated transmittance's pieces and window: at least two samples, finite strictly
/// increasing times, transmittances in `[0, 1]`.
fn table_pieces(field: &str, points: &[[f64; 2]]) -> Result<(Vec<Piece>, (f64, f64))> {
    if points.len() < 2 {
        return Err(Error::invalid(
            format!("{field}.points"),
            points.len(),
            "at least two samples [t, s]",
        ));
    }
    for (i, p) in points.iter().enumerate() {
        if !p[0].is_finite() {
            return Err(Error::invalid(format!("{field}.points[{i}].t"), p[0], "a finite time"));
        }
        if !(p[1].is_finite() && (0.0..=1.0).contains(&p[1])) {
            return Err(Error::invalid(
                format!("{field}.points[{i}].s"),
                p[1],
                "a transmittance in [0, 1]",
            ));
        }
        if i > 0 && p[0] <= points[i - 1][0] {
            return Err(Error::invalid(
                format!("{field}.points[{i}].t"),
                p[0],
                format!("times strictly increasing (previous is {})", points[i - 1][0]),
            ));
        }
    }
    // As for the trapezoid's ramps: a step shorter than 1e-9 of the table's span has a slope
    // that overflows (a subnormal step gives ∞ and then NaN weights); a jump is two samples at
    // times 1e-9 of the span apart, or a box.
    let span = points[points.len() - 1][0] - points[0][0];
    if !span.is_finite() {
        return Err(Error::invalid(
            format!("{field}.points"),
            format!("span {span:e}"),
            "a finite span of times",
        ));
    }
    for (i, w) in points.windows(2).enumerate() {
        if w[1][0] - w[0][0] < 1e-9 * span {
            return Err(Error::invalid(
                format!("{field}.points[{}].t", i + 1),
                w[1][0],
                format!(
                    "a step of at least 1e-9 of the span {span} after the previous time {}",
                    w[0][0]
                ),
            ));
        }
    }
    let p = points
        .windows(2)
        .map(|w| Piece::linear(w[0][0], w[1][0], w[0][1], w[1][1]))
        .collect();
    Ok((p, (points[0][0], points[points.len() - 1][0])))
}

impl ShutterSpec {
    /// The same shutter `delay` later: what a film point behind a travelling curtain sees
    /// (THEORY §4.3).
    pub fn delayed(&self, delay: f64) -> ShutterSpec {
        self.time_mapped(1.0, -delay)
    }

    /// The shutter `s'(t) = s(α t + β)` (`α > 0`): times `t` become `(t − β)/α`, lengths `1/α`
    /// of theirs. Under a slit travelling with uniform motion a point's window is this map of
    /// the shutter (THEORY §4.3).
    pub(crate) fn time_mapped(&self, alpha: f64, beta: f64) -> ShutterSpec {
        let at = |t: &Option<f64>| Some((t.unwrap_or(0.0) - beta) / alpha);
        let len = |l: &Option<f64>| Some(l.unwrap_or(1.0) / alpha);
        let scaled = |l: &Option<f64>| l.map(|l| l / alpha);
        match self {
            ShutterSpec::Box { start, length } => ShutterSpec::Box {
                start: at(start),
                length: len(length),
            },
            ShutterSpec::Trapezoid {
                start,
                length,
                ramp,
                open,
                close,
            } => ShutterSpec::Trapezoid {
                start: at(start),
                length: len(length),
                ramp: scaled(ramp),
                open: scaled(open),
                close: scaled(close),
            },
            ShutterSpec::Multi {
                start,
                count,
                period,
                open,
            } => ShutterSpec::Multi {
                start: at(start),
                count: *count,
                period: period / alpha,
                open: open / alpha,
            },
            ShutterSpec::Table { points } => ShutterSpec::Table {
                points: points.iter().map(|p| [(p[0] - beta) / alpha, p[1]]).collect(),
            },
            ShutterSpec::BetweenLens {
                start,
                length,
                open,
                close,
            } => ShutterSpec::BetweenLens {
                start: at(start),
                length: len(length),
                open: open / alpha,
                close: close / alpha,
            },
        }
    }

    /// The window a film point sees when the aperture points' windows are spread by up to
    /// `±rho` around `delay` with the semicircle density of a disc's chords (a slit in front of
    /// the film, THEORY §4.3): `s ⊛ w_ρ`, tabulated at `knots` points (piecewise linear; its
    /// departure from the smooth curve is at most `max|s''| h²/8` with `h` the knot spacing,
    /// and for a box `ρ⁻²`-order near the ramps). Written by hand: no crate convolves a
    /// piecewise polynomial with this density.
    pub fn spread(&self, delay: f64, rho: f64, knots: usize) -> Result<ShutterSpec> {
        let shutter = self.compile("shutter")?;
        if rho <= 0.0 {
            return Ok(self.delayed(delay));
        }
        let (w0, w1) = shutter.window();
        let (a, b) = (w0 - rho, w1 + rho);
        let knots = knots.max(3);
        // ∫ s(t − ρ sin θ) (2/π) cos²θ dθ over θ ∈ [−π/2, π/2], by the midpoint rule in θ
        // (the density is smooth there; the shutter's kinks cost O(1/m²)).
        let m = 256;
        let value = |t: f64| {
            (0..m)
                .map(|k| {
                    let th = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * (k as f64 + 0.5) / m as f64;
                    shutter.value(t - rho * th.sin()) * th.cos().powi(2)
                })
                .sum::<f64>()
                * 2.0
                / m as f64
        };
        let points = (0..knots)
            .map(|k| {
                let t = a + (b - a) * k as f64 / (knots - 1) as f64;
                [t + delay, value(t).clamp(0.0, 1.0)]
            })
            .collect();
        Ok(ShutterSpec::Table { points })
    }

    /// Validates and compiles. `field` prefixes error names (e.g. `shutter`).
    pub fn compile(&self, field: &str) -> Result<Shutter> {
        let f = |k: &str| format!("{field}.{k}");
        let mut has_blades = false;
        let (pieces, window) = match self {
            ShutterSpec::Box { start, length } => {
                let t0 = opt(f("start"), *start, 0.0)?;
                let len = duration(&f("length"), length.unwrap_or(1.0))?;
                (vec![Piece::linear(t0, t0 + len, 1.0, 1.0)], (t0, t0 + len))
            }
            ShutterSpec::Trapezoid {
                start,
                length,
                ramp,
                open,
                close,
            } => {
                let t0 = opt(f("start"), *start, 0.0)?;
                let len = duration(&f("length"), length.unwrap_or(1.0))?;
                let (o, c, both) = match (ramp, open, close) {
                    (Some(r), None, None) => (*r, *r, true),
                    (None, Some(o), Some(c)) => (*o, *c, false),
                    (Some(_), _, _) => {
                        return Err(Error::invalid(
                            f("ramp"),
                            "given with `open`/`close`",
                            "either `ramp` or both `open` and `close`",
                        ))
                    }
                    _ => {
                        return Err(Error::invalid(
                            f("ramp"),
                            "missing",
                            "`ramp`, or both `open` and `close`",
                        ))
                    }
                };
                let p = ramps(&f, t0, len, o, c, both, Piece::linear)?;
                (p, (t0, t0 + len))
            }
            ShutterSpec::Multi {
                start,
                count,
                period,
                open,
            } => {
                let t0 = opt(f("start"), *start, 0.0)?;
                if *count == 0 || *count > MAX_OPENINGS {
                    return Err(Error::invalid(
                        f("count"),
                        count,
                        format!("1 to {MAX_OPENINGS} openings"),
                    ));
                }
                let period = duration(&f("period"), *period)?;
                let open = duration(&f("open"), *open)?;
                if open > period {
                    return Err(Error::invalid(
                        f("open"),
                        open,
                        format!("an opening no longer than period = {period}"),
                    ));
                }
                let p: Vec<Piece> = (0..*count)
                    .map(|i| {
                        let a = t0 + i as f64 * period;
                        Piece::linear(a, a + open, 1.0, 1.0)
                    })
                    .collect();
                let end = t0 + (*count - 1) as f64 * period + open;
                (p, (t0, end))
            }
            ShutterSpec::Table { points } => table_pieces(field, points)?,
            ShutterSpec::BetweenLens {
                start,
                length,
                open,
                close,
            } => {
                has_blades = true;
                let t0 = opt(f("start"), *start, 0.0)?;
                let len = duration(&f("length"), length.unwrap_or(1.0))?;
                let p = ramps(&f, t0, len, *open, *close, false, Piece::blades)?;
                (p, (t0, t0 + len))
            }
        };
        let pieces: Vec<Piece> = pieces.into_iter().filter(|p| p.t1 > p.t0).collect();
        let total: f64 = pieces.iter().map(|p| p.primitive(p.t1)).sum();
        if total.is_nan() || total <= 0.0 {
            return Err(Error::invalid(
                field.to_string(),
                format!("∫ s dt = {total}"),
                "a shutter that opens (∫ s dt > 0)",
            ));
        }
        Ok(Shutter {
            pieces,
            window,
            total,
            has_blades,
        })
    }
}

impl Shutter {
    /// The pieces, sorted by time.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// `E = ∫ s(t) dt`, exact.
    pub fn total(&self) -> f64 {
        self.total
    }

    /// The exposure window `(start, end)`.
    pub fn window(&self) -> (f64, f64) {
        self.window
    }

    /// Whether the shutter has blades whose aperture scales a defocus disc.
    pub(crate) fn has_blades(&self) -> bool {
        self.has_blades
    }

    /// `∫_a^b s(t) dt`, exact (closed form per piece).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        if b <= a {
            return 0.0;
        }
        let first = self.pieces.partition_point(|p| p.t1 <= a);
        let mut sum = 0.0;
        for p in &self.pieces[first..] {
            if p.t0 >= b {
                break;
            }
            let lo = a.max(p.t0);
            let hi = b.min(p.t1);
            if hi > lo {
                sum += p.primitive(hi) - p.primitive(lo);
            }
        }
        sum
    }

    /// The time `t` with `∫_{start}^{t} s = u·E` for `u ∈ [0, 1]` (inverse of the normalised
    /// cumulative exposure): maps uniform samples to shutter-weighted times. The piece holding
    /// the target is found by its integrals; inside a constant piece the time is closed-form,
    /// inside any other it is found by bisection to one ulp. (Every reference sample calls this,
    /// so a box shutter's closed form is most of a sample's cost saved.)
    pub fn time_at_fraction(&self, u: f64) -> f64 {
        let (w0, w1) = self.window();
        let target = u.clamp(0.0, 1.0) * self.total;
        let mut before = 0.0;
        for p in &self.pieces {
            let (lo, hi) = (p.t0.max(w0), p.t1.min(w1));
            if hi <= lo {
                continue;
            }
            let inside = p.primitive(hi) - p.primitive(lo);
            if inside > 0.0 && before + inside >= target {
                let rest = target - before;
                if p.c[1] == 0.0 && p.c[2] == 0.0 {
                    return (lo + rest / p.c[0]).clamp(lo, hi);
                }
                return bisect(lo, hi, |m| p.primitive(m) - p.primitive(lo) < rest);
            }
            before += inside;
        }
        bisect(w0, w1, |m| self.integral(w0, m) < target)
    }

    /// The times at the middle of `k` equal shares of the shutter's weight (at least one):
    /// `t_s = time_at_fraction((s + ½)/k)`, the unjittered stratified instants.
    pub fn stratum_midpoints(&self, k: usize) -> Vec<f64> {
        let k = k.max(1);
        (0..k)
            .map(|s| self.time_at_fraction((s as f64 + 0.5) / k as f64))
            .collect()
    }

    /// Transmittance `s(t)` (0 outside the pieces).
    pub fn value(&self, t: f64) -> f64 {
        let i = self.pieces.partition_point(|p| p.t1 < t);
        match self.pieces.get(i) {
            Some(p) if p.t0 <= t => p.value(t),
            _ => 0.0,
        }
    }

    /// The time intervals where the shutter may be open, merged where pieces touch.
    pub(crate) fn open_intervals(&self) -> Vec<(f64, f64)> {
        let mut out: Vec<(f64, f64)> = vec![];
        for p in &self.pieces {
            if p.c == [0.0; 3] {
                continue;
            }
            match out.last_mut() {
                Some(last) if last.1 >= p.t0 => last.1 = last.1.max(p.t1),
                _ => out.push((p.t0, p.t1)),
            }
        }
        out
    }
}

/// The point of `[a, b]` where `below` turns false, by bisection to one ulp.
fn bisect(a: f64, b: f64, below: impl Fn(f64) -> bool) -> f64 {
    let (mut a, mut b) = (a, b);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if below(m) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}
