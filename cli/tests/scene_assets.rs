//! Issue 4's remaining renderer features: OBJ meshes and their BVH, image and procedural
//! textures, fixed transforms, the thin lens, camera motion, the resolution cap, and the `disc`
//! scene's reference against its closed form.

mod common;

use blurlab::metrics::max_abs_diff;
use blurlab::render::{Ray, Renderer};
use blurlab::scene::{Limits, Scene};
use common::Rng;
use std::path::{Path, PathBuf};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("blurlab-assets-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The least distance between the ray `o + s d` (s ≥ 0, |d| = 1) and the segment `[a, b]`
/// (alternating exact projections: the problem is convex, so it converges).
fn ray_segment_distance(o: [f64; 3], d: [f64; 3], a: [f64; 3], b: [f64; 3]) -> f64 {
    let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
    let dot = |p: [f64; 3], q: [f64; 3]| p[0] * q[0] + p[1] * q[1] + p[2] * q[2];
    let at = |p: [f64; 3], v: [f64; 3], t: f64| [p[0] + t * v[0], p[1] + t * v[1], p[2] + t * v[2]];
    let e = sub(b, a);
    let (mut s, mut t) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        s = dot(sub(at(a, e, t), o), d).max(0.0);
        t = (dot(sub(at(o, d, s), a), e) / dot(e, e)).clamp(0.0, 1.0);
    }
    let gap = sub(at(o, d, s), at(a, e, t));
    dot(gap, gap).sqrt()
}

/// Checks that images `a` and `b` of scene `s` (one sample per pixel) agree to 1e-9 except at
/// pixels whose ray passes within ε of one of `edges`: two intersection routines that agree in
/// exact arithmetic can disagree only where a ray meets a surface's boundary to within their
/// rounding, a few ulps of the hit distance (≈ 8 units here, ulp 1.8e-15); ε = 1e-12 leaves
/// 500×. Returns how many pixels differ.
fn differences_only_at_edges(
    s: &Scene,
    a: &ndarray::Array2<f64>,
    b: &ndarray::Array2<f64>,
    edges: &[([f64; 3], [f64; 3])],
) -> usize {
    assert_eq!(s.camera.samples, 1, "one ray per pixel");
    let r = Renderer::new(s);
    let frame = r.camera().frame(r.camera().instant());
    let mut count = 0;
    for ((j, i), x) in a.indexed_iter() {
        if (x - b[[j, i]]).abs() <= 1e-9 {
            continue;
        }
        count += 1;
        let ray = r.camera().ray_from(&frame, i as f64 + 0.5, j as f64 + 0.5, None);
        let nearest = edges
            .iter()
            .map(|(p, q)| ray_segment_distance(ray.origin, ray.dir, *p, *q))
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= 1e-12,
            "pixel ({i}, {j}) differs ({x} vs {}) with no edge within 1e-12 (nearest {nearest:e})",
            b[[j, i]]
        );
    }
    count
}

/// The 12 edges of the axis-aligned box `[min, max]`.
fn box_edges(min: [f64; 3], max: [f64; 3]) -> Vec<([f64; 3], [f64; 3])> {
    let corner = |k: usize| [0, 1, 2].map(|a| if k >> a & 1 == 1 { max[a] } else { min[a] });
    let mut out = vec![];
    for k in 0..8usize {
        for a in 0..3 {
            if k >> a & 1 == 0 {
                out.push((corner(k), corner(k | 1 << a)));
            }
        }
    }
    out
}

