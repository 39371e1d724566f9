//! Triangle meshes from OBJ files (parsed by `tobj`) and the bounding-volume hierarchy that makes
//! a ray–mesh intersection cost `O(log n)` instead of `O(n)`.
//!
//! The BVH is written here rather than taken from a crate: the maintained BVH crates work in
//! `f32` and in their own vector types, while the tracer is `f64` end to end (sub-pixel blur
//! lengths down to 1e-6 px must keep their position), and the structure is ~100 lines: median
//! split on the longest centroid axis, leaves of at most [`LEAF`] triangles, an explicit-stack
//! nearest-hit traversal that skips boxes farther than the best hit so far.

use crate::error::{Error, Result};
use crate::geometry::{cross, norm, sub};
use std::path::Path;

type V = [f64; 3];

/// Largest number of triangles in a BVH leaf.
pub const LEAF: usize = 4;

/// The traversal's stack: more than the deepest tree of [`MAX_TRIANGLES`] needs.
const STACK: usize = 64;

/// Largest accepted mesh (triangles): well past "a few thousand", far below what would exhaust
/// memory (each triangle costs ~100 bytes with its BVH share).
pub const MAX_TRIANGLES: usize = 10_000_000;

/// A triangle mesh in its object frame, with its BVH.
#[derive(Clone)]
pub struct Mesh {
    /// Triangles (vertex positions), reordered so that every BVH leaf is a contiguous range.
    pub triangles: Vec<[V; 3]>,
    nodes: Vec<Node>,
    /// The mesh's bytes, held against the memory budget while any copy of it lives, so that
    /// the render's own predictions count the geometry.
    _held: std::sync::Arc<crate::budget::Held>,
}

impl PartialEq for Mesh {
    fn eq(&self, other: &Mesh) -> bool {
        self.triangles == other.triangles && self.nodes == other.nodes
    }
}

impl std::fmt::Debug for Mesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Mesh({} triangles, {} BVH nodes)",
            self.triangles.len(),
            self.nodes.len()
        )
    }
}

/// A BVH node: its box, and either two children (`count == 0`, children at `first` and
/// `first + 1`) or a leaf range of triangles `first..first + count`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    lo: V,
    hi: V,
    first: usize,
    count: usize,
}

fn bounds(tris: &[[V; 3]]) -> (V, V) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for t in tris {
        for v in t {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
    }
    (lo, hi)
}

fn centroid(t: &[V; 3], k: usize) -> f64 {
    t[0][k] + t[1][k] + t[2][k]
}

impl Mesh {
    /// A mesh from triangles; degenerate (zero-area) triangles are dropped, since they can never
    /// be hit and have no normal.
    pub fn new(triangles: Vec<[V; 3]>) -> Mesh {
        let mut triangles: Vec<[V; 3]> = triangles
            .into_iter()
            .filter(|t| norm(cross(sub(t[1], t[0]), sub(t[2], t[0]))) > 0.0)
            .collect();
        let mut nodes = vec![];
        if !triangles.is_empty() {
            let n = triangles.len();
            nodes.push(Node {
                lo: [0.0; 3],
                hi: [0.0; 3],
                first: 0,
                count: n,
            });
            Self::split(&mut triangles, &mut nodes, 0);
        }
        let bytes =
            triangles.capacity() * std::mem::size_of::<[V; 3]>() + nodes.capacity() * std::mem::size_of::<Node>();
        Mesh {
            triangles,
            nodes,
            _held: std::sync::Arc::new(crate::budget::hold(bytes as f64)),
        }
    }

    /// Fills node `i` (whose `first..first+count` range is set) and splits it recursively.
    fn split(tris: &mut [[V; 3]], nodes: &mut Vec<Node>, i: usize) {
        let Node { first, count, .. } = nodes[i];
        let range = &mut tris[first..first + count];
        let (lo, hi) = bounds(range);
        nodes[i].lo = lo;
        nodes[i].hi = hi;
        if count <= LEAF {
            return;
        }
        let mut clo = [f64::INFINITY; 3];
        let mut chi = [f64::NEG_INFINITY; 3];
        for t in range.iter() {
            for k in 0..3 {
                clo[k] = clo[k].min(centroid(t, k));
                chi[k] = chi[k].max(centroid(t, k));
            }
        }
        let axis = (0..3)
            .max_by(|&a, &b| (chi[a] - clo[a]).total_cmp(&(chi[b] - clo[b])))
            .unwrap_or(0);
        if chi[axis] <= clo[axis] {
            return; // all centroids coincide: no split separates them
        }
        let mid = count / 2;
        range.select_nth_unstable_by(mid, |a, b| centroid(a, axis).total_cmp(&centroid(b, axis)));
        let left = nodes.len();
        nodes.push(Node {
            lo,
            hi,
            first,
            count: mid,
        });
        nodes.push(Node {
            lo,
            hi,
            first: first + mid,
            count: count - mid,
        });
        nodes[i].first = left;
        nodes[i].count = 0;
        Self::split(tris, nodes, left);
        Self::split(tris, nodes, left + 1);
    }

