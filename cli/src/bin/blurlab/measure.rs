//! `blurlab check`: any kernel held against a model's pixel-grid transfer function, and which
//! family and parameters it is when it is not.

use crate::args::extension;
use crate::sfr::parse_roi;
use blurlab::check::{self, fit};
use blurlab::error::{Error, Result};
use blurlab::io;
use blurlab::psf::Model;
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

/// The arguments of `blurlab check`.
#[derive(Args)]
pub struct CheckArgs {
    /// The kernel: `.npy` (float64 or float32, 2-D, rows are y), `.csv` (rows of numbers, `#`
    /// comments) or `.exr` (its first layer's R or Y channel).
    pub psf: PathBuf,
    /// The model it should be (PSF specs, as for `psf`). Without it, the family (uniform,
    /// accel or harmonic motion under a box shutter, a defocus disc, a Gaussian) and parameters
    /// that fit the kernel's cells best, each with its interval, and the check against that fit.
    #[arg(long, num_args = 1..)]
    pub model: Vec<String>,
    /// Sub-pixel position of the model's displacement zero in the kernel's grid, "x,y" in
    /// [0, 1) (what `psf --origin` was; default its default).
    #[arg(long, default_value = "0.5,0.5", allow_hyphen_values = true)]
    pub origin: String,
    /// Only this region of the file, `X,Y,W,H` (a point spread in a rendered picture: a small
    /// light or disc on black).
    #[arg(long, allow_hyphen_values = true)]
    pub roi: Option<String>,
    /// Layer of an OpenEXR file (as for `blur --layer`).
    #[arg(long)]
    pub layer: Option<String>,
    /// Also draw the gap `| |FFT| − |P| |` over the frequency plane (log scale) as a PNG.
    #[arg(long)]
    pub map: Option<PathBuf>,
}

/// `blurlab check`: exit status 0 when the kernel is the model's (or, without `--model`, the
/// best fit's) within the bound, 1 when not; 2 only when the kernel or the request cannot be
/// read. Once a verdict is printed nothing after it fails the run: a fit that cannot be made
/// for the diagnosis is said in words.
pub fn check(a: &CheckArgs) -> Result<ExitCode> {
    let given = (!a.model.is_empty()).then(|| Model::from_specs(&a.model)).transpose()?;
    let phase = crate::args::parse_origin(&a.origin)?;
    if let Some(m) = &a.map {
        extension("map", m, &["png"])?;
    }
    let (kernel, storage) = read_check_kernel(a)?;
    // Without a model: which family it is, and the check against that fit.
    let (model, phase, fits) = match &given {
        Some(m) => (m.clone(), phase, None),
        None => {
            let fits = fit::fit(&kernel)?;
            print_fits(&fits);
            (fits[0].model.clone(), fits[0].origin(), Some(fits))
        }
    };
    let c = check::check(&kernel, storage, &model, phase)?;
    if let Some(path) = &a.map {
        io::write_atomic(path, &gap_map(&c, &model)?)?;
    }
    print_check(a, &kernel, &c);
    let at = |g: &check::Gap| format!("({:.4}, {:.4}) cycles/pixel", g.u, g.v);
    if c.passed() {
        blurlab::outln!(
            "verdict: the kernel is `{}` within the bound at every frequency (closest {:.2e} against {:.2e} at {})",
            model.describe(),
            c.worst.gap,
            c.worst.bound,
            at(&c.worst)
        );
        return Ok(ExitCode::SUCCESS);
    }
    blurlab::outln!(
        "verdict: the kernel is not `{}`: at {} the gap {:.2e} is {:.1e} times the bound {:.2e} a kernel of that model stored this way must meet",
        model.describe(),
        at(&c.worst),
        c.worst.gap,
        c.worst.gap / c.worst.bound,
        c.worst.bound
    );
    let fits = match fits {
        Some(f) => Ok(f),
        None => fit::fit(&kernel),
    };
    let line = match fits {
        Ok(fits) => {
            // Without a model the check above was already against the best fit: not repeated.
            let best_passes = given.is_some()
                && check::check(&kernel, storage, &fits[0].model, fits[0].origin()).is_ok_and(|c| c.passed());
            diagnosis(given.as_ref(), phase, &fits, peak(&kernel), best_passes)
        }
        Err(e) => format!("diagnosis: not attempted: {e}"),
    };
    blurlab::outln!("{line}");
    Ok(ExitCode::from(1))
}

