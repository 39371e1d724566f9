//! The `blurlab` command line: a thin clap layer over the library. Input errors exit with
//! status 2 and write nothing; a failed validation exits with status 1.

use blurlab::convolve::planner::{self, Costs};
use blurlab::convolve::{Boundary, EngineKind, Kernel};
use blurlab::error::{Error, Result};
use blurlab::motion::PathSpec;
use blurlab::psf::{self, Options};
use blurlab::spec::Model;
use blurlab::{io, validate};
use clap::{Args, Parser, Subcommand};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "blurlab",
    version,
    about = "Renders, models and verifies motion blur (Potmesil & Chakravarty 1983)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The paper end to end: figures 4, 7 (a–d) and 8 (a–b) with references and error maps, the
    /// validation table and the MTF gallery, into one folder with a Markdown page (README.md).
    Demo {
        /// Output folder.
        #[arg(long, default_value = "demo")]
        out: PathBuf,
        /// A quarter of the resolution and 4 reference samples (the CI check).
        #[arg(long)]
        small: bool,
    },
    /// Validate rasterised PSFs against analytic transfer functions; writes validation.md and the
    /// MTF gallery. Exit status 1 if any case fails.
    Validate {
        /// Output folder.
        #[arg(long, default_value = "reports")]
        out: PathBuf,
    },
    /// Rasterise a PSF and write it as .npy (with a .json sidecar), .png (heat map) or .csv.
    Psf {
        /// Component specs (see `blurlab specs`).
        #[arg(required = true)]
        specs: Vec<String>,
        /// Output file; the extension picks the format.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        raster: RasterArgs,
        /// Screen pixels per cell in PNG heat maps.
        #[arg(long, default_value_t = 8)]
        zoom: u32,
    },
    /// Plot analytic (continuous and pixel-grid) and numeric MTFs of a PSF along a direction.
    Mtf {
        /// Component specs (see `blurlab specs`).
        #[arg(required = true)]
        specs: Vec<String>,
        /// Output PNG (or SVG with --svg).
        #[arg(long)]
        out: PathBuf,
        /// Write SVG instead of PNG.
        #[arg(long)]
        svg: bool,
        /// Also write the samples as CSV (u, v, analytic, grid, numeric, bound).
        #[arg(long)]
        csv: Option<PathBuf>,
        /// Direction of the section in degrees (default: the motion's direction, else 0).
        #[arg(long, allow_hyphen_values = true)]
        angle: Option<f64>,
        /// Number of frequencies sampled.
        #[arg(long, default_value_t = 256)]
        points: usize,
        #[command(flatten)]
        raster: RasterArgs,
    },
    /// Blur an image (PNG 8/16-bit or OpenEXR) in linear light with a motion PSF.
    Blur {
        /// Input image.
        input: PathBuf,
        /// Motion path spec (see `blurlab specs`).
        #[arg(long)]
        motion: String,
        /// Shutter spec (default box over [0, 1]).
        #[arg(long)]
        shutter: Option<String>,
        /// Convolution engine: auto, direct, sparse, separable, running, fft, fft32 or overlap-add.
        #[arg(long, default_value = "auto", value_parser = parse_engine)]
        engine: EngineChoice,
        /// Largest acceptable error, relative to the image's peak (auto picks the cheapest engine
        /// predicted to meet it; default: below half a 16-bit step).
        #[arg(long, default_value_t = 5e-6)]
        tolerance: f64,
        /// What lies past the image's edges.
        #[arg(long, value_enum, default_value_t = Boundary::Zero)]
        boundary: Boundary,
        /// Output image (.png keeps the input's bit depth; .exr writes linear f32).
        #[arg(long)]
        out: PathBuf,
        /// Also write figure 4's panels (spectra of the image, the PSF and their product) here.
        #[arg(long)]
        spectra: Option<PathBuf>,
        /// Print every engine's predicted time and error and why the winner won.
        #[arg(long)]
        explain: bool,
        #[command(flatten)]
        raster: RasterArgs,
    },
    /// Measure the convolution cost model's constants on this machine and store them.
    Calibrate {
        /// Where to store them (default: $BLURLAB_CALIBRATION, else ~/.config/blurlab/calibration.toml).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Render a scene end to end into a folder (default `out/<scene>`): the instantaneous image,
    /// the blurred image (the paper's method), and with --reference N the distribution-ray-traced
    /// reference, an error map and RMSE/PSNR; PNGs (sRGB), `render.exr` (linear, multi-layer,
    /// with the time band and depth) and `summary.json`. With `--out FILE.png|.exr`, only the
    /// instantaneous image (and `<stem>-reference.<ext>`).
    Render {
        /// Scene file (TOML) or built-in scene name (`blurlab scenes`).
        scene: PathBuf,
        /// Output folder, or a single .png/.exr image.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Time samples per sub-pixel sample for the reference image (1..=4096).
        #[arg(long)]
        reference: Option<u32>,
        /// Seed of the reference's time jitter.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Also write the typed samples as CSV (`kind,x,y,r,g,b,depth,object,weight,layer,direct`).
        #[arg(long)]
        samples: Option<PathBuf>,
        /// Also write the layers as one multi-layer OpenEXR file: layers `stationary` and
        /// `object-<id>`, channels R, G, B, coverage and Z (depth).
        #[arg(long)]
        layers: Option<PathBuf>,
        /// Largest accepted image width or height (pixels).
        #[arg(long, default_value_t = blurlab::scene::MAX_RESOLUTION)]
        max_resolution: u32,
        /// Largest space-variance figure (pixels) for one PSF per object; past it, the object is
        /// blurred piecewise with regional PSFs.
        #[arg(long, default_value_t = 0.5)]
        max_variance: f64,
        /// Also cascade a focal-plane shutter with cut-off D cycles per pixel into every moving
        /// object's PSF (NOTES §4).
        #[arg(long, value_name = "D")]
        focal_plane: Option<f64>,
    },
    /// List the built-in scenes; with --write DIR also write them as TOML files.
    Scenes {
        /// Folder to write `<name>.toml` into.
        #[arg(long)]
        write: Option<PathBuf>,
    },
    /// Print every moving object's image path r'(t) and its space-variance figure (pixels).
    Paths {
        /// Scene file or built-in scene name.
        scene: PathBuf,
        /// Time steps over the exposure.
        #[arg(long, default_value_t = 8)]
        steps: usize,
    },
    /// Write the built-in test chart (Siemens star, slanted edge, colour checkerboard).
    Chart {
        /// Output image (.png or .exr).
        #[arg(long)]
        out: PathBuf,
        /// Side in pixels.
        #[arg(long, default_value_t = 512)]
        size: usize,
        /// PNG bit depth (8 or 16).
        #[arg(long, default_value_t = 8)]
        bits: u8,
    },
    /// Print the spec language: component kinds and their keys.
    Specs,
    /// Regenerate every report under --out (default `reports/`) from this build, with an index
    /// README.md: validation and MTF gallery, the paper's figures, speed against error,
    /// convolution, and the SciPy/OpenCV comparison (needs python3 and PyPI; kept if it cannot
    /// run). About 10 minutes on 2 cores (measured: 8 min).
    Report {
        /// Output folder.
        #[arg(long, default_value = "reports")]
        out: PathBuf,
        /// Only these parts (comma-separated: validation, figures, speed-vs-error, convolution,
        /// peers).
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
    },
}