#[test]
fn bvh_finds_the_same_nearest_hit_as_brute_force() {
    use blurlab::scene::mesh::{triangle_t, Mesh};
    let mut rng = Rng(7);
    let tris: Vec<[[f64; 3]; 3]> = (0..3000)
        .map(|_| {
            let c = [0, 1, 2].map(|_| 10.0 * rng.next() - 5.0);
            [0, 1, 2].map(|_| [0, 1, 2].map(|k| c[k] + 0.6 * rng.next() - 0.3))
        })
        .collect();
    let mesh = Mesh::new(tris.clone());
    assert_eq!(mesh.triangles.len(), 3000);
    let mut hits = 0;
    for _ in 0..2000 {
        let o = [0, 1, 2].map(|_| 16.0 * rng.next() - 8.0);
        let d = [0, 1, 2].map(|_| rng.next() - 0.5);
        let n = blurlab::geometry::norm(d);
        let d = d.map(|x| x / n);
        let brute = tris
            .iter()
            .filter_map(|t| triangle_t(t, o, d))
            .filter(|t| *t > 1e-9)
            .fold(f64::INFINITY, f64::min);
        match mesh.intersect(o, d, 1e-9) {
            Some((t, normal)) => {
                hits += 1;
                assert_eq!(t, brute);
                assert!((blurlab::geometry::norm(normal) - 1.0).abs() < 1e-12);
            }
            None => assert!(brute.is_infinite()),
        }
    }
    assert!(hits > 200, "the test rays hit something ({hits})");
    // Axis-parallel rays (infinite inverse components) still find their triangle.
    let flat = Mesh::new(vec![[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]; 8]);
    assert_eq!(
        flat.intersect([0.2, 0.2, 5.0], [0.0, 0.0, -1.0], 1e-9).map(|h| h.0),
        Some(5.0)
    );
}

const CUBE_OBJ: &str = "v -1 0 -1\nv 1 0 -1\nv 1 2 -1\nv -1 2 -1\nv -1 0 1\nv 1 0 1\nv 1 2 1\nv -1 2 1\n\
f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 4 3 7 8\nf 1 4 8 5\nf 2 6 7 3\n";

fn scene_with(shape: &str, material: &str) -> String {
    format!(
        r#"
[camera]
position = [3.0, 4.0, 6.0]
look-at = [0.0, 1.0, 0.0]
fov = 40
width = 48
height = 36

[[lights]]
position = [4.0, 6.0, 5.0]
colour = [1.0, 1.0, 1.0]

[[objects]]
shape = {shape}
material = {material}
"#
    )
}

const PLAIN: &str = "{ colour = [0.8, 0.6, 0.4], ambient = 0.2, diffuse = 0.8, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0 }";

