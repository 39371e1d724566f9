//! Predicts each engine's time and error for a problem and picks the cheapest engine whose
//! predicted error meets the tolerance.
//!
//! **Time model** (seconds, constants in [`Costs`](crate::convolve::planner::Costs), measured by `blurlab calibrate`):
//! `direct: c·B·O·K`, `sparse: c·B·O·nnz` (the same `c`: one inner loop), `separable: c·B·(P_h·O_w·nnz_r + O·nnz_c)`,
//! `running: c·B·O·runs + c'·B·P` (`P` padded cells, the prefix sums), `lattice: c_d·B·(O·nnz(D) + S·nnz) + c'·B·O`
//! (`D` the kernel's difference along its step, `S` seed cells), `fft/fft32: c(nm)·(2B + 1)·nm·log₂(nm)` (`c` rising from the small to the large transform's constant, [`Costs::full_frame`](crate::convolve::planner::Costs::full_frame)), `overlap-save: c·(2B·T + 1)·nm·log₂(nm)`
//! with `B` bands, `O` output cells, `K` kernel cells, `P_h` padded rows, `n × m` transform size,
//! `T` tiles; every engine also pays `overhead + per_output·B·O`.
//!
//! **Error model** (max absolute error per output, relative to the source's peak `X`):
//! direct and sparse `γ_K Σ|w|` (K terms summed, `ε = 2⁻⁵³`); separable `γ_{kw+kh} Σ|w|` plus the
//! rank-1 residual; running `4 ε` per run plus the interior-weight deviation; lattice the chain
//! bound of THEORY §7.4; FFT, f32 FFT and
//! overlap-save the one derived FFT bound, [`crate::spectrum::fft_convolution_bound`] (THEORY
//! §7.2), from the source's and the kernel's norms. Each engine states its own model in
//! [`crate::convolve::Engine::estimate`].

pub use super::model::{gamma, nlogn, Costs, KernelFacts, Shape, EPS32, EPS64, LARGE_TRANSFORM, SMALL_TRANSFORM};

use super::kernel::Kernel;
use super::registry::EngineKind;
use crate::error::Result;
use std::fmt::Write as _;

/// The tolerance `blurlab blur` plans for unless told otherwise: below half a 16-bit step
/// (`0.5/65535 ≈ 7.6e-6`) relative to the peak, so the engine's error cannot change a 16-bit
/// output by a code value.
pub const DEFAULT_TOLERANCE: f64 = 5e-6;

/// One engine's prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The engine.
    pub engine: EngineKind,
    /// Whether it can run this kernel.
    pub supported: bool,
    /// Predicted seconds.
    pub time: f64,
    /// Predicted max error relative to the source's peak.
    pub error: f64,
}

/// The planner's decision.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Every engine's prediction.
    pub estimates: Vec<Estimate>,
    /// The engine chosen.
    pub choice: EngineKind,
    /// Why.
    pub reason: String,
}

/// Asks every engine of the registry for its prediction on `shape` and `kernel` and picks the
/// cheapest within `tolerance`.
pub fn plan(shape: Shape, facts: &KernelFacts, tolerance: f64, costs: &Costs) -> Plan {
    let base = costs.overhead + costs.per_output * shape.bands as f64 * shape.cells();
    let estimates: Vec<Estimate> = EngineKind::all()
        .into_iter()
        .map(|engine| match engine.engine().estimate(&shape, facts, costs) {
            Some((time, error)) => Estimate {
                engine,
                supported: true,
                time: time + base,
                error,
            },
            None => Estimate {
                engine,
                supported: false,
                time: f64::INFINITY,
                error: f64::INFINITY,
            },
        })
        .collect();
    let ok: Vec<&Estimate> = estimates
        .iter()
        .filter(|e| e.supported && e.error <= tolerance)
        .collect();
    // Ties (a kernel with no zero weight costs `direct` and `sparse` the same) go to `sparse`:
    // the same arithmetic, measured slightly faster here (`reports/convolution.md`).
    let rank = |e: &&Estimate| (e.time, e.engine == EngineKind::DIRECT);
    let (choice, reason) = match ok
        .iter()
        .min_by(|a, b| rank(a).partial_cmp(&rank(b)).unwrap_or(std::cmp::Ordering::Equal))
    {
        Some(best) => {
            let runner = ok
                .iter()
                .filter(|e| e.engine != best.engine)
                .min_by(|a, b| a.time.total_cmp(&b.time));
            let why = match runner {
                Some(r) => format!("`{}` is the fastest engine within tolerance {tolerance:.1e} ({:.3} ms predicted; next `{}` at {:.3} ms)", best.engine.name(), best.time * 1e3, r.engine.name(), r.time * 1e3),
                None => format!("`{}` is the only engine within tolerance {tolerance:.1e}", best.engine.name()),
            };
            (best.engine, why)
        }
        None => (
            EngineKind::DIRECT,
            format!(
                "no engine's predicted error meets tolerance {tolerance:.1e}; `direct` has the smallest error model"
            ),
        ),
    };
    Plan {
        estimates,
        choice,
        reason,
    }
}

