//! The [`Planner`](crate::convolve::planner::Planner): it holds the machine's time constants, asks each engine for its predicted
//! time and error on a problem, and picks the cheapest whose predicted error, relative to the
//! source's peak, meets the limit; and [`calibrate`](crate::convolve::planner::calibrate), which measures those constants.
//!
//! **Time model** (seconds, constants in [`Costs`](crate::convolve::planner::Costs), measured by `blurlab calibrate`):
//! `direct: c·B·O·K`, `sparse: c·B·O·nnz` (the same `c`: one inner loop), `separable: c·B·(P_h·O_w·nnz_r + O·nnz_c)`,
//! `running: c·B·O·runs + c'·B·P` (`P` padded cells, the prefix sums), `lattice: c_d·B·(O·nnz(D) + S·nnz) + c'·B·O`
//! (`D` the kernel's difference along its step, `S` seed cells), `fft/fft32: c(nm)·(2B + 1)·nm·log₂(nm)` (`c` rising from the small to the large transform's constant, `full_frame` in the FFT engine's file), `overlap-save: c·(2B·T + 1)·nm·log₂(nm)`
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

pub use super::model::{
    gamma, Calibration, Constant, Costs, KernelFacts, Shape, EPS32, EPS64, LARGE_TRANSFORM, OVERHEAD, PER_OUTPUT,
    SMALL_TRANSFORM,
};
pub use super::registry::constants;

use super::kernel::Kernel;
use super::problem::{Boundary, Problem};
use super::registry::{EngineKind, ENGINES};
use crate::error::Result;
use std::fmt::Write as _;

/// The largest error relative to the image's peak that `blurlab blur` plans for unless told
/// otherwise: below half a 16-bit step (`0.5/65535 ≈ 7.6e-6`), so the engine's error cannot
/// change a 16-bit output by a code value.
pub const DEFAULT_RELATIVE_ERROR: f64 = 5e-6;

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

/// Why the planner chose its engine; [`Plan::explain`] says it in words.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Reason {
    /// The fastest engine whose predicted error meets the limit; the runner-up is the next
    /// fastest that meets it, with its predicted seconds.
    Fastest {
        /// The largest error allowed, relative to the peak.
        relative_error: f64,
        /// The next fastest engine within the limit and its predicted seconds.
        runner_up: Option<(EngineKind, f64)>,
    },
    /// No engine's predicted error meets the limit: the one with the smallest error model.
    NoneMeets {
        /// The largest error allowed, relative to the peak.
        relative_error: f64,
    },
}

/// The planner's decision for one problem: every engine's prediction, the choice and why.
/// [`Plan::run`] runs it.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Every engine's prediction.
    pub estimates: Vec<Estimate>,
    /// The engine chosen.
    pub choice: EngineKind,
    /// Why.
    pub reason: Reason,
}

/// The planner: the machine's time constants, held, and asked to plan problems. Each engine
/// predicts its own time and error (`Engine::estimate`); the planner picks the fastest whose
/// predicted error, relative to the source's peak, meets the limit asked for.
///
/// ```
/// use blurlab::convolve::{planner::Planner, Boundary, Kernel, Problem};
/// let kernel = Kernel::from_psf(&blurlab::psf::build(
///     &blurlab::psf::Model::from_specs(&["uniform:length=201"])?,
///     &blurlab::psf::Options::default(),
/// )?)?;
/// let image = blurlab::bands::Bands::from(ndarray::Array2::<f64>::ones((256, 256)));
/// let problem = Problem::new(&image, kernel, Boundary::Zero, None)?;
/// let plan = Planner::default().plan(&problem, 1e-6);
/// // A long straight line: two prefix-sum lookups a pixel beat 202 products a pixel.
/// assert_eq!(plan.choice.name(), "running");
/// let out = plan.run(&problem)?;
/// assert_eq!(out[0].dim(), (256, 256));
/// # Ok::<(), blurlab::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Planner {
    costs: Costs,
}

impl Planner {
    /// A planner with these constants (`Costs::default()` for the shipped ones).
    pub fn new(costs: Costs) -> Planner {
        Planner { costs }
    }

    /// The constants it plans with.
    pub fn costs(&self) -> &Costs {
        &self.costs
    }

    /// The plan for `problem` within `relative_error` of its peak.
    pub fn plan(&self, problem: &Problem, relative_error: f64) -> Plan {
        let shape = Shape {
            out: (problem.out.w, problem.out.h),
            bands: problem.padded.len(),
            source: problem.norms,
        };
        let facts = KernelFacts::with_stride(&problem.kernel, problem.stride().cloned());
        self.plan_shape(shape, &facts, relative_error)
    }

