//! The validation cases all pass, and the pixel-grid transfer function behaves as THEORY §3 says.

use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options};
use blurlab::spectrum::Spectrum;
use blurlab::transfer::grid::{alias_sum, GridTransfer};
use blurlab::transfer::Transfer;

#[test]
fn every_validation_case_passes() {
    let results = blurlab_cli::validate::run_all().unwrap();
    assert!(results.len() >= 13);
    for r in &results {
        assert!(
            r.passed(),
            "{}: gap {:e} > bound {:e} or weights {:?}",
            r.case.name,
            r.gap,
            r.bound,
            r.weight_gap
        );
        assert!(r.bound.is_finite());
    }
    let md = blurlab_cli::validate::report(&results);
    assert!(md.contains(&format!("{} of {} cases pass", results.len(), results.len())));
}

#[test]
fn point_at_a_pixel_centre_has_unit_grid_transfer() {
    // THEORY §3.1: p[0] = 1 and Σ_k sinc(u + k) (with the pixel-centre phases) = 1.
    let (p, b) = alias_sum(&Transfer::Delta, [0.5, 0.5], 1.0, 0.3, -0.2, 16).unwrap();
    assert!((p.re - 1.0).abs() < 1e-15 && p.im.abs() < 1e-15 && b == 0.0);
}

#[test]
fn alias_sum_and_closed_form_cells_agree_for_the_box() {
    // Two independent routes to the pixel-grid transfer function of uniform motion: the alias
    // sum (slow 1/k² convergence, bounded tail) and the DTFT of the closed-form cell integrals.
    let model = Model::from_specs(&["uniform:length=7.3"]).unwrap();
    let opts = Options {
        phase: [0.2, 0.5],
        ..Options::default()
    };
    let p = psf::build(&model, &opts).unwrap();
    let t = Transfer::for_model(&model).unwrap();
    let exact = GridTransfer::for_model(&model, &opts).unwrap().unwrap();
    for f in [-0.5, -0.31, 0.0, 0.17, 0.45] {
        let (a, bound) = alias_sum(&t, p.origin(), 1.0, f, 0.0, 4096).unwrap();
        let (e, _) = exact.eval(f, 0.0);
        assert!(
            (a - e).norm() <= bound + 1e-14,
            "f = {f}: {:e} > {bound:e}",
            (a - e).norm()
        );
        assert!(bound < 1e-5);
    }
}

#[test]
fn zero_padding_avoids_wrap_around_for_long_blurs() {
    // A 500 px blur: the padded FFT equals the exact DTFT at every grid point.
    let model = Model::from_specs(&["uniform:length=500"]).unwrap();
    let p = psf::build(&model, &Options::default()).unwrap();
    let s = Spectrum::of(&p, 2);
    let (nx, ny) = s.size();
    for kx in (0..nx).step_by(37) {
        let d = blurlab::transfer::dtft::dtft_on_grid(p.weights(), kx, nx, 0, ny);
        assert!((s.at(kx, 0) - d).norm() <= s.rounding_bound() + 1e-13);
    }
}

#[test]
fn analytic_transfer_functions_at_their_hard_points() {
    let uniform = Transfer::Uniform { a: [10.0, 0.0] };
    assert_eq!(uniform.eval(0.0, 0.0).re, 1.0);
    assert_eq!(uniform.eval(0.1, 0.0).norm(), 0.0, "zero of sinc(u a) at u a = 1");
    let accel = Transfer::AccelFromRest { l: [40.0, 0.0] };
    assert!((accel.eval(1e-12, 0.0) - num_complex::Complex64::new(1.0, 0.0)).norm() < 1e-9);
    assert!((accel.eval(-0.2, 0.0) - accel.eval(0.2, 0.0).conj()).norm() < 1e-16);
    let multi = Transfer::Multi {
        v: [20.0, 0.0],
        count: 5,
        period: 0.4,
        open: 0.2,
    };
    // u v Δ = 1 is a Dirichlet 0/0 point: D_5(1) = 1, sinc(0.5) = 2/π.
    assert!((multi.eval(0.125, 0.0).re - 2.0 / std::f64::consts::PI).abs() < 1e-15);
    let disc = Transfer::Disc { radius: 30.0 };
    assert_eq!(disc.eval(0.0, 0.0).re, 1.0);
    let fp = Transfer::FocalPlane { cutoff: 0.25 };
    assert_eq!(fp.eval(0.125, 0.4).re, 0.5);
    assert_eq!(fp.eval(0.3, 0.0).re, 0.0);
}

