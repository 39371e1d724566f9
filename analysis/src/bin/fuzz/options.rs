//! What a fuzzing run is asked for (its options, the budgets its cases run under) and what it
//! records of each case, for the report.

use crate::cases::Family;
use crate::check;
use clap::Parser;
use std::path::PathBuf;

/// The fuzzing harness's options.
#[derive(Parser, Debug)]
#[command(
    about = "Run generated cases through blurlab and report panics, aborts, hangs, memory and non-finite outputs"
)]
pub struct Options {
    /// How many cases.
    #[arg(long, default_value_t = 100_000)]
    pub cases: u64,
    /// The run's seed (each case's generator derives from it and the case's index).
    #[arg(long, default_value_t = 0xB1_0E1A)]
    pub seed: u64,
    /// Cases run at once (each child runs on one thread).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// A case still running after this many seconds is killed and counted as a hang.
    #[arg(long, default_value_t = 60)]
    pub timeout: u64,
    /// The blurlab binary (default: `blurlab` beside this program).
    #[arg(long)]
    pub binary: Option<PathBuf>,
    /// Report file.
    #[arg(long, default_value = "reports/fuzz.md")]
    pub out: PathBuf,
    /// Findings listed in the report.
    #[arg(long, default_value_t = 40)]
    pub show: usize,
    /// Only write case I's files into `--into` and print its command line.
    #[arg(long)]
    pub replay: Option<u64>,
    /// Folder for `--replay` (default: a new folder under the system's temporary folder).
    #[arg(long)]
    pub into: Option<PathBuf>,
}

/// Memory budgets the cases run under (`--max-memory`), so the budget's predictions are held
/// against measured peaks at several sizes.
pub const BUDGETS: [(&str, u64); 4] = [
    ("32MiB", 32 << 20),
    ("128MiB", 128 << 20),
    ("512MiB", 512 << 20),
    ("2GiB", 2 << 30),
];

/// One case's record: what the report needs.
pub struct Record {
    pub index: u64,
    pub family: Family,
    pub budget: u64,
    pub args: Vec<String>,
    pub outcome: check::Outcome,
}
