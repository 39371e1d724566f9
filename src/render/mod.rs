//! Stage 1: a Whitted ray tracer (THEORY §5.2; the paper's (4-1)): recursive reflection and refraction to a depth
//! limit, hard shadows, ambient + diffuse + Phong specular, and per-pixel stratified
//! supersampling with a box pixel filter (the pixel footprint the PSF engine assumes).
//!
//! Shading: `I = ka·C + Σ_lights visible (kd·C·max(0, n·l) + ks·max(0, r·v)^e)·L + kr·I_r + kt·I_t`
//! with the ambient light of unit intensity; on total internal reflection the transmitted share
//! is reflected. Samples sit at the centres of an `n × n` grid of sub-pixels (deterministic; the
//! box-filter quadrature). Rows are rendered in parallel; each pixel depends only on the scene, so
//! the image is bit-identical for any thread count.
//!
//! Objects and the camera move rigidly over the exposure; [`Renderer::render_at`] draws the scene
//! at one instant through a pinhole (the paper's stage 1; stage 2 adds motion and defocus as
//! PSFs) and [`Renderer::render_reference`] integrates over the exposure, and over the thin
//! lens's aperture when the camera has one, by distribution ray tracing (stratified, seeded,
//! shutter-weighted time samples), the ground truth for stage 2. Beside them: probes of the
//! exposure against stage 2's model (`probe`, for the predicted error), the velocity buffer a
//! game engine's blur starts from (`velocity`), and the accumulation of K instants.

mod camera;
mod intersect;
mod layers;
mod probe;
mod reference;
mod samples;
mod shade;
mod velocity;

pub use camera::{Frame, Projector};
pub use intersect::{intersect, reflect, refract, Hit, Ray, T_MIN};
pub use layers::{layers, layers_exr, Layer};
pub use probe::{Causes, LayerModel, PixelProbe, RegionPath};
pub use reference::MAX_REFERENCE_RAYS;
pub use samples::{to_csv, FirstPass, Sample};
pub use shade::SampleKind;
pub use velocity::VelocityBuffer;

use crate::bands::Bands;
use crate::geometry::{add, scale, Rigid, V3};
use crate::scene::Scene;
use ndarray::Array2;
use rayon::prelude::*;

/// A prepared renderer: the validated scene, its camera, and which objects move.
pub struct Renderer<'a> {
    scene: &'a Scene,
    camera: Projector<'a>,
    moving: Vec<bool>,
}

impl<'a> Renderer<'a> {
    /// Prepares a (validated) scene.
    pub fn new(scene: &'a Scene) -> Renderer<'a> {
        Renderer::with_camera(scene, Projector::new(scene))
    }

    /// A renderer whose images extend `margin` pixels beyond the frame on every side (see
    /// [`Projector::with_margin`]).
    pub fn with_margin(scene: &'a Scene, margin: usize) -> Renderer<'a> {
        Renderer::with_camera(scene, Projector::with_margin(scene, margin))
    }

    fn with_camera(scene: &'a Scene, camera: Projector<'a>) -> Renderer<'a> {
        Renderer {
            scene,
            camera,
            moving: scene.objects.iter().map(|o| o.moves()).collect(),
        }
    }

    /// The camera: frames, rays, projection and image paths.
    pub fn camera(&self) -> &Projector<'a> {
        &self.camera
    }

    /// `(width, height)` of the images this renderer makes (the frame plus its margins).
    pub fn size(&self) -> (usize, usize) {
        self.camera.size()
    }

    /// Every object's pose at time `t`.
    pub(crate) fn poses(&self, t: f64) -> Vec<Rigid> {
        self.scene.objects.iter().map(|o| o.pose(t)).collect()
    }

    /// The image at the scene's instant (`time`, default the exposure's start).
    pub fn render(&self) -> Bands {
        self.render_at(self.camera.instant())
    }

    /// The image at time `t`: R, G, B bands (linear), box-filtered over `samples²` sub-pixels.
    pub fn render_at(&self, t: f64) -> Bands {
        let poses = self.poses(t);
        let frame = self.camera.frame(t);
        let n = self.scene.camera.samples as usize;
        self.per_pixel("render", |i, j| {
            let mut acc = [0.0; 3];
            for sy in 0..n {
                for sx in 0..n {
                    let (x, y) = (
                        i as f64 + (sx as f64 + 0.5) / n as f64,
                        j as f64 + (sy as f64 + 0.5) / n as f64,
                    );
                    acc = add(
                        acc,
                        self.trace(&self.camera.ray_from(&frame, x, y, None), self.scene.max_depth, &poses),
                    );
                }
            }
            scale(acc, 1.0 / (n * n) as f64)
        })
    }

    /// Evaluates `f(column, row)` for every pixel, rows in parallel, into R, G, B bands.
    fn per_pixel(&self, label: &str, f: impl Fn(usize, usize) -> V3 + Sync) -> Bands {
        let (w, h) = self.size();
        let bar = crate::progress::Bar::new(h as u64, label);
        let rows: Vec<Vec<V3>> = (0..h)
            .into_par_iter()
            .map(|j| {
                // Interrupted: the row is skipped (black) and the stage's caller refuses the
                // result (`progress::check_interrupt`).
                if crate::progress::interrupted() {
                    return vec![[0.0; 3]; w];
                }
                let row = (0..w).map(|i| f(i, j)).collect();
                bar.inc(1);
                row
            })
            .collect();
        Bands::of(
            (0..3)
                .map(|k| Array2::from_shape_fn((h, w), |(j, i)| rows[j][i][k]))
                .collect(),
        )
    }
}