#[test]
fn named_closed_forms_match_the_time_average() {
    // H(u) = (1/E) ∫ s(t) e^{−j2πu d(t)} dt by a 20k-point midpoint rule on each shutter piece,
    // against each named closed form. The derived limit: the midpoint rule's error on a piece
    // [t0, t1] is ≤ (t1 − t0) h² max|f''| / 24 with f = s e^{−jωd}, ω = 2πu, and
    // |f''| ≤ |s''| + 2|s'| ω|d'| + |s| (ω²|d'|² + ω|d''|). These shutters are piecewise linear
    // (s'' = 0, checked), and each case gives max|d'| and max|d''| of its path: uniform L and 0;
    // harmonic 2πA/P and A(2π/P)²; acceleration from rest (d = L t²) 2L and 2L. Add 1e-11 for
    // the closed forms' own evaluation and the 20k-term sums' rounding.
    use std::f64::consts::PI;
    let cases: [(&[&str], f64, f64); 4] = [
        (&["uniform:length=20", "trapezoid:ramp=0.3"], 20.0, 0.0),
        (&["uniform:length=20", "multi:count=5,period=0.4,open=0.2"], 20.0, 0.0),
        (
            &["harmonic:amplitude=5,period=0.5,phase=40"],
            2.0 * PI * 5.0 / 0.5,
            5.0 * (2.0 * PI / 0.5).powi(2),
        ),
        (&["accel:length=10"], 20.0, 20.0),
    ];
    for (specs, d1, d2) in cases {
        let model = Model::from_specs(specs).unwrap();
        let t = Transfer::for_model(&model).unwrap();
        let path = model.motion.clone().unwrap().compile("motion").unwrap();
        let shutter = model.shutter.clone().unwrap_or_default().compile("shutter").unwrap();
        let p0 = path.position(shutter.window().0);
        for u in [0.03, 0.11, 0.37] {
            let w = 2.0 * PI * u;
            let mut acc = num_complex::Complex64::new(0.0, 0.0);
            let mut limit = 1e-11;
            for piece in shutter.pieces() {
                let n = 20_000;
                let h = (piece.t1 - piece.t0) / n as f64;
                let (s0, s1) = (piece.value(piece.t0), piece.value(piece.t1));
                let mid = piece.value(0.5 * (piece.t0 + piece.t1));
                assert!(
                    (mid - 0.5 * (s0 + s1)).abs() < 1e-12,
                    "{specs:?}: a piece is not linear"
                );
                let slope = (s1 - s0).abs() / (piece.t1 - piece.t0);
                let f2 = 2.0 * slope * w * d1 + s0.abs().max(s1.abs()) * (w * w * d1 * d1 + w * d2);
                limit += (piece.t1 - piece.t0) * h * h * f2 / 24.0 / shutter.total();
                for i in 0..n {
                    let tm = piece.t0 + (i as f64 + 0.5) * h;
                    let d = path.position(tm)[0] - p0[0];
                    acc += num_complex::Complex64::from_polar(piece.value(tm) * h, -2.0 * PI * u * d);
                }
            }
            acc /= shutter.total();
            let gap = (acc - t.eval(u, 0.0)).norm();
            assert!(
                gap <= limit,
                "{specs:?} u = {u}: {acc} vs {}, gap {gap:e} > {limit:e}",
                t.eval(u, 0.0)
            );
        }
    }
}
