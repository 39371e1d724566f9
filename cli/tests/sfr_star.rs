//! The Siemens-star measurement (`sfr::measure_star`, `sfr --star`): on ISO 12233's sinusoidal
//! star, area-sampled, sharp and blurred by a known kernel, every segment's curve against the
//! closed form (the pixel square's aperture, times the kernel's transfer, each averaged over the
//! segment's directions and normalised at the reference rings, THEORY §9.7); the centre and
//! the cycles found by themselves; and the command's refusals.

mod common;

use blurlab::sfr::{measure_star, StarMtf, StarOptions};
use common::{run_in, temp_dir};
use ndarray::Array2;
use std::f64::consts::PI;

fn sinc(x: f64) -> f64 {
    if x == 0.0 {
        1.0
    } else {
        (PI * x).sin() / (PI * x)
    }
}

/// The star, 256 px, 72 cycles, measured from a centre guess 0.7 px and 0.6 px off.
fn measure(picture: &Array2<f64>) -> StarMtf {
    measure_star(
        picture,
        StarOptions {
            centre: (128.7, 127.4),
            radius: 0.45 * 256.0,
            cycles: None,
            segments: 8,
        },
    )
    .unwrap()
}

/// The largest gap below `f_max` between each segment's curve and `truth(f, direction)`
/// averaged over the segment's 45° of directions, both normalised at the reference frequency.
fn largest_gap(m: &StarMtf, truth: impl Fn(f64, f64) -> f64, f_max: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for s in &m.segments {
        let mean = |f: f64| {
            (0..45)
                .map(|i| truth(f, (s.direction_deg - 22.5 + i as f64 + 0.5).to_radians()))
                .sum::<f64>()
                / 45.0
        };
        assert!(
            s.points.len() > 60,
            "{} rings in segment {}",
            s.points.len(),
            s.angle_deg
        );
        for p in s.points.iter().filter(|p| p.frequency <= f_max) {
            worst = worst.max((p.mtf - mean(p.frequency) / mean(m.reference_frequency)).abs());
        }
    }
    worst
}

/// The pixel square's aperture along direction `phi` at `f`.
fn aperture(f: f64, phi: f64) -> f64 {
    sinc(f * phi.cos()) * sinc(f * phi.sin())
}

/// Measured: the largest gap below 0.4 cycles per pixel is 1.6·10⁻³ sharp and 4.5·10⁻³ blurred
/// (the local-grating approximation of THEORY §9.7: the pattern curves within the pixel and the kernel);
/// asserted with the room of a factor of 1.5, not derived.
#[test]
fn a_sinusoidal_star_gives_the_aperture_and_the_kernel_in_every_direction() {
    let star = blurlab::chart::siemens_star(256, 72).unwrap();
    let sharp = measure(&star);
    assert_eq!(sharp.cycles, 72);
    assert!(
        (sharp.centre.0 - 128.0).abs() < 0.05 && (sharp.centre.1 - 128.0).abs() < 0.05,
        "{:?}",
        sharp.centre
    );
    let gap = largest_gap(&sharp, aperture, 0.4);
    assert!(gap < 2.5e-3, "sharp: {gap}");
    // A 3 × 3 binomial kernel: its transfer is cos²(πu)·cos²(πv).
    let k = [0.25, 0.5, 0.25];
    let blurred = Array2::from_shape_fn((256, 256), |(y, x)| {
        let mut s = 0.0;
        for (j, kj) in k.iter().enumerate() {
            for (i, ki) in k.iter().enumerate() {
                s += kj * ki * star[[(y + j).clamp(1, 256) - 1, (x + i).clamp(1, 256) - 1]];
            }
        }
        s
    });
    let m = measure(&blurred);
    let kernel = |f: f64, phi: f64| (PI * f * phi.cos()).cos().powi(2) * (PI * f * phi.sin()).cos().powi(2);
    let gap = largest_gap(&m, |f, phi| aperture(f, phi) * kernel(f, phi), 0.4);
    assert!(gap < 7e-3, "blurred: {gap}");
}

#[test]
fn the_command_measures_the_chart_star_and_refuses_what_it_cannot() {
    let dir = temp_dir("sfr-star");
    let (code, err) = run_in(
        &dir,
        &[
            "chart", "--out", "star.png", "--star", "72", "--size", "256", "--bits", "16",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let o = common::blurlab_command()
        .args(["sfr", "star.png", "--star", "128,128,115.2", "--csv", "star.csv"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}");
    assert!(text.contains("72 cycles a turn"), "{text}");
    // Eight segments; the sharp star's MTF at 0.25 c/px is the aperture's, sinc(0.25) ≈ 0.900
    // over its value at the reference (≈ 0.979), about 0.920.
    let rows: Vec<&str> = text
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .collect();
    assert_eq!(rows.len(), 8, "{text}");
    for r in &rows {
        let columns: Vec<&str> = r.split("  ").map(str::trim).filter(|c| !c.is_empty()).collect();
        let at = columns[4].parse::<f64>().unwrap();
        assert!((at - 0.920).abs() < 0.003, "{r}");
    }
    let csv = std::fs::read_to_string(dir.join("star.csv")).unwrap();
    assert!(
        csv.starts_with("segment_deg,direction_deg,frequency,mtf,samples\n0,90,"),
        "{}",
        &csv[..80]
    );
    for (args, says) in [
        (vec!["--star", "128,128"], "three numbers"),
        (vec!["--star", "128,128,200"], "inside the 256×256 picture"),
        (vec!["--star", "128,128,8"], "at least 16 px"),
        (
            vec!["--star", "128,128,100", "--roi", "0,0,64,64"],
            "nothing with --star",
        ),
        (vec!["--star", "128,128,100", "--segments", "0"], "1 to 36"),
        (vec!["--star", "128,128,100", "--cycles", "1"], "2 to 720"),
    ] {
        let mut full = vec!["sfr", "star.png"];
        full.extend(args.iter().copied());
        let (code, err) = run_in(&dir, &full);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says) && err.lines().count() == 1, "{args:?}: {err}");
    }
    // A constant picture has no star to find.
    let (code, _) = run_in(&dir, &["chart", "--out", "flat.png", "--squares", "--size", "256"]);
    assert_eq!(code, 0);
    let (code, err) = run_in(&dir, &["sfr", "flat.png", "--star", "20,20,18"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no angular pattern"), "{err}");
}
