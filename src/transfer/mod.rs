//! Analytic transfer functions `H(u, v)` of the continuous PSFs (THEORY §2.3 and §4; the paper's (3-14) for uniform motion, (3-16) for the focal plane), frequencies in
//! cycles per pixel, phase relative to displacement zero, and the pixel-grid version (THEORY §3)
//! in [`grid`].

pub mod dtft;
pub mod grid;

use crate::numeric::{bessel_j0, bessel_j1, bessel_y1, dirichlet, fresnel_transfer, jinc, sinc};
use crate::psf::path::Path;
use crate::psf::shutter::ShutterSpec;
use crate::psf::spec::Model;
use num_complex::Complex64;
use std::f64::consts::PI;

/// An analytic transfer function.
#[derive(Debug, Clone, PartialEq)]
pub enum Transfer {
    /// `H = 1` (no blur).
    Delta,
    /// Box shutter, uniform motion from 0 to `a` (px): `sinc(ξ) e^{−jπξ}`, `ξ = u aₓ + v a_y`: the paper's (3-14) (its PSF is (3-15)).
    Uniform {
        /// Displacement over the exposure, px.
        a: [f64; 2],
    },
    /// Symmetric trapezoidal shutter (ramps `ramp`, total `length`) on velocity `v`, centred:
    /// `sinc(ξ_r) sinc(ξ_{T−r})` with `ξ_τ = τ (u vₓ + v v_y)`.
    Trapezoid {
        /// Velocity, px per time unit.
        v: [f64; 2],
        /// Ramp length.
        ramp: f64,
        /// Total length.
        length: f64,
    },
    /// `K` openings of `open` every `period` on velocity `v`, centred: `sinc(ξ_τ) D_K(ξ_Δ)`.
    Multi {
        /// Velocity, px per time unit.
        v: [f64; 2],
        /// Openings `K`.
        count: u32,
        /// `Δ`.
        period: f64,
        /// `τ`.
        open: f64,
    },
    /// Uniform motion at velocity `v` under a piecewise-linear transmittance (a tabulated shutter,
    /// or an asymmetric trapezoid): `(1/E) Σ ∫ s(t) e^{−j2πξt} dt`, `ξ = u vₓ + v v_y`, each piece
    /// in closed form about its middle, `t` from displacement zero.
    Shuttered {
        /// Velocity, px per time unit.
        v: [f64; 2],
        /// Pieces `[t0, t1, s(t0), s(t1)]`, times from displacement zero.
        pieces: Vec<[f64; 4]>,
        /// `E = ∫ s`.
        total: f64,
    },
    /// Uniform acceleration from rest over displacement `l` (px): `(C(z) − jS(z))/z`, `z = 2√ξ`,
    /// `ξ = u lₓ + v l_y` (conjugate for `ξ < 0`).
    AccelFromRest {
        /// Final displacement, px.
        l: [f64; 2],
    },
    /// Harmonic vibration of amplitude vector `amp` over whole periods, centred: `J0(2π ξ)`.
    Harmonic {
        /// Amplitude vector, px.
        amp: [f64; 2],
    },
    /// Uniform disc of `radius` px: `2 J1(2πρR) / (2πρR)`.
    Disc {
        /// Radius, px.
        radius: f64,
    },
    /// Isotropic Gaussian of standard deviation `sigma` px: `exp(−2π²σ²(u² + v²))`.
    Gauss {
        /// Standard deviation, px.
        sigma: f64,
    },
    /// Focal-plane shutter triangle `max(0, 1 − |u|/d)` (THEORY §4.3, the paper's (3-16)), `d` in cycles per pixel.
    FocalPlane {
        /// Cutoff `d`.
        cutoff: f64,
    },
    /// `inner · e^{−j2π(u dₓ + v d_y)}`: the PSF shifted by `d` px.
    Shift {
        /// Shift, px.
        d: [f64; 2],
        /// Transfer function before the shift.
        inner: Box<Transfer>,
    },
    /// Cascade: the product of the factors.
    Product(Vec<Transfer>),
}

