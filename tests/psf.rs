//! Rasterised PSFs: closed-form cell integrals, energy, non-negativity, shift invariance, the
//! hard cases of THEORY §2.3, and convergence under supersampling at the predicted rate.

use blurlab::metrics::max_abs_diff;
use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options, Psf};
use blurlab::transfer::grid::{disc_area_quadrature, exact_weights};
use blurlab::transfer::Transfer;
use proptest::prelude::*;

fn build(specs: &[&str]) -> Psf {
    psf::build(&Model::from_specs(specs).unwrap(), &Options::default()).unwrap()
}

fn build_with(specs: &[&str], opts: Options) -> Psf {
    psf::build(&Model::from_specs(specs).unwrap(), &opts).unwrap()
}

/// Row 0 of a 1D PSF along x.
fn row(p: &Psf) -> Vec<f64> {
    assert_eq!(p.size().1, 1, "expected a single row");
    p.weights().row(0).to_vec()
}

fn max_gap(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    max_abs_diff(a.iter(), b)
}

/// Cell `n` of a 1D PSF covers displacements `[n − o, n + 1 − o]` (origin `o`).
fn cell_integrals(p: &Psf, cdf: impl Fn(f64) -> f64) -> Vec<f64> {
    let o = p.origin()[0];
    (0..p.size().0)
        .map(|n| cdf(n as f64 + 1.0 - o) - cdf(n as f64 - o))
        .collect()
}

#[test]
fn uniform_box_cell_integrals() {
    for (len, phase) in [(10.0, 0.5), (7.3, 0.1), (0.4, 0.9), (500.0, 0.25)] {
        let p = build_with(
            &[&format!("uniform:length={len}")],
            Options {
                phase: [phase, 0.5],
                ..Options::default()
            },
        );
        let cf = cell_integrals(&p, |x| (x / len).clamp(0.0, 1.0));
        assert!(max_gap(&row(&p), &cf) <= 1e-12, "length {len}");
    }
}

#[test]
fn acceleration_from_rest_cell_integrals() {
    // x(t) = L t² on [0, 1]: the time spent below x is √(x/L).
    for len in [40.0, 3.7, 0.6] {
        let p = build(&[&format!("accel:length={len}")]);
        let cf = cell_integrals(&p, |x| (x / len).clamp(0.0, 1.0).sqrt());
        assert!(max_gap(&row(&p), &cf) <= 1e-12, "length {len}");
        assert!(row(&p).iter().all(|w| w.is_finite()));
    }
}

#[test]
fn harmonic_whole_periods_cell_integrals() {
    // Over whole periods the time below x is 1/2 + asin(x/A)/π (arcsine law).
    for (a, periods, phase) in [(8.0, 4.0, 0.0), (2.5, 1.0, 0.0), (5.3, 3.0, 0.0)] {
        let p = build(&[&format!(
            "harmonic:amplitude={a},period={},phase={phase}",
            1.0 / periods
        )]);
        let cf = cell_integrals(&p, |x| 0.5 + (x / a).clamp(-1.0, 1.0).asin() / std::f64::consts::PI);
        assert!(max_gap(&row(&p), &cf) <= 1e-12, "A = {a}");
    }
}

#[test]
fn oblique_uniform_and_discs_match_independent_closed_forms() {
    for specs in [
        &["uniform:length=20,angle=30"][..],
        &["uniform:length=9,angle=-71"],
        &["accel:length=15,angle=120"],
        &["disc:radius=3"],
        &["disc:radius=30"],
        &["disc:radius=0.3"],
    ] {
        for phase in [[0.5, 0.5], [0.13, 0.91]] {
            let opts = Options {
                phase,
                ..Options::default()
            };
            let model = Model::from_specs(specs).unwrap();
            let p = psf::build(&model, &opts).unwrap();
            let t = Transfer::for_model(&model).unwrap();
            let w = exact_weights(&t, p.origin(), p.pitch(), p.size()).unwrap();
            let gap = max_abs_diff(w.iter(), p.weights());
            assert!(gap <= 1e-12, "{specs:?} {phase:?}: {gap:e}");
        }
    }
}

