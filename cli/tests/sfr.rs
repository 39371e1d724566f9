//! The slanted-edge estimator on edges whose SFR is known in closed form (the bare pixel,
//! uniform motion, a triangle, vibration, acceleration from rest, defocus discs): each pixel of
//! the synthetic picture is the exact area integral of a blurred straight edge (no sampling), so
//! the truth is `|L̂(f)|·|sinc(f cos θ)·sinc(f sin θ)|` along the normal (the blur's LSF and the
//! pixel square projected onto the normal). Each test asserts the limit derived in THEORY §9:
//! the aliases of the 4× bins (summed from the closed form), the window's bound the estimator
//! reports, its interpolation's (its largest gap with the ESF's curvature), and the smear of its
//! slope error, at every frequency up to 1 cycle per pixel, and MTF50 within what those allow.

mod common;

use blurlab::chart::EdgeBlur;
use blurlab::numeric::sinc;
use blurlab::sfr::{measure, Roi, SfrOptions, OVERSAMPLING};
use common::edge_picture;

/// The true SFR along the normal at `f`.
fn truth(f: f64, angle: f64, blur: EdgeBlur) -> f64 {
    let (c, s) = (angle.to_radians().cos(), angle.to_radians().sin());
    blur.transfer(f) * (sinc(f * c) * sinc(f * s)).abs()
}

/// The aliases of the 4× bins at horizontal frequency `fh` (THEORY §9): the binned ESF's
/// spectrum repeats every 1/Δ, each image weighted by the bin's box and by `fh/(fh + m/Δ)`
/// (the difference is of the ESF, the truth is of its derivative), summed far enough that the
/// rest is below 1e-6.
fn alias(fh: f64, angle: f64, blur: EdgeBlur) -> f64 {
    let delta = 1.0 / OVERSAMPLING as f64;
    let c = angle.to_radians().cos();
    let box_at = |f: f64| sinc(f * delta).abs();
    let mut sum = 0.0;
    for m in 1..=4000 {
        for sign in [-1.0, 1.0] {
            let g = fh + sign * m as f64 / delta;
            sum += truth(g / c, angle, blur) * box_at(g) / box_at(fh) * (fh / g).abs();
        }
    }
    sum + 1e-6
}

/// The ESF across the edge with the pixel square, at normal distance `u` from it (the value of
/// a pixel whose centre is there): the picture's own integral.
fn pixel_esf(u: f64, angle: f64, blur: EdgeBlur) -> f64 {
    let (a, b) = (angle.to_radians().cos(), -angle.to_radians().sin());
    let s0 = u - (a + b) / 2.0;
    let g = |s: f64| blur.esf2(s);
    (g(s0 + a + b) - g(s0 + a) - g(s0 + b) + g(s0)) / (a * b)
}

/// `Σⱼ sup|E''|` over quarter-pixel bins of horizontal distance, each widened by a bin on both
/// sides (so any bin phase and the interpolation's gaps are covered): what the interpolation
/// error `gap²/8 · sup|E''|` sums to over the bins, per unit `gap²/8`.
fn curvature_sum(angle: f64, blur: EdgeBlur) -> f64 {
    let c = angle.to_radians().cos();
    let delta = 1.0 / OVERSAMPLING as f64;
    let step = 1e-3;
    let second = |d: f64| {
        let u = d * c;
        c * c * (pixel_esf(u + step, angle, blur) - 2.0 * pixel_esf(u, angle, blur) + pixel_esf(u - step, angle, blur))
            / (step * step)
    };
    let reach = blur.reach() + 2.0;
    let bins = (reach / c / delta).ceil() as i64 + 2;
    (-bins..bins)
        .map(|k| {
            let (lo, hi) = ((k - 1) as f64 * delta, (k + 2) as f64 * delta);
            (0..=60)
                .map(|i| second(lo + (hi - lo) * i as f64 / 60.0).abs())
                .fold(0.0, f64::max)
        })
        .sum()
}