/// The analysis programs, compiled into the CLI for `blurlab report` (each is also a binary).
#[allow(dead_code)]
#[path = "../analysis/convolution.rs"]
mod convolution_report;
#[allow(dead_code)]
#[path = "../analysis/speed_vs_error.rs"]
mod speed_vs_error_report;

/// The parts of `blurlab report`: `(name, file, what it is)`.
const REPORT_PARTS: &[(&str, &str, &str)] = &[
    (
        "validation",
        "validation.md",
        "every rasterised PSF against its analytic pixel-grid transfer function, with the bound each gap must meet; the MTF gallery (mtf-gallery.md)",
    ),
    (
        "figures",
        "figures/README.md",
        "the paper's figures 4, 7 and 8 end to end (the `demo`), each beside its distribution-ray-traced reference and error map",
    ),
    (
        "speed-vs-error",
        "speed-vs-error.md",
        "the paper's method against distribution ray tracing, N = 1 … 256: time, error, error by region, time ratio at equal error",
    ),
    (
        "convolution",
        "convolution.md",
        "the convolution engines: crossovers, growth with image size, the planner against the measured fastest, speed against error",
    ),
    (
        "peers",
        "peers.md",
        "blurlab's engines against SciPy and OpenCV on the same images, in the same run",
    ),
];

