//! Image-plane motion paths `p(t)` in pixels over time (THEORY §2.1; the paper's r'(t), (3-2)), with position, velocity and
//! the two facts the exact rasteriser needs: where the path stops being smooth (breakpoints) and
//! a bound on its second derivative per axis (to prove that each axis is monotone on a piece).
//!
//! [`PathSpec`] is the serde type written in specs and scene files; [`Path`] is the validated,
//! precomputed form. Time is in the exposure's own units; a path is defined for all `t` (keyframed
//! paths hold their end positions outside their keyframes).
//!
//! Angles are in degrees from +x toward +y. Image `y` points down, so positive angles turn
//! clockwise on screen.

use crate::error::{finite, positive, Error, Result};
use crate::numeric::{cospi, keyframe_segment, lerp, sinpi};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A motion path as written in a spec (see the README's "Spec language").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PathSpec {
    /// No motion: the PSF is a delta.
    Still,
    /// Constant velocity: `length` pixels per time unit along `angle`, or `vector = [vx, vy]`.
    Uniform {
        /// Pixels travelled per time unit (with `angle`).
        length: Option<f64>,
        /// Direction in degrees (default 0).
        angle: Option<f64>,
        /// Velocity in pixels per time unit (instead of `length`/`angle`).
        vector: Option<[f64; 2]>,
    },
    /// Uniform acceleration `p(t) = dir·(v0 t + a t²/2)`.
    Accel {
        /// Distance covered from rest in one time unit (`a = 2·length`).
        length: Option<f64>,
        /// Acceleration in pixels per time unit squared (instead of `length`).
        acceleration: Option<f64>,
        /// Initial velocity in pixels per time unit (default 0: from rest).
        velocity: Option<f64>,
        /// Direction in degrees (default 0).
        angle: Option<f64>,
    },
    /// Harmonic vibration `p(t) = dir·A sin(2π t / P + φ)`.
    Harmonic {
        /// Amplitude `A` in pixels.
        amplitude: f64,
        /// Period `P` in time units.
        period: f64,
        /// Phase `φ` in degrees (default 0).
        phase: Option<f64>,
        /// Direction in degrees (default 0).
        angle: Option<f64>,
    },
    /// Piecewise-linear through `points = [[t, x, y], …]` (strictly increasing `t`).
    Keyframes {
        /// Keyframes `[t, x, y]`.
        points: Vec<[f64; 3]>,
    },
    /// Smooth (C¹) monotone cubic through the keyframes: Fritsch–Carlson slopes per axis, so a
    /// repeated position (stop-and-go) stays still with no overshoot.
    Spline {
        /// Keyframes `[t, x, y]`.
        points: Vec<[f64; 3]>,
    },
    /// Circular arc of `radius` pixels turning `sweep` degrees per time unit from `start` degrees.
    Arc {
        /// Radius in pixels.
        radius: f64,
        /// Angular speed in degrees per time unit (sign gives the sense).
        sweep: f64,
        /// Polar angle of the position at `t = 0`, degrees (default 0).
        start: Option<f64>,
    },
    /// Sum of paths (e.g. drift plus vibration).
    Sum {
        /// The terms.
        paths: Vec<PathSpec>,
    },
}

/// A validated path, ready to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub enum Path {
    /// `p(t) = v0 t + a t² / 2` (covers still, uniform and accelerated motion).
    Polynomial {
        /// Velocity at `t = 0`, px per time unit.
        v0: [f64; 2],
        /// Acceleration, px per time unit².
        a: [f64; 2],
    },
    /// `p(t) = amp · sin(ω t + φ)`.
    Harmonic {
        /// Amplitude vector, px.
        amp: [f64; 2],
        /// Angular frequency, rad per time unit.
        omega: f64,
        /// Phase, rad.
        phase: f64,
    },
    /// `p(t) = r (cos(θ0 + ωt), sin(θ0 + ωt)) − r (cos θ0, sin θ0)`.
    Arc {
        /// Radius, px.
        radius: f64,
        /// Angular speed, rad per time unit.
        omega: f64,
        /// Start angle, rad.
        theta0: f64,
    },
    /// Piecewise-linear (`slopes == None`) or cubic Hermite interpolation of keyframes.
    Keyframed {
        /// Keyframe times, strictly increasing.
        times: Vec<f64>,
        /// Keyframe positions.
        points: Vec<[f64; 2]>,
        /// Hermite slopes per keyframe (px per time unit), for the spline.
        slopes: Option<Vec<[f64; 2]>>,
    },
    /// Sum of paths.
    Sum(Vec<Path>),
}

