//! A measurement target's image-plane description, derived from its scene file alone (THEORY
//! §10.1): a flat, ambient-lit triangle parallel to the film, whose first edge is the slanted
//! edge; a still pinhole or thin-lens camera; a rigid translation with no component in depth. Under
//! those conditions every point of the triangle moves by the same image displacement, so the
//! blur is one PSF, and its model in the spec language follows from the camera's scale: what the
//! renders are held against. A scene that breaks a condition is refused, naming it.

use blurlab::error::{Error, Result};
use blurlab::geometry::{cross, dot, normalise, sub, V3};
use blurlab::psf::{DiscSpec, Model, PathSpec};
use blurlab::scene::{Motion, Object, Scene, Shape, Timing};

/// How far from exact a condition may be (relative): rounding of the scene's own numbers.
const FLAT: f64 = 1e-9;

/// A slanted-edge target as the film sees it.
#[derive(Debug, Clone)]
pub struct EdgeTarget {
    /// Picture size, pixels.
    pub width: usize,
    /// Picture size, pixels.
    pub height: usize,
    /// Sub-pixel samples per axis (`s`; `s²` point samples per pixel).
    pub samples: usize,
    /// A point of the edge at the instant, pixels (x right, y down).
    pub point: [f64; 2],
    /// Unit normal of the edge, towards the triangle (the bright side).
    pub normal: [f64; 2],
    /// Radiance of the triangle and of the background (the first band).
    pub levels: (f64, f64),
    /// Pixels per scene unit in the triangle's plane.
    pub scale: f64,
    /// Image displacement `d(t)` at `times` (from the instant), pixels.
    pub displacement: Vec<[f64; 2]>,
    /// The times of `displacement`: evenly spaced over the exposure's window.
    pub times: Vec<f64>,
    /// Radius of the thin lens's defocus disc on the film, pixels (0 for a pinhole).
    pub defocus: f64,
    /// The blur as a PSF model in the spec language (motion, the scene's shutter, the disc),
    /// before any travelling curtain.
    pub model: Model,
    /// The direction `n/k` at whose frequencies `f·sense` the model's `H` gives the measured
    /// edge's transfer: `normal` without a curtain; under one, the instant's edge normal `n`
    /// over the curtain's stretch `k` (THEORY §4.3).
    pub sense: [f64; 2],
    /// The direction the point samples' aperture is taken along: `normal`, or `n/k` for a
    /// rolling shutter's lines (a line's samples share its window, so inside a pixel the edge is
    /// the instant's).
    pub aperture: [f64; 2],
    /// The camera's travelling curtain, if any.
    pub curtain: Option<Timing>,
    /// Under a curtain and uniform motion: how each point sample's window moves its edge.
    pub skew: Option<Skew>,
    /// The thin lens's aperture radius, scene units (`None`: a pinhole).
    pub aperture_radius: Option<f64>,
    /// Pixels stage 1 renders around the frame for this scene (stage 2's bands are laid out
    /// over the margined images).
    pub margin: usize,
}

/// A uniformly moving edge under a travelling curtain (THEORY §4.3): a point sample at `p`
/// with delay `D(p)` is lit while `n·d(t) < n·(p − a) − (n·v) D(p)`, `t` over the scene's
/// shutter. With `D` linear across the film (a slit) that is an edge again, with normal
/// `n − (n·v)∇D` of length `k`; a rolling shutter's rows step it line by line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skew {
    /// The edge's normal `n` at the instant.
    pub normal: [f64; 2],
    /// A point `a` of the edge at the instant, pixels.
    pub point: [f64; 2],
    /// The image velocity `v`, pixels per unit time.
    pub velocity: [f64; 2],
    /// `k = |n − (n·v)∇D|`: the measured edge's spread is the instant's over `k`.
    pub stretch: f64,
}

/// Displacement samples over the exposure: fine enough that a level is crossed at most once
/// between neighbours for any path a target uses (two periods of vibration give 16 384 samples
/// a period).
pub const TIME_STEPS: usize = 32_768;