#[test]
fn disc_quadrature_against_elementary_areas() {
    // Whole disc, half disc, quarter disc.
    let r = 2.7;
    let pi = std::f64::consts::PI;
    assert!((disc_area_quadrature([0.0, 0.0], r, -5.0, 5.0, -5.0, 5.0) - pi * r * r).abs() < 1e-13);
    assert!((disc_area_quadrature([0.0, 0.0], r, 0.0, 5.0, -5.0, 5.0) - pi * r * r / 2.0).abs() < 1e-13);
    assert!((disc_area_quadrature([0.0, 0.0], r, 0.0, 5.0, 0.0, 5.0) - pi * r * r / 4.0).abs() < 1e-13);
    // Inscribed square.
    let h = r / 2f64.sqrt();
    assert!((disc_area_quadrature([0.0, 0.0], r, -h, h, -h, h) - 2.0 * r * r).abs() < 1e-13);
}

#[test]
fn still_path_is_a_delta() {
    for specs in [
        &["still"][..],
        &["uniform:length=0"],
        &["keyframes:points=[[0,3,4]]"],
        &["harmonic:amplitude=0,period=1"],
    ] {
        let p = build(specs);
        assert_eq!(p.size(), (1, 1), "{specs:?}");
        assert_eq!(p.weights()[[0, 0]], 1.0);
    }
}

#[test]
fn sub_pixel_paths_keep_their_position() {
    // 1e-6 px straddling a pixel edge: the split is (1 − φ)/L exactly (to rounding of φ).
    let len = 1e-6;
    let phase = 1.0 - 3e-7;
    let p = build_with(
        &[&format!("uniform:length={len}")],
        Options {
            phase: [phase, 0.5],
            ..Options::default()
        },
    );
    let w = row(&p);
    let expected = (1.0 - phase) / len;
    assert_eq!(w.len(), 2);
    // φ carries ~1e-16 absolute rounding, i.e. 1e-10 relative to L.
    assert!((w[0] - expected).abs() < 2.0 * f64::EPSILON / len, "{w:?}");
    assert!((w[0] + w[1] - 1.0).abs() < 1e-15);
}

#[test]
fn speed_zero_is_exact_at_start_turnaround_and_stops() {
    // Stop-and-go keyframes: 1/3 of the time at x = 2 (a stop), linear elsewhere.
    let p = build(&["keyframes:points=[[0,0,0],[0.3333333333333333,2,0],[0.6666666666666666,2,0],[1,4,0]]"]);
    let w = row(&p);
    let third = 1.0 / 3.0;
    // Cells: [-.5,.5): 0.25 of a segment, [.5,1.5): 0.5, [1.5,2.5): 0.25 + stop + 0.25, ...
    // Each moving segment covers 2 px in 1/3 of the time.
    let expected = [
        third * 0.25,
        third * 0.5,
        third * 0.25 + third + third * 0.25,
        third * 0.5,
        third * 0.25,
    ];
    assert!(max_gap(&w, &expected) < 1e-12, "{w:?}");
    // A turnaround half-period: the arcsine density is infinite at ±A, weights stay finite.
    let p = build(&["harmonic:amplitude=4.0,period=2"]);
    assert!(p.weights().iter().all(|w| w.is_finite() && *w >= 0.0));
    assert!(p.error_bound() < 1e-13);
}

#[test]
fn spline_stop_and_go_stays_still() {
    // Monotone cubic keyframes with a stop: no overshoot past the stop position.
    let p = build(&["spline:points=[[0,0,0],[0.4,6,0],[0.6,6,0],[1,12,0]]"]);
    let w = row(&p);
    // A stop of 0.2 time units at x = 6 puts ≥ 0.2 of the mass in the cell holding 6.
    let o = p.origin()[0];
    let cell = (o + 6.0).floor() as usize;
    assert!(w[cell] >= 0.2);
    // No mass beyond the end keyframes (no overshoot).
    assert_eq!(w.len(), 13);
}

#[test]
fn closed_loops_are_symmetric() {
    // A full circle of radius 5 whose centre is a pixel centre: weights share the square's symmetry.
    let p = build(&["arc:radius=5,sweep=360,start=180"]);
    let w = p.weights();
    let (nx, ny) = p.size();
    assert_eq!((nx, ny), (11, 11));
    for j in 0..ny {
        for i in 0..nx {
            for (a, b) in [
                (w[[j, i]], w[[j, nx - 1 - i]]),
                (w[[j, i]], w[[ny - 1 - j, i]]),
                (w[[j, i]], w[[i, j]]),
            ] {
                assert!((a - b).abs() < 1e-14, "({i}, {j})");
            }
        }
    }
    // A figure-of-eight (crossing itself): energy and sign still hold.
    let p = build(&[
        "sum:paths=[{kind=\"harmonic\",amplitude=6,period=1},{kind=\"harmonic\",amplitude=3,period=0.5,angle=90}]",
    ]);
    assert!((p.sum() - 1.0).abs() < 1e-12 && p.weights().iter().all(|w| *w >= 0.0));
}

