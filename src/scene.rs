//! Scene files (TOML, serde) for the stage-1 renderer: camera, lights, objects and Whitted
//! materials. Unknown fields are rejected; invalid values are refused before any rendering, with
//! the file, line, column and field named.
//!
//! Objects and the camera may move over the exposure (rigid motion in world space: translation
//! paths and rotation about an axis). Assets (OBJ meshes, image textures) are loaded while the
//! scene is parsed, relative to the scene file's folder, so a missing file is refused before any
//! rendering.

use crate::error::{Error, Result};
use crate::mesh::Mesh;
use crate::texture::Texture;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// Default largest accepted image side ([`Limits::max_resolution`]).
pub const MAX_RESOLUTION: u32 = 16384;

/// Caps on a scene's size, checked before rendering.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest accepted image width or height, pixels (the CLI's `--max-resolution`).
    pub max_resolution: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_resolution: MAX_RESOLUTION,
        }
    }
}

/// A scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Scene {
    /// The camera.
    pub camera: Camera,
    /// Colour of rays that hit nothing (linear RGB, default black).
    #[serde(default)]
    pub background: [f64; 3],
    /// Recursion limit for reflection and refraction (default 5).
    #[serde(default = "default_depth")]
    pub max_depth: u32,
    /// The shutter over the exposure (the spec language of `blurlab specs`; default box `[0, 1]`).
    #[serde(default)]
    pub shutter: crate::shutter::ShutterSpec,
    /// The instant the instantaneous image shows (default: the exposure's start).
    pub time: Option<f64>,
    /// Point lights.
    #[serde(default)]
    pub lights: Vec<Light>,
    /// Objects.
    #[serde(default)]
    pub objects: Vec<Object>,
}

fn default_depth() -> u32 {
    5
}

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
    /// the matching defocus disc (NOTES §5). Instantaneous images are pinhole images.
    pub lens: Option<Lens>,
    /// Rigid motion of the camera over the exposure (position and orientation), as for objects.
    pub motion: Option<Motion>,
}

/// A thin lens (NOTES §5). The field of view fixes the film's size; the lens fixes the blur.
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
    /// `height` pixels spanning vertical field of view `fov` degrees: NOTES §5's diameter
    /// `(F/N)·|z − z_f|/z · F/(z_f − F)` over the pixel pitch `2 v tan(fov/2) / height` with the
    /// image distance `v = F z_f / (z_f − F)`, which simplifies to
    /// `(F/N)·|z − z_f| / z · height / (2 z_f tan(fov/2))`.
    pub fn coc_radius_px(&self, z: f64, fov: f64, height: u32) -> f64 {
        let diameter = 2.0 * self.aperture_radius() * (z - self.focus_distance).abs() / z * height as f64
            / (2.0 * self.focus_distance * (fov.to_radians() / 2.0).tan());
        0.5 * diameter
    }
}

fn default_up() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

fn default_samples() -> u32 {
    1
}

/// A point light.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Light {
    /// Position.
    pub position: [f64; 3],
    /// Linear RGB intensity.
    pub colour: [f64; 3],
}

/// An object: a shape with a material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Object {
    /// Name (for reports).
    #[serde(default)]
    pub name: String,
    /// Geometry.
    pub shape: Shape,
    /// Surface.
    #[serde(default)]
    pub material: Material,
    /// Rigid motion over the exposure (default: still), applied after `transform`.
    pub motion: Option<Motion>,
    /// Fixed placement of the shape (rotation about the origin, then translation).
    pub transform: Option<Transform>,
}

/// A fixed rigid placement: rotate by `degrees` about `axis` through the origin, then translate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Transform {
    /// Rotation axis (non-zero; default +y).
    #[serde(default = "default_up")]
    pub axis: [f64; 3],
    /// Rotation angle, degrees (default 0).
    #[serde(default)]
    pub degrees: f64,
    /// Translation (default 0).
    #[serde(default)]
    pub translate: [f64; 3],
}

