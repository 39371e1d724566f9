//! Rays and their intersections with every shape of a scene file, and the two ray directions
//! Whitted shading needs (mirror reflection, Snell refraction).

use crate::geometry::{add, cross, dot, normalise, scale, sub, V3};
use crate::scene::Shape;

/// A ray `origin + t·dir`, `dir` of unit length.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Origin.
    pub origin: V3,
    /// Unit direction.
    pub dir: V3,
}

/// A ray–surface intersection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter.
    pub t: f64,
    /// Outward unit normal at the hit.
    pub normal: V3,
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
            let t = crate::scene::mesh::triangle_t(vertices, ray.origin, ray.dir)?;
            let n = normalise(cross(sub(vertices[1], vertices[0]), sub(vertices[2], vertices[0])));
            (t > T_MIN).then_some(Hit { t, normal: n })
        }
        // A mesh not loaded (a scene built in code without `Scene::load_assets`) has no surface.
        Shape::Mesh { .. } | Shape::DisplacedSphere { .. } => shape
            .mesh()?
            .intersect(ray.origin, ray.dir, T_MIN)
            .map(|(t, normal)| Hit { t, normal }),
    }
}

/// Mirror direction of `d` about unit normal `n`.
pub fn reflect(d: V3, n: V3) -> V3 {
    sub(d, scale(n, 2.0 * dot(d, n)))
}

/// Refracted direction (Snell) of unit `d` through unit normal `n` facing against `d`, from
/// index `n1` into `n2`; `None` on total internal reflection. Written as `η·t_d − cos θₜ·n` with
/// `t_d = d + cos θᵢ·n`, the tangential part of `d`, computed directly: the textbook
/// `η d + (η cos θᵢ − cos θₜ) n` cancels catastrophically for a large `η` (at normal incidence
/// leaving an index of 10³¹ it gives the zero vector, and NaN after normalising), and
/// `η²(1 − cos²θᵢ)` loses the tangential part that decides total internal reflection.
pub fn refract(d: V3, n: V3, n1: f64, n2: f64) -> Option<V3> {
    let eta = n1 / n2;
    let cos_i = -dot(d, n);
    let tangent = add(d, scale(n, cos_i));
    let sin2_t = eta * eta * dot(tangent, tangent);
    if sin2_t > 1.0 || sin2_t.is_nan() {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    Some(normalise(sub(scale(tangent, eta), scale(n, cos_t))))
}
