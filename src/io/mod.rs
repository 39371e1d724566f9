//! Files: atomic writes (temp file in the same folder, then rename, so a failure never leaves a
//! partial output), `.npy` (float64, C order, rows are y), CSV, sRGB PNG and OpenEXR pictures.

use crate::error::{Error, Result};
use ndarray::Array2;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

mod console;
mod exr;
mod kernel;
mod picture;
mod png;

pub use self::exr::{multilayer_exr, NamedLayer};
pub use self::png::{encode_png, encode_srgb_png};
pub use console::{stdout_failure, write_stderr, write_stdout};
pub use kernel::{read_kernel, recorded_origin, Storage};
pub use picture::{
    linear_picture, linear_to_srgb, picture_bytes, read_picture, read_picture_layer, read_picture_layer_staged,
    srgb_to_linear, Encoding, Picture,
};

/// Largest accepted image side.
pub const MAX_IMAGE_SIDE: u32 = 16384;

pub(crate) fn io_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Temporary files this process has created and not yet renamed or removed, so that a signal or
/// a panic can remove them ([`remove_temporaries`]).
static PENDING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn pending() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

/// Removes every temporary file this process still has open for an unfinished write; for the
/// CLI's signal handler and panic hook, so that an interrupted run leaves nothing behind (a
/// `kill -9` cannot be caught: the next write beside the same name removes what it left).
pub fn remove_temporaries() {
    for tmp in pending().drain(..) {
        let _ = std::fs::remove_file(tmp);
    }
}

/// Forgets `tmp` once it has been renamed into place or removed.
fn settled(tmp: &Path) {
    pending().retain(|p| p != tmp);
}

/// Writes `bytes` to `path` atomically, creating the parent folder if needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_all_or_none(&[(path, bytes)])
}

/// Writes several files as a set: every file goes to a temporary file beside it first, and only
/// when all of them are written are they renamed into place; if any write fails, the temporary
/// files are removed and no file of the set changes. Temporary files an interrupted earlier run
/// left beside these names are removed first.
pub fn write_set(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    let borrowed: Vec<(&Path, &[u8])> = files.iter().map(|(p, b)| (p.as_path(), b.as_slice())).collect();
    write_all_or_none(&borrowed)
}

/// [`write_set`] over borrowed paths and bytes (so a single write copies nothing).
fn write_all_or_none(files: &[(&Path, &[u8])]) -> Result<()> {
    let mut written: Vec<(PathBuf, &Path)> = vec![];
    let result = (|| {
        for &(path, bytes) in files {
            written.push((write_temp(path, bytes)?, path));
        }
        Ok(())
    })();
    if let Err(e) = result {
        for (tmp, _) in &written {
            let _ = std::fs::remove_file(tmp);
            settled(tmp);
        }
        return Err(e);
    }
    for (i, (tmp, path)) in written.iter().enumerate() {
        let renamed = std::fs::rename(tmp, path);
        settled(tmp);
        if let Err(e) = renamed {
            for (rest, _) in &written[i..] {
                let _ = std::fs::remove_file(rest);
                settled(rest);
            }
            return Err(io_err(path, e));
        }
    }
    Ok(())
}

/// Writes `bytes` to a temporary file beside `path` (`.<name>.tmp<pid>`, synced), after removing
/// any `.<name>.tmp*` an interrupted run left there; returns the temporary file's path.
fn write_temp(path: &Path, bytes: &[u8]) -> Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if dir.is_file() {
        return Err(io_err(path, format!("{} is a file, not a folder", dir.display())));
    }
    std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
    let name = path
        .file_name()
        .ok_or_else(|| io_err(path, "not a file name"))?
        .to_string_lossy();
    let stale = format!(".{name}.tmp");
    if let Ok(entries) = std::fs::read_dir(&dir) {
        for entry in entries.flatten() {
            if entry.file_name().to_string_lossy().starts_with(&stale) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
    let tmp = dir.join(format!("{stale}{}", std::process::id()));
    pending().push(tmp.clone());
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        settled(&tmp);
        return Err(io_err(path, e));
    }
    Ok(tmp)
}

/// An array as `.npy` bytes (float64, shape `(rows, cols)`).
pub fn npy_bytes(values: &Array2<f64>) -> Result<Vec<u8>> {
    use ndarray_npy::WriteNpyExt;
    let mut buf = vec![];
    values
        .write_npy(&mut buf)
        .map_err(|e| Error::Unsupported(format!("npy encoding: {e}")))?;
    Ok(buf)
}

/// Most bytes one value takes in [`csv_bytes`]: `-1.2345678901234567e-308` and a separator.
pub const CSV_BYTES_PER_VALUE: usize = 25;

/// An array as CSV: `comments` first, each as a `# ` line (numpy's `loadtxt` skips them;
/// pandas with `comment="#"`), then one row per line at full precision.
pub fn csv_bytes(values: &Array2<f64>, comments: &[String]) -> Vec<u8> {
    // Reserved once (a value takes at most 24 characters and its separator), so the text never
    // doubles while it grows; pages are touched only as they are written.
    let mut s =
        String::with_capacity(values.len() * CSV_BYTES_PER_VALUE + comments.iter().map(|c| c.len() + 3).sum::<usize>());
    for c in comments {
        s.push_str("# ");
        s.push_str(c);
        s.push('\n');
    }
    for row in values.outer_iter() {
        let line: Vec<String> = row.iter().map(|x| format!("{x:e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporaries_of_unfinished_writes_are_removed_and_finished_ones_forgotten() {
        let dir = std::env::temp_dir().join(format!("blurlab-io-pending-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let tmp = write_temp(&dir.join("half.bin"), b"abc").unwrap();
        assert!(tmp.is_file() && pending().contains(&tmp));
        write_atomic(&dir.join("whole.bin"), b"abc").unwrap();
        remove_temporaries();
        assert!(!tmp.exists(), "the unfinished write's temporary is gone");
        assert!(!pending().contains(&tmp));
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left, ["whole.bin"], "the finished write is untouched");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