/// The kernel `check` reads, cut to `--roi`, and how it was stored (its rounding enters the
/// bound).
fn read_check_kernel(a: &CheckArgs) -> Result<(ndarray::Array2<f64>, check::Storage)> {
    let (kernel, storage) = io::read_kernel("psf", &a.psf, a.layer.as_deref())?;
    let Some(text) = &a.roi else {
        return Ok((kernel, storage));
    };
    let r = parse_roi(text)?;
    let (h, w) = kernel.dim();
    if r.w == 0 || r.h == 0 || r.x.saturating_add(r.w) > w || r.y.saturating_add(r.h) > h {
        return Err(Error::invalid(
            "roi",
            text,
            format!("a region inside the {w}×{h} kernel"),
        ));
    }
    Ok((
        kernel.slice(ndarray::s![r.y..r.y + r.h, r.x..r.x + r.w]).to_owned(),
        storage,
    ))
}

/// The kernel's largest weight relative to its sum (the scale its fit's RMS is read against).
fn peak(kernel: &ndarray::Array2<f64>) -> f64 {
    let sum: f64 = kernel.iter().sum();
    kernel.iter().fold(0.0f64, |m, v| m.max(*v)) / sum
}

/// The kernel's size, sum and the check's largest gap.
fn print_check(a: &CheckArgs, kernel: &ndarray::Array2<f64>, c: &check::Check) {
    blurlab::outln!(
        "{}: {}×{} cells, sum {:.9}{}; FFT {}×{}, model by {}, {} frequencies",
        a.psf.display(),
        kernel.ncols(),
        kernel.nrows(),
        c.sum,
        if c.negative < 0.0 {
            format!(", most negative weight {:.2e} of the sum", c.negative)
        } else {
            String::new()
        },
        c.fft.0,
        c.fft.1,
        c.method,
        c.points
    );
    blurlab::outln!(
        "largest gap | |FFT| − |P| | = {:.2e} at ({:.4}, {:.4}) cycles/pixel",
        c.largest.gap,
        c.largest.u,
        c.largest.v
    );
}

/// Each family's best fit, best first, with its 95 % intervals.
fn print_fits(fits: &[fit::Fit]) {
    blurlab::outln!(
        "best fit of each family (motions under a box shutter, defocus disc, Gaussian) to the kernel's cells, 95 % intervals (\"± unresolved\": the cells do not pin that parameter); best first:"
    );
    // An interval wider than the parameter's own range says nothing: `range` is a half-turn's
    // half for an angle, half a cell for the origin's phase, the value itself for an extent.
    let pm = |e: fit::Estimate, digits: usize, range: f64, unit: &str| {
        if e.half_width.is_finite() && e.half_width <= range {
            format!("{:.*} ± {:.1e}{unit}", digits, e.value, e.half_width)
        } else {
            format!("{:.*}{unit} ± unresolved", digits, e.value)
        }
    };
    for f in fits {
        let angle = f
            .angle
            .map_or(String::new(), |a| format!(", angle {}", pm(a, 3, 90.0, "°")));
        blurlab::outln!(
            "  {:9} {} {}{}, origin ({}, {}); RMS kernel − model {:.2e} over {} cells",
            f.family.kind(),
            f.family.extent_name(),
            pm(f.extent, 4, f.extent.value.abs().max(1.0), " px"),
            angle,
            pm(f.phase[0], 3, 0.5, ""),
            pm(f.phase[1], 3, 0.5, ""),
            f.rms,
            f.points
        );
    }
}

