//! `blurlab validate`: rasterised PSFs against the analytic model (THEORY §3), case by case.
//!
//! For each case the zero-padded FFT of the rasterised PSF is compared, at every point of the FFT
//! grid (or an evenly strided subset of at most 16384 points), with the analytic pixel-grid
//! transfer function, and the largest gap is checked against a computed bound:
//! FFT rounding (Higham's bound) + the analytic method's own bound (alias tail, or the closed-form
//! weights' rounding) + the PSF's L1 approximation bound (truncation, unresolved time). Where the
//! cell integrals have a closed form the weights themselves are also compared (required ≤ 1e-12).

use crate::plot::{MtfChart, Series};
use blurlab::error::Result;
use blurlab::metrics::max_abs_diff;
use blurlab::psf::spec::Model;
use blurlab::psf::{self, Options};
use blurlab::spectrum::{mtf_section, MtfRow, Spectrum};
use blurlab::transfer::grid::{exact_weights, GridTransfer};
use blurlab::transfer::Transfer;
use std::fmt::Write as _;
use std::path::Path;

/// The bar the rasterised weights must meet against their closed form.
pub const WEIGHT_TOLERANCE: f64 = 1e-12;

/// One validation case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Short name (also the gallery file stem).
    pub name: &'static str,
    /// What it checks.
    pub title: &'static str,
    /// Component specs.
    pub specs: Vec<&'static str>,
    /// Direction of the MTF section, degrees.
    pub angle: f64,
    /// Sub-pixel position of displacement zero.
    pub phase: [f64; 2],
}

/// The cases required by the issue, in the order of THEORY §2.3.
pub fn cases() -> Vec<Case> {
    let c = |name, title, specs: &[&'static str], angle| Case {
        name,
        title,
        specs: specs.to_vec(),
        angle,
        phase: [0.5, 0.5],
    };
    let off = |case: Case, phase| Case { phase, ..case };
    vec![
        c(
            "uniform-x",
            "uniform motion along x, 10 px",
            &["uniform:length=10"],
            0.0,
        ),
        c(
            "uniform-30",
            "uniform motion at 30°, 20 px",
            &["uniform:length=20,angle=30"],
            30.0,
        ),
        off(
            c(
                "uniform-1e-3",
                "uniform motion, 1e-3 px, straddling a pixel edge",
                &["uniform:length=1e-3"],
                0.0,
            ),
            [0.9996, 0.5],
        ),
        c("uniform-500", "uniform motion, 500 px", &["uniform:length=500"], 0.0),
        c("accel", "acceleration from rest, 40 px", &["accel:length=40"], 0.0),
        c(
            "harmonic",
            "harmonic vibration, A = 8 px, 4 whole periods, phase 30°",
            &["harmonic:amplitude=8,period=0.25,phase=30"],
            0.0,
        ),
        c(
            "multi-7d",
            "multiple exposure (figure 7d: K=5, Δ=0.4T, τ=0.2T)",
            &["uniform:length=20", "multi:count=5,period=0.4,open=0.2"],
            0.0,
        ),
        c(
            "trapezoid",
            "trapezoidal shutter, ramps 0.25T, 24 px",
            &["uniform:length=24", "trapezoid:ramp=0.25"],
            0.0,
        ),
        c(
            "trapezoid-asym",
            "asymmetric trapezoidal shutter, opening 0.1T, closing 0.4T, 20 px",
            &["uniform:length=20", "trapezoid:open=0.1,close=0.4"],
            0.0,
        ),
        c(
            "table",
            "tabulated shutter (ramp, hold, half-closed tail), 16 px",
            &[
                "uniform:length=16",
                "table:points=[[0,0],[0.2,1],[0.6,1],[0.8,0.5],[1,0.5]]",
            ],
            0.0,
        ),
        c(
            "focal-plane",
            "focal-plane shutter triangle, d = 0.25 cycles/px",
            &["focal-plane:cutoff=0.25,half-width=1024"],
            0.0,
        ),
        off(
            c(
                "disc-0.3",
                "defocus disc, radius 0.3 px, centred near a pixel corner",
                &["disc:radius=0.3"],
                0.0,
            ),
            [0.85, 0.2],
        ),
        c("disc-3", "defocus disc, radius 3 px", &["disc:radius=3"], 0.0),
        c("disc-30", "defocus disc, radius 30 px", &["disc:radius=30"], 0.0),
        off(
            c("gauss-1.3", "Gaussian, σ 1.3 px, off-centre", &["gauss:sigma=1.3"], 0.0),
            [0.3, 0.7],
        ),
        c(
            "cascade",
            "cascade: motion 12 px * disc 3 px * focal plane d = 0.3",
            &[
                "uniform:length=12",
                "disc:radius=3",
                "focal-plane:cutoff=0.3,half-width=512",
            ],
            0.0,
        ),
    ]
}

