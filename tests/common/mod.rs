//! What the test files share: the CLI run hermetically.

use std::path::PathBuf;
use std::process::Command;

/// The `blurlab` binary with an environment of its own: no `BLURLAB_CALIBRATION`, and `HOME`
/// and `XDG_CONFIG_HOME` in an empty folder, so no calibration file outside the checkout can
/// change what a test sees.
pub fn blurlab_command() -> Command {
    let home: PathBuf = std::env::temp_dir().join(format!("blurlab-test-home-{}", std::process::id()));
    std::fs::create_dir_all(&home).expect("temporary home");
    let mut c = Command::new(env!("CARGO_BIN_EXE_blurlab"));
    c.env_remove("BLURLAB_CALIBRATION")
        .env("HOME", &home)
        .env("XDG_CONFIG_HOME", &home);
    c
}
