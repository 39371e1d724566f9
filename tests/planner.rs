//! The planner: its error models against their derivations, its choice against the fastest
//! eligible engine, and its calibration constants.

use blurlab::bands::Bands;
use blurlab::convolve::planner::{self, Costs, KernelFacts, Shape};
use blurlab::convolve::*;
use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options};
use blurlab::spectrum::Norms;
use ndarray::Array2;

fn kernel(specs: &[&str]) -> Kernel {
    Kernel::from_psf(&psf::build(&Model::from_specs(specs).unwrap(), &Options::default()).unwrap()).unwrap()
}

fn image(w: usize, h: usize, seed: u64) -> Array2<f64> {
    blurlab::numeric::uniform_noise(w, h, seed)
}

/// The norms of a band of `cells` values uniform in [0, 1) (mean 1/2, mean square 1/3).
fn noise_norms(cells: usize) -> Norms {
    Norms {
        peak: 1.0,
        l1: cells as f64 / 2.0,
        l2: (cells as f64 / 3.0).sqrt(),
    }
}

#[test]
fn the_derived_fft_bound_keeps_f64_transforms_eligible_at_the_default_tolerance() {
    // A full-frame 4096² band of peak 1 (every cell 1: the largest L1 and L2 norms a band of
    // that size and peak can have) with a delta (the largest kernel L2 norm for L1 = 1): the
    // worst case of the bound still meets 5e-6 in f64, so the planner's choice between f64
    // engines is by time alone; in f32 it does not, so fft32 needs a looser tolerance.
    let n = 4096 * 4096;
    let ones = Norms {
        peak: 1.0,
        l1: n as f64,
        l2: (n as f64).sqrt(),
    };
    let f64_bound = blurlab::spectrum::fft_convolution_bound(n, planner::EPS64, ones, 1.0, 1.0, false);
    let f32_bound = blurlab::spectrum::fft_convolution_bound(n, planner::EPS32, ones, 1.0, 1.0, true);
    assert!(f64_bound < 5e-6, "{f64_bound:e}");
    assert!(f32_bound > 5e-6, "{f32_bound:e}");
}

/// The planner's choice on `spec` over an `out²` image of `bands` uniform-noise bands, checked
/// against its documented rule: the fastest predicted engine among those that support the kernel
/// and whose predicted error meets `tolerance`; a tie between `direct` and `sparse` (a kernel
/// without zero weights) goes to `sparse`; with none eligible, `direct`.
fn checked_choice(spec: &str, out: usize, bands: usize, tolerance: f64) -> planner::Plan {
    let facts = KernelFacts::of(&kernel(&[spec]));
    let shape = Shape {
        out: (out, out),
        bands,
        source: noise_norms(out * out),
    };
    let p = planner::Planner::default().plan_shape(shape, &facts, tolerance);
    let best = p
        .estimates
        .iter()
        .filter(|e| e.supported && e.error <= tolerance)
        .min_by(|a, b| {
            let rank = |e: &planner::Estimate| (e.time, e.engine == EngineKind::DIRECT);
            rank(a).partial_cmp(&rank(b)).unwrap()
        })
        .map_or(EngineKind::DIRECT, |e| e.engine);
    assert_eq!(
        p.choice,
        best,
        "{spec}: not the fastest eligible engine\n{}",
        p.explain()
    );
    assert!(p.explain().contains("chosen"));
    p
}