/// The derived limit on `|measured − truth|` at normal frequency `f` (THEORY §9): the aliases,
/// the window's bound the estimator reports and the interpolation's (each moves the DFT at `f`
/// and at 0, hence `1 + T`, and is divided by the corrections), and the smear of the slope
/// error over the rows used.
fn limit(f: f64, angle: f64, blur: EdgeBlur, sfr: &blurlab::sfr::Sfr, slope_error: f64, curvature: f64) -> f64 {
    let fh = f * angle.to_radians().cos();
    let delta = 1.0 / OVERSAMPLING as f64;
    let correction = (sinc(2.0 * fh * delta) * sinc(fh * delta)).abs();
    let t = truth(f, angle, blur);
    let smear = 1.0 - sinc(fh * slope_error * sfr.rows as f64);
    let interpolation = sfr.max_gap.powi(2) / 8.0 * curvature / (1.0 - sfr.window_bound);
    alias(fh, angle, blur) + (1.0 + t) * (sfr.window_bound + interpolation) / correction + smear * t + 1e-9
}

/// Measures the edge and checks every frequency up to 1 cycle/pixel, and MTF50, against the
/// derived limits; returns the largest error, the MTF50 error (relative) and the limit at 0.5
/// cycles per pixel.
fn check(w: usize, h: usize, angle: f64, blur: EdgeBlur) -> (f64, f64, f64) {
    let picture = edge_picture(w, h, angle, blur);
    let sfr = measure(&picture, Roi::whole(w, h), SfrOptions::default()).unwrap();
    assert!(
        (sfr.angle_deg - angle).abs() < 0.05,
        "{angle}°: measured {}°",
        sfr.angle_deg
    );
    let slope_error = (sfr.angle_deg.to_radians().tan() - angle.to_radians().tan()).abs();
    let curvature = curvature_sum(angle, blur);
    let mut worst: f64 = 0.0;
    for p in sfr.points.iter().filter(|p| p.frequency <= 1.0) {
        let t = truth(p.frequency, angle, blur);
        let err = (p.sfr - t).abs();
        let bound = limit(p.frequency, angle, blur, &sfr, slope_error, curvature);
        assert!(
            err <= bound,
            "{angle}° {blur:?} at {:.3} c/px: measured {:.6}, truth {t:.6}, error {err:.2e} > limit {bound:.2e} (window {:.1e}, gap {:.3})",
            p.frequency, p.sfr, sfr.window_bound, sfr.max_gap
        );
        worst = worst.max(err);
    }
    // MTF50: a curve within ±ε of T crosses 0.5 where T is within ε of 0.5, so the crossing is
    // within ε / min|T'| of the true one, the slope taken over that interval.
    let true50 = bisect(|f| truth(f, angle, blur) - 0.5, 0.0, 1.0);
    let eps = limit(true50, angle, blur, &sfr, slope_error, curvature);
    let d = 1e-4;
    let slope_at = |f: f64| ((truth(f + d, angle, blur) - truth(f - d, angle, blur)) / (2.0 * d)).abs();
    let reach = 2.0 * eps / slope_at(true50);
    let min_slope = (0..=20)
        .map(|i| slope_at(true50 - reach + reach * i as f64 / 10.0))
        .fold(f64::INFINITY, f64::min);
    let mtf50 = sfr.mtf50().unwrap();
    // The crossing is interpolated linearly between points `h` apart: a chord departs from the
    // curve by at most max|T''|·h²/8, which moves the crossing by that over the slope.
    let h = sfr.points[1].frequency - sfr.points[0].frequency;
    let bend = (0..=40)
        .map(|i| true50 - 2.0 * h + h * i as f64 / 10.0)
        .map(|f| {
            ((truth(f + d, angle, blur) - 2.0 * truth(f, angle, blur) + truth(f - d, angle, blur)) / (d * d)).abs()
        })
        .fold(0.0, f64::max);
    assert!(
        (mtf50 - true50).abs() <= (eps + bend * h * h / 8.0) / min_slope,
        "{angle}° {blur:?}: MTF50 {mtf50:.4} against {true50:.4}"
    );
    (
        worst,
        (mtf50 - true50).abs() / true50,
        limit(0.5, angle, blur, &sfr, slope_error, curvature),
    )
}

