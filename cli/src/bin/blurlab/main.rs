//! The `blurlab` command line: a thin clap layer over the library, one function per
//! subcommand ([`commands`]), argument helpers ([`args`]), the measuring commands ([`measure`])
//! and the scene commands ([`render`]). Input errors exit with status 2 and
//! write nothing; a failed validation, or a kernel `check` finds is not its model, exits with 1.

mod args;
mod blur;
mod commands;
mod measure;
mod outputs;
mod render;
mod sfr;
mod sfr_edges;
mod sfr_star;

use args::RasterArgs;
use blur::BlurArgs;
use clap::{Parser, Subcommand};
use render::RenderArgs;
use std::path::PathBuf;
use std::process::ExitCode;

/// `blurlab demo --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_DEMO: &str = "Examples:\n  blurlab demo --out /tmp/demo\n  blurlab demo --small";
/// `blurlab validate --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_VALIDATE: &str = "Examples:\n  blurlab validate --out /tmp/validation\n  blurlab validate --rendered --time-samples 16 --out /tmp/validation\n  blurlab validate --rendered --target edge-accel --time-samples 16";
/// `blurlab psf --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_PSF: &str = "Examples:\n  blurlab psf accel:length=40 multi:count=5,period=0.4,open=0.2 --out psf.npy\n  blurlab psf uniform:length=12,angle=30 --out psf.csv";
/// `blurlab mtf --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_MTF: &str = "Examples:\n  blurlab mtf uniform:length=20,angle=30 --out mtf.png --csv mtf.csv";
/// `blurlab sfr --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_SFR: &str = "Examples:\n  blurlab sfr chart.png --roi 352,64,64,128 --out sfr.png --csv sfr.csv\n  blurlab sfr blurred.png --roi 344,64,80,128 --model uniform:length=40,angle=30 --out sfr-model.svg";
/// `blurlab check --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_CHECK: &str =
    "Examples:\n  blurlab check psf.csv --model uniform:length=12,angle=30\n  blurlab check psf.csv";
/// `blurlab blur --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_BLUR: &str = "Examples:\n  blurlab blur chart.png --motion uniform:length=40,angle=30 --out blurred.png --explain\n  blurlab blur chart.png --psf disc:radius=3 uniform:length=20 --compare --out defocused.png\n  blurlab blur chart.png --kernel psf.npy --out k-blurred.png\n  blurlab blur out/fig8/render.exr --layer reference --motion uniform:length=9 --out ref-blurred.exr";
/// `blurlab calibrate --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_CALIBRATE: &str = "Examples:\n  blurlab calibrate";
/// `blurlab render --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_RENDER: &str =
    "Examples:\n  blurlab render fig8 --reference 16\n  blurlab render whitted --out whitted.png --samples samples.csv";
/// `blurlab scenes --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_SCENES: &str = "Examples:\n  blurlab scenes --write my-scenes";
/// `blurlab paths --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_PATHS: &str = "Examples:\n  blurlab paths fig7 --steps 4";
/// `blurlab chart --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_CHART: &str = "Examples:\n  blurlab chart --out chart.png --bits 16";
/// `blurlab specs --help`: its examples (the README's, checked by `cli/tests/cli.rs`).
const EXAMPLES_SPECS: &str = "Examples:\n  blurlab specs";