impl Transform {
    /// The transform as a [`Rigid`].
    pub fn rigid(&self) -> Rigid {
        let rot = Motion::Rotation {
            axis: self.axis,
            centre: [0.0; 3],
            speed: self.degrees,
        }
        .at(1.0);
        Rigid {
            d: self.translate,
            ..rot
        }
    }
}

impl Object {
    /// The object's pose at time `t`: its motion after its fixed transform.
    pub fn pose(&self, t: f64) -> Rigid {
        let placed = self.transform.as_ref().map_or(Rigid::IDENTITY, Transform::rigid);
        match &self.motion {
            Some(m) => m.at(t).after(&placed),
            None => placed,
        }
    }

    /// Whether the object moves over the exposure.
    pub fn moves(&self) -> bool {
        self.motion.is_some()
    }
}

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

/// A rigid transform `x ↦ R x + d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    /// Rotation (orthonormal rows).
    pub r: [[f64; 3]; 3],
    /// Translation.
    pub d: [f64; 3],
}

impl Rigid {
    /// The identity.
    pub const IDENTITY: Rigid = Rigid {
        r: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        d: [0.0; 3],
    };

    /// `R x + d`.
    pub fn apply(&self, x: [f64; 3]) -> [f64; 3] {
        let r = self.rotate(x);
        [r[0] + self.d[0], r[1] + self.d[1], r[2] + self.d[2]]
    }

    /// `R x`.
    pub fn rotate(&self, x: [f64; 3]) -> [f64; 3] {
        let m = &self.r;
        [0, 1, 2].map(|i| m[i][0] * x[0] + m[i][1] * x[1] + m[i][2] * x[2])
    }

    /// `Rᵀ x` (the inverse rotation).
    pub fn unrotate(&self, x: [f64; 3]) -> [f64; 3] {
        let m = &self.r;
        [0, 1, 2].map(|i| m[0][i] * x[0] + m[1][i] * x[1] + m[2][i] * x[2])
    }

    /// `self ∘ other`: `other` first.
    pub fn after(&self, other: &Rigid) -> Rigid {
        let a = &self.r;
        let b = &other.r;
        let r = [0, 1, 2].map(|i| [0, 1, 2].map(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j]));
        let d = self.apply(other.d);
        Rigid { r, d }
    }
}

impl Motion {
    /// The object's transform at time `t`.
    pub fn at(&self, t: f64) -> Rigid {
        let translate = |d: [f64; 3]| Rigid { d, ..Rigid::IDENTITY };
        match self {
            Motion::Linear { velocity: v } => translate(v.map(|x| x * t)),
            Motion::Accel {
                velocity,
                acceleration: a,
            } => {
                let v = velocity.unwrap_or([0.0; 3]);
                translate([0, 1, 2].map(|k| v[k] * t + 0.5 * a[k] * t * t))
            }
            Motion::Harmonic {
                amplitude,
                period,
                phase,
            } => {
                let s = (2.0 * std::f64::consts::PI * t / period + phase.unwrap_or(0.0).to_radians()).sin();
                translate(amplitude.map(|a| a * s))
            }
            Motion::Keyframes { points } => {
                let i = points.partition_point(|p| p[0] <= t);
                let d = if i == 0 {
                    [points[0][1], points[0][2], points[0][3]]
                } else if i == points.len() {
                    let p = points[points.len() - 1];
                    [p[1], p[2], p[3]]
                } else {
                    let (a, b) = (points[i - 1], points[i]);
                    let s = (t - a[0]) / (b[0] - a[0]);
                    [1, 2, 3].map(|k| a[k] + s * (b[k] - a[k]))
                };
                translate(d)
            }
            Motion::Rotation { axis, centre, speed } => {
                // Rodrigues: R = cos θ I + sin θ [k]× + (1 − cos θ) k kᵀ.
                let n = norm(*axis);
                let k = axis.map(|x| x / n);
                let th = (speed * t).to_radians();
                let (c, s) = (th.cos(), th.sin());
                let kx = [[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]];
                let r = [0, 1, 2].map(|i| {
                    [0, 1, 2].map(|j| (if i == j { c } else { 0.0 }) + s * kx[i][j] + (1.0 - c) * k[i] * k[j])
                });
                let rot = Rigid { r, d: [0.0; 3] };
                let rc = rot.rotate(*centre);
                Rigid {
                    r,
                    d: [centre[0] - rc[0], centre[1] - rc[1], centre[2] - rc[2]],
                }
            }
            Motion::Sum { motions } => motions.iter().fold(Rigid::IDENTITY, |acc, m| m.at(t).after(&acc)),
        }
    }