fn direction(field: &str, angle_deg: Option<f64>) -> Result<[f64; 2]> {
    let a = finite(field, angle_deg.unwrap_or(0.0))? / 180.0;
    // cospi/sinpi make 90° exactly (0, 1), so an axis-aligned path has an exactly still axis.
    Ok([cospi(a), sinpi(a)])
}

fn finite2(field: &str, v: [f64; 2]) -> Result<[f64; 2]> {
    finite(&format!("{field}[0]"), v[0])?;
    finite(&format!("{field}[1]"), v[1])?;
    Ok(v)
}

fn keyframes(field: &str, points: &[[f64; 3]]) -> Result<(Vec<f64>, Vec<[f64; 2]>)> {
    if points.is_empty() {
        return Err(Error::invalid(
            format!("{field}.points"),
            "[]",
            "at least one keyframe [t, x, y]",
        ));
    }
    let mut times = Vec::with_capacity(points.len());
    let mut pos = Vec::with_capacity(points.len());
    for (i, p) in points.iter().enumerate() {
        for (j, name) in ["t", "x", "y"].iter().enumerate() {
            finite(&format!("{field}.points[{i}].{name}"), p[j])?;
        }
        if let Some(&last) = times.last() {
            if p[0] <= last {
                return Err(Error::invalid(
                    format!("{field}.points[{i}].t"),
                    p[0],
                    format!("a time greater than the previous keyframe's {last}"),
                ));
            }
        }
        times.push(p[0]);
        pos.push([p[1], p[2]]);
    }
    Ok((times, pos))
}

/// Fritsch–Carlson monotone slopes for one axis (Fritsch & Carlson 1980): zero at local extrema
/// and flat segments, limited elsewhere so the cubic never overshoots its keyframes.
fn pchip_slopes(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    if n < 2 {
        return vec![0.0; n];
    }
    let h: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
    let mut m = vec![0.0; n];
    for i in 1..n - 1 {
        if delta[i - 1] * delta[i] > 0.0 {
            let w1 = 2.0 * h[i] + h[i - 1];
            let w2 = h[i] + 2.0 * h[i - 1];
            m[i] = (w1 + w2) / (w1 / delta[i - 1] + w2 / delta[i]);
        }
    }
    // One-sided three-point ends, limited to keep monotonicity.
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| -> f64 {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s * d0 <= 0.0 {
            0.0
        } else if d0 * d1 <= 0.0 && s.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            s
        }
    };
    if n == 2 {
        m[0] = delta[0];
        m[1] = delta[0];
    } else {
        m[0] = end(h[0], h[1], delta[0], delta[1]);
        m[n - 1] = end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    }
    m
}

/// A uniform path's velocity from either `length` (with `angle`) or `vector`, never both.
fn uniform_velocity(
    field: &str,
    length: Option<f64>,
    angle: Option<f64>,
    vector: Option<[f64; 2]>,
) -> Result<[f64; 2]> {
    Ok(match (length, vector) {
        (Some(_), Some(_)) => {
            return Err(Error::invalid(
                format!("{field}.vector"),
                "given with `length`",
                "either `length` (with `angle`) or `vector`",
            ))
        }
        (None, None) => {
            return Err(Error::invalid(
                format!("{field}.length"),
                "missing",
                "`length` (px per time unit) or `vector`",
            ))
        }
        (Some(l), None) => {
            let l = finite(&format!("{field}.length"), l)?;
            let d = direction(&format!("{field}.angle"), angle)?;
            [l * d[0], l * d[1]]
        }
        (None, Some(v)) => {
            if angle.is_some() {
                return Err(Error::invalid(
                    format!("{field}.angle"),
                    "given with `vector`",
                    "no angle when `vector` sets the direction",
                ));
            }
            finite2(&format!("{field}.vector"), v)?
        }
    })
}