/// What a kernel that is not `model` (at sub-pixel `origin`) is instead, from the families' fits
/// (`peak`: the kernel's largest weight over its sum; `best_passes`: the kernel is the best fit
/// within the bound; `model` is `None` when none was given and the check was against the best
/// fit).
fn diagnosis(model: Option<&Model>, origin: [f64; 2], fits: &[fit::Fit], peak: f64, best_passes: bool) -> String {
    let best = &fits[0];
    let closest = || {
        let next = fits.get(1).map_or(String::new(), |n| {
            format!("; the next family, {}, {:.1e}", n.family.kind(), n.rms / peak)
        });
        format!(
            "`{}` (RMS kernel − model {:.1e} of the peak weight{next})",
            best.describe(),
            best.rms / peak
        )
    };
    let Some(model) = model else {
        let why = match best.family {
            fit::Family::Gauss => format!(
                "a Gaussian sampled at cell centres, as fspecial('gaussian'), OpenCV and SciPy write one, is not integrated over the cells: if this one was, its σ is about {:.4} px, √(σ² + 1/12)",
                (best.extent.value.powi(2) + 1.0 / 12.0).sqrt()
            ),
            fit::Family::Disc => "a disc drawn by sampling or by approximate coverage is not integrated over the cells".into(),
            _ => "a line drawn with distance-weighted anti-aliasing, or a trajectory splatted onto the grid, is not integrated over the cells".into(),
        };
        return format!(
            "diagnosis: the kernel has {}, but not its cell integrals within the bound: closest {} ({why})",
            best.family.density(),
            closest()
        );
    };
    let family = fit::Family::of(model);
    if best_passes {
        return match family {
            Some(f) if f != best.family => format!(
                "diagnosis: the kernel is {} where the model is {}: it is `{}` within the bound",
                best.family.density(),
                f.density(),
                best.describe()
            ),
            // The same model at another phase: what `--origin` says, not what the kernel is.
            _ if same_at(model, &best.model, best.origin()) => format!(
                "diagnosis: the kernel is the model itself with displacement zero at ({:.3}, {:.3}) in its cell rather than ({:.3}, {:.3}): rerun with `--origin {:.3},{:.3}`",
                best.phase[0].value,
                best.phase[1].value,
                origin[0],
                origin[1],
                best.phase[0].value,
                best.phase[1].value
            ),
            _ => format!(
                "diagnosis: the kernel is `{}` within the bound: the model's family with other parameters",
                best.describe()
            ),
        };
    }
    match family {
        Some(family) if family != best.family => {
            let own = fits.iter().find(|f| f.family == family).map_or(f64::NAN, |f| f.rms);
            format!(
                "diagnosis: the kernel is closer to {} than to the model's family, {}: fitted freely, closest {}, the best {} fit {:.1e}",
                best.family.density(),
                family.density(),
                closest(),
                family.kind(),
                own / peak
            )
        }
        Some(_) => format!(
            "diagnosis: the kernel has the model's density, but not its pixel-cell integrals: fitted freely, closest {} (a line drawn with distance-weighted anti-aliasing, or a trajectory splatted onto the grid, is not integrated over the cells)",
            closest()
        ),
        None => format!("diagnosis: of the families, the closest is {}", closest()),
    }
}

/// Whether two models rasterise to the same weights (within 10⁻¹² in L1) at sub-pixel `origin`.
fn same_at(a: &Model, b: &Model, origin: [f64; 2]) -> bool {
    let opts = blurlab::psf::Options {
        phase: origin,
        ..Default::default()
    };
    match (blurlab::psf::build(a, &opts), blurlab::psf::build(b, &opts)) {
        (Ok(p), Ok(q)) if p.size() == q.size() => {
            p.weights()
                .iter()
                .zip(q.weights())
                .map(|(x, y)| (x - y).abs())
                .sum::<f64>()
                <= 1e-12
        }
        _ => false,
    }
}

/// The gap over the frequency plane, six decades below its largest value.
fn gap_map(c: &check::Check, model: &Model) -> Result<Vec<u8>> {
    use blurlab_cli::plot::{Axis, ColourMap, MapScale, Ramp};
    let max = c.map.iter().cloned().fold(f64::MIN_POSITIVE, f64::max);
    let (rows, cols) = c.map.dim();
    ColourMap {
        values: &c.map,
        zoom: (512 / rows.max(cols).max(1)).clamp(1, 8) as u32,
        title: format!("| |FFT| − |P| | against {}", model.describe()),
        x: Axis {
            first: -0.5,
            last: 0.5,
            label: "u (cycles per pixel)".into(),
        },
        y: Axis {
            first: -0.5,
            last: 0.5,
            label: "v (cycles per pixel)".into(),
        },
        scale: MapScale::Log { max, decades: 6.0 },
        ramp: Ramp::Inferno,
        bar_label: format!("gap, six decades below its largest {max:.2e}"),
    }
    .png()
}
