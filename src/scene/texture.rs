//! Surface textures: an image file (PNG in sRGB, or linear OpenEXR) or the built-in procedural
//! `dice` texture, mapped on spheres (latitude–longitude) and on boxes (each face the whole
//! image, or for `dice` its own face of a die). Lookups are in the object's own frame, so a
//! texture moves with its object.

use crate::error::{Error, Result};
use std::path::Path;

type V = [f64; 3];

/// Name of the built-in procedural texture: a die, faces 1–6 in distinct colours with their pips.
pub const DICE: &str = "builtin:dice";

/// A loaded texture.
#[derive(Debug, Clone, PartialEq)]
pub enum Texture {
    /// An image, linear RGB, row 0 at the top (`v = 0`).
    Image {
        /// Width, pixels.
        width: usize,
        /// Height, pixels.
        height: usize,
        /// Linear RGB, row-major.
        rgb: Vec<V>,
    },
    /// The built-in die.
    Dice,
}

/// Where on a textured surface a point lies: the face (0 for a sphere; a box's faces are
/// −x, +x, −y, +y, −z, +z = 0 … 5) and `(u, v)` in `[0, 1]²`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Uv {
    /// Face index.
    pub face: usize,
    /// Horizontal coordinate.
    pub u: f64,
    /// Vertical coordinate (0 at the top).
    pub v: f64,
}

impl Texture {
    /// Loads `name`: [`DICE`], or an image file (a relative path is taken from `base`). `field`
    /// names the scene field in errors.
    pub fn load(name: &str, base: Option<&Path>, field: &str) -> Result<Texture> {
        if name == DICE {
            return Ok(Texture::Dice);
        }
        let path = match base {
            Some(b) if Path::new(name).is_relative() => b.join(name),
            _ => Path::new(name).to_path_buf(),
        };
        if !path.is_file() {
            return Err(Error::invalid(
                field,
                path.display(),
                format!("an existing PNG or OpenEXR file, or `{DICE}`"),
            ));
        }
        let pic = crate::io::read_picture(&path).map_err(|e| match e {
            Error::Invalid { value, expected, .. } => Error::Invalid {
                field: field.to_string(),
                value,
                expected,
            },
            other => other,
        })?;
        let (h, w) = pic.bands[0].dim();
        // A texel that is not a finite non-negative light level would put NaN or ∞ in every
        // pixel that sees it.
        if let Some(((y, x), v)) = pic
            .bands
            .iter()
            .flat_map(|b| b.indexed_iter())
            .find(|(_, v)| !(v.is_finite() && **v >= 0.0 && **v <= 1e100))
        {
            return Err(Error::invalid(
                field,
                format!("{} (texel ({x}, {y}) = {v})", path.display()),
                "a texture of finite, non-negative values",
            ));
        }
        let band = |c: usize| &pic.bands[c.min(pic.bands.len() - 1)];
        let rgb = (0..h * w).map(|k| [0, 1, 2].map(|c| band(c)[(k / w, k % w)])).collect();
        Ok(Texture::Image {
            width: w,
            height: h,
            rgb,
        })
    }

    /// The colour at `uv` (nearest texel; the pixel box filter of the tracer does the
    /// antialiasing).
    pub fn colour(&self, uv: Uv) -> V {
        match self {
            Texture::Image { width, height, rgb } => {
                let i = ((uv.u * *width as f64) as usize).min(width - 1);
                let j = ((uv.v * *height as f64) as usize).min(height - 1);
                rgb[j * width + i]
            }
            Texture::Dice => dice(uv),
        }
    }
}

/// The die's face colours and pip layouts (3 × 3 grid positions, row-major).
fn dice(uv: Uv) -> V {
    const COLOURS: [V; 6] = [
        [0.85, 0.2, 0.15],
        [0.95, 0.75, 0.15],
        [0.2, 0.65, 0.25],
        [0.15, 0.45, 0.85],
        [0.6, 0.25, 0.75],
        [0.9, 0.9, 0.9],
    ];
    const PIPS: [&[usize]; 6] = [
        &[4],
        &[0, 8],
        &[0, 4, 8],
        &[0, 2, 6, 8],
        &[0, 2, 4, 6, 8],
        &[0, 2, 3, 5, 6, 8],
    ];
    let f = uv.face % 6;
    let on_pip = PIPS[f].iter().any(|&p| {
        let (cx, cy) = (0.2 + 0.3 * (p % 3) as f64, 0.2 + 0.3 * (p / 3) as f64);
        (uv.u - cx).hypot(uv.v - cy) < 0.1
    });
    let border = uv.u.min(uv.v).min(1.0 - uv.u).min(1.0 - uv.v) < 0.04;
    if on_pip || border {
        [0.05, 0.05, 0.05]
    } else {
        COLOURS[f]
    }
}

/// Latitude–longitude coordinates of point `p` on a sphere about `centre`: `u` the longitude
/// from −x through +z, `v` from the north (+y) pole.
pub fn sphere_uv(p: V, centre: V) -> Uv {
    let d = crate::geometry::sub(p, centre);
    let r = crate::geometry::norm(d).max(f64::MIN_POSITIVE);
    let u = 0.5 + d[2].atan2(-d[0]) / std::f64::consts::TAU;
    let v = (d[1] / r).clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
    Uv {
        face: 0,
        u: u.clamp(0.0, 1.0),
        v: v.clamp(0.0, 1.0),
    }
}

/// The face of box `[min, max]` nearest to point `p` (on its surface) and the face coordinates,
/// oriented so that an image reads upright on the side faces seen from outside.
pub fn box_uv(p: V, min: V, max: V) -> Uv {
    let c = [0, 1, 2].map(|k| 0.5 * (min[k] + max[k]));
    let h = [0, 1, 2].map(|k| 0.5 * (max[k] - min[k]));
    let q = [0, 1, 2].map(|k| (p[k] - c[k]) / h[k]); // in [−1, 1]³
    let axis = (0..3).max_by(|&a, &b| q[a].abs().total_cmp(&q[b].abs())).unwrap_or(0);
    let positive = q[axis] >= 0.0;
    let face = 2 * axis + positive as usize;
    let s = if positive { 1.0 } else { -1.0 };
    // (horizontal, vertical) in [−1, 1] as seen from outside the face.
    let (a, b) = match axis {
        0 => (-s * q[2], q[1]),
        1 => (q[0], -s * q[2]),
        _ => (s * q[0], q[1]),
    };
    Uv {
        face,
        u: (0.5 * (a + 1.0)).clamp(0.0, 1.0),
        v: (0.5 * (1.0 - b)).clamp(0.0, 1.0),
    }
}
