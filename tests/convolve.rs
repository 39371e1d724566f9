//! Convolution engines: agreement with the direct f64 reference within each engine's stated
//! error model, energy, no wrap-around, overlap-save's tiles, boundary modes, regions of
//! interest, determinism, running and lattice sums, and the f32 error model on a 4096² image
//! (the planner's tests are in `planner.rs`).

use blurlab::bands::Bands;
use blurlab::convolve::planner::{Costs, KernelFacts, Shape};
use blurlab::convolve::*;
use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options};
use ndarray::Array2;
use proptest::prelude::*;

fn kernel(specs: &[&str]) -> Kernel {
    Kernel::from_psf(&psf::build(&Model::from_specs(specs).unwrap(), &Options::default()).unwrap()).unwrap()
}

fn image(w: usize, h: usize, seed: u64) -> Array2<f64> {
    blurlab::numeric::uniform_noise(w, h, seed)
}

fn max_diff(a: &Bands, b: &Bands) -> f64 {
    blurlab::metrics::max_abs_diff_bands(a, b)
}

/// `engine`'s error model on this problem, in the source's units: the summation bound
/// `γₙ ‖k‖₁ max|x|` of the exact-sum engines, or the derived FFT bound of THEORY §7.2 (see
/// `the_planner_reports_the_derived_error_models`, which checks the planner uses exactly these).
fn engine_bound(bands: &Bands, k: &Kernel, boundary: Boundary, roi: Option<Rect>, engine: EngineKind) -> f64 {
    let p = Problem::new(bands, k.clone(), boundary, roi).unwrap();
    let est = planner::Planner::default().plan(&p, 1.0);
    let e = est.estimates.iter().find(|e| e.engine == engine).unwrap();
    e.error * p.norms.peak.max(f64::MIN_POSITIVE)
}

/// The bound on `|engine − direct|`: both engines' models, since `direct` has its own (tiny)
/// error.
fn model_error(bands: &Bands, k: &Kernel, boundary: Boundary, engine: EngineKind) -> f64 {
    engine_bound(bands, k, boundary, None, engine) + engine_bound(bands, k, boundary, None, EngineKind::DIRECT)
}

const SPECS: &[&[&str]] = &[
    &["uniform:length=7.5"],
    &["uniform:length=13,angle=30"],
    &["uniform:length=9,angle=100"],
    &["accel:length=6,angle=45"],
    &["harmonic:amplitude=3,period=0.5"],
    &["disc:radius=2.5"],
    &["uniform:length=60"],
    &["still"],
    &["uniform:length=21,angle=45"],
    &["uniform:length=17.3,angle=153.43494882292202"],
    &["uniform:length=11,angle=90"],
];

fn boundary_strategy() -> impl Strategy<Value = Boundary> {
    prop_oneof![
        Just(Boundary::Zero),
        Just(Boundary::Clamp),
        Just(Boundary::Reflect),
        Just(Boundary::Wrap)
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn every_engine_matches_direct_within_its_model(w in 1usize..40, h in 1usize..30, bands in 1usize..4, spec in 0..SPECS.len(), boundary in boundary_strategy(), seed in any::<u64>()) {
        let k = kernel(SPECS[spec]);
        let imgs = Bands::from_fn(bands, |b| image(w, h, seed.wrapping_add(b as u64))).unwrap();
        let reference = convolve(&imgs, &k, boundary, None, EngineKind::DIRECT).unwrap();
        for engine in EngineKind::all() {
            if !engine.engine().supports(&k) {
                continue;
            }
            let out = convolve(&imgs, &k, boundary, None, engine).unwrap();
            let bound = model_error(&imgs, &k, boundary, engine);
            let d = max_diff(&out, &reference);
            prop_assert!(d <= bound, "{} {:?} {:?}: {d:e} > {bound:e}", engine.name(), SPECS[spec], boundary);
        }
    }
}

#[test]
fn energy_is_conserved_when_nothing_leaves_the_image() {
    // Content in the middle, margins wider than the kernel: Σ out = Σ in.
    let mut img = Array2::zeros((80, 120));
    img.slice_mut(ndarray::s![30..50, 40..80]).assign(&image(40, 20, 7));
    let total: f64 = img.sum();
    for specs in [
        &["uniform:length=20,angle=30"][..],
        &["disc:radius=6"],
        &["uniform:length=25"],
    ] {
        let k = kernel(specs);
        for engine in EngineKind::all() {
            if !engine.engine().supports(&k) {
                continue;
            }
            let out = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, None, engine).unwrap();
            // Σ out = Σw · Σ in exactly; each output is within the engine's model, the weights
            // sum to 1 within |Σw − 1|, and the two sums here add γ_N of their absolute sums.
            let n = out[0].len() as f64;
            let weights = k.weights.sum();
            let got = out[0].sum();
            let slack = engine_bound(&Bands::from(img.clone()), &k, Boundary::Zero, None, engine) * n
                + (weights - 1.0).abs() * total
                + planner::gamma(n) * (out[0].mapv(f64::abs).sum() + total);
            assert!(
                (got - total).abs() <= slack,
                "{} {specs:?}: {:e} > {slack:e}",
                engine.name(),
                (got - total).abs()
            );
        }
    }
}

