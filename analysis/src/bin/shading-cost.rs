//! The shading-cost report as its own program: see `blurlab_lab::shading_cost`.

use blurlab_lab::shading_cost::{run, FULL, SWEEP};
use clap::Parser;
use std::path::PathBuf;

/// Speed against error where shading is expensive: the heavy scenes at 640 × 480 and a sweep of
/// their lights, triangles and depth, into OUT/shading-cost.md.
#[derive(Parser)]
#[command(name = "shading-cost")]
struct Args {
    /// Output folder.
    #[arg(default_value = "reports")]
    out: PathBuf,
    /// Width of the heavy scenes' full-size comparison.
    #[arg(long, default_value_t = FULL.width)]
    width: u32,
    /// Width of the sweep.
    #[arg(long, default_value_t = SWEEP.width)]
    sweep_width: u32,
    /// Repeats of each timed method (at least 2, for the intervals).
    #[arg(long, default_value_t = FULL.repeats)]
    repeats: usize,
}

fn main() -> std::process::ExitCode {
    let a = Args::parse();
    if a.repeats < 2 {
        blurlab::errln!(
            "error: invalid `--repeats` = {}: expected at least 2 (an interval needs two runs)",
            a.repeats
        );
        return std::process::ExitCode::from(2);
    }
    let full = blurlab_lab::shading_cost::Plan {
        width: a.width,
        repeats: a.repeats,
        ..FULL
    };
    let sweep = blurlab_lab::shading_cost::Plan {
        width: a.sweep_width,
        repeats: a.repeats,
        ..SWEEP
    };
    match run(&a.out, full, sweep) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            blurlab::errln!("error: {e}");
            std::process::ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
