//! The measurements behind the speed-against-error report: for one built-in scene at one size,
//! the high-sample reference, the paper's method, the hybrid at several tolerances (with how well
//! its predicted error map finds the true one), distribution ray tracing and the compositor's
//! accumulation of K instants at N, K = 1, 2, 4, …, a game engine's velocity-buffer blur, and the
//! regions the page splits errors by.
//!
//! Times: the paper's method is timed [`PAPER_RUNS`] times (median); the hybrid's prediction and
//! re-render, DRT and accumulation are repeated while a run is short (median of up to three runs
//! within [`REPEAT_BUDGET`] seconds, else one run). Stage 1 is counted once: the hybrid's time is
//! the paper's median plus its own prediction and re-render.

use blurlab::bands::Bands;
use blurlab::blur::{hybrid, HybridOptions, Processed, Settings};
use blurlab::error::Result;
use blurlab::metrics::{detection, error_map, rmse, spearman};
use blurlab::pipeline::stages;
use blurlab::render::Renderer;
use blurlab::scene::Scene;
use ndarray::Array2;
use std::path::Path;
use std::time::Instant;

/// One size of the comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Size {
    /// Image width, pixels (the height keeps the scene's aspect).
    pub width: u32,
    /// Time samples of the high-sample reference.
    pub high: u32,
    /// Largest N (and K) of DRT and accumulation.
    pub most: u32,
}

/// Runs of the paper's method per scene (its time is their median).
pub const PAPER_RUNS: usize = 5;

/// A method repeated for its median stops repeating once its runs took this many seconds.
pub const REPEAT_BUDGET: f64 = 3.0;

/// Tolerances the hybrid is run at (per-pixel RMS over R, G, B, linear light).
pub const TOLERANCES: [f64; 4] = [0.02, 0.01, 0.005, 0.0025];

/// One point of a time-against-error curve.
#[derive(Debug, Clone, Copy)]
pub struct Point {
    /// N (or K, or the tolerance index).
    pub n: u32,
    /// Wall time, seconds.
    pub seconds: f64,
    /// RMSE against the high-sample reference.
    pub rmse: f64,
}

/// The hybrid at one tolerance, and its predictor judged against the true error map.
#[derive(Debug, Clone, Copy)]
pub struct HybridPoint {
    /// The tolerance.
    pub tolerance: f64,
    /// Seconds predicting, re-rendering, and in all (the paper's median included).
    pub predict: f64,
    /// Seconds re-rendering.
    pub rerender: f64,
    /// The paper's median plus both.
    pub total: f64,
    /// RMSE of the hybrid image.
    pub rmse: f64,
    /// Share of the frame re-rendered.
    pub share: f64,
    /// Mean time samples of a re-rendered pixel.
    pub mean_samples: f64,
    /// Pixels probed.
    pub probed: usize,
    /// Share of the pixels whose true error exceeds the tolerance that the prediction finds.
    pub recall: f64,
    /// Share of the pixels predicted above the tolerance whose true error is above it.
    pub precision: f64,
    /// Pixels truly above the tolerance, and predicted above it.
    pub counts: (usize, usize),
    /// RMSE over the pixels kept from the paper's method.
    pub kept_rmse: f64,
    /// Recall, precision and the two counts against the closed form where the scene has one
    /// (`disc`): the true error without the reference's own noise.
    pub exact: Option<(f64, f64, usize, usize)>,
}