impl EdgeTarget {
    /// The target of `scene`, or an error naming the condition the scene breaks.
    pub fn from_scene(scene: &Scene) -> Result<EdgeTarget> {
        let (object, vertices) = the_triangle(scene)?;
        let m = &object.material;
        let c = &scene.camera;
        let forward = normalise(sub(c.look_at, c.position));
        let right = normalise(cross(forward, c.up));
        let up = cross(right, forward);
        let placed = object.pose(scene.instant()?);
        let v = vertices.map(|p| placed.apply(p));
        let face = normalise(cross(sub(v[1], v[0]), sub(v[2], v[0])));
        if 1.0 - dot(face, forward).abs() > FLAT {
            return refuse(
                "objects[0]",
                "a triangle not parallel to the film",
                "a triangle parallel to the film (its image motion is then the same everywhere)",
            );
        }
        let depth = dot(sub(v[0], c.position), forward);
        if depth <= 0.0 {
            return refuse(
                "objects[0]",
                "a triangle behind the camera",
                "a triangle in front of it",
            );
        }
        let scale = c.height as f64 / (2.0 * (c.fov.to_radians() / 2.0).tan()) / depth;
        // Pinhole projection, then the film's pixels: centre (w/2, h/2), y down.
        let project = |p: V3| {
            let d = sub(p, c.position);
            let z = dot(d, forward);
            let k = scale * depth / z;
            [
                c.width as f64 / 2.0 + k * dot(d, right),
                c.height as f64 / 2.0 - k * dot(d, up),
            ]
        };
        let to_image = |d: V3| [scale * dot(d, right), -scale * dot(d, up)];
        let (a, b, inside) = (project(v[0]), project(v[1]), project(v[2]));
        let along = normalise([b[0] - a[0], b[1] - a[1], 0.0]);
        let mut normal = [-along[1], along[0]];
        if (inside[0] - a[0]) * normal[0] + (inside[1] - a[1]) * normal[1] < 0.0 {
            normal = [-normal[0], -normal[1]];
        }
        let (t0, t1) = scene.exposure()?.window();
        let times: Vec<f64> = (0..=TIME_STEPS)
            .map(|i| t0 + (t1 - t0) * i as f64 / TIME_STEPS as f64)
            .collect();
        let at_instant = v[0];
        let mut displacement = Vec::with_capacity(times.len());
        for &t in &times {
            let d = sub(object.pose(t).apply(vertices[0]), at_instant);
            if dot(d, forward).abs() > FLAT * (1.0 + depth) {
                return refuse(
                    "objects[0].motion",
                    "motion in depth",
                    "a translation parallel to the film (motion in depth changes the image's scale)",
                );
            }
            displacement.push(to_image(d));
        }
        let defocus = c.lens.map_or(0.0, |l| l.coc_radius_px(depth, c.fov, c.height));
        let motion = object.motion.as_ref().map(|m| image_path(m, to_image)).transpose()?;
        if defocus > 0.0 && motion.is_some() {
            return refuse(
                "camera.lens",
                "a thin lens on a moving target",
                "defocus on a still target (defocus with motion has no closed-form expected picture here)",
            );
        }
        let curtain = c.timing(0);
        let skew = match (&curtain, &object.motion) {
            (None, _) | (Some(_), None) => None,
            (Some(t), Some(Motion::Linear { velocity })) => Some(skew_of(t, normal, a, to_image(*velocity))),
            (Some(_), Some(_)) => return refuse(
                "objects[0].motion",
                "a non-uniform motion under camera.curtain",
                "a linear motion (under a travelling curtain the expected picture is closed-form for uniform motion)",
            ),
        };
        let (point, measured, sense, aperture) = match skew {
            None => (a, normal, normal, normal),
            Some(k) => {
                let (p, m) = skewed_edge(curtain.as_ref().expect("a curtain"), &k);
                let sense = [normal[0] / k.stretch, normal[1] / k.stretch];
                let lines = curtain.is_some_and(|t| t.curtain.lines);
                (p, m, sense, if lines { sense } else { m })
            }
        };
        Ok(EdgeTarget {
            width: c.width as usize,
            height: c.height as usize,
            samples: c.samples as usize,
            point,
            normal: measured,
            sense,
            aperture,
            curtain,
            skew,
            aperture_radius: c.lens.map(|l| l.aperture_radius()),
            margin: blurlab::blur::overscan(scene, &blurlab::blur::Settings::default())?,
            levels: (m.ambient * m.colour[0], scene.background[0]),
            scale,
            displacement,
            times,
            defocus,
            model: Model {
                motion,
                shutter: Some(scene.shutter.clone()),
                disc: (defocus > 0.0).then_some(DiscSpec { radius: defocus }),
                gauss: None,
                focal_plane: None,
                reference: Some(scene.instant()?),
            },
        })
    }

    /// The edge normal's angle, degrees from +x toward +y (y down).
    pub fn normal_angle(&self) -> f64 {
        self.normal[1].atan2(self.normal[0]).to_degrees()
    }
}

/// The gradient `∇D` of a curtain's chief-ray delay across the film, and its value at pixel
/// `(0, 0)` (continuous; a rolling shutter's line centres lie on it).
fn delay_plane(t: &Timing) -> ([f64; 2], f64) {
    let at = |x: f64, y: f64| t.band_delay(if t.vertical() { y } else { x });
    let d0 = at(0.0, 0.0);
    ([at(1.0, 0.0) - d0, at(0.0, 1.0) - d0], d0)
}

