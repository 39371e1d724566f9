//! Stage 1: a Whitted ray tracer (NOTES §1): recursive reflection and refraction to a depth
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
//! shutter-weighted time samples), the ground truth for stage 2.

use crate::scene::{cross, norm, sub, Material, Rigid, Scene, Shape};
use ndarray::Array2;
use rayon::prelude::*;

type V = [f64; 3];

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V, s: f64) -> V {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn mul(a: V, b: V) -> V {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}
/// Dot product.
pub fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
/// `a / |a|`.
pub fn normalise(a: V) -> V {
    scale(a, 1.0 / norm(a))
}

/// The type of a shading-tree node (see `samples`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SampleKind {
    /// Local shading of the surface a primary ray sees.
    Opaque,
    /// Local shading of a surface seen through mirror reflection.
    Reflected,
    /// Local shading of a surface seen through refraction.
    Transmitted,
    /// The stationary surface behind a moving object.
    Hidden,
    /// Light a shadow removed (diffuse + specular), with the casting object's id.
    Shadow,
}

/// A shading-tree node as [`Renderer`]'s tree walk hands it out.
struct Node {
    kind: SampleKind,
    rgb: V,
    depth: f64,
    object: Option<usize>,
    weight: f64,
    /// The layer: the first moving object on the path from the primary ray to this node.
    layer: Option<usize>,
    /// Whether that moving object is the primary surface (seen directly).
    direct: bool,
    /// Set on the node where the path first reaches a moving object: the ray that reached it and
    /// the recursion levels left, so the caller can trace what the stationary scene shows there.
    entry: Option<(Ray, u32)>,
}

/// Where a node of the walk sits: its type, its weight, the primary surface's depth, and the
/// moving layer the path belongs to so far.
#[derive(Clone, Copy)]
struct Branch {
    kind: SampleKind,
    weight: f64,
    root_depth: Option<f64>,
    layer: Option<usize>,
    direct: bool,
}

/// A ray `origin + t·dir`, `dir` of unit length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Origin.
    pub origin: V,
    /// Unit direction.
    pub dir: V,
}

/// A ray–surface intersection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter.
    pub t: f64,
    /// Outward unit normal at the hit.
    pub normal: V,
}

/// Ray parameters below this are ignored (self-intersection guard, scene units).
pub const T_MIN: f64 = 1e-9;

/// The nearest intersection with `t > T_MIN`.
pub fn intersect(shape: &Shape, ray: &Ray) -> Option<Hit> {
    match shape {
        Shape::Sphere { centre, radius } => {
            // Stable quadratic (dir is unit): t² + 2bt + c = 0.
            let oc = sub(ray.origin, *centre);
            let b = dot(oc, ray.dir);
            let c = dot(oc, oc) - radius * radius;
            let disc = b * b - c;
            if disc < 0.0 {
                return None;
            }
            let q = -b - b.signum() * disc.sqrt();
            let (t0, t1) = if q != 0.0 { (q, c / q) } else { (0.0, 0.0) };
            let (t0, t1) = (t0.min(t1), t0.max(t1));
            let t = if t0 > T_MIN {
                t0
            } else if t1 > T_MIN {
                t1
            } else {
                return None;
            };
            let p = add(ray.origin, scale(ray.dir, t));
            Some(Hit {
                t,
                normal: scale(sub(p, *centre), 1.0 / radius),
            })
        }
        Shape::Plane { point, normal } => {
            let n = normalise(*normal);
            let den = dot(n, ray.dir);
            if den == 0.0 {
                return None;
            }
            let t = dot(sub(*point, ray.origin), n) / den;
            (t > T_MIN).then_some(Hit { t, normal: n })
        }
        Shape::Box { min, max } => {
            // Slabs; the normal is the axis of the entering (or leaving, from inside) face.
            let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
            let (mut n0, mut n1) = ([0.0; 3], [0.0; 3]);
            for k in 0..3 {
                if ray.dir[k] == 0.0 {
                    if ray.origin[k] < min[k] || ray.origin[k] > max[k] {
                        return None;
                    }
                    continue;
                }
                let (a, b) = (
                    (min[k] - ray.origin[k]) / ray.dir[k],
                    (max[k] - ray.origin[k]) / ray.dir[k],
                );
                let (near, far, sign) = if a < b { (a, b, -1.0) } else { (b, a, 1.0) };
                if near > t0 {
                    t0 = near;
                    n0 = [0.0; 3];
                    n0[k] = sign;
                }
                if far < t1 {
                    t1 = far;
                    n1 = [0.0; 3];
                    n1[k] = -sign;
                }
            }
            if t0 > t1 {
                return None;
            }
            if t0 > T_MIN {
                Some(Hit { t: t0, normal: n0 })
            } else if t1 > T_MIN {
                Some(Hit { t: t1, normal: n1 })
            } else {
                None
            }
        }
        Shape::Disc { centre, normal, radius } => {
            let n = normalise(*normal);
            let den = dot(n, ray.dir);
            if den == 0.0 {
                return None;
            }
            let t = dot(sub(*centre, ray.origin), n) / den;
            let p = add(ray.origin, scale(ray.dir, t));
            let d = sub(p, *centre);
            (t > T_MIN && dot(d, d) <= radius * radius).then_some(Hit { t, normal: n })
        }
        Shape::Triangle { vertices } => {
            let t = crate::mesh::triangle_t(vertices, ray.origin, ray.dir)?;
            let n = normalise(cross(sub(vertices[1], vertices[0]), sub(vertices[2], vertices[0])));
            (t > T_MIN).then_some(Hit { t, normal: n })
        }
        // A mesh not loaded (a scene built in code without `Scene::load_assets`) has no surface.
        Shape::Mesh { mesh, .. } => mesh
            .as_ref()?
            .intersect(ray.origin, ray.dir, T_MIN)
            .map(|(t, normal)| Hit { t, normal }),
    }
}

