//! Closed-form exposures, for the scenes that have one: the yardsticks the paper's method and the
//! reference are checked against.
//!
//! Why a test oracle lives in the library: the speed-against-error report measures both methods
//! against it too, and tests reach it from here, so one closed form serves both. It shares only
//! the camera's projection with what it checks (`render::Projector`), never the tracer or stage 2.

use blurlab::geometry::norm;
use blurlab::psf::ShutterSpec;
use blurlab::render::Projector;
use blurlab::scene::{Motion, Scene, Shape};
use ndarray::Array2;

/// The `disc` scene's image over the exposure: the circle's centre at the window's start, its
/// displacement over the window, its radius (pixels) and its radiance. The scene's first object
/// must be a flat, ambient-only disc moving linearly parallel to the image plane, facing a still
/// pinhole, under a box shutter; `None` otherwise.
pub fn disc_image(scene: &Scene) -> Option<([f64; 2], [f64; 2], f64, f64)> {
    let o = scene.objects.first()?;
    let (Shape::Disc { centre, radius, normal }, Some(Motion::Linear { velocity })) = (&o.shape, &o.motion) else {
        return None;
    };
    let r = Projector::new(scene);
    let axis = r.frame(r.instant()).forward;
    let unit = norm(*normal);
    let facing = normal.iter().zip(&axis).map(|(a, b)| a * b).sum::<f64>().abs() / unit;
    let along = velocity.iter().zip(&axis).map(|(a, b)| a * b).sum::<f64>();
    let box_shutter = matches!(scene.shutter, ShutterSpec::Box { .. });
    if (facing - 1.0).abs() > 1e-12 || along.abs() > 1e-12 || !box_shutter || scene.camera.motion.is_some() {
        return None;
    }
    let (w0, w1) = scene.exposure().ok()?.window();
    let c0 = r.project(o.pose(w0).apply(*centre))?;
    let c1 = r.project(o.pose(w1).apply(*centre))?;
    // A rim point in the image plane's direction: the circle's radius in pixels.
    let right = r.frame(r.instant()).right;
    let rim = r.project(o.pose(w0).apply([0, 1, 2].map(|k| centre[k] + radius * right[k])))?;
    let rad = (rim[0] - c0[0]).hypot(rim[1] - c0[1]);
    let colour = o.material.colour[0] * o.material.ambient;
    Some(([c0[0], c0[1]], [c1[0] - c0[0], c1[1] - c0[1]], rad, colour))
}

/// The `disc` scene's exact time-integrated image, sampled as the renderer samples (an `n × n`
/// grid of sub-pixel centres per pixel, box filter), for a scene [`disc_image`] accepts. Its
/// image is a circle moving at constant image speed, so at each sample point the time inside is
/// one interval: the chord of the circle along the motion. `None` if the scene is not of that
/// kind.
pub fn disc_exposure(scene: &Scene, n: usize) -> Option<Array2<f64>> {
    let (c0, [dx, dy], rad, colour) = disc_image(scene)?;
    let len2 = dx * dx + dy * dy;
    let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
    Some(Array2::from_shape_fn((h, w), |(j, i)| {
        let mut acc = 0.0;
        for sj in 0..n {
            for si in 0..n {
                let (x, y) = (
                    i as f64 + (si as f64 + 0.5) / n as f64,
                    j as f64 + (sj as f64 + 0.5) / n as f64,
                );
                // |q − τ d|² ≤ rad² with q = sample − c0: a quadratic in τ ∈ [0, 1].
                let (qx, qy) = (x - c0[0], y - c0[1]);
                if len2 == 0.0 {
                    acc += if qx * qx + qy * qy <= rad * rad { 1.0 } else { 0.0 };
                    continue;
                }
                let b = (qx * dx + qy * dy) / len2;
                let disc = b * b - (qx * qx + qy * qy - rad * rad) / len2;
                if disc <= 0.0 {
                    continue;
                }
                let (lo, hi) = (b - disc.sqrt(), b + disc.sqrt());
                acc += (hi.min(1.0) - lo.max(0.0)).max(0.0);
            }
        }
        colour * acc / (n * n) as f64
    }))
}
