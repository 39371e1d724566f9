//! Stage 2: the time-and-depth merge rules on hand-built layers, the layers' exact decomposition
//! of the instantaneous image, the paper's method against the reference within a derived bound,
//! the end-to-end command, the demo, and bad input.

mod common;

use blurlab::bands::Bands;
use blurlab::blur::{merge, Blurred};
use blurlab::metrics::max_abs_diff;
use blurlab::scene::Scene;
use ndarray::Array2;
use std::path::Path;

fn one(v: f64) -> Array2<f64> {
    Array2::from_elem((1, 1), v)
}

/// One plane as R, G and B.
fn grey(plane: Array2<f64>) -> Bands {
    Bands::new(vec![plane.clone(), plane.clone(), plane]).unwrap()
}

fn layer(rgb: f64, time: f64, depth: f64) -> Blurred {
    Blurred {
        origin: (0, 0),
        rgb: grey(one(rgb)),
        time: one(time),
        depth: one(depth),
        gain: grey(one(0.0)),
        loss: grey(one(0.0)),
    }
}

#[test]
fn merge_rule_1_a_moving_surface_behind_the_stationary_one_contributes_nothing() {
    let s = layer(0.6, 1.0, 5.0);
    let m = merge(&s, &[layer(0.4, 0.5, 7.0)]);
    assert_eq!(m.rgb[0][[0, 0]], 0.6);
    assert_eq!(m.time[[0, 0]], 0.0);
}

#[test]
fn merge_rule_2_moving_surfaces_in_front_reduce_the_stationary_weight_by_their_time() {
    let s = layer(0.6, 1.0, 5.0);
    // Two layers in front, 0.3 and 0.2 of the exposure, premultiplied colours 0.15 and 0.1.
    let m = merge(&s, &[layer(0.15, 0.3, 3.0), layer(0.1, 0.2, 4.0)]);
    assert!((m.rgb[1][[0, 0]] - (0.5 * 0.6 + 0.15 + 0.1)).abs() < 1e-15);
    assert!((m.time[[0, 0]] - 0.5).abs() < 1e-15);
    // The background (infinite depth) is behind everything.
    let bg = layer(0.2, 1.0, f64::INFINITY);
    let m = merge(&bg, &[layer(0.15, 0.3, 3.0)]);
    assert!((m.rgb[2][[0, 0]] - (0.7 * 0.2 + 0.15)).abs() < 1e-15);
}

#[test]
fn merge_rule_3_times_past_the_exposure_scale_the_moving_layers_down_together() {
    let s = layer(0.6, 1.0, 5.0);
    let m = merge(&s, &[layer(0.4, 0.8, 3.0), layer(0.3, 0.6, 2.0)]);
    // Σ α = 1.4: stationary invisible, both layers × 1/1.4.
    assert!((m.rgb[0][[0, 0]] - (0.4 + 0.3) / 1.4).abs() < 1e-15);
    assert_eq!(m.time[[0, 0]], 1.0);
    // A layer behind does not count towards the sum.
    let m = merge(&s, &[layer(0.4, 0.8, 3.0), layer(0.3, 0.6, 9.0)]);
    assert!((m.rgb[0][[0, 0]] - (0.2 * 0.6 + 0.4)).abs() < 1e-15);
}

#[test]
fn merge_losses_never_remove_more_light_than_is_left() {
    let s = layer(0.5, 1.0, 5.0);
    let mut a = layer(0.0, 0.0, f64::INFINITY);
    // Losses are fractions of the stationary light: 0.8 of the 0.5 there is 0.4.
    a.loss = grey(one(0.8));
    a.gain = grey(one(0.05));
    let b = a.clone();
    // Two shadows each taking 0.4 of the 0.5 there: capped at 0.5; the gains still add.
    let m = merge(&s, &[a.clone(), b]);
    assert!((m.rgb[0][[0, 0]] - 0.1).abs() < 1e-15);
    // One shadow: 0.5 − 0.4 + 0.05.
    let m = merge(&s, &[a]);
    assert!((m.rgb[0][[0, 0]] - 0.15).abs() < 1e-15);
}

fn unblurred(l: &blurlab::render::Layer) -> Blurred {
    Blurred {
        origin: (0, 0),
        rgb: l.rgb.clone(),
        time: l.coverage.clone(),
        depth: l.depth.clone(),
        gain: l.gain.clone(),
        loss: l.loss.clone(),
    }
}

