//! The families a kernel is identified as, and each one's parameters: the three straight-line
//! motions under a box shutter (uniform, acceleration from rest, vibration over whole periods),
//! the defocus disc and the Gaussian. A parameter vector is `[extent, x₀, y₀]` and, for the
//! motions, the angle: the extent (length, amplitude, radius or σ, pixels), where displacement
//! zero sits in the kernel's grid (cell corners at the integers), and the direction.

use crate::psf::{DiscSpec, GaussSpec, Model, PathSpec};

/// A family the fit tries.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Constant speed along a line.
    Uniform,
    /// Acceleration from rest along a line.
    Accel,
    /// Vibration along a line over whole periods.
    Harmonic,
    /// A uniform defocus disc.
    Disc,
    /// An isotropic Gaussian (cell integrals).
    Gauss,
}

impl Family {
    /// Every family, in the order tried.
    pub const ALL: [Family; 5] = [
        Family::Uniform,
        Family::Accel,
        Family::Harmonic,
        Family::Disc,
        Family::Gauss,
    ];

    /// The family's spec kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Family::Uniform => "uniform",
            Family::Accel => "accel",
            Family::Harmonic => "harmonic",
            Family::Disc => "disc",
            Family::Gauss => "gauss",
        }
    }

    /// The extent's name in the spec language.
    pub fn extent_name(&self) -> &'static str {
        match self {
            Family::Uniform | Family::Accel => "length",
            Family::Harmonic => "amplitude",
            Family::Disc => "radius",
            Family::Gauss => "sigma",
        }
    }

    /// Whether the family has a direction (the motions do; the disc and the Gaussian do not).
    pub(crate) fn has_angle(&self) -> bool {
        matches!(self, Family::Uniform | Family::Accel | Family::Harmonic)
    }

    /// What the family's kernel looks like, in words (for verdicts).
    pub fn density(&self) -> &'static str {
        match self {
            Family::Uniform => "constant speed (an even density along the path)",
            Family::Accel => "a path that accelerates from rest (density falling as 1/√distance)",
            Family::Harmonic => "a vibration (density peaked at the turning points)",
            Family::Disc => "a defocus disc (an even density over a circle)",
            Family::Gauss => "a Gaussian blur (a bell-shaped density)",
        }
    }

    /// The family of a model, if it is one of these alone.
    pub fn of(model: &Model) -> Option<Family> {
        let optics = (model.disc.is_some(), model.gauss.is_some(), model.focal_plane.is_some());
        match (&model.motion, optics) {
            (Some(PathSpec::Uniform { .. }), (false, false, false)) => Some(Family::Uniform),
            (Some(PathSpec::Accel { .. }), (false, false, false)) => Some(Family::Accel),
            (Some(PathSpec::Harmonic { .. }), (false, false, false)) => Some(Family::Harmonic),
            (None, (true, false, false)) => Some(Family::Disc),
            (None, (false, true, false)) => Some(Family::Gauss),
            _ => None,
        }
    }

    /// The model for parameter vector `p` (the position does not enter: it is the raster's).
    pub(super) fn model(&self, p: &[f64]) -> Model {
        let (extent, angle) = (p[0], p.get(3).copied());
        let motion = match self {
            Family::Uniform => Some(PathSpec::Uniform {
                length: Some(extent),
                angle,
                vector: None,
            }),
            Family::Accel => Some(PathSpec::Accel {
                length: Some(extent),
                acceleration: None,
                velocity: None,
                angle,
            }),
            Family::Harmonic => Some(PathSpec::Harmonic {
                amplitude: extent,
                period: 1.0,
                phase: None,
                angle,
            }),
            Family::Disc | Family::Gauss => None,
        };
        Model {
            motion,
            disc: (*self == Family::Disc).then_some(DiscSpec { radius: extent }),
            gauss: (*self == Family::Gauss).then_some(GaussSpec { sigma: extent }),
            ..Model::default()
        }
    }

    /// A starting parameter vector from the kernel's moments: `centroid` (grid units), the
    /// variance along and across its principal axis (pixels², less the pixel's own 1/12) and
    /// that axis's angle, read in the sense `reverse` picks.
    pub(super) fn start(&self, centroid: [f64; 2], var: [f64; 2], axis: f64, reverse: bool) -> Vec<f64> {
        let angle = if reverse { axis + 180.0 } else { axis };
        let d = [angle.to_radians().cos(), angle.to_radians().sin()];
        let along = var[0].max(1e-6);
        // Variance and mean along the path: L²/12 and L/2 (uniform), 4L²/45 and L/3 (from rest,
        // x = L t²), A²/2 and 0 (vibration); R²/4 per axis (disc), σ² (Gaussian).
        let (extent, mean) = match self {
            Family::Uniform => ((12.0 * along).sqrt(), 0.5),
            Family::Accel => ((45.0 * along / 4.0).sqrt(), 1.0 / 3.0),
            Family::Harmonic => ((2.0 * along).sqrt(), 0.0),
            Family::Disc => (2.0 * (0.5 * (var[0] + var[1])).max(1e-6).sqrt(), 0.0),
            Family::Gauss => ((0.5 * (var[0] + var[1])).max(1e-6).sqrt(), 0.0),
        };
        let zero = [centroid[0] - mean * extent * d[0], centroid[1] - mean * extent * d[1]];
        let mut p = vec![extent, zero[0], zero[1]];
        if self.has_angle() {
            p.push(angle);
        }
        p
    }

    /// Of the parameter vectors that describe one kernel, the one reported: uniform motion is
    /// the same segment walked back from its far end, `(θ, z) ≡ (θ + 180°, z + L·d)`, and a
    /// vibration the same from either side, `(θ, z) ≡ (θ + 180°, z)`; both are given with the
    /// angle in (−90°, 90°]. Acceleration is not symmetric: its angle stays in (−180°, 180°].
    pub(super) fn canonical(&self, mut p: Vec<f64>) -> Vec<f64> {
        if !self.has_angle() {
            return p;
        }
        let wrap = |a: f64| 180.0 - (180.0 - a).rem_euclid(360.0);
        p[3] = wrap(p[3]);
        if matches!(self, Family::Uniform | Family::Harmonic) && !(-90.0 < p[3] && p[3] <= 90.0) {
            if *self == Family::Uniform {
                let d = [p[3].to_radians().cos(), p[3].to_radians().sin()];
                p[1] += p[0] * d[0];
                p[2] += p[0] * d[1];
            }
            p[3] = wrap(p[3] + 180.0);
        }
        p
    }
}