    fn validate(&self, f: &str) -> Result<()> {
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

/// Geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Shape {
    /// Sphere.
    Sphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius (> 0).
        radius: f64,
    },
    /// Infinite plane through `point` with `normal`.
    Plane {
        /// A point on the plane.
        point: [f64; 3],
        /// Normal (non-zero; normalised on load).
        normal: [f64; 3],
    },
    /// Axis-aligned box `[min, max]`.
    Box {
        /// Lower corner.
        min: [f64; 3],
        /// Upper corner (each component > `min`'s).
        max: [f64; 3],
    },
    /// Triangle.
    Triangle {
        /// Vertices (not collinear).
        vertices: [[f64; 3]; 3],
    },
    /// Flat disc (one-sided geometry, lit on both faces).
    Disc {
        /// Centre.
        centre: [f64; 3],
        /// Normal (non-zero).
        normal: [f64; 3],
        /// Radius (> 0).
        radius: f64,
    },
    /// Triangle mesh from an OBJ file (flat-shaded; every model in the file, triangulated).
    Mesh {
        /// OBJ file, relative to the scene file's folder.
        file: String,
        /// Uniform scale applied to the file's coordinates (> 0, default 1).
        scale: Option<f64>,
        /// The loaded mesh with its BVH (filled in by [`Scene::load_assets`]).
        #[serde(skip)]
        mesh: Option<Arc<Mesh>>,
    },
}

impl Shape {
    /// The point whose image path stands for the object's motion (centre or centroid); `None`
    /// for unbounded planes.
    pub fn reference_point(&self) -> Option<[f64; 3]> {
        match self {
            Shape::Sphere { centre, .. } | Shape::Disc { centre, .. } => Some(*centre),
            Shape::Box { min, max } => Some([0, 1, 2].map(|k| 0.5 * (min[k] + max[k]))),
            Shape::Triangle { vertices: v } => Some([0, 1, 2].map(|k| (v[0][k] + v[1][k] + v[2][k]) / 3.0)),
            Shape::Mesh { mesh, .. } => mesh.as_ref().map(|m| {
                let (lo, hi) = m.bounds();
                [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]))
            }),
            Shape::Plane { .. } => None,
        }
    }

    /// Points on the surface whose image paths bound the object's space variance: 64 Fibonacci
    /// points on a sphere, 32 on a disc's rim, a box's 8 corners, a triangle's vertices (a superset
    /// of the silhouette for every pose).
    pub fn outline_points(&self) -> Vec<[f64; 3]> {
        match self {
            Shape::Sphere { centre, radius } => (0..64)
                .map(|i| {
                    let z = 1.0 - (2.0 * i as f64 + 1.0) / 64.0;
                    let r = (1.0 - z * z).sqrt();
                    let phi = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
                    [
                        centre[0] + radius * r * phi.cos(),
                        centre[1] + radius * r * phi.sin(),
                        centre[2] + radius * z,
                    ]
                })
                .collect(),
            Shape::Disc { centre, normal, radius } => {
                let n = normal.map(|x| x / norm(*normal));
                let helper = if n[0].abs() < 0.9 {
                    [1.0, 0.0, 0.0]
                } else {
                    [0.0, 1.0, 0.0]
                };
                let u = cross(n, helper);
                let u = u.map(|x| x / norm(u));
                let v = cross(n, u);
                (0..32)
                    .map(|i| {
                        let a = i as f64 * std::f64::consts::TAU / 32.0;
                        [0, 1, 2].map(|k| centre[k] + radius * (a.cos() * u[k] + a.sin() * v[k]))
                    })
                    .collect()
            }
            Shape::Box { min, max } => (0..8)
                .map(|c| [0, 1, 2].map(|k| if c >> k & 1 == 1 { max[k] } else { min[k] }))
                .collect(),
            Shape::Triangle { vertices } => vertices.to_vec(),
            Shape::Mesh { mesh, .. } => mesh.as_ref().map_or(vec![], |m| {
                let (lo, hi) = m.bounds();
                Shape::Box { min: lo, max: hi }.outline_points()
            }),
            Shape::Plane { .. } => vec![],
        }
    }
}

