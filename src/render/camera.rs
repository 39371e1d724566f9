//! The camera over the exposure: its frame at any instant, primary rays (pinhole or through a
//! thin lens's aperture), projection of world points to image positions, and the image paths
//! `r'(t)` stage 2 builds its PSFs from (THEORY §5.1). Stage 2 uses this module, never the tracer.

use super::intersect::Ray;
use crate::geometry::{add, cross, dot, normalise, scale, sub, Rigid, V3};
use crate::scene::Scene;

/// The camera's position and orthonormal basis at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Eye (the lens centre).
    pub origin: V3,
    /// Image-plane right.
    pub right: V3,
    /// Image-plane up.
    pub up: V3,
    /// Optical axis.
    pub forward: V3,
}

/// The camera of a validated scene, with an optional border of pixels around the frame.
#[derive(Debug, Clone, Copy)]
pub struct Projector<'a> {
    scene: &'a Scene,
    /// Pixels rendered beyond the frame on every side ([`Projector::with_margin`]).
    margin: usize,
    base: Frame,
    instant: f64,
    half_height: f64,
}

/// Maps `(a, b)` uniform in `[0, 1)²` to the unit disc, area-preserving (Shirley–Chiu concentric
/// map: keeps the strata of a stratified square compact on the disc).
pub(crate) fn concentric_disc(a: f64, b: f64) -> [f64; 2] {
    let (x, y) = (2.0 * a - 1.0, 2.0 * b - 1.0);
    if x == 0.0 && y == 0.0 {
        return [0.0, 0.0];
    }
    let q = std::f64::consts::FRAC_PI_4;
    let (r, th) = if x.abs() > y.abs() {
        (x, q * (y / x))
    } else {
        (y, 2.0 * q - q * (x / y))
    };
    [r * th.cos(), r * th.sin()]
}

