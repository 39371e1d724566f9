//! The machine's limits beside the spatial engines (`reports/roofline.md`): its arithmetic peak
//! in f64 and f32 measured by independent multiply-add chains on one thread, with the widest
//! vectors it has, and its memory bandwidth measured by a triad over arrays far larger than the
//! caches; then each engine's achieved rate on the peers cases, one thread, so a reader sees how
//! far each engine is from the limit that bounds it.

use super::bench::time;
use super::peers_data::{case, CASES};
use blurlab::convolve::{EngineKind, Problem};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

type R<T> = blurlab::Result<T>;

/// Independent chains: twelve vector registers, enough to cover the multiplier's and the
/// adder's latency on two pipes each.
const CHAINS: usize = 12;

/// Steps of every chain per timed run.
const STEPS: usize = 2_000_000;

/// What one thread of this machine can do, measured.
#[derive(Debug, Clone, Copy)]
pub struct Peaks {
    /// f64 multiply then add (two operations; what the engines execute), GFLOP/s.
    pub f64_mul_add: f64,
    /// f64 fused multiply-add (the hardware's peak where it has FMA), GFLOP/s.
    pub f64_fma: f64,
    /// f32 multiply then add, GFLOP/s.
    pub f32_mul_add: f64,
    /// Triad `a = b + s·c` over 3 × 128 MiB, one thread, GB/s (reads and writes counted).
    pub bandwidth: f64,
    /// The same with every thread.
    pub bandwidth_all: f64,
    /// The vector width the chains ran with.
    pub isa: &'static str,
}

/// The operation a chain repeats.
#[derive(Clone, Copy, PartialEq)]
enum Op {
    /// f64 `a·m + c`, rounded twice.
    MulAdd64,
    /// f64 `fma(a, m, c)`.
    Fused64,
    /// f32 `a·m + c`.
    MulAdd32,
}

/// [`CHAINS`] vector registers stepped [`STEPS`] times with AVX2 intrinsics (written by hand:
/// given the same loop in plain Rust the compiler reached 4.3 GFLOP/s in f64 against 91 in f32,
/// so what it made of it is not a measure of the machine). Returns the lanes' sum and the
/// operations done.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn chains_avx2(op: Op) -> (f64, f64) {
    use std::arch::x86_64::*;
    // Twelve named registers (an array of them went through memory each step).
    macro_rules! run {
        ($set:ident, $step:expr, $add:ident, $store:ident, $t:ty, $lanes:expr, $m:expr, $c:expr) => {{
            let (m, c) = ($set($m), $set($c));
            let [mut a0, mut a1, mut a2, mut a3, mut a4, mut a5] = [$set(1.0); 6];
            let [mut a6, mut a7, mut a8, mut a9, mut a10, mut a11] = [$set(1.0); 6];
            for _ in 0..STEPS {
                a0 = $step(a0, m, c);
                a1 = $step(a1, m, c);
                a2 = $step(a2, m, c);
                a3 = $step(a3, m, c);
                a4 = $step(a4, m, c);
                a5 = $step(a5, m, c);
                a6 = $step(a6, m, c);
                a7 = $step(a7, m, c);
                a8 = $step(a8, m, c);
                a9 = $step(a9, m, c);
                a10 = $step(a10, m, c);
                a11 = $step(a11, m, c);
            }
            let sum = [a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11]
                .iter()
                .fold(a0, |s, a| $add(s, *a));
            let mut lanes = [0.0 as $t; $lanes];
            $store(lanes.as_mut_ptr(), sum);
            (lanes.iter().sum::<$t>() as f64, (2 * $lanes * CHAINS * STEPS) as f64)
        }};
    }
    let (m, c) = (std::hint::black_box(0.999_999), std::hint::black_box(1e-7));
    match op {
        Op::MulAdd32 => run!(
            _mm256_set1_ps,
            |a, m, c| _mm256_add_ps(_mm256_mul_ps(a, m), c),
            _mm256_add_ps,
            _mm256_storeu_ps,
            f32,
            8,
            m as f32,
            c as f32
        ),
        Op::Fused64 => run!(
            _mm256_set1_pd,
            |a, m, c| _mm256_fmadd_pd(a, m, c),
            _mm256_add_pd,
            _mm256_storeu_pd,
            f64,
            4,
            m,
            c
        ),
        Op::MulAdd64 => run!(
            _mm256_set1_pd,
            |a, m, c| _mm256_add_pd(_mm256_mul_pd(a, m), c),
            _mm256_add_pd,
            _mm256_storeu_pd,
            f64,
            4,
            m,
            c
        ),
    }
}