/// A root of `f` in `[a, b]` where it changes sign once.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if (f(m) > 0.0) == (f(a) > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

#[test]
fn the_pixel_box_alone_is_measured_within_its_derived_limit() {
    for angle in [2.5, 5.0, 10.0, 20.0] {
        let (worst, mtf50, bins) = check(64, 128, angle, EdgeBlur::BSpline { order: 0, width: 1.0 });
        eprintln!(
            "pixel box, {angle}°: largest error {worst:.2e}, MTF50 off by {:.3} %, limit at 0.5 c/px {bins:.2e}",
            mtf50 * 100.0
        );
    }
}

#[test]
fn motion_blurred_edges_are_measured_within_their_derived_limits() {
    for (blur, angle) in [
        (EdgeBlur::BSpline { order: 1, width: 3.0 }, 5.0),
        (EdgeBlur::BSpline { order: 1, width: 8.0 }, 10.0),
        (EdgeBlur::BSpline { order: 2, width: 2.5 }, 3.0),
        (EdgeBlur::BSpline { order: 2, width: 4.0 }, 20.0),
    ] {
        let (worst, mtf50, bins) = check(96, 160, angle, blur);
        eprintln!(
            "{blur:?}, {angle}°: largest error {worst:.2e}, MTF50 off by {:.3} %, limit at 0.5 c/px {bins:.2e}",
            mtf50 * 100.0
        );
    }
}

/// With noise (uniform, σ = 0.02 of the contrast, 20 seeds): every measurement stays within
/// the derived limit plus 5 of its own reported standard deviations, and where the SFR is well
/// above its noise (≥ 10 deviations, where the first-order propagation holds; nearer the noise
/// floor |F| is Rician and spreads less) the reported deviation agrees with the spread over the
/// seeds within the 99.9 % chi-square interval of a 20-sample standard deviation.
#[test]
fn noise_is_reported_and_stays_within_its_interval() {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    let (w, h, angle) = (64, 128, 5.0);
    let blur = EdgeBlur::BSpline { order: 1, width: 3.0 };
    let clean = edge_picture(w, h, angle, blur);
    let amplitude = 0.02 * 12f64.sqrt(); // uniform on ±a/2 has σ = a/√12
    let seeds = 20;
    let runs: Vec<blurlab::sfr::Sfr> = (0..seeds)
        .map(|seed| {
            let noise = blurlab::numeric::uniform_noise(w, h, 1000 + seed);
            let noisy = &clean + &noise.mapv(|u| (u - 0.5) * amplitude);
            measure(&noisy, Roi::whole(w, h), SfrOptions::default()).unwrap()
        })
        .collect();
    let curvature = curvature_sum(angle, blur);
    let chi = ChiSquared::new((seeds - 1) as f64).unwrap();
    let (lo, hi) = (
        (chi.inverse_cdf(0.0005) / (seeds - 1) as f64).sqrt(),
        (chi.inverse_cdf(0.9995) / (seeds - 1) as f64).sqrt(),
    );
    for (i, p) in runs[0]
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.frequency > 0.05 && p.frequency <= 1.0)
    {
        let values: Vec<f64> = runs.iter().map(|r| r.points[i].sfr).collect();
        let mean = values.iter().sum::<f64>() / seeds as f64;
        let spread = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (seeds - 1) as f64).sqrt();
        let reported = runs.iter().map(|r| r.points[i].noise_sd).sum::<f64>() / seeds as f64;
        let ratio = spread / reported;
        let t = truth(p.frequency, angle, blur);
        assert!(t < 10.0 * reported || (ratio > lo && ratio < hi), "at {:.3} c/px the spread {spread:.2e} is {ratio:.2}× the reported {reported:.2e} (interval {lo:.2}…{hi:.2})", p.frequency);
        for r in &runs {
            let slope_error = (r.angle_deg.to_radians().tan() - angle.to_radians().tan()).abs();
            let bound = limit(p.frequency, angle, blur, r, slope_error, curvature) + 5.0 * r.points[i].noise_sd;
            let err = (r.points[i].sfr - t).abs();
            assert!(err <= bound, "{err:.2e} > {bound:.2e} at {:.3} c/px", p.frequency);
        }
    }
    assert!((runs[0].noise - 0.02).abs() < 0.002, "noise estimate {}", runs[0].noise);
}

