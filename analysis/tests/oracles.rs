//! Tests that need the lab's oracles: the `disc` scene's closed-form exposure (against the paper's
//! method and the reference) and confidence intervals of seeded measurements (the reference's
//! convergence, stage 2 on a moving camera and a lens).

use blurlab::metrics::max_abs_diff;
use blurlab::render::Renderer;
use blurlab::scene::Scene;
use ndarray::Array2;
use std::path::Path;

/// The built-in `moving` scene at `w × h`.
fn moving_scene(w: u32, h: u32) -> Scene {
    let mut s = Scene::builtin("moving").unwrap();
    s.camera.width = w;
    s.camera.height = h;
    s
}

#[test]
fn the_paper_method_meets_the_reference_on_the_disc_within_the_derived_bound() {
    // `disc`: one object, no occlusion change, uniform horizontal image motion of L pixels, one
    // sample per pixel. Along a pixel row the disc is an interval; the reference at a pixel is
    // the time fraction its centre spends inside, the paper's method sums kernel cells K_k
    // times the instantaneous image at integer offsets. They differ only in the (at most two)
    // cells holding an end of the interval, each by at most max K_k ≤ 1/L (box shutter, uniform
    // speed): |paper − exact| ≤ 2/L. The reference is within 2/N of exact (stratified time
    // samples, see the renderer tests), and the planner's FFT tolerance adds 5e-6.
    let s = Scene::load_or_builtin(Path::new("disc")).unwrap();
    let p = blurlab::pipeline::stages(&s, &blurlab::blur::Settings::default()).unwrap();
    let l = p.reports[1].travel;
    assert_eq!(p.reports[1].regions, 1, "one PSF: the disc's motion is space-invariant");
    let n = 64;
    let reference = blurlab::render::Renderer::new(&s).render_reference(n, 5).unwrap();
    let bound = 2.0 / l + 2.0 / n as f64 + 5e-6;
    let worst = |img: &[Array2<f64>]| max_abs_diff(img[0].iter(), reference[0].iter());
    let paper = worst(&p.merged.rgb);
    assert!(paper <= bound, "paper's method off by {paper} > {bound} (L = {l} px)");
    // Against the closed form itself (the chord of the image circle through each pixel centre,
    // over the motion length): the same argument without the reference's 2/N.
    let exact = blurlab_lab::closed_form::disc_exposure(&s, 1).expect("the disc scene has a closed form");
    let closed = max_abs_diff(p.merged.rgb[0].iter(), exact.iter());
    assert!(
        closed <= 2.0 / l + 5e-6,
        "against the closed form: {closed} > {}",
        2.0 / l
    );
    // The bound has teeth: not blurring at all is far outside it.
    assert!(worst(&p.instantaneous) > 4.0 * bound);
    // And the paper's method conserves the disc's light (black background, the disc inside the
    // frame throughout): Σ out = Σw · Σ in, where every output is within the planner's budget
    // (tolerance × the band's peak, whichever engine it picks), Σw = 1 within the PSF's L1
    // bound, and the two sums here add γ_N of their totals.
    let e0: f64 = p.instantaneous[0].sum();
    let e1: f64 = p.merged.rgb[0].sum();
    let cells = p.instantaneous[0].len() as f64;
    let peak = p.instantaneous[0].iter().cloned().fold(0.0, f64::max);
    let settings = blurlab::blur::Settings::default();
    let gamma = cells * f64::EPSILON / 2.0 / (1.0 - cells * f64::EPSILON / 2.0);
    let slack = cells * settings.relative_error * peak + 1e-12 * e0 + gamma * (e0 + e1);
    assert!(
        (e0 - e1).abs() <= slack,
        "{e0} vs {e1}: {:e} > {slack:e}",
        (e0 - e1).abs()
    );
}

