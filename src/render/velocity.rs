//! What a game engine's motion-blur pass starts from (the baseline of `blur::vector`): one
//! image at the middle of the exposure, with per pixel the depth and the screen-space velocity of
//! the surface it shows.

use super::Renderer;
use crate::bands::Bands;
use crate::error::Result;
use crate::geometry::{add, scale};
use ndarray::Array2;
use rayon::prelude::*;

/// A velocity buffer: colour, depth and half-exposure screen velocity per pixel.
#[derive(Debug, Clone)]
pub struct VelocityBuffer {
    /// Linear R, G, B at the middle of the exposure (box filtered over the sub-pixel grid).
    pub rgb: Bands,
    /// Depth along the optical axis of the pixel centre's surface (+∞ for the background).
    pub depth: Array2<f64>,
    /// Half the image displacement of the pixel centre's surface point over the exposure,
    /// `(p(end) − p(start))/2` in pixels (x, y): the surface is smeared over `±v` about the pixel.
    pub velocity: [Array2<f64>; 2],
}

/// A pixel centre's surface: depth, and half-exposure velocity.
type Surface = (f64, [f64; 2]);

impl<'a> Renderer<'a> {
    /// The velocity buffer at the midpoint of the shutter's weight: the image there, and for
    /// each pixel centre's surface point (carried by its object's motion and seen through the
    /// moving camera) its depth and half-exposure screen velocity.
    pub fn velocity_buffer(&self) -> Result<VelocityBuffer> {
        let shutter = self.scene.exposure()?;
        let (w0, w1) = shutter.window();
        let mid = shutter.time_at_fraction(0.5);
        let rgb = self.render_at(mid);
        let (w, h) = self.size();
        let (poses, frame) = (self.poses(mid), self.camera.frame(mid));
        let (start, end) = (
            (self.poses(w0), self.camera.frame(w0)),
            (self.poses(w1), self.camera.frame(w1)),
        );
        let rows: Vec<Vec<Surface>> = (0..h)
            .into_par_iter()
            .map(|j| {
                (0..w)
                    .map(|i| {
                        let ray = self.camera.ray_from(&frame, i as f64 + 0.5, j as f64 + 0.5, None);
                        let Some((o, hit)) = self.nearest(&ray, &poses) else {
                            return (f64::INFINITY, [0.0; 2]);
                        };
                        let point = add(ray.origin, scale(ray.dir, hit.t));
                        let body = poses[o].to_local(point);
                        let at = |(p, f): &(Vec<crate::geometry::Rigid>, super::Frame)| {
                            self.camera.project_from(f, p[o].apply(body))
                        };
                        let v = match (at(&start), at(&end)) {
                            (Some(a), Some(b)) => [(b[0] - a[0]) / 2.0, (b[1] - a[1]) / 2.0],
                            _ => [0.0; 2],
                        };
                        (self.camera.depth_of(point), v)
                    })
                    .collect()
            })
            .collect();
        let band = |f: &dyn Fn(&Surface) -> f64| Array2::from_shape_fn((h, w), |(j, i)| f(&rows[j][i]));
        Ok(VelocityBuffer {
            rgb,
            depth: band(&|p| p.0),
            velocity: [band(&|p| p.1[0]), band(&|p| p.1[1])],
        })
    }
}
