//! `blurlab blur`: a picture blurred in linear light by a PSF from specs (`--motion`, `--psf`)
//! or by a kernel the user brings (`--kernel`), with the planner's engine or every engine
//! measured (`--compare`).

use crate::args::{extension, parse_boundary, parse_engine, EngineChoice, RasterArgs};
use blurlab::convolve::{blur_picture, Boundary, Kernel};
use blurlab::error::{positive, Error, Result};
use blurlab::io;
use blurlab::psf::{self, Model};
use blurlab_cli::calibration;
use clap::Args;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The arguments of `blurlab blur`.
#[derive(Args)]
#[command(group(clap::ArgGroup::new("blur-by").required(true).args(["motion", "psf", "kernel"])))]
pub struct BlurArgs {
    /// Input image.
    pub input: PathBuf,
    /// Layer of an OpenEXR input to blur: a part's name, or `part.prefix` for channels named
    /// `prefix.R` … (default: the first layer with R, G, B or Y channels; the one read is named).
    #[arg(long)]
    pub layer: Option<String>,
    /// Motion path spec (see `blurlab specs`); with `--shutter`, the PSF of that motion.
    #[arg(long)]
    pub motion: Option<String>,
    /// Shutter spec for `--motion` (default box over [0, 1]).
    #[arg(long, conflicts_with_all = ["psf", "kernel"])]
    pub shutter: Option<String>,
    /// Component specs, as `blurlab psf` takes them (motion, shutter, defocus disc, focal-plane
    /// and curtain shutters, cascades): `--psf disc:radius=3 uniform:length=20`.
    #[arg(long, num_args = 1.., value_name = "SPEC")]
    pub psf: Vec<String>,
    /// A kernel file: `.npy` (float64 or float32), CSV rows, or an OpenEXR layer; rows are y.
    #[arg(long, value_name = "FILE")]
    pub kernel: Option<PathBuf>,
    /// The kernel cell `column,row` holding displacement zero (default: the file's own record
    /// where `blurlab psf` wrote it, else the centre cell (width/2, height/2) rounded down, as
    /// OpenCV's and SciPy's defaults; note that OpenCV's `filter2D` correlates: flip its kernel).
    #[arg(long, value_name = "X,Y", requires = "kernel", allow_hyphen_values = true)]
    pub kernel_origin: Option<String>,
    /// Convolution engine: auto, direct, sparse, separable, running, lattice, fft, fft32,
    /// overlap-save or overlap-save32.
    #[arg(long, default_value = "auto", value_parser = parse_engine)]
    pub engine: EngineChoice,
    /// Largest acceptable error, relative to the image's peak (auto picks the cheapest engine
    /// predicted to meet it; default: below half a 16-bit step). `--tolerance` is an older name
    /// for it.
    #[arg(long, value_name = "E", alias = "tolerance", default_value_t = blurlab::convolve::planner::DEFAULT_RELATIVE_ERROR, allow_hyphen_values = true)]
    pub relative_error: f64,
    /// What lies past the image's edges: `reflect` by default, as SciPy's `ndimage` and
    /// OpenCV's `filter2D` do (a photograph blurred against zeros darkens along its borders);
    /// `zero` keeps the energy that leaves the frame out, the paper's choice for its layers;
    /// `wrap` makes the blur periodic (then |G| = |F·H| exactly in `--spectra`).
    #[arg(long, default_value = "reflect", value_parser = parse_boundary)]
    pub boundary: Boundary,
    /// Output image (.png keeps the input's bit depth; .exr writes linear f32).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write figure 4's panels (spectra of the image, the PSF and their product) here.
    #[arg(long)]
    pub spectra: Option<PathBuf>,
    /// Print every engine's predicted time and error and why the winner won.
    #[arg(long)]
    pub explain: bool,
    /// Run every engine that can run the kernel on this image (a first run, then three warm
    /// runs interleaved), measure each one's error against the exact sum, and print them beside
    /// the planner's predictions; the output is the planner's (or `--engine`'s) result.
    #[arg(long)]
    pub compare: bool,
    /// Print the time of each stage (decode, convert, PSF, pad, plan, convolve, encode, write)
    /// on stderr.
    #[arg(long)]
    pub timings: bool,
    #[command(flatten)]
    pub raster: RasterArgs,
}

/// `blurlab blur`.
pub fn blur(a: &BlurArgs) -> Result<ExitCode> {
    extension("out", &a.out, &["png", "exr"])?;
    positive("relative-error", a.relative_error)?;
    if same_file(&a.input, &a.out) {
        return Err(Error::invalid(
            "out",
            a.out.display(),
            "a file other than the input (blurring in place would destroy it)",
        ));
    }
    let costs = calibration::costs()?;
    let mut stages = blurlab::progress::Stages::new();
    let (picture, layer) = io::read_picture_layer_staged(&a.input, a.layer.as_deref(), &mut stages)?;
    if let Some(name) = layer {
        let shown = if name.is_empty() {
            "the unnamed layer".to_string()
        } else {
            format!("layer `{name}`")
        };
        blurlab::outln!("read {shown} of {}", a.input.display());
    }
    let kernel = blur_kernel(a)?;
    // The padded bands, the output and a transform's buffers: about four f64 copies of each
    // band grown by the kernel.
    let (h, w) = picture.bands[0].dim();
    let (kw, kh) = kernel.size();
    let padded = ((w + kw) * (h + kh)) as f64 * picture.bands.len() as f64;
    blurlab::budget::check("input", format!("{} ({w}×{h})", a.input.display()), padded * 8.0 * 4.0)?;
    if let Some(dir) = &a.spectra {
        // The picture and the blurred one live on while the spectra are made.
        let pictures = 2.0 * (w * h * picture.bands.len()) as f64 * 8.0;
        let spectra = blurlab_cli::demo::spectra_bytes((w, h), (kw, kh));
        blurlab::budget::check("spectra", dir.display(), pictures + spectra)?;
    }
    stages.lap("PSF and kernel");
    if a.compare {
        compare(a, &picture, &kernel, &costs)?;
    }
    let (blurred, plan) = blur_picture(
        &picture,
        &kernel,
        a.boundary,
        a.engine.0,
        a.relative_error,
        &costs,
        &mut stages,
    )?;
    if a.explain {
        blurlab::err!("{}", plan.explain());
        blurlab::errln!("from {}", calibration::source());
        if let Some(e) = a.engine.0 {
            blurlab::errln!("engine forced: `{}`", e.name());
        }
    }
    let mut set = vec![(a.out.clone(), io::picture_bytes(&blurred, &a.out)?)];
    stages.lap("encode");
    if let Some(dir) = &a.spectra {
        set.extend(
            blurlab_cli::demo::spectra_files(&picture, kernel.weights.view(), &blurred)?
                .into_iter()
                .map(|(n, b)| (dir.join(n), b)),
        );
    }
    io::write_set(&set)?;
    stages.lap("write (atomic)");
    if a.timings {
        blurlab::err!("{}", stages.table());
    }
    blurlab::outln!("wrote {}", a.out.display());
    Ok(ExitCode::SUCCESS)
}