#[test]
fn merging_the_unblurred_layers_gives_back_the_instantaneous_image() {
    // With one sample per pixel every pixel is wholly in one layer, so the merge of the layers
    // before blurring must reproduce the instantaneous image up to rounding: hidden samples,
    // reflections (gain/loss) and moving shadows included.
    for name in ["fig7", "fig8", "crossing", "moving"] {
        let mut s = Scene::load_or_builtin(Path::new(name)).unwrap();
        s.camera.width = 80;
        s.camera.height = 60;
        let r = blurlab::render::Renderer::new(&s);
        let inst = r.render();
        let moving: Vec<bool> = s.objects.iter().map(|o| o.moves()).collect();
        let layers = blurlab::render::layers(&r.samples().unwrap(), &moving, 80, 60).unwrap();
        let b: Vec<Blurred> = layers.iter().map(unblurred).collect();
        let m = merge(&b[0], &b[1..]);
        for (k, band) in inst.iter().enumerate() {
            let gap = max_abs_diff(m.rgb[k].iter(), band.iter());
            assert!(gap < 1e-12, "{name}: band {k} off by {gap}");
        }
    }
}

fn blurlab_cmd(args: &[&str]) -> std::process::Output {
    common::blurlab_command().args(args).output().unwrap()
}

#[test]
fn render_writes_the_end_to_end_folder_and_refuses_bad_input() {
    let dir = std::env::temp_dir().join(format!("blurlab-stage2-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let src = blurlab::scene::BUILTIN.iter().find(|b| b.0 == "disc").unwrap().2;
    let scene = dir.join("disc.toml");
    std::fs::write(
        &scene,
        src.replace("width = 160", "width = 40")
            .replace("height = 120", "height = 30"),
    )
    .unwrap();
    let out = dir.join("run");
    let o = blurlab_cmd(&[
        "render",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--reference",
        "8",
        "--tolerance",
        "0.01",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in blurlab_cli::run_folder::RUN_FILES {
        assert!(out.join(f).is_file(), "{f}");
    }
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["rmse_blurred"].as_f64().unwrap() < summary["rmse_instantaneous"].as_f64().unwrap());
    // The hybrid's entry: what it re-rendered, how, and its error against the same reference.
    let h = &summary["hybrid"];
    assert_eq!(h["tolerance"].as_f64(), Some(0.01));
    let (probed, redone) = (
        h["pixels_probed"].as_u64().unwrap(),
        h["pixels_rerendered"].as_u64().unwrap(),
    );
    assert!(redone <= probed && probed <= 40 * 30);
    assert!(h["rmse"].as_f64().is_some() && h["seconds_total"].as_f64().unwrap() > 0.0);
    let exr = exr::prelude::read_all_flat_layers_from_file(out.join("render.exr")).unwrap();
    let names: Vec<String> = exr
        .layer_data
        .iter()
        .map(|l| l.attributes.layer_name.as_ref().unwrap().to_string())
        .collect();
    // The main result first (readers of one part, such as OpenCV, see it).
    assert_eq!(
        names,
        [
            "blurred",
            "instantaneous",
            "reference",
            "error",
            "hybrid",
            "predicted-error"
        ]
    );
    // Zero exposure and a bad reference count: exit 2, field named, nothing written.
    std::fs::write(&scene, src.replace("length = 1.0", "length = 0.0")).unwrap();
    let bad = dir.join("bad");
    let o = blurlab_cmd(&["render", scene.to_str().unwrap(), "--out", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("shutter"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(!bad.exists());
    let o = blurlab_cmd(&["render", "disc", "--out", bad.to_str().unwrap(), "--reference", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!bad.exists());
    let o = blurlab_cmd(&["render", "disc", "--out", bad.to_str().unwrap(), "--focal-plane", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("focal-plane"));
    assert!(!bad.exists());
    // Nothing moving: a clearly stated trivial result, the blurred image is the instant.
    let still = blurlab::scene::BUILTIN.iter().find(|b| b.0 == "whitted").unwrap().2;
    std::fs::write(
        &scene,
        still
            .replace("width = 320", "width = 32")
            .replace("height = 240", "height = 24"),
    )
    .unwrap();
    let o = blurlab_cmd(&["render", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("nothing moves"));
    assert_eq!(
        std::fs::read(out.join("instantaneous.png")).unwrap(),
        std::fs::read(out.join("blurred.png")).unwrap()
    );
}

#[test]
fn the_demo_runs_small_and_writes_its_page() {
    let dir = std::env::temp_dir().join(format!("blurlab-demo-{}", std::process::id()));
    let o = blurlab_cmd(&["demo", "--small", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(dir.join("README.md")).unwrap();
    for needle in [
        "Figure 4",
        "Figure 7",
        "(d) multiple exposure",
        "Figure 8",
        "crossing",
        "PSF validation",
        "Rendered MTF",
    ] {
        assert!(md.contains(needle), "{needle}");
    }
    for f in [
        "fig4/original.png",
        "fig4/product-spectrum.png",
        "fig7b/blurred.png",
        "fig7d/reference.png",
        "fig8b/error.png",
        "validation/validation.md",
        "rendered-mtf.md",
        "rendered-mtf/edge-accel.svg",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    // One page, one title: the validation table is inlined without its own page heading.
    let titles: Vec<&str> = md.lines().filter(|l| l.starts_with("# ")).collect();
    assert_eq!(titles.len(), 1, "{titles:?}");
    // Every image and page the demo's page links to is in the folder (anchors aside).
    for link in md
        .split("](")
        .skip(1)
        .filter_map(|s| s.split(')').next())
        .map(|l| l.split('#').next().unwrap_or(l))
    {
        assert!(dir.join(link).is_file(), "broken link {link}");
    }
    for run in ["fig7b", "fig7c", "fig7d", "fig8b", "disc", "crossing"] {
        demo_row_is_what_its_files_say(&dir, &md, run);
    }
}

/// One run of the demo's page against its files: the page's RMSE, PSNR and not-blurred RMSE are
/// `summary.json`'s, rounded as printed (4 decimals, 0.1 dB); and the RMSE re-measured from the
/// 8-bit PNGs agrees with the summary's within the quantisation: a code holds its linear value
/// to half a step times the sRGB decode's steepest slope (2.4/1.055 at code 255), so each
/// image's RMS is off by at most δ = 0.5/255 × 2.275 and the RMSE by at most 2δ (triangle
/// inequality). Values above 1 clip to code 255, which can only shrink a difference, so with
/// any pixel at 255 only the upper side holds.
fn demo_row_is_what_its_files_say(dir: &Path, md: &str, run: &str) {
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(run).join("summary.json")).unwrap()).unwrap();
    let number = |k: &str| {
        summary[k]
            .as_f64()
            .unwrap_or_else(|| panic!("{run}: summary has no {k}"))
    };
    let (rmse, psnr, instant) = (
        number("rmse_blurred"),
        number("psnr_blurred"),
        number("rmse_instantaneous"),
    );
    let row = md
        .lines()
        .find(|l| l.contains(&format!("]({run}/blurred.png)")))
        .unwrap_or_else(|| panic!("{run}: no row on the page"));
    let cells: Vec<&str> = row.split('|').map(str::trim).filter(|c| !c.is_empty()).collect();
    let printed = format!("{rmse:.4} ({psnr:.1} dB)");
    assert_eq!(cells[cells.len() - 2], printed, "{run}: the page's RMSE cell");
    assert_eq!(
        cells[cells.len() - 1],
        format!("{instant:.4}"),
        "{run}: the not-blurred RMSE"
    );
    assert!(
        (psnr + 20.0 * rmse.log10()).abs() < 1e-9,
        "{run}: PSNR is not 20 log10(1 / RMSE)"
    );
    let decode = |name: &str| -> (Vec<f64>, bool) {
        let img = image::open(dir.join(run).join(name)).unwrap().to_rgb8();
        let clipped = img.pixels().any(|p| p.0.contains(&255));
        let lin = img
            .pixels()
            .flat_map(|p| p.0)
            .map(|c| {
                let v = c as f64 / 255.0;
                if v <= 0.04045 {
                    v / 12.92
                } else {
                    ((v + 0.055) / 1.055).powf(2.4)
                }
            })
            .collect();
        (lin, clipped)
    };
    let ((b, cb), (r, cr)) = (decode("blurred.png"), decode("reference.png"));
    let measured = (b.iter().zip(&r).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / b.len() as f64).sqrt();
    let two_delta = 2.0 * 0.5 / 255.0 * 2.4 / 1.055;
    assert!(
        measured <= rmse + two_delta,
        "{run}: PNGs give {measured}, summary {rmse}"
    );
    if !(cb || cr) {
        assert!(
            measured >= rmse - two_delta,
            "{run}: PNGs give {measured}, summary {rmse}"
        );
    }
}

#[test]
fn a_windowed_layer_merges_like_the_full_frame_one() {
    // A moving layer kept only over its window (column 1 of a 3 × 1 frame) merges exactly as the
    // same layer spelled out over the whole frame.
    let row = |v: [f64; 3]| Array2::from_shape_vec((1, 3), v.to_vec()).unwrap();
    let s = Blurred {
        origin: (0, 0),
        rgb: grey(row([0.2, 0.4, 0.6])),
        time: row([1.0; 3]),
        depth: row([5.0; 3]),
        gain: grey(row([0.0; 3])),
        loss: grey(row([0.0; 3])),
    };
    let mut full = layer(0.0, 0.0, f64::INFINITY);
    full.rgb = grey(row([0.0, 0.3, 0.0]));
    full.time = row([0.0, 0.5, 0.0]);
    full.depth = row([f64::INFINITY, 2.0, f64::INFINITY]);
    full.gain = grey(row([0.0, 0.1, 0.0]));
    full.loss = grey(row([0.0; 3]));
    let window = full.crop(1, 0, 1, 1);
    let window = Blurred {
        origin: (1, 0),
        ..window
    };
    let (a, b) = (merge(&s, &[full]), merge(&s, &[window]));
    assert_eq!(a, b);
    // The gain shows on the stationary surface for the half of the exposure it is not hidden.
    assert!((a.rgb[0][[0, 1]] - (0.5 * 0.4 + 0.3 + 0.5 * 0.1)).abs() < 1e-15);
    assert_eq!(a.rgb[0][[0, 0]], 0.2);
}

#[test]
fn a_reflection_does_not_show_through_the_object_in_front_of_its_mirror() {
    // An object covering a pixel for the whole exposure hides the mirror behind it, and with it
    // the mirror's gain (its own reflection, say); where it covers a quarter of the exposure the
    // mirror shows three quarters of the gain. Losses (fractions of the stationary light) are
    // not weighted, only capped.
    let row = |v: [f64; 2]| Array2::from_shape_vec((1, 2), v.to_vec()).unwrap();
    let mirror = Blurred {
        origin: (0, 0),
        rgb: grey(row([0.5, 0.5])),
        time: row([1.0; 2]),
        depth: row([9.0; 2]),
        gain: grey(row([0.0; 2])),
        loss: grey(row([0.0; 2])),
    };
    let object = Blurred {
        origin: (0, 0),
        rgb: grey(row([0.8, 0.2])),
        time: row([1.0, 0.25]),
        depth: row([3.0; 2]),
        gain: grey(row([0.3, 0.2])),
        // A fifth of the mirror's 0.5: 0.1.
        loss: grey(row([0.2, 0.2])),
    };
    let m = merge(&mirror, &[object]);
    assert_eq!(m.rgb[0][[0, 0]], 0.8);
    let expected = 0.75 * 0.5 + 0.2 + 0.75 * 0.2 - 0.1;
    assert!((m.rgb[0][[0, 1]] - expected).abs() < 1e-15, "{}", m.rgb[0][[0, 1]]);
}

#[test]
fn a_margin_renders_the_frame_bit_for_bit_and_sees_beyond_it() {
    // The processor renders a border for content that moves into the frame; the frame's own
    // pixels must not change by a bit (an infinite checkerboard near its horizon would show any
    // rounding difference), and the border must see what lies beyond the frame.
    let mut s = Scene::load_or_builtin(Path::new("fig8")).unwrap();
    s.camera.width = 64;
    s.camera.height = 48;
    let a = blurlab::render::Renderer::new(&s).render();
    let r = blurlab::render::Renderer::with_margin(&s, 9);
    assert_eq!(r.size(), (82, 66));
    let b = r.render();
    for k in 0..3 {
        assert_eq!(a[k], b[k].slice(ndarray::s![9..57, 9..73]));
    }
    let p = r.camera().project([0.0, 0.0, 0.0]).unwrap();
    let q = blurlab::render::Renderer::new(&s)
        .camera()
        .project([0.0, 0.0, 0.0])
        .unwrap();
    assert!((p[0] - q[0] - 9.0).abs() < 1e-12 && (p[1] - q[1] - 9.0).abs() < 1e-12);
}

#[test]
fn stage_two_is_bit_identical_for_one_and_two_threads() {
    // Every built-in scene with motion through both stages (regions, engines, merge): the
    // blurred image, time band and depth do not depend on how rayon splits the work.
    for name in ["fig7", "fig8", "crossing", "moving"] {
        let mut s = Scene::load_or_builtin(Path::new(name)).unwrap();
        s.camera.width = 48;
        s.camera.height = 36;
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| blurlab::pipeline::stages(&s, &blurlab::blur::Settings::default()).unwrap())
        };
        let (a, b) = (run(1), run(2));
        assert!(
            a.merged.rgb == b.merged.rgb,
            "{name}: RGB differs between 1 and 2 threads"
        );
        assert!(a.merged.time == b.merged.time, "{name}: the time band differs");
    }
}

/// Figure 4's claim: the blurred image's spectrum is the product of the image's and the PSF's.
/// With the periodic boundary the demo uses, the blur is a circular convolution, so
/// `|G| = |F|·|H|` up to the blur's own error: at most `ε·max|g|` per pixel (the planner's
/// tolerance, relative to the peak), so at most `N·ε·max|g|` at any frequency (the DFT's weights
/// have modulus 1), plus the transforms' rounding, far below.
#[test]
fn figure_4s_blurred_spectrum_is_the_product_of_its_panels() {
    use blurlab::spectrum::Spectrum;
    let chart = blurlab::chart::test_chart(64, blurlab::io::Encoding::Srgb8).unwrap();
    let model = blurlab::psf::spec::Model::from_specs(&["uniform:length=16,angle=30"]).unwrap();
    let psf = blurlab::psf::build(&model, &blurlab::psf::Options::default()).unwrap();
    let kernel = blurlab::convolve::Kernel::from_psf(&psf).unwrap();
    let tolerance = 5e-6;
    let (bands, _) = blurlab::convolve::convolve_auto(
        &chart.bands,
        &kernel,
        blurlab::convolve::Boundary::Wrap,
        None,
        tolerance,
        &blurlab::convolve::planner::Costs::default(),
    )
    .unwrap();
    let l = chart.luminance();
    let blurred = blurlab::io::Picture {
        bands,
        alpha: None,
        encoding: blurlab::io::Encoding::Srgb8,
    }
    .luminance();
    let (h, w) = l.dim();
    let f = Spectrum::of_array(l.view(), w, h, 1.0).magnitude();
    let hm = Spectrum::of_array(psf.weights().view(), w, h, 1.0).magnitude();
    let g = Spectrum::of_array(blurred.view(), w, h, 1.0).magnitude();
    let peak = blurred.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let bound = (w * h) as f64 * tolerance * peak + 1e-9 * g[[0, 0]];
    let gap = g
        .iter()
        .zip(f.iter().zip(hm.iter()))
        .map(|(g, (f, h))| (g - f * h).abs())
        .fold(0.0, f64::max);
    assert!(gap <= bound, "|G| − |F·H| up to {gap:e}, bound {bound:e}");
}

/// An infinite plane has no bounding points to measure its space variance from (it had been
/// reported as `inf px`, and `null` in `summary.json`): it is blurred by regions, and its figure
/// is what the regions' paths measure over its visible part — finite, and at most twice the
/// longest path, since two displacements differ by at most their sum.
#[test]
fn a_moving_infinite_plane_is_blurred_by_regions_with_a_measured_figure() {
    let src = blurlab::scene::BUILTIN.iter().find(|b| b.0 == "moving").unwrap().2;
    let floor = r#"shape = { kind = "plane", point = [0.0, 0.0, 0.0], normal = [0.0, 1.0, 0.0] }"#;
    assert!(src.contains(floor));
    let text = src
        .replace(
            floor,
            &format!("{floor}\nmotion = {{ kind = \"linear\", velocity = [1.0, 0.0, 0.0] }}"),
        )
        .replace("width = 240", "width = 96")
        .replace("height = 160", "height = 64");
    let scene = Scene::parse(&text, Path::new("plane.toml")).unwrap();
    let p = blurlab::pipeline::stages(&scene, &blurlab::blur::Settings::default()).unwrap();
    let floor = p.reports.iter().find(|r| r.name == "floor").unwrap();
    assert!(floor.regions > 1, "{floor:?}");
    assert!(
        floor.variance.is_finite() && floor.variance > 0.5 && floor.variance <= 2.0 * floor.travel,
        "{floor:?}"
    );
    // The command's summary carries the number.
    let dir = std::env::temp_dir().join(format!("blurlab-plane-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("plane.toml"), &text).unwrap();
    let o = blurlab_cmd(&[
        "render",
        dir.join("plane.toml").to_str().unwrap(),
        "--out",
        dir.join("run").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stdout).contains("inf px"));
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("run/summary.json")).unwrap()).unwrap();
    let layers = summary["layers"].as_array().unwrap();
    assert!(layers.iter().all(|l| l["variance"].as_f64().is_some()), "{layers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