#[test]
fn the_planner_reports_the_derived_error_models() {
    // The bounds the tests above hold each engine to come from the planner; here they are
    // rebuilt from their derivations. Exact sums (Higham's inner-product bound): an output of n
    // products is within γₙ Σ|w||x| ≤ γₙ ‖w‖₁ max|x|. Transforms: THEORY §7.2's bound at the
    // transform's size N, which lies between the padded image's cells and four times them (each
    // side rounds up to a fast size below twice it), and the bound grows with N.
    let img = image(300, 200, 23);
    for spec in ["disc:radius=4", "uniform:length=30,angle=15", "accel:length=12"] {
        let k = kernel(&[spec]);
        let p = Problem::new(&Bands::from(img.clone()), k.clone(), Boundary::Zero, None).unwrap();
        let est = planner::Planner::default().plan(&p, 1.0);
        let error = |e: EngineKind| est.estimates.iter().find(|x| x.engine == e).unwrap().error;
        let (l1, nnz, cells) = (k.l1(), k.nonzeros() as f64, k.weights.len() as f64);
        let gamma = |n: f64| n * planner::EPS64 / (1.0 - n * planner::EPS64);
        assert_eq!(error(EngineKind::DIRECT), gamma(cells) * l1, "{spec}: direct");
        assert_eq!(error(EngineKind::SPARSE), gamma(nnz) * l1, "{spec}: sparse");
        let l2 = k.weights.mapv(|w| w * w).sum().sqrt();
        let padded = (p.out.w + k.size().0 - 1) * (p.out.h + k.size().1 - 1);
        let peak = p.norms.peak;
        let at = |n: usize| blurlab::spectrum::fft_convolution_bound(n, planner::EPS64, p.norms, l1, l2, false) / peak;
        let fft = error(EngineKind::FFT);
        assert!(
            at(padded) <= fft && fft <= at(4 * padded),
            "{spec}: fft {fft:e} outside [{:e}, {:e}]",
            at(padded),
            at(4 * padded)
        );
    }
}

#[test]
fn planner_picks_the_fastest_engine_that_meets_the_tolerance() {
    // Each case names the one engine the shipped cost constants make fastest, with why:
    // - a 500 px line on 2048² × 4: running sums cost one run per output (plus a prefix pass)
    //   where the sums cost 500 cells per output and the transforms N log N;
    // - a 1.5 px line on 256²: its grid has a zero cell, so the sparse sum does less work than
    //   direct's, and both beat a transform's set-up;
    // - a radius-20 disc on 2048² at 5e-12: the f64 transforms' derived bounds (2.4e-11 × peak
    //   for the full frame's 2²² cells, 6.2e-12 for overlap-save's 324² tiles) and the lattice
    //   chain's (8.2e-11: 2048 steps down a column) miss the tolerance, so only the plain sums
    //   remain, and the sparse sum skips the disc's zero corners;
    // - the same at 1e-10: the tiles' bound meets it, and overlap-save is the fastest;
    // - the same at 1e-2: the f32 tiles' bound (3.3e-3) meets it too, and overlap-save32 is
    //   faster still (half the bytes a transform);
    // - the radius-20 disc on 1100² at 1e-4: overlap-save's 16 tiles of 324² (284² outputs
    //   each) hold 1.3× the full frame's 1152² cells, but the kernel's spectrum is one small
    //   tile instead of a third full-frame transform, and the tiles stay in cache where the
    //   full frame's 10.6 MB spectrum costs more per operation: overlap-save (8.7 ms
    //   predicted against 11.9 ms).
    let cases = [
        ("uniform:length=500", 2048, 4, 1e-6, EngineKind::RUNNING),
        ("uniform:length=1.5", 256, 1, 1e-6, EngineKind::SPARSE),
        ("disc:radius=20", 2048, 1, 5e-12, EngineKind::SPARSE),
        ("disc:radius=20", 2048, 1, 1e-10, EngineKind::OVERLAP_SAVE),
        ("disc:radius=20", 2048, 1, 1e-2, EngineKind::OVERLAP_SAVE32),
        ("disc:radius=20", 1100, 1, 1e-4, EngineKind::OVERLAP_SAVE),
    ];
    for (spec, out, bands, tolerance, expected) in cases {
        let p = checked_choice(spec, out, bands, tolerance);
        assert_eq!(p.choice, expected, "{spec} at {tolerance:e}\n{}", p.explain());
    }
    // A wide, short window (2000 × 100, radius-20 disc at 1e-4): the full frame's 2048 × 144
    // grid fits it, where overlap-save's square tiles (324², 284² outputs) leave most of
    // their rows empty and need eight: one full-frame FFT wins.
    let shape = Shape {
        out: (2000, 100),
        bands: 1,
        source: noise_norms(2000 * 100),
    };
    let p = planner::Planner::default().plan_shape(shape, &KernelFacts::of(&kernel(&["disc:radius=20"])), 1e-4);
    assert_eq!(p.choice, EngineKind::FFT, "{}", p.explain());
    // At 5e-12 the transforms and the lattice are excluded by their error, not by their time.
    let p = checked_choice("disc:radius=20", 2048, 1, 5e-12);
    let chosen = p.estimates.iter().find(|e| e.engine == p.choice).unwrap().time;
    for engine in [EngineKind::FFT, EngineKind::OVERLAP_SAVE, EngineKind::LATTICE] {
        let e = p.estimates.iter().find(|e| e.engine == engine).unwrap();
        assert!(e.error > 5e-12 && e.time < chosen, "{}", p.explain());
    }
    // The rule holds over a spread of kernels, sizes and tolerances.
    for spec in ["uniform:length=9,angle=30", "accel:length=40", "disc:radius=3", "still"] {
        for (out, tolerance) in [(64, 1e-12), (512, 1e-6), (2048, 1e-3), (4096, 1e-1)] {
            checked_choice(spec, out, 3, tolerance);
        }
    }
}