impl<'a> Projector<'a> {
    /// The camera of a (validated) scene.
    pub fn new(scene: &'a Scene) -> Projector<'a> {
        let c = &scene.camera;
        let forward = normalise(sub(c.look_at, c.position));
        let right = normalise(cross(forward, c.up));
        let up = cross(right, forward);
        let instant = scene
            .time
            .unwrap_or_else(|| scene.exposure().map_or(0.0, |s| s.window().0));
        Projector {
            scene,
            margin: 0,
            base: Frame {
                origin: c.position,
                right,
                up,
                forward,
            },
            instant,
            half_height: (c.fov.to_radians() / 2.0).tan(),
        }
    }

    /// A camera whose images extend `margin` pixels beyond the frame on every side: pixel
    /// `(x + margin, y + margin)` is the frame's pixel `(x, y)`, with bit-identical rays (the
    /// camera's own formula is evaluated at `x − margin`, exact for whole margins), so content
    /// that moves into the frame during the exposure can be blurred into it.
    pub fn with_margin(scene: &'a Scene, margin: usize) -> Projector<'a> {
        Projector {
            margin,
            ..Projector::new(scene)
        }
    }

    /// `(width, height)` of the images (the frame plus its margins).
    pub fn size(&self) -> (usize, usize) {
        let c = &self.scene.camera;
        (c.width as usize + 2 * self.margin, c.height as usize + 2 * self.margin)
    }

    /// Pixels rendered around the frame on every side.
    pub fn margin(&self) -> usize {
        self.margin
    }

    /// The camera's travelling curtain resolved for these images (`None` without one).
    pub fn timing(&self) -> Option<crate::scene::Timing> {
        self.scene.camera.timing(self.margin)
    }

    /// The times image paths cover: the exposure's window, and under a travelling curtain that
    /// window widened by every delay a pixel of these images can see (THEORY §4.3); and how
    /// many exposure windows long it is (paths take that many times the steps asked for).
    pub fn path_window(&self) -> crate::error::Result<((f64, f64), usize)> {
        let (w0, w1) = self.scene.exposure()?.window();
        Ok(match self.timing() {
            None => ((w0, w1), 1),
            Some(t) => {
                // The instant and the shutter's own window stay inside: PSFs measure
                // displacement from the instant.
                let (a, b) = t.span(self.size());
                let (start, end) = ((w0 + a).min(w0).min(self.instant), (w1 + b).max(w1).max(self.instant));
                let windows = ((end - start) / (w1 - w0)).ceil();
                ((start, end), windows.clamp(1.0, 64.0) as usize)
            }
        })
    }

    /// The instant the instantaneous image shows.
    pub fn instant(&self) -> f64 {
        self.instant
    }

    /// The camera at time `t` (its motion applied to the position and basis written in the file).
    pub fn frame(&self, t: f64) -> Frame {
        match &self.scene.camera.motion {
            None => self.base,
            Some(m) => {
                let r = m.at(t);
                Frame {
                    origin: r.apply(self.base.origin),
                    right: r.rotate(self.base.right),
                    up: r.rotate(self.base.up),
                    forward: r.rotate(self.base.forward),
                }
            }
        }
    }

    /// The pinhole primary ray through image position `(x, y)` in pixels (`y` down) at the
    /// instant.
    pub fn camera_ray(&self, x: f64, y: f64) -> Ray {
        self.ray_from(&self.frame(self.instant), x, y, None)
    }

    /// The primary ray through `(x, y)` from camera `frame`; with `lens = Some((a, b))` (uniform
    /// in `[0, 1)²`) and a thin lens, from that point of the aperture towards the point of the
    /// focus plane the pinhole ray meets, so points at the focus distance stay sharp.
    pub fn ray_from(&self, frame: &Frame, x: f64, y: f64, lens: Option<[f64; 2]>) -> Ray {
        let c = &self.scene.camera;
        let aspect = c.width as f64 / c.height as f64;
        let (x, y) = (x - self.margin as f64, y - self.margin as f64);
        let sx = (2.0 * x / c.width as f64 - 1.0) * self.half_height * aspect;
        let sy = (1.0 - 2.0 * y / c.height as f64) * self.half_height;
        let d = add(frame.forward, add(scale(frame.right, sx), scale(frame.up, sy)));
        match (&c.lens, lens) {
            (Some(l), Some([a, b])) => {
                let focus = add(frame.origin, scale(d, l.focus_distance)); // d has unit axial part
                let [u, v] = concentric_disc(a, b);
                let r = l.aperture_radius();
                let origin = add(frame.origin, add(scale(frame.right, r * u), scale(frame.up, r * v)));
                Ray {
                    origin,
                    dir: normalise(sub(focus, origin)),
                }
            }
            _ => Ray {
                origin: frame.origin,
                dir: normalise(d),
            },
        }
    }

    /// Image position `(x, y)` in pixels of world point `p` at the instant (`None` behind the
    /// camera): the inverse of [`Projector::camera_ray`].
    pub fn project(&self, p: V3) -> Option<[f64; 2]> {
        self.project_from(&self.frame(self.instant), p)
    }

    /// Image position of `p` seen from camera `frame`, and its depth along the optical axis.
    pub fn project_from(&self, frame: &Frame, p: V3) -> Option<[f64; 2]> {
        let c = &self.scene.camera;
        let d = sub(p, frame.origin);
        let z = dot(d, frame.forward);
        if z <= 0.0 {
            return None;
        }
        let aspect = c.width as f64 / c.height as f64;
        let (sx, sy) = (
            dot(d, frame.right) / z / (self.half_height * aspect),
            dot(d, frame.up) / z / self.half_height,
        );
        let m = self.margin as f64;
        Some([
            (sx + 1.0) * 0.5 * c.width as f64 + m,
            (1.0 - sy) * 0.5 * c.height as f64 + m,
        ])
    }

    /// Object `i`'s image path `r'(t)` (the paper's (3-3), THEORY §5.1): its reference point projected through the (moving) camera
    /// at evenly spaced times over [`Projector::path_window`] (`steps` per exposure window), as `(t, x, y)`; and its space-variance figure: the largest
    /// distance in pixels between an outline point's image displacement and the reference
    /// point's (both measured from the scene's instant). `None` for unbounded shapes or points
    /// behind the camera.
    pub fn image_path(&self, i: usize, steps: usize) -> crate::error::Result<Option<(Vec<V3>, f64)>> {
        self.image_path_in(i, None, steps)
    }

    /// [`Projector::image_path`] of object `i`'s image in the planar mirror `mirror` (an object
    /// whose shape is a plane; `None`: the object itself): every point reflected in the plane
    /// before it is projected, so the path is exact for a plane mirror (THEORY §6.6). `None`
    /// also when `mirror` is not a plane.
    pub fn image_path_in(
        &self,
        i: usize,
        mirror: Option<usize>,
        steps: usize,
    ) -> crate::error::Result<Option<(Vec<V3>, f64)>> {
        let ((w0, w1), windows) = self.path_window()?;
        let plane = match mirror.map(|m| (&self.scene.objects[m].shape, self.scene.objects[m].pose(w0))) {
            None => None,
            Some((crate::scene::Shape::Plane { point, normal }, pose)) => {
                Some((pose.apply(*point), pose.rotate(*normal)))
            }
            Some(_) => return Ok(None),
        };
        let image = |p: V3| match plane {
            None => p,
            Some((q, n)) => mirror_point(p, q, n),
        };
        let t_ref = self.instant;
        let o = &self.scene.objects[i];
        let Some(reference) = o.shape.reference_point() else {
            return Ok(None);
        };
        // A point that leaves the half-space in front of the camera has no image: the image
        // path, and the paper's method with it, is undefined, so the scene is refused.
        let behind = |t: f64| {
            crate::error::Error::invalid(
                format!("objects[{i}].motion"),
                format!("a pose at t = {t} that puts part of the object behind the camera"),
                "a motion that keeps the object in front of the camera for the whole exposure (its image path is undefined behind it)",
            )
        };
        let at = |t: f64, p: V3| {
            self.project_from(&self.frame(t), image(o.pose(t).apply(p)))
                .filter(|q| q[0].is_finite() && q[1].is_finite())
                .ok_or_else(|| behind(t))
        };
        let outline = o.shape.outline_points();
        let r0 = at(t_ref, reference)?;
        let mut path = vec![];
        let mut variance = 0.0f64;
        let steps = steps.max(1) * windows;
        for k in 0..=steps {
            let t = w0 + (w1 - w0) * k as f64 / steps as f64;
            let r = at(t, reference)?;
            path.push([t, r[0], r[1]]);
            for q in &outline {
                let (q0, q1) = (at(t_ref, *q)?, at(t, *q)?);
                let dx = (q1[0] - q0[0]) - (r[0] - r0[0]);
                let dy = (q1[1] - q0[1]) - (r[1] - r0[1]);
                variance = variance.max(dx.hypot(dy));
            }
        }
        Ok(Some((path, variance)))
    }

    /// The image path `(t, x, y)` of the surface point seen at pixel position `pixel` at depth
    /// `z` (along the optical axis) at the instant: carried by object `object`'s motion (`None`:
    /// a stationary point) and seen through the moving camera, at `steps + 1` times over the
    /// exposure. `None` if the point leaves the front of the camera.
    pub(crate) fn surface_path(&self, object: Option<usize>, pixel: [f64; 2], z: f64, steps: usize) -> Option<Vec<V3>> {
        let ((w0, w1), windows) = self.path_window().ok()?;
        let f0 = self.frame(self.instant);
        let ray = self.ray_from(&f0, pixel[0], pixel[1], None);
        let p = add(ray.origin, scale(ray.dir, z / dot(ray.dir, f0.forward)));
        let pose = |t: f64| object.map_or(Rigid::IDENTITY, |i| self.scene.objects[i].pose(t));
        let p0 = pose(self.instant);
        let local = p0.to_local(p);
        let steps = steps.max(1) * windows;
        (0..=steps)
            .map(|k| {
                let t = w0 + (w1 - w0) * k as f64 / steps as f64;
                self.project_from(&self.frame(t), pose(t).apply(local))
                    .map(|q| [t, q[0], q[1]])
            })
            .collect()
    }

    /// Depth of world point `p` along the optical axis at the instant.
    pub(crate) fn depth_of(&self, p: V3) -> f64 {
        let f = self.frame(self.instant);
        dot(sub(p, f.origin), f.forward)
    }
}

/// `p` reflected in the plane through `q` with normal `n` (any length, non-zero):
/// `p − 2((p − q)·n̂)n̂`.
pub(crate) fn mirror_point(p: V3, q: V3, n: V3) -> V3 {
    let len = dot(n, n).sqrt();
    let u = [n[0] / len, n[1] / len, n[2] / len];
    let d = 2.0 * dot(sub(p, q), u);
    [p[0] - d * u[0], p[1] - d * u[1], p[2] - d * u[2]]
}
