//! The procedural rock (`displaced-sphere`): refused outside its domain naming the field, and
//! without relief the sphere it approximates, up to its facets.

mod common;

use blurlab::render::Renderer;
use blurlab::scene::Scene;
use std::path::Path;

/// A scene of one object, seen from above and to the side, lit by one light.
fn scene(shape: &str, material: &str) -> String {
    format!(
        "[camera]\nposition = [3.0, 4.0, 6.0]\nlook-at = [0.0, 1.0, 0.0]\nfov = 40\nwidth = 48\nheight = 36\n\n\
         [[lights]]\nposition = [4.0, 6.0, 5.0]\ncolour = [1.0, 1.0, 1.0]\n\n[[objects]]\nshape = {shape}\nmaterial = {material}\n"
    )
}

#[test]
fn a_rock_outside_its_domain_is_refused_naming_the_field() {
    let plain = "{ colour = [0.8, 0.6, 0.4], ambient = 0.2, diffuse = 0.8, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0 }";
    for (shape, field) in [
        (
            r#"{ kind = "displaced-sphere", centre = [0.0, 1.0, 0.0], radius = 1.0, subdivisions = 9 }"#,
            "objects[0].shape.subdivisions",
        ),
        (
            r#"{ kind = "displaced-sphere", centre = [0.0, 1.0, 0.0], radius = 1.0, relief = 1.0, subdivisions = 2 }"#,
            "objects[0].shape.relief",
        ),
        (
            r#"{ kind = "displaced-sphere", centre = [0.0, 1.0, 0.0], radius = -1.0, subdivisions = 2 }"#,
            "objects[0].shape.radius",
        ),
        (
            r#"{ kind = "displaced-sphere", centre = [0.0, 1.0, 0.0], radius = 1.0 }"#,
            "subdivisions",
        ),
    ] {
        let err = Scene::parse(&scene(shape, plain), Path::new("s.toml"))
            .unwrap_err()
            .to_string();
        assert!(err.contains(field) && err.contains("s.toml:"), "{field}: {err}");
    }
}

#[test]
fn a_displaced_sphere_without_relief_covers_the_sphere_up_to_its_facets() {
    // Lit by ambient light alone, both show colour 1 wherever a ray hits, so the images differ
    // only where a pixel's ray passes between the sphere and the icosphere's flat facets: within
    // r(1 − cos θ) of the silhouette, θ the largest edge's angle (1.3° at level 6; 2° allowed).
    let ambient = "{ colour = [1.0, 1.0, 1.0], ambient = 1.0, diffuse = 0.0, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0 }";
    let parse = |shape: &str| Scene::parse(&scene(shape, ambient), Path::new("s.toml")).unwrap();
    let sphere = parse(r#"{ kind = "sphere", centre = [0.0, 1.0, 0.0], radius = 1.0 }"#);
    let rock = parse(
        r#"{ kind = "displaced-sphere", centre = [0.0, 1.0, 0.0], radius = 1.0, relief = 0.0, subdivisions = 6 }"#,
    );
    assert_eq!(
        rock.objects[0].shape.mesh().map(|m| m.triangles.len()),
        Some(20 * 4usize.pow(6))
    );
    let (a, b) = (Renderer::new(&sphere).render(), Renderer::new(&rock).render());
    let r = Renderer::new(&sphere);
    let frame = r.camera().frame(r.camera().instant());
    let allowed = 1.0 - 2f64.to_radians().cos();
    let (mut hit, mut differ) = (0usize, 0usize);
    for ((j, i), x) in a[0].indexed_iter() {
        hit += (*x > 0.5) as usize;
        if (x - b[0][[j, i]]).abs() <= 1e-12 {
            continue;
        }
        differ += 1;
        let ray = r.camera().ray_from(&frame, i as f64 + 0.5, j as f64 + 0.5, None);
        let oc = [0.0 - ray.origin[0], 1.0 - ray.origin[1], 0.0 - ray.origin[2]];
        let along = oc[0] * ray.dir[0] + oc[1] * ray.dir[1] + oc[2] * ray.dir[2];
        let miss = (oc.iter().map(|v| v * v).sum::<f64>() - along * along).max(0.0).sqrt();
        assert!(
            (miss - 1.0).abs() <= allowed,
            "pixel ({i}, {j}) differs {miss} from the centre"
        );
    }
    assert!(hit > 100, "the sphere covers {hit} pixels");
    eprintln!("{differ} of {hit} pixels differ");
}

/// A rock is sized against the memory budget before it is built: at 32 MiB a level-7 rock
/// (327 680 triangles, ~60 MiB to build) is refused naming its field, with nothing written; at
/// 256 MiB it renders. Before, a 19 × 7 px render of `heavy` under 32 MiB peaked at 61 MiB.
#[test]
fn a_rock_past_the_memory_budget_is_refused_before_it_is_built() {
    let dir = common::temp_dir("rock-budget");
    let plain = "{ colour = [0.8, 0.6, 0.4], ambient = 0.2, diffuse = 0.8, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0 }";
    let rock = r#"{ kind = "displaced-sphere", centre = [0.0, 1.0, 0.0], radius = 1.0, subdivisions = 7 }"#;
    std::fs::write(dir.join("s.toml"), scene(rock, plain)).unwrap();
    let (code, err) = common::run_in(&dir, &["--max-memory", "32MiB", "render", "s.toml", "--out", "o.png"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("objects[0].shape.subdivisions") && err.contains("memory budget"),
        "{err}"
    );
    assert!(!dir.join("o.png").exists());
    let (code, err) = common::run_in(&dir, &["--max-memory", "256MiB", "render", "s.toml", "--out", "o.png"]);
    assert_eq!(code, 0, "{err}");
}