/// `--compare`: every engine on the picture's own problem, its table on stdout.
fn compare(
    a: &BlurArgs,
    picture: &io::Picture,
    kernel: &Kernel,
    costs: &blurlab::convolve::planner::Costs,
) -> Result<()> {
    use blurlab::convolve::{compare, picture_problem, planner};
    // Warm runs reuse freed memory, as the calibration's did: the times compare with its.
    planner::keep_freed_memory();
    // Its own padded problem: the blur that follows pads again, a cost that `--compare`, which
    // runs every engine four times, does not notice.
    let problem = picture_problem(picture, kernel, a.boundary, &mut blurlab::progress::Stages::new())?;
    let plan = planner::Planner::new(*costs).plan(&problem, a.relative_error);
    let (w, h) = problem.image;
    blurlab::outln!(
        "every engine on {} ({w}×{h}, {} bands, boundary {}), kernel {}×{} with {} non-zero:",
        a.input.display(),
        problem.padded.len(),
        a.boundary.name(),
        kernel.size().0,
        kernel.size().1,
        kernel.nonzeros()
    );
    let table = compare::compare(&problem, &plan, a.relative_error, 3)?;
    blurlab::out!("{}", table.table());
    blurlab::outln!("predictions from {}", calibration::source());
    if let Some(e) = a.engine.0 {
        blurlab::outln!("the output is `{}`'s (--engine)", e.name());
    }
    Ok(())
}

/// The kernel `blur` convolves with: from `--motion`/`--shutter`, from `--psf` specs, or read
/// from `--kernel`; its size and origin printed for a kernel file.
fn blur_kernel(a: &BlurArgs) -> Result<Kernel> {
    let opts = a.raster.options()?;
    let Some(path) = &a.kernel else {
        let mut model = match &a.motion {
            Some(motion) => Model::from_motion(motion, a.shutter.as_deref())?,
            None => Model::from_specs(&a.psf)?,
        };
        model.reference = a.raster.reference;
        if opts.supersample != 1 {
            return Err(Error::invalid(
                "supersample",
                opts.supersample,
                "1 (blurring uses the pixel grid)",
            ));
        }
        return Kernel::from_psf(&psf::build(&model, &opts)?);
    };
    if opts != psf::Options::default() || a.raster.reference.is_some() {
        return Err(Error::invalid(
            "kernel",
            path.display(),
            "no --origin, --supersample, --max-extent or --reference: they shape a PSF built from specs, and a kernel file is used as it is (--kernel-origin places it)",
        ));
    }
    let (weights, _) = io::read_kernel("kernel", path, None)?;
    let (h, w) = weights.dim();
    let (anchor, from) = match &a.kernel_origin {
        Some(text) => (parse_cell(text)?, "--kernel-origin".to_string()),
        None => match io::recorded_origin("kernel", path)? {
            // A cell's weight is its integral over [i, i+1): displacement zero at x lies in
            // cell ⌊x⌋, as `Kernel::from_psf` places it.
            Some([x, y]) if x >= 0.0 && y >= 0.0 => {
                ((x.floor() as usize, y.floor() as usize), "the file's record".into())
            }
            Some(o) => {
                return Err(Error::invalid(
                    "kernel",
                    path.display(),
                    format!("an origin inside the kernel (its record gives {o:?}; give --kernel-origin)"),
                ))
            }
            None => ((w / 2, h / 2), "the centre cell".into()),
        },
    };
    let kernel = Kernel::new("kernel", weights, anchor)?;
    blurlab::outln!(
        "kernel {}: {w}×{h} cells, sum {:.9}, displacement zero at cell ({}, {}) ({from})",
        path.display(),
        kernel.weights.sum(),
        anchor.0,
        anchor.1
    );
    Ok(kernel)
}

/// `--kernel-origin column,row`.
fn parse_cell(text: &str) -> Result<(usize, usize)> {
    let bad = || {
        Error::invalid(
            "kernel-origin",
            text,
            "two cell indices \"column,row\" (whole numbers from 0)",
        )
    };
    let parts: Vec<&str> = text.split(',').collect();
    let [x, y] = parts.as_slice() else { return Err(bad()) };
    Ok((
        x.trim().parse().map_err(|_| bad())?,
        y.trim().parse().map_err(|_| bad())?,
    ))
}

/// Whether `a` and `b` name one file (both exist and resolve to the same path).
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}
