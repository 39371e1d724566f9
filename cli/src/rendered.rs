//! The rendered-MTF validation (THEORY §10): built-in slanted-edge scenes rendered by the
//! distribution-ray-traced reference and by the paper's method, each render's SFR measured
//! (THEORY §9) and held against the analytic prediction along the edge normal — the model's
//! continuous `|H|` for the reference, its pixel-grid `|P̂|` for the paper's method (whose PSF is
//! integrated over pixel cells), both times the renders' own aperture of `s × s` point samples —
//! with a bound derived per frequency from the estimator's own error on the closed-form picture,
//! the reference's sampling noise (`N` time samples, `s²` points per pixel) and the convolution's
//! tolerance.

pub use super::rendered_expected::Expected;
pub use super::rendered_target::EdgeTarget;

use blurlab::error::Result;
use blurlab::numeric::dirichlet;
use blurlab::pipeline::{compute, Options};
use blurlab::psf::Options as RasterOptions;
use blurlab::scene::Scene;
use blurlab::sfr::{measure, measure_with_variance, Roi, Sfr, SfrOptions};
use blurlab::transfer::{grid::GridTransfer, Transfer};
use ndarray::Array2;
use statrs::distribution::{ContinuousCDF, Normal};
use std::path::Path;

/// The targets: built-in scenes (also `scenes/NAME.toml`), each with what it shows.
pub const TARGETS: &[(&str, &str)] = &[
    ("edge-uniform", "uniform motion, box shutter"),
    ("edge-accel", "acceleration from rest, box shutter"),
    ("edge-harmonic", "vibration over two whole periods, box shutter"),
    ("edge-trapezoid", "uniform motion, trapezoidal shutter"),
    ("edge-table", "uniform motion, tabulated shutter"),
    (
        "edge-multi",
        "uniform motion, three openings (figure 7d's multiple exposure)",
    ),
    ("edge-defocus", "a still edge through a thin lens (defocus disc)"),
    (
        "edge-slit-along",
        "uniform motion through a slit at the film travelling with it",
    ),
    (
        "edge-slit-against",
        "uniform motion through a slit at the film travelling against it",
    ),
    ("edge-rolling", "uniform motion under a rolling shutter's rows"),
    (
        "edge-slit-defocus",
        "a still defocused edge through a slit in front of the film",
    ),
    (
        "edge-slit-narrow",
        "a short exposure through a narrow slit travelling with the motion",
    ),
    (
        "edge-slit-far",
        "a still defocused edge through a slit far in front of the film",
    ),
];

/// Reference time samples per point sample in the report (and the demo's page).
pub const TIME_SAMPLES: u32 = 64;

/// Highest frequency compared, cycles per pixel along the normal (ISO 12233 reports to Nyquist;
/// twice that keeps the comparison where the corrections stay near 1).
pub const MAX_FREQUENCY: f64 = 1.0;

/// Chance that a correct row fails on the reference's noise alone, shared by all the targets'
/// points (Bonferroni).
pub const FAMILY_LEVEL: f64 = 1e-3;

/// One compared frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compared {
    /// Cycles per pixel along the edge normal.
    pub frequency: f64,
    /// `|H|·|A|`: the continuous model times the renders' point-sample aperture.
    pub continuous: f64,
    /// `|P̂|·|A|`: the model's pixel-grid transfer function times the aperture (at the paper's
    /// frequency nearest to `frequency`, where `paper` is measured).
    pub grid: f64,
    /// The reference render's measured SFR.
    pub reference: f64,
    /// Its bound on `|reference − continuous|`.
    pub reference_bound: f64,
    /// The paper's own prediction under a focal-plane shutter: the model's `|H|` along the
    /// instant's edge normal (motion as if the window were the same everywhere) times (3-16)'s
    /// triangle with its diffraction cut-off `d` (1 where `d` is infinite), times the aperture.
    pub quoted: f64,
    /// The same with `d` read as the ratio of slit width to aperture radius in cycles per pixel
    /// (what `focal-plane:cutoff` takes), where the curtain has a lens; else `quoted`.
    pub literal: f64,
    /// The paper's-method render's measured SFR (at the nearest of its own frequencies).
    pub paper: f64,
    /// Its bound on `|paper − grid|`.
    pub paper_bound: f64,
}

/// The most a reference pixel that no sample can vary may differ from the closed-form picture
/// (rounding of the renderer's arithmetic).
pub const FIXED_PIXELS: f64 = 1e-9;