/// The same chains without vectors (a machine without AVX2).
fn chains_scalar(op: Op) -> (f64, f64) {
    let (m, c) = (std::hint::black_box(0.999_999f64), std::hint::black_box(1e-7f64));
    let mut acc = [1.0f64; CHAINS];
    for _ in 0..STEPS {
        for a in acc.iter_mut() {
            *a = if op == Op::Fused64 { a.mul_add(m, c) } else { *a * m + c };
        }
    }
    (acc.iter().sum(), (2 * CHAINS * STEPS) as f64)
}

/// One timed run of the chains of `op`: (GFLOP/s, the vector width used).
fn run_chains(op: Op) -> (f64, &'static str) {
    let start = Instant::now();
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
        // SAFETY: both features checked on the line above.
        let (v, flops) = unsafe { chains_avx2(op) };
        std::hint::black_box(v);
        return (flops / start.elapsed().as_secs_f64() / 1e9, "AVX2 with FMA (256-bit)");
    }
    let (v, flops) = chains_scalar(op);
    std::hint::black_box(v);
    (flops / start.elapsed().as_secs_f64() / 1e9, "scalar")
}

/// GFLOP/s of the chains of `op`: the best of nine runs (a peak, so the fastest run: a shared machine only ever slows it).
fn peak(op: Op) -> (f64, &'static str) {
    let runs: Vec<(f64, &'static str)> = (0..9).map(|_| run_chains(op)).collect();
    let best = runs.iter().map(|r| r.0).fold(0.0, f64::max);
    (best, runs[0].1)
}

/// Triad GB/s over 3 × 128 MiB, best of five, on the current rayon pool.
fn triad() -> f64 {
    use rayon::prelude::*;
    let n = 128 << 17; // 128 MiB of f64
    let (b, c) = (vec![1.0f64; n], vec![2.0f64; n]);
    let mut a = vec![0.0f64; n];
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let start = Instant::now();
        a.par_chunks_mut(1 << 16)
            .zip(b.par_chunks(1 << 16).zip(c.par_chunks(1 << 16)))
            .for_each(|(a, (b, c))| {
                for ((a, b), c) in a.iter_mut().zip(b).zip(c) {
                    *a = b + 3.0 * c;
                }
            });
        best = best.min(start.elapsed().as_secs_f64());
        std::hint::black_box(&a);
    }
    (3 * 8 * n) as f64 / best / 1e9
}

/// The machine's peaks.
pub fn peaks() -> Peaks {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let (f64_mul_add, isa) = peak(Op::MulAdd64);
    Peaks {
        f64_mul_add,
        f64_fma: peak(Op::Fused64).0,
        f32_mul_add: peak(Op::MulAdd32).0,
        bandwidth: one.install(triad),
        bandwidth_all: triad(),
        isa,
    }
}

/// Operations an engine executes on a problem, where they can be counted exactly: `direct` every
/// cell, `sparse` the non-zeros, `separable` its two passes (one multiply and one add each).
fn executed_flops(engine: EngineKind, p: &Problem) -> Option<f64> {
    let w = &p.kernel.weights;
    let outputs = (p.out.w * p.out.h) as f64;
    match engine.name() {
        "direct" => Some(2.0 * w.len() as f64 * outputs),
        "sparse" => Some(2.0 * p.kernel.nonzeros() as f64 * outputs),
        "separable" => {
            let columns = w.columns().into_iter().filter(|c| c.iter().any(|v| *v != 0.0)).count();
            let rows = w.rows().into_iter().filter(|r| r.iter().any(|v| *v != 0.0)).count();
            let padded_rows = p.padded[0].nrows();
            Some(2.0 * (columns * padded_rows * p.out.w) as f64 + 2.0 * rows as f64 * outputs)
        }
        _ => None,
    }
}

