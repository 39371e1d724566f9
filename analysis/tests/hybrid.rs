//! The hybrid renderer and the predicted error it chooses pixels by (THEORY §6.7), and the exact
//! mirror-image paths (THEORY §6.6): re-rendered pixels are the reference's own values, a scene
//! the paper's method gets right re-renders nothing, the hybrid's error on `crossing` (where the
//! paper's method has a floor) is within the stratified bound, and a planar mirror's image path
//! is the closed-form projection of the reflected point; and the velocity-buffer baseline keeps a
//! still scene as it is.

use blurlab::blur::{hybrid, predict, HybridOptions, Settings};
use blurlab::metrics::{detection, error_map, rmse, spearman};
use blurlab::pipeline::stages;
use blurlab::render::{LayerModel, Renderer};
use blurlab::scene::Scene;
use std::path::Path;

fn sized(name: &str, width: u32) -> Scene {
    blurlab_lab::speed_measure::sized(name, width).unwrap()
}

#[test]
fn rerendered_pixels_are_the_references_own_values() {
    let s = sized("crossing", 40);
    let r = Renderer::new(&s);
    let full = r.render_reference(8, 5).unwrap();
    let pixels = [(0, 0, 8), (17, 11, 8), (39, 27, 8), (20, 14, 8)];
    let some = r.render_reference_pixels(&pixels, 5).unwrap();
    for (&(x, y, _), v) in pixels.iter().zip(&some) {
        for k in 0..3 {
            assert_eq!(v[k].to_bits(), full[k][[y, x]].to_bits(), "pixel ({x}, {y}) band {k}");
        }
    }
}

#[test]
fn a_scene_the_paper_gets_right_rerenders_nothing() {
    // Nothing moves: nothing is probed, nothing re-rendered, the hybrid is the paper's image.
    let still = sized("whitted", 48);
    assert!(still.objects.iter().all(|o| !o.moves()) && still.camera.motion.is_none());
    let p = stages(&still, &Settings::default()).unwrap();
    let h = hybrid(&still, &p, &HybridOptions::at(1e-9)).unwrap();
    assert_eq!((h.prediction.probed, h.rerendered()), (0, 0));
    assert_eq!(h.rgb, p.merged.rgb);
    // A uniformly lit board sliding across the whole frame, its edges outside it: no occlusion
    // changes, no silhouette, no change of appearance; the model is exact at every probe.
    let board = Scene::parse(
        r#"
background = [0.0, 0.0, 0.0]
shutter = { kind = "box", start = 0.0, length = 1.0 }
[camera]
position = [0.0, 0.0, 5.0]
look-at = [0.0, 0.0, 0.0]
fov = 30
width = 40
height = 30
[[objects]]
name = "board"
shape = { kind = "box", min = [-20.0, -20.0, -0.5], max = [20.0, 20.0, 0.0] }
material = { colour = [0.7, 0.5, 0.2], ambient = 1.0, diffuse = 0.0, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0 }
motion = { kind = "linear", velocity = [0.3, 0.0, 0.0] }
"#,
        Path::new("board.toml"),
    )
    .unwrap();
    let p = stages(&board, &Settings::default()).unwrap();
    let h = hybrid(&board, &p, &HybridOptions::at(1e-9)).unwrap();
    assert!(h.prediction.probed > 0, "the moving board is probed");
    let worst = h.prediction.error.iter().fold(0.0f64, |a, &b| a.max(b));
    assert!(worst <= 1e-12, "predicted error {worst:e} where the model is exact");
    assert_eq!(h.rerendered(), 0);
}

