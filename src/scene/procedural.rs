//! Procedural meshes made by the project itself, so that a scene can be as expensive to shade as
//! production geometry without any download: a displaced icosphere (a rock), whose triangle
//! count is set by its subdivision level, `20 · 4^s` triangles (80 at s = 1, 1.3 million at 8).
//!
//! The relief is a fixed sum of sinusoids over the unit sphere, `h(u) = Σ aₖ sin(fₖ dₖ·u + φₖ) /
//! Σ aₖ` (so `|h| ≤ 1`), octaves `fₖ = 2 … 2⁷` with amplitudes `∝ 1/fₖ` along golden-spiral
//! directions `dₖ`: deterministic, seamless, and with detail down to the finest level's facets.

use super::mesh::Mesh;
use std::collections::HashMap;

type V = [f64; 3];

/// Largest subdivision level: `20 · 4⁸` = 1 310 720 triangles (218 MB measured at its peak while
/// built).
pub const MAX_SUBDIVISIONS: u32 = 8;

/// Memory a displaced sphere needs per triangle while it is built (vertices, faces, the
/// subdivision's edge map and the BVH), a bound on the measured peaks: a render of one sphere
/// at 8 × 6 px peaked 166–177 bytes a triangle above the baseline at s = 6, 7 and 8.
pub const BUILD_BYTES_PER_TRIANGLE: f64 = 200.0;

/// Triangles of an icosphere subdivided `s` times.
pub fn triangle_count(s: u32) -> usize {
    20 * 4usize.pow(s)
}

/// The displaced icosphere: centre `c`, radius `r`, relief `relief` (the largest radial
/// displacement as a fraction of `r`, in `[0, 1)`), subdivided `s` times.
pub fn displaced_sphere(c: V, r: f64, relief: f64, s: u32) -> Mesh {
    let (mut vertices, mut faces) = icosahedron();
    for _ in 0..s.min(MAX_SUBDIVISIONS) {
        faces = subdivide(&mut vertices, &faces);
    }
    let placed: Vec<V> = vertices
        .iter()
        .map(|u| {
            let k = r * (1.0 + relief * height(*u));
            [c[0] + k * u[0], c[1] + k * u[1], c[2] + k * u[2]]
        })
        .collect();
    Mesh::new(
        faces
            .iter()
            .map(|f| [placed[f[0] as usize], placed[f[1] as usize], placed[f[2] as usize]])
            .collect(),
    )
}

/// The relief at unit direction `u`, in `[-1, 1]`.
fn height(u: V) -> f64 {
    const TERMS: usize = 14;
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let (mut sum, mut weight) = (0.0, 0.0);
    for k in 0..TERMS {
        // Two terms per octave, 2 … 2⁷, along spread-out directions.
        let f = 2f64.powi(1 + (k / 2) as i32);
        let z = 1.0 - (2.0 * k as f64 + 1.0) / TERMS as f64;
        let rho = (1.0 - z * z).sqrt();
        let phi = k as f64 * golden;
        let d = [rho * phi.cos(), rho * phi.sin(), z];
        let a = 1.0 / f;
        sum += a * (f * (d[0] * u[0] + d[1] * u[1] + d[2] * u[2]) + 1.7 * k as f64).sin();
        weight += a;
    }
    sum / weight
}

/// The regular icosahedron's 12 unit vertices and 20 faces (outward winding).
fn icosahedron() -> (Vec<V>, Vec<[u32; 3]>) {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let raw = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ];
    let faces = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (raw.iter().map(|v| unit(*v)).collect(), faces)
}

/// Each face split into four at its edges' midpoints (pushed onto the unit sphere); an edge's
/// midpoint is made once and shared by both faces, so the surface stays watertight.
fn subdivide(vertices: &mut Vec<V>, faces: &[[u32; 3]]) -> Vec<[u32; 3]> {
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::with_capacity(faces.len() * 3 / 2);
    let mut mid = |a: u32, b: u32, vertices: &mut Vec<V>| {
        *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
            let (p, q) = (vertices[a as usize], vertices[b as usize]);
            vertices.push(unit([p[0] + q[0], p[1] + q[1], p[2] + q[2]]));
            (vertices.len() - 1) as u32
        })
    };
    let mut out = Vec::with_capacity(faces.len() * 4);
    for &[a, b, c] in faces {
        let (ab, bc, ca) = (mid(a, b, vertices), mid(b, c, vertices), mid(c, a, vertices));
        out.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
    }
    out
}

fn unit(v: V) -> V {
    let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_counts_follow_the_subdivision_level_and_the_relief_stays_in_its_shell() {
        for s in 0..4 {
            let m = displaced_sphere([1.0, 2.0, 3.0], 2.0, 0.2, s);
            assert_eq!(m.triangles.len(), triangle_count(s));
            for v in m.triangles.iter().flatten() {
                let d = ((v[0] - 1.0).powi(2) + (v[1] - 2.0).powi(2) + (v[2] - 3.0).powi(2)).sqrt();
                assert!((1.6 - 1e-12..=2.4 + 1e-12).contains(&d), "vertex at distance {d}");
            }
        }
    }

    #[test]
    fn a_ray_through_the_centre_hits_the_surface_within_the_relief_shell() {
        let m = displaced_sphere([0.0; 3], 1.0, 0.1, 5);
        for dir in [
            unit([1.0, 0.013, 0.007]),
            unit([0.3, -0.7, 0.2]),
            unit([-1.0, 1.0, 1.0]),
        ] {
            let o = [-5.0 * dir[0], -5.0 * dir[1], -5.0 * dir[2]];
            let (t, n) = m.intersect(o, dir, 1e-9).expect("a ray through the centre hits");
            assert!((3.9..=4.1).contains(&t), "t = {t}");
            assert!((n[0] * n[0] + n[1] * n[1] + n[2] * n[2] - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn every_face_is_wound_outward() {
        let m = displaced_sphere([0.0; 3], 1.0, 0.0, 3);
        for t in &m.triangles {
            let (e1, e2) = (
                [t[1][0] - t[0][0], t[1][1] - t[0][1], t[1][2] - t[0][2]],
                [t[2][0] - t[0][0], t[2][1] - t[0][1], t[2][2] - t[0][2]],
            );
            let n = crate::geometry::cross(e1, e2);
            assert!(n[0] * t[0][0] + n[1] * t[0][1] + n[2] * t[0][2] > 0.0);
        }
    }

    #[test]
    fn zero_relief_is_an_icosphere_on_the_sphere() {
        let m = displaced_sphere([0.0; 3], 3.0, 0.0, 2);
        for v in m.triangles.iter().flatten() {
            assert!(((v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() - 3.0).abs() < 1e-12);
        }
    }
}
