//! What the convolution reports share: their kernels and noise images, medians of timed runs
//! (one engine, or several in turn), the planner's predictions at the grids' tolerance, and
//! their charts.

use blurlab::convolve::planner::{self, Costs};
use blurlab::convolve::{EngineKind, Kernel, Problem};
use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options};
use blurlab_cli::plot::{palette, LineChart, Series};
use ndarray::Array2;
use std::fmt::Write as _;
use std::path::Path;

type R<T> = blurlab::Result<T>;

/// The planner grids' tolerance: the CLI's default.
pub(super) const TOLERANCE: f64 = planner::DEFAULT_RELATIVE_ERROR;

/// The kernel of a spec, or of a cascade of specs separated by spaces.
pub(super) fn kernel(spec: &str) -> R<Kernel> {
    let specs: Vec<&str> = spec.split_whitespace().collect();
    Kernel::from_psf(&psf::build(&Model::from_specs(&specs)?, &Options::default())?)
}

pub(super) fn image(w: usize, h: usize, seed: u64) -> Array2<f64> {
    blurlab::numeric::uniform_noise(w, h, seed)
}

/// Median seconds of `reps` runs of `engine` on `p`, after one warm-up run.
pub(super) fn time(p: &Problem, engine: EngineKind, reps: usize) -> f64 {
    let e = engine.engine();
    let _ = e.run(p); // warm-up: plans, caches, first-touch pages
    let mut t: Vec<f64> = (0..reps)
        .map(|_| {
            let s = std::time::Instant::now();
            let _ = e.run(p).expect("engine supports the kernel");
            s.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

/// Medians of `reps` rounds in which every engine in `engines` runs once, in turn: slow spells
/// of a shared machine then hit all engines alike (after one warm-up run each;
/// [`planner::interleaved_medians`]).
pub(super) fn time_interleaved(p: &Problem, engines: &[EngineKind], reps: usize) -> Vec<f64> {
    let jobs: Vec<_> = engines.iter().map(|e| (*e, p)).collect();
    planner::interleaved_medians(&jobs, reps).expect("engine supports the kernel")
}

/// Times every engine the planner predicts within 25× of the fastest (and under 8 s); `None`
/// for the others. Also returns the table cells.
pub(super) fn measure_all(p: &Problem, costs: &Costs) -> (Vec<Option<f64>>, String) {
    let plan = predictions(p, f64::INFINITY, costs);
    let best = plan
        .estimates
        .iter()
        .filter(|e| e.supported)
        .map(|e| e.time)
        .fold(f64::INFINITY, f64::min);
    let mut cells = String::new();
    let times = plan
        .estimates
        .iter()
        .map(|est| {
            let t = (est.supported && est.time <= (25.0 * best).min(8.0)).then(|| time(p, est.engine, 3));
            match t {
                Some(t) => {
                    let _ = write!(cells, " {:.2} ms |", t * 1e3);
                }
                None => cells.push_str(" — |"),
            }
            t
        })
        .collect();
    (times, cells)
}

pub(super) fn predictions(p: &Problem, tolerance: f64, costs: &Costs) -> planner::Plan {
    planner::Planner::new(*costs).plan(p, tolerance)
}

pub(super) fn chart(
    path: &Path,
    title: &str,
    x: &str,
    y: &str,
    series: Vec<Series>,
    log_x: bool,
    log_y: bool,
) -> R<()> {
    let c = LineChart {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        series,
        log_x,
        log_y,
        marks: vec![],
    };
    blurlab::io::write_atomic(path, &c.png(960, 600)?)
}

pub(super) fn series(label: &str, i: usize, points: Vec<(f64, f64)>, dots: bool) -> Series {
    Series {
        label: label.into(),
        points,
        colour: palette(i),
        dashed: dots,
    }
}
