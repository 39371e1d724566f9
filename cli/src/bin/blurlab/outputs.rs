//! A command's output files as its flags name them, checked before any work: one path named by
//! two flags (the second file would replace the first, after the whole run), or a file output
//! that names an existing folder, is bad input, refused at once with the flag and the path.
//! The write itself checks again (`blurlab::io`), for the names a command derives (a sidecar,
//! `o-reference.png`) and for what changes on disk meanwhile.

use blurlab::error::{Error, Result};
use std::path::{Component, Path, PathBuf};

/// `path` without `.` components, so `./m.png` and `m.png` compare equal.
fn plain(path: &Path) -> PathBuf {
    path.components().filter(|c| *c != Component::CurDir).collect()
}

/// Refuses file outputs (`(flag, path)`, a command's as its flags name them) that name one path
/// twice, or name a folder.
pub fn check(outputs: &[(&'static str, &Path)]) -> Result<()> {
    for (i, &(flag, path)) in outputs.iter().enumerate() {
        if let Some((first, _)) = outputs[..i].iter().find(|(_, p)| plain(p) == plain(path)) {
            return Err(Error::invalid(
                flag,
                path.display(),
                format!("a file other than --{first}'s (each output needs its own file)"),
            ));
        }
        if path.is_dir() {
            return Err(Error::invalid(flag, path.display(), "a file's name, not a folder's"));
        }
    }
    Ok(())
}
