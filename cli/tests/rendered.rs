//! The rendered-MTF validation (THEORY §10): the targets' image-plane models agree with what the
//! renderer projects, the closed-form pictures with their formulas, the rows pass with their
//! derived bounds, and a wrong prediction fails.

mod common;

use blurlab::psf::PathSpec;
use blurlab::render::Projector;
use blurlab::scene::Scene;
use blurlab_cli::rendered::{aperture, evaluate, render, EdgeTarget, Expected, TARGETS};
use std::path::Path;

fn target(name: &str) -> (Scene, EdgeTarget) {
    let scene = Scene::load_or_builtin(Path::new(name)).unwrap();
    let t = EdgeTarget::from_scene(&scene).unwrap();
    (scene, t)
}

/// Each target's model, compiled by the PSF code, moves as the renderer's camera projects the
/// triangle (its image path, `render::Projector`): the displacement the expected pictures use,
/// the model the predictions use and the renderer's own projection are three routes to one path.
/// The limit: the projection's rounding, 1e-9 px at these magnitudes (tens of pixels).
#[test]
fn every_target_model_follows_the_renderers_projected_path() {
    for (name, _) in TARGETS {
        let (scene, t) = target(name);
        let path = t
            .model
            .motion
            .clone()
            .unwrap_or(PathSpec::Still)
            .compile("motion")
            .unwrap();
        let t_ref = scene.instant().unwrap();
        let p0 = path.position(t_ref);
        let (projected, variance) = Projector::new(&scene).image_path(0, 64).unwrap().unwrap();
        assert!(variance < 1e-9, "{name}: space variance {variance}");
        // Under a travelling curtain the renderer's path covers a wider window than the
        // exposure's; the target's displacement samples are compared where both have a time.
        // Displacements from the path's first time (the renderer's path need not hold the
        // instant), then from the instant through the model checked against it.
        let first = projected[0];
        let pf = path.position(first[0]);
        let (t0, t1) = (t.times[0], t.times[t.times.len() - 1]);
        for q in &projected {
            let p = path.position(q[0]);
            let model = [p[0] - pf[0], p[1] - pf[1]];
            let renderer = [q[1] - first[1], q[2] - first[2]];
            let from_instant = [renderer[0] + pf[0] - p0[0], renderer[1] + pf[1] - p0[1]];
            let at = (q[0] - t0) / (t1 - t0) * (t.displacement.len() - 1) as f64;
            let d = if at.fract() == 0.0 && at >= 0.0 && at < t.displacement.len() as f64 {
                t.displacement[at as usize]
            } else {
                from_instant
            };
            for c in 0..2 {
                assert!(
                    (model[c] - renderer[c]).abs() < 1e-9 && (d[c] - from_instant[c]).abs() < 1e-9,
                    "{name} at t = {}: model {model:?}, displacement {d:?}, renderer {renderer:?}",
                    q[0]
                );
            }
        }
    }
}

/// The closed-form reference picture of uniform motion under a box shutter is, per point sample
/// at distance `u`, `clamp(u / L, 0, 1)` with `L` the motion along the normal: the exposure's
/// piecewise search must give that to the chord's rounding (1e-12).
#[test]
fn the_closed_form_picture_of_uniform_motion_is_the_ramp() {
    let (scene, t) = target("edge-uniform");
    let e = Expected::of(&t, &scene.exposure().unwrap(), 16).unwrap();
    let d = t.displacement.last().unwrap();
    let l = t.normal[0] * d[0] + t.normal[1] * d[1];
    assert!((l - 8.061229744348775 * t.normal[0]).abs() < 1e-9, "{l}");
    let s = t.samples;
    for ((j, i), v) in e.reference.indexed_iter() {
        let mut sum = 0.0;
        for b in 0..s {
            for a in 0..s {
                let x = i as f64 + (a as f64 + 0.5) / s as f64 - t.point[0];
                let y = j as f64 + (b as f64 + 0.5) / s as f64 - t.point[1];
                sum += ((t.normal[0] * x + t.normal[1] * y) / l).clamp(0.0, 1.0);
            }
        }
        let want = sum / (s * s) as f64;
        assert!((v - want).abs() < 1e-12, "({i}, {j}): {v} against {want}");
    }
    // One monotone piece: at most one stratum per point sample varies, by at most ¼/N², so a
    // pixel's variance is at most 1/(4 N² s²); pixels the edge never crosses cannot vary.
    assert_eq!(e.pieces, 1);
    let most = e.variance.iter().fold(0.0f64, |a, v| a.max(*v));
    assert!(
        most > 0.0 && most <= 1.0 / (4.0 * 256.0 * 16.0) * (1.0 + 1e-12),
        "{most}"
    );
    for ((j, i), v) in e.variance.indexed_iter() {
        let value = e.reference[[j, i]];
        if value == 0.0 || value == 1.0 {
            assert_eq!(*v, 0.0, "({i}, {j})");
        }
    }
}