/// The skew of an edge with normal `n` through `a` moving at `v` pixels per unit time.
fn skew_of(t: &Timing, n: [f64; 2], a: [f64; 2], v: [f64; 2]) -> Skew {
    let (grad, _) = delay_plane(t);
    let nv = n[0] * v[0] + n[1] * v[1];
    let stretch = (n[0] - nv * grad[0]).hypot(n[1] - nv * grad[1]);
    Skew {
        normal: n,
        point: a,
        velocity: v,
        stretch,
    }
}

/// The film's edge under the curtain: a point of it and its unit normal `(n − (n·v)∇D)/k`,
/// from `n·p − (n·v)(D₀ + ∇D·p) = n·a`.
fn skewed_edge(t: &Timing, k: &Skew) -> ([f64; 2], [f64; 2]) {
    let (grad, d0) = delay_plane(t);
    let n = k.normal;
    let nv = n[0] * k.velocity[0] + n[1] * k.velocity[1];
    let m = [(n[0] - nv * grad[0]) / k.stretch, (n[1] - nv * grad[1]) / k.stretch];
    let c = (n[0] * k.point[0] + n[1] * k.point[1] + nv * d0) / k.stretch;
    ([m[0] * c, m[1] * c], m)
}

/// The error for a scene that breaks a target's condition.
fn refuse<T>(field: &str, value: &str, expected: &str) -> Result<T> {
    Err(Error::invalid(field, value, expected))
}

/// The scene's one object, a plain ambient-lit triangle, and its vertices; refused (naming the
/// condition) when the camera moves or the scene holds anything else.
fn the_triangle(scene: &Scene) -> Result<(&Object, &[V3; 3])> {
    if scene.camera.motion.is_some() {
        return refuse(
            "camera.motion",
            "a moving camera",
            "a still camera (a measurement target)",
        );
    }
    let [object] = scene.objects.as_slice() else {
        return refuse(
            "objects",
            &format!("{} objects", scene.objects.len()),
            "exactly one object: the triangle whose first edge is measured",
        );
    };
    let Shape::Triangle { vertices } = &object.shape else {
        return refuse(
            "objects[0].shape",
            "not a triangle",
            "a triangle (its first edge is the slanted edge)",
        );
    };
    let m = &object.material;
    if m.diffuse != 0.0
        || m.specular != 0.0
        || m.reflection != 0.0
        || m.transmission != 0.0
        || m.texture.is_some()
        || m.checker.is_some()
    {
        return refuse(
            "objects[0].material",
            "a lit, reflecting, refracting or textured surface",
            "an ambient-only plain surface (radiance = ambient × colour)",
        );
    }
    Ok((object, vertices))
}

/// A world translation's image path in the spec language: `to_image` maps a world displacement
/// to pixels. Rotations are refused (their image motion differs from point to point).
fn image_path(m: &Motion, to_image: impl Fn(V3) -> [f64; 2] + Copy) -> Result<PathSpec> {
    let polar = |v: [f64; 2]| (v[0].hypot(v[1]), v[1].atan2(v[0]).to_degrees());
    Ok(match m {
        Motion::Linear { velocity } => PathSpec::Uniform {
            length: None,
            angle: None,
            vector: Some(to_image(*velocity)),
        },
        Motion::Accel { velocity, acceleration } => {
            let (a, angle) = polar(to_image(*acceleration));
            let v0 = to_image(velocity.unwrap_or([0.0; 3]));
            // The spec's initial velocity is along the acceleration.
            let along = v0[0] * angle.to_radians().cos() + v0[1] * angle.to_radians().sin();
            if (v0[0] - along * angle.to_radians().cos()).hypot(v0[1] - along * angle.to_radians().sin())
                > FLAT * (1.0 + a)
            {
                return Err(Error::invalid(
                    "objects[0].motion.velocity",
                    "a velocity across the acceleration",
                    "an initial velocity along the acceleration (a straight image path)",
                ));
            }
            PathSpec::Accel {
                length: None,
                acceleration: Some(a),
                velocity: Some(along),
                angle: Some(angle),
            }
        }
        Motion::Harmonic {
            amplitude,
            period,
            phase,
        } => {
            let (amplitude, angle) = polar(to_image(*amplitude));
            PathSpec::Harmonic {
                amplitude,
                period: *period,
                phase: *phase,
                angle: Some(angle),
            }
        }
        Motion::Keyframes { points } => PathSpec::Keyframes {
            points: points
                .iter()
                .map(|p| {
                    let d = to_image([p[1] - points[0][1], p[2] - points[0][2], p[3] - points[0][3]]);
                    [p[0], d[0], d[1]]
                })
                .collect(),
        },
        Motion::Sum { motions } => PathSpec::Sum {
            paths: motions.iter().map(|m| image_path(m, to_image)).collect::<Result<_>>()?,
        },
        Motion::Rotation { .. } => {
            return Err(Error::invalid(
                "objects[0].motion",
                "a rotation",
                "a translation (a rotation's image motion differs from point to point)",
            ))
        }
    })
}