#[test]
fn the_hybrid_on_crossing_is_within_the_stratified_bound() {
    let s = sized("crossing", 64);
    let p = stages(&s, &Settings::default()).unwrap();
    let tolerance = 0.01;
    let h = hybrid(&s, &p, &HybridOptions::at(tolerance)).unwrap();
    assert!(h.rerendered() > 0, "crossing's depth-order change is predicted");
    let high = 512;
    let r = Renderer::new(&s);
    let truth = r.render_reference(high, 99).unwrap();
    // Each re-rendered pixel and the reference are stratified estimates of the same integral,
    // each within V/N of it whatever the jitter (V: the pixel's total variation over the
    // exposure, RMS over R, G, B by Minkowski's inequality), measured here by a dense scan.
    let chosen: Vec<(usize, usize)> = h
        .samples
        .indexed_iter()
        .filter(|(_, &n)| n > 0)
        .map(|((y, x), _)| (x, y))
        .collect();
    let model = LayerModel {
        layers: &p.layers,
        regions: vec![],
    };
    let scans = r.probe_pixels(&chosen, 2048, &model).unwrap();
    for (&(x, y), scan) in chosen.iter().zip(&scans) {
        let n = h.samples[[y, x]] as f64;
        let bound = scan.variation / n + scan.variation / high as f64 + 1e-12;
        let err = (0..3)
            .map(|k| (h.rgb[k][[y, x]] - truth[k][[y, x]]).powi(2))
            .sum::<f64>()
            / 3.0;
        assert!(
            err.sqrt() <= bound,
            "pixel ({x}, {y}): error {:.5} past the bound {bound:.5} (N = {n})",
            err.sqrt()
        );
    }
    // The pixels kept from the paper's method were predicted within the tolerance: in RMS they are.
    let kept = h.samples.mapv(|n| n == 0);
    let (kept_rmse, _) = blurlab::metrics::masked_rmse(&h.rgb, &truth, &kept);
    assert!(kept_rmse <= tolerance, "kept pixels' RMSE {kept_rmse:.5}");
    let (e_paper, e_hybrid) = (rmse(&p.merged.rgb, &truth), rmse(&h.rgb, &truth));
    assert!(
        e_hybrid < e_paper / 4.0,
        "hybrid {e_hybrid:.5} against the paper's {e_paper:.5}"
    );
    // The prediction ranks pixels as the true error does.
    let true_error = error_map(&p.merged.rgb, &truth);
    let rho = spearman(h.prediction.error.as_slice().unwrap(), true_error.as_slice().unwrap());
    let (recall, _, _, _) = detection(&h.prediction.error, &true_error, tolerance);
    assert!(rho > 0.5 && recall > 0.5, "Spearman {rho:.3}, recall {recall:.3}");
}

/// At 640 px the red ball of `crossing`, coming towards the camera, grows by about 29 px over the
/// exposure, and stage 2 blurs it in regions, each along its own path; where neighbouring regions'
/// paths part, the seam between them cracks and the background shows through (errors up to 0.34).
/// The prediction moves each region along its own path, as stage 2 does, so it must see every such
/// pixel: none whose true error exceeds 0.15 may be kept at a tolerance of 0.01. The reference's
/// own error is within `V/N`, under 0.04 for a pixel whose radiance crosses a silhouette twice
/// (`V ≤ 2`) at N = 64, so those pixels truly err by more than 0.11.
#[test]
fn seams_where_regions_part_are_predicted() {
    let s = sized("crossing", 640);
    let p = stages(&s, &Settings::default()).unwrap();
    assert!(p.reports.iter().any(|r| r.paths.len() > 1), "the red ball is split");
    let truth = Renderer::new(&s).render_reference(64, 21).unwrap();
    let true_error = error_map(&p.merged.rgb, &truth);
    let predicted = predict(&s, &p, blurlab::blur::DEFAULT_PROBES, Some(0.01)).unwrap();
    let large: Vec<((usize, usize), f64)> = true_error
        .indexed_iter()
        .filter(|(_, &e)| e > 0.15)
        .map(|(ix, &e)| (ix, e))
        .collect();
    let missed: Vec<_> = large.iter().filter(|(ix, _)| predicted.error[*ix] <= 0.01).collect();
    assert!(large.len() > 100, "{} pixels err by more than 0.15", large.len());
    assert!(
        missed.is_empty(),
        "{} of {} missed, e.g. {:?}",
        missed.len(),
        large.len(),
        &missed[..missed.len().min(5)]
    );
}

/// Issue 12's target on the quick case of the report: the prediction finds at least 90 % of the
/// pixels of `fig7` at 160 px whose true error (against the report's reference, N = 1024) exceeds
/// the tolerance 0.01. Before the probes' estimate was widened by its own sampling error
/// (THEORY §6.7) it found 89.2 %: the misses were moving shadows' edges, predicted just below.
#[test]
fn the_prediction_finds_nine_in_ten_of_fig7s_errors() {
    let s = sized("fig7", 160);
    let p = stages(&s, &Settings::default()).unwrap();
    let truth = Renderer::new(&s).render_reference(1024, 1_000_003).unwrap();
    let true_error = error_map(&p.merged.rgb, &truth);
    let predicted = predict(&s, &p, blurlab::blur::DEFAULT_PROBES, Some(0.01)).unwrap();
    let (recall, precision, real, flagged) = detection(&predicted.error, &true_error, 0.01);
    assert!(
        recall >= 0.9,
        "recall {recall:.3} of {real} (precision {precision:.3} of {flagged})"
    );
}