#[test]
fn calibration_files_round_trip() {
    let text = Costs::default().to_toml();
    assert_eq!(Costs::parse(&text, "t").unwrap(), Costs::default());
}

#[test]
fn the_full_frame_constant_runs_from_the_small_to_the_large_transform() {
    use blurlab::convolve::planner::{LARGE_TRANSFORM, SMALL_TRANSFORM};
    use blurlab::convolve::Precision;
    let c = Costs::default();
    for (p, small, large) in [
        (Precision::F64, c.get(&FFT), c.get(&FFT_LARGE)),
        (Precision::F32, c.get(&FFT32), c.get(&FFT32_LARGE)),
    ] {
        assert_eq!(full_frame(&c, p, 16), small, "{p:?}: below the small size");
        assert_eq!(full_frame(&c, p, SMALL_TRANSFORM), small, "{p:?}");
        assert_eq!(full_frame(&c, p, LARGE_TRANSFORM), large, "{p:?}");
        assert_eq!(
            full_frame(&c, p, 4 * LARGE_TRANSFORM),
            large,
            "{p:?}: past the large size"
        );
        // Halfway in log₂ N (the geometric mean of the two sizes) is halfway between the constants.
        let mid = ((SMALL_TRANSFORM as f64) * (LARGE_TRANSFORM as f64)).sqrt() as usize;
        assert!(
            (full_frame(&c, p, mid) - (small + large) / 2.0).abs() <= 1e-9 * large,
            "{p:?}"
        );
        // Monotone from the one to the other (on the development machine the f32 constant
        // falls with size; the f64 one rises).
        let mut last = small;
        for k in 0..=16 {
            let cells = (SMALL_TRANSFORM as f64 * 16f64.powf(k as f64 / 16.0)) as usize;
            let v = full_frame(&c, p, cells);
            assert!((v - last) * (large - small) >= 0.0, "{p:?}: not monotone at {cells}");
            last = v;
        }
    }
}

#[test]
fn every_engine_declares_its_constants_and_as_many_calibration_problems() {
    let costs = Costs::default();
    let keys: Vec<&str> = costs.entries().iter().map(|e| e.0).collect();
    for e in ENGINES {
        assert_eq!(
            e.constants().len(),
            e.calibration().len(),
            "{}: one calibration problem per constant",
            e.name()
        );
        for c in e.constants() {
            assert!(
                keys.contains(&c.key),
                "{}: `{}` missing from the costs",
                e.name(),
                c.key
            );
            assert_eq!(costs.get(c), c.shipped, "{}", c.key);
        }
    }
    // The calibration file holds exactly these keys, in this order, and nothing else.
    let declared: Vec<&str> = planner::constants().iter().map(|c| c.key).collect();
    assert_eq!(keys, declared);
    assert!(Costs::parse(&format!("{}unknown = 1.0\n", costs.to_toml()), "t").is_err());
}