/// The aperture of `s × s` point samples is 1 at 0, 0 where `f nₓ` reaches 1 (s samples a
/// pixel apart cancel), and comes back to 1 at `f nₓ = s`.
#[test]
fn the_point_sample_aperture_is_a_dirichlet_kernel() {
    let n = [1.0, 0.0];
    assert!((aperture(4, n, 0.0) - 1.0).abs() < 1e-15);
    assert!(aperture(4, n, 1.0).abs() < 1e-15);
    assert!((aperture(4, n, 4.0) - 1.0).abs() < 1e-12);
    // Against the direct sum of the four phasors at 0.3 cycles per pixel.
    let f = 0.3;
    let (re, im) = (0..4).fold((0.0, 0.0), |(re, im), a| {
        let x = (a as f64 + 0.5) / 4.0 - 0.5;
        let p = -2.0 * std::f64::consts::PI * f * x;
        (re + p.cos() / 4.0, im + p.sin() / 4.0)
    });
    assert!((aperture(4, n, f) - re.hypot(im)).abs() < 1e-15);
}

/// Uniform motion and defocus, rendered with a few samples: both rows pass with their derived
/// bounds, and the paper's method is the instant convolved with the cell integrals to rounding.
/// Then the same renders against a model whose motion is 3 % too long: the reference's row
/// fails, and the diagnosis says the renders match their closed-form pictures, so the model
/// is what is wrong.
#[test]
fn targets_pass_within_their_bounds_and_a_wrong_model_fails() {
    for name in ["edge-uniform", "edge-defocus"] {
        let (scene, t) = target(name);
        let n = 8;
        let e = Expected::of(&t, &scene.exposure().unwrap(), n).unwrap();
        let renders = render(&scene, name, n, 7).unwrap();
        let row = evaluate((name, "test"), t.clone(), &e, &renders, n).unwrap();
        assert!(
            row.reference_passes() && row.paper_passes(),
            "{name}: {:?}",
            row.diagnosis()
        );
        assert!(
            row.paper_pixels.0 <= row.paper_pixels.1,
            "{name}: {:?}",
            row.paper_pixels
        );
        if name != "edge-uniform" {
            continue;
        }
        let mut wrong = t.clone();
        let Some(PathSpec::Uniform { vector: Some(v), .. }) = &mut wrong.model.motion else {
            panic!("uniform motion");
        };
        *v = v.map(|x| x * 1.03);
        let row = evaluate((name, "test"), wrong, &e, &renders, n).unwrap();
        assert!(!row.reference_passes(), "a 3 % longer motion passed");
        assert!(
            row.diagnosis()[0].contains("transfer function is wrong"),
            "{:?}",
            row.diagnosis()
        );
    }
}

/// A scene that breaks a target's condition is refused, naming the field.
#[test]
fn scenes_that_are_not_targets_are_refused_naming_the_condition() {
    let src = blurlab::scene::BUILTIN
        .iter()
        .find(|b| b.0 == "edge-uniform")
        .unwrap()
        .2;
    for (from, to, field) in [
        (
            "motion = { kind = \"linear\", velocity = [0.6, 0.0, 0.0] }",
            "motion = { kind = \"rotation\", axis = [0.0, 0.0, 1.0], centre = [0.0, 0.0, 0.0], speed = 5 }",
            "objects[0].motion",
        ),
        (
            "velocity = [0.6, 0.0, 0.0]",
            "velocity = [0.6, 0.0, 0.5]",
            "objects[0].motion",
        ),
        ("diffuse = 0.0", "diffuse = 0.5", "objects[0].material"),
        ("axis = [0.0, 0.0, 1.0]", "axis = [0.0, 1.0, 0.2]", "objects[0]"),
    ] {
        assert!(src.contains(from), "{from}");
        let scene = Scene::parse(&src.replace(from, to), Path::new("t.toml")).unwrap();
        let err = EdgeTarget::from_scene(&scene).unwrap_err().to_string();
        assert!(err.contains(field), "{to}: {err}");
    }
}

/// `blurlab validate --rendered --target FILE` measures a user's scene file and writes the page
/// and its chart; a file that is not a target is refused with status 2 and no files.
#[test]
fn validate_rendered_measures_a_scene_file() {
    let dir = common::temp_dir("rendered-cli");
    let src = blurlab::scene::BUILTIN
        .iter()
        .find(|b| b.0 == "edge-trapezoid")
        .unwrap()
        .2;
    std::fs::write(dir.join("mine.toml"), src.replace("degrees = 5.0", "degrees = 8.0")).unwrap();
    let (code, out) = common::run_in(
        &dir,
        &[
            "validate",
            "--rendered",
            "--target",
            "mine.toml",
            "--time-samples",
            "8",
            "--out",
            "v",
        ],
    );
    assert_eq!(code, 0, "{out}");
    assert_eq!(
        common::files(&dir.join("v")),
        ["rendered-mtf.md", "rendered-mtf/mine.svg"]
    );
    let page = std::fs::read_to_string(dir.join("v/rendered-mtf.md")).unwrap();
    let row = page
        .lines()
        .find(|l| l.starts_with("| [mine]"))
        .expect("the target's row");
    assert!(row.contains("| 8.0") || row.contains("| 7.99"), "{row}");
    assert!(row.ends_with("| pass |"), "{row}");
    let (code, out) = common::run_in(&dir, &["validate", "--rendered", "--target", "disc", "--out", "w"]);
    assert_eq!(code, 2, "{out}");
    assert!(out.contains("objects[0].shape"), "{out}");
    assert!(!dir.join("w").exists());
}