/// `∫_{t0}^{t1} s(t) e^{−jωt} dt` for `s` linear from `s0` to `s1`: about the middle `c` with
/// half-width `h`, `e^{−jωc} [s_c 2h sinc(ωh/π) − 2j m h³ ω J(ωh)]` with `s_c` the middle value,
/// `m` the slope and `J(x) = (sin x − x cos x)/x³` (its series below 10⁻², where the closed form
/// cancels).
fn linear_piece(w: f64, p: &[f64; 4]) -> Complex64 {
    let [t0, t1, s0, s1] = *p;
    let (c, h) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
    if h <= 0.0 {
        return Complex64::new(0.0, 0.0);
    }
    let (mid, slope) = (0.5 * (s0 + s1), (s1 - s0) / (2.0 * h));
    let x = w * h;
    let j = if x.abs() < 1e-2 {
        let x2 = x * x;
        1.0 / 3.0 - x2 / 30.0 + x2 * x2 / 840.0
    } else {
        (x.sin() - x * x.cos()) / (x * x * x)
    };
    let even = mid * 2.0 * h * sinc(x / PI);
    let odd = -2.0 * slope * h * h * h * w * j;
    expj(-w * c) * Complex64::new(even, odd)
}

fn dot(a: [f64; 2], u: f64, v: f64) -> f64 {
    a[0] * u + a[1] * v
}

fn expj(phase: f64) -> Complex64 {
    Complex64::from_polar(1.0, phase)
}

/// Decay of `|H|` along one axis (see [`Transfer::envelope`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Factor {
    /// `|H| ≤ c |t|^{−α}` for `|t| ≥ from`, and `≤ 1` below.
    Power {
        /// Constant.
        c: f64,
        /// Exponent.
        alpha: f64,
        /// Threshold.
        from: f64,
    },
    /// `H = 0` for `|t| ≥ cut`.
    Band {
        /// Cutoff.
        cut: f64,
    },
}

impl Factor {
    /// The bound at `|t|`.
    pub fn at(&self, t: f64) -> f64 {
        let t = t.abs();
        match *self {
            Factor::Power { c, alpha, from } => {
                if t >= from && t > 0.0 {
                    (c * t.powf(-alpha)).min(1.0)
                } else {
                    1.0
                }
            }
            Factor::Band { cut } => {
                if t >= cut {
                    0.0
                } else {
                    1.0
                }
            }
        }
    }
}

/// A separable envelope `|H(u, v)| ≤ Πᵢ fᵢ(u) · Πⱼ gⱼ(v)`. `uses_y == false` means `H` does not
/// depend on `v` at all (the PSF is a line along x), and likewise `uses_x`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Envelope {
    /// Factors in `u`.
    pub x: Vec<Factor>,
    /// Factors in `v`.
    pub y: Vec<Factor>,
    /// Whether `H` depends on `u`.
    pub uses_x: bool,
    /// Whether `H` depends on `v`.
    pub uses_y: bool,
}

/// `sup_{x ≥ 2} √x |J1(x)| ≤ √(2 (J1(2)² + Y1(2)²))`, since `x (J1² + Y1²)` decreases for order
/// `> 1/2` (Watson, *A Treatise on the Theory of Bessel Functions*, section 13.74); so `|jinc(x)| ≤ C x^{−3/2}` for `x ≥ 2` with `C` twice that.
fn jinc_constant() -> f64 {
    let (j, y) = (bessel_j1(2.0), bessel_y1(2.0));
    2.0 * (2.0 * (j * j + y * y)).sqrt()
}