/// An accelerated path's acceleration from either `length` (distance from rest in one time
/// unit, `a = 2·length`) or `acceleration`, never both.
fn accel_magnitude(field: &str, length: Option<f64>, acceleration: Option<f64>) -> Result<f64> {
    Ok(match (length, acceleration) {
        (Some(l), None) => 2.0 * finite(&format!("{field}.length"), l)?,
        (None, Some(a)) => finite(&format!("{field}.acceleration"), a)?,
        (Some(_), Some(_)) => {
            return Err(Error::invalid(
                format!("{field}.acceleration"),
                "given with `length`",
                "either `length` or `acceleration`",
            ))
        }
        (None, None) => {
            return Err(Error::invalid(
                format!("{field}.length"),
                "missing",
                "`length` or `acceleration`",
            ))
        }
    })
}

impl PathSpec {
    /// Validates the spec and precomputes its evaluation form. `field` prefixes error names.
    pub fn compile(&self, field: &str) -> Result<Path> {
        Ok(match self {
            PathSpec::Still => Path::Polynomial {
                v0: [0.0; 2],
                a: [0.0; 2],
            },
            PathSpec::Uniform { length, angle, vector } => Path::Polynomial {
                v0: uniform_velocity(field, *length, *angle, *vector)?,
                a: [0.0; 2],
            },
            PathSpec::Accel {
                length,
                acceleration,
                velocity,
                angle,
            } => {
                let a = accel_magnitude(field, *length, *acceleration)?;
                let v = finite(&format!("{field}.velocity"), velocity.unwrap_or(0.0))?;
                let d = direction(&format!("{field}.angle"), *angle)?;
                Path::Polynomial {
                    v0: [v * d[0], v * d[1]],
                    a: [a * d[0], a * d[1]],
                }
            }
            PathSpec::Harmonic {
                amplitude,
                period,
                phase,
                angle,
            } => {
                let amp = finite(&format!("{field}.amplitude"), *amplitude)?;
                let period = positive(&format!("{field}.period"), *period)?;
                let phase = finite(&format!("{field}.phase"), phase.unwrap_or(0.0))?;
                let d = direction(&format!("{field}.angle"), *angle)?;
                Path::Harmonic {
                    amp: [amp * d[0], amp * d[1]],
                    omega: 2.0 * PI / period,
                    phase: phase.to_radians(),
                }
            }
            PathSpec::Keyframes { points } => {
                let (times, points) = keyframes(field, points)?;
                Path::Keyframed {
                    times,
                    points,
                    slopes: None,
                }
            }
            PathSpec::Spline { points } => {
                let (times, points) = keyframes(field, points)?;
                let xs: Vec<f64> = points.iter().map(|p| p[0]).collect();
                let ys: Vec<f64> = points.iter().map(|p| p[1]).collect();
                let mx = pchip_slopes(&times, &xs);
                let my = pchip_slopes(&times, &ys);
                let slopes = mx.into_iter().zip(my).map(|(a, b)| [a, b]).collect();
                Path::Keyframed {
                    times,
                    points,
                    slopes: Some(slopes),
                }
            }
            PathSpec::Arc { radius, sweep, start } => {
                let radius = positive(&format!("{field}.radius"), *radius)?;
                let sweep = finite(&format!("{field}.sweep"), *sweep)?;
                let start = finite(&format!("{field}.start"), start.unwrap_or(0.0))?;
                Path::Arc {
                    radius,
                    omega: sweep.to_radians(),
                    theta0: start.to_radians(),
                }
            }
            PathSpec::Sum { paths } => {
                if paths.is_empty() {
                    return Err(Error::invalid(format!("{field}.paths"), "[]", "at least one path"));
                }
                Path::Sum(
                    paths
                        .iter()
                        .enumerate()
                        .map(|(i, p)| p.compile(&format!("{field}.paths[{i}]")))
                        .collect::<Result<_>>()?,
                )
            }
        })
    }
}