#[test]
fn prediction_refuses_bad_probe_counts() {
    let s = sized("crossing", 16);
    let p = stages(&s, &Settings::default()).unwrap();
    for k in [0, blurlab::blur::MAX_PROBES + 1] {
        let e = predict(&s, &p, k, None).unwrap_err().to_string();
        assert!(e.contains("probes"), "{e}");
    }
    let e = hybrid(&s, &p, &HybridOptions::at(-1.0)).unwrap_err().to_string();
    assert!(e.contains("pixel-error"), "{e}");
}

/// A ball left of the frame moving towards a mirror, seen by a camera at the origin looking down
/// −z: the frame shows only its mirror image, which moves outwards while the ball's own image
/// path (were it in the frame) runs inwards.
const MIRROR: &str = r#"
background = [0.1, 0.1, 0.1]
shutter = { kind = "box", start = 0.0, length = 1.0 }
[camera]
position = [0.0, 0.0, 0.0]
look-at = [0.0, 0.0, -1.0]
fov = 50
width = 80
height = 60
samples = 3
[[lights]]
position = [0.0, 4.0, 2.0]
colour = [1.0, 1.0, 1.0]
[[objects]]
name = "mirror"
shape = { kind = "plane", point = [0.0, 0.0, -6.0], normal = [0.0, 0.0, 1.0] }
material = { colour = [0.0, 0.0, 0.0], ambient = 0.0, diffuse = 0.0, specular = 0.0, exponent = 1, reflection = 1.0, transmission = 0.0, ior = 1.0 }
[[objects]]
name = "ball"
shape = { kind = "sphere", centre = [-3.0, 0.3, -2.0], radius = 0.6 }
material = { colour = [0.9, 0.3, 0.2], ambient = 0.2, diffuse = 0.8, specular = 0.0, exponent = 1, reflection = 0.0, transmission = 0.0, ior = 1.0 }
motion = { kind = "linear", velocity = [0.0, 0.2, -1.0] }
"#;

#[test]
fn a_planar_mirrors_image_path_is_the_reflected_points_projection() {
    let s = Scene::parse(MIRROR, Path::new("mirror.toml")).unwrap();
    let camera = blurlab::render::Projector::new(&s);
    let (path, _) = camera.image_path_in(1, Some(0), 16).unwrap().unwrap();
    // Closed form: the ball's centre c(t) = c₀ + v t reflected in z = −6 is (x, y, −12 − z);
    // a pinhole at the origin looking down −z puts (X, Y, Z) at column W/2 (1 + X/(−Z)/(a·h)),
    // row H/2 (1 − Y/(−Z)/h), h = tan(fov/2), a = W/H.
    let (w, hgt, half) = (80.0, 60.0, (25f64).to_radians().tan());
    for &[t, x, y] in &path {
        let c = [-3.0, 0.3 + 0.2 * t, -2.0 - t];
        let image = [c[0], c[1], -12.0 - c[2]];
        let depth = -image[2];
        let col = w / 2.0 * (1.0 + image[0] / depth / (half * w / hgt));
        let row = hgt / 2.0 * (1.0 - image[1] / depth / half);
        assert!(
            (x - col).abs() < 1e-9 && (y - row).abs() < 1e-9,
            "t = {t}: ({x}, {y}) against ({col}, {row})"
        );
    }
    // Stage 1 puts the ball's mirror image in its own layer, blurred along that path.
    let p = stages(&s, &Settings::default()).unwrap();
    let mirrored = p
        .layers
        .iter()
        .find(|l| l.mirror == Some(0))
        .expect("a mirror-image layer");
    assert_eq!(mirrored.object, Some(1));
    assert!(mirrored.gain[0].iter().any(|&v| v > 0.0));
    assert!(mirrored.coverage.iter().all(|&c| c == 0.0));
    assert!(p.reports.iter().any(|r| r.name == "ball in mirror"));
}