/// The Gaussian's separable envelope: per axis `e^{−a t²} t⁴` peaks at `t² = 2/a`, so
/// `e^{−a t²} ≤ (2/(a e))² t⁻⁴` for all `t`, with `a = 2π²σ²`.
fn gauss_envelope(sigma: f64) -> Envelope {
    let a = 2.0 * PI * PI * sigma * sigma;
    let f = Factor::Power {
        c: if a > 0.0 {
            (2.0 / (a * std::f64::consts::E)).powi(2)
        } else {
            1.0
        },
        alpha: if a > 0.0 { 4.0 } else { 0.0 },
        from: 0.0,
    };
    Envelope {
        x: vec![f],
        y: vec![f],
        uses_x: a > 0.0,
        uses_y: a > 0.0,
    }
}

impl Transfer {
    /// `H(u, v)`, `u, v` in cycles per pixel.
    pub fn eval(&self, u: f64, v: f64) -> Complex64 {
        match self {
            Transfer::Delta => Complex64::new(1.0, 0.0),
            Transfer::Uniform { a } => {
                let x = dot(*a, u, v);
                expj(-PI * x) * sinc(x)
            }
            Transfer::Trapezoid { v: vel, ramp, length } => {
                let x = dot(*vel, u, v);
                Complex64::new(sinc(x * ramp) * sinc(x * (length - ramp)), 0.0)
            }
            Transfer::Multi {
                v: vel,
                count,
                period,
                open,
            } => {
                let x = dot(*vel, u, v);
                Complex64::new(sinc(x * open) * dirichlet(*count, x * period), 0.0)
            }
            Transfer::Shuttered { v: vel, pieces, total } => {
                let w = 2.0 * PI * dot(*vel, u, v);
                pieces
                    .iter()
                    .fold(Complex64::new(0.0, 0.0), |acc, p| acc + linear_piece(w, p))
                    / *total
            }
            Transfer::AccelFromRest { l } => {
                let x = dot(*l, u, v);
                let h = fresnel_transfer(2.0 * x.abs().sqrt());
                if x < 0.0 {
                    h.conj()
                } else {
                    h
                }
            }
            Transfer::Harmonic { amp } => Complex64::new(bessel_j0(2.0 * PI * dot(*amp, u, v)), 0.0),
            Transfer::Disc { radius } => Complex64::new(jinc(2.0 * PI * radius * u.hypot(v)), 0.0),
            Transfer::Gauss { sigma } => Complex64::new((-2.0 * PI * PI * sigma * sigma * (u * u + v * v)).exp(), 0.0),
            Transfer::FocalPlane { cutoff } => Complex64::new((1.0 - u.abs() / cutoff).max(0.0), 0.0),
            Transfer::Shift { d, inner } => inner.eval(u, v) * expj(-2.0 * PI * dot(*d, u, v)),
            Transfer::Product(fs) => fs.iter().fold(Complex64::new(1.0, 0.0), |acc, f| acc * f.eval(u, v)),
        }
    }