/// Mirror direction of `d` about unit normal `n`.
pub fn reflect(d: V, n: V) -> V {
    sub(d, scale(n, 2.0 * dot(d, n)))
}

/// Refracted direction (Snell) of unit `d` through unit normal `n` facing against `d`, from
/// index `n1` into `n2`; `None` on total internal reflection.
pub fn refract(d: V, n: V, n1: f64, n2: f64) -> Option<V> {
    let eta = n1 / n2;
    let cos_i = -dot(d, n);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t > 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(normalise(add(scale(d, eta), scale(n, eta * cos_i - cos_t))))
}

/// The camera's position and orthonormal basis at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// Eye (the lens centre).
    pub origin: V,
    /// Image-plane right.
    pub right: V,
    /// Image-plane up.
    pub up: V,
    /// Optical axis.
    pub forward: V,
}

impl Branch {
    /// A primary ray's root, of sub-pixel weight `weight`.
    fn primary(weight: f64) -> Branch {
        Branch {
            kind: SampleKind::Opaque,
            weight,
            root_depth: None,
            layer: None,
            direct: false,
        }
    }
}

/// A prepared renderer: the validated scene and the camera basis.
pub struct Renderer<'a> {
    scene: &'a Scene,
    /// Pixels rendered beyond the frame on every side ([`Renderer::with_margin`]).
    margin: usize,
    moving: Vec<bool>,
    base: Frame,
    instant: f64,
    half_height: f64,
}