    /// Reads an OBJ file (every model in it, triangulated), scaled by `scale`.
    pub(crate) fn load_obj(path: &Path, scale: f64, field: &str) -> Result<Mesh> {
        let opts = tobj::LoadOptions {
            triangulate: true,
            single_index: false,
            ..Default::default()
        };
        crate::io::regular_file(field, path, "a readable OBJ file")?;
        let (models, _) = tobj::load_obj(path, &opts)
            .map_err(|e| Error::invalid(field, path.display(), format!("a readable OBJ file ({e})")))?;
        let mut triangles = vec![];
        for m in &models {
            let p = &m.mesh.positions;
            let vertex = |i: u32| -> Result<V> {
                let i = i as usize * 3;
                if i + 2 >= p.len() {
                    return Err(Error::invalid(
                        field,
                        path.display(),
                        "face indices within the vertex list",
                    ));
                }
                Ok([0, 1, 2].map(|k| p[i + k] as f64 * scale))
            };
            for f in m.mesh.indices.chunks_exact(3) {
                let t = [vertex(f[0])?, vertex(f[1])?, vertex(f[2])?];
                if t.iter().flatten().any(|x| !x.is_finite()) {
                    return Err(Error::invalid(field, path.display(), "finite vertex coordinates"));
                }
                triangles.push(t);
                if triangles.len() > MAX_TRIANGLES {
                    return Err(Error::invalid(
                        field,
                        path.display(),
                        format!("a mesh of at most {MAX_TRIANGLES} triangles"),
                    ));
                }
            }
        }
        let mesh = Mesh::new(triangles);
        if mesh.triangles.is_empty() {
            return Err(Error::invalid(
                field,
                path.display(),
                "an OBJ file with at least one triangle",
            ));
        }
        Ok(mesh)
    }

    /// The mesh's bounding box `(lo, hi)`.
    pub fn bounds(&self) -> (V, V) {
        self.nodes.first().map_or(([0.0; 3], [0.0; 3]), |n| (n.lo, n.hi))
    }

    /// The nearest hit with `t_min < t`: `(t, unit geometric normal)`.
    pub fn intersect(&self, origin: V, dir: V, t_min: f64) -> Option<(f64, V)> {
        let inv = dir.map(|d| 1.0 / d);
        let mut best: Option<(f64, usize)> = None;
        // A fixed stack, not a `Vec` per ray: the median split halves every node, so the tree is
        // at most ⌈log₂ n⌉ + 1 deep and the stack never holds more than one node a level plus
        // one (26 for `MAX_TRIANGLES`).
        let mut stack = [0usize; STACK];
        let mut len = usize::from(!self.nodes.is_empty());
        while len > 0 {
            len -= 1;
            let n = &self.nodes[stack[len]];
            let limit = best.map_or(f64::INFINITY, |b| b.0);
            if !slab(n.lo, n.hi, origin, inv, t_min, limit) {
                continue;
            }
            if n.count == 0 {
                stack[len] = n.first;
                stack[len + 1] = n.first + 1;
                len += 2;
            } else {
                for k in n.first..n.first + n.count {
                    if let Some(t) = triangle_t(&self.triangles[k], origin, dir) {
                        if t > t_min && best.is_none_or(|b| t < b.0) {
                            best = Some((t, k));
                        }
                    }
                }
            }
        }
        best.map(|(t, k)| {
            let v = &self.triangles[k];
            let n = cross(sub(v[1], v[0]), sub(v[2], v[0]));
            (t, n.map(|x| x / norm(n)))
        })
    }
}

/// Whether the ray meets box `[lo, hi]` for some `t` in `[t_min, t_max]` (slab test; infinite
/// inverse directions handle axis-parallel rays).
fn slab(lo: V, hi: V, o: V, inv: V, t_min: f64, t_max: f64) -> bool {
    let (mut t0, mut t1) = (t_min, t_max);
    for k in 0..3 {
        let (a, b) = ((lo[k] - o[k]) * inv[k], (hi[k] - o[k]) * inv[k]);
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        // NaN (0 · ∞ for a ray in the slab's plane) must not reject: treat as unbounded.
        if a > t0 {
            t0 = a;
        }
        if b < t1 {
            t1 = b;
        }
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// Möller–Trumbore ray parameter of a triangle hit (either face).
pub fn triangle_t(v: &[V; 3], o: V, dir: V) -> Option<f64> {
    let (e1, e2) = (sub(v[1], v[0]), sub(v[2], v[0]));
    let p = cross(dir, e2);
    let det = e1[0] * p[0] + e1[1] * p[1] + e1[2] * p[2];
    if det.abs() < 1e-300 {
        return None;
    }
    let s = sub(o, v[0]);
    let u = (s[0] * p[0] + s[1] * p[1] + s[2] * p[2]) / det;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = cross(s, e1);
    let w = (dir[0] * q[0] + dir[1] * q[1] + dir[2] * q[2]) / det;
    if w < 0.0 || u + w > 1.0 {
        return None;
    }
    Some((e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) / det)
}
