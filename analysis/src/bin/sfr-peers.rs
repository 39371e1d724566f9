//! The SFR peers report (`blurlab_lab::sfr_peers`, also part of the `report` program): blurlab
//! against sfrmat5 and MTF Mapper on the same synthetic edges, into OUT/sfr-peers.md.

use blurlab_lab::sfr_peers::SEEDS;
use blurlab_lab::sfr_real::regenerate;
use clap::Parser;
use std::path::PathBuf;

/// blurlab's slanted-edge SFR against sfrmat5 (`$SFRMAT5_DIR`, under octave) and MTF Mapper
/// (`$MTF_MAPPER`) on the same pictures, into OUT/sfr-peers.md; absent peers are named absent.
#[derive(Parser)]
#[command(name = "sfr-peers")]
struct Args {
    /// Output folder.
    #[arg(default_value = "reports")]
    out: PathBuf,
    /// Noise seeds per case.
    #[arg(long, default_value_t = SEEDS)]
    seeds: u64,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    match regenerate(&args.out, args.seeds) {
        Ok(what) => {
            eprintln!("sfr-peers: {what}");
            std::process::ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
