//! Rasterisation speed: a 1000 px uniform path, a 10,000-segment keyframed path, a 30 px disc
//! and a cascade (motion ⊛ disc ⊛ focal plane).

use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options};
use criterion::{black_box, criterion_group, criterion_main, Criterion};

fn keyframes(n: usize) -> String {
    // A wandering path: 10,000 segments over a ~200 px box.
    let pts: Vec<String> = (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            let x = 100.0 * (1.0 + (7.0 * t).sin()) + 3.0 * (91.0 * t).cos();
            let y = 100.0 * (1.0 + (5.0 * t).cos()) + 3.0 * (77.0 * t).sin();
            format!("[{t},{x},{y}]")
        })
        .collect();
    format!("keyframes:points=[{}]", pts.join(","))
}

fn bench(c: &mut Criterion) {
    let opts = Options::default();
    let cases = [
        ("uniform 1000 px", vec!["uniform:length=1000,angle=17".to_string()]),
        ("keyframes 10000 segments", vec![keyframes(10_000)]),
        ("disc 30 px", vec!["disc:radius=30".to_string()]),
        (
            "cascade uniform 40 px + disc 5 px + focal-plane d=0.25",
            vec![
                "uniform:length=40".to_string(),
                "disc:radius=5".to_string(),
                "focal-plane:cutoff=0.25".to_string(),
            ],
        ),
    ];
    let mut g = c.benchmark_group("rasterise");
    for (name, specs) in cases {
        let model = Model::from_specs(&specs).unwrap();
        g.bench_function(name, |b| b.iter(|| psf::build(black_box(&model), &opts).unwrap()));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
