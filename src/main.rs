//! The `blurlab` command line: a thin clap layer over the library. Input errors exit with
//! status 2 and write nothing; a failed validation exits with status 1.

use blurlab::error::{Error, Result};
use blurlab::motion::PathSpec;
use blurlab::psf::{self, Options};
use blurlab::spec::Model;
use blurlab::{io, validate};
use clap::{Args, Parser, Subcommand};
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
    /// Run the built-in default: the validation table and the MTF gallery, into --out.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "reports")]
        out: PathBuf,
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
    /// Print the spec language: component kinds and their keys.
    Specs,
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
        Command::Demo { out } | Command::Validate { out } => Ok(if run_validate(&out)? {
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
        Command::Specs => {
            print!("{}", blurlab::spec::HELP);
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
