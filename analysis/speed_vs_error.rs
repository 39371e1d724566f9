//! The speed-against-error report as its own program (also part of `blurlab report`): see
//! `blurlab::report::speed_vs_error`. Run with `cargo run --release --bin speed-vs-error [--
//! OUT_DIR [WIDTH HIGH_N]]` (defaults: `reports`, 160 px wide, 1024 reference samples). It uses
//! the shipped planner constants (no calibration file), like every library entry point.

use std::path::PathBuf;

fn main() -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let out = args
        .get(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("reports"));
    let width: u32 = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(blurlab::report::speed_vs_error::WIDTH);
    let high: u32 = args
        .get(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(blurlab::report::speed_vs_error::HIGH);
    match blurlab::report::speed_vs_error::run(&out, width, high, &blurlab::convolve::planner::Costs::default()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            blurlab::errln!("error: {e}");
            std::process::ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