    /// The plan for a problem known only by its shape and its kernel's facts (what the reports
    /// predict without building the problem).
    pub fn plan_shape(&self, shape: Shape, facts: &KernelFacts, relative_error: f64) -> Plan {
        let base = self.costs.overhead() + self.costs.per_output() * shape.bands as f64 * shape.cells();
        let estimates: Vec<Estimate> = EngineKind::all()
            .into_iter()
            .map(|engine| match engine.engine().estimate(&shape, facts, &self.costs) {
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
            .filter(|e| e.supported && e.error <= relative_error)
            .collect();
        // Ties (a kernel with no zero weight costs `direct` and `sparse` the same) go to `sparse`:
        // the same arithmetic, measured slightly faster (`reports/convolution.md`).
        let rank = |e: &&Estimate| (e.time, e.engine == EngineKind::DIRECT);
        let (choice, reason) = match ok
            .iter()
            .min_by(|a, b| rank(a).partial_cmp(&rank(b)).unwrap_or(std::cmp::Ordering::Equal))
        {
            Some(best) => {
                let runner_up = ok
                    .iter()
                    .filter(|e| e.engine != best.engine)
                    .min_by(|a, b| a.time.total_cmp(&b.time))
                    .map(|r| (r.engine, r.time));
                (
                    best.engine,
                    Reason::Fastest {
                        relative_error,
                        runner_up,
                    },
                )
            }
            None => (EngineKind::DIRECT, Reason::NoneMeets { relative_error }),
        };
        Plan {
            estimates,
            choice,
            reason,
        }
    }
}

impl Plan {
    /// Runs the chosen engine on `problem` (the one planned): the window results, one per band.
    pub fn run(&self, problem: &Problem) -> Result<crate::bands::Bands> {
        self.choice.engine().run(problem)
    }

    /// The chosen engine's prediction.
    pub fn chosen(&self) -> &Estimate {
        self.estimates
            .iter()
            .find(|e| e.engine == self.choice)
            .expect("the chosen engine is among the estimates")
    }

    /// Why the choice was made, in words.
    pub fn why(&self) -> String {
        let chosen = self.chosen();
        match self.reason {
            Reason::Fastest {
                relative_error,
                runner_up: Some((next, time)),
            } => format!(
                "`{}` is the fastest engine within tolerance {relative_error:.1e} ({:.3} ms predicted; next `{}` at {:.3} ms)",
                self.choice.name(),
                chosen.time * 1e3,
                next.name(),
                time * 1e3
            ),
            Reason::Fastest {
                relative_error,
                runner_up: None,
            } => format!(
                "`{}` is the only engine within tolerance {relative_error:.1e}",
                self.choice.name()
            ),
            Reason::NoneMeets { relative_error } => format!(
                "no engine's predicted error meets tolerance {relative_error:.1e}; `{}` has the smallest error model",
                self.choice.name()
            ),
        }
    }

    /// A table of every engine's prediction and the reason for the choice.
    pub fn explain(&self) -> String {
        let name = self
            .estimates
            .iter()
            .map(|e| e.engine.name().len())
            .max()
            .unwrap_or(6)
            .max(6);
        let mut s = format!(
            "{:<name$}   {:<9}   {:>14}   {:>24}\n",
            "engine", "supported", "predicted time", "predicted error (× peak)"
        );
        for e in &self.estimates {
            let mark = if e.engine == self.choice { "  <- chosen" } else { "" };
            if e.supported {
                let _ = writeln!(
                    s,
                    "{:<name$}   {:<9}   {:>14}   {:>24.2e}{mark}",
                    e.engine.name(),
                    "yes",
                    format!("{:.3} ms", e.time * 1e3),
                    e.error
                );
            } else {
                let _ = writeln!(
                    s,
                    "{:<name$}   no (kernel is not {})",
                    e.engine.name(),
                    e.engine.engine().requirement()
                );
            }
        }
        let _ = writeln!(s, "{}", self.why());
        let _ = writeln!(
            s,
            "predicted times are warm runs' (memory reused, as when calibrated); a first run also pays its memory's page faults, which `--compare` measures"
        );
        s
    }
}

/// The problems every calibration times first, for the costs every engine pays: the direct sum
/// of a one-cell kernel on a tiny band (the fixed overhead) and on a 512² band (the per-output
/// cost).
const BASE_CALIBRATION: [Calibration; 2] = [
    Calibration {
        kernel: "still",
        side: 16,
    },
    Calibration {
        kernel: "still",
        side: 512,
    },
];

/// Measures every constant of the cost model on this machine. Each engine's calibration problems
/// ([`crate::convolve::Engine::calibration`]), and the two of `BASE_CALIBRATION` run by `direct`,
/// are timed in interleaved rounds (medians of 7, [`interleaved_medians`]). Every time model is
/// linear in its constants, so each timing is one equation: `t = overhead + per_output·B·O +
/// Σ_c c·u_c`, with `u_c` the engine's own estimate under a unit value of constant `c` and zero
/// for every other; as many problems as constants make a square system, solved at once (a
/// constant measured below 1e-13 s is kept at 1e-13).
pub fn calibrate() -> Result<Costs> {
    keep_freed_memory();
    let mut jobs: Vec<(EngineKind, Problem)> = vec![];
    for c in BASE_CALIBRATION {
        jobs.push((EngineKind::DIRECT, calibration_problem(&c)?));
    }
    for e in ENGINES {
        let kind = EngineKind::from_name(e.name()).expect("a registered engine");
        for c in e.calibration() {
            jobs.push((kind, calibration_problem(c)?));
        }
    }
    let pairs: Vec<_> = jobs.iter().map(|(e, p)| (*e, p)).collect();
    let times = interleaved_medians(&pairs, 7)?;
    Ok(solve_constants(&jobs, &times))
}

/// The problem of one calibration entry: uniform noise of its side, its kernel, zero boundary.
fn calibration_problem(c: &Calibration) -> Result<Problem> {
    let psf = crate::psf::build(
        &crate::psf::spec::Model::from_specs(&[c.kernel])?,
        &crate::psf::Options::default(),
    )?;
    let image = crate::numeric::uniform_noise(c.side, c.side, 1);
    Problem::new(
        &crate::bands::Bands::new(vec![image])?,
        Kernel::from_psf(&psf)?,
        Boundary::Zero,
        None,
    )
}

/// The constants from the timings `times` of `jobs`: row `j` of the system is the model's units
/// of each constant for job `j` (its estimate under a unit value of that constant alone).
fn solve_constants(jobs: &[(EngineKind, Problem)], times: &[f64]) -> Costs {
    let all = constants();
    let zero = all
        .iter()
        .fold(Costs::default(), |c, k| c.with(k.key, 0.0).expect("a declared key"));
    let rows: Vec<Vec<f64>> = jobs
        .iter()
        .map(|(engine, p)| {
            let shape = Shape {
                out: (p.out.w, p.out.h),
                bands: p.padded.len(),
                source: p.norms,
            };
            let facts = KernelFacts::with_stride(&p.kernel, p.stride().cloned());
            all.iter()
                .map(|k| {
                    let unit = zero.with(k.key, 1.0).expect("a declared key");
                    if *k == OVERHEAD {
                        1.0
                    } else if *k == PER_OUTPUT {
                        shape.bands as f64 * shape.cells()
                    } else {
                        engine.engine().estimate(&shape, &facts, &unit).map_or(0.0, |(t, _)| t)
                    }
                })
                .collect()
        })
        .collect();
    let x = solve_linear(rows, times.to_vec());
    all.iter().zip(x).fold(Costs::default(), |c, (k, v)| {
        let v = if v.is_finite() { v.max(1e-13) } else { k.shipped };
        c.with(k.key, v).expect("a declared key")
    })
}

/// Solves the square system `a x = b` by Gaussian elimination with partial pivoting, each
/// column scaled to a largest entry of 1 first (the units span many decades: one run against
/// millions of cells). Written here: ten lines, where a linear-algebra crate would be a stack.
/// A singular system gives NaNs, which [`solve_constants`] replaces with the shipped values.
fn solve_linear(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
    let n = b.len();
    let scale: Vec<f64> = (0..n)
        .map(|c| a.iter().map(|r| r[c].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE))
        .collect();
    for r in a.iter_mut() {
        for (v, s) in r.iter_mut().zip(&scale) {
            *v /= s;
        }
    }
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        b.swap(col, pivot);
        let (top, rest) = a.split_at_mut(col + 1);
        let pivot_row = &top[col];
        for (k, row) in rest.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[col + 1 + k] -= f * b[col];
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|c| a[r][c] * x[c]).sum();
        x[r] = (b[r] - s) / a[r][r];
    }
    x.iter().zip(&scale).map(|(x, s)| x / s).collect()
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
