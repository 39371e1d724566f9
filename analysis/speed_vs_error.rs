//! The speed-against-error report as its own program (also part of `blurlab report`): see
//! `blurlab::report::speed_vs_error`. Run with `cargo run --release --bin speed-vs-error [--
//! OUT_DIR [WIDTH HIGH_N]]` (defaults: `reports`, both of the report's sizes; with a width, that
//! size alone, with DRT to N = 256 up to 320 px wide and to 64 past it). It uses the shipped
//! planner constants (no calibration file), like every library entry point.

use blurlab::report::speed_measure::Size;
use blurlab::report::speed_vs_error::{run, SIZES};
use std::path::PathBuf;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let out = args
        .get(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("reports"));
    let sizes: Vec<Size> = match args.get(2).and_then(|s| s.parse::<u32>().ok()) {
        None => SIZES.to_vec(),
        Some(width) => vec![Size {
            width,
            high: args.get(3).and_then(|s| s.parse().ok()).unwrap_or(1024),
            most: if width <= 320 { 256 } else { 64 },
        }],
    };
    match run(&out, &sizes, &blurlab::convolve::planner::Costs::default()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            blurlab::errln!("error: {e}");
            std::process::ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