#[test]
fn psf_longer_than_the_image_does_not_wrap() {
    // One bright pixel at the left of a 32-wide image, blurred 100 px to the right: with zero
    // boundaries the row holds exactly the kernel's first 32 - x weights, and nothing wraps
    // around to the left.
    let mut img = Array2::zeros((3, 32));
    img[[1, 2]] = 1.0;
    let k = kernel(&["uniform:length=100"]);
    for engine in [
        EngineKind::FFT,
        EngineKind::FFT32,
        EngineKind::OVERLAP_SAVE,
        EngineKind::RUNNING,
        EngineKind::DIRECT,
    ] {
        let out = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, None, engine).unwrap();
        // The expected values are the kernel's own weights: the engine's model alone.
        let tol = engine_bound(&Bands::from(img.clone()), &k, Boundary::Zero, None, engine);
        for x in 0..32 {
            let expected = if x >= 2 { k.weights[[0, x - 2]] } else { 0.0 };
            assert!((out[0][[1, x]] - expected).abs() <= tol, "{} x = {x}", engine.name());
        }
        assert!(out[0].row(0).iter().chain(out[0].row(2).iter()).all(|v| v.abs() <= tol));
    }
}

#[test]
fn overlap_save_tiles_join_without_seams() {
    // Images of several tiles whose sides are no multiple of the tile's, with small tiles
    // forced (side 48: 12 × 9 tiles and ragged last ones) and the default ones, in both
    // precisions: every output within the engine's own error model of the direct sum. In f64
    // that model is about 1e-10 of the peak, so a tile that read the wrong source block, kept
    // the wrong rows or missed a cell would show; the f32 model is loose (about 0.1 here, the
    // measured error 3e-7), but the tiling is the same generic code.
    let img = image(613, 419, 23);
    for (specs, boundary) in [
        (&["disc:radius=6"][..], Boundary::Zero),
        (&["uniform:length=30,angle=30"], Boundary::Reflect),
    ] {
        let k = kernel(specs);
        let p = Problem::new(&Bands::from(img.clone()), k.clone(), boundary, None).unwrap();
        let reference = convolve(&Bands::from(img.clone()), &k, boundary, None, EngineKind::DIRECT).unwrap();
        let shape = Shape {
            out: (p.out.w, p.out.h),
            bands: 1,
            source: p.norms,
        };
        let direct = engine_bound(&Bands::from(img.clone()), &k, boundary, None, EngineKind::DIRECT);
        for precision in [Precision::F64, Precision::F32] {
            for side in [48, 0] {
                let engine = OverlapSave { side, precision };
                let out = p.assemble(engine.run(&p).unwrap());
                let (_, error) = engine
                    .estimate(&shape, &KernelFacts::of(&k), &Costs::default())
                    .unwrap();
                let bound = error * p.norms.peak + direct;
                let d = max_diff(&out, &reference);
                assert!(d <= bound, "{} side {side} {specs:?}: {d:e} > {bound:e}", engine.name());
            }
        }
    }
}

