//! The speed-against-error report as its own program (also part of the `report` program): see
//! `blurlab_lab::speed_vs_error`. It uses the shipped planner constants (no calibration file),
//! like every library entry point.

use blurlab_lab::speed_measure::Size;
use blurlab_lab::speed_vs_error::{run, SIZES};
use clap::Parser;
use std::path::PathBuf;

/// Speed against error: the paper's method, the hybrid, accumulation, a velocity-buffer blur and
/// distribution ray tracing on the built-in scenes, into OUT/speed-vs-error.md and its charts.
#[derive(Parser)]
#[command(name = "speed-vs-error")]
struct Args {
    /// Output folder.
    #[arg(default_value = "reports")]
    out: PathBuf,
    /// One size only: this width (default: both of the report's sizes), with DRT to N = 256 up
    /// to 320 px wide and to 64 past it.
    width: Option<u32>,
    /// With a width: the high-sample reference's time samples.
    #[arg(default_value_t = 1024)]
    high: u32,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    let sizes: Vec<Size> = match args.width {
        None => SIZES.to_vec(),
        Some(width) => vec![Size {
            width,
            high: args.high,
            most: if width <= 320 { 256 } else { 64 },
        }],
    };
    match run(&args.out, &sizes, &blurlab::convolve::planner::Costs::default()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            blurlab::errln!("error: {e}");
            std::process::ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