/// One target's row.
#[derive(Debug, Clone)]
pub struct Row {
    /// Scene name.
    pub name: String,
    /// What it shows.
    pub what: String,
    /// The image-plane description the prediction comes from.
    pub target: EdgeTarget,
    /// Reference time samples per point sample.
    pub time_samples: u32,
    /// The compared frequencies.
    pub points: Vec<Compared>,
    /// Measured edge angle (reference), degrees.
    pub angle_deg: f64,
    /// MTF50 of the reference, of the paper's method and of `|H|·|A|`, cycles per pixel.
    pub mtf50: [Option<f64>; 3],
    /// The reference against its closed-form picture, pixel by pixel: the largest
    /// `|reference − expected| / σ` over pixels that vary (`None` if none does), the normal
    /// quantile it must stay below (Bonferroni over the frame at [`FAMILY_LEVEL`]), and the
    /// largest `|reference − expected|` over pixels that cannot vary (rounding only).
    pub reference_pixels: (Option<f64>, f64, f64),
    /// Largest `|paper − closed-form picture|` over the frame, and what the convolution's
    /// tolerance allows.
    pub paper_pixels: (f64, f64),
    /// The noise quantile the reference's bounds use.
    pub z: f64,
    /// The estimator's largest error on the closed-form pictures up to [`MAX_FREQUENCY`]: against
    /// `|H|·|A|` (the reference's) and against `|P̂|·|A|` (the paper's method's).
    pub estimator: (f64, f64),
    /// How the pixel-grid prediction was computed.
    pub grid_method: String,
    /// Seconds: the paper's method, the reference.
    pub seconds: (f64, Option<f64>),
    /// RMS of the paper's render against the reference's closed-form picture: its error
    /// against the truth (per pixel, the first band).
    pub paper_rms: f64,
}

impl Row {
    /// Whether every reference point is within its bound. (The pixel scores only explain a
    /// failure, and the table labels them as information: their limit is a normal quantile, which
    /// a pixel's mean of a few samples need not keep. `edge-slit-along` at 8 time samples in
    /// `cli/tests/curtain.rs` reached 7.9 σ against 5.26 σ while its SFR kept its bound.)
    pub fn reference_passes(&self) -> bool {
        self.points
            .iter()
            .all(|p| (p.reference - p.continuous).abs() <= p.reference_bound)
    }

    /// Whether every paper's-method point is within its bound. (Its pixel gap to the closed-form
    /// picture is not in the table and only explains a failure: on `edge-harmonic` at 16 time
    /// samples it is 4.7·10⁻⁵, past what the convolution's tolerance allows, while the SFR keeps
    /// its bound.)
    pub fn paper_passes(&self) -> bool {
        self.points.iter().all(|p| (p.paper - p.grid).abs() <= p.paper_bound)
    }

