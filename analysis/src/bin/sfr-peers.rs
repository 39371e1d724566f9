//! The SFR peers report (`blurlab_lab::sfr_peers`): blurlab against sfrmat5 and MTF Mapper on
//! the same synthetic edges, into OUT/sfr-peers.md.

use blurlab_lab::sfr_peers::{measure_all, page, Peers};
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
    #[arg(long, default_value_t = 6)]
    seeds: u64,
}

fn main() -> std::process::ExitCode {
    let args = Args::parse();
    let run = || -> blurlab::Result<()> {
        let peers = Peers::from_env();
        let scratch = std::env::temp_dir().join(format!("blurlab-sfr-peers-{}", std::process::id()));
        std::fs::create_dir_all(&scratch).map_err(|e| blurlab::Error::Io {
            path: scratch.clone(),
            message: e.to_string(),
        })?;
        let rows = measure_all(&peers, args.seeds, &scratch);
        let _ = std::fs::remove_dir_all(&scratch);
        let command = format!(
            "cargo run --release -p blurlab-lab --bin sfr-peers -- {} --seeds {}",
            args.out.display(),
            args.seeds
        );
        let text = page(&rows?, &peers, args.seeds, &command);
        let path = args.out.join("sfr-peers.md");
        blurlab::io::write_atomic(&path, text.as_bytes())?;
        eprintln!("wrote {}", path.display());
        Ok(())
    };
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::ExitCode::from(if e.is_input_error() { 2 } else { 1 })
        }
    }
}