/// Whitted's material terms (NOTES §1): `I = Ia + Id + Is + Ir + It`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Base colour (linear RGB in [0, 1]).
    pub colour: [f64; 3],
    /// Ambient coefficient.
    pub ambient: f64,
    /// Diffuse coefficient.
    pub diffuse: f64,
    /// Specular coefficient.
    pub specular: f64,
    /// Phong exponent.
    pub exponent: f64,
    /// Mirror reflection coefficient.
    pub reflection: f64,
    /// Transmission coefficient.
    pub transmission: f64,
    /// Index of refraction (≥ 1 … any positive value).
    pub ior: f64,
    /// Checker texture: alternates `colour` with this colour in cubes of `scale`.
    pub checker: Option<Checker>,
    /// Texture on a sphere or box: an image file (PNG sRGB or linear EXR; relative to the scene
    /// file) or `builtin:dice`; it multiplies `colour` (set `colour = [1, 1, 1]` for the image
    /// as it is).
    pub texture: Option<String>,
    /// The loaded texture (filled in by [`Scene::load_assets`]).
    #[serde(skip)]
    pub loaded: Option<Arc<Texture>>,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            colour: [0.8; 3],
            ambient: 0.1,
            diffuse: 0.8,
            specular: 0.0,
            exponent: 20.0,
            reflection: 0.0,
            transmission: 0.0,
            ior: 1.5,
            checker: None,
            texture: None,
            loaded: None,
        }
    }
}

/// A 3D checkerboard texture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Checker {
    /// Cube side in scene units (> 0).
    pub scale: f64,
    /// The second colour.
    pub colour: [f64; 3],
}

/// Built-in scenes: `(name, description, TOML)`; each is also a file under `scenes/`.
pub const BUILTIN: &[(&str, &str, &str)] = &[
    (
        "fig7",
        "paper figure 7: a magnet and ten metallic balls accelerating toward it",
        include_str!("../scenes/fig7.toml"),
    ),
    (
        "fig8",
        "paper figure 8: a textured cube and three transparent spheres, moving, in a mirror",
        include_str!("../scenes/fig8.toml"),
    ),
    (
        "disc",
        "a flat uniformly lit disc moving uniformly over black (closed-form blur)",
        include_str!("../scenes/disc.toml"),
    ),
    (
        "crossing",
        "two balls whose depth order changes during the exposure",
        include_str!("../scenes/crossing.toml"),
    ),
    (
        "whitted",
        "Whitted's still life: mirror and glass balls over a checkerboard",
        include_str!("../scenes/whitted.toml"),
    ),
    (
        "moving",
        "a ball flying over a checkerboard and a spinning box",
        include_str!("../scenes/moving.toml"),
    ),
];

impl Scene {
    /// A scene file, or a built-in scene's name when no such file exists.
    pub fn load_or_builtin(spec: &Path) -> Result<Scene> {
        Scene::load_or_builtin_with(spec, &Limits::default())
    }

    /// [`Scene::load_or_builtin`] under `limits`.
    pub fn load_or_builtin_with(spec: &Path, limits: &Limits) -> Result<Scene> {
        if !spec.exists() {
            if let Some((name, _, src)) = BUILTIN.iter().find(|b| Path::new(b.0) == spec) {
                return Scene::parse_with(src, Path::new(&format!("<built-in {name}>")), limits);
            }
        }
        Scene::load_with(spec, limits)
    }
}