    /// A separable envelope of `|H|`, or `None` where `|H|` does not decay along both axes
    /// separately (an oblique line) and an alias sum could not be bounded with it.
    pub fn envelope(&self) -> Option<Envelope> {
        // Axis-aligned line PSFs: which axis carries a vector, and its factor.
        fn line(vec: [f64; 2], f: impl Fn(f64) -> Vec<Factor>) -> Option<Envelope> {
            match (vec[0] != 0.0, vec[1] != 0.0) {
                (false, false) => Some(Envelope::default()),
                (true, false) => Some(Envelope {
                    x: f(vec[0].abs()),
                    y: vec![],
                    uses_x: true,
                    uses_y: false,
                }),
                (false, true) => Some(Envelope {
                    x: vec![],
                    y: f(vec[1].abs()),
                    uses_x: false,
                    uses_y: true,
                }),
                (true, true) => None,
            }
        }
        match self {
            Transfer::Delta => Some(Envelope::default()),
            // |sinc(x)| ≤ 1/(π|x|)
            Transfer::Uniform { a } => line(*a, |s| {
                vec![Factor::Power {
                    c: 1.0 / (PI * s),
                    alpha: 1.0,
                    from: 0.0,
                }]
            }),
            Transfer::Trapezoid { v, ramp, length } => line(*v, |s| {
                let mut f = vec![Factor::Power {
                    c: 1.0 / (PI * s * (length - ramp)),
                    alpha: 1.0,
                    from: 0.0,
                }];
                if *ramp > 0.0 {
                    f.push(Factor::Power {
                        c: 1.0 / (PI * s * ramp),
                        alpha: 1.0,
                        from: 0.0,
                    });
                }
                f
            }),
            Transfer::Multi { v, open, .. } => line(*v, |s| {
                vec![Factor::Power {
                    c: 1.0 / (PI * s * open),
                    alpha: 1.0,
                    from: 0.0,
                }]
            }),
            // By parts: |∫ s e^{−jωt}| ≤ (s at the ends + ∫|s'|)/|ω|.
            Transfer::Shuttered { v, pieces, total } => line(*v, |s| {
                let ends = pieces.first().map_or(0.0, |p| p[2]) + pieces.last().map_or(0.0, |p| p[3]);
                // Between adjacent pieces the jump is the step; across a closed gap, down to 0 and up.
                let jumps: f64 = pieces
                    .windows(2)
                    .map(|w| {
                        if w[1][0] > w[0][1] {
                            w[0][3] + w[1][2]
                        } else {
                            (w[1][2] - w[0][3]).abs()
                        }
                    })
                    .sum();
                let slopes: f64 = pieces.iter().map(|p| (p[3] - p[2]).abs()).sum();
                vec![Factor::Power {
                    c: (ends + jumps + slopes) / (total * 2.0 * PI * s),
                    alpha: 1.0,
                    from: 0.0,
                }]
            }),
            Transfer::AccelFromRest { .. } | Transfer::Harmonic { .. } => None,
            Transfer::Disc { radius } => {
                // |jinc(2πRρ)| ≤ g(ρ) with g non-increasing; ρ ≥ |u|, |v| ⇒ ≤ √(g(|u|) g(|v|)).
                let k = 2.0 * PI * radius;
                let f = Factor::Power {
                    c: jinc_constant().sqrt() * k.powf(-0.75),
                    alpha: 0.75,
                    from: 2.0 / k,
                };
                Some(Envelope {
                    x: vec![f],
                    y: vec![f],
                    uses_x: true,
                    uses_y: true,
                })
            }
            Transfer::Gauss { sigma } => Some(gauss_envelope(*sigma)),
            Transfer::FocalPlane { cutoff } => Some(Envelope {
                x: vec![Factor::Band { cut: *cutoff }],
                y: vec![],
                uses_x: true,
                uses_y: false,
            }),
            Transfer::Shift { d, inner } => {
                let mut e = inner.envelope()?;
                e.uses_x |= d[0] != 0.0;
                e.uses_y |= d[1] != 0.0;
                Some(e)
            }
            Transfer::Product(fs) => {
                let mut e = Envelope::default();
                for f in fs {
                    let g = f.envelope()?;
                    e.x.extend(g.x);
                    e.y.extend(g.y);
                    e.uses_x |= g.uses_x;
                    e.uses_y |= g.uses_y;
                }
                Some(e)
            }
        }
    }