    /// The largest `|paper − continuous|` below 0.5 cycles per pixel and where: what integrating
    /// the PSF over pixel cells costs against the continuous model.
    pub fn grid_loss(&self) -> (f64, f64) {
        self.points
            .iter()
            .filter(|p| p.frequency <= 0.5)
            .map(|p| ((p.paper - p.continuous).abs(), p.frequency))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// What a failing row says broke (empty when it passes).
    pub fn diagnosis(&self) -> Vec<String> {
        let mut out = vec![];
        if !self.reference_passes() {
            let (worst, limit, fixed) = self.reference_pixels;
            out.push(match worst {
                _ if fixed > FIXED_PIXELS => format!(
                    "the reference differs by {fixed:.1e} from the closed-form picture where no sample can vary: the renderer, or one of the target's conditions (THEORY §10.1), broke"
                ),
                Some(z) if z > limit => format!(
                    "the reference is not the closed-form picture ({z:.1} σ at its worst pixel): the renderer, or one of the target's conditions (THEORY §10.1), broke"
                ),
                _ => "the reference is the closed-form picture pixel by pixel, yet its SFR misses |H|·|A|: the model's transfer function is wrong".into(),
            });
        }
        if !self.paper_passes() {
            out.push(if self.paper_pixels.0 > self.paper_pixels.1 {
                format!(
                    "the paper's method is not the instant convolved with the model's cell integrals (by {:.1e} at its worst pixel): its PSF from the projected path, its regions or its merge broke",
                    self.paper_pixels.0
                )
            } else {
                "the paper's method is the instant convolved with the cell integrals, yet its SFR misses |P̂|·|A|: the grid transfer function is wrong".into()
            });
        }
        out
    }
}

/// `|A(f n)|`: the transfer function of `s × s` point samples spaced `1/s` in a pixel, along
/// the unit normal `n`: `D_s(f nₓ / s) · D_s(f n_y / s)` (Dirichlet kernels).
pub fn aperture(samples: usize, n: [f64; 2], f: f64) -> f64 {
    let s = samples as u32;
    (dirichlet(s, f * n[0] / samples as f64) * dirichlet(s, f * n[1] / samples as f64)).abs()
}

/// Measures `picture`'s SFR over the whole frame.
fn sfr_of(picture: &Array2<f64>) -> Result<Sfr> {
    let (h, w) = picture.dim();
    measure(picture, Roi::whole(w, h), SfrOptions::default())
}

/// The larger of `|e|` at the two frequencies of `errors` around `f` (its value at the ends):
/// the estimator's error on the closed-form picture, carried to a neighbouring frequency.
fn around(errors: &[(f64, f64)], f: f64) -> f64 {
    if errors.is_empty() {
        return f64::INFINITY;
    }
    let k = errors.partition_point(|e| e.0 < f);
    let lo = errors.get(k.saturating_sub(1)).map_or(0.0, |e| e.1);
    let hi = errors.get(k.min(errors.len() - 1)).map_or(0.0, |e| e.1);
    lo.max(hi)
}

/// A target's two renders (first band) and what made them.
#[derive(Debug, Clone)]
pub struct Renders {
    /// The distribution-ray-traced reference.
    pub reference: Array2<f64>,
    /// The paper's method.
    pub paper: Array2<f64>,
    /// Seconds: the paper's method, the reference.
    pub seconds: (f64, Option<f64>),
    /// Stage 2's convolution tolerance, relative to each band's peak.
    pub tolerance: f64,
}

/// Renders `scene` both ways, the reference with `time_samples` per point sample.
pub fn render(scene: &Scene, name: &str, time_samples: u32, seed: u64) -> Result<Renders> {
    let options = Options {
        reference: Some(time_samples),
        seed,
        ..Options::default()
    };
    let (images, summary) = compute(scene, name, &options)?;
    let reference = images.reference.expect("a reference was asked for");
    Ok(Renders {
        reference: reference.into_iter().next().expect("three bands"),
        paper: images.blurred.into_iter().next().expect("three bands"),
        seconds: (summary.seconds_paper, summary.seconds_reference),
        tolerance: options.settings.relative_error,
    })
}

/// Renders and measures one target (`name`: a built-in scene or a scene file) with
/// `time_samples` reference samples per point sample.
pub fn run_target(name: &str, what: &str, time_samples: u32, seed: u64) -> Result<Row> {
    run_scene(
        &Scene::load_or_builtin(Path::new(name))?,
        (name, what),
        time_samples,
        seed,
    )
}

/// [`run_target`] on a loaded scene (`label`: its name, for the page and the chart's file, and
/// what it shows).
pub fn run_scene(scene: &Scene, label: (&str, &str), time_samples: u32, seed: u64) -> Result<Row> {
    let target = EdgeTarget::from_scene(scene)?;
    let expected = Expected::of(&target, &scene.exposure()?, time_samples)?;
    let renders = render(scene, label.0, time_samples, seed)?;
    evaluate(label, target, &expected, &renders, time_samples)
}

/// Measures `renders` of `target` and holds them against its model's predictions (`label`:
/// the target's name and what it shows).
pub fn evaluate(
    label: (&str, &str),
    target: EdgeTarget,
    expected: &Expected,
    renders: &Renders,
    time_samples: u32,
) -> Result<Row> {
    let (reference_image, paper_image) = (&renders.reference, &renders.paper);
    let measured = measure_all(expected, renders)?;
    let (transfer, grid) = transfers(&target)?;
    // Under a travelling curtain the model's H is read at `f·sense` and the aperture along its
    // own direction (THEORY §4.3); without one both are the edge normal.
    let (n, towards) = (target.sense, target.aperture);
    let a = |f: f64| aperture(target.samples, towards, f);
    let continuous = |f: f64| transfer.eval(f * n[0], f * n[1]).norm() * a(f);
    let gridded = |f: f64| grid.eval(f * n[0], f * n[1]).0.norm() * a(f);
    let slow = n[0].hypot(n[1]);
    let (physical, literal) = cutoffs(&target);
    let estimator = |sfr: &Sfr, truth: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        sfr.points
            .iter()
            .map(|p| (p.frequency, (p.sfr - truth(p.frequency)).abs()))
            .collect()
    };
    // The estimator's own error: on each closed-form picture, against that picture's own
    // transfer function (from the scene's motion and the kernel, never from the model, so a
    // wrong model cannot widen its own bound).
    // Under a curtain stage 2 blurs in bands (`blur::bands`), whose staircase no grid transfer
    // function carries: the paper's render is held against the SFR of its own closed-form banded
    // picture, so only the convolution's tolerance separates them.
    let banded = target.skew.is_some();
    let (e_reference, e_paper) = (
        estimator(&measured[2], &|f| expected.reference_transfer(f * slow) * a(f)),
        if banded {
            vec![]
        } else {
            estimator(&measured[3], &|f| expected.paper_transfer(f * n[0], f * n[1]) * a(f))
        },
    );
    let prediction = |f: f64| {
        if banded {
            nearest(&measured[3], f).sfr
        } else {
            gridded(f)
        }
    };
    let compared: Vec<_> = measured[0]
        .points
        .iter()
        .filter(|p| p.frequency <= MAX_FREQUENCY)
        .collect();
    let level = FAMILY_LEVEL / TARGETS.len() as f64 / compared.len().max(1) as f64;
    let z = Normal::new(0.0, 1.0).map_or(f64::NAN, |d| d.inverse_cdf(1.0 - level / 2.0));
    // Stage 2's error per pixel: the planner's tolerance relative to the band's peak.
    let peak = target.levels.0.abs().max(target.levels.1.abs());
    let engine = renders.tolerance * peak;
    let paper_pixels = (measured[1].rows * target.width) as f64;
    let rounding = 1e-12;
    let points = compared
        .iter()
        .map(|p| {
            let f = p.frequency;
            let paper = nearest(&measured[1], f);
            Compared {
                frequency: f,
                continuous: continuous(f),
                grid: prediction(paper.frequency),
                reference: p.sfr,
                quoted: quoted_at(&target, &transfer, f, physical),
                literal: quoted_at(&target, &transfer, f, literal.or(physical)),
                reference_bound: around(&e_reference, f)
                    + expected.phase_error(f * slow)
                    + z * p.given_sd.unwrap_or(0.0)
                    + rounding,
                paper: paper.sfr,
                paper_bound: if banded { 0.0 } else { around(&e_paper, paper.frequency) }
                    + engine * paper_pixels.sqrt() * paper.noise_gain
                    + rounding,
            }
        })
        .collect();
    let largest = |x: &Array2<f64>, y: &Array2<f64>| x.iter().zip(y).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    let mtf50_truth = crossing(&continuous, 0.5);
    Ok(Row {
        name: label.0.to_string(),
        what: label.1.to_string(),
        time_samples,
        points,
        angle_deg: measured[0].angle_deg,
        mtf50: [measured[0].mtf50(), measured[1].mtf50(), mtf50_truth],
        reference_pixels: pixel_scores(reference_image, expected),
        paper_pixels: (largest(paper_image, &expected.paper), engine + rounding),
        z,
        estimator: (
            largest_below(&e_reference),
            if banded { 0.0 } else { largest_below(&e_paper) },
        ),
        grid_method: if banded {
            "the SFR of the paper's closed-form banded picture (a travelling curtain)".into()
        } else {
            grid.method()
        },
        seconds: renders.seconds,
        paper_rms: (paper_image
            .iter()
            .zip(&expected.reference)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            / paper_image.len().max(1) as f64)
            .sqrt(),
        target,
    })
}

