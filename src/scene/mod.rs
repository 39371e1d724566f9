//! Scene files (TOML, serde) for the stage-1 renderer: camera, lights, objects and Whitted
//! materials. Unknown fields are rejected; invalid values are refused before any rendering, with
//! the file, line, column and field named.
//!
//! Objects and the camera may move over the exposure (rigid motion in world space: translation
//! paths and rotation about an axis). Assets (OBJ meshes, image textures) are loaded while the
//! scene is parsed, relative to the scene file's folder, so a missing file is refused before any
//! rendering.

pub mod builtin;
pub mod camera;
pub mod curtain;
mod locate;
pub mod mesh;
pub mod motion;
pub mod object;
pub mod procedural;
pub mod texture;
mod validate;

pub use builtin::BUILTIN;
pub use camera::{Camera, Lens};
pub use curtain::{Curtain, Timing, Travel};
pub use motion::Motion;
pub use object::{Checker, Light, Material, Object, Shape, Transform};

use crate::error::{Error, Result};
use locate::{at, line_col};
use mesh::Mesh;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;
use texture::Texture;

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
    pub shutter: crate::psf::shutter::ShutterSpec,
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

impl Scene {
    /// The compiled shutter (validated by [`Scene::validate`]).
    pub fn exposure(&self) -> Result<crate::psf::shutter::Shutter> {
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
        // serde_path_to_error tracks the field being read, so a type error names it
        // (`camera.width`) as well as its line and column.
        let mut scene: Scene = serde_path_to_error::deserialize(toml::Deserializer::new(src)).map_err(|e| {
            let field = e.path().to_string();
            let inner = e.into_inner();
            let (l, c) = inner.span().map(|s| line_col(src, s.start)).unwrap_or((0, 0));
            Error::Syntax {
                at: format!("{}:{l}:{c}", path.display()),
                field: if field == "." { String::new() } else { field },
                message: inner.message().trim().replace('\n', "; "),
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
        crate::io::regular_file("scene", path, "a readable TOML file")?;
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
            if let Shape::DisplacedSphere {
                centre,
                radius,
                relief,
                subdivisions,
                mesh,
            } = &mut o.shape
            {
                let bytes = procedural::triangle_count((*subdivisions).min(procedural::MAX_SUBDIVISIONS)) as f64
                    * procedural::BUILD_BYTES_PER_TRIANGLE;
                // Meshes built before this one are held against the budget (`Mesh::new`).
                crate::budget::check(&format!("objects[{i}].shape.subdivisions"), *subdivisions, bytes)?;
                *mesh = Some(Arc::new(procedural::displaced_sphere(
                    *centre,
                    *radius,
                    *relief,
                    *subdivisions,
                )));
            }
            if let Some(name) = &o.material.texture {
                let field = format!("objects[{i}].material.texture");
                o.material.loaded = Some(Arc::new(Texture::load(name, base, &field)?));
            }
        }
        Ok(())
    }
}