/// Index of the keyframe segment holding `t`; `None` at or outside the keys.
pub(super) fn segment(times: &[f64], t: f64) -> Option<usize> {
    keyframe_segment(times.len(), |i| times[i], t)
}

impl Path {
    /// Position `p(t)` in pixels.
    pub fn position(&self, t: f64) -> [f64; 2] {
        match self {
            Path::Polynomial { v0, a } => [v0[0] * t + 0.5 * a[0] * t * t, v0[1] * t + 0.5 * a[1] * t * t],
            Path::Harmonic { amp, omega, phase } => {
                let s = (omega * t + phase).sin();
                [amp[0] * s, amp[1] * s]
            }
            Path::Arc { radius, omega, theta0 } => {
                // r(cos(θ0+φ) − cos θ0) = −2r sin(θ0 + φ/2) sin(φ/2): no cancellation for small φ.
                let half = 0.5 * omega * t;
                let s = half.sin();
                let mid = theta0 + half;
                [-2.0 * radius * mid.sin() * s, 2.0 * radius * mid.cos() * s]
            }
            Path::Keyframed { times, points, slopes } => match segment(times, t) {
                None => {
                    if t <= times[0] {
                        points[0]
                    } else {
                        points[points.len() - 1]
                    }
                }
                Some(i) => {
                    let h = times[i + 1] - times[i];
                    let s = (t - times[i]) / h;
                    let (p0, p1) = (points[i], points[i + 1]);
                    match slopes {
                        None => lerp(p0, p1, s),
                        Some(m) => {
                            let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
                            let h10 = s * (1.0 - s) * (1.0 - s);
                            let h01 = s * s * (3.0 - 2.0 * s);
                            let h11 = s * s * (s - 1.0);
                            let c = |k: usize| h00 * p0[k] + h10 * h * m[i][k] + h01 * p1[k] + h11 * h * m[i + 1][k];
                            [c(0), c(1)]
                        }
                    }
                }
            },
            Path::Sum(ps) => ps.iter().fold([0.0; 2], |acc, p| {
                let q = p.position(t);
                [acc[0] + q[0], acc[1] + q[1]]
            }),
        }
    }

    /// Velocity `p'(t)` in pixels per time unit (right derivative at keyframes).
    pub fn velocity(&self, t: f64) -> [f64; 2] {
        match self {
            Path::Polynomial { v0, a } => [v0[0] + a[0] * t, v0[1] + a[1] * t],
            Path::Harmonic { amp, omega, phase } => {
                let c = omega * (omega * t + phase).cos();
                [amp[0] * c, amp[1] * c]
            }
            Path::Arc { radius, omega, theta0 } => {
                let th = theta0 + omega * t;
                [-radius * omega * th.sin(), radius * omega * th.cos()]
            }
            Path::Keyframed { times, points, slopes } => {
                let i = if times.len() < 2 || t < times[0] || t >= times[times.len() - 1] {
                    return [0.0; 2];
                } else {
                    times.partition_point(|&k| k <= t) - 1
                };
                let h = times[i + 1] - times[i];
                let (p0, p1) = (points[i], points[i + 1]);
                match slopes {
                    None => [(p1[0] - p0[0]) / h, (p1[1] - p0[1]) / h],
                    Some(m) => {
                        let s = (t - times[i]) / h;
                        let d00 = 6.0 * s * s - 6.0 * s;
                        let d10 = 3.0 * s * s - 4.0 * s + 1.0;
                        let d01 = -d00;
                        let d11 = 3.0 * s * s - 2.0 * s;
                        let c = |k: usize| (d00 * p0[k] + d01 * p1[k]) / h + d10 * m[i][k] + d11 * m[i + 1][k];
                        [c(0), c(1)]
                    }
                }
            }
            Path::Sum(ps) => ps.iter().fold([0.0; 2], |acc, p| {
                let q = p.velocity(t);
                [acc[0] + q[0], acc[1] + q[1]]
            }),
        }
    }
}