/// The SFRs of the reference render (with its exact variance), the paper's render, and the two
/// closed-form pictures, in that order.
fn measure_all(expected: &Expected, renders: &Renders) -> Result<[Sfr; 4]> {
    let (h, w) = renders.reference.dim();
    Ok([
        measure_with_variance(
            &renders.reference,
            Some(&expected.variance),
            Roi::whole(w, h),
            SfrOptions::default(),
        )?,
        sfr_of(&renders.paper)?,
        sfr_of(&expected.reference)?,
        sfr_of(&expected.paper)?,
    ])
}

/// The target model's continuous transfer function and its pixel-grid one (the alias sum where
/// it converges, else the DFT of the rasterised PSF).
fn transfers(target: &EdgeTarget) -> Result<(Transfer, GridTransfer)> {
    let transfer = Transfer::for_model(&target.model).ok_or_else(|| {
        blurlab::Error::invalid(
            "model",
            target.model.describe(),
            "a model with a closed-form transfer function (see `blurlab validate`)",
        )
    })?;
    let raster = RasterOptions::default();
    let grid = match GridTransfer::alias_for_model(&target.model, &raster)? {
        Some(g) => g,
        None => GridTransfer::for_model(&target.model, &raster)?.ok_or_else(|| {
            blurlab::Error::invalid(
                "model",
                target.model.describe(),
                "a model with a pixel-grid transfer function",
            )
        })?,
    };
    Ok((transfer, grid))
}

