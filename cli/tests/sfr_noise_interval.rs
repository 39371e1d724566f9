//! How often the SFR's 95 % noise interval covers the truth, measured over 200 seeded noisy
//! edges per case: the support rule's cut (THEORY §9.5) makes the interval conditional on the
//! support the data chose, so what is claimed is what this measures.

mod common;

use blurlab::chart::EdgeBlur;
use blurlab::sfr::{measure, Roi, Sfr, SfrOptions};
use common::{edge_picture, Rng};

/// The half-width of the SFR's 95 % interval at `f` (linear interpolation).
fn interval_at(sfr: &Sfr, f: f64) -> Option<f64> {
    let half = sfr.noise_interval(0.95);
    sfr.points.windows(2).zip(half.windows(2)).find_map(|(w, h)| {
        let (a, b) = (w[0], w[1]);
        (a.frequency <= f && f <= b.frequency)
            .then(|| h[0] + (f - a.frequency) / (b.frequency - a.frequency) * (h[1] - h[0]))
    })
}

/// Per case (a 3 px box at 5° and a Gaussian of σ 1 at 12°, 100 × 128 px, contrast 0.5, noise
/// σ 0.004 and 0.01), at 0.1, 0.2, 0.3 and 0.4 cycles per pixel: the count of 200 seeds whose
/// `|SFR − truth|` is within the reported interval (1.96 deviations plus the cut's shift). The
/// interval is built conservative (the shift holds noise as well as the cut's bias), so what is
/// asserted is that it covers at least 95 % and is not so wide as a 99 % one: each count at least
/// 181 of 200 (a 95 % interval falls below that with probability 2.7·10⁻³, binomial) and all 16
/// together at most 99 % of 3200 (the mean a 99 % interval would cover). The counts are printed
/// (`--nocapture`) and quoted in THEORY §9.4.
#[test]
fn the_noise_interval_covers_the_truth_as_often_as_it_claims() {
    let cases = [
        (EdgeBlur::BSpline { order: 1, width: 3.0 }, 5.0),
        (EdgeBlur::Gaussian { sigma: 1.0 }, 12.0),
    ];
    let frequencies = [0.1, 0.2, 0.3, 0.4];
    let mut all = vec![];
    for (blur, angle) in cases {
        let clean = edge_picture(100, 128, angle, blur).mapv(|v| 0.25 + 0.5 * v);
        for sigma in [0.004, 0.01] {
            let mut covered = [0usize; 4];
            for seed in 0..200 {
                let mut rng = Rng(seed * 7919 + 3);
                let noisy = clean.mapv(|v| v + sigma * rng.normal());
                let sfr = measure(&noisy, Roi::whole(100, 128), SfrOptions::default()).unwrap();
                for (k, &f) in frequencies.iter().enumerate() {
                    let (v, half) = (sfr.at(f).unwrap(), interval_at(&sfr, f).unwrap());
                    if (v - blur.truth(f, angle)).abs() <= half {
                        covered[k] += 1;
                    }
                }
            }
            eprintln!("{blur:?} at {angle}°, noise σ {sigma}: covered at 0.1, 0.2, 0.3, 0.4 c/px: {covered:?} of 200");
            all.push(covered);
        }
    }
    for c in all.iter().flatten() {
        assert!(*c >= 181, "{all:?}");
    }
    let pooled: usize = all.iter().flatten().sum();
    assert!(pooled * 100 <= 99 * 3200, "{pooled} of 3200: {all:?}");
}
