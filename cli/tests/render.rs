//! The Whitted renderer and scene files: intersections and shading against hand-computed values,
//! Snell's law and total internal reflection, determinism, and scene-file errors that name the
//! file, line, column and field.

mod common;

use blurlab::geometry::{dot, normalise};
use blurlab::render::{intersect, reflect, refract, Ray, Renderer};
use blurlab::scene::{Scene, Shape};
use std::path::Path;

fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
    Ray {
        origin: o,
        dir: normalise(d),
    }
}

#[test]
fn intersections_match_hand_computed_values() {
    let s = Shape::Sphere {
        centre: [0.0, 0.0, 5.0],
        radius: 1.0,
    };
    let h = intersect(&s, &ray([0.0; 3], [0.0, 0.0, 1.0])).unwrap();
    assert_eq!(h.t, 4.0);
    assert_eq!(h.normal, [0.0, 0.0, -1.0]);
    // From inside: the far side, normal still outward.
    let h = intersect(&s, &ray([0.0, 0.0, 5.0], [0.0, 1.0, 0.0])).unwrap();
    assert!((h.t - 1.0).abs() < 1e-15 && (h.normal[1] - 1.0).abs() < 1e-15);
    assert!(intersect(&s, &ray([0.0; 3], [0.0, 1.0, 0.0])).is_none());
    let p = Shape::Plane {
        point: [0.0, -2.0, 0.0],
        normal: [0.0, 3.0, 0.0],
    };
    let h = intersect(&p, &ray([0.0; 3], [0.0, -1.0, 1.0])).unwrap();
    assert!((h.t - 2.0 * 2f64.sqrt()).abs() < 1e-14 && h.normal == [0.0, 1.0, 0.0]);
    let b = Shape::Box {
        min: [-1.0, -1.0, 2.0],
        max: [1.0, 1.0, 4.0],
    };
    let h = intersect(&b, &ray([0.0; 3], [0.0, 0.0, 1.0])).unwrap();
    assert_eq!((h.t, h.normal), (2.0, [0.0, 0.0, -1.0]));
    let h = intersect(&b, &ray([0.0, 0.0, 3.0], [1.0, 0.0, 0.0])).unwrap();
    assert_eq!((h.t, h.normal), (1.0, [1.0, 0.0, 0.0]));
    let t = Shape::Triangle {
        vertices: [[-1.0, -1.0, 3.0], [1.0, -1.0, 3.0], [0.0, 1.0, 3.0]],
    };
    let h = intersect(&t, &ray([0.0; 3], [0.0, 0.0, 1.0])).unwrap();
    assert!((h.t - 3.0).abs() < 1e-15 && (h.normal[2].abs() - 1.0).abs() < 1e-15);
    assert!(intersect(&t, &ray([0.0; 3], [1.0, 1.0, 1.0])).is_none());
}

#[test]
fn reflection_and_refraction_obey_snell() {
    let n = [0.0, 1.0, 0.0];
    let d = normalise([1.0, -1.0, 0.0]);
    let r = reflect(d, n);
    assert!((r[0] - d[0]).abs() < 1e-15 && (r[1] + d[1]).abs() < 1e-15);
    // Air to glass at 45°: n1 sin θ1 = n2 sin θ2.
    let t = refract(d, n, 1.0, 1.5).unwrap();
    let (sin1, sin2) = (d[0], t[0]);
    assert!((1.0 * sin1 - 1.5 * sin2).abs() < 1e-15, "{sin1} {sin2}");
    assert!((dot(t, t) - 1.0).abs() < 1e-15 && t[1] < 0.0);
    // Glass to air beyond the critical angle asin(1/1.5) = 41.8°: total internal reflection.
    let steep = normalise([45f64.to_radians().tan(), -1.0, 0.0]);
    assert!(refract(steep, n, 1.5, 1.0).is_none());
    let shallow = normalise([40f64.to_radians().tan(), -1.0, 0.0]);
    assert!(refract(shallow, n, 1.5, 1.0).is_some());
    // Extreme indices (the fuzzer's 1.05e31): at normal incidence the ray goes straight on,
    // never the NaN of a cancelled zero vector; off normal by 1e-17, leaving such a medium is
    // total internal reflection (η² sin²θ = 10⁶² · 10⁻³⁴ ≫ 1), which 1 − cos²θ rounds away.
    let ior = 1.0512004479680039e31;
    let down = [0.0, -1.0, 0.0];
    for (n1, n2) in [(ior, 1.0), (1.0, ior)] {
        let t = refract(down, n, n1, n2).unwrap();
        assert_eq!(t, down, "{n1} → {n2}");
    }
    assert!(refract(normalise([1e-17, -1.0, 0.0]), n, ior, 1.0).is_none());
    // Into a huge index, any ray bends onto the normal.
    let t = refract(d, n, 1.0, ior).unwrap();
    assert!(t.iter().all(|x| x.is_finite()) && (t[1] + 1.0).abs() < 1e-15, "{t:?}");
}