#[derive(Parser)]
#[command(
    name = "blurlab",
    version,
    about = "Renders, models and verifies motion blur (Potmesil & Chakravarty 1983)",
    allow_negative_numbers = true
)]
struct Cli {
    /// Memory budget for one command (e.g. 512MiB, 8GiB; default half the machine's memory):
    /// work predicted to need more is refused up front (exit 2).
    #[arg(long, global = true, value_name = "SIZE", allow_hyphen_values = true)]
    max_memory: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The paper end to end: figures 4, 7 (a–d) and 8 (a–b) with references and error maps, the
    /// validation table and the MTF gallery, into one folder with a Markdown page (README.md).
    #[command(after_help = EXAMPLES_DEMO, allow_negative_numbers = true)]
    Demo {
        /// Output folder.
        #[arg(long, default_value = "demo")]
        out: PathBuf,
        /// A quarter of the resolution and 4 reference samples (the CI check).
        #[arg(long)]
        small: bool,
    },
    /// Validate rasterised PSFs against analytic transfer functions (validation.md and the MTF
    /// gallery), or with --rendered the renders' measured MTF against the analytic H
    /// (rendered-mtf.md and its charts). Exit status 1 if any case fails.
    #[command(after_help = EXAMPLES_VALIDATE, allow_negative_numbers = true)]
    Validate {
        /// Output folder.
        #[arg(long, default_value = "validation")]
        out: PathBuf,
        /// Render the slanted-edge targets (reference and paper's method) and hold their
        /// measured SFR against the analytic prediction (THEORY §10).
        #[arg(long)]
        rendered: bool,
        /// With --rendered: target scenes (files or built-in names; default every built-in
        /// `edge-*` target).
        #[arg(long, requires = "rendered")]
        target: Vec<PathBuf>,
        /// With --rendered: reference time samples per point sample.
        #[arg(long, requires = "rendered", default_value_t = blurlab_cli::rendered::TIME_SAMPLES)]
        time_samples: u32,
    },
    /// Rasterise a PSF and write it as .npy (with a .json sidecar), .png (heat map) or .csv.
    #[command(after_help = EXAMPLES_PSF, allow_negative_numbers = true)]
    Psf {
        /// Component specs (see `blurlab specs`).
        #[arg(required = true)]
        specs: Vec<String>,
        /// Output file; the extension picks the format.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        raster: RasterArgs,
        /// Screen pixels per cell in PNG heat maps (default 8; only with --out FILE.png).
        #[arg(long)]
        zoom: Option<u32>,
    },
    /// Plot analytic (continuous and pixel-grid) and numeric MTFs of a PSF along a direction.
    #[command(after_help = EXAMPLES_MTF, allow_negative_numbers = true)]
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
    /// Blur an image (PNG 8/16-bit or OpenEXR) in linear light with a PSF from specs or a kernel file.
    #[command(after_help = EXAMPLES_BLUR, allow_negative_numbers = true)]
    Blur(BlurArgs),
    /// Measure the slanted-edge SFR (ISO 12233 e-SFR) of a picture: the curve along the edge
    /// normal, MTF50 and MTF10, the edge angle, the noise interval and the estimate's error
    /// terms; with --model, the model's analytic prediction beside it.
    #[command(after_help = EXAMPLES_SFR, allow_negative_numbers = true)]
    Sfr(sfr::SfrArgs),
    /// Hold a kernel (.npy float64/float32, .csv, .exr) against a model's analytic pixel-grid
    /// transfer function: the largest gap between the magnitudes, the bound a kernel of that
    /// model stored that way must meet, and a verdict. Exit status 1 when it is not the model's.
    #[command(after_help = EXAMPLES_CHECK, allow_negative_numbers = true)]
    Check(measure::CheckArgs),
    /// Measure the convolution cost model's constants on this machine and store them.
    #[command(after_help = EXAMPLES_CALIBRATE, allow_negative_numbers = true)]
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
    #[command(after_help = EXAMPLES_RENDER, allow_negative_numbers = true)]
    Render(RenderArgs),
    /// List the built-in scenes; with --write DIR also write them as TOML files.
    #[command(after_help = EXAMPLES_SCENES, allow_negative_numbers = true)]
    Scenes {
        /// Folder to write `<name>.toml` into.
        #[arg(long)]
        write: Option<PathBuf>,
    },
    /// Print every moving object's image path r'(t) and its space-variance figure (pixels).
    #[command(after_help = EXAMPLES_PATHS, allow_negative_numbers = true)]
    Paths {
        /// Scene file or built-in scene name.
        scene: PathBuf,
        /// Time steps over the exposure.
        #[arg(long, default_value_t = 8)]
        steps: usize,
    },
    /// Write the built-in test chart (Siemens star, slanted edge, colour checkerboard).
    #[command(after_help = EXAMPLES_CHART, allow_negative_numbers = true)]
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
        /// Instead, a chart of four tilted dark squares with four blurs (16 slanted edges whose
        /// SFRs are known in closed form, for `sfr` without `--roi`); their MTF50s are printed.
        #[arg(long)]
        squares: bool,
        /// Instead, ISO 12233's sinusoidal Siemens star of this many cycles a turn (for `sfr
        /// --star`, which is given the centre and radius it prints).
        #[arg(long, conflicts_with = "squares")]
        star: Option<usize>,
    },
    /// Print the spec language: component kinds and their keys.
    #[command(after_help = EXAMPLES_SPECS, allow_negative_numbers = true)]
    Specs,
}