#[test]
fn vibration_acceleration_and_defocus_are_measured_within_their_derived_limits() {
    let report = |name: &str, angle: f64, (worst, mtf50, bound): (f64, f64, f64)| {
        eprintln!(
            "{name}, {angle}°: largest error {worst:.2e}, MTF50 off by {:.3} %, limit at 0.5 c/px {bound:.2e}",
            mtf50 * 100.0
        );
    };
    report(
        "harmonic A = 2",
        7.0,
        check(96, 160, 7.0, EdgeBlur::Harmonic { amplitude: 2.0 }),
    );
    report(
        "acceleration from rest, L = 6",
        4.0,
        check(96, 160, 4.0, EdgeBlur::Accel { length: 6.0 }),
    );
    report(
        "defocus disc R = 2.5",
        12.0,
        check(96, 160, 12.0, EdgeBlur::Disc { radius: 2.5 }),
    );
    report(
        "defocus disc R = 1",
        3.0,
        check(64, 128, 3.0, EdgeBlur::Disc { radius: 1.0 }),
    );
}

/// A horizontal edge is the vertical one transposed: measured transposed, the same numbers.
#[test]
fn a_horizontal_edge_is_measured_as_its_transpose() {
    let blur = EdgeBlur::BSpline { order: 1, width: 3.0 };
    let vertical = edge_picture(64, 128, 5.0, blur);
    let horizontal = vertical.t().to_owned();
    let a = measure(&vertical, Roi::whole(64, 128), SfrOptions::default()).unwrap();
    let b = measure(&horizontal, Roi::whole(128, 64), SfrOptions::default()).unwrap();
    assert!(!a.horizontal && b.horizontal);
    assert_eq!(a.points, b.points);
}

/// A quadratic fit of a straight edge finds no curvature, and moves each sample by at most
/// `δ = max|x₂(y) − x₁(y)|` over the rows; a shift of δ changes a DFT term's phase by at most
/// `2πf_h δ`, so the curves differ by at most `2πf_h δ (1 + T)` relative to the DC, divided by
/// the corrections.
#[test]
fn a_quadratic_fit_of_a_straight_edge_agrees_with_the_line() {
    let (w, h, angle) = (64, 128, 10.0);
    let blur = EdgeBlur::BSpline { order: 1, width: 3.0 };
    let picture = edge_picture(w, h, angle, blur);
    let line = measure(&picture, Roi::whole(w, h), SfrOptions { degree: 1 }).unwrap();
    let quad = measure(&picture, Roi::whole(w, h), SfrOptions { degree: 2 }).unwrap();
    assert_eq!(quad.edge.coeffs.len(), 3);
    let shift = (0..h)
        .map(|j| (quad.edge.at(j as f64 + 0.5) - line.edge.at(j as f64 + 0.5)).abs())
        .fold(0.0, f64::max);
    assert!(
        quad.edge.coeffs[2].abs() < 1e-6 && shift < 1e-3,
        "curvature {}, shift {shift}",
        quad.edge.coeffs[2]
    );
    let c = angle.to_radians().cos();
    for (p, q) in line.points.iter().zip(&quad.points).filter(|(p, _)| p.frequency <= 1.0) {
        let fh = p.frequency * c;
        let correction = sinc(2.0 * fh / OVERSAMPLING as f64) * sinc(fh / OVERSAMPLING as f64);
        let bound =
            2.0 * std::f64::consts::PI * fh * shift * (1.0 + p.sfr) / (1.0 - line.window_bound) / correction + 1e-12;
        assert!(
            (p.sfr - q.sfr).abs() <= bound,
            "{:.3}: {} against {} (bound {bound:.1e})",
            p.frequency,
            p.sfr,
            q.sfr
        );
    }
}
