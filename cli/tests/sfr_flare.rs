//! Edges with a flare tail (a faint, broad part of the LSF, as a real lens's veiling glare):
//! the tail's rise is kept, by a low-degree polynomial past the LSF's core, and its bins' noise
//! is not (THEORY §9.5). Each picture blends two exact edge pictures, so its SFR is the blend of
//! two closed forms.

mod common;

use blurlab::chart::EdgeBlur;
use blurlab::sfr::{measure, Roi, Sfr, SfrOptions};
use common::{edge_picture, Rng};

const TAIL: EdgeBlur = EdgeBlur::Gaussian { sigma: 12.0 };
const SHARE: f64 = 0.03;

/// The cases: a 3 px box at 5° and a Gaussian of σ 1 px at 12°, each with 3 % of its step
/// through [`TAIL`], 100 × 128 px, contrast 0.5.
fn cases() -> [(EdgeBlur, f64); 2] {
    [
        (EdgeBlur::BSpline { order: 1, width: 3.0 }, 5.0),
        (EdgeBlur::Gaussian { sigma: 1.0 }, 12.0),
    ]
}

fn picture(blur: EdgeBlur, angle: f64, share: f64) -> ndarray::Array2<f64> {
    let core = edge_picture(100, 128, angle, blur);
    let tail = edge_picture(100, 128, angle, TAIL);
    (core * (1.0 - share) + tail * share).mapv(|v| 0.25 + 0.5 * v)
}

fn truth(blur: EdgeBlur, angle: f64, share: f64, f: f64) -> f64 {
    (1.0 - share) * blur.truth(f, angle) + share * TAIL.truth(f, angle)
}

fn sfr(values: &ndarray::Array2<f64>) -> Sfr {
    measure(values, Roi::whole(100, 128), SfrOptions::default()).unwrap()
}

/// Without noise every window of the tail holds detectable mass, so nothing is cut or modelled
/// and the estimate is as exact as on a single blur: within the clean bar (5·10⁻⁴) at
/// every frequency up to 0.5 cycles per pixel.
#[test]
fn a_clean_edge_with_a_flare_tail_is_measured_exactly() {
    for (blur, angle) in cases() {
        let s = sfr(&picture(blur, angle, SHARE));
        for p in s.points.iter().filter(|p| p.frequency <= 0.5) {
            let error = (p.sfr - truth(blur, angle, SHARE, p.frequency)).abs();
            assert!(
                error <= 5e-4,
                "{blur:?} at {angle}°, {} c/px: error {error:.2e}",
                p.frequency
            );
        }
    }
}

/// Under noise (σ 0.005 and 0.01, 200 seeds a case), at 0.1, 0.2, 0.3 and 0.4 cycles per pixel:
/// at σ 0.005 (the captured edges' level) the 95 % interval covers the truth in at least 181 of
/// 200 seeds (a true 95 % interval falls below that with probability 2.7·10⁻³, binomial). At
/// σ 0.01 it does not: the tail's extent and degree, chosen from the data, vary from seed to
/// seed by more than the first-order deviation holds, and the counts were 174–197 (87–98 %); what
/// is claimed there, and asserted, is at least 85 % (a true 85 % falls below 158 of 200 with
/// probability 9·10⁻³). And the noise deviation the tail costs is small: at most 1.5 times that of
/// the same edge without the tail, where keeping every bin of the tail (the ROI's whole width)
/// would cost about √(bins kept / core bins) ≈ 3 times. The counts and ratios are printed
/// (`--nocapture`) and quoted in THEORY §9.5.
#[test]
fn a_noisy_flare_tail_is_kept_without_its_noise() {
    let frequencies = [0.1, 0.2, 0.3, 0.4];
    for (blur, angle) in cases() {
        let (flared, plain) = (picture(blur, angle, SHARE), picture(blur, angle, 0.0));
        for sigma in [0.005, 0.01] {
            let (mut covered, mut sd_flared, mut sd_plain) = ([0usize; 4], 0.0, 0.0);
            for seed in 0..200 {
                let mut rng = Rng(seed * 104_729 + 11);
                let noise = flared.mapv(|_| sigma * rng.normal());
                let (a, b) = (sfr(&(&flared + &noise)), sfr(&(&plain + &noise)));
                let half = a.noise_interval(0.95);
                for (k, &f) in frequencies.iter().enumerate() {
                    let i = a.points.iter().position(|p| p.frequency >= f).unwrap();
                    let err = (a.points[i].sfr - truth(blur, angle, SHARE, a.points[i].frequency)).abs();
                    covered[k] += usize::from(err <= half[i]);
                    sd_flared += a.points[i].noise_sd;
                    let j = b.points.iter().position(|p| p.frequency >= f).unwrap();
                    sd_plain += b.points[j].noise_sd;
                }
            }
            let ratio = sd_flared / sd_plain;
            eprintln!("{blur:?} at {angle}° + flare, noise σ {sigma}: covered {covered:?} of 200; noise deviation {ratio:.2}× the flare-free edge's");
            let least = if sigma < 0.008 { 181 } else { 158 };
            assert!(covered.iter().all(|&c| c >= least), "{covered:?}");
            assert!(ratio <= 1.5, "{ratio}");
        }
    }
}
