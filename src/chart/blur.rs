//! Blurs across an edge known in closed form: the line spread function's transfer along the
//! normal and the second antiderivative of the blurred step, which the exact pixel integral of
//! [`super::SlantedEdge::picture`] needs.

use crate::numeric::{bessel_j0, fresnel_transfer, jinc, sinc};
use std::f64::consts::PI;

/// A line spread function across an edge, each centred on the edge (its mean at 0 where the
/// shape is symmetric; acceleration's support is centred).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EdgeBlur {
    /// A B-spline: a box of `width` pixels convolved with itself `order − 1` times (order 0 is
    /// no blur, order 1 uniform motion along the normal, order 2 a triangle).
    BSpline {
        /// Boxes convolved.
        order: u32,
        /// Width of each box, pixels.
        width: f64,
    },
    /// A Gaussian of standard deviation `sigma` pixels (an optical blur's usual model).
    Gaussian {
        /// Standard deviation, pixels.
        sigma: f64,
    },
    /// Uniform acceleration from rest over `length` pixels: the LSF `1/(2√(Ls))` on `[0, L]`
    /// (shifted by `L/2`), transfer `|∫₀¹ exp(−2πi f L t²) dt|`.
    Accel {
        /// Distance covered, pixels.
        length: f64,
    },
    /// A defocus disc of `radius` pixels, projected onto the normal (a semicircle), transfer
    /// `2J₁(2πRf)/(2πRf)`.
    Disc {
        /// Radius, pixels.
        radius: f64,
    },
    /// Harmonic vibration along the normal over whole periods with `amplitude` pixels: the
    /// arcsine LSF, transfer `J₀(2πAf)`.
    Harmonic {
        /// Amplitude, pixels.
        amplitude: f64,
    },
}

impl EdgeBlur {
    /// No blur (the pixel aperture alone).
    pub const NONE: EdgeBlur = EdgeBlur::BSpline { order: 0, width: 1.0 };

    /// `|L̂(f)|`, `f` along the normal in cycles per pixel.
    pub fn transfer(&self, f: f64) -> f64 {
        match *self {
            EdgeBlur::BSpline { order, width } => sinc(f * width).abs().powi(order as i32),
            EdgeBlur::Gaussian { sigma } => (-2.0 * (PI * sigma * f).powi(2)).exp(),
            EdgeBlur::Accel { length } => fresnel_transfer(2.0 * (f.abs() * length).sqrt()).norm(),
            EdgeBlur::Disc { radius } => jinc(2.0 * PI * radius * f).abs(),
            EdgeBlur::Harmonic { amplitude } => bessel_j0(2.0 * PI * amplitude * f).abs(),
        }
    }

    /// The true SFR of a picture of this edge at `angle_deg` from the vertical, at `f` along the
    /// normal: the blur's transfer times the pixel square's, projected onto the normal.
    pub fn truth(&self, f: f64, angle_deg: f64) -> f64 {
        let (s, c) = angle_deg.to_radians().sin_cos();
        self.transfer(f) * (sinc(f * c) * sinc(f * s)).abs()
    }

    /// The lowest frequency along the normal where [`EdgeBlur::truth`] falls to `level` (a scan
    /// in steps of 10⁻³ cycles per pixel, then bisection to rounding); `None` if it stays above
    /// `level` up to 4 cycles per pixel.
    pub fn crossing(&self, level: f64, angle_deg: f64) -> Option<f64> {
        let t = |f: f64| self.truth(f, angle_deg);
        let mut f = 0.0;
        while t(f + 1e-3) >= level {
            f += 1e-3;
            if f > 4.0 {
                return None;
            }
        }
        let (mut lo, mut hi) = (f, f + 1e-3);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if t(m) >= level {
                lo = m;
            } else {
                hi = m;
            }
        }
        Some(lo)
    }

    /// How far the LSF reaches from the edge, pixels (the Gaussian's to 8σ, where its tail is
    /// below 10⁻¹⁵).
    pub fn reach(&self) -> f64 {
        match *self {
            EdgeBlur::BSpline { order, width } => width * order as f64 / 2.0,
            EdgeBlur::Gaussian { sigma } => 8.0 * sigma,
            EdgeBlur::Accel { length } => length / 2.0,
            EdgeBlur::Disc { radius } => radius,
            EdgeBlur::Harmonic { amplitude } => amplitude,
        }
    }

    /// `G(s) = ∫∫ (step ⊛ LSF)`, with `G = 0` left of the LSF's support and `s²/2 + const` right
    /// of it.
    pub fn esf2(&self, s: f64) -> f64 {
        match *self {
            EdgeBlur::BSpline { order, width } => bspline_esf2(order, width, s),
            EdgeBlur::Gaussian { sigma } => {
                // ((s² + σ²)/2)·Φ(s/σ) + (sσ/2)·φ(s/σ): differentiate twice to get Φ(s/σ).
                let u = s / sigma;
                let cdf = 0.5 * libm::erfc(-u / std::f64::consts::SQRT_2);
                let pdf = (-0.5 * u * u).exp() / (2.0 * PI).sqrt();
                0.5 * (s * s + sigma * sigma) * cdf + 0.5 * s * sigma * pdf
            }
            EdgeBlur::Accel { length } => {
                let (l, s) = (length, s + length / 2.0);
                if s <= 0.0 {
                    0.0
                } else if s <= l {
                    4.0 / 15.0 * s.powf(2.5) / l.sqrt()
                } else {
                    4.0 / 15.0 * l * l + 2.0 / 3.0 * l * (s - l) + (s - l).powi(2) / 2.0
                }
            }
            EdgeBlur::Disc { radius } => disc_esf2(radius, s),
            EdgeBlur::Harmonic { amplitude } => harmonic_esf2(amplitude, s),
        }
    }
}