/// The spatial engines the table times on each case.
const ENGINES: [&str; 5] = ["direct", "sparse", "separable", "running", "lattice"];

/// Writes `reports/roofline.md` into `out`.
pub fn report(out: &Path) -> R<()> {
    let p = peaks();
    let mut md = format!(
        "# The machine's limits and the spatial engines\n\nGenerated by `cargo run --release -p blurlab-lab --bin convolution -- roofline`. \
         One thread throughout but for the all-thread bandwidth; vector width of the peak chains: {} (an AVX-512 machine's engines use 512-bit vectors, so there they can pass this peak).\n\n\
         | limit | measured |\n|---|---|\n\
         | f64 multiply then add ({CHAINS} independent vector chains) | {:.1} GFLOP/s |\n\
         | f64 fused multiply-add | {:.1} GFLOP/s |\n\
         | f32 multiply then add | {:.1} GFLOP/s |\n\
         | memory, triad over 3 × 128 MiB, one thread | {:.1} GB/s |\n\
         | memory, triad, every thread ({}) | {:.1} GB/s |\n\n",
        p.isa,
        p.f64_mul_add,
        p.f64_fma,
        p.f32_mul_add,
        p.bandwidth,
        rayon::current_num_threads(),
        p.bandwidth_all
    );
    md.push_str(
        "Each engine on the peers cases (the images and kernels `analysis/peers` compares with OpenCV \
         and SciPy), one thread, median of 5 runs after a warm-up. *Executed* is the engine's own \
         multiplies and adds where they can be counted exactly (direct: every kernel cell; sparse: \
         the non-zeros; separable: its two passes), against the multiply-then-add peak the engines' \
         code can reach (they use no fused multiply-add, so their results are the same bits on \
         every machine). *Direct-equivalent* is 2 · non-zeros · outputs over the time: the rate a \
         direct sum would need to match the engine. *Memory* is the padded input read once and the \
         output written once over the time, against the one-thread triad.\n\n\
         | case | kernel non-zeros | engine | time | executed GFLOP/s | of the peak | direct-equivalent GFLOP/s | memory GB/s | of the bandwidth |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    for (name, _, spec) in CASES {
        let (_, problem) = case(name)?;
        for e in ENGINES {
            let engine = EngineKind::from_name(e).expect("a registered engine");
            // `direct` sums every cell of the bounding box: timed only where most cells are
            // non-zero (on the 512 px 45° line it takes 14 s for 363 non-zeros).
            let dense = problem.kernel.weights.len() <= 2 * problem.kernel.nonzeros();
            if !engine.engine().supports(&problem.kernel) || (e == "direct" && !dense) {
                continue;
            }
            let t = one.install(|| time(&problem, engine, 5));
            let outputs = (problem.out.w * problem.out.h) as f64;
            let equivalent = 2.0 * problem.kernel.nonzeros() as f64 * outputs / t / 1e9;
            let bytes = 8.0 * (problem.padded[0].len() as f64 + outputs);
            let executed = executed_flops(engine, &problem).map(|f| f / t / 1e9);
            let cell = |v: Option<f64>, d: usize| v.map_or("—".to_string(), |v| format!("{v:.d$}"));
            let _ = writeln!(
                md,
                "| {name} (`{spec}`) | {} | {e} | {:.2} ms | {} | {} | {:.1} | {:.2} | {:.0} % |",
                problem.kernel.nonzeros(),
                t * 1e3,
                cell(executed, 1),
                executed.map_or("—".to_string(), |x| format!("{:.0} %", 100.0 * x / p.f64_mul_add)),
                equivalent,
                bytes / t / 1e9,
                100.0 * bytes / t / 1e9 / p.bandwidth
            );
        }
    }
    blurlab::io::write_atomic(&out.join("roofline.md"), md.as_bytes())
}