#[test]
fn mirror_images_follow_the_reflected_path_in_the_image() {
    // Only the ball's mirror image is in the frame. Blurred along the reflected path it matches
    // the reference far better than blurred along the ball's own path, which runs the other way.
    use blurlab::blur::{blur_layer, merge};
    let s = Scene::parse(MIRROR, Path::new("mirror.toml")).unwrap();
    let settings = Settings::default();
    let p = stages(&s, &settings).unwrap();
    let truth = Renderer::new(&s).render_reference(256, 3).unwrap();
    let camera = blurlab::render::Projector::new(&s);
    let image = p.layers.iter().position(|l| l.mirror == Some(0)).unwrap();
    let blurred = |layer: &blurlab::render::Layer| blur_layer(&camera, &s, layer, &settings).unwrap().0;
    let along_own_path = blurlab::render::Layer {
        mirror: None,
        ..p.layers[image].clone()
    };
    let merged_with = |variant: blurlab::blur::Blurred| {
        let mut moving: Vec<_> = p.layers[1..].iter().map(&blurred).collect();
        moving[image - 1] = variant;
        merge(&blurred(&p.layers[0]), &moving).rgb
    };
    let exact = merged_with(blurred(&p.layers[image]));
    let direct = merged_with(blurred(&along_own_path));
    // Where either version puts the image, or the reference differs from the still mirror.
    let (h, w) = truth[0].dim();
    let still = &p.layers[0].rgb;
    let mask = ndarray::Array2::from_shape_fn((h, w), |(y, x)| {
        (0..3).any(|k| {
            (exact[k][[y, x]] - still[k][[y, x]]).abs() > 1e-3 || (direct[k][[y, x]] - still[k][[y, x]]).abs() > 1e-3
        })
    });
    assert!(mask.iter().filter(|&&m| m).count() > 20, "the mirror image has pixels");
    let (e_exact, _) = blurlab::metrics::masked_rmse(&exact, &truth, &mask);
    let (e_direct, _) = blurlab::metrics::masked_rmse(&direct, &truth, &mask);
    eprintln!("mirror image RMSE: reflected path {e_exact:.5}, own path {e_direct:.5}");
    assert!(
        e_exact < e_direct / 4.0,
        "reflected path {e_exact:.5}, own path {e_direct:.5}"
    );
}

#[test]
fn the_velocity_buffer_blur_keeps_a_still_scene_and_blurs_a_moving_one() {
    use blurlab_lab::vector_blur::vector_blur;
    let still = sized("whitted", 48);
    let b = Renderer::new(&still).velocity_buffer().unwrap();
    assert!(b.velocity.iter().all(|v| v.iter().all(|&x| x == 0.0)));
    assert_eq!(vector_blur(&b), b.rgb, "nothing moves, nothing changes");
    // The disc moves uniformly along x over black. Where every sample a pixel can take lies on the
    // uniformly lit disc, the weighted mean is the disc's own colour, exactly; elsewhere the
    // filter spreads the disc along its velocity, nearer the exposure than the sharp image it
    // starts from (the filter is plausible, not exact: the speed-against-error report measures
    // how far off it is).
    let mut disc = sized("disc", 80);
    disc.objects[0].motion = Some(blurlab::scene::Motion::Linear {
        velocity: [0.5, 0.0, 0.0],
    });
    let r = Renderer::new(&disc);
    let b = r.velocity_buffer().unwrap();
    let speed = b.velocity[0].iter().fold(0.0f64, |a, &v| a.max(v.abs()));
    assert!(speed > 1.0, "the disc's half-exposure speed {speed} px");
    let out = vector_blur(&b);
    let reach = speed.ceil() as usize + 2;
    let (h, w) = b.depth.dim();
    let mut inside = 0;
    for y in reach..h - reach {
        for x in reach..w - reach {
            // The disc moves along x, so every velocity here is horizontal.
            let all_disc = (x - reach..=x + reach).all(|xx| b.depth[[y, xx]].is_finite());
            if all_disc {
                inside += 1;
                for (o, i) in out.iter().zip(&b.rgb) {
                    assert!((o[[y, x]] - i[[y, x]]).abs() < 1e-12, "({x}, {y})");
                }
            }
        }
    }
    assert!(inside > 0, "the disc has an interior wider than its blur");
    let truth = r.render_reference(64, 11).unwrap();
    let (blurred, sharp) = (rmse(&out, &truth), rmse(&b.rgb, &truth));
    assert!(
        blurred < sharp,
        "vector blur {blurred:.4} against the sharp image's {sharp:.4}"
    );
}