#[test]
fn a_moving_camera_and_a_lens_blur_the_stationary_layer() {
    // Whitted's still life: nothing moves but the camera, so only the stationary layer is
    // blurred, by regions (parallax makes it space-variant), and the paper's method lands
    // nearer the reference than the instantaneous image does. Then the same with a thin lens
    // focused behind the balls (layered depth of field by circle-of-confusion slices).
    let base = || {
        let mut s = Scene::load_or_builtin(Path::new("whitted")).unwrap();
        s.camera.width = 96;
        s.camera.height = 72;
        s.camera.samples = 3;
        s
    };
    let mut pan = base();
    pan.camera.motion = Some(blurlab::scene::Motion::Rotation {
        axis: [0.0, 1.0, 0.0],
        centre: pan.camera.position,
        speed: 8.0,
    });
    let mut lens = base();
    lens.camera.lens = Some(blurlab::scene::Lens {
        focal_length: 0.4,
        f_number: 2.0,
        focus_distance: 8.0,
    });
    for s in [pan, lens] {
        let p = blurlab::pipeline::stages(&s, &blurlab::blur::Settings::default()).unwrap();
        assert_eq!(p.reports.len(), 1);
        assert!(p.reports[0].regions > 1, "{:?}", p.reports[0]);
        // "Nearer the truth" beyond the reference's own noise: against a seeded reference the
        // measured MSE is the true MSE plus the reference's variance (independent of both
        // images), so the per-seed difference e_instant² − e_paper² estimates the true one
        // without bias; its mean's 99.9 % Student-t interval over 8 seeds must lie above 0.
        let renderer = blurlab::render::Renderer::new(&s);
        let (mut gains, mut ratios) = (vec![], vec![]);
        for seed in 0..8 {
            let reference = renderer.render_reference(16, seed).unwrap();
            let e_paper = blurlab::metrics::rmse(&p.merged.rgb, &reference);
            let e_instant = blurlab::metrics::rmse(&p.instantaneous, &reference);
            gains.push(e_instant.powi(2) - e_paper.powi(2));
            ratios.push(e_paper / e_instant);
        }
        let gain = blurlab_lab::stats::MeanInterval::of(&gains, 0.999).unwrap();
        assert!(
            gain.bounds().0 > 0.0,
            "no gain beyond the reference's noise: {gain:?}, e_paper/e_instant {ratios:?}"
        );
        eprintln!("e_paper / e_instant per seed: {ratios:.3?}");
    }
}

#[test]
fn disc_reference_matches_its_closed_form_within_the_stratification_bound() {
    // The `disc` scene: radiance 1 inside a disc moving uniformly parallel to the image plane,
    // 0 outside. Its image is a circle moving at constant image speed, so at each sub-pixel
    // sample point the time inside the disc is one interval with a closed form (the chord of
    // the circle along the motion), and a stratified estimate with N time samples is off by at
    // most 2/N (only the two strata holding the interval's ends are inexact, each by ≤ 1/N).
    let mut s = Scene::load_or_builtin(Path::new("disc")).unwrap();
    s.camera.width = 80;
    s.camera.height = 60;
    s.camera.samples = 2;
    let r = Renderer::new(&s);
    let exact = blurlab_lab::closed_form::disc_exposure(&s, 2).expect("the disc scene has a closed form");
    for nt in [4u32, 16, 64] {
        let img = r.render_reference(nt, 11).unwrap();
        let mut worst = 0.0f64;
        for j in 0..60 {
            for i in 0..80 {
                worst = worst.max((img[0][[j, i]] - exact[[j, i]]).abs());
            }
        }
        let bound = 2.0 / nt as f64;
        assert!(worst <= bound + 1e-9, "N = {nt}: {worst} > {bound}");
        assert!(worst > 0.0);
    }
}

#[test]
fn reference_converges_at_the_stratified_rate() {
    // Per pixel the integrand is piecewise smooth in time with a few jumps (an edge passing the
    // pixel). With jittered stratification each smooth stratum contributes variance O(N⁻⁴)
    // (N⁻³ in all: RMS N^{-3/2}), but the stratum holding a jump J contributes J² p(1−p)/N²
    // (p: where in the stratum the jump falls), so edge pixels converge as N⁻¹ and smooth ones
    // as N^{-3/2}: the image's RMSE² = A N⁻² + B N⁻³ with A, B ≥ 0, whose exponent between
    // N = 4 and N = 64 lies in [1, 1.5] whatever the mix. The 1024-sample truth has its own
    // error, independent of the seeds', which lowers the fitted exponent by at most
    // ½ ln(1 + (e₁₀₂₄/e₆₄)²) / ln 16 with e₁₀₂₄/e₆₄ ≤ 64/1024 (the slower rate): 0.0014. The
    // exponent is fitted per seed; its mean's 99.9 % Student-t interval must meet that range.
    //
    // The derivation needs few jumps per pixel and exposure (at most one per stratum once N ≥ 4).
    // The scene's spinning box breaks that: its checkered faces turn through grazing angles,
    // where a ray's hit point sweeps many squares in one exposure, strata hold several jumps
    // and those pixels converge nearer N^{-1/2} (measured with it: exponent 0.87 ± 0.08, and
    // RMSE 1.7e-3 at N = 128 against 5.3e-4 without it). So the box is left out here: the
    // ball, its shadow and its reflection keep the assumption.
    let mut scene = moving_scene(32, 20);
    scene.objects.retain(|o| o.name != "spinning box");
    let r = Renderer::new(&scene);
    let truth = r.render_reference(1024, 99).unwrap();
    let rmse = |n: u32, seed: u64| blurlab::metrics::rmse(&r.render_reference(n, seed).unwrap(), &truth);
    let slopes: Vec<f64> = (0..8)
        .map(|seed| (rmse(4, seed) / rmse(64, seed)).ln() / 16f64.ln())
        .collect();
    let fit = blurlab_lab::stats::MeanInterval::of(&slopes, 0.999).unwrap();
    let (lo, hi) = fit.bounds();
    let bias = 0.5 * (1.0 + (64.0f64 / 1024.0).powi(2)).ln() / 16f64.ln();
    assert!(
        hi >= 1.0 - bias && lo <= 1.5,
        "fitted exponent {:.3} ± {:.3} (99.9 %) outside [1, 1.5]: {slopes:?}",
        fit.mean,
        fit.half_width
    );
    eprintln!(
        "reference convergence exponent {:.3} ± {:.3} (99.9 %, 8 seeds)",
        fit.mean, fit.half_width
    );
}