#[test]
fn overlap_save_sizes_its_tiles_to_the_window_and_the_cache() {
    // A 65² kernel on 1024² keeps the least side, 324 (16 tiles; 432 would need 9 and 576
    // leaves the cache). A 161² kernel's least side, 486, keeps 326 outputs a tile and needs
    // 4 × 4 tiles, where 512 keeps 352 and needs 3 × 3; a 223² kernel's, 768, needs 2 × 2,
    // where one 1296² tile covers the window (as the full frame would). A window one tile
    // covers keeps the least side. None of it depends on the thread count.
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            assert_eq!(OverlapSave::AUTO.side_for(65, 65, (1024, 1024), 1), 324);
            assert_eq!(OverlapSave::AUTO.side_for(161, 161, (1024, 1024), 1), 512);
            assert_eq!(OverlapSave::AUTO.side_for(223, 223, (1024, 1024), 1), 1296);
            assert_eq!(OverlapSave::AUTO.side_for(17, 17, (256, 256), 1), 288);
        });
    }
}

#[test]
fn boundary_modes_do_what_they_say() {
    // A kernel that moves everything 2 px right: out[x] = src[x − 2].
    let k = Kernel {
        weights: Array2::from_shape_vec((1, 3), vec![0.0, 0.0, 1.0]).unwrap(),
        anchor: (0, 0),
    };
    let img = Array2::from_shape_vec((1, 4), vec![1.0, 2.0, 3.0, 4.0]).unwrap();
    let cases = [
        (Boundary::Zero, [0.0, 0.0, 1.0, 2.0]),
        (Boundary::Clamp, [1.0, 1.0, 1.0, 2.0]),
        (Boundary::Reflect, [2.0, 1.0, 1.0, 2.0]),
        (Boundary::Wrap, [3.0, 4.0, 1.0, 2.0]),
    ];
    for (b, expected) in cases {
        for engine in EngineKind::all() {
            if !engine.engine().supports(&k) {
                continue;
            }
            let out = convolve(&Bands::from(img.clone()), &k, b, None, engine).unwrap();
            let got: Vec<f64> = out[0].row(0).to_vec();
            // The expected values are exact, so the limit is the engine's own error model
            // alone (its bound with the exact answer in place of `direct`).
            let bound = engine_bound(&Bands::from(img.clone()), &k, b, None, engine);
            for (g, e) in got.iter().zip(expected) {
                assert!(
                    (g - e).abs() <= bound,
                    "{b:?} {}: {got:?}, bound {bound:e}",
                    engine.name()
                );
            }
        }
    }
}

#[test]
fn region_of_interest_blurs_only_its_content() {
    let img = image(60, 40, 3);
    let roi = Rect {
        x0: 20,
        y0: 10,
        w: 15,
        h: 12,
    };
    let k = kernel(&["uniform:length=9,angle=20"]);
    let mut masked = Array2::zeros((40, 60));
    masked
        .slice_mut(ndarray::s![10..22, 20..35])
        .assign(&img.slice(ndarray::s![10..22, 20..35]));
    let full = convolve(
        &Bands::from(masked.clone()),
        &k,
        Boundary::Zero,
        None,
        EngineKind::DIRECT,
    )
    .unwrap();
    for engine in [
        EngineKind::DIRECT,
        EngineKind::SPARSE,
        EngineKind::FFT,
        EngineKind::RUNNING,
    ] {
        let out = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, Some(roi), engine).unwrap();
        // Against `direct` on the masked image: each side within its own model.
        let bound = engine_bound(&Bands::from(img.clone()), &k, Boundary::Zero, Some(roi), engine)
            + engine_bound(
                &Bands::from(masked.clone()),
                &k,
                Boundary::Zero,
                None,
                EngineKind::DIRECT,
            );
        let d = max_diff(&out, &full);
        assert!(d <= bound, "{}: {d:e} > {bound:e}", engine.name());
    }
    // The output window is the ROI grown by the kernel's support only.
    let p = Problem::new(&Bands::from(img.clone()), k.clone(), Boundary::Zero, Some(roi)).unwrap();
    assert!(p.out.w < 60 && p.out.h < 40);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let img = image(300, 200, 11);
    for (specs, engine) in [
        (&["disc:radius=4"][..], EngineKind::FFT),
        (&["uniform:length=30,angle=15"], EngineKind::RUNNING),
        (&["disc:radius=4"], EngineKind::OVERLAP_SAVE),
        (&["uniform:length=30"], EngineKind::SEPARABLE),
        (&["disc:radius=4"], EngineKind::DIRECT),
        (&["disc:radius=4"], EngineKind::SPARSE),
        (&["disc:radius=4"], EngineKind::FFT32),
    ] {
        let k = kernel(specs);
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| convolve(&Bands::from(img.clone()), &k, Boundary::Reflect, None, engine).unwrap());
        let four = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| convolve(&Bands::from(img.clone()), &k, Boundary::Reflect, None, engine).unwrap());
        assert!(one[0] == four[0], "{} differs between 1 and 2 threads", engine.name());
    }
}