const LIT_PLANE: &str = r#"
[camera]
position = [0.0, 5.0, 0.0]
look-at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov = 10
width = 9
height = 9

[[lights]]
position = [3.0, 4.0, 0.0]
colour = [1.0, 1.0, 1.0]

[[objects]]
shape = { kind = "plane", point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }
material = { colour = [0.5, 0.25, 1.0], ambient = 0.1, diffuse = 0.8, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0 }
"#;

#[test]
fn diffuse_shading_and_shadows_match_the_formula() {
    let scene = Scene::parse(LIT_PLANE, Path::new("lit.toml")).unwrap();
    let img = Renderer::new(&scene).render();
    // Centre pixel sees the origin: l = (3, 4, 0)/5, n·l = 0.8; I = C (ka + kd · 0.8). Shadow rays
    // start 1e-7 (1 + |p|) off the surface, which moves n·l by at most that over the light's
    // distance 5: |ΔI| ≤ kd · 2e-8.
    let expect = [0.5, 0.25, 1.0].map(|c: f64| c * (0.1 + 0.8 * 0.8));
    for k in 0..3 {
        assert!(
            (img[k][[4, 4]] - expect[k]).abs() <= 0.8 * 2e-8,
            "band {k}: {} vs {}",
            img[k][[4, 4]],
            expect[k]
        );
    }
    // A sphere between the light and the origin leaves only the ambient term there.
    let shadowed = LIT_PLANE.to_string()
        + "\n[[objects]]\nshape = { kind = \"sphere\", centre = [1.5, 2.0, 0.0], radius = 0.2 }\n";
    let scene = Scene::parse(&shadowed, Path::new("shadow.toml")).unwrap();
    let img = Renderer::new(&scene).render();
    assert_eq!(img[0][[4, 4]], 0.5 * 0.1);
}

#[test]
fn rendering_is_deterministic_for_any_thread_count() {
    let mut scene = Scene::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenes/whitted.toml"
    )))
    .unwrap();
    scene.camera.width = 64;
    scene.camera.height = 48;
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| Renderer::new(&scene).render());
    let four = rayon::ThreadPoolBuilder::new()
        .num_threads(4)
        .build()
        .unwrap()
        .install(|| Renderer::new(&scene).render());
    assert!(one == four);
    assert!(one.iter().all(|b| b.iter().all(|v| v.is_finite() && *v >= 0.0)));
}

#[test]
fn scene_errors_name_file_line_column_and_field() {
    let bad_radius = LIT_PLANE.to_string()
        + "\n[[objects]]\nshape = { kind = \"sphere\", centre = [0.0, 0.0, 0.0], radius = -2.0 }\n";
    let err = Scene::parse(&bad_radius, Path::new("s.toml")).unwrap_err().to_string();
    let line = bad_radius.lines().position(|l| l.contains("radius = -2.0")).unwrap() + 1;
    assert!(
        err.contains(&format!("s.toml:{line}:")) && err.contains("objects[1].shape.radius") && err.contains("-2"),
        "{err}"
    );
    let cases = [
        (LIT_PLANE.replace("width = 9", "width = 0"), "camera.width"),
        (LIT_PLANE.replace("width = 9", "width = 100000"), "camera.width"),
        (LIT_PLANE.replace("fov = 10", "fov = nan"), "camera.fov"),
        (
            LIT_PLANE.replace("fov = 10", "fov = 10\nzoom = 2"),
            "unknown field `zoom`",
        ),
        (
            LIT_PLANE.replace("normal = [0.0, 1.0, 0.0]", "normal = [0.0, 0.0, 0.0]"),
            "objects[0].shape.normal",
        ),
        (
            LIT_PLANE.replace("ambient = 0.1", "ambient = -0.1"),
            "objects[0].material.ambient",
        ),
        (LIT_PLANE.replace("kind = \"plane\"", "kind = \"torus\""), "torus"),
    ];
    for (src, needle) in cases {
        let err = Scene::parse(&src, Path::new("s.toml")).unwrap_err().to_string();
        assert!(err.contains(needle) && err.contains("s.toml:"), "{needle}: {err}");
    }
}