/// The last resort for a bug: a panic prints one line naming where it happened (instead of
/// Rust's multi-line message), removes this run's temporary files, and the process exits with
/// status 101. Every input error is an `Error` long before this; the hook is never how bad input
/// is reported.
fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown cause".into());
        let place = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        blurlab::io::remove_temporaries();
        blurlab::errln!("error: internal error (a bug in blurlab; please report it): {message}{place}");
        report_peak();
    }));
}

/// On SIGINT, SIGTERM or SIGHUP, removes the temporary files of unfinished writes and exits with
/// 128 + the signal's number (130, 143, 129), as shells report a run a signal ended; a set whose
/// renames have begun finishes them first (`io::remove_temporaries`). The three signals are
/// blocked in every thread (this runs before any other thread starts, and threads inherit the
/// mask) and waited for on a thread of their own, so the handler knows which signal came and
/// may take locks: it is ordinary code, not an asynchronous signal handler.
/// Held by whichever ends the run first with an `error:` line: the run's own error, or the
/// signal handler's "interrupted". The other then never prints (the process exits holding it), so
/// a signal that arrives as a run fails does not add a second line (5 of 10⁵ fuzz cases had two).
static ENDING: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Prints the run's final `error:` line and keeps [`ENDING`] until the process exits.
fn final_error(message: std::fmt::Arguments) {
    let ending = ENDING.lock().unwrap_or_else(|p| p.into_inner());
    blurlab::errln!("error: {message}");
    std::mem::forget(ending);
}

fn install_signal_handler() {
    use nix::sys::signal::{SigSet, Signal};
    let mut set = SigSet::empty();
    for signal in [Signal::SIGINT, Signal::SIGTERM, Signal::SIGHUP] {
        set.add(signal);
    }
    if set.thread_block().is_err() {
        return;
    }
    std::thread::spawn(move || {
        if let Ok(signal) = set.wait() {
            // A run already ending with its own error finishes that instead (one `error:` line).
            let _ending = ENDING.lock().unwrap_or_else(|p| p.into_inner());
            blurlab::io::remove_temporaries();
            blurlab::errln!("error: interrupted ({signal})");
            std::process::exit(128 + signal as i32);
        }
    });
}

/// With `BLURLAB_PEAK_FILE=PATH`, writes the process's peak resident memory in bytes (`VmHWM`
/// from `/proc/self/status`) to PATH when it ends, then the largest memory its work was predicted
/// to need ([`blurlab::budget::largest_prediction`]), so a harness can hold the budget's
/// predictions against what the process used: the kernel's `ru_maxrss` for a child also counts
/// its parent's memory at the moment it was spawned (Linux keeps the larger of the two across
/// `exec`), so it cannot be measured from outside.
fn report_peak() {
    let Some(path) = std::env::var_os("BLURLAB_PEAK_FILE") else {
        return;
    };
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kib = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok());
    if let Some(kib) = kib {
        let predicted = blurlab::budget::largest_prediction() as u64;
        let _ = std::fs::write(path, format!("{} {predicted}\n", kib * 1024));
    }
}

fn main() -> ExitCode {
    let code = run();
    report_peak();
    code
}