impl Plan {
    /// A table of every engine's prediction and the reason for the choice.
    pub fn explain(&self) -> String {
        let mut s = String::from("engine        supported   predicted time   predicted error (× peak)\n");
        for e in &self.estimates {
            let mark = if e.engine == self.choice { " <- chosen" } else { "" };
            if e.supported {
                let _ = writeln!(
                    s,
                    "{:<13} yes         {:>11.3} ms   {:>10.2e}{mark}",
                    e.engine.name(),
                    e.time * 1e3,
                    e.error
                );
            } else {
                let _ = writeln!(
                    s,
                    "{:<13} no (kernel is not {})",
                    e.engine.name(),
                    e.engine.engine().requirement()
                );
            }
        }
        let _ = writeln!(s, "{}", self.reason);
        s
    }
}

/// One timed problem of the calibration: an engine and the prepared problem it runs.
struct Job {
    engine: EngineKind,
    problem: super::problem::Problem,
}

/// Medians of `rounds` rounds in which every `(engine, problem)` runs once, in turn, after one
/// warm-up run each (plans, pages): a slow spell of a shared machine then hits them all alike,
/// so their ratios, which are what the planner compares, hold while the machine's speed
/// drifts. Timed one engine after another (seven runs each), one calibration's
/// `overlap-save`/`fft` ratio came out 1.64 where batches of runs gave medians of 0.97–1.03.
/// Used by `calibrate` and by the convolution report's planner grids.
pub fn interleaved_medians(jobs: &[(EngineKind, &super::problem::Problem)], rounds: usize) -> Result<Vec<f64>> {
    for (engine, problem) in jobs {
        let _ = engine.engine().run(problem);
    }
    let mut t = vec![Vec::with_capacity(rounds); jobs.len()];
    for _ in 0..rounds.max(1) {
        for (times, (engine, problem)) in t.iter_mut().zip(jobs) {
            let s = std::time::Instant::now();
            engine.engine().run(problem)?;
            times.push(s.elapsed().as_secs_f64());
        }
    }
    Ok(t.into_iter()
        .map(|mut v| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        })
        .collect())
}

/// The engines whose constant is one timing divided by its model's units, in calibration-file
/// order, with whether each is timed on the large (2048²) band; `sparse` shares `direct`'s
/// constant (one inner loop), so it is not timed.
const PER_ENGINE: [(EngineKind, bool); 8] = [
    (EngineKind::SEPARABLE, false),
    (EngineKind::LATTICE, false),
    (EngineKind::FFT, false),
    (EngineKind::FFT, true),
    (EngineKind::FFT32, false),
    (EngineKind::FFT32, true),
    (EngineKind::OVERLAP_SAVE, false),
    (EngineKind::OVERLAP_SAVE32, false),
];

/// Measures the time constants on this machine, on a 512² band (medians of 7 interleaved
/// rounds, `interleaved_medians`): the fixed overhead from a 16² problem; `per_output` and
/// `direct` from a 1-cell and a 289-cell kernel; the running engine's two constants from a
/// 1-run and a 33-run kernel; every other engine's constant from one kernel it supports, after
/// subtracting the common base cost; and the full-frame transforms' large-transform constants
/// from the same disc on a 2048² band.
pub fn calibrate() -> Result<Costs> {
    use super::problem::{Boundary, Problem};
    use ndarray::Array2;
    keep_freed_memory();
    let psf = |specs: &[&str]| -> Result<Kernel> {
        let p = crate::psf::build(
            &crate::psf::spec::Model::from_specs(specs)?,
            &crate::psf::Options::default(),
        )?;
        Kernel::from_psf(&p)
    };
    let image = crate::numeric::uniform_noise(512, 512, 1);
    let large = crate::numeric::uniform_noise(2048, 2048, 1);
    let tiny = Array2::from_shape_fn((16, 16), |(j, i)| (i + j) as f64);
    let (delta, line, oblique, disc) = (
        psf(&["still"])?,
        psf(&["uniform:length=64"])?,
        psf(&["uniform:length=64,angle=30"])?,
        psf(&["disc:radius=8"])?,
    );
    let job = |img: &Array2<f64>, k: &Kernel, engine: EngineKind| -> Result<Job> {
        let problem = Problem::new(std::slice::from_ref(img), k.clone(), Boundary::Zero, None)?;
        Ok(Job { engine, problem })
    };
    // The jobs, in the order their medians are read below.
    let mut jobs = vec![
        job(&tiny, &delta, EngineKind::DIRECT)?,
        job(&image, &delta, EngineKind::DIRECT)?,
        job(&image, &disc, EngineKind::DIRECT)?,
        job(&image, &line, EngineKind::RUNNING)?,
        job(&image, &oblique, EngineKind::RUNNING)?,
    ];
    for (engine, big) in PER_ENGINE {
        let kernel = if engine == EngineKind::SEPARABLE { &line } else { &disc };
        jobs.push(job(if big { &large } else { &image }, kernel, engine)?);
    }
    let pairs: Vec<_> = jobs.iter().map(|j| (j.engine, &j.problem)).collect();
    let t = interleaved_medians(&pairs, 7)?;
    Ok(constants(&jobs, &t))
}

