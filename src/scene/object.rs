//! What a scene holds besides its camera: point lights, and objects — a shape, a Whitted
//! material, an optional fixed placement and an optional rigid motion.

use super::camera::default_up;
use super::mesh::Mesh;
use super::motion::Motion;
use super::texture::Texture;
use crate::geometry::{cross, norm, Rigid};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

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
        Rigid {
            d: self.translate,
            ..Rigid::rotation(self.axis, [0.0; 3], self.degrees)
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
        /// The loaded mesh with its BVH (filled in by [`super::Scene::load_assets`]).
        #[serde(skip)]
        mesh: Option<Arc<Mesh>>,
    },
    /// A rock: an icosphere of `20 · 4^subdivisions` flat triangles, displaced radially by a
    /// fixed relief (`super::procedural`) — production-sized geometry made in place.
    DisplacedSphere {
        /// Centre.
        centre: [f64; 3],
        /// Radius before displacement (> 0).
        radius: f64,
        /// Largest radial displacement as a fraction of the radius (in `[0, 1)`, default 0.15).
        #[serde(default = "default_relief")]
        relief: f64,
        /// Subdivision level, 0 … 8 (80 triangles at 1, 1 310 720 at 8).
        subdivisions: u32,
        /// The generated mesh with its BVH (filled in by [`super::Scene::load_assets`]).
        #[serde(skip)]
        mesh: Option<Arc<Mesh>>,
    },
}

fn default_relief() -> f64 {
    0.15
}

impl Shape {
    /// The triangle mesh behind a mesh or a displaced sphere, once loaded.
    pub fn mesh(&self) -> Option<&Mesh> {
        match self {
            Shape::Mesh { mesh, .. } | Shape::DisplacedSphere { mesh, .. } => mesh.as_deref(),
            _ => None,
        }
    }

    /// The point whose image path stands for the object's motion (centre or centroid); `None`
    /// for unbounded planes.
    pub fn reference_point(&self) -> Option<[f64; 3]> {
        match self {
            Shape::Sphere { centre, .. } | Shape::Disc { centre, .. } => Some(*centre),
            Shape::Box { min, max } => Some([0, 1, 2].map(|k| 0.5 * (min[k] + max[k]))),
            Shape::Triangle { vertices: v } => Some([0, 1, 2].map(|k| (v[0][k] + v[1][k] + v[2][k]) / 3.0)),
            Shape::DisplacedSphere { centre, .. } => Some(*centre),
            Shape::Mesh { .. } => self.mesh().map(|m| {
                let (lo, hi) = m.bounds();
                [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]))
            }),
            Shape::Plane { .. } => None,
        }
    }

    /// Points on the surface whose image paths bound the object's space variance: 64 Fibonacci
    /// points on a sphere, 32 on a disc's rim, a box's 8 corners, a triangle's vertices (a superset
    /// of the silhouette for every pose).
    pub(crate) fn outline_points(&self) -> Vec<[f64; 3]> {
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
            Shape::Mesh { .. } | Shape::DisplacedSphere { .. } => self.mesh().map_or(vec![], |m| {
                let (lo, hi) = m.bounds();
                Shape::Box { min: lo, max: hi }.outline_points()
            }),
            Shape::Plane { .. } => vec![],
        }
    }
}

/// Whitted's material terms (THEORY §5.2; the paper's (4-1)): `I = Ia + Id + Is + Ir + It`.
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
    /// The loaded texture (filled in by [`super::Scene::load_assets`]).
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
