//! The built-in scenes, each also a file under `scenes/`, and loading a scene by file or name.

use super::{Limits, Scene};
use crate::error::{Error, Result};
use std::path::Path;

/// Built-in scenes: `(name, description, TOML)`; each is also a file under `scenes/`.
pub const BUILTIN: &[(&str, &str, &str)] = &[
    (
        "fig7",
        "paper figure 7: a magnet and ten metallic balls accelerating toward it",
        include_str!("../../scenes/fig7.toml"),
    ),
    (
        "fig8",
        "paper figure 8: a textured cube and three transparent spheres, moving, in a mirror",
        include_str!("../../scenes/fig8.toml"),
    ),
    (
        "heavy",
        "production-like shading: a 327 680-triangle rock, 32 lights, a die, still glass and mirror, depth 4",
        include_str!("../../scenes/heavy.toml"),
    ),
    (
        "heavy-pan",
        "the heavy scene with the camera panning (everything in the frame moves)",
        include_str!("../../scenes/heavy-pan.toml"),
    ),
    (
        "disc",
        "a flat uniformly lit disc moving uniformly over black (closed-form blur)",
        include_str!("../../scenes/disc.toml"),
    ),
    (
        "crossing",
        "two balls whose depth order changes during the exposure",
        include_str!("../../scenes/crossing.toml"),
    ),
    (
        "whitted",
        "Whitted's still life: mirror and glass balls over a checkerboard",
        include_str!("../../scenes/whitted.toml"),
    ),
    (
        "moving",
        "a ball flying over a checkerboard and a spinning box",
        include_str!("../../scenes/moving.toml"),
    ),
    (
        "rolling",
        "a rolling shutter: a pole and a ball sweeping right lean in the picture (skew)",
        include_str!("../../scenes/rolling.toml"),
    ),
    (
        "edge-uniform",
        "measurement target: a slanted edge in uniform motion (box shutter)",
        include_str!("../../scenes/edge-uniform.toml"),
    ),
    (
        "edge-accel",
        "measurement target: a slanted edge accelerating from rest",
        include_str!("../../scenes/edge-accel.toml"),
    ),
    (
        "edge-harmonic",
        "measurement target: a slanted edge vibrating over two periods",
        include_str!("../../scenes/edge-harmonic.toml"),
    ),
    (
        "edge-trapezoid",
        "measurement target: a slanted edge in uniform motion, trapezoidal shutter",
        include_str!("../../scenes/edge-trapezoid.toml"),
    ),
    (
        "edge-table",
        "measurement target: a slanted edge in uniform motion, tabulated shutter",
        include_str!("../../scenes/edge-table.toml"),
    ),
    (
        "edge-multi",
        "measurement target: a slanted edge in uniform motion, multiple exposure",
        include_str!("../../scenes/edge-multi.toml"),
    ),
    (
        "edge-defocus",
        "measurement target: a still slanted edge through a thin lens (defocus)",
        include_str!("../../scenes/edge-defocus.toml"),
    ),
    (
        "edge-slit-along",
        "measurement target: uniform motion through a slit travelling with it (stretch)",
        include_str!("../../scenes/edge-slit-along.toml"),
    ),
    (
        "edge-slit-against",
        "measurement target: uniform motion through a slit travelling against it",
        include_str!("../../scenes/edge-slit-against.toml"),
    ),
    (
        "edge-rolling",
        "measurement target: uniform motion under a rolling shutter's rows (skew)",
        include_str!("../../scenes/edge-rolling.toml"),
    ),
    (
        "edge-slit-defocus",
        "measurement target: a still defocused edge through a slit in front of the film",
        include_str!("../../scenes/edge-slit-defocus.toml"),
    ),
    (
        "edge-slit-narrow",
        "measurement target: a short exposure through a narrow slit travelling with the motion",
        include_str!("../../scenes/edge-slit-narrow.toml"),
    ),
    (
        "edge-slit-far",
        "measurement target: a still defocused edge through a slit far in front of the film",
        include_str!("../../scenes/edge-slit-far.toml"),
    ),
];

impl Scene {
    /// The built-in scene `name` (one of [`BUILTIN`]: `fig7`, `fig8`, `disc`, `edge-uniform`, …).
    pub fn builtin(name: &str) -> Result<Scene> {
        let Some((name, _, src)) = BUILTIN.iter().find(|b| b.0 == name) else {
            let names: Vec<&str> = BUILTIN.iter().map(|b| b.0).collect();
            return Err(Error::invalid(
                "scene",
                name,
                format!("a built-in scene: {}", names.join(", ")),
            ));
        };
        Scene::parse(src, Path::new(&format!("<built-in {name}>")))
    }

    /// A scene file, or a built-in scene's name when no such file is there.
    pub fn load_or_builtin(spec: &Path) -> Result<Scene> {
        Scene::load_or_builtin_with(spec, &Limits::default())
    }

    /// [`Scene::load_or_builtin`] under `limits`.
    pub fn load_or_builtin_with(spec: &Path, limits: &Limits) -> Result<Scene> {
        // A folder of that name (`blurlab render fig8 --out fig8` makes one) does not hide the
        // built-in scene: only a file does.
        if !spec.is_file() {
            if let Some((name, _, src)) = BUILTIN.iter().find(|b| Path::new(b.0) == spec) {
                return Scene::parse_with(src, Path::new(&format!("<built-in {name}>")), limits);
            }
        }
        // A name that is neither a file nor a built-in scene: the built-in names are the fix
        // for a typo (`fig9`), so the error lists them.
        if !spec.exists() && spec.extension().is_none() && spec.components().count() == 1 {
            let names: Vec<&str> = BUILTIN.iter().map(|b| b.0).collect();
            return Err(Error::invalid(
                "scene",
                spec.display(),
                format!(
                    "a scene file or a built-in scene's name ({}; `blurlab scenes` lists them)",
                    names.join(", ")
                ),
            ));
        }
        Scene::load_with(spec, limits)
    }
}