#[test]
fn an_obj_cube_renders_as_the_box_it_describes() {
    let dir = temp_dir("obj");
    std::fs::write(dir.join("cube.obj"), CUBE_OBJ).unwrap();
    let mesh_scene = dir.join("mesh.toml");
    std::fs::write(
        &mesh_scene,
        scene_with(r#"{ kind = "mesh", file = "cube.obj" }"#, PLAIN),
    )
    .unwrap();
    let m = Scene::load(&mesh_scene).unwrap();
    let b = Scene::parse(
        &scene_with(
            r#"{ kind = "box", min = [-1.0, 0.0, -1.0], max = [1.0, 2.0, 1.0] }"#,
            PLAIN,
        ),
        Path::new("box.toml"),
    )
    .unwrap();
    let (im, ib) = (Renderer::new(&m).render(), Renderer::new(&b).render());
    // Same surfaces, same flat normals: pixels agree except where a ray grazes an edge of a
    // triangle (the cube's edges and its faces' diagonals; every pair of a face's corners).
    let vertices: Vec<[f64; 3]> = CUBE_OBJ
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let v: Vec<f64> = l.split_whitespace().map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect();
    let mut edges = vec![];
    for face in CUBE_OBJ.lines().filter_map(|l| l.strip_prefix("f ")) {
        let idx: Vec<usize> = face
            .split_whitespace()
            .map(|x| x.parse::<usize>().unwrap() - 1)
            .collect();
        for (k, &p) in idx.iter().enumerate() {
            for &q in &idx[k + 1..] {
                edges.push((vertices[p], vertices[q]));
            }
        }
    }
    let differ = differences_only_at_edges(&m, &im[0], &ib[0], &edges);
    eprintln!(
        "OBJ cube against the box: {differ} of {} pixels differ, each at an edge",
        im[0].len()
    );
    assert!(im[0].iter().any(|v| *v > 0.3), "the cube is lit");
    // Its reference point is the bounding box's centre.
    assert_eq!(m.objects[0].shape.reference_point(), Some([0.0, 1.0, 0.0]));
}

#[test]
fn missing_or_bad_assets_are_refused_naming_the_field() {
    let dir = temp_dir("missing");
    let cases = [
        (
            scene_with(r#"{ kind = "mesh", file = "nowhere.obj" }"#, PLAIN),
            "objects[0].shape.file",
        ),
        (
            scene_with(
                r#"{ kind = "sphere", centre = [0.0, 1.0, 0.0], radius = 1.0 }"#,
                &PLAIN.replace("ior = 1.0", r#"ior = 1.0, texture = "no-such.png""#),
            ),
            "objects[0].material.texture",
        ),
        (
            scene_with(
                r#"{ kind = "plane", point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }"#,
                &PLAIN.replace("ior = 1.0", r#"ior = 1.0, texture = "builtin:dice""#),
            ),
            "only on a sphere or a box",
        ),
        (
            scene_with(r#"{ kind = "mesh", file = "cube.obj", scale = -2.0 }"#, PLAIN),
            "objects[0].shape.scale",
        ),
        (
            scene_with(r#"{ kind = "sphere", centre = [0.0, 1.0, 0.0], radius = 1.0 }"#, PLAIN).replace(
                "fov = 40",
                "fov = 40\nlens = { focal-length = 0.05, f-number = 2.0, focus-distance = 0.01 }",
            ),
            "camera.lens.focus-distance",
        ),
        (
            scene_with(r#"{ kind = "sphere", centre = [0.0, 1.0, 0.0], radius = 1.0 }"#, PLAIN)
                .replace("width = 48", "width = 20000"),
            "camera.width",
        ),
    ];
    std::fs::write(dir.join("cube.obj"), CUBE_OBJ).unwrap();
    std::fs::write(dir.join("junk.obj"), "this is not an obj file\n").unwrap();
    for (src, needle) in &cases {
        let path = dir.join("s.toml");
        std::fs::write(&path, src).unwrap();
        let err = Scene::load(&path).unwrap_err().to_string();
        assert!(err.contains(needle) && err.contains("s.toml:"), "{needle}: {err}");
        // The CLI refuses it with exit status 2 and writes nothing.
        let out = dir.join("never.png");
        let o = common::blurlab_command()
            .args(["render", path.to_str().unwrap(), "--out", out.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{needle}");
        assert!(String::from_utf8_lossy(&o.stderr).contains(needle));
        assert!(!out.exists());
    }
    // An OBJ file without triangles is refused too.
    let src = scene_with(r#"{ kind = "mesh", file = "junk.obj" }"#, PLAIN);
    let err = Scene::parse(&src, &dir.join("j.toml")).unwrap_err().to_string();
    assert!(err.contains("objects[0].shape.file"), "{err}");
    // The resolution cap is configurable.
    let small = scene_with(r#"{ kind = "sphere", centre = [0.0, 1.0, 0.0], radius = 1.0 }"#, PLAIN);
    assert!(Scene::parse_with(&small, Path::new("c.toml"), &Limits { max_resolution: 40 }).is_err());
    assert!(Scene::parse_with(&small, Path::new("c.toml"), &Limits { max_resolution: 48 }).is_ok());
}

#[test]
fn textures_map_onto_box_faces_and_spheres() {
    use blurlab::scene::texture::{box_uv, sphere_uv, Texture, Uv};
    // Box faces: the face index follows the outward axis; (u, v) span the face.
    let (lo, hi) = ([-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]);
    assert_eq!(box_uv([1.0, 0.0, 0.0], lo, hi).face, 1);
    assert_eq!(box_uv([0.0, -1.0, 0.0], lo, hi).face, 2);
    let front = box_uv([-1.0, 1.0, 1.0], lo, hi); // +z face, top-left seen from outside
    assert_eq!((front.face, front.u, front.v), (5, 0.0, 0.0));
    let front = box_uv([1.0, -1.0, 1.0], lo, hi);
    assert_eq!((front.u, front.v), (1.0, 1.0));
    // Sphere: the poles are v = 0 and 1, the equator v = 1/2.
    assert_eq!(sphere_uv([0.0, 2.0, 0.0], [0.0, 1.0, 0.0]).v, 0.0);
    assert_eq!(sphere_uv([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]).v, 1.0);
    assert!((sphere_uv([1.0, 1.0, 0.0], [0.0, 1.0, 0.0]).v - 0.5).abs() < 1e-15);
    // The die: faces differ.
    let d = Texture::Dice;
    let c: Vec<[f64; 3]> = (0..6)
        .map(|f| {
            d.colour(Uv {
                face: f,
                u: 0.35,
                v: 0.1,
            })
        })
        .collect();
    assert!((0..6).all(|i| (0..i).all(|j| c[i] != c[j])));
    // An image texture: a 2 × 2 PNG seen head-on on a box's +z face, ambient-only, shows its
    // four texels (sRGB-decoded) in the four quadrants.
    let dir = temp_dir("tex");
    let mut img = image::RgbImage::new(2, 2);
    img.put_pixel(0, 0, image::Rgb([255, 0, 0]));
    img.put_pixel(1, 0, image::Rgb([0, 255, 0]));
    img.put_pixel(0, 1, image::Rgb([0, 0, 255]));
    img.put_pixel(1, 1, image::Rgb([255, 255, 255]));
    img.save(dir.join("quad.png")).unwrap();
    let src = r#"
[camera]
position = [0.0, 0.0, 10.0]
look-at = [0.0, 0.0, 0.0]
fov = 10
width = 40
height = 40

[[objects]]
shape = { kind = "box", min = [-2.0, -2.0, -1.0], max = [2.0, 2.0, 1.0] }
material = { colour = [1.0, 1.0, 1.0], ambient = 1.0, diffuse = 0.0, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0, texture = "quad.png" }
"#;
    std::fs::write(dir.join("t.toml"), src).unwrap();
    let s = Scene::load(&dir.join("t.toml")).unwrap();
    let im = Renderer::new(&s).render();
    let px = |x: usize, y: usize| [im[0][[y, x]], im[1][[y, x]], im[2][[y, x]]];
    assert_eq!(px(10, 10), [1.0, 0.0, 0.0]);
    assert_eq!(px(30, 10), [0.0, 1.0, 0.0]);
    assert_eq!(px(10, 30), [0.0, 0.0, 1.0]);
    assert_eq!(px(30, 30), [1.0, 1.0, 1.0]);
}

#[test]
fn a_transform_places_the_box() {
    let src = |shape: &str, transform: &str| {
        format!(
            "{}{transform}\n",
            scene_with(shape, PLAIN).replace("position = [3.0, 4.0, 6.0]", "position = [0.5, 5.0, 7.0]")
        )
    };
    let rotated = Scene::parse(
        &src(
            r#"{ kind = "box", min = [-1.0, 0.0, -2.0], max = [1.0, 1.0, 2.0] }"#,
            "transform = { axis = [0.0, 1.0, 0.0], degrees = 90.0, translate = [0.0, 0.5, 0.0] }",
        ),
        Path::new("r.toml"),
    )
    .unwrap();
    let plain = Scene::parse(
        &src(
            r#"{ kind = "box", min = [-2.0, 0.5, -1.0], max = [2.0, 1.5, 1.0] }"#,
            "",
        ),
        Path::new("p.toml"),
    )
    .unwrap();
    let (a, b) = (Renderer::new(&rotated).render(), Renderer::new(&plain).render());
    // cos 90° is 6e-17 in floating point: only pixels whose ray meets an edge of the box to
    // within rounding may differ.
    let differ = differences_only_at_edges(&plain, &a[1], &b[1], &box_edges([-2.0, 0.5, -1.0], [2.0, 1.5, 1.0]));
    eprintln!(
        "rotated box against the plain one: {differ} of {} pixels differ, each at an edge",
        a[1].len()
    );
    assert!(a[1].iter().any(|v| *v > 0.2));
}

#[test]
fn thin_lens_rays_spread_over_the_circle_of_confusion() {
    let src = scene_with(r#"{ kind = "sphere", centre = [0.0, 1.0, 0.0], radius = 1.0 }"#, PLAIN).replace(
        "fov = 40",
        "fov = 40\nlens = { focal-length = 0.5, f-number = 2.8, focus-distance = 5.0 }",
    );
    let s = Scene::parse(&src, Path::new("l.toml")).unwrap();
    let r = Renderer::new(&s);
    let lens = s.camera.lens.unwrap();
    let f = r.camera().frame(0.0);
    // A ray from the aperture's rim through pixel (x, y) meets the plane at depth z at a point
    // whose pinhole image lies the circle-of-confusion radius away from (x, y) (THEORY §4.2).
    for (x, y, z) in [
        (24.0, 18.0, 2.0),
        (5.5, 30.25, 9.0),
        (40.0, 3.0, 5.0),
        (12.0, 12.0, 40.0),
    ] {
        for (a, b) in [(1.0 - 1e-15, 0.5), (0.5, 0.0), (0.0, 0.0)] {
            let ray: Ray = r.camera().ray_from(&f, x, y, Some([a, b]));
            let s_along = (z - blurlab::geometry::dot(blurlab::geometry::sub(ray.origin, f.origin), f.forward))
                / blurlab::geometry::dot(ray.dir, f.forward);
            let p = [0, 1, 2].map(|k| ray.origin[k] + s_along * ray.dir[k]);
            let q = r.camera().project_from(&f, p).unwrap();
            let dist = (q[0] - x).hypot(q[1] - y);
            let want = lens.coc_radius_px(z, s.camera.fov, s.camera.height);
            assert!(
                (dist - want).abs() < 1e-9 * (1.0 + want),
                "({x}, {y}) z = {z}: {dist} vs {want}"
            );
        }
    }
    // The lens centre gives the pinhole ray.
    let c = r.camera().ray_from(&f, 7.0, 9.0, Some([0.5, 0.5]));
    let p = r.camera().camera_ray(7.0, 9.0);
    assert!((0..3).all(|k| (c.dir[k] - p.dir[k]).abs() < 1e-15 && c.origin[k] == p.origin[k]));
}

#[test]
fn camera_motion_is_the_opposite_of_object_motion() {
    // Ambient-only shading does not depend on where lights are, so moving the camera by +v
    // and moving the object by −v give the same exposure, sample for sample.
    let base = |camera_motion: &str, object_motion: &str| {
        format!(
            r#"
[camera]
position = [0.0, 0.0, 10.0]
look-at = [0.0, 0.0, 0.0]
fov = 30
width = 32
height = 24
{camera_motion}

[[objects]]
shape = {{ kind = "sphere", centre = [0.0, 0.0, 0.0], radius = 1.0 }}
material = {{ colour = [1.0, 0.5, 0.2], ambient = 1.0, diffuse = 0.0, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0 }}
{object_motion}
"#
        )
    };
    let cam = Scene::parse(
        &base(r#"motion = { kind = "linear", velocity = [1.5, 0.5, 0.0] }"#, ""),
        Path::new("c.toml"),
    )
    .unwrap();
    let obj = Scene::parse(
        &base("", r#"motion = { kind = "linear", velocity = [-1.5, -0.5, 0.0] }"#),
        Path::new("o.toml"),
    )
    .unwrap();
    let a = Renderer::new(&cam).render_reference(8, 3).unwrap();
    let b = Renderer::new(&obj).render_reference(8, 3).unwrap();
    let gap = max_abs_diff(a[0].iter(), b[0].iter());
    assert!(gap < 1e-12, "{gap}");
    assert!(
        a[0] != Renderer::new(&cam).render()[0],
        "the camera's motion blurs the image"
    );
    // The image path of a still object seen by a moving camera moves the other way.
    let path = Renderer::new(&cam).camera().image_path(0, 4).unwrap().unwrap().0;
    assert!(path[4][1] < path[0][1]);
}

#[test]
fn every_builtin_scene_emits_the_sample_types_it_should() {
    use blurlab::render::SampleKind::*;
    let expect: &[(&str, &[blurlab::render::SampleKind])] = &[
        ("fig7", &[Opaque, Reflected, Hidden, Shadow]),
        ("fig8", &[Opaque, Reflected, Transmitted, Hidden, Shadow]),
        ("disc", &[Opaque, Hidden]),
        ("crossing", &[Opaque, Hidden]),
        ("whitted", &[Opaque, Reflected, Transmitted, Shadow]),
        ("moving", &[Opaque, Hidden, Shadow]),
    ];
    for (name, kinds) in expect {
        let mut s = Scene::load_or_builtin(Path::new(name)).unwrap();
        s.camera.width = 64;
        s.camera.height = 48;
        s.camera.samples = 1;
        let samples = Renderer::new(&s).samples().unwrap();
        for k in *kinds {
            assert!(samples.iter().any(|p| p.kind == *k), "{name} has {k:?} samples");
        }
        if *name == "whitted" {
            assert!(samples.iter().all(|p| p.kind != Hidden), "nothing moves in whitted");
        }
        hidden_samples_are_the_stationary_scene(name, &s, &samples);
        shadow_samples_are_the_light_their_caster_removes(name, &s, &samples);
    }
}

/// A primary ray that meets a moving object (weight 1: one sample per pixel) leaves a hidden
/// sample that is what the scene without its moving objects shows on that ray: the same value
/// to rounding (1e-12; the same arithmetic on the same surfaces).
fn hidden_samples_are_the_stationary_scene(name: &str, s: &Scene, samples: &[blurlab::render::Sample]) {
    let mut stationary = s.clone();
    stationary.objects.retain(|o| o.motion.is_none());
    let still = Renderer::new(&stationary).render();
    let mut checked = 0;
    for h in samples
        .iter()
        .filter(|p| p.kind == blurlab::render::SampleKind::Hidden && p.direct && p.weight == 1.0)
    {
        for (k, band) in still.iter().enumerate() {
            let want = band[[h.y as usize, h.x as usize]];
            assert!(
                (h.rgb[k] - want).abs() <= 1e-12,
                "{name}: hidden sample at ({}, {}) band {k}: {} vs the stationary scene's {want}",
                h.x,
                h.y,
                h.rgb[k]
            );
        }
        checked += 1;
    }
    let has_movers = s.objects.iter().any(|o| o.motion.is_some());
    assert!(!has_movers || checked > 0, "{name}: no direct hidden sample checked");
}

/// A shadow sample is the light its caster takes away from the surface a primary ray sees. In
/// a scene of only that surface and the caster, the caster is the only thing that can block a
/// shadow ray, so the surface's local shading (its opaque sample) without the caster exceeds
/// the one with it by exactly the shadow samples the caster leaves there (to rounding, 1e-12).
/// The full scene's shadow sample names the first blocking object in scene order, and that
/// object blocks the same ray in the pair.
fn shadow_samples_are_the_light_their_caster_removes(name: &str, s: &Scene, samples: &[blurlab::render::Sample]) {
    use blurlab::render::SampleKind::{Opaque, Shadow};
    use std::collections::BTreeMap;
    let primary = |all: &[blurlab::render::Sample], x: u32, y: u32, kind| {
        all.iter()
            .filter(|p| p.x == x && p.y == y && p.kind == kind && p.weight == 1.0)
            .copied()
            .collect::<Vec<_>>()
    };
    // Group the primary surfaces' shadows by (receiver, caster): one pair of renders each.
    let mut pairs: BTreeMap<(usize, usize), Vec<(u32, u32)>> = BTreeMap::new();
    for sh in samples.iter().filter(|p| p.kind == Shadow && p.weight == 1.0) {
        if let ([o], Some(caster)) = (primary(samples, sh.x, sh.y, Opaque).as_slice(), sh.object) {
            if let Some(receiver) = o.object {
                pairs.entry((receiver, caster)).or_default().push((sh.x, sh.y));
            }
        }
    }
    let has_shadows = samples.iter().any(|p| p.kind == Shadow);
    assert!(
        !has_shadows || !pairs.is_empty(),
        "{name}: no shadow on a primary surface checked"
    );
    for ((receiver, caster), pixels) in pairs {
        let only = |keep: &[usize]| {
            let mut t = s.clone();
            t.objects = keep.iter().map(|&k| s.objects[k].clone()).collect();
            Renderer::new(&t).samples().unwrap()
        };
        let (with, without) = (only(&[receiver, caster]), only(&[receiver]));
        for (x, y) in pixels {
            let (a, b) = (primary(&with, x, y, Opaque), primary(&without, x, y, Opaque));
            let lost: Vec<f64> = (0..3)
                .map(|k| primary(&with, x, y, Shadow).iter().map(|p| p.rgb[k]).sum())
                .collect();
            assert!(
                a.len() == 1 && b.len() == 1,
                "{name}: ({x}, {y}) lost its primary surface"
            );
            for (k, lost) in lost.iter().enumerate() {
                let gained = b[0].rgb[k] - a[0].rgb[k];
                assert!(
                    (gained - lost).abs() <= 1e-12,
                    "{name}: object {caster} on {receiver} at ({x}, {y}) band {k}: removing it adds {gained}, its shadow samples say {lost}"
                );
            }
            assert!(
                lost.iter().any(|v| *v > 0.0),
                "{name}: ({x}, {y}) the caster casts nothing in the pair"
            );
        }
    }
}