#[test]
fn lattice_results_do_not_depend_on_how_chains_are_split_into_strips() {
    // One strip a thread, at most one per 256·v_y values of u = v_y·x − v_x·y: on 700×300 the
    // four lines' u span 1027, 1734, 1334 and 700 values, so up to 4, 3, 5 and 2 strips; 2, 3
    // and 6 threads cut them in 2, 3 and (4, 3, 5, 2) strips against one thread's single strip.
    let img = image(700, 300, 13);
    for spec in [
        "uniform:length=40,angle=45",
        "uniform:length=40,angle=116.56505117707799",
        "uniform:length=40,angle=26.56505117707799",
        "uniform:length=40,angle=90",
    ] {
        let k = kernel(&[spec]);
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    convolve(
                        &Bands::from(img.clone()),
                        &k,
                        Boundary::Clamp,
                        None,
                        EngineKind::LATTICE,
                    )
                    .unwrap()
                })
        };
        let one = run(1);
        for threads in [2, 3, 6] {
            assert!(one[0] == run(threads)[0], "{spec}: 1 and {threads} threads differ");
        }
    }
}

#[test]
fn running_sums_stay_non_negative_and_do_not_drift() {
    // A 4000 px row of non-negative values with a 3000 px line: no negatives, and within the
    // running engine's model of the direct sum.
    let mut img = image(4000, 2, 5);
    img.mapv_inplace(|v| if v < 0.7 { 0.0 } else { v * 1e3 });
    let k = kernel(&["uniform:length=3000"]);
    let run = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, None, EngineKind::RUNNING).unwrap();
    let dir = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, None, EngineKind::DIRECT).unwrap();
    assert!(run[0].iter().all(|v| *v >= 0.0));
    assert!(max_diff(&run, &dir) <= model_error(&Bands::from(img.clone()), &k, Boundary::Zero, EngineKind::RUNNING));
}

#[test]
fn running_sums_match_direct_in_row_blocks_and_whole_frames() {
    // Row runs sum their prefixes per block of output rows where the kernel is short (one row:
    // 16-row blocks; 9 rows: 32-row blocks sharing 8 prefix rows) and over the whole frame
    // where the blocks' prefixes would pass 1 MB (33 rows on 520 columns); every output within
    // the engine's model of the direct sum, so a block that read the wrong prefix row shows.
    let img = image(520, 203, 29);
    for spec in [
        "uniform:length=40",
        "uniform:length=30,angle=15",
        "uniform:length=64,angle=30",
    ] {
        let k = kernel(&[spec]);
        let run = convolve(
            &Bands::from(img.clone()),
            &k,
            Boundary::Clamp,
            None,
            EngineKind::RUNNING,
        )
        .unwrap();
        let dir = convolve(&Bands::from(img.clone()), &k, Boundary::Clamp, None, EngineKind::DIRECT).unwrap();
        let bound = model_error(&Bands::from(img.clone()), &k, Boundary::Clamp, EngineKind::RUNNING);
        let d = max_diff(&run, &dir);
        assert!(d <= bound, "{spec} ({:?}): {d:e} > {bound:e}", k.size());
    }
}

