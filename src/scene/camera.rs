//! The camera of a scene file: a pinhole, or a thin lens whose circle of confusion stage 2
//! turns into a defocus disc (THEORY §4.2); either may move rigidly over the exposure.

use super::curtain::{image_distance, Curtain, Timing, Travel};
use super::motion::Motion;
use serde::{Deserialize, Serialize};

/// A pinhole camera, or a thin lens (`lens`) for depth of field; it may move (`motion`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Camera {
    /// Eye position.
    pub position: [f64; 3],
    /// Point looked at.
    pub look_at: [f64; 3],
    /// Up direction (default +y).
    #[serde(default = "default_up")]
    pub up: [f64; 3],
    /// Vertical field of view, degrees.
    pub fov: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// Stratified samples per pixel along each axis (`n²` per pixel, box filter; default 1).
    #[serde(default = "default_samples")]
    pub samples: u32,
    /// Thin lens: the distribution-ray-traced reference samples its aperture, and stage 2 adds
    /// the matching defocus disc (THEORY §4.2). Instantaneous images are pinhole images.
    pub lens: Option<Lens>,
    /// Rigid motion of the camera over the exposure (position and orientation), as for objects.
    pub motion: Option<Motion>,
    /// A focal-plane shutter that travels (a slit or a rolling shutter, THEORY §4.3): each film
    /// point sees the scene's shutter delayed by when the curtain reaches it.
    pub curtain: Option<Curtain>,
}

/// A thin lens (THEORY §4.2). The field of view fixes the film's size; the lens fixes the blur.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Lens {
    /// Focal length `F`, scene units (> 0).
    pub focal_length: f64,
    /// f-number `N` (> 0): the aperture's diameter is `F / N`.
    pub f_number: f64,
    /// Distance `z_f` in focus, along the optical axis, scene units (> `F`).
    pub focus_distance: f64,
}

impl Lens {
    /// Aperture radius `F / (2N)`, scene units.
    pub fn aperture_radius(&self) -> f64 {
        self.focal_length / (2.0 * self.f_number)
    }

    /// Radius in pixels of the circle of confusion of a point at depth `z`, for a film of
    /// `height` pixels spanning vertical field of view `fov` degrees: THEORY §4.2's diameter
    /// `(F/N)·|z − z_f|/z · F/(z_f − F)` over the pixel pitch `2 v tan(fov/2) / height` with the
    /// image distance `v = F z_f / (z_f − F)`, which simplifies to
    /// `(F/N)·|z − z_f| / z · height / (2 z_f tan(fov/2))`.
    pub fn coc_radius_px(&self, z: f64, fov: f64, height: u32) -> f64 {
        let diameter = 2.0 * self.aperture_radius() * (z - self.focus_distance).abs() / z * height as f64
            / (2.0 * self.focus_distance * (fov.to_radians() / 2.0).tan());
        0.5 * diameter
    }
}

impl Camera {
    /// The image distance of the thin lens (`None` for a pinhole): where the film sits.
    pub fn image_distance(&self) -> Option<f64> {
        self.lens.map(|l| image_distance(l.focal_length, l.focus_distance))
    }

    /// The curtain (if any) resolved in pixels, for images with `margin` pixels around the frame.
    pub fn timing(&self, margin: usize) -> Option<Timing> {
        let curtain = self.curtain?;
        let extent = match curtain.direction {
            Travel::Right | Travel::Left => self.width,
            Travel::Down | Travel::Up => self.height,
        } as f64;
        let pitch = self
            .image_distance()
            .map(|v| 2.0 * v * (self.fov.to_radians() / 2.0).tan() / self.height as f64);
        // An aperture point at the rim meets the slit `R δ / (v − δ)` from the chief ray.
        let spread_px = match (self.lens, self.image_distance(), pitch) {
            (Some(l), Some(v), Some(p)) if curtain.distance > 0.0 => {
                l.aperture_radius() * curtain.distance / ((v - curtain.distance) * p)
            }
            _ => 0.0,
        };
        Some(Timing {
            curtain,
            extent,
            margin: margin as f64,
            spread_px,
            pitch,
        })
    }
}

pub(crate) fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

fn default_samples() -> u32 {
    1
}