/// Maps `(a, b)` uniform in `[0, 1)²` to the unit disc, area-preserving (Shirley–Chiu concentric
/// map: keeps the strata of a stratified square compact on the disc).
pub fn concentric_disc(a: f64, b: f64) -> [f64; 2] {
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

impl<'a> Renderer<'a> {
    /// Prepares a (validated) scene.
    pub fn new(scene: &'a Scene) -> Renderer<'a> {
        let c = &scene.camera;
        let forward = normalise(sub(c.look_at, c.position));
        let right = normalise(cross(forward, c.up));
        let up = cross(right, forward);
        let instant = scene
            .time
            .unwrap_or_else(|| scene.exposure().map_or(0.0, |s| s.window().0));
        Renderer {
            scene,
            margin: 0,
            moving: scene.objects.iter().map(|o| o.moves()).collect(),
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

    /// A renderer whose images extend `margin` pixels beyond the frame on every side: pixel
    /// `(x + margin, y + margin)` is the frame's pixel `(x, y)`, with bit-identical rays (the
    /// camera's own formula is evaluated at `x − margin`, exact for whole margins), so content
    /// that moves into the frame during the exposure can be blurred into it.
    pub fn with_margin(scene: &'a Scene, margin: usize) -> Renderer<'a> {
        Renderer {
            margin,
            ..Renderer::new(scene)
        }
    }

    /// `(width, height)` of the images this renderer makes (the frame plus its margins).
    pub fn size(&self) -> (usize, usize) {
        let c = &self.scene.camera;
        (c.width as usize + 2 * self.margin, c.height as usize + 2 * self.margin)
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
    /// camera): the inverse of [`Renderer::camera_ray`].
    pub fn project(&self, p: V) -> Option<[f64; 2]> {
        self.project_from(&self.frame(self.instant), p)
    }

    /// Image position of `p` seen from camera `frame`, and its depth along the optical axis.
    pub fn project_from(&self, frame: &Frame, p: V) -> Option<[f64; 2]> {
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

    /// Object `i`'s image path `r'(t)`: its reference point projected through the (moving) camera
    /// at `steps + 1` evenly spaced times over the exposure, as `(t, x, y)`; and its space-variance figure: the largest
    /// distance in pixels between an outline point's image displacement and the reference
    /// point's (both measured from the scene's instant). `None` for unbounded shapes or points
    /// behind the camera.
    pub fn image_path(&self, i: usize, steps: usize) -> crate::Result<Option<(Vec<[f64; 3]>, f64)>> {
        let shutter = self.scene.exposure()?;
        let (w0, w1) = shutter.window();
        let t_ref = self.scene.time.unwrap_or(w0);
        let o = &self.scene.objects[i];
        let Some(reference) = o.shape.reference_point() else {
            return Ok(None);
        };
        let at = |t: f64, p: V| self.project_from(&self.frame(t), o.pose(t).apply(p));
        let (Some(r0), outline) = (at(t_ref, reference), o.shape.outline_points()) else {
            return Ok(None);
        };
        let mut path = vec![];
        let mut variance = 0.0f64;
        let steps = steps.max(1);
        for k in 0..=steps {
            let t = w0 + (w1 - w0) * k as f64 / steps as f64;
            let Some(r) = at(t, reference) else { return Ok(None) };
            path.push([t, r[0], r[1]]);
            for q in &outline {
                let (Some(q0), Some(q1)) = (at(t_ref, *q), at(t, *q)) else {
                    return Ok(None);
                };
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
    pub fn surface_path(&self, object: Option<usize>, pixel: [f64; 2], z: f64, steps: usize) -> Option<Vec<[f64; 3]>> {
        let (w0, w1) = self.scene.exposure().ok()?.window();
        let f0 = self.frame(self.instant);
        let ray = self.ray_from(&f0, pixel[0], pixel[1], None);
        let p = add(ray.origin, scale(ray.dir, z / dot(ray.dir, f0.forward)));
        let pose = |t: f64| object.map_or(Rigid::IDENTITY, |i| self.scene.objects[i].pose(t));
        let p0 = pose(self.instant);
        let local = p0.unrotate(sub(p, p0.d));
        let steps = steps.max(1);
        (0..=steps)
            .map(|k| {
                let t = w0 + (w1 - w0) * k as f64 / steps as f64;
                self.project_from(&self.frame(t), pose(t).apply(local))
                    .map(|q| [t, q[0], q[1]])
            })
            .collect()
    }

    /// Every object's pose at time `t`.
    pub fn poses(&self, t: f64) -> Vec<Rigid> {
        self.scene.objects.iter().map(|o| o.pose(t)).collect()
    }

    /// Hit of object `i` in pose `pose`: the ray is taken into the object's frame (rigid, so `t`
    /// is unchanged) and the normal brought back.
    fn hit_posed(&self, i: usize, pose: &Rigid, ray: &Ray) -> Option<Hit> {
        let local = Ray {
            origin: pose.unrotate(sub(ray.origin, pose.d)),
            dir: pose.unrotate(ray.dir),
        };
        intersect(&self.scene.objects[i].shape, &local).map(|h| Hit {
            t: h.t,
            normal: pose.rotate(h.normal),
        })
    }

    /// Nearest hit over all objects in `poses`: `(object index, hit)`.
    pub fn nearest(&self, ray: &Ray, poses: &[Rigid]) -> Option<(usize, Hit)> {
        let mut best: Option<(usize, Hit)> = None;
        for (i, pose) in poses.iter().enumerate() {
            if let Some(h) = self.hit_posed(i, pose, ray) {
                if best.is_none_or(|(_, b)| h.t < b.t) {
                    best = Some((i, h));
                }
            }
        }
        best
    }

    /// Surface colour at object-frame point `p` of `shape`: the base colour, or the checker's,
    /// times the texture's.
    fn colour_at(m: &Material, shape: &Shape, p: V) -> V {
        let base = match &m.checker {
            Some(ch) => {
                let k: i64 = p.iter().map(|x| (x / ch.scale).floor() as i64).sum();
                if k.rem_euclid(2) == 0 {
                    m.colour
                } else {
                    ch.colour
                }
            }
            None => m.colour,
        };
        let uv = match shape {
            Shape::Sphere { centre, .. } => Some(crate::texture::sphere_uv(p, *centre)),
            Shape::Box { min, max } => Some(crate::texture::box_uv(p, *min, *max)),
            _ => None,
        };
        match (&m.loaded, uv) {
            (Some(tex), Some(uv)) => mul(base, tex.colour(uv)),
            _ => base,
        }
    }

    /// Depth of world point `p` along the optical axis at the instant.
    pub fn depth_of(&self, p: V) -> f64 {
        let f = self.frame(self.instant);
        dot(sub(p, f.origin), f.forward)
    }

    /// Walks the shading tree of `ray` (Whitted recursion, `depth` levels left), handing every
    /// node to `visit`: the local shading of each surface reached (as `kind`, weighted by the
    /// reflectances along the tree times `weight`) and the light each shadow removes. `trace`
    /// and `samples` both use it, so the samples of a pixel add up to its value by construction.
    fn walk<F: FnMut(Node)>(&self, ray: &Ray, depth: u32, poses: &[Rigid], b: Branch, visit: &mut F) {
        let Branch {
            kind,
            weight,
            root_depth,
            ..
        } = b;
        let Some((i, hit)) = self.nearest(ray, poses) else {
            visit(Node {
                kind,
                rgb: scale(self.scene.background, weight),
                depth: root_depth.unwrap_or(f64::INFINITY),
                object: None,
                weight,
                layer: b.layer,
                direct: b.direct,
                entry: None,
            });
            return;
        };
        let entering = b.layer.is_none() && self.moving[i];
        let (layer, direct) = if entering {
            (Some(i), kind == SampleKind::Opaque)
        } else {
            (b.layer, b.direct)
        };
        let m = &self.scene.objects[i].material;
        let shape = &self.scene.objects[i].shape;
        let p = add(ray.origin, scale(ray.dir, hit.t));
        let zd = root_depth.unwrap_or_else(|| self.depth_of(p));
        let inside = dot(ray.dir, hit.normal) > 0.0;
        let n = if inside { scale(hit.normal, -1.0) } else { hit.normal };
        // Textures move with the object: look them up in its own frame.
        let c = Self::colour_at(m, shape, poses[i].unrotate(sub(p, poses[i].d)));
        let eps = 1e-7 * (1.0 + norm(p));
        let lifted = add(p, scale(n, eps));
        let mut local = scale(c, m.ambient);
        for light in &self.scene.lights {
            let to = sub(light.position, lifted);
            let dist = norm(to);
            let l = scale(to, 1.0 / dist);
            let ndl = dot(n, l);
            if ndl <= 0.0 {
                continue;
            }
            let r = reflect(scale(l, -1.0), n);
            let spec = m.specular * dot(r, scale(ray.dir, -1.0)).max(0.0).powf(m.exponent);
            let term = mul(light.colour, add(scale(c, m.diffuse * ndl), [spec; 3]));
            let shadow = Ray { origin: lifted, dir: l };
            match (0..poses.len()).find(|&k| self.hit_posed(k, &poses[k], &shadow).is_some_and(|h| h.t < dist)) {
                // Hard shadow: this light's diffuse and specular are removed.
                Some(k) => visit(Node {
                    kind: SampleKind::Shadow,
                    rgb: scale(term, weight),
                    depth: zd,
                    object: Some(k),
                    weight,
                    layer,
                    direct,
                    entry: None,
                }),
                None => local = add(local, term),
            }
        }
        visit(Node {
            kind,
            rgb: scale(local, weight),
            depth: zd,
            object: Some(i),
            weight,
            layer,
            direct,
            entry: entering.then_some((*ray, depth)),
        });
        let child = |kind, w| Branch {
            kind,
            weight: w,
            root_depth: Some(zd),
            layer,
            direct,
        };
        if depth == 0 {
            return;
        }
        let mut kr = m.reflection;
        if m.transmission > 0.0 {
            let (n1, n2) = if inside { (m.ior, 1.0) } else { (1.0, m.ior) };
            match refract(ray.dir, n, n1, n2) {
                Some(t) => {
                    let r = Ray {
                        origin: add(p, scale(n, -eps)),
                        dir: t,
                    };
                    self.walk(
                        &r,
                        depth - 1,
                        poses,
                        child(SampleKind::Transmitted, weight * m.transmission),
                        visit,
                    );
                }
                None => kr += m.transmission, // total internal reflection
            }
        }
        if kr > 0.0 {
            let r = Ray {
                origin: lifted,
                dir: normalise(reflect(ray.dir, n)),
            };
            self.walk(&r, depth - 1, poses, child(SampleKind::Reflected, weight * kr), visit);
        }
    }

    /// Radiance along `ray` with objects in `poses` (Whitted recursion, `depth` levels left).
    pub fn trace(&self, ray: &Ray, depth: u32, poses: &[Rigid]) -> V {
        let mut acc = [0.0; 3];
        self.walk(ray, depth, poses, Branch::primary(1.0), &mut |node| {
            if node.kind != SampleKind::Shadow {
                acc = add(acc, node.rgb);
            }
        });
        acc
    }

    /// Every typed sample of the instantaneous image (at the scene's instant), pixel by pixel.
    /// Each sample names its layer: the first moving object on its path (a floor seen through a
    /// moving glass ball belongs to the ball's layer; a moving ball seen in a still mirror is in
    /// the ball's layer with `direct = false`). Wherever a path first reaches a moving object, a
    /// `hidden` sample records what the stationary scene (moving objects removed) shows along
    /// the same ray, with the same weight, so the stationary layer has no holes, in mirrors and
    /// glass as well as directly.
    pub fn samples(&self) -> crate::Result<Vec<crate::samples::Sample>> {
        let t = self.instant;
        let poses = self.poses(t);
        let moving = &self.moving;
        let stationary = Scene {
            objects: self.scene.objects.iter().filter(|o| !o.moves()).cloned().collect(),
            ..self.scene.clone()
        };
        let still = Renderer::new(&stationary);
        let still_poses = still.poses(t);
        // The stationary scene's object index back to the full scene's.
        let full_index: Vec<usize> = (0..moving.len()).filter(|&m| !moving[m]).collect();
        let c = &self.scene.camera;
        let n = c.samples as usize;
        let w = 1.0 / (n * n) as f64;
        let (width, height) = self.size();
        let bar = crate::progress::Bar::new(height as u64, "samples");
        let rows: Vec<Vec<crate::samples::Sample>> = (0..height as u32)
            .into_par_iter()
            .map(|j| {
                let mut out = vec![];
                for i in 0..width as u32 {
                    for s in 0..n * n {
                        let (x, y) = (
                            i as f64 + ((s % n) as f64 + 0.5) / n as f64,
                            j as f64 + ((s / n) as f64 + 0.5) / n as f64,
                        );
                        let ray = self.camera_ray(x, y);
                        self.walk(&ray, self.scene.max_depth, &poses, Branch::primary(w), &mut |nd| {
                            let sample = |kind, rgb, depth, object| crate::samples::Sample {
                                kind,
                                x: i,
                                y: j,
                                rgb,
                                depth,
                                object,
                                weight: nd.weight,
                                layer: nd.layer,
                                direct: nd.direct,
                            };
                            if let Some((r, levels)) = nd.entry {
                                let radiance = still.trace(&r, levels, &still_poses);
                                let behind = still.nearest(&r, &still_poses);
                                let depth = if nd.direct {
                                    behind
                                        .map_or(f64::INFINITY, |(_, h)| self.depth_of(add(r.origin, scale(r.dir, h.t))))
                                } else {
                                    nd.depth
                                };
                                let object = behind.map(|(q, _)| full_index[q]);
                                out.push(sample(SampleKind::Hidden, scale(radiance, nd.weight), depth, object));
                            }
                            out.push(sample(nd.kind, nd.rgb, nd.depth, nd.object));
                        });
                    }
                }
                bar.inc(1);
                out
            })
            .collect();
        Ok(rows.into_iter().flatten().collect())
    }

    /// The image at the scene's instant (`time`, default the exposure's start).
    pub fn render(&self) -> Vec<Array2<f64>> {
        self.render_at(self.instant)
    }

    /// The image at time `t`: R, G, B bands (linear), box-filtered over `samples²` sub-pixels.
    pub fn render_at(&self, t: f64) -> Vec<Array2<f64>> {
        let poses = self.poses(t);
        let frame = self.frame(t);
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
                        self.trace(&self.ray_from(&frame, x, y, None), self.scene.max_depth, &poses),
                    );
                }
            }
            scale(acc, 1.0 / (n * n) as f64)
        })
    }

    /// The distribution-ray-traced reference over the exposure: for every one of the `samples²`
    /// sub-pixel positions, `time_samples` stratified times (`(k + ξ)/N` of the cumulative
    /// exposure, mapped through the shutter's inverse CDF, so times are shutter-weighted), with
    /// jitter `ξ` from a hash of `(seed, pixel, sub-pixel, k)`: deterministic for a seed, any
    /// thread count. The camera is placed at each sample's time; with a thin lens each sample
    /// also takes its own aperture point (two more hashes, concentric disc map).
    pub fn render_reference(&self, time_samples: u32, seed: u64) -> crate::Result<Vec<Array2<f64>>> {
        self.integrate(time_samples, seed, "reference", |ray, poses| {
            self.trace(ray, self.scene.max_depth, poses)
        })
    }

    /// The true time band: per pixel, the fraction of the exposure (and of the pixel) in which
    /// the primary surface is a moving object, estimated with the same time samples as
    /// [`Renderer::render_reference`]. The yardstick for the paper's time band, and how the
    /// speed-against-error report tells covered from revealed background.
    pub fn moving_coverage(&self, time_samples: u32, seed: u64) -> crate::Result<Array2<f64>> {
        let bands = self.integrate(time_samples, seed, "coverage", |ray, poses| {
            let hit = self.nearest(ray, poses).is_some_and(|(i, _)| self.moving[i]);
            [if hit { 1.0 } else { 0.0 }, 0.0, 0.0]
        })?;
        Ok(bands.into_iter().next().expect("three bands"))
    }

    /// Averages `f(primary ray, poses)` over every pixel's sub-pixel positions and stratified,
    /// shutter-weighted, seeded time samples (and lens points), as documented on
    /// [`Renderer::render_reference`].
    fn integrate(
        &self,
        time_samples: u32,
        seed: u64,
        label: &str,
        f: impl Fn(&Ray, &[Rigid]) -> V + Sync,
    ) -> crate::Result<Vec<Array2<f64>>> {
        let shutter = self.scene.exposure()?;
        let n = self.scene.camera.samples as usize;
        let nt = time_samples.max(1) as usize;
        let w = self.size().0 as u64;
        Ok(self.per_pixel(label, |i, j| {
            let mut acc = [0.0; 3];
            for s in 0..n * n {
                let (x, y) = (
                    i as f64 + ((s % n) as f64 + 0.5) / n as f64,
                    j as f64 + ((s / n) as f64 + 0.5) / n as f64,
                );
                let key = (j as u64 * w + i as u64) * (n * n) as u64 + s as u64;
                for k in 0..nt {
                    let xi = unit_hash(seed, key, k as u64);
                    let t = shutter.time_at_fraction((k as f64 + xi) / nt as f64);
                    let lens = self.scene.camera.lens.map(|_| {
                        let salt = 0xA5A5_5A5A_DEAD_BEEF ^ seed;
                        [
                            unit_hash(salt, key, 2 * k as u64),
                            unit_hash(salt, key, 2 * k as u64 + 1),
                        ]
                    });
                    let ray = self.ray_from(&self.frame(t), x, y, lens);
                    acc = add(acc, f(&ray, &self.poses(t)));
                }
            }
            scale(acc, 1.0 / (n * n * nt) as f64)
        }))
    }

    /// Evaluates `f(column, row)` for every pixel, rows in parallel, into R, G, B bands.
    fn per_pixel(&self, label: &str, f: impl Fn(usize, usize) -> V + Sync) -> Vec<Array2<f64>> {
        let (w, h) = self.size();
        let bar = crate::progress::Bar::new(h as u64, label);
        let rows: Vec<Vec<V>> = (0..h)
            .into_par_iter()
            .map(|j| {
                let row = (0..w).map(|i| f(i, j)).collect();
                bar.inc(1);
                row
            })
            .collect();
        (0..3)
            .map(|k| Array2::from_shape_fn((h, w), |(j, i)| rows[j][i][k]))
            .collect()
    }
}

/// A uniform number in `[0, 1)` from `(seed, a, b)` (SplitMix64 finaliser over a mixed key).
fn unit_hash(seed: u64, a: u64, b: u64) -> f64 {
    let mut z = seed ^ a.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ b.wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    (z >> 11) as f64 / (1u64 << 53) as f64
}
