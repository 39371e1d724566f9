//! Regenerates `reports/` from the committed code: the validation table and the MTF gallery.
//! Run with `cargo run --release --bin report [-- OUT_DIR]`.

use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let out = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("reports"));
    let run = || -> blurlab::Result<bool> {
        let results = blurlab::validate::run_all()?;
        blurlab::validate::write_reports(&out, &results)?;
        Ok(results.iter().all(|r| r.passed()))
    };
    match run() {
        Ok(true) => {
            println!("reports written to {}", out.display());
            ExitCode::SUCCESS
        }
        Ok(false) => {
            eprintln!(
                "some validation cases failed: see {}",
                out.join("validation.md").display()
            );
            ExitCode::from(1)
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