fn run_report(out: &Path, only: &[String]) -> Result<bool> {
    for o in only {
        if !REPORT_PARTS.iter().any(|p| p.0 == o) {
            return Err(Error::invalid(
                "only",
                o,
                "validation, figures, speed-vs-error, convolution or peers",
            ));
        }
    }
    let wanted = |name: &str| only.is_empty() || only.iter().any(|o| o == name);
    std::fs::create_dir_all(out).map_err(|e| Error::Io {
        path: out.to_path_buf(),
        message: e.to_string(),
    })?;
    let mut ok = true;
    let mut status: Vec<(&str, String)> = vec![];
    for (name, _, _) in REPORT_PARTS {
        if !wanted(name) {
            continue;
        }
        let start = std::time::Instant::now();
        eprintln!("report: {name}…");
        let result: Result<String> = match *name {
            "validation" => run_validate(out).map(|pass| {
                ok &= pass;
                "regenerated".into()
            }),
            "figures" => blurlab::demo::run(&out.join("figures"), blurlab::demo::Size::FULL).map(|(_, pass)| {
                ok &= pass;
                "regenerated".into()
            }),
            "speed-vs-error" => {
                speed_vs_error_report::run(out, speed_vs_error_report::WIDTH, speed_vs_error_report::HIGH)
                    .map(|_| "regenerated".into())
            }
            "convolution" => convolution_report::report(out).map(|_| "regenerated".into()),
            _ => {
                let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("analysis/peers");
                match std::process::Command::new("bash")
                    .arg(&script)
                    .arg(out.join("peers.md"))
                    .status()
                {
                    Ok(s) if s.success() => Ok("regenerated".into()),
                    Ok(s) => Ok(format!(
                        "not regenerated (analysis/peers exited with {s}); the file is from an earlier run"
                    )),
                    Err(e) => Ok(format!("not regenerated ({e}); the file is from an earlier run")),
                }
            }
        };
        let what = result?;
        status.push((name, format!("{what} in {:.0} s", start.elapsed().as_secs_f64())));
    }
    // The index.
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into());
    let mut md = format!(
        "# Reports\n\nEverything here is regenerated by `cargo run --release -- report` (about 10 minutes on \
         2 cores; `--only PART,…` for some of it). Last run: build of commit `{commit}` on {} threads.\n\n\
         | report | what it shows | last run |\n|---|---|---|\n",
        rayon::current_num_threads()
    );
    let previous = std::fs::read_to_string(out.join("README.md")).unwrap_or_default();
    for (name, file, what) in REPORT_PARTS {
        let last = status
            .iter()
            .find(|s| s.0 == *name)
            .map(|s| s.1.clone())
            .or_else(|| {
                // Keep the earlier run's line for parts not run now.
                previous
                    .lines()
                    .find(|l| l.starts_with(&format!("| [{name}]")))
                    .and_then(|l| l.rsplit('|').nth(1).map(|c| c.trim().to_string()))
            })
            .unwrap_or_else(|| "not run".into());
        let _ = writeln!(md, "| [{name}]({file}) | {what} | {last} |");
    }
    md += "\nThe standalone programs: `cargo run --release --bin convolution`, `cargo run --release --bin \
           speed-vs-error`, `analysis/peers`, `cargo run --release -- demo --out reports/figures`, \
           `cargo run --release -- validate`.\n";
    io::write_atomic(&out.join("README.md"), md.as_bytes())?;
    println!("wrote {}", out.join("README.md").display());
    Ok(ok)
}

/// `--engine`: `auto` (`None`: the planner's choice) or an engine.
#[derive(Clone, Copy)]
struct EngineChoice(Option<EngineKind>);

fn parse_engine(s: &str) -> std::result::Result<EngineChoice, String> {
    use clap::ValueEnum;
    if s == "auto" {
        return Ok(EngineChoice(None));
    }
    EngineKind::from_str(s, false)
        .map(|e| EngineChoice(Some(e)))
        .map_err(|_| {
            let names: Vec<&str> = EngineKind::all().iter().map(|e| e.name()).collect();
            format!("expected `auto` or one of {}", names.join(", "))
        })
}