/// One scene measured at one size.
pub struct Measured {
    /// The scene at the size measured.
    pub scene: Scene,
    /// The high-sample reference.
    pub truth: Bands,
    /// The paper's method.
    pub paper: Processed,
    /// Its median time and the range of its runs.
    pub t_paper: (f64, f64, f64),
    /// Its RMSE.
    pub e_paper: f64,
    /// Spearman's rank correlation of the predicted and the true error maps (over the frame), at
    /// the tightest tolerance (where most pixels get the refined probes).
    pub spearman: f64,
    /// The hybrid at each of [`TOLERANCES`].
    pub hybrid: Vec<HybridPoint>,
    /// The hybrid image at the tolerance the region table shows ([`TOLERANCES`]`[2]`).
    pub hybrid_image: Option<Bands>,
    /// DRT at N = 1, 2, 4, … `most`.
    pub drt: Vec<Point>,
    /// Accumulation of K = 1, 2, 4, … `most` instants.
    pub accumulated: Vec<Point>,
    /// DRT and accumulation images at N = K = 16 (for the region table).
    pub at16: (Option<Bands>, Option<Bands>),
    /// The velocity-buffer blur (`blur::vector`): its time (buffer and filter), RMSE and image.
    pub vector: (Point, Bands),
    /// The four regions' names and masks.
    pub regions: [(&'static str, Array2<bool>); 4],
}

/// Median seconds of `f` (up to three runs while they take under [`REPEAT_BUDGET`] in all), and
/// the last run's result.
fn timed<T>(mut f: impl FnMut() -> Result<T>) -> Result<(f64, T)> {
    let mut times = vec![];
    loop {
        let start = Instant::now();
        let out = f()?;
        times.push(start.elapsed().as_secs_f64());
        if times.len() == 3 || times.iter().sum::<f64>() > REPEAT_BUDGET {
            times.sort_by(f64::total_cmp);
            return Ok((times[times.len() / 2], out));
        }
    }
}

/// The built-in scene `name` resized to `width` (aspect kept).
pub fn sized(name: &str, width: u32) -> Result<Scene> {
    let mut s = Scene::load_or_builtin(Path::new(name))?;
    let aspect = s.camera.height as f64 / s.camera.width as f64;
    s.camera.width = width;
    s.camera.height = ((width as f64 * aspect).round() as u32).max(1);
    Ok(s)
}

/// Measures scene `name` at `size`.
pub fn measure(name: &str, size: Size, settings: &Settings) -> Result<Measured> {
    let s = sized(name, size.width)?;
    let r = Renderer::new(&s);
    blurlab::errln!("{name} at {} px: high-sample reference…", size.width);
    let truth = r.render_reference(size.high, 1_000_003)?;
    let (paper, t_paper) = paper_runs(&s, settings)?;
    let e_paper = rmse(&paper.merged.rgb, &truth);
    let true_error = error_map(&paper.merged.rgb, &truth);
    let exact_error = crate::closed_form::disc_exposure(&s, s.camera.samples as usize).map(|e| {
        error_map(
            &paper.merged.rgb,
            &Bands::from_fn(3, |_| e.clone()).expect("one plane thrice"),
        )
    });
    blurlab::errln!("{name}: hybrid…");
    let mut points = vec![];
    let mut hybrid_image = None;
    let mut rank = f64::NAN;
    for (i, &tolerance) in TOLERANCES.iter().enumerate() {
        let opts = HybridOptions::at(tolerance);
        let h = hybrid(&s, &paper, &opts)?;
        // Each part's median: the prediction and the re-render are timed inside `hybrid`.
        let (predict, rerender) = median_parts(&s, &paper, &opts, (h.seconds_predict, h.seconds_rerender))?;
        let (recall, precision, real, flagged) = detection(&h.prediction.error, &true_error, tolerance);
        let kept = h.samples.mapv(|n| n == 0);
        points.push(HybridPoint {
            tolerance,
            predict,
            rerender,
            total: t_paper.0 + predict + rerender,
            rmse: rmse(&h.rgb, &truth),
            share: h.share(),
            mean_samples: h.mean_samples(),
            probed: h.prediction.probed,
            recall,
            precision,
            counts: (real, flagged),
            kept_rmse: blurlab::metrics::masked_rmse(&h.rgb, &truth, &kept).0,
            exact: exact_error
                .as_ref()
                .map(|e| detection(&h.prediction.error, e, tolerance)),
        });
        if i + 1 == TOLERANCES.len() {
            rank = spearman(
                h.prediction.error.as_slice().unwrap_or(&[]),
                true_error.as_slice().unwrap_or(&[]),
            );
        }
        if i == 2 {
            hybrid_image = Some(h.rgb.clone());
        }
    }
    blurlab::errln!("{name}: DRT and accumulation…");
    let (drt, drt16) = curve(size.most, |n| r.render_reference(n, 7), &truth)?;
    let (accumulated, acc16) = curve(size.most, |k| crate::accumulate::accumulate(&s, k), &truth)?;
    let (seconds, image) = timed(|| {
        let buffer = r.velocity_buffer()?;
        Ok(crate::vector_blur::vector_blur(&buffer))
    })?;
    let vector = (
        Point {
            n: crate::vector_blur::SAMPLES as u32,
            seconds,
            rmse: rmse(&image, &truth),
        },
        image,
    );
    let regions = regions(&r, &paper, size.high)?;
    Ok(Measured {
        vector,
        truth,
        e_paper,
        t_paper,
        spearman: rank,
        hybrid: points,
        hybrid_image,
        drt,
        accumulated,
        at16: (drt16, acc16),
        regions,
        paper,
        scene: s,
    })
}

/// The paper's method [`PAPER_RUNS`] times: its result and `(median, fastest, slowest)` seconds.
fn paper_runs(s: &Scene, settings: &Settings) -> Result<(Processed, (f64, f64, f64))> {
    let mut times = Vec::with_capacity(PAPER_RUNS);
    let mut p = None;
    for _ in 0..PAPER_RUNS {
        let t = Instant::now();
        p = Some(stages(s, settings)?);
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let p = p.expect("at least one run");
    Ok((p, (times[PAPER_RUNS / 2], times[0], times[PAPER_RUNS - 1])))
}

/// The medians of the hybrid's two parts over the first run (`first`) and up to two more while
/// they are short.
fn median_parts(s: &Scene, paper: &Processed, opts: &HybridOptions, first: (f64, f64)) -> Result<(f64, f64)> {
    let (mut a, mut b) = (vec![first.0], vec![first.1]);
    while a.len() < 3 && a.iter().chain(&b).sum::<f64>() < REPEAT_BUDGET {
        let h = hybrid(s, paper, opts)?;
        a.push(h.seconds_predict);
        b.push(h.seconds_rerender);
    }
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    Ok((a[a.len() / 2], b[b.len() / 2]))
}

/// A method at 1, 2, 4, … `most`: each point's median time and RMSE, and its image at 16.
type Curve = (Vec<Point>, Option<Bands>);

fn curve(most: u32, f: impl Fn(u32) -> Result<Bands>, truth: &Bands) -> Result<Curve> {
    let mut points = vec![];
    let mut at16 = None;
    let mut n = 1u32;
    while n <= most {
        let (seconds, img) = timed(|| f(n))?;
        points.push(Point {
            n,
            seconds,
            rmse: rmse(&img, truth),
        });
        if n == 16 {
            at16 = Some(img);
        }
        n *= 2;
    }
    Ok((points, at16))
}

/// Regions from the instantaneous coverage α₀ and the true time band α (the fraction of the
/// exposure a moving object is the primary surface, sampled like the reference).
fn regions(r: &Renderer, p: &Processed, high: u32) -> Result<[(&'static str, Array2<bool>); 4]> {
    let (h, w) = p.merged.time.dim();
    let mut a0 = Array2::<f64>::zeros((h, w));
    for l in p.layers[1..].iter().filter(|l| l.mirror.is_none()) {
        a0 += &l.coverage;
    }
    let a1 = &r.moving_coverage(high.min(256), 1_000_003)?;
    let region = |f: &dyn Fn(f64, f64) -> bool| Array2::from_shape_fn((h, w), |ix| f(a0[ix], a1[ix]));
    Ok([
        ("moving object interior", region(&|x, y| x >= 0.999 && y >= 0.999)),
        ("covered background", region(&|x, y| x <= 1e-3 && y > 1e-3)),
        ("revealed background", region(&|x, y| x > 1e-3 && y < 0.999)),
        (
            "no moving silhouette (shadows, reflections)",
            region(&|x, y| x <= 1e-3 && y <= 1e-3),
        ),
    ])
}

/// Log-log interpolation of the time at which a curve's RMSE reaches `target`: `(seconds, N)`.
pub fn time_at_error(points: &[Point], target: f64) -> Option<(f64, f64)> {
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        if a.rmse >= target && b.rmse <= target && b.rmse < a.rmse {
            let f = (a.rmse.ln() - target.ln()) / (a.rmse.ln() - b.rmse.ln());
            let n = (a.n as f64).ln() + f * ((b.n as f64).ln() - (a.n as f64).ln());
            return Some(((a.seconds.ln() + f * (b.seconds.ln() - a.seconds.ln())).exp(), n.exp()));
        }
    }
    points
        .first()
        .filter(|p| p.rmse <= target)
        .map(|p| (p.seconds, p.n as f64))
}
