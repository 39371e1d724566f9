//! Regenerates `reports/` (or any folder) from this build, with its index: see
//! `blurlab_lab::report`. The planner's constants come from the calibration file the command line
//! reads (`blurlab calibrate`), else the shipped ones.

use clap::Parser;
use std::path::PathBuf;
use std::process::ExitCode;

/// Regenerate every report under OUT from this build, with an index README.md: validation and
/// MTF gallery, the rendered MTF, the paper's figures, speed against error, convolution, the
/// SciPy/OpenCV comparison (needs python3 and PyPI; kept if it cannot run) and the fuzzing report
/// (needs cargo). About 15 minutes on 2 cores.
#[derive(Parser)]
#[command(
    name = "report",
    after_help = "Examples:\n  cargo run --release -p blurlab-lab --bin report -- --only figures,speed-vs-error"
)]
struct Args {
    /// Output folder.
    #[arg(long, default_value = "reports")]
    out: PathBuf,
    /// Only these parts (comma-separated: validation, rendered-mtf, figures, speed-vs-error,
    /// convolution, peers, fuzz).
    #[arg(long, value_delimiter = ',')]
    only: Vec<String>,
}

fn main() -> ExitCode {
    blurlab::progress::enable();
    let args = Args::parse();
    let result =
        blurlab_cli::calibration::costs().and_then(|costs| blurlab_lab::report::run(&args.out, &args.only, &costs));
    match result {
        Ok(true) => ExitCode::SUCCESS,
        Ok(false) => ExitCode::from(1),
        Err(e) => {
            blurlab::errln!("error: {e}");
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
