//! The convolution report as its own program (also part of the `report` program): see
//! `blurlab_lab::convolution`; and the data and single timings `analysis/peers` compares with
//! SciPy, OpenCV and FFTW.

use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// The convolution engines' report, and the data `analysis/peers` compares with other libraries.
#[derive(Parser)]
#[command(name = "convolution")]
struct Args {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Write OUT/convolution.md and its charts (the default, into `reports`).
    Report {
        /// Output folder.
        #[arg(default_value = "reports")]
        out: PathBuf,
    },
    /// Write each peers case's image, kernel, outputs and timings into DIR.
    PeersData {
        /// Output folder.
        dir: PathBuf,
    },
    /// Write OUT/roofline.md: the machine's measured peaks beside each spatial engine's rate.
    Roofline {
        /// Output folder.
        #[arg(default_value = "reports")]
        out: PathBuf,
    },
    /// One median timing, in seconds, for `analysis/peers` to interleave with its peers':
    /// `case NAME ENGINE 1|all` or `transform ROWS COLUMNS f64|f32`.
    PeersTime {
        /// The case's words.
        #[arg(num_args = 1.., allow_hyphen_values = true)]
        words: Vec<String>,
    },
}

fn main() -> std::process::ExitCode {
    blurlab::convolve::planner::keep_freed_memory();
    let result = match Args::parse().command {
        None => blurlab_lab::convolution::report(&PathBuf::from("reports")),
        Some(Command::Report { out }) => blurlab_lab::convolution::report(&out),
        Some(Command::Roofline { out }) => blurlab_lab::roofline::report(&out),
        Some(Command::PeersData { dir }) => blurlab_lab::peers_data::peers_data(&dir),
        Some(Command::PeersTime { words }) => blurlab_lab::peers_data::peers_time(&words, 5).map(|s| println!("{s:e}")),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            blurlab::errln!("error: {e}");
            std::process::ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