#[test]
fn short_shutter_openings_are_exact() {
    // Openings of 0.001 time units at 10 px per unit: 0.01 px of travel each.
    let p = build(&["uniform:length=10", "multi:count=3,period=0.3,open=0.001"]);
    let model = Model::from_specs(&["uniform:length=10", "multi:count=3,period=0.3,open=0.001"]).unwrap();
    let t = Transfer::for_model(&model).unwrap();
    let w = exact_weights(&t, p.origin(), p.pitch(), p.size()).unwrap();
    let gap = max_abs_diff(w.iter(), p.weights());
    assert!(gap < 1e-12);
}

#[test]
fn drift_plus_vibration_with_momentary_stops() {
    // Drift 2πA/P cancels the vibration's peak backward speed: the velocity has double zeros
    // (a cycloid). The sum has no closed-form critical times; the rasteriser must stay exact
    // in energy and prove monotonicity past the double zeros (second-order test).
    let a = 3.0;
    let p = 0.25;
    let v = 2.0 * std::f64::consts::PI * a / p;
    let spec =
        format!("sum:paths=[{{kind=\"uniform\",length={v}}},{{kind=\"harmonic\",amplitude={a},period={p},phase=180}}]");
    let psf = build(&[&spec]);
    assert!((psf.sum() - 1.0).abs() < 1e-12);
    assert!(psf.weights().iter().all(|w| *w >= 0.0));
    // Compare with the same motion sampled as a dense polyline (rasterised exactly too).
    let n = 1 << 16;
    let pts: Vec<String> = (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let x = v * t + a * (2.0 * std::f64::consts::PI * t / p + std::f64::consts::PI).sin();
            format!("[{t},{x},0]")
        })
        .collect();
    let poly = build(&[&format!("keyframes:points=[{}]", pts.join(","))]);
    assert_eq!(poly.size(), psf.size());
    let gap = max_abs_diff(poly.weights().iter(), psf.weights());
    // The derived limit. The polyline interpolates x(t) = v t − a sin(2πt/p) at steps of
    // h = 2⁻¹⁶, so it is within δ = h² max|x''| / 8 = h² v (2π/p) / 8 ≈ 5.5e-8 px of the path
    // (v = 2πa/p makes max|x''| = v·2π/p). A cell's weight is the time the path spends in it,
    // so the two weights of a cell differ by at most the time the path spends within δ of the
    // cell's two edges. x' = v (1 − cos 2πt/p) ≥ 0, so x is monotone and that time is exactly
    // x⁻¹(e + δ) − x⁻¹(e − δ), found by bisection; it is largest where an edge meets one of
    // the stops (x' = 0 at t = k p). Both PSFs are exact to below 1e-12 (`error_bound`).
    let h = 1.0 / n as f64;
    let delta = h * h * v * (2.0 * std::f64::consts::PI / p) / 8.0;
    let x = |t: f64| v * t - a * (2.0 * std::f64::consts::PI * t / p).sin();
    let inverse = |target: f64| {
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for _ in 0..100 {
            let mid = 0.5 * (lo + hi);
            if x(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    };
    let near_edge = |e: f64| inverse(e + delta) - inverse(e - delta);
    let ox = psf.origin()[0];
    let limit = (0..psf.size().0)
        .map(|j| near_edge(j as f64 - ox) + near_edge(j as f64 + 1.0 - ox))
        .fold(0.0, f64::max)
        + psf.error_bound()
        + poly.error_bound()
        + 1e-12;
    assert!(psf.error_bound() < 1e-12, "unproven time {:e}", psf.error_bound());
    assert!(gap <= limit, "gap {gap:e} > derived {limit:e}");
    eprintln!("polyline against the exact path: gap {gap:.2e}, derived limit {limit:.2e}");
}

#[test]
fn trapezoid_and_table_shutters_agree() {
    // The same trapezoid written as a tabulated curve gives the same PSF.
    let a = build(&["accel:length=12", "trapezoid:open=0.2,close=0.3"]);
    let b = build(&["accel:length=12", "table:points=[[0,0],[0.2,1],[0.7,1],[1,0]]"]);
    let gap = max_abs_diff(a.weights().iter(), b.weights());
    assert!(gap < 1e-14);
}

#[test]
fn focal_plane_truncation_is_stated() {
    let p = build(&["focal-plane:cutoff=0.25,half-width=100"]);
    // Tail mass of d sinc²(dx) beyond W is 2 ∫_W^∞ ≤ 2/(π² d W) (sin² ≤ 1).
    let bound = 2.0 * 2.0 / (std::f64::consts::PI.powi(2) * 0.25 * 100.0);
    assert!(p.error_bound() > 0.0 && p.error_bound() <= bound);
    assert!((p.sum() - 1.0).abs() < 1e-12);
}

#[test]
fn between_the_lens_moving_disc() {
    let p = build(&["uniform:length=6", "between-lens:open=0.25,close=0.25", "disc:radius=2"]);
    assert!((p.sum() - 1.0).abs() < 1e-12 && p.weights().iter().all(|w| *w >= 0.0));
    // Symmetric shutter on uniform motion: the centroid is the midpoint of the travel.
    assert!((p.centroid()[0] - 3.0).abs() < 1e-6, "{:?}", p.centroid());
    assert!(p.error_bound() < 1e-8);
}

#[test]
fn extent_cap_is_enforced() {
    let err = psf::build(
        &Model::from_specs(&["uniform:length=5000"]).unwrap(),
        &Options::default(),
    )
    .unwrap_err();
    assert!(err.to_string().contains("max-extent"), "{err}");
    let ok = psf::build(
        &Model::from_specs(&["uniform:length=5000"]).unwrap(),
        &Options {
            max_extent: 6000,
            ..Options::default()
        },
    );
    assert!(ok.is_ok());
}

/// `(predicted exponent p, gap(s) for s = 8, 16, 32, 64)`: the gap between the supersampled PSF's
/// DTFT (phase referred to displacement zero) and the continuous `H`, max over u ∈ {0.1, …, 0.4}.
fn convergence(spec: &str) -> Vec<f64> {
    let model = Model::from_specs(&[spec]).unwrap();
    let t = Transfer::for_model(&model).unwrap();
    [8u32, 16, 32, 64]
        .iter()
        .map(|&s| {
            let p = psf::build(
                &model,
                &Options {
                    supersample: s,
                    ..Options::default()
                },
            )
            .unwrap();
            [0.1, 0.2, 0.3, 0.4]
                .iter()
                .map(|&u| {
                    let f = u * p.pitch();
                    let ph =
                        num_complex::Complex64::from_polar(1.0, 2.0 * std::f64::consts::PI * f * (p.origin()[0] - 0.5));
                    (blurlab::transfer::dtft::dtft(&p, u, 0.0) * ph - t.eval(u, 0.0)).norm()
                })
                .fold(0.0, f64::max)
        })
        .collect()
}

#[test]
fn supersampling_converges_at_the_predicted_rate() {
    // gap(s) = |H(u)(sinc(u/s) − 1) + Σ_{k≠0} H(u + ks) sinc(u/s + k)|. The first term is
    // O(s⁻²); |sinc(u/s + k)| ≈ (u/s)/|k|, so the aliases are O(s⁻¹ |H(s)|): O(s⁻²) for the box
    // (|H| ~ 1/u) and the disc (~ u^{-3/2}, so the s⁻² term leads), O(s^{-3/2}) for acceleration
    // from rest and vibration (|H| ~ u^{-1/2}). If gap ~ C s^{-q}, max/min of gap·s^p over
    // s ∈ [8, 64] is 8^{|p−q|}: requiring ≤ 2 checks the exponent to within 1/3.
    for (spec, p) in [
        ("uniform:length=10.3", 2.0),
        ("disc:radius=3.3", 2.0),
        ("accel:length=20", 1.5),
        ("harmonic:amplitude=6,period=0.5", 1.5),
    ] {
        let gaps = convergence(spec);
        let scaled: Vec<f64> = gaps
            .iter()
            .zip([8.0f64, 16.0, 32.0, 64.0])
            .map(|(g, s)| g * s.powf(p))
            .collect();
        let (lo, hi) = scaled
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(hi / lo <= 2.0, "{spec}: gaps {gaps:?}, gap·s^{p} = {scaled:?}");
    }
}

fn arb_path() -> impl Strategy<Value = String> {
    let kf = prop::collection::vec((0.01f64..0.5, -20.0f64..20.0, -20.0f64..20.0), 1..8).prop_map(|steps| {
        let mut t = 0.0;
        let pts: Vec<String> = steps
            .iter()
            .map(|(dt, x, y)| {
                t += dt;
                format!("[{t},{x},{y}]")
            })
            .collect();
        format!("[[0,0,0],{}]", pts.join(","))
    });
    prop_oneof![
        (0.0f64..40.0, -180.0f64..180.0).prop_map(|(l, a)| format!("uniform:length={l},angle={a}")),
        (-30.0f64..30.0, -10.0f64..10.0, -180.0f64..180.0)
            .prop_map(|(l, v, a)| format!("accel:length={l},velocity={v},angle={a}")),
        (0.0f64..15.0, 0.05f64..2.0, -180.0f64..180.0, -90.0f64..90.0)
            .prop_map(|(a, p, ph, ang)| format!("harmonic:amplitude={a},period={p},phase={ph},angle={ang}")),
        kf.clone().prop_map(|k| format!("keyframes:points={k}")),
        kf.prop_map(|k| format!("spline:points={k}")),
        (0.5f64..15.0, -720.0f64..720.0, -180.0f64..180.0)
            .prop_map(|(r, s, st)| format!("arc:radius={r},sweep={s},start={st}")),
        (-20.0f64..20.0, 0.0f64..8.0, 0.1f64..1.0, -90.0f64..90.0).prop_map(|(v, a, p, ang)| format!(
            "sum:paths=[{{kind=\"uniform\",length={v}}},{{kind=\"harmonic\",amplitude={a},period={p},angle={ang}}}]"
        )),
    ]
}

fn arb_shutter() -> impl Strategy<Value = String> {
    prop_oneof![
        (0.1f64..2.0).prop_map(|l| format!("box:length={l}")),
        (0.0f64..0.5).prop_map(|r| format!("trapezoid:ramp={r}")),
        (1u32..6, 0.05f64..0.3, 0.1f64..1.0).prop_map(|(k, p, f)| format!("multi:count={k},period={p},open={}", p * f)),
        (0.0f64..0.5, 0.0f64..0.5).prop_map(|(o, c)| format!("between-lens:open={o},close={c}")),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn energy_and_non_negativity(path in arb_path(), shutter in arb_shutter(), px in 0.0f64..1.0, py in 0.0f64..1.0) {
        let p = psf::build(&Model::from_specs(&[&path, &shutter]).unwrap(), &Options { phase: [px, py], ..Options::default() }).unwrap();
        prop_assert!((p.sum() - 1.0).abs() <= 1e-12, "sum {}", p.sum());
        prop_assert!(p.weights().iter().all(|w| w.is_finite() && *w >= 0.0));
        prop_assert!(p.error_bound() < 1e-12);
    }

    #[test]
    fn sub_pixel_shift_invariance(path in arb_path(), tref in 0.0f64..1.0, px in 0.0f64..1.0, py in 0.0f64..1.0) {
        // Measuring displacement from p(tref) instead of p(0) shifts it by δ = p(0) − p(tref);
        // so does moving the origin by δ: the two PSFs must agree cell for cell.
        let model0 = Model::from_specs(&[&path]).unwrap();
        let path_c = model0.motion.clone().unwrap().compile("motion").unwrap();
        let (p0, pt) = (path_c.position(0.0), path_c.position(tref));
        let delta = [p0[0] - pt[0], p0[1] - pt[1]];
        let shifted = Model { reference: Some(tref), ..model0.clone() };
        let a = psf::build(&shifted, &Options { phase: [px, py], ..Options::default() }).unwrap();
        let phase_b = [(px + delta[0]).rem_euclid(1.0), (py + delta[1]).rem_euclid(1.0)];
        prop_assume!(phase_b[0] < 1.0 && phase_b[1] < 1.0);
        let b = psf::build(&model0, &Options { phase: phase_b, ..Options::default() }).unwrap();
        // Same physical cells: index offset = origin difference minus δ, an integer.
        let off = [0, 1].map(|k| (a.origin()[k] - b.origin()[k] + delta[k]).round() as i64);
        // The derived limit. The two PSFs differ only by rounding in the displacement: each is
        // a difference of two positions evaluated within 8 ulps of the path's extent L (a few
        // operations per path kind), and the test's δ and phase sums add 4 more, so the path
        // sits within ε = 32 u (1 + L) px of where the other PSF puts it. That moves, across
        // each cell edge, at most the exposure the path spends within ε of the edge: tiny where
        // it crosses at speed, up to about √ε at a stop on an edge. That exposure is measured
        // exactly: the cumulative column (row) sums of b rasterised with its phase moved by ±ε.
        let extent = b.size().0.max(b.size().1) as f64;
        let eps = 32.0 * f64::EPSILON / 2.0 * (1.0 + extent);
        let moved = |dx: f64, dy: f64| -> Result<Psf, TestCaseError> {
            let phase = [phase_b[0] + dx, phase_b[1] + dy];
            prop_assume!(phase.iter().all(|p| (0.0..1.0).contains(p)));
            let m = psf::build(&model0, &Options { phase, ..Options::default() }).unwrap();
            prop_assume!(m.size() == b.size());
            Ok(m)
        };
        let strips = |minus: &Psf, plus: &Psf, axis: usize| -> Vec<f64> {
            // Marginal over the other axis: per column for x (axis 0), per row for y.
            let (m, p) = (minus.weights().sum_axis(ndarray::Axis(axis)), plus.weights().sum_axis(ndarray::Axis(axis)));
            let (mut cm, mut cp) = (0.0, 0.0);
            let mut out = vec![0.0];
            for k in 0..m.len() {
                cm += m[k];
                cp += p[k];
                out.push((cp - cm).abs());
            }
            out
        };
        let (xm, xp, ym, yp) = (moved(-eps, 0.0)?, moved(eps, 0.0)?, moved(0.0, -eps)?, moved(0.0, eps)?);
        let (sx, sy) = (strips(&xm, &xp, 0), strips(&ym, &yp, 1));
        let proven: f64 = [&a, &b, &xm, &xp, &ym, &yp].iter().map(|p| p.error_bound()).sum::<f64>() + 1e-13;
        for ((j, i), &wa) in a.weights().indexed_iter() {
            let (ib, jb) = (i as i64 - off[0], j as i64 - off[1]);
            let inside = ib >= 0 && jb >= 0 && (ib as usize) < b.size().0 && (jb as usize) < b.size().1;
            let wb = if inside { b.weights()[[jb as usize, ib as usize]] } else { 0.0 };
            let edge = |s: &[f64], k: i64| s[k.clamp(0, s.len() as i64 - 1) as usize];
            let limit = edge(&sx, ib) + edge(&sx, ib + 1) + edge(&sy, jb) + edge(&sy, jb + 1) + proven;
            prop_assert!((wa - wb).abs() <= limit, "cell ({i}, {j}): {wa} vs {wb}, limit {limit:e}");
        }
    }
}

#[test]
fn shutter_times_invert_the_cumulative_exposure() {
    // The closed form inside constant pieces and the bisection inside the others both put
    // ∫ s up to t(u) at u of the total, for every kind of shutter.
    let specs = [
        "box:length=1.5",
        "trapezoid:length=1,ramp=0.3",
        "multi:count=3,period=0.5,open=0.2",
        "table:points=[[0,0],[0.2,1],[0.7,0.4],[1,0]]",
    ];
    for spec in specs {
        let model = Model::from_motion("uniform:length=1", Some(spec)).unwrap();
        let shutter = model.shutter.expect("a shutter").compile("shutter").unwrap();
        let (w0, w1) = shutter.window();
        let total = shutter.integral(w0, w1);
        for k in 0..=64 {
            let u = k as f64 / 64.0;
            let t = shutter.time_at_fraction(u);
            assert!((w0..=w1).contains(&t), "{spec}: t({u}) = {t} outside the window");
            let got = shutter.integral(w0, t) / total;
            assert!((got - u).abs() < 1e-12, "{spec}: ∫ to t({u}) is {got}");
        }
    }
}