#[test]
fn render_command_writes_png_and_refuses_bad_scenes() {
    let dir = std::env::temp_dir().join(format!("blurlab-render-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(&scene, LIT_PLANE).unwrap();
    let out = dir.join("img.png");
    let run = |args: &[&str]| common::blurlab_command().args(args).output().unwrap();
    let o = run(&["render", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(image::open(&out).unwrap().width(), 9);
    std::fs::write(&scene, LIT_PLANE.replace("height = 9", "height = -3")).unwrap();
    let bad_out = dir.join("bad.png");
    let o = run(&["render", scene.to_str().unwrap(), "--out", bad_out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("s.toml:"));
    assert!(!bad_out.exists());
}

fn moving_scene(w: u32, h: u32) -> Scene {
    let mut s = Scene::load(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/moving.toml"))).unwrap();
    s.camera.width = w;
    s.camera.height = h;
    s
}

#[test]
fn rigid_motions_compose_as_written() {
    use blurlab::geometry::Rigid;
    use blurlab::scene::Motion;
    let rot = Motion::Rotation {
        axis: [0.0, 0.0, 2.0],
        centre: [1.0, 0.0, 0.0],
        speed: 90.0,
    };
    // A quarter turn about the line x = 1 (parallel to z): (2, 0, 0) ↦ (1, 1, 0).
    let p = rot.at(1.0).apply([2.0, 0.0, 0.0]);
    assert!(
        (p[0] - 1.0).abs() < 1e-15 && (p[1] - 1.0).abs() < 1e-15 && p[2].abs() < 1e-15,
        "{p:?}"
    );
    let sum = Motion::Sum {
        motions: vec![
            rot.clone(),
            Motion::Linear {
                velocity: [0.0, 0.0, 3.0],
            },
        ],
    };
    let q = sum.at(1.0).apply([2.0, 0.0, 0.0]);
    assert!(
        (q[0] - 1.0).abs() < 1e-15 && (q[1] - 1.0).abs() < 1e-15 && (q[2] - 3.0).abs() < 1e-15,
        "{q:?}"
    );
    let k = Motion::Keyframes {
        points: vec![[0.0, 0.0, 0.0, 0.0], [1.0, 4.0, 0.0, 0.0], [2.0, 4.0, 2.0, 0.0]],
    };
    assert_eq!(k.at(0.5).d, [2.0, 0.0, 0.0]);
    assert_eq!(k.at(1.5).d, [4.0, 1.0, 0.0]);
    assert_eq!(k.at(9.0).d, [4.0, 2.0, 0.0]);
    assert_eq!(
        Motion::Linear {
            velocity: [1.0, 2.0, 3.0]
        }
        .at(0.0),
        Rigid::IDENTITY
    );
}

#[test]
fn reference_of_a_still_scene_is_its_instantaneous_image() {
    let mut scene = moving_scene(24, 16);
    for o in scene.objects.iter_mut() {
        o.motion = None;
    }
    let r = Renderer::new(&scene);
    let still = r.render();
    let reference = r.render_reference(8, 3).unwrap();
    for (a, b) in still.iter().zip(&reference) {
        // Averaging 8 equal values: at most a few ulp apart.
        assert!(a
            .iter()
            .zip(b.iter())
            .all(|(x, y)| (x - y).abs() <= 4.0 * f64::EPSILON * x.abs().max(1.0)));
    }
}

#[test]
fn reference_is_seeded_and_thread_independent() {
    let scene = moving_scene(24, 16);
    let r = Renderer::new(&scene);
    let a = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| r.render_reference(4, 7).unwrap());
    let b = rayon::ThreadPoolBuilder::new()
        .num_threads(3)
        .build()
        .unwrap()
        .install(|| r.render_reference(4, 7).unwrap());
    let c = r.render_reference(4, 8).unwrap();
    assert!(a == b);
    assert!(a != c, "a different seed gives different jitter");
}

#[test]
fn bad_motion_is_refused_with_its_location() {
    let base = LIT_PLANE.to_string()
        + "\n[[objects]]\nshape = { kind = \"sphere\", centre = [0.0, 0.0, 0.0], radius = 1.0 }\n";
    let cases = [
        (
            "motion = { kind = \"rotation\", axis = [0.0, 0.0, 0.0], centre = [0.0, 0.0, 0.0], speed = 10 }",
            "objects[1].motion.axis",
        ),
        (
            "motion = { kind = \"harmonic\", amplitude = [1.0, 0.0, 0.0], period = 0 }",
            "objects[1].motion.period",
        ),
        (
            "motion = { kind = \"keyframes\", points = [[0, 0, 0, 0], [0, 1, 0, 0]] }",
            "objects[1].motion.points[1]",
        ),
        (
            "motion = { kind = \"linear\", velocity = [1.0, 0.0, 0.0], spin = 2 }",
            "unknown field `spin`",
        ),
    ];
    for (line, needle) in cases {
        let src = format!("{base}{line}\n");
        let err = Scene::parse(&src, Path::new("m.toml")).unwrap_err().to_string();
        assert!(err.contains(needle) && err.contains("m.toml:"), "{needle}: {err}");
    }
    // Top-level keys must precede the first table header.
    let src = format!("shutter = {{ kind = \"box\", length = -1 }}\n{}", LIT_PLANE);
    let err = Scene::parse(&src, Path::new("m.toml")).unwrap_err().to_string();
    assert!(err.contains("shutter.length"), "{err}");
}

#[test]
fn builtin_scenes_load_render_and_move() {
    for (name, _, _) in blurlab::scene::BUILTIN {
        let mut s = Scene::load_or_builtin(Path::new(name)).unwrap();
        s.camera.width = 16;
        s.camera.height = 12;
        let r = Renderer::new(&s);
        let img = r.render();
        assert!(
            img.iter().all(|b| b.iter().all(|v| v.is_finite() && *v >= 0.0)),
            "{name}"
        );
        // Frozen (no object or camera motion, a pinhole), the exposure is the instant: every
        // one of the reference's n²N terms is the instant's sub-pixel value, so the two differ
        // only by the order of the sums, γ_{n²N} of the pixel's value.
        let mut frozen = s.clone();
        frozen.objects.iter_mut().for_each(|o| o.motion = None);
        frozen.camera.motion = None;
        frozen.camera.lens = None;
        let fr = Renderer::new(&frozen);
        let (still, time_samples) = (fr.render(), 3u32);
        let exposed = fr.render_reference(time_samples, 1).unwrap();
        let terms = (s.camera.samples * s.camera.samples * time_samples) as f64 + 2.0;
        let gamma = terms * f64::EPSILON / 2.0 / (1.0 - terms * f64::EPSILON / 2.0);
        for (a, b) in still.iter().zip(&exposed) {
            for (x, y) in a.iter().zip(b.iter()) {
                assert!(
                    (x - y).abs() <= gamma * x.abs().max(y.abs()),
                    "{name}: frozen exposure {y} vs instant {x}"
                );
            }
        }
        if !["whitted"].contains(name) {
            // Every other scene blurs: a moving object, or (edge-defocus) a thin lens.
            assert!(
                s.objects.iter().any(|o| o.motion.is_some()) || s.camera.lens.is_some(),
                "{name} has moving objects or a lens"
            );
            let reference = r.render_reference(2, 1).unwrap();
            assert!(reference != img, "{name}: the exposure differs from the instant");
        }
    }
}

#[test]
fn projection_inverts_camera_rays() {
    let s = Scene::load_or_builtin(Path::new("fig7")).unwrap();
    let r = Renderer::new(&s);
    for (x, y) in [(0.5, 0.5), (160.0, 120.0), (301.25, 17.75)] {
        let ray = r.camera().camera_ray(x, y);
        let p = [0, 1, 2].map(|k| ray.origin[k] + 7.0 * ray.dir[k]);
        let q = r.camera().project(p).unwrap();
        assert!(
            (q[0] - x).abs() < 1e-9 && (q[1] - y).abs() < 1e-9,
            "{q:?} vs ({x}, {y})"
        );
    }
}

#[test]
fn image_paths_and_space_variance() {
    // The disc moves parallel to the image plane, every point at the same depth: its image path
    // is uniform (a straight line at constant speed) and its space variance is 0.
    let s = Scene::load_or_builtin(Path::new("disc")).unwrap();
    let r = Renderer::new(&s);
    let (path, variance) = r.camera().image_path(0, 4).unwrap().unwrap();
    assert!(variance < 1e-9, "{variance}");
    let step = path[1][1] - path[0][1];
    assert!(step > 0.0);
    for w in path.windows(2) {
        assert!((w[1][1] - w[0][1] - step).abs() < 1e-9 && (w[1][2] - path[0][2]).abs() < 1e-9);
    }
    // Balls moving in depth (figure 7) are space-variant: their near and far sides move apart.
    let s = Scene::load_or_builtin(Path::new("fig7")).unwrap();
    let r = Renderer::new(&s);
    let i = s.objects.iter().position(|o| o.name == "ball 1").unwrap();
    assert!(r.camera().image_path(i, 4).unwrap().unwrap().1 > 0.1);
    // Planes have no image path.
    assert!(r.camera().image_path(0, 4).unwrap().is_none());
}

#[test]
fn typed_samples_decompose_the_image_and_layers_cover_it() {
    use blurlab::render::SampleKind;
    let mut s = Scene::load_or_builtin(Path::new("fig8")).unwrap();
    s.camera.width = 40;
    s.camera.height = 30;
    s.camera.samples = 2;
    let r = Renderer::new(&s);
    let img = r.render();
    let samples = r.samples().unwrap();
    for kind in [
        SampleKind::Opaque,
        SampleKind::Reflected,
        SampleKind::Transmitted,
        SampleKind::Hidden,
        SampleKind::Shadow,
    ] {
        assert!(samples.iter().any(|p| p.kind == kind), "fig8 has {kind:?} samples");
    }
    // Opaque + reflected + transmitted samples add up to the pixel (same arithmetic, summed in
    // another order: a few ulp).
    let mut sum = vec![[0.0f64; 3]; 40 * 30];
    for p in samples
        .iter()
        .filter(|p| !matches!(p.kind, SampleKind::Hidden | SampleKind::Shadow))
    {
        let cell = &mut sum[p.y as usize * 40 + p.x as usize];
        cell.iter_mut().zip(p.rgb).for_each(|(c, v)| *c += v);
    }
    for j in 0..30 {
        for i in 0..40 {
            for k in 0..3 {
                assert!((sum[j * 40 + i][k] - img[k][[j, i]]).abs() <= 1e-12, "pixel ({i}, {j})");
            }
        }
    }
    // Shadow samples name the caster, hidden samples a stationary surface (or the background).
    let moving: Vec<bool> = s.objects.iter().map(|o| o.motion.is_some()).collect();
    assert!(samples
        .iter()
        .filter(|p| p.kind == SampleKind::Hidden)
        .all(|p| p.object.is_none_or(|o| !moving[o])));
    assert!(samples
        .iter()
        .filter(|p| p.kind == SampleKind::Shadow)
        .all(|p| p.object.is_some()));
    // Layers: the stationary layer covers every pixel exactly once (no holes); each moving layer
    // is non-empty, with coverage in [0, 1]; after them, one mirror-image layer per moving object
    // seen in the stationary mirror, with gain but no coverage of its own.
    let layers = blurlab::render::layers(&samples, &moving, 40, 30).unwrap();
    let own = 1 + moving.iter().filter(|m| **m).count();
    assert!(layers[..own].iter().all(|l| l.mirror.is_none()));
    let mirror = s.objects.iter().position(|o| o.name == "mirror");
    for l in &layers[own..] {
        assert!(l.object.is_some_and(|o| moving[o]) && l.mirror == mirror && mirror.is_some());
        assert!(l.coverage.iter().all(|&c| c == 0.0) && l.gain[0].iter().any(|&g| g > 0.0));
    }
    assert!(layers.len() > own, "fig8's moving objects show in its mirror");
    assert!(layers[0].coverage.iter().all(|c| (c - 1.0).abs() < 1e-12));
    for l in &layers[1..own] {
        assert!(
            l.coverage.iter().any(|c| *c > 0.0) && l.coverage.iter().all(|c| *c >= 0.0 && *c <= 1.0 + 1e-12),
            "{:?}",
            l.object
        );
    }
    let csv = blurlab::render::to_csv(&samples).unwrap();
    assert!(
        csv.starts_with("kind,x,y,r,g,b,depth,object,weight,layer,direct,mirror\n")
            && csv.lines().count() == samples.len() + 1
    );
}

#[test]
fn layers_are_one_multilayer_exr_that_exr_reads_back() {
    use exr::prelude::*;
    let mut s = Scene::load_or_builtin(Path::new("crossing")).unwrap();
    s.camera.width = 20;
    s.camera.height = 14;
    let r = Renderer::new(&s);
    let samples = r.samples().unwrap();
    let moving: Vec<bool> = s.objects.iter().map(|o| o.motion.is_some()).collect();
    let layers = blurlab::render::layers(&samples, &moving, 20, 14).unwrap();
    let bytes = blurlab::render::layers_exr(&layers).unwrap();
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .all_layers()
        .all_attributes()
        .from_buffered(std::io::Cursor::new(bytes))
        .unwrap();
    let names: Vec<String> = image
        .layer_data
        .iter()
        .map(|l| {
            l.attributes
                .layer_name
                .as_ref()
                .map(|n| n.to_string())
                .unwrap_or_default()
        })
        .collect();
    assert_eq!(names, vec!["stationary", "object-0", "object-1"]);
    for l in &image.layer_data {
        let channels: Vec<String> = l.channel_data.list.iter().map(|c| c.name.to_string()).collect();
        assert_eq!(channels, vec!["B", "G", "R", "Z", "coverage"]);
        assert_eq!(l.size, Vec2(20, 14));
    }
}

/// The checkered floor of the built-in `whitted` scene has no speckle: in the picture's bottom
/// third, where each square spans many pixels, no pixel is unlike all four of its neighbours (by
/// more than 64 codes in some channel; a square's edge leaves a pixel like at least one of
/// them). Before the floor's parity used its own two coordinates, hits at y = ±ε flipped it at
/// random: the same count on that render was 8.
#[test]
fn a_checkered_floor_renders_without_speckle() {
    let dir = std::env::temp_dir().join(format!("blurlab-speckle-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("w.png");
    let o = common::blurlab_command()
        .args(["render", "whitted", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap().to_rgb8();
    assert_eq!(isolated_pixels(&img), 0, "speckled floor");
}

/// Pixels in the bottom third of `img` that differ from each of their four neighbours by more
/// than 64 codes in some channel.
fn isolated_pixels(img: &image::RgbImage) -> usize {
    let (w, h) = img.dimensions();
    let differs = |a: &image::Rgb<u8>, b: &image::Rgb<u8>| (0..3).any(|c| (a[c] as i32 - b[c] as i32).abs() > 64);
    let mut count = 0;
    for y in (2 * h / 3)..h - 1 {
        for x in 1..w - 1 {
            let p = img.get_pixel(x, y);
            let around = [(x - 1, y), (x + 1, y), (x, y - 1), (x, y + 1)];
            if around.iter().all(|&(i, j)| differs(p, img.get_pixel(i, j))) {
                count += 1;
            }
        }
    }
    count
}