/// 1-based line and column of byte `offset` in `src`.
fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..offset.min(src.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// A position in a parsed TOML document.
enum Node<'a> {
    Item(&'a toml_edit::Item),
    Table(&'a toml_edit::Table),
    Value(&'a toml_edit::Value),
}

impl<'a> Node<'a> {
    fn get(&self, key: &str) -> Option<Node<'a>> {
        match self {
            Node::Item(i) => match i.as_value() {
                Some(v) => Node::Value(v).get(key),
                None => i.get(key).map(Node::Item),
            },
            Node::Table(t) => t.get(key).map(Node::Item),
            Node::Value(v) => v.as_inline_table()?.get(key).map(Node::Value),
        }
    }

    fn index(&self, i: usize) -> Option<Node<'a>> {
        match self {
            Node::Item(it) => match it.as_array_of_tables() {
                Some(a) => a.get(i).map(Node::Table),
                None => Node::Value(it.as_value()?).index(i),
            },
            Node::Table(_) => None,
            Node::Value(v) => v.as_array()?.get(i).map(Node::Value),
        }
    }

    fn span(&self) -> Option<std::ops::Range<usize>> {
        match self {
            Node::Item(i) => i.span(),
            Node::Table(t) => t.span(),
            Node::Value(v) => v.span(),
        }
    }
}

/// Byte span of the value at a dotted `field` path (`objects[2].shape.radius`) in `src`, or of
/// the nearest enclosing item that has one.
fn locate(src: &str, field: &str) -> Option<std::ops::Range<usize>> {
    let doc = toml_edit::ImDocument::parse(src.to_string()).ok()?;
    let mut node = Node::Item(doc.as_item());
    let mut best = None;
    for part in field.split('.') {
        let (key, index) = match part.split_once('[') {
            Some((k, rest)) => (k, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let Some(next) = node.get(key) else { break };
        node = next;
        best = node.span().or(best);
        if let Some(i) = index {
            let Some(next) = node.index(i) else { break };
            node = next;
            best = node.span().or(best);
        }
    }
    best
}

/// Wraps an error with the file and, where found, the line and column of its field.
fn at(path: &Path, src: &str, e: Error) -> Error {
    let field = match &e {
        Error::Invalid { field, .. } => Some(field.clone()),
        _ => None,
    };
    let loc = field
        .as_deref()
        .and_then(|f| locate(src, f))
        .map(|s| line_col(src, s.start));
    match (e, loc) {
        (Error::Invalid { field, value, expected }, Some((l, c))) => Error::Invalid {
            field: format!("{}:{l}:{c}: {field}", path.display()),
            value,
            expected,
        },
        (Error::Invalid { field, value, expected }, None) => Error::Invalid {
            field: format!("{}: {field}", path.display()),
            value,
            expected,
        },
        (other, _) => other,
    }
}

impl Scene {
    /// The compiled shutter (validated by [`Scene::validate`]).
    pub fn exposure(&self) -> Result<crate::shutter::Shutter> {
        self.shutter.compile("shutter")
    }

    /// The instant of the instantaneous image.
    pub fn instant(&self) -> Result<f64> {
        Ok(self.time.unwrap_or(self.exposure()?.window().0))
    }

    /// Parses and validates a scene from TOML text with the default [`Limits`]; `path` names the
    /// source in errors and its folder is where relative asset paths start.
    pub fn parse(src: &str, path: &Path) -> Result<Scene> {
        Scene::parse_with(src, path, &Limits::default())
    }

    /// [`Scene::parse`] under `limits`.
    pub fn parse_with(src: &str, path: &Path, limits: &Limits) -> Result<Scene> {
        let mut scene: Scene = toml::from_str(src).map_err(|e| {
            let (l, c) = e.span().map(|s| line_col(src, s.start)).unwrap_or((0, 0));
            Error::Parse {
                spec: format!("{}:{l}:{c}", path.display()),
                message: e.message().to_string(),
            }
        })?;
        scene.validate_with(limits).map_err(|e| at(path, src, e))?;
        let base = path.parent().filter(|p| p.is_dir());
        scene.load_assets(base).map_err(|e| at(path, src, e))?;
        Ok(scene)
    }

    /// Reads, parses and validates a scene file.
    pub fn load(path: &Path) -> Result<Scene> {
        Scene::load_with(path, &Limits::default())
    }

    /// [`Scene::load`] under `limits`.
    pub fn load_with(path: &Path, limits: &Limits) -> Result<Scene> {
        let src = std::fs::read_to_string(path)
            .map_err(|e| Error::invalid("scene", path.display(), format!("a readable TOML file ({e})")))?;
        Scene::parse_with(&src, path, limits)
    }

    /// Loads every mesh and texture (relative paths from `base`, else the working directory),
    /// naming the field of a missing or unreadable file. Scenes built in code call this before
    /// rendering; [`Scene::parse`] does it itself.
    pub fn load_assets(&mut self, base: Option<&Path>) -> Result<()> {
        let resolve = |f: &str| match base {
            Some(b) if Path::new(f).is_relative() => b.join(f),
            _ => Path::new(f).to_path_buf(),
        };
        for (i, o) in self.objects.iter_mut().enumerate() {
            if let Shape::Mesh { file, scale, mesh } = &mut o.shape {
                let field = format!("objects[{i}].shape.file");
                let p = resolve(file);
                if !p.is_file() {
                    return Err(Error::invalid(field, p.display(), "an existing OBJ file"));
                }
                *mesh = Some(Arc::new(Mesh::load_obj(&p, scale.unwrap_or(1.0), &field)?));
            }
            if let Some(name) = &o.material.texture {
                let field = format!("objects[{i}].material.texture");
                o.material.loaded = Some(Arc::new(Texture::load(name, base, &field)?));
            }
        }
        Ok(())
    }

    /// Checks every value's domain under the default [`Limits`], naming the field.
    pub fn validate(&self) -> Result<()> {
        self.validate_with(&Limits::default())
    }

    /// Checks every value's domain under `limits`, naming the field.
    pub fn validate_with(&self, limits: &Limits) -> Result<()> {
        let cap = limits.max_resolution;
        let finite3 = |f: &str, v: [f64; 3]| -> Result<()> {
            for (i, x) in v.iter().enumerate() {
                crate::error::finite(&format!("{f}[{i}]"), *x)?;
            }
            Ok(())
        };
        let c = &self.camera;
        finite3("camera.position", c.position)?;
        finite3("camera.look-at", c.look_at)?;
        finite3("camera.up", c.up)?;
        if !(c.fov.is_finite() && c.fov > 0.0 && c.fov < 180.0) {
            return Err(Error::invalid(
                "camera.fov",
                c.fov,
                "a vertical field of view in (0, 180) degrees",
            ));
        }
        for (name, v) in [("camera.width", c.width), ("camera.height", c.height)] {
            if v == 0 || v > cap {
                return Err(Error::invalid(
                    name,
                    v,
                    format!("a resolution in 1..={cap} (raise the cap with --max-resolution)"),
                ));
            }
        }
        if c.samples == 0 || c.samples > 64 {
            return Err(Error::invalid(
                "camera.samples",
                c.samples,
                "1..=64 samples per pixel axis",
            ));
        }
        let d = sub(c.look_at, c.position);
        if norm(d) == 0.0 || norm(cross(d, c.up)) == 0.0 {
            return Err(Error::invalid(
                "camera.up",
                format!("{:?}", c.up),
                "a direction not parallel to look-at − position",
            ));
        }
        if let Some(l) = &c.lens {
            crate::error::positive("camera.lens.focal-length", l.focal_length)?;
            crate::error::positive("camera.lens.f-number", l.f_number)?;
            crate::error::finite("camera.lens.focus-distance", l.focus_distance)?;
            if l.focus_distance <= l.focal_length {
                return Err(Error::invalid(
                    "camera.lens.focus-distance",
                    l.focus_distance,
                    format!("a distance beyond the focal length {}", l.focal_length),
                ));
            }
        }
        if let Some(m) = &c.motion {
            m.validate("camera.motion")?;
        }
        if self.max_depth > 64 {
            return Err(Error::invalid("max-depth", self.max_depth, "at most 64"));
        }
        finite3("background", self.background)?;
        for (i, l) in self.lights.iter().enumerate() {
            finite3(&format!("lights[{i}].position"), l.position)?;
            finite3(&format!("lights[{i}].colour"), l.colour)?;
            if l.colour.iter().any(|x| *x < 0.0) {
                return Err(Error::invalid(
                    format!("lights[{i}].colour"),
                    format!("{:?}", l.colour),
                    "non-negative intensities",
                ));
            }
        }
        for (i, o) in self.objects.iter().enumerate() {
            let f = |k: &str| format!("objects[{i}].{k}");
            match &o.shape {
                Shape::Sphere { centre, radius } => {
                    finite3(&f("shape.centre"), *centre)?;
                    crate::error::positive(&f("shape.radius"), *radius)?;
                }
                Shape::Plane { point, normal } => {
                    finite3(&f("shape.point"), *point)?;
                    finite3(&f("shape.normal"), *normal)?;
                    if norm(*normal) == 0.0 {
                        return Err(Error::invalid(f("shape.normal"), "[0, 0, 0]", "a non-zero normal"));
                    }
                }
                Shape::Box { min, max } => {
                    finite3(&f("shape.min"), *min)?;
                    finite3(&f("shape.max"), *max)?;
                    if (0..3).any(|k| max[k] <= min[k]) {
                        return Err(Error::invalid(
                            f("shape.max"),
                            format!("{max:?}"),
                            format!("every component greater than min = {min:?}"),
                        ));
                    }
                }
                Shape::Disc { centre, normal, radius } => {
                    finite3(&f("shape.centre"), *centre)?;
                    finite3(&f("shape.normal"), *normal)?;
                    if norm(*normal) == 0.0 {
                        return Err(Error::invalid(f("shape.normal"), "[0, 0, 0]", "a non-zero normal"));
                    }
                    crate::error::positive(&f("shape.radius"), *radius)?;
                }
                Shape::Mesh { scale, .. } => {
                    crate::error::positive(&f("shape.scale"), scale.unwrap_or(1.0))?;
                }
                Shape::Triangle { vertices } => {
                    for (k, v) in vertices.iter().enumerate() {
                        finite3(&f(&format!("shape.vertices[{k}]")), *v)?;
                    }
                    if norm(cross(sub(vertices[1], vertices[0]), sub(vertices[2], vertices[0]))) == 0.0 {
                        return Err(Error::invalid(
                            f("shape.vertices"),
                            format!("{vertices:?}"),
                            "three vertices that are not collinear",
                        ));
                    }
                }
            }
            let m = &o.material;
            finite3(&f("material.colour"), m.colour)?;
            for (k, v) in [
                ("ambient", m.ambient),
                ("diffuse", m.diffuse),
                ("specular", m.specular),
                ("reflection", m.reflection),
                ("transmission", m.transmission),
            ] {
                crate::error::non_negative(&f(&format!("material.{k}")), v)?;
            }
            crate::error::non_negative(&f("material.exponent"), m.exponent)?;
            crate::error::positive(&f("material.ior"), m.ior)?;
            if let Some(ch) = &m.checker {
                crate::error::positive(&f("material.checker.scale"), ch.scale)?;
                finite3(&f("material.checker.colour"), ch.colour)?;
            }
            if m.texture.is_some() && !matches!(o.shape, Shape::Sphere { .. } | Shape::Box { .. }) {
                return Err(Error::invalid(
                    f("material.texture"),
                    m.texture.as_deref().unwrap_or_default(),
                    "a texture only on a sphere or a box",
                ));
            }
            if let Some(mo) = &o.motion {
                mo.validate(&f("motion"))?;
            }
            if let Some(t) = &o.transform {
                finite3(&f("transform.axis"), t.axis)?;
                finite3(&f("transform.translate"), t.translate)?;
                crate::error::finite(&f("transform.degrees"), t.degrees)?;
                if norm(t.axis) == 0.0 {
                    return Err(Error::invalid(f("transform.axis"), "[0, 0, 0]", "a non-zero axis"));
                }
            }
        }
        self.shutter.compile("shutter")?;
        if let Some(t) = self.time {
            crate::error::finite("time", t)?;
        }
        Ok(())
    }
}

/// `a − b`.
pub fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Cross product.
pub fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean norm.
pub fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}
