//! Special functions and stable primitives against tabulated values and the hard points of
//! THEORY §2.3. Tabulated values: Abramowitz & Stegun tables 7.7 (Fresnel), 9.1 (Bessel), to the
//! digits printed there; the tolerance is half a unit in the last tabulated digit.

use blurlab::numeric::*;
use std::f64::consts::PI;

#[test]
fn sinpi_is_exact_at_integers_and_half_integers() {
    for n in -1000..=1000 {
        assert_eq!(sinpi(n as f64), 0.0, "sinpi({n})");
        let h = n as f64 + 0.5;
        assert_eq!(sinpi(h).abs(), 1.0, "sinpi({h})");
        assert_eq!(cospi(h), 0.0, "cospi({h})");
    }
    // Large arguments: reduction keeps exact zeros where π·x in f64 would not.
    assert_eq!(sinpi(1e15), 0.0);
    assert!((PI * 1e15).sin().abs() > 0.01);
}

#[test]
fn sinc_near_zero_and_at_zeros() {
    assert_eq!(sinc(0.0), 1.0);
    for x in [1e-300, 1e-12, 1e-8, 1e-5, 9.99e-5, 1.001e-4] {
        let exact = 1.0 - (PI * x).powi(2) / 6.0 + (PI * x).powi(4) / 120.0;
        assert!((sinc(x) - exact).abs() <= 2e-16, "sinc({x})");
        assert_eq!(sinc(x), sinc(-x));
    }
    for n in 1..100 {
        assert_eq!(sinc(n as f64), 0.0);
    }
    assert!((sinc(0.5) - 2.0 / PI).abs() < 1e-16);
}

#[test]
fn dirichlet_limits_at_integers() {
    for k in 1..8u32 {
        for m in -5..=5i32 {
            let expected = if ((k as i32 - 1) * m).rem_euclid(2) == 1 {
                -1.0
            } else {
                1.0
            };
            assert_eq!(dirichlet(k, m as f64), expected, "D_{k}({m})");
            // Continuity through the 0/0 point.
            for e in [1e-9, 1e-6] {
                assert!((dirichlet(k, m as f64 + e) - expected).abs() < 1e-5, "D_{k}({m}+{e})");
            }
        }
        // Against the defining quotient away from integers.
        for x in [0.13, 0.37, 1.61, -2.29] {
            let q = (PI * k as f64 * x).sin() / (k as f64 * (PI * x).sin());
            assert!((dirichlet(k, x) - q).abs() < 1e-14);
        }
    }
}

#[test]
fn fresnel_against_tables() {
    // (x, C(x), S(x)) from A&S table 7.7 (10 digits).
    let table = [
        (0.5, 0.4923442258714464, 0.0647324328599846),
        (1.0, 0.7798934003768228, 0.4382591473903548),
        (1.5, 0.4452611760398215, 0.697504960082093),
        (2.0, 0.4882534060753408, 0.3434156783636982),
        (5.0, 0.5636311887040122, 0.4991913819171169),
    ];
    for (x, c, s) in table {
        let (ss, cc) = fresnel(x);
        assert!((cc - c).abs() < 5e-11, "C({x}) = {cc}");
        assert!((ss - s).abs() < 5e-11, "S({x}) = {ss}");
    }
}

#[test]
fn fresnel_transfer_small_and_large_arguments() {
    assert_eq!(fresnel_transfer(0.0).re, 1.0);
    // The series used below z = 0.25 agrees with Cephes' quotient (accurate there too, but 0/0
    // at z = 0) to a few ulp.
    for z in [0.2499, 0.2, 0.1, 0.01] {
        let h = fresnel_transfer(z);
        let (s, c) = fresnel(z);
        assert!((h.re - c / z).abs() < 4e-16 && (h.im + s / z).abs() < 4e-16, "z = {z}");
    }
    // Large z: (C − jS)/z → (1 − j)/(2z) with error ≤ 1/(π z²).
    for z in [1e3, 1e5] {
        let h = fresnel_transfer(z);
        assert!(
            (h.re - 0.5 / z).abs() <= 1.0 / (PI * z * z) && (h.im + 0.5 / z).abs() <= 1.0 / (PI * z * z),
            "z = {z}"
        );
    }
}

#[test]
fn bessel_against_tables() {
    // A&S table 9.1.
    for (x, j0, j1) in [
        (1.0, 0.7651976866, 0.4400505857),
        (2.0, 0.2238907791, 0.5767248078),
        (10.0, -0.2459357645, 0.0434727462),
    ] {
        assert!((bessel_j0(x) - j0).abs() < 5e-11, "J0({x})");
        assert!((bessel_j1(x) - j1).abs() < 5e-11, "J1({x})");
    }
    // Large arguments: Hankel asymptotics with two terms, error O(x^-3.5) plus the
    // ~ x·ε argument-reduction error of cos/sin in f64.
    for x in [1e3, 1e4] {
        let chi = x - PI / 4.0;
        let p = 1.0 - 9.0 / (128.0 * x * x);
        let q = -1.0 / (8.0 * x);
        let asym = (2.0 / (PI * x)).sqrt() * (p * chi.cos() - q * chi.sin());
        assert!((bessel_j0(x) - asym).abs() < 1e-12 + x * 1e-16, "J0({x})");
    }
}

#[test]
fn jinc_at_zero_and_its_envelope() {
    assert_eq!(jinc(0.0), 1.0);
    assert!((jinc(1e-4) - (1.0 - 1e-8 / 8.0)).abs() < 1e-16);
    assert!((jinc(0.5) - 2.0 * bessel_j1(0.5) / 0.5).abs() < 1e-16);
    // The envelope |jinc(x)| ≤ C x^{-3/2} (x ≥ 2) used for alias tails, C from Watson's
    // monotonicity of x (J1² + Y1²): check it on a dense grid.
    let (j, y) = (bessel_j1(2.0), bessel_y1(2.0));
    let c = 2.0 * (2.0 * (j * j + y * y)).sqrt();
    let mut x = 2.0;
    while x < 2000.0 {
        assert!(jinc(x).abs() <= c * x.powf(-1.5), "x = {x}");
        x += 0.01;
    }
}

#[test]
fn compensated_sum_of_many_small_terms() {
    let n = 1_000_000;
    let s = compensated_sum(std::iter::repeat_n(0.1, n).chain(std::iter::once(-0.1 * n as f64)));
    assert!(s.abs() < 1e-9, "{s}");
    let naive: f64 = std::iter::repeat_n(0.1, n).sum::<f64>() - 0.1 * n as f64;
    assert!(naive.abs() > s.abs());
}

#[test]
fn monotone_root_reaches_one_ulp() {
    let t = monotone_root(|t| t * t, 0.0, 2.0, 2.0);
    assert!((t - 2f64.sqrt()).abs() <= 2.0 * f64::EPSILON);
    let t = monotone_root(|t| -t, 0.0, 1.0, -0.25);
    assert!((t - 0.25).abs() <= f64::EPSILON);
}
