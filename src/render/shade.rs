//! Whitted shading as one walk over a primary ray's shading tree (THEORY §5.2): local
//! ambient + diffuse + Phong terms, hard shadows, mirror reflection and refraction to a depth
//! limit. [`Renderer::trace`] sums the walk; the typed samples record it node by node, so the
//! samples of a pixel add up to its value by construction.

use super::intersect::{intersect, reflect, refract, Hit, Ray};
use super::Renderer;
use crate::geometry::{add, dot, mul, norm, normalise, scale, sub, Rigid, V3};
use crate::scene::{Material, Shape};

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
pub(super) struct Node {
    pub(super) kind: SampleKind,
    pub(super) rgb: V3,
    pub(super) depth: f64,
    pub(super) object: Option<usize>,
    pub(super) weight: f64,
    /// The layer: the first moving object on the path from the primary ray to this node.
    pub(super) layer: Option<usize>,
    /// Whether that moving object is the primary surface (seen directly).
    pub(super) direct: bool,
    /// Set on the node where the path first reaches a moving object: the ray that reached it and
    /// the recursion levels left, so the caller can trace what the stationary scene shows there.
    pub(super) entry: Option<(Ray, u32)>,
    /// The stationary planar mirror the moving object is seen in, when the path from the eye to
    /// it is exactly one reflection off that plane (its image then moves along the object's path
    /// reflected in the plane, THEORY §6.6).
    pub(super) mirror: Option<usize>,
    /// Where the node's surface was hit (`None` for the background and for shadows).
    pub(super) point: Option<V3>,
}

/// The indirections on a path before it reaches a moving object.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Via {
    /// None yet: the eye's own ray.
    Eye,
    /// Exactly one reflection, off stationary plane `i`.
    Plane(usize),
    /// Anything else (refraction, a curved mirror, two reflections).
    Other,
}

/// Where a node of the walk sits: its type, its weight, the primary surface's depth, and the
/// moving layer the path belongs to so far.
#[derive(Clone, Copy)]
pub(super) struct Branch {
    kind: SampleKind,
    weight: f64,
    root_depth: Option<f64>,
    layer: Option<usize>,
    direct: bool,
    via: Via,
}

impl Branch {
    /// A primary ray's root, of sub-pixel weight `weight`.
    pub(super) fn primary(weight: f64) -> Branch {
        Branch {
            kind: SampleKind::Opaque,
            weight,
            root_depth: None,
            layer: None,
            direct: false,
            via: Via::Eye,
        }
    }
}

impl<'a> Renderer<'a> {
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
    fn colour_at(m: &Material, shape: &Shape, p: V3) -> V3 {
        let base = match &m.checker {
            Some(ch) => {
                if checker_parity(shape, p, ch.scale) == 0 {
                    m.colour
                } else {
                    ch.colour
                }
            }
            None => m.colour,
        };
        let uv = match shape {
            Shape::Sphere { centre, .. } => Some(crate::scene::texture::sphere_uv(p, *centre)),
            Shape::Box { min, max } => Some(crate::scene::texture::box_uv(p, *min, *max)),
            _ => None,
        };
        match (&m.loaded, uv) {
            (Some(tex), Some(uv)) => mul(base, tex.colour(uv)),
            _ => base,
        }
    }

