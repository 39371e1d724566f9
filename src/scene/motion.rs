//! Rigid motion of objects and the camera in world space over the exposure: translations
//! (linear, accelerated, harmonic, keyframed), rotation about an axis, and compositions.

use crate::error::{Error, Result};
use crate::geometry::{norm, Rigid};
use crate::numeric::{keyframe_segment, lerp};
use serde::{Deserialize, Serialize};

/// Rigid motion of an object in world space, as a function of time (exposure units). The object
/// is written at its pose for `t = 0`; `sum` applies its terms in order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Motion {
    /// Translation `v t`.
    Linear {
        /// Velocity, scene units per time unit.
        velocity: [f64; 3],
    },
    /// Translation `v t + a t² / 2`.
    Accel {
        /// Initial velocity (default 0).
        velocity: Option<[f64; 3]>,
        /// Acceleration.
        acceleration: [f64; 3],
    },
    /// Translation `A sin(2π t / P + φ)`.
    Harmonic {
        /// Amplitude vector.
        amplitude: [f64; 3],
        /// Period (> 0).
        period: f64,
        /// Phase in degrees (default 0).
        phase: Option<f64>,
    },
    /// Piecewise-linear translation through `[t, x, y, z]` keyframes (held outside).
    Keyframes {
        /// Keyframes, `t` strictly increasing.
        points: Vec<[f64; 4]>,
    },
    /// Rotation about the line through `centre` along `axis`, `speed` degrees per time unit
    /// (right-handed).
    Rotation {
        /// Axis direction (non-zero).
        axis: [f64; 3],
        /// A point on the axis.
        centre: [f64; 3],
        /// Degrees per time unit.
        speed: f64,
    },
    /// Composition: each term applied after the previous one.
    Sum {
        /// Terms.
        motions: Vec<Motion>,
    },
}

impl Motion {
    /// The object's transform at time `t`.
    pub fn at(&self, t: f64) -> Rigid {
        match self {
            Motion::Linear { velocity: v } => Rigid::translation(v.map(|x| x * t)),
            Motion::Accel {
                velocity,
                acceleration: a,
            } => {
                let v = velocity.unwrap_or([0.0; 3]);
                Rigid::translation([0, 1, 2].map(|k| v[k] * t + 0.5 * a[k] * t * t))
            }
            Motion::Harmonic {
                amplitude,
                period,
                phase,
            } => {
                let s = (2.0 * std::f64::consts::PI * t / period + phase.unwrap_or(0.0).to_radians()).sin();
                Rigid::translation(amplitude.map(|a| a * s))
            }
            Motion::Keyframes { points } => {
                let xyz = |p: &[f64; 4]| [p[1], p[2], p[3]];
                Rigid::translation(match keyframe_segment(points.len(), |i| points[i][0], t) {
                    None if t <= points[0][0] => xyz(&points[0]),
                    None => xyz(&points[points.len() - 1]),
                    Some(i) => {
                        let (a, b) = (points[i], points[i + 1]);
                        lerp(xyz(&a), xyz(&b), (t - a[0]) / (b[0] - a[0]))
                    }
                })
            }
            Motion::Rotation { axis, centre, speed } => Rigid::rotation(*axis, *centre, speed * t),
            Motion::Sum { motions } => motions.iter().fold(Rigid::IDENTITY, |acc, m| m.at(t).after(&acc)),
        }
    }

    pub(super) fn validate(&self, f: &str) -> Result<()> {
        let finite3 = |name: &str, v: [f64; 3]| -> Result<()> {
            for (i, x) in v.iter().enumerate() {
                crate::error::finite(&format!("{f}.{name}[{i}]"), *x)?;
            }
            Ok(())
        };
        match self {
            Motion::Linear { velocity } => finite3("velocity", *velocity),
            Motion::Accel { velocity, acceleration } => {
                finite3("velocity", velocity.unwrap_or([0.0; 3]))?;
                finite3("acceleration", *acceleration)
            }
            Motion::Harmonic {
                amplitude,
                period,
                phase,
            } => {
                finite3("amplitude", *amplitude)?;
                crate::error::positive(&format!("{f}.period"), *period)?;
                crate::error::finite(&format!("{f}.phase"), phase.unwrap_or(0.0)).map(|_| ())
            }
            Motion::Keyframes { points } => {
                if points.is_empty() {
                    return Err(Error::invalid(
                        format!("{f}.points"),
                        "[]",
                        "at least one keyframe [t, x, y, z]",
                    ));
                }
                for (i, p) in points.iter().enumerate() {
                    for (k, x) in p.iter().enumerate() {
                        crate::error::finite(&format!("{f}.points[{i}][{k}]"), *x)?;
                    }
                    if i > 0 && p[0] <= points[i - 1][0] {
                        return Err(Error::invalid(
                            format!("{f}.points[{i}]"),
                            p[0],
                            "times strictly increasing",
                        ));
                    }
                }
                Ok(())
            }
            Motion::Rotation { axis, centre, speed } => {
                finite3("axis", *axis)?;
                finite3("centre", *centre)?;
                crate::error::finite(&format!("{f}.speed"), *speed)?;
                if norm(*axis) == 0.0 {
                    return Err(Error::invalid(format!("{f}.axis"), "[0, 0, 0]", "a non-zero axis"));
                }
                Ok(())
            }
            Motion::Sum { motions } => {
                if motions.is_empty() {
                    return Err(Error::invalid(format!("{f}.motions"), "[]", "at least one motion"));
                }
                motions
                    .iter()
                    .enumerate()
                    .try_for_each(|(i, m)| m.validate(&format!("{f}.motions[{i}]")))
            }
        }
    }
}