/// The file outputs of `command`, as `(flag, path)`. Folder outputs (`demo`, `validate`,
/// `scenes --write`, `blur --spectra`, a `render --out` without an image extension) are left
/// out: a folder may exist.
fn file_outputs(command: &Command) -> Vec<(&'static str, &std::path::Path)> {
    let mut out: Vec<(&'static str, Option<&std::path::Path>)> = vec![];
    match command {
        Command::Psf { out: o, .. } | Command::Chart { out: o, .. } => out.push(("out", Some(o))),
        Command::Mtf { out: o, csv, .. } => out.extend([("out", Some(o.as_path())), ("csv", csv.as_deref())]),
        Command::Blur(a) => out.push(("out", Some(&a.out))),
        Command::Sfr(a) => out.extend([
            ("csv", a.csv.as_deref()),
            ("esf", a.esf.as_deref()),
            ("out", a.out.as_deref()),
        ]),
        Command::Check(a) => out.push(("map", a.map.as_deref())),
        Command::Calibrate { out: o } => out.push(("out", o.as_deref())),
        Command::Render(a) => {
            let image = a.out.as_deref().filter(|p| {
                p.extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("exr"))
            });
            out.extend([
                ("out", image),
                ("samples", a.samples.as_deref()),
                ("layers", a.layers.as_deref()),
            ]);
        }
        _ => {}
    }
    out.into_iter().filter_map(|(flag, p)| Some((flag, p?))).collect()
}

fn run() -> ExitCode {
    install_panic_hook();
    install_signal_handler();
    blurlab::progress::enable();
    // clap's own errors (and --help) go through here too, so every exit reports its peak.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // `--help` and `--version` print to stdout: a write that fails (a closed pipe is
            // quiet, a full disk is not) ends the run with status 1, as every other output does.
            use std::io::Write;
            let printed = e.print().and_then(|()| std::io::stdout().flush());
            match printed {
                Err(failure) if failure.kind() != std::io::ErrorKind::BrokenPipe => {
                    final_error(format_args!("cannot write stdout: {failure}"));
                    return ExitCode::from(1);
                }
                _ => {}
            }
            return ExitCode::from(e.exit_code().clamp(0, 255) as u8);
        }
    };
    // The one way to reach the panic hook on purpose, so `cli/tests/reliability.rs` can check it.
    if std::env::var_os("BLURLAB_PANIC_FOR_TEST").is_some() {
        panic!("BLURLAB_PANIC_FOR_TEST is set");
    }
    if let Some(text) = &cli.max_memory {
        match blurlab::budget::parse_size(text) {
            Ok(bytes) => blurlab::budget::set_memory_budget(bytes),
            Err(e) => {
                final_error(format_args!("{e}"));
                return ExitCode::from(2);
            }
        }
    }
    if let Err(e) = outputs::check(&file_outputs(&cli.command)) {
        final_error(format_args!("{e}"));
        return ExitCode::from(2);
    }
    let result = match cli.command {
        Command::Demo { out, small } => commands::demo(&out, small),
        Command::Validate {
            out,
            rendered,
            target,
            time_samples,
        } => match rendered {
            false => commands::validate(&out),
            true => commands::validate_rendered(&out, &target, time_samples),
        },
        Command::Psf {
            specs,
            out,
            raster,
            zoom,
        } => commands::psf(&specs, &out, &raster, zoom),
        Command::Mtf {
            specs,
            out,
            svg,
            csv,
            angle,
            points,
            raster,
        } => commands::mtf(&specs, &out, svg, csv.as_deref(), angle, points, &raster),
        Command::Blur(a) => blur::blur(&a),
        Command::Sfr(a) => sfr::sfr(&a),
        Command::Check(a) => measure::check(&a),
        Command::Calibrate { out } => commands::calibrate(out),
        Command::Render(a) => render::render(&a),
        Command::Scenes { write } => render::scenes(write.as_deref()),
        Command::Paths { scene, steps } => render::paths(&scene, steps),
        Command::Chart {
            out,
            size,
            bits,
            squares,
            star,
        } => commands::chart(&out, size, bits, squares, star),
        Command::Specs => {
            blurlab::out!("{}", blurlab::psf::spec::HELP);
            Ok(ExitCode::SUCCESS)
        }
    };
    // A stdout that failed (not a reader that went away) is an I/O failure, exit 1.
    let result = match (result, blurlab::io::stdout_failure()) {
        (Ok(_), Some(e)) => Err(e),
        (r, _) => r,
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            final_error(format_args!("{}", one_line(&e.to_string())));
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}

/// An error message on one line: parsers' messages may span several (TOML's "invalid inline
/// table\nexpected `}`"), and a reader of stderr, or a script, expects one `error:` line.
fn one_line(message: &str) -> String {
    let parts: Vec<&str> = message.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
    parts.join("; ")
}