    /// Walks the shading tree of `ray` (Whitted recursion, `depth` levels left), handing every
    /// node to `visit`: the local shading of each surface reached (as `kind`, weighted by the
    /// reflectances along the tree times `weight`) and the light each shadow removes. `trace`
    /// and `samples` both use it, so the samples of a pixel add up to its value by construction.
    pub(super) fn walk<F: FnMut(Node)>(&self, ray: &Ray, depth: u32, poses: &[Rigid], b: Branch, visit: &mut F) {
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
                mirror: None,
                point: None,
            });
            return;
        };
        let entering = b.layer.is_none() && self.moving[i];
        let (layer, direct) = if entering {
            (Some(i), kind == SampleKind::Opaque)
        } else {
            (b.layer, b.direct)
        };
        let mirror = match b.via {
            Via::Plane(m) if layer.is_some() => Some(m),
            _ => None,
        };
        let m = &self.scene.objects[i].material;
        let shape = &self.scene.objects[i].shape;
        let p = add(ray.origin, scale(ray.dir, hit.t));
        let zd = root_depth.unwrap_or_else(|| self.camera.depth_of(p));
        let inside = dot(ray.dir, hit.normal) > 0.0;
        let n = if inside { scale(hit.normal, -1.0) } else { hit.normal };
        // Textures move with the object: look them up in its own frame.
        let c = Self::colour_at(m, shape, poses[i].to_local(p));
        let eps = 1e-7 * (1.0 + norm(p));
        let lifted = add(p, scale(n, eps));
        let ambient = scale(c, m.ambient);
        let local = self.direct_light(ambient, (m, c, n), lifted, ray.dir, poses, |k, term| {
            // Hard shadow: this light's diffuse and specular are removed.
            visit(Node {
                kind: SampleKind::Shadow,
                rgb: scale(term, weight),
                depth: zd,
                object: Some(k),
                weight,
                layer,
                direct,
                entry: None,
                mirror,
                point: None,
            })
        });
        visit(Node {
            kind,
            rgb: scale(local, weight),
            depth: zd,
            object: Some(i),
            weight,
            layer,
            direct,
            entry: entering.then_some((*ray, depth)),
            mirror,
            point: Some(p),
        });
        // Before a moving object is reached, each indirection is recorded: one reflection off a
        // stationary plane keeps the path exact for a mirror image, anything more does not.
        let onward = |reflected: bool| match b.via {
            _ if layer.is_some() => b.via,
            Via::Eye if reflected && matches!(shape, Shape::Plane { .. }) => Via::Plane(i),
            _ => Via::Other,
        };
        let child = |kind, w| Branch {
            kind,
            weight: w,
            root_depth: Some(zd),
            layer,
            direct,
            via: onward(kind == SampleKind::Reflected),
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

    /// `ambient` plus the diffuse and specular light of every unshadowed light at surface point
    /// `lifted` (material `m`, colour `c`, normal `n`, seen along `view`), added in the lights'
    /// order; each shadowed light's term goes to `shadowed` with the index of the first object
    /// casting the shadow.
    fn direct_light(
        &self,
        ambient: V3,
        (m, c, n): (&Material, V3, V3),
        lifted: V3,
        view: V3,
        poses: &[Rigid],
        mut shadowed: impl FnMut(usize, V3),
    ) -> V3 {
        let mut sum = ambient;
        for light in &self.scene.lights {
            let to = sub(light.position, lifted);
            let dist = norm(to);
            let l = scale(to, 1.0 / dist);
            let ndl = dot(n, l);
            if ndl <= 0.0 {
                continue;
            }
            let r = reflect(scale(l, -1.0), n);
            let spec = m.specular * dot(r, scale(view, -1.0)).max(0.0).powf(m.exponent);
            let term = mul(light.colour, add(scale(c, m.diffuse * ndl), [spec; 3]));
            let shadow = Ray { origin: lifted, dir: l };
            match (0..poses.len()).find(|&k| self.hit_posed(k, &poses[k], &shadow).is_some_and(|h| h.t < dist)) {
                Some(k) => shadowed(k, term),
                None => sum = add(sum, term),
            }
        }
        sum
    }

    /// Radiance along `ray` with objects in `poses` (Whitted recursion, `depth` levels left).
    pub fn trace(&self, ray: &Ray, depth: u32, poses: &[Rigid]) -> V3 {
        let mut acc = [0.0; 3];
        self.walk(ray, depth, poses, Branch::primary(1.0), &mut |node| {
            if node.kind != SampleKind::Shadow {
                acc = add(acc, node.rgb);
            }
        });
        acc
    }
}

/// The checker's parity (0 or 1) at object-frame point `p` of `shape`, in cubes of `scale`. On a
/// plane only the two coordinates along it count: a hit on the plane y = 0 has y = ±ε, and its
/// `floor` flips at random, which speckled every checkered floor. The plane's axes come from the
/// coordinate axis least aligned with its normal, so an axis-aligned plane's are two coordinate
/// axes exactly (±x and ±z for y = 0: the same squares as before, without the flips).
fn checker_parity(shape: &Shape, p: V3, scale: f64) -> i64 {
    let cell = |x: f64| (x / scale).floor() as i64;
    let k: i64 = match shape {
        Shape::Plane { normal, .. } => {
            let n = normalise(*normal);
            let least = (0..3).min_by(|&a, &b| n[a].abs().total_cmp(&n[b].abs())).unwrap_or(0);
            let mut axis = [0.0; 3];
            axis[least] = 1.0;
            let u = normalise(crate::geometry::cross(n, axis));
            let v = crate::geometry::cross(n, u);
            cell(dot(p, u)) + cell(dot(p, v))
        }
        _ => p.iter().map(|&x| cell(x)).sum(),
    };
    k.rem_euclid(2)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Either side of the plane y = 0, by rounding, the floor's squares are the same, and they
    /// still alternate along x and z.
    #[test]
    fn a_floor_checker_does_not_flip_across_its_own_plane() {
        let floor = Shape::Plane {
            point: [0.0, 0.0, 0.0],
            normal: [0.0, 1.0, 0.0],
        };
        for &(x, z) in &[(0.3, 0.7), (1.3, 0.7), (-2.6, 5.1), (7.9, -3.2)] {
            let above = checker_parity(&floor, [x, 1e-12, z], 1.0);
            let below = checker_parity(&floor, [x, -1e-12, z], 1.0);
            assert_eq!(above, below, "at ({x}, {z})");
            assert_ne!(above, checker_parity(&floor, [x + 1.0, 1e-12, z], 1.0));
            assert_ne!(above, checker_parity(&floor, [x, 1e-12, z + 1.0], 1.0));
        }
        // Off a plane, the cubes of all three coordinates.
        let ball = Shape::Sphere {
            centre: [0.0, 0.0, 0.0],
            radius: 1.0,
        };
        assert_ne!(
            checker_parity(&ball, [0.5, 0.5, 0.5], 1.0),
            checker_parity(&ball, [0.5, -0.5, 0.5], 1.0)
        );
    }
}
