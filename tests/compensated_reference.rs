//! Every engine against a reference that is exact to well below the engines' own bounds (written
//! here apart from the library's `compensated_reference`, which must equal it): the
//! compensated dot product (Ogita, Rump & Oishi's Dot2: TwoProduct by fused multiply-add and
//! TwoSum), so each engine's *own* stated error model is tested, not its model plus the direct
//! sum's (as `convolve.rs`'s agreement test must, its reference being an f64 sum itself).
//!
//! Dot2's result `r` for `Σ wᵢxᵢ` satisfies `|r − Σ wᵢxᵢ| ≤ ε|Σ wᵢxᵢ| + γ_n² Σ|wᵢxᵢ|` (Ogita,
//! Rump & Oishi 2005, Prop. 5.5), so an engine within its bound `b` of the exact sum is within
//! `b + ε‖k‖₁ max|x| + γ_n² ‖k‖₁ max|x|` of `r`.

use blurlab::bands::Bands;
use blurlab::convolve::planner::gamma;
use blurlab::convolve::*;
use blurlab::numeric::two_sum;
use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options};
use ndarray::Array2;
use proptest::prelude::*;

fn kernel(specs: &[&str]) -> Kernel {
    Kernel::from_psf(&psf::build(&Model::from_specs(specs).unwrap(), &Options::default()).unwrap()).unwrap()
}

/// Dot2 valid convolution of a padded window (the engines' definition of the output cell).
fn compensated(pad: &Array2<f64>, k: &Kernel, (ow, oh): (usize, usize)) -> Array2<f64> {
    let (kw, kh) = k.size();
    let cells: Vec<(usize, usize, f64)> = k.nonzero_cells();
    Array2::from_shape_fn((oh, ow), |(oy, ox)| {
        let (mut s, mut c) = (0.0, 0.0);
        for &(j, i, w) in &cells {
            let x = pad[[oy + kh - 1 - j, ox + kw - 1 - i]];
            let p = w * x;
            let e = w.mul_add(x, -p);
            let (t, f) = two_sum(s, p);
            s = t;
            c += e + f;
        }
        s + c
    })
}

/// The first engine taking `k` that is further from the compensated reference than its own
/// bound (as the planner states it) plus the reference's, with its figures; `None` when none is.
fn offender(src: &Array2<f64>, k: &Kernel, boundary: Boundary) -> Option<String> {
    let p = Problem::new(&Bands::from(src.clone()), k.clone(), boundary, None).unwrap();
    let plan = planner::Planner::default().plan(&p, 1.0);
    let reference = compensated(&p.padded[0], k, (p.out.w, p.out.h));
    // The library's own Dot2 (the convolution report's reference) is the same sum.
    assert_eq!(
        compensated_reference(&p)[0],
        reference,
        "the library's compensated reference"
    );
    let peak = p.norms.peak.max(f64::MIN_POSITIVE);
    let n = k.nonzeros() as f64;
    let slack = (f64::EPSILON / 2.0 + gamma(n).powi(2)) * k.l1() * peak;
    for e in EngineKind::all().into_iter().filter(|e| e.engine().supports(k)) {
        let bound = plan.estimates.iter().find(|x| x.engine == e).unwrap().error * peak;
        let out = e.engine().run(&p).unwrap();
        let d = blurlab::metrics::max_abs_diff_bands(&out, &Bands::from(reference.clone()));
        if d > bound + slack {
            return Some(format!("{}: {d:e} > {bound:e} + {slack:e}", e.name()));
        }
    }
    None
}

const SPECS: &[&[&str]] = &[
    &["uniform:length=7.5"],
    &["uniform:length=13,angle=30"],
    &["uniform:length=21,angle=45"],
    &["uniform:length=11,angle=90"],
    &["uniform:length=17.3,angle=153.43494882292202"],
    &["accel:length=6,angle=45"],
    &["disc:radius=2.5"],
    &["uniform:length=9,angle=20", "disc:radius=1.5"],
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, ..ProptestConfig::default() })]

    #[test]
    fn every_engine_is_within_its_own_bound_of_a_compensated_sum(w in 1usize..48, h in 1usize..36, spec in 0..SPECS.len(), wrap in any::<bool>(), seed in any::<u64>()) {
        let src = blurlab::numeric::uniform_noise(w, h, seed);
        let boundary = if wrap { Boundary::Wrap } else { Boundary::Zero };
        let k = kernel(SPECS[spec]);
        prop_assert!(offender(&src, &k, boundary).is_none(), "{:?}: {}", SPECS[spec], offender(&src, &k, boundary).unwrap());
    }
}

/// The cases that stress each model: long lines (running sums over a whole row, lattice chains
/// hundreds of steps long, FFTs of long kernels), on noise, on a constant image (every partial
/// sum as large as it gets) and on values just below 1 (each sum's rounding at its largest
/// relative to the result).
#[test]
fn long_kernels_on_hard_images_stay_within_each_engines_own_bound() {
    let (w, h) = (700, 150);
    let images = [
        ("noise", blurlab::numeric::uniform_noise(w, h, 3)),
        ("ones", Array2::from_elem((h, w), 1.0)),
        (
            "near 1",
            blurlab::numeric::uniform_noise(w, h, 5).mapv(|v| 1.0 - v * 1e-9),
        ),
    ];
    for specs in [
        &["uniform:length=600"][..],
        &["uniform:length=256,angle=90"],
        &["uniform:length=200,angle=45"],
        &["uniform:length=64,angle=30"],
        &["disc:radius=12"],
    ] {
        let k = kernel(specs);
        for (name, src) in &images {
            if let Some(what) = offender(src, &k, Boundary::Zero) {
                panic!("{specs:?} on {name}: {what}");
            }
        }
    }
}
