//! The planner's calibration file, the one file outside the command's arguments the CLI reads:
//! `$BLURLAB_CALIBRATION`, else `$XDG_CONFIG_HOME/blurlab/calibration.toml`, else
//! `~/.config/blurlab/calibration.toml`. A file that exists must be valid (all thirteen constants,
//! no unknown key); without one the shipped constants are used. The library never reads it.

use blurlab::convolve::planner::Costs;
use blurlab::error::Result;
use std::path::PathBuf;

/// Where the calibration file is (or would be written), if any location can be named.
pub fn path() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("BLURLAB_CALIBRATION") {
        return Some(PathBuf::from(p));
    }
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))?;
    Some(base.join("blurlab").join("calibration.toml"))
}

/// The stored constants if there is a file (refusing a malformed one, naming the key), else
/// the shipped defaults.
pub fn costs() -> Result<Costs> {
    match path().filter(|p| p.exists()) {
        // A FIFO or a device there would block the read, or never end it: refused by its kind,
        // before it is opened.
        Some(p) if !p.is_file() => Err(blurlab::Error::invalid(
            "calibration",
            p.display(),
            "a regular file (a folder, FIFO or device is not a calibration; unset BLURLAB_CALIBRATION or point it at a file)",
        )),
        Some(p) => Costs::load(&p),
        None => Ok(Costs::default()),
    }
}

/// Where the planner's time constants came from, in words, for `--explain` and `--compare`.
pub fn source() -> String {
    match path().filter(|p| p.exists()) {
        Some(p) => format!("time constants measured on this machine ({})", p.display()),
        None => {
            "the shipped time constants, measured on another machine (`blurlab calibrate` measures this one's)".into()
        }
    }
}
