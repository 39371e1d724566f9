//! Every value of a scene checked against its domain before anything is rendered, naming the
//! field (the caller adds the file, line and column).

use super::{Limits, Object, Scene, Shape};
use crate::error::{Error, Result};
use crate::geometry::{cross, norm, sub};

/// Largest magnitude of any number in a scene: its square, and the products of two such, stay
/// finite, so intersection and shading cannot overflow into ∞ or NaN.
pub const MAX_MAGNITUDE: f64 = 1e100;

/// The first number in `v` (a scene as JSON, so keys are the file's own) whose magnitude exceeds
/// [`MAX_MAGNITUDE`], with its dotted path.
fn oversized(v: &serde_json::Value, path: &str) -> Option<(String, f64)> {
    use serde_json::Value;
    let join = |k: &str| {
        if path.is_empty() {
            k.to_string()
        } else {
            format!("{path}.{k}")
        }
    };
    match v {
        Value::Number(n) => n
            .as_f64()
            .filter(|x| x.abs() > MAX_MAGNITUDE)
            .map(|x| (path.to_string(), x)),
        Value::Array(items) => items.iter().enumerate().find_map(|(i, x)| {
            // A vector's components share its field name: `camera.position`.
            let inner = if matches!(x, Value::Number(_)) {
                path.to_string()
            } else {
                format!("{path}[{i}]")
            };
            oversized(x, &inner)
        }),
        Value::Object(map) => map.iter().find_map(|(k, x)| oversized(x, &join(k))),
        _ => None,
    }
}

/// The longest curtain travel accepted, in lengths of the exposure (see [`Scene::validate`]).
pub const MAX_TRAVEL_RATIO: f64 = 1e6;

impl Scene {
    /// Refuses any number past [`MAX_MAGNITUDE`], naming its field.
    fn validate_magnitudes(&self) -> Result<()> {
        let tree = serde_json::to_value(self).map_err(|e| Error::Unsupported(e.to_string()))?;
        match oversized(&tree, "") {
            Some((field, x)) => Err(Error::invalid(
                field,
                format!("{x:e}"),
                format!("a magnitude of at most {MAX_MAGNITUDE:e} (squares of larger values overflow)"),
            )),
            None => Ok(()),
        }
    }

    /// Checks every value's domain under the default [`Limits`], naming the field.
    pub fn validate(&self) -> Result<()> {
        self.validate_with(&Limits::default())
    }

    /// Checks every value's domain under `limits`, naming the field.
    pub(crate) fn validate_with(&self, limits: &Limits) -> Result<()> {
        self.validate_magnitudes()?;
        self.validate_camera(limits.max_resolution)?;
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
            validate_object(i, o)?;
        }
        let (w0, w1) = self.shutter.compile("shutter")?.window();
        if let Some(curtain) = &self.camera.curtain {
            // Each image point's window opens up to `travel` after the first: past about 10⁶
            // exposure lengths the window's own length is lost to rounding of its opening time
            // (1e100 had come out as a shutter that never opens).
            let most = MAX_TRAVEL_RATIO * (w1 - w0);
            if curtain.travel > most {
                return Err(Error::invalid(
                    "camera.curtain.travel",
                    curtain.travel,
                    format!(
                        "at most {MAX_TRAVEL_RATIO:e} times the shutter's length {} (a curtain crossing the frame that slowly leaves no exposure time to resolve)",
                        w1 - w0
                    ),
                ));
            }
            // In front of the film a lens spreads each point's window over the aperture; a slit
            // almost at the film's own distance spreads it without bound (its dose had come out
            // as a shutter that never opens).
            let spread = self.camera.timing(0).map_or(0.0, |t| t.spread_time());
            if spread > most {
                return Err(Error::invalid(
                    "camera.curtain.distance",
                    curtain.distance,
                    format!(
                        "a slit clearly nearer the film than the lens at {} (this close to the lens the aperture spreads each point's window over {spread:.3e} time units, past {MAX_TRAVEL_RATIO:e} shutter lengths)",
                        self.camera.image_distance().unwrap_or(f64::NAN)
                    ),
                ));
            }
        }
        if let Some(t) = self.time {
            crate::error::finite("time", t)?;
        }
        Ok(())
    }

    /// The camera: finite placement, a field of view in (0, 180), a resolution within `cap`,
    /// a sane sample count, a non-degenerate basis, a thin lens focused beyond its focal length.
    fn validate_camera(&self, cap: u32) -> Result<()> {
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
        // The memory a resolution needs is checked where the frame's motion margin is known
        // (`Renderer::first_pass`).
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
        if let Some(curtain) = &c.curtain {
            curtain.validate(c.image_distance())?;
            // In front of the film the window is spread over the aperture (a tabulated curve),
            // which has no blades to scale a defocus disc with.
            if curtain.distance > 0.0 && matches!(self.shutter, crate::psf::ShutterSpec::BetweenLens { .. }) {
                return Err(Error::invalid(
                    "camera.curtain.distance",
                    curtain.distance,
                    "0 with a between-the-lens shutter (a camera has one or the other in front of the film)",
                ));
            }
        }
        Ok(())
    }
}

/// `v`'s three components finite, naming `f[k]`.
fn finite3(f: &str, v: [f64; 3]) -> Result<()> {
    for (i, x) in v.iter().enumerate() {
        crate::error::finite(&format!("{f}[{i}]"), *x)?;
    }
    Ok(())
}

/// Largest sphere or disc radius, scene units: a hit on a sphere of radius `r` is found to
/// about `r·2⁻⁵³`, and past 10¹⁵ that is a scene unit's eighth, so nothing of unit size in it can
/// be resolved (the fuzz test found a glass sphere of radius 4·10¹⁸ around the camera shading
/// to ∞).
pub const MAX_RADIUS: f64 = 1e15;

/// A radius: positive, and at most [`MAX_RADIUS`].
fn radius_within(field: &str, r: f64) -> Result<()> {
    crate::error::positive(field, r)?;
    if r > MAX_RADIUS {
        return Err(Error::invalid(field, r, format!("at most {MAX_RADIUS:e} scene units")));
    }
    Ok(())
}

/// Object `i`: its shape's geometry, its material's coefficients, its motion and placement.
fn validate_object(i: usize, o: &Object) -> Result<()> {
    let f = |k: &str| format!("objects[{i}].{k}");
    match &o.shape {
        Shape::Sphere { centre, radius } => {
            finite3(&f("shape.centre"), *centre)?;
            radius_within(&f("shape.radius"), *radius)?;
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
            radius_within(&f("shape.radius"), *radius)?;
        }
        Shape::Mesh { scale, .. } => {
            crate::error::positive(&f("shape.scale"), scale.unwrap_or(1.0))?;
        }
        Shape::DisplacedSphere {
            centre,
            radius,
            relief,
            subdivisions,
            ..
        } => {
            finite3(&f("shape.centre"), *centre)?;
            radius_within(&f("shape.radius"), *radius)?;
            if !(0.0..1.0).contains(relief) {
                return Err(Error::invalid(f("shape.relief"), relief, "a relief in [0, 1)"));
            }
            let most = super::procedural::MAX_SUBDIVISIONS;
            if *subdivisions > most {
                return Err(Error::invalid(
                    f("shape.subdivisions"),
                    subdivisions,
                    format!("a subdivision level of at most {most} (20 · 4^{most} triangles)"),
                ));
            }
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
    Ok(())
}