#[derive(Args, Clone)]
struct RasterArgs {
    /// Sub-pixel position of displacement zero, "x,y" in [0, 1).
    #[arg(long, default_value = "0.5,0.5", allow_hyphen_values = true)]
    origin: String,
    /// Grid cells per pixel.
    #[arg(long, default_value_t = 1)]
    supersample: u32,
    /// Largest PSF extent in pixels.
    #[arg(long, default_value_t = 4096)]
    max_extent: usize,
    /// Reference time: displacement is measured from the path's position then (default: exposure start).
    #[arg(long, allow_hyphen_values = true)]
    reference: Option<f64>,
}

impl RasterArgs {
    fn options(&self) -> Result<Options> {
        let parts: Vec<&str> = self.origin.split(',').collect();
        let parse = |s: &str| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| Error::invalid("origin", &self.origin, "two numbers \"x,y\" in [0, 1)"))
        };
        if parts.len() != 2 {
            return Err(Error::invalid("origin", &self.origin, "two numbers \"x,y\" in [0, 1)"));
        }
        let o = Options {
            phase: [parse(parts[0])?, parse(parts[1])?],
            supersample: self.supersample,
            max_extent: self.max_extent,
        };
        o.validate()?;
        Ok(o)
    }

    fn model(&self, specs: &[String]) -> Result<Model> {
        let mut m = Model::from_specs(specs)?;
        m.reference = self.reference;
        Ok(m)
    }
}

/// The motion's direction in degrees, where the spec names one.
fn motion_angle(m: &Model) -> f64 {
    match &m.motion {
        Some(PathSpec::Uniform { vector: Some(v), .. }) => v[1].atan2(v[0]).to_degrees(),
        Some(PathSpec::Uniform { angle, .. })
        | Some(PathSpec::Accel { angle, .. })
        | Some(PathSpec::Harmonic { angle, .. }) => angle.unwrap_or(0.0),
        _ => 0.0,
    }
}