/// The `disc` scene with its velocity turned `angle_deg` in the image plane (same speed).
fn disc_turned(angle_deg: f64) -> Scene {
    let mut s = Scene::load_or_builtin(Path::new("disc")).unwrap();
    let (sin, cos) = angle_deg.to_radians().sin_cos();
    if let Some(blurlab::scene::Motion::Linear { velocity }) = &mut s.objects[0].motion {
        let speed = velocity[0].hypot(velocity[1]);
        *velocity = [speed * cos, speed * sin, 0.0];
    }
    s
}

/// THEORY §6.5's bound for a circle of radius `r` px moving uniformly by `d` px (image plane),
/// displacement 0 at a cell centre: `(2 w_p + [δ_c > 0]·(4√(R_d δ_c) + 4 c_p)) / L` (`R_d = r`),
/// with `w_p` the longest piece of the path in one cell, `c_p = |cos θ| + |sin θ|` the length of a
/// cell's projection onto the path's line, and `δ_c` the largest distance from that line of the
/// centre of a cell the path crosses (0 along an axis or a diagonal, where the path runs through
/// the centres).
fn oblique_bound(d: [f64; 2], r: f64) -> f64 {
    let l = d[0].hypot(d[1]);
    let u = [d[0] / l, d[1] / l];
    let w = 1.0 / u[0].abs().max(u[1].abs());
    let c = u[0].abs() + u[1].abs();
    // The cells the path crosses, walked in steps far below a cell: a piece shorter than a step
    // could be missed, and it would carry under 1e-4 / L of the kernel's mass.
    let steps = (l * 1e4).ceil() as usize;
    let delta = (0..=steps)
        .map(|i| {
            let s = l * i as f64 / steps as f64;
            let k = [(s * u[0]).round(), (s * u[1]).round()];
            (k[0] * u[1] - k[1] * u[0]).abs()
        })
        .fold(0.0, f64::max);
    let cross = if delta > 1e-9 {
        4.0 * (r * delta).sqrt() + 4.0 * c
    } else {
        0.0
    };
    (2.0 * w + cross) / l + 1e-4 / l
}

/// The paper's method against the disc's closed form at directions 0° … 45° (THEORY §6.5): the
/// nearest-cell error of a point-sampled silhouette grows off the axes, so `2/L` holds only where
/// the path runs through the cells' centres (0°, and 45° with its longer pieces); the bound for
/// any direction holds at every angle.
#[test]
fn the_disc_moving_in_any_direction_meets_the_direction_bound() {
    let mut over_old = vec![];
    for angle in [0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 20.0, 30.0, 45.0] {
        let s = disc_turned(angle);
        let (_, d, r, colour) = blurlab_lab::closed_form::disc_image(&s).unwrap();
        let l = d[0].hypot(d[1]);
        let p = blurlab::pipeline::stages(&s, &blurlab::blur::Settings::default()).unwrap();
        let exact = blurlab_lab::closed_form::disc_exposure(&s, 1).unwrap();
        let error = max_abs_diff(p.merged.rgb[0].iter(), exact.iter()) / colour;
        let bound = oblique_bound(d, r) + 5e-6;
        eprintln!(
            "{angle:>4}°: largest error {error:.4} (2/L = {:.4}, bound {bound:.4})",
            2.0 / l
        );
        assert!(error <= bound, "{angle}°: {error} > {bound}");
        if error > 2.0 / l + 5e-6 {
            over_old.push(angle);
        }
    }
    // The old claim, 2/L in every direction, fails off the axes.
    assert!(over_old.contains(&3.0), "{over_old:?}");
}