    /// The closed form of a model's continuous transfer function, where one is implemented:
    /// box / symmetric-trapezoid / multiple-exposure shutters on uniform motion, box shutters on
    /// acceleration from rest (exposure starting at rest at `t = 0 = reference`) and on harmonic
    /// motion over whole periods; discs (not with between-the-lens blades); Gaussians; focal-plane
    /// shutters.
    pub fn for_model(model: &Model) -> Option<Transfer> {
        let shutter_spec = model.shutter.clone().unwrap_or_default();
        let shutter = shutter_spec.compile("shutter").ok()?;
        let (t0, t1) = shutter.window();
        let reference = model.reference.unwrap_or(t0);
        let path = match &model.motion {
            Some(p) => p.compile("motion").ok()?,
            None => Path::Polynomial {
                v0: [0.0; 2],
                a: [0.0; 2],
            },
        };
        let scale = |v: [f64; 2], s: f64| [v[0] * s, v[1] * s];
        // Any piecewise-linear transmittance on uniform motion, piece by piece.
        let shuttered = |v: [f64; 2]| Transfer::Shuttered {
            v,
            pieces: shutter
                .pieces()
                .iter()
                .map(|p| [p.t0 - reference, p.t1 - reference, p.value(p.t0), p.value(p.t1)])
                .collect(),
            total: shutter.total(),
        };
        // The motion's factor (dropped when it is a delta beside optics), the disc, the focal plane.
        let with_optics = |motion: Transfer| -> Transfer {
            let optics = model.disc.is_some() || model.gauss.is_some() || model.focal_plane.is_some();
            let mut factors = if motion == Transfer::Delta && optics {
                vec![]
            } else {
                vec![motion]
            };
            if let Some(d) = &model.disc {
                factors.push(Transfer::Disc { radius: d.radius });
            }
            if let Some(g) = &model.gauss {
                factors.push(Transfer::Gauss { sigma: g.sigma });
            }
            if let Some(f) = &model.focal_plane {
                factors.push(Transfer::FocalPlane { cutoff: f.cutoff });
            }
            if factors.len() == 1 {
                factors.pop().expect("one factor")
            } else {
                Transfer::Product(factors)
            }
        };
        let motion = match (&path, &shutter_spec) {
            _ if model.motion.is_none() => Transfer::Delta,
            (Path::Polynomial { v0, a }, _) if *a == [0.0; 2] => {
                let v = *v0;
                match shutter_spec {
                    ShutterSpec::Box { .. } => Transfer::Shift {
                        d: scale(v, t0 - reference),
                        inner: Box::new(Transfer::Uniform { a: scale(v, t1 - t0) }),
                    },
                    ShutterSpec::Trapezoid { ramp, open, close, .. } => {
                        let (o, c) = match (ramp, open, close) {
                            (Some(r), _, _) => (r, r),
                            (None, Some(o), Some(c)) => (o, c),
                            _ => return None,
                        };
                        if o != c {
                            return Some(with_optics(shuttered(v)));
                        }
                        let len = t1 - t0;
                        Transfer::Shift {
                            d: scale(v, t0 + len / 2.0 - reference),
                            inner: Box::new(Transfer::Trapezoid {
                                v,
                                ramp: o,
                                length: len,
                            }),
                        }
                    }
                    ShutterSpec::Multi {
                        count, period, open, ..
                    } => {
                        let centre = t0 + ((count - 1) as f64 * period + open) / 2.0;
                        Transfer::Shift {
                            d: scale(v, centre - reference),
                            inner: Box::new(Transfer::Multi { v, count, period, open }),
                        }
                    }
                    ShutterSpec::Table { .. } => shuttered(v),
                    _ => return None,
                }
            }
            (Path::Polynomial { v0, a }, ShutterSpec::Box { .. })
                if *v0 == [0.0; 2] && t0 == 0.0 && reference == 0.0 =>
            {
                Transfer::AccelFromRest {
                    l: scale(*a, 0.5 * t1 * t1),
                }
            }
            (Path::Harmonic { amp, omega, .. }, ShutterSpec::Box { .. }) => {
                let periods = (t1 - t0) * omega / (2.0 * PI);
                if (periods - periods.round()).abs() > 1e-9 * periods.max(1.0) || periods.round() < 1.0 {
                    return None;
                }
                let p = path.position(reference);
                Transfer::Shift {
                    d: [-p[0], -p[1]],
                    inner: Box::new(Transfer::Harmonic { amp: *amp }),
                }
            }
            _ => return None,
        };
        if shutter.has_blades() && model.disc.is_some() {
            return None;
        }
        Some(with_optics(motion))
    }
}