/// The outcome of one case.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// The case.
    pub case: Case,
    /// Method used for the analytic pixel-grid transfer function.
    pub method: String,
    /// PSF size in cells.
    pub size: (usize, usize),
    /// FFT size.
    pub fft: (usize, usize),
    /// Frequencies compared.
    pub points: usize,
    /// `max |FFT − P|` over the compared frequencies.
    pub gap: f64,
    /// The computed bound it must meet.
    pub bound: f64,
    /// `max |w − closed form|` where a closed form exists.
    pub weight_gap: Option<f64>,
    /// Where `method` is the closed-form cells (which are the rasteriser's own integrals), the
    /// alias sum as a second route that shares no code with the rasteriser: its
    /// `(max gap, bound)`.
    pub independent: Option<(f64, f64)>,
}

impl CaseResult {
    /// Whether both checks pass.
    pub fn passed(&self) -> bool {
        self.gap <= self.bound
            && self.weight_gap.is_none_or(|g| g <= WEIGHT_TOLERANCE)
            && self.independent.is_none_or(|(g, b)| g <= b)
    }
}

/// Runs one case.
pub fn run_case(case: &Case) -> Result<CaseResult> {
    let model = Model::from_specs(&case.specs)?;
    let opts = Options {
        phase: case.phase,
        ..Options::default()
    };
    let psf = psf::build(&model, &opts)?;
    let grid = GridTransfer::for_model(&model, &opts)?.ok_or_else(|| {
        blurlab::Error::Unsupported(format!("case {}: no analytic grid transfer function", case.name))
    })?;
    let spec = Spectrum::of(&psf, 2);
    let (gap, method_bound, points) = compare(&spec, &grid, psf.pitch(), 16384);
    // The closed-form cells are the rasteriser's own integrals: check against the alias sum
    // too, which shares nothing with it but the FFT.
    let independent = match grid.method().contains("closed-form") {
        true => GridTransfer::alias_for_model(&model, &opts)?.map(|alias| {
            // On a coarser set of frequencies: a disc's 2-D alias sum costs 4 225 Bessel terms
            // a frequency.
            let (gap, bound, _) = compare(&spec, &alias, psf.pitch(), 256);
            (gap, spec.rounding_bound() + bound + psf.error_bound())
        }),
        false => None,
    };
    let weight_gap = Transfer::for_model(&model)
        .and_then(|t| exact_weights(&t, psf.origin(), psf.pitch(), psf.size()))
        .map(|w| max_abs_diff(w.iter(), psf.weights().iter()));
    Ok(CaseResult {
        case: case.clone(),
        method: grid.method(),
        size: psf.size(),
        fft: spec.size(),
        points,
        gap,
        bound: spec.rounding_bound() + method_bound + psf.error_bound(),
        weight_gap,
        independent,
    })
}

/// `(max |FFT − P|, max bound, points)` over up to `most` frequencies of the FFT grid (a
/// regular subgrid).
fn compare(spec: &Spectrum, grid: &GridTransfer, pitch: f64, most: usize) -> (f64, f64, usize) {
    let (nx, ny) = spec.size();
    let stride = (((nx * ny) as f64 / most as f64).sqrt().ceil() as usize).max(1);
    let (mut gap, mut bound, mut points) = (0.0f64, 0.0f64, 0usize);
    for ky in (0..ny).step_by(stride) {
        for kx in (0..nx).step_by(stride) {
            let (p, b) = grid.eval_on_grid(kx, nx, ky, ny, pitch);
            gap = gap.max((spec.at(kx, ky) - p).norm());
            bound = bound.max(b);
            points += 1;
        }
    }
    (gap, bound, points)
}

/// Runs every case.
pub fn run_all() -> Result<Vec<CaseResult>> {
    let cases = cases();
    let bar = blurlab::progress::Bar::new(cases.len() as u64, "validation");
    cases
        .iter()
        .map(|c| {
            let r = run_case(c);
            bar.inc(1);
            r
        })
        .collect()
}