/// The reference against its closed-form picture (see [`Row::reference_pixels`]).
fn pixel_scores(reference: &Array2<f64>, expected: &Expected) -> (Option<f64>, f64, f64) {
    let (mut worst, mut fixed) = (None::<f64>, 0.0f64);
    for ((r, e), v) in reference.iter().zip(&expected.reference).zip(&expected.variance) {
        if *v > 0.0 {
            let z = (r - e).abs() / v.sqrt();
            worst = Some(worst.map_or(z, |w| w.max(z)));
        } else {
            fixed = fixed.max((r - e).abs());
        }
    }
    let level = FAMILY_LEVEL / reference.len() as f64;
    let limit = Normal::new(0.0, 1.0).map_or(f64::NAN, |d| d.inverse_cdf(1.0 - level / 2.0));
    (worst, limit, fixed)
}

/// The largest error of `errors` up to [`MAX_FREQUENCY`].
fn largest_below(errors: &[(f64, f64)]) -> f64 {
    errors
        .iter()
        .filter(|e| e.0 <= MAX_FREQUENCY)
        .map(|e| e.1)
        .fold(0.0, f64::max)
}

/// The paper's (3-16) prediction for `target` at `f` cycles per pixel along the measured normal,
/// with cut-off `d` (`None`: infinite): the model's `|H|` along the instant's edge normal times
/// the triangle times the aperture ([`Compared::quoted`], [`Compared::literal`]).
fn quoted_at(target: &EdgeTarget, transfer: &Transfer, f: f64, d: Option<f64>) -> f64 {
    let n = target.skew.map_or(target.normal, |k| k.normal);
    let triangle = d.map_or(1.0, |d| (1.0 - f / d).max(0.0));
    transfer.eval(f * n[0], f * n[1]).norm() * aperture(target.samples, target.normal, f) * triangle
}

/// A curtain's (3-16) cut-offs in cycles per pixel: the diffraction one (`None`: infinite) and
/// the literal ratio of slit width to aperture radius (`None` without a lens).
pub fn cutoffs(target: &EdgeTarget) -> (Option<f64>, Option<f64>) {
    let Some(t) = target.curtain else {
        return (None, None);
    };
    let window = target.times.last().copied().unwrap_or(1.0) - target.times.first().copied().unwrap_or(0.0);
    let literal = target
        .aperture_radius
        .zip(t.pitch)
        .map(|(r, p)| t.slit_width_px(window) * p / r);
    (t.cutoff(window), literal)
}

/// The point of `sfr` nearest to `f`.
fn nearest(sfr: &Sfr, f: f64) -> blurlab::sfr::SfrPoint {
    *sfr.points
        .iter()
        .min_by(|a, b| (a.frequency - f).abs().total_cmp(&(b.frequency - f).abs()))
        .expect("an SFR has points")
}

/// Every target's row, with `time_samples` reference samples per point sample.
pub fn run_all(time_samples: u32) -> Result<Vec<Row>> {
    let bar = blurlab::progress::Bar::new(TARGETS.len() as u64, "rendered MTF");
    let mut rows = vec![];
    for (name, what) in TARGETS {
        rows.push(run_target(name, what, time_samples, 1)?);
        bar.inc(1);
    }
    Ok(rows)
}

/// The lowest frequency in `(0, 2]` (steps of 1/4096 cycles per pixel) at which `f` falls to
/// `level` (linear interpolation), if it does.
pub fn crossing(f: &dyn Fn(f64) -> f64, level: f64) -> Option<f64> {
    let step = 1.0 / 4096.0;
    (0..8192).find_map(|k| {
        let (a, b) = (k as f64 * step, (k + 1) as f64 * step);
        let (fa, fb) = (f(a), f(b));
        (fa >= level && fb < level).then(|| a + (fa - level) / (fa - fb) * step)
    })
}