/// The order-th central difference of `t₊^(order+2)/(order+2)!` (the step integrated twice
/// more), divided by `width^order`.
fn bspline_esf2(order: u32, width: f64, s: f64) -> f64 {
    let k = order as i32;
    let fact: f64 = (1..=k + 2).map(f64::from).product();
    let q = |t: f64| t.max(0.0).powi(k + 2) / fact;
    let mut sum = 0.0;
    let mut binom = 1.0;
    for i in 0..=k {
        let shift = (k as f64 / 2.0 - i as f64) * width;
        sum += if i % 2 == 0 { binom } else { -binom } * q(s + shift);
        binom = binom * (k - i) as f64 / (i + 1) as f64;
    }
    sum / width.powi(k)
}

/// With `u = s/R`: `R²[u²/4 + ((u²/2 + 1/8) asin u + (13u/24 + u³/12)√(1 − u²))/π + 1/16]`
/// inside, `s²/2 + R²/8` beyond.
fn disc_esf2(r: f64, s: f64) -> f64 {
    let u = s / r;
    if u <= -1.0 {
        0.0
    } else if u >= 1.0 {
        s * s / 2.0 + r * r / 8.0
    } else {
        let root = (1.0 - u * u).max(0.0).sqrt();
        r * r
            * (u * u / 4.0
                + ((u * u / 2.0 + 0.125) * u.asin() + (13.0 * u / 24.0 + u.powi(3) / 12.0) * root) / PI
                + 1.0 / 16.0)
    }
}

/// `s²/4 + [(s²/2 + A²/4) asin(s/A) + (3s/4)√(A² − s²)]/π + A²/8` inside, `s²/2 + A²/4` beyond.
fn harmonic_esf2(a: f64, s: f64) -> f64 {
    if s <= -a {
        0.0
    } else if s >= a {
        s * s / 2.0 + a * a / 4.0
    } else {
        let root = (a * a - s * s).max(0.0).sqrt();
        s * s / 4.0 + ((s * s / 2.0 + a * a / 4.0) * (s / a).asin() + 0.75 * s * root) / PI + a * a / 8.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each `G''` (by a central second difference) is the blurred step: 0 far left, 1 far right,
    /// ½ at the centre of a symmetric LSF.
    #[test]
    fn every_second_antiderivative_is_a_step_blurred() {
        let blurs = [
            EdgeBlur::BSpline { order: 2, width: 3.0 },
            EdgeBlur::Gaussian { sigma: 1.5 },
            EdgeBlur::Disc { radius: 2.0 },
            EdgeBlur::Harmonic { amplitude: 2.5 },
        ];
        let h = 1e-3;
        let second = |b: &EdgeBlur, s: f64| (b.esf2(s + h) - 2.0 * b.esf2(s) + b.esf2(s - h)) / (h * h);
        for b in &blurs {
            let r = b.reach() + 1.0;
            assert!(second(b, -r).abs() < 1e-6, "{b:?}");
            assert!((second(b, r) - 1.0).abs() < 1e-6, "{b:?}");
            assert!((second(b, 0.0) - 0.5).abs() < 1e-6, "{b:?}");
        }
        let accel = EdgeBlur::Accel { length: 4.0 };
        assert!((second(&accel, 3.0) - 1.0).abs() < 1e-6 && second(&accel, -3.0).abs() < 1e-6);
    }
}