/// The constants from the calibration jobs' medians `t` (in [`calibrate`]'s order).
fn constants(jobs: &[Job], t: &[f64]) -> Costs {
    // Solves [a1 b1; a2 b2] [x; y] = [t1; t2] for two positive constants.
    let solve = |(t1, a1, b1): (f64, f64, f64), (t2, a2, b2): (f64, f64, f64)| -> (f64, f64) {
        let det = a1 * b2 - a2 * b1;
        let (x, y) = if det.abs() > 0.0 {
            ((t1 * b2 - t2 * b1) / det, (a1 * t2 - a2 * t1) / det)
        } else {
            (t2 / a2, 0.0)
        };
        (x.max(1e-13), y.max(1e-13))
    };
    let overhead = t[0];
    let o = jobs[1].problem.output_cells() as f64;
    let cells = jobs[2].problem.kernel.weights.len() as f64;
    // t − overhead = per_output·O + direct·O·K for K = 1 and K = cells.
    let (per_output, direct) = solve((t[1] - overhead, o, o), (t[2] - overhead, o, o * cells));
    let mut c = Costs {
        overhead,
        per_output,
        direct,
        ..Costs::default()
    };
    let base = |j: &Job| overhead + per_output * j.problem.output_cells() as f64;
    let running = |i: usize| {
        let j = &jobs[i];
        let runs = KernelFacts::of(&j.problem.kernel).runs.map_or(1, |r| r.0) as f64;
        let out = j.problem.output_cells() as f64;
        ((t[i] - base(j)).max(1e-9), out * runs, j.problem.padded[0].len() as f64)
    };
    (c.running, c.running_prefix) = solve(running(3), running(4));
    let unit = Costs {
        overhead: 0.0,
        per_output: 0.0,
        direct: 1.0,
        separable: 1.0,
        running: 1.0,
        running_prefix: 1.0,
        lattice: 1.0,
        fft: 1.0,
        fft_large: 1.0,
        fft32: 1.0,
        fft32_large: 1.0,
        overlap_save: 1.0,
        overlap_save32: 1.0,
    };
    for ((engine, big), (j, t)) in PER_ENGINE.iter().zip(jobs[5..].iter().zip(&t[5..])) {
        let p = &j.problem;
        let est = plan(
            Shape {
                out: (p.out.w, p.out.h),
                bands: 1,
                source: p.norms,
            },
            &KernelFacts::with_stride(&p.kernel, p.stride().cloned()),
            f64::INFINITY,
            &unit,
        );
        let units = est
            .estimates
            .iter()
            .find(|e| e.engine == *engine)
            .map(|e| e.time)
            .unwrap_or(1.0);
        *match (engine.name(), big) {
            ("separable", _) => &mut c.separable,
            ("lattice", _) => &mut c.lattice,
            ("fft", false) => &mut c.fft,
            ("fft", true) => &mut c.fft_large,
            ("fft32", false) => &mut c.fft32,
            ("fft32", true) => &mut c.fft32_large,
            ("overlap-save", _) => &mut c.overlap_save,
            _ => &mut c.overlap_save32,
        } = (t - base(j)).max(1e-9) / units;
    }
    c
}

/// Asks glibc's allocator to keep freed memory in the process (no `mmap` for large blocks, no
/// trimming), so that repeated timings measure computation rather than page faults on freshly
/// mapped memory (which on virtual machines costs microseconds per 4 KiB page and would make a
/// 4-band 1024² direct sum look 30× slower than one band). Used by `calibrate`, the analysis
/// programs and the benches; it changes nothing but the process's memory reuse. No-op elsewhere.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn mallopt(param: i32, value: i32) -> i32;
        }
        const M_TRIM_THRESHOLD: i32 = -1;
        const M_MMAP_MAX: i32 = -4;
        // SAFETY: mallopt only adjusts glibc malloc's tunables; any values are valid.
        unsafe {
            mallopt(M_MMAP_MAX, 0);
            mallopt(M_TRIM_THRESHOLD, i32::MAX);
        }
    }
}
