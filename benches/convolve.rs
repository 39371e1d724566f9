//! Convolution engines over image sizes 256² … 4096², PSF lengths 1 … 1024 px (uniform along x and
//! at 45°, curved and disc PSFs) and 1 or 4 bands. Pairs the planner predicts to take over 2 s are skipped (direct
//! sums with large kernels on large images would take minutes). Filter with e.g.
//! `cargo bench --bench convolve -- 'running/uniform'`.

use blurlab::convolve::planner::Costs;
use blurlab::convolve::{Boundary, Kernel, Problem};
use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options};
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use ndarray::Array2;
use std::time::Duration;

fn kernel(spec: &str) -> Kernel {
    Kernel::from_psf(&psf::build(&Model::from_specs(&[spec]).unwrap(), &Options::default()).unwrap()).unwrap()
}

fn bench(c: &mut Criterion) {
    blurlab::convolve::planner::keep_freed_memory();
    // The shipped constants (benches, like the library, read no calibration file): they only
    // decide which engines are worth timing.
    let costs = Costs::default();
    let families = [
        ("uniform", "uniform:length={}"),
        // 45°: the lattice engine's case (a 4-cell difference along (1, 1) at any length).
        ("uniform45", "uniform:length={},angle=45"),
        ("curved", "accel:length={},angle=25"),
        ("disc", "disc:radius={}"),
    ];
    for size in [256usize, 1024, 4096] {
        for bands in [1usize, 4] {
            let imgs = blurlab::bands::Bands::from_fn(bands, |b| {
                Array2::from_shape_fn((size, size), |(y, x)| ((x * 31 + y * 17 + b) % 97) as f64 / 97.0)
            })
            .expect("bands of one size");
            for (family, pattern) in families {
                for len in [1usize, 8, 64, 1024] {
                    let param = if family == "disc" {
                        (len as f64 / 2.0).max(0.5)
                    } else {
                        len as f64
                    };
                    let k = kernel(&pattern.replace("{}", &param.to_string()));
                    let p = Problem::new(&imgs, k.clone(), Boundary::Zero, None).unwrap();
                    let est = blurlab::convolve::planner::Planner::new(costs).plan(&p, f64::INFINITY);
                    let mut g = c.benchmark_group(format!("{family}/{size}²/{bands}b"));
                    g.sample_size(10)
                        .warm_up_time(Duration::from_millis(200))
                        .measurement_time(Duration::from_secs(1));
                    for e in est.estimates.iter().filter(|e| e.supported && e.time < 2.0) {
                        g.bench_with_input(BenchmarkId::new(e.engine.name(), len), &p, |b, p| {
                            b.iter(|| e.engine.engine().run(p).unwrap())
                        });
                    }
                    g.finish();
                }
            }
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
