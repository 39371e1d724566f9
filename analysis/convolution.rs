//! The convolution report as its own program (also part of `blurlab report`): see
//! `blurlab::report::convolution`. Run: `cargo run --release --bin convolution [-- report
//! [OUT_DIR]]` (about 9 minutes on 2 cores), or `peers-data DIR` and `peers-time …` for
//! `analysis/peers`.

use std::path::{Path, PathBuf};

fn main() -> std::process::ExitCode {
    blurlab::convolve::planner::keep_freed_memory();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        None | Some("report") => blurlab::report::convolution::report(
            &args
                .get(1)
                .map(PathBuf::from)
                .unwrap_or_else(|| PathBuf::from("reports")),
        ),
        Some("peers-data") => match args.get(1) {
            Some(d) => blurlab::report::peers_data::peers_data(Path::new(d)),
            None => Err(blurlab::Error::invalid("DIR", "missing", "a folder for the peer data")),
        },
        // One timing for analysis/peers, which interleaves these with its peers' timings.
        Some("peers-time") => blurlab::report::peers_data::peers_time(&args[1..], 5).map(|s| println!("{s:e}")),
        Some(other) => Err(blurlab::Error::invalid(
            "command",
            other,
            "`report [OUT]`, `peers-data DIR` or `peers-time (case NAME ENGINE 1|all | transform ROWS COLUMNS f64|f32)`",
        )),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            blurlab::errln!("error: {e}");
            std::process::ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