#[test]
fn lattice_sums_find_the_step_of_a_rational_slope_and_stay_within_their_bound() {
    // Slopes p/q repeat along (q, p): 45°, 2:1 and vertical motion have 4 or 8 non-zero
    // differences whatever their length; a disc's columns are constant inside, so its
    // difference down a column is its rim; 30° (tan 30° irrational) has no short period.
    for (spec, step, nnz) in [
        ("uniform:length=300,angle=45", (1, 1), Some(4)),
        ("uniform:length=300,angle=26.56505117707799", (2, 1), Some(8)),
        ("uniform:length=300,angle=116.56505117707799", (-1, 2), Some(8)),
        ("uniform:length=300,angle=90", (0, 1), Some(4)),
        ("disc:radius=9", (0, 1), None),
    ] {
        let k = kernel(&[spec]);
        let s = blurlab::convolve::stride(&k).unwrap_or_else(|| panic!("{spec}: no step"));
        assert_eq!(s.step, step, "{spec}");
        assert!(
            nnz.is_none_or(|n| s.diff.len() == n) && 2 * s.diff.len() <= k.nonzeros(),
            "{spec}: {} non-zeros",
            s.diff.len()
        );
        // A long chain (500 rows), against the direct sum, within the model.
        let img = image(160, 500, 9);
        let lat = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, None, EngineKind::LATTICE).unwrap();
        let dir = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, None, EngineKind::SPARSE).unwrap();
        let bound = model_error(&Bands::from(img.clone()), &k, Boundary::Zero, EngineKind::LATTICE);
        let d = max_diff(&lat, &dir);
        assert!(d <= bound, "{spec}: {d:e} > {bound:e}");
    }
    for spec in [
        "uniform:length=300,angle=30",
        "accel:length=40,angle=45",
        "harmonic:amplitude=9,period=0.5",
    ] {
        assert!(
            blurlab::convolve::stride(&kernel(&[spec])).is_none(),
            "{spec} has no short period"
        );
        assert!(!EngineKind::LATTICE.engine().supports(&kernel(&[spec])), "{spec}");
    }
}

#[test]
fn fft32_error_stays_within_the_derived_bound_on_a_4096_image() {
    let img = image(4096, 4096, 17);
    let k = kernel(&["disc:radius=3"]);
    let exact = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, None, EngineKind::FFT).unwrap();
    let f32 = convolve(&Bands::from(img.clone()), &k, Boundary::Zero, None, EngineKind::FFT32).unwrap();
    // The comparison's own error is the f64 engine's bound; both from the one model.
    let f32_bound = model_error(&Bands::from(img.clone()), &k, Boundary::Zero, EngineKind::FFT32);
    let f64_bound = model_error(&Bands::from(img.clone()), &k, Boundary::Zero, EngineKind::FFT);
    let d = max_diff(&f32, &exact);
    assert!(
        d <= f32_bound + f64_bound,
        "f32 error {d:e} > bound {:e}",
        f32_bound + f64_bound
    );
    eprintln!("f32 on 4096²: measured {d:.3e}, derived bound {f32_bound:.3e}");
}

#[test]
fn bad_input_is_refused() {
    let k = kernel(&["uniform:length=3"]);
    assert!(Bands::new(vec![]).is_err());
    let empty = Bands::from(Array2::zeros((0, 5)));
    assert!(Problem::new(&empty, k.clone(), Boundary::Zero, None).is_err());
    assert!(Bands::new(vec![Array2::zeros((4, 5)), Array2::zeros((4, 6))])
        .unwrap_err()
        .to_string()
        .contains("band[1]"));
    let mut nan = Array2::zeros((4, 5));
    nan[[1, 1]] = f64::NAN;
    assert!(Problem::new(&Bands::from(nan), k.clone(), Boundary::Zero, None)
        .unwrap_err()
        .to_string()
        .contains("band[0]"));
    assert!(Problem::new(
        &Bands::from(Array2::zeros((4, 5))),
        k.clone(),
        Boundary::Zero,
        Some(Rect {
            x0: 3,
            y0: 0,
            w: 5,
            h: 1
        })
    )
    .unwrap_err()
    .to_string()
    .contains("roi"));
    let oblique = kernel(&["disc:radius=3"]);
    assert!(convolve(
        &Bands::from(Array2::zeros((4, 5))),
        &oblique,
        Boundary::Zero,
        None,
        EngineKind::SEPARABLE
    )
    .is_err());
}