/// What `blurlab validate` prints: how many cases passed, each failed one with its gap and
/// bound (the page it writes has every case).
pub fn summary(results: &[CaseResult]) -> String {
    let failed: Vec<&CaseResult> = results.iter().filter(|r| !r.passed()).collect();
    let mut s = format!(
        "{} validation cases: {} passed, {} failed\n",
        results.len(),
        results.len() - failed.len(),
        failed.len()
    );
    for r in failed {
        let _ = writeln!(
            s,
            "  failed: {} (`{}`): gap {:.2e} against bound {:.2e}{}{}",
            r.case.title,
            r.case.specs.join(" "),
            r.gap,
            r.bound,
            r.weight_gap
                .filter(|g| *g > WEIGHT_TOLERANCE)
                .map_or(String::new(), |g| format!(", weights gap {g:.2e}")),
            r.independent
                .filter(|(g, b)| g > b)
                .map_or(String::new(), |(g, b)| format!(", alias route {g:.2e} against {b:.2e}"))
        );
    }
    s
}

/// The Markdown report of `results`.
pub fn report(results: &[CaseResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Validation: rasterised PSFs against analytic transfer functions\n");
    let _ = writeln!(
        s,
        "Generated by `blurlab validate`. Each PSF is rasterised with exact cell integrals (origin at a pixel centre unless noted), \
         transformed by a zero-padded real FFT, and compared at the listed number of FFT-grid frequencies with the \
         analytic pixel-grid transfer function of THEORY §3 (docs/THEORY.md). *bound* = FFT rounding (Higham, Thm 24.2) + the analytic \
         method's bound (alias-sum tail or closed-form rounding) + the PSF's L1 approximation bound (truncation of the \
         focal-plane tails, unresolved time at speed zero). *weights* is the largest gap between the rasterised weights \
         and independent closed-form cell integrals (must be ≤ {WEIGHT_TOLERANCE:e}). Where the method is the closed-form \
         cells, which are the rasteriser's own integrals and so cannot catch its errors, *alias route* repeats the \
         comparison against the alias sum of the analytic H (THEORY §3.2), which shares nothing with the rasteriser but the \
         FFT: its gap and its bound, on a regular subgrid of at most 256 of the frequencies.\n"
    );
    let _ = writeln!(
        s,
        "| case | specs | method | PSF cells | FFT | points | max gap | bound | alias route: gap / bound | weights gap | result |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    for r in results {
        let _ = writeln!(
            s,
            "| {} | `{}` | {} | {}×{} | {}×{} | {} | {:.2e} | {:.2e} | {} | {} | {} |",
            r.case.title,
            r.case.specs.join(" "),
            r.method,
            r.size.0,
            r.size.1,
            r.fft.0,
            r.fft.1,
            r.points,
            r.gap,
            r.bound,
            r.independent
                .map(|(g, b)| format!("{g:.2e} / {b:.2e}"))
                .unwrap_or_else(|| "—".into()),
            r.weight_gap.map(|g| format!("{g:.2e}")).unwrap_or_else(|| "—".into()),
            if r.passed() { "pass" } else { "**FAIL**" }
        );
    }
    let failed = results.iter().filter(|r| !r.passed()).count();
    let _ = writeln!(s, "\n{} of {} cases pass.", results.len() - failed, results.len());
    s
}

/// The chart of [`blurlab::spectrum::mtf_section`].
pub fn mtf_chart(title: &str, rows: &[MtfRow], angle_deg: f64) -> MtfChart {
    let present = |value: fn(&MtfRow) -> Option<f64>| {
        rows.iter()
            .filter_map(|r| value(r).map(|y| (r.rho(), y)))
            .collect::<Vec<_>>()
    };
    let series = |label: &str, points, colour, dashed| Series {
        label: label.into(),
        points,
        colour,
        dashed,
    };
    let mut curves = vec![];
    let analytic = present(|r| r.analytic);
    if !analytic.is_empty() {
        curves.push(series("analytic |H| (continuous)", analytic, (31, 119, 180), false));
    }
    let grid = present(|r| r.grid);
    if !grid.is_empty() {
        curves.push(series("analytic pixel-grid |P|", grid, (255, 127, 14), false));
    }
    curves.push(series(
        "numeric |FFT| of rasterised PSF",
        rows.iter().map(|r| (r.rho(), r.numeric)).collect(),
        (0, 0, 0),
        true,
    ));
    let mut errors = vec![];
    if rows.iter().any(|r| r.grid.is_some()) {
        errors.push(series(
            "|numeric − grid|",
            rows.iter()
                .filter_map(|r| r.grid.map(|g| (r.rho(), (r.numeric - g).abs())))
                .collect(),
            (214, 39, 40),
            false,
        ));
        errors.push(series("bound", present(|r| r.bound), (44, 160, 44), false));
    }
    MtfChart {
        title: title.into(),
        x_label: format!("frequency along {angle_deg}° (cycles per pixel)"),
        curves,
        errors,
    }
}

/// An MTF with more minima than this to Nyquist has lobes closer than about 10 screen pixels
/// on a gallery chart: it gets a second chart of its first lobes.
const ZOOM_MINIMA: usize = 80;

/// Lobes the second chart shows.
const ZOOM_LOBES: usize = 20;

/// A minimum of the model's continuous |H| below this is a zero between two lobes (a sinc's).
const ZERO: f64 = 0.01;

/// Only a PSF of this many cells or more can have lobes too close to tell apart.
const ZOOM_EXTENT: usize = 100;

/// Frequencies of the dense section that finds the lobes and draws the first ones.
const DENSE: usize = 4096;

/// Writes `validation.md` and the MTF gallery (`mtf/<case>.png` and `mtf-gallery.md`) into `dir`.
pub fn write_reports(dir: &Path, results: &[CaseResult]) -> Result<()> {
    let mut set = vec![(dir.join("validation.md"), report(results).into_bytes())];
    let mut md = String::from("# MTF gallery of the validation cases\n\nGenerated by `blurlab validate`. Upper panels: analytic continuous MTF, analytic pixel-grid MTF (aperture and aliases, THEORY §3 in docs/THEORY.md) and the numeric MTF of the rasterised PSF; lower panels: the gap between numeric and pixel-grid values and its computed bound.\n\n");
    for r in results {
        let model = Model::from_specs(&r.case.specs)?;
        let extent = r.size.0.max(r.size.1);
        let (_, rows) = mtf_section(
            &model,
            &Options {
                phase: r.case.phase,
                ..Options::default()
            },
            r.case.angle,
            256,
        )?;
        let chart = mtf_chart(r.case.title, &rows, r.case.angle);
        let png = chart.png(900, 640)?;
        set.push((dir.join("mtf").join(format!("{}.png", r.case.name)), png));
        let _ = writeln!(
            md,
            "## {}\n\n`{}`\n\n![{}](mtf/{}.png)\n",
            r.case.title,
            r.case.specs.join(" "),
            r.case.name,
            r.case.name
        );
        // A PSF so long that its lobes are a few screen pixels apart to Nyquist gets a second
        // chart of its first lobes, where they can be told apart.
        let dense = if extent >= ZOOM_EXTENT {
            mtf_section(
                &model,
                &Options {
                    phase: r.case.phase,
                    ..Options::default()
                },
                r.case.angle,
                DENSE,
            )?
            .1
        } else {
            vec![]
        };
        let minima: Vec<f64> = dense
            .windows(3)
            .filter(|w| match (w[0].analytic, w[1].analytic, w[2].analytic) {
                (Some(a), Some(b), Some(c)) => b < a && b <= c && b < ZERO,
                _ => false,
            })
            .map(|w| w[1].rho())
            .collect();
        if minima.len() > ZOOM_MINIMA {
            let top = minima[ZOOM_LOBES - 1];
            let first: Vec<MtfRow> = dense.iter().filter(|row| row.rho() <= top).cloned().collect();
            let title = format!("{}: the first {ZOOM_LOBES} lobes", r.case.title);
            let png = mtf_chart(&title, &first, r.case.angle).png(900, 640)?;
            set.push((dir.join("mtf").join(format!("{}-first-lobes.png", r.case.name)), png));
            let _ = writeln!(
                md,
                "![{} first lobes](mtf/{}-first-lobes.png)\n",
                r.case.name, r.case.name
            );
        }
    }
    set.push((dir.join("mtf-gallery.md"), md.into_bytes()));
    blurlab::io::write_set(&set)
}

/// Runs every case, prints the table, writes `validation.md`, `mtf-gallery.md` and `mtf/*.png`
/// into `out`; returns whether every case passed.
pub fn regenerate(out: &Path) -> Result<bool> {
    let results = run_all()?;
    blurlab::out!("{}", summary(&results));
    write_reports(out, &results)?;
    blurlab::outln!(
        "wrote {} and {}",
        out.join("validation.md").display(),
        out.join("mtf-gallery.md").display()
    );
    Ok(results.iter().all(|r| r.passed()))
}