fn run_validate(out: &Path) -> Result<bool> {
    let results = validate::run_all()?;
    print!("{}", validate::report(&results));
    validate::write_reports(out, &results)?;
    println!(
        "\nwrote {} and {}",
        out.join("validation.md").display(),
        out.join("mtf-gallery.md").display()
    );
    Ok(results.iter().all(|r| r.passed()))
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Demo { out, small } => {
            let size = if small {
                blurlab::demo::Size::SMALL
            } else {
                blurlab::demo::Size::FULL
            };
            let start = std::time::Instant::now();
            let (_, passed) = blurlab::demo::run(&out, size)?;
            println!(
                "wrote {} ({:.1} s on {} threads)",
                out.join("README.md").display(),
                start.elapsed().as_secs_f64(),
                rayon::current_num_threads()
            );
            Ok(if passed { ExitCode::SUCCESS } else { ExitCode::from(1) })
        }
        Command::Report { out, only } => Ok(if run_report(&out, &only)? {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        }),
        Command::Validate { out } => Ok(if run_validate(&out)? {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        }),
        Command::Psf {
            specs,
            out,
            raster,
            zoom,
        } => {
            let model = raster.model(&specs)?;
            let opts = raster.options()?;
            let ext = out
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("")
                .to_ascii_lowercase();
            if !matches!(ext.as_str(), "npy" | "png" | "csv") {
                return Err(Error::invalid(
                    "out",
                    out.display(),
                    "a file ending in .npy, .png or .csv",
                ));
            }
            let p = psf::build(&model, &opts)?;
            match ext.as_str() {
                "npy" => {
                    let sidecar = serde_json::json!({
                        "origin": p.origin(),
                        "pitch": p.pitch(),
                        "size": [p.size().0, p.size().1],
                        "sum": p.sum(),
                        "centroid_px": p.centroid(),
                        "error_bound_l1": p.error_bound(),
                        "layout": "float64, rows are y; cell (i, j) covers [i, i+1) x [j, j+1) grid units; origin is displacement zero",
                        "model": model,
                        "specs": specs,
                    });
                    let bytes = io::npy_bytes(&p)?;
                    io::write_atomic(&out, &bytes)?;
                    let json = serde_json::to_string_pretty(&sidecar).map_err(|e| Error::Unsupported(e.to_string()))?;
                    io::write_atomic(&out.with_extension("json"), json.as_bytes())?;
                }
                "png" => io::write_atomic(&out, &io::heatmap_png(&p, zoom)?)?,
                _ => io::write_atomic(&out, &io::csv_bytes(&p))?,
            }
            println!(
                "{}: {}×{} cells, origin ({}, {}), sum {:.15}, L1 error bound {:.2e}",
                out.display(),
                p.size().0,
                p.size().1,
                p.origin()[0],
                p.origin()[1],
                p.sum(),
                p.error_bound()
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Mtf {
            specs,
            out,
            svg,
            csv,
            angle,
            points,
            raster,
        } => {
            let model = raster.model(&specs)?;
            let opts = raster.options()?;
            let angle = match angle {
                Some(a) => blurlab::error::finite("angle", a)?,
                None => motion_angle(&model),
            };
            if !(2..=100_000).contains(&points) {
                return Err(Error::invalid("points", points, "between 2 and 100000"));
            }
            let (_, rows) = validate::mtf_rows(&model, &opts, angle, points)?;
            let chart = validate::mtf_chart(&model.describe(), &rows, angle);
            if svg {
                io::write_atomic(&out, chart.svg(900, 640)?.as_bytes())?;
            } else {
                io::write_atomic(&out, &chart.png(900, 640)?)?;
            }
            if let Some(path) = csv {
                let mut s = String::from("u,v,analytic,grid,numeric,bound\n");
                for r in &rows {
                    s.push_str(&format!(
                        "{:e},{:e},{:e},{:e},{:e},{:e}\n",
                        r.0, r.1, r.2, r.3, r.4, r.5
                    ));
                }
                io::write_atomic(&path, s.as_bytes())?;
            }
            println!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Blur {
            input,
            motion,
            shutter,
            engine,
            tolerance,
            boundary,
            out,
            spectra,
            explain,
            raster,
        } => {
            let mut model = Model::from_motion(&motion, shutter.as_deref())?;
            model.reference = raster.reference;
            let opts = raster.options()?;
            if opts.supersample != 1 {
                return Err(Error::invalid(
                    "supersample",
                    opts.supersample,
                    "1 (blurring uses the pixel grid)",
                ));
            }
            let ext = out
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("")
                .to_ascii_lowercase();
            if !matches!(ext.as_str(), "png" | "exr") {
                return Err(Error::invalid("out", out.display(), "a file ending in .png or .exr"));
            }
            blurlab::error::positive("tolerance", tolerance)?;
            let picture = io::read_picture(&input)?;
            let psf = psf::build(&model, &opts)?;
            let kernel = Kernel::from_psf(&psf)?;
            let blurred = blur_picture(&picture, &kernel, boundary, engine.0, tolerance, explain)?;
            let bytes = io::picture_bytes(&blurred, &out)?;
            if let Some(dir) = &spectra {
                blurlab::demo::write_spectra(dir, &picture, &psf, &blurred)?;
            }
            io::write_atomic(&out, &bytes)?;
            println!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Calibrate { out } => {
            let path = match out.or_else(Costs::default_path) {
                Some(p) => p,
                None => return Err(Error::invalid("out", "unset", "a path (no HOME to default to)")),
            };
            let costs = planner::calibrate()?;
            let text = toml::to_string(&costs).map_err(|e| Error::Unsupported(e.to_string()))?;
            io::write_atomic(
                &path,
                format!(
                    "# blurlab cost model constants (seconds per model unit), measured by `blurlab calibrate`\n{text}"
                )
                .as_bytes(),
            )?;
            print!("{text}");
            println!("wrote {}", path.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Render {
            scene,
            out,
            reference,
            seed,
            samples,
            layers,
            max_resolution,
            max_variance,
            focal_plane,
        } => {
            if let Some(n) = reference {
                if !(1..=4096).contains(&n) {
                    return Err(Error::invalid("reference", n, "1..=4096 time samples"));
                }
            }
            let is_image = out
                .as_ref()
                .and_then(|o| o.extension())
                .is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("exr"));
            if !is_image {
                let limits = blurlab::scene::Limits { max_resolution };
                let name = scene
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or("scene")
                    .to_string();
                let dir = out.unwrap_or_else(|| PathBuf::from("out").join(&name));
                let scene = blurlab::scene::Scene::load_or_builtin_with(&scene, &limits)?;
                let opts = blurlab::pipeline::Options {
                    reference,
                    seed,
                    settings: blurlab::process::Settings {
                        max_variance: blurlab::error::positive("max-variance", max_variance)?,
                        focal_plane: match focal_plane {
                            Some(d) if !(d.is_finite() && d > 0.0 && d <= 1.0) => {
                                return Err(Error::invalid("focal-plane", d, "a cut-off in (0, 1] cycles per pixel"))
                            }
                            d => d,
                        },
                        ..Default::default()
                    },
                };
                if scene.objects.iter().all(|o| !o.moves()) && scene.camera.motion.is_none() {
                    println!("nothing moves in this scene: the blurred image is the instantaneous image");
                }
                let (images, summary) = blurlab::pipeline::compute(&scene, &name, &opts)?;
                blurlab::pipeline::write(&dir, &images, &summary, true)?;
                println!(
                    "{name}: {}×{} on {} threads; paper's method {:.2} s",
                    summary.width, summary.height, summary.threads, summary.seconds_paper
                );
                for l in &summary.layers {
                    if l.regions > 0 {
                        println!(
                            "  {:<14} travel {:6.1} px, space variance {:6.2} px: {}, PSF ≤ {}×{}, engines {}",
                            l.name,
                            l.travel,
                            l.variance,
                            if l.regions == 1 {
                                "one PSF".to_string()
                            } else {
                                format!("{} regional PSFs", l.regions)
                            },
                            l.psf.0,
                            l.psf.1,
                            l.engines.join(", ")
                        );
                    }
                }
                if let (Some(t), Some(e), Some(p), Some(e0)) = (
                    summary.seconds_reference,
                    summary.rmse_blurred,
                    summary.psnr_blurred,
                    summary.rmse_instantaneous,
                ) {
                    println!(
                        "  reference ({} time samples) {t:.2} s; RMSE blurred {e:.5} ({p:.1} dB), instantaneous {e0:.5}",
                        reference.unwrap_or(0)
                    );
                }
                println!("wrote {}", dir.display());
                return Ok(ExitCode::SUCCESS);
            }
            let out = out.unwrap_or_default();
            let ext = out
                .extension()
                .and_then(|e| e.to_str())
                .unwrap_or("")
                .to_ascii_lowercase();
            let encoding = match ext.as_str() {
                "png" => io::Encoding::Srgb8,
                "exr" => io::Encoding::LinearF32,
                _ => return Err(Error::invalid("out", out.display(), "a file ending in .png or .exr")),
            };
            if let Some(l) = &layers {
                if !l.extension().is_some_and(|e| e.eq_ignore_ascii_case("exr")) {
                    return Err(Error::invalid("layers", l.display(), "a file ending in .exr"));
                }
            }
            if let Some(n) = reference {
                if !(1..=4096).contains(&n) {
                    return Err(Error::invalid("reference", n, "1..=4096 time samples"));
                }
            }
            let limits = blurlab::scene::Limits { max_resolution };
            let scene = blurlab::scene::Scene::load_or_builtin_with(&scene, &limits)?;
            let renderer = blurlab::render::Renderer::new(&scene);
            let encode = |bands| {
                io::picture_bytes(
                    &io::Picture {
                        bands,
                        alpha: None,
                        encoding,
                    },
                    &out,
                )
            };
            let start = std::time::Instant::now();
            let still = encode(renderer.render())?;
            let t_still = start.elapsed().as_secs_f64();
            let reference = match reference {
                Some(n) => {
                    let start = std::time::Instant::now();
                    let bytes = encode(renderer.render_reference(n, seed)?)?;
                    Some((bytes, start.elapsed().as_secs_f64()))
                }
                None => None,
            };
            let typed = if samples.is_some() || layers.is_some() {
                Some(renderer.samples()?)
            } else {
                None
            };
            io::write_atomic(&out, &still)?;
            println!(
                "wrote {} ({t_still:.2} s, {} threads)",
                out.display(),
                rayon::current_num_threads()
            );
            if let (Some(path), Some(typed)) = (&samples, &typed) {
                io::write_atomic(path, blurlab::samples::to_csv(typed).as_bytes())?;
                println!("wrote {} ({} samples)", path.display(), typed.len());
            }
            if let (Some(path), Some(typed)) = (&layers, &typed) {
                let moving: Vec<bool> = scene.objects.iter().map(|o| o.moves()).collect();
                let (w, h) = (scene.camera.width as usize, scene.camera.height as usize);
                let layers = blurlab::samples::layers(typed, &moving, w, h);
                io::write_atomic(path, &blurlab::samples::layers_exr(&layers)?)?;
                println!("wrote {} ({} layers)", path.display(), layers.len());
            }
            if let Some((bytes, t)) = reference {
                let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("render");
                let path = out.with_file_name(format!("{stem}-reference.{ext}"));
                io::write_atomic(&path, &bytes)?;
                println!("wrote {} ({t:.2} s)", path.display());
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Scenes { write } => {
            for (name, what, src) in blurlab::scene::BUILTIN {
                println!("{name:10} {what}");
                if let Some(dir) = &write {
                    io::write_atomic(&dir.join(format!("{name}.toml")), src.as_bytes())?;
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Paths { scene, steps } => {
            if !(1..=10_000).contains(&steps) {
                return Err(Error::invalid("steps", steps, "1..=10000"));
            }
            let scene = blurlab::scene::Scene::load_or_builtin(&scene)?;
            let r = blurlab::render::Renderer::new(&scene);
            for (i, o) in scene.objects.iter().enumerate() {
                if o.motion.is_none() {
                    continue;
                }
                match r.image_path(i, steps)? {
                    Some((path, variance)) => {
                        let pts: Vec<String> = path
                            .iter()
                            .map(|p| format!("t={:.3}: ({:.2}, {:.2})", p[0], p[1], p[2]))
                            .collect();
                        println!(
                            "object {i} `{}`: space variance {variance:.3} px\n  {}",
                            o.name,
                            pts.join("\n  ")
                        );
                    }
                    None => println!(
                        "object {i} `{}`: no image path (unbounded, or behind the camera)",
                        o.name
                    ),
                }
            }
            Ok(ExitCode::SUCCESS)
        }
        Command::Chart { out, size, bits } => {
            if !(16..=io::MAX_IMAGE_SIDE as usize).contains(&size) {
                return Err(Error::invalid(
                    "size",
                    size,
                    format!("a side in 16..={}", io::MAX_IMAGE_SIDE),
                ));
            }
            let encoding = match bits {
                8 => io::Encoding::Srgb8,
                16 => io::Encoding::Srgb16,
                b => return Err(Error::invalid("bits", b, "8 or 16")),
            };
            let bytes = io::picture_bytes(&io::test_chart(size, encoding), &out)?;
            io::write_atomic(&out, &bytes)?;
            println!("wrote {}", out.display());
            Ok(ExitCode::SUCCESS)
        }
        Command::Specs => {
            print!("{}", blurlab::spec::HELP);
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Blurs every colour band (premultiplied by alpha when there is one) with one engine.
fn blur_picture(
    p: &io::Picture,
    kernel: &Kernel,
    boundary: Boundary,
    engine: Option<EngineKind>,
    tolerance: f64,
    explain: bool,
) -> Result<io::Picture> {
    let mut bands: Vec<ndarray::Array2<f64>> = match &p.alpha {
        Some(a) => p.bands.iter().map(|b| b * a).collect(),
        None => p.bands.clone(),
    };
    if let Some(a) = &p.alpha {
        bands.push(a.clone());
    }
    let costs = Costs::load_or_default();
    let out = match engine {
        Some(e) => {
            if explain {
                let problem = blurlab::convolve::Problem::new(&bands, kernel.clone(), boundary, None)?;
                let plan = blurlab::convolve::plan_for(&problem, tolerance, &costs);
                eprint!("{}", plan.explain());
                eprintln!("engine forced: `{}`", e.name());
            }
            blurlab::convolve::convolve(&bands, kernel, boundary, None, e)?
        }
        None => {
            let (out, plan) = blurlab::convolve::convolve_auto(&bands, kernel, boundary, None, tolerance, &costs)?;
            if explain {
                eprint!("{}", plan.explain());
            }
            out
        }
    };
    let mut out = out;
    let alpha = p.alpha.as_ref().map(|_| out.pop().expect("alpha band"));
    if let Some(a) = &alpha {
        for b in out.iter_mut() {
            ndarray::Zip::from(b)
                .and(a)
                .for_each(|v, &w| *v = if w > 0.0 { *v / w } else { 0.0 });
        }
    }
    Ok(io::Picture {
        bands: out,
        alpha,
        encoding: p.encoding,
    })
}

fn main() -> ExitCode {
    blurlab::progress::enable();
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
