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
/// files are removed and no file of the set changes. A set naming one path twice, or a path
/// that is a folder, is refused before anything is written; a rename that still fails puts back
/// the files the set had already replaced (each kept as a hard link until the set is in place),
/// so the old set stays whole. Temporary files an interrupted earlier run left beside these
/// names are removed first.
pub fn write_set(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    let borrowed: Vec<(&Path, &[u8])> = files.iter().map(|(p, b)| (p.as_path(), b.as_slice())).collect();
    write_all_or_none(&borrowed)
}

/// [`write_set`] over borrowed paths and bytes (so a single write copies nothing).
fn write_all_or_none(files: &[(&Path, &[u8])]) -> Result<()> {
    check_destinations(files)?;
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
    // The files this set replaces, kept as hard links beside them until every rename is done.
    let mut kept: Vec<(PathBuf, &Path)> = vec![];
    for (i, (tmp, path)) in written.iter().enumerate() {
        if let Some(old) = keep_old(tmp, path) {
            kept.push((old, path));
        }
        let renamed = std::fs::rename(tmp, path);
        settled(tmp);
        if let Err(e) = renamed {
            for (rest, _) in &written[i..] {
                let _ = std::fs::remove_file(rest);
                settled(rest);
            }
            // Put back what the set had replaced; what it added new is removed.
            for (_, done) in &written[..i] {
                if !kept.iter().any(|(_, p)| p == done) {
                    let _ = std::fs::remove_file(done);
                }
            }
            for (old, path) in &kept {
                let _ = std::fs::rename(old, path);
                settled(old);
            }
            return Err(io_err(path, e));
        }
    }
    for (old, _) in &kept {
        let _ = std::fs::remove_file(old);
        settled(old);
    }
    Ok(())
}

/// Refuses a set that names one path twice (the second file would replace the first) or a path
/// that is a folder, before anything is written.
fn check_destinations(files: &[(&Path, &[u8])]) -> Result<()> {
    for (i, (path, _)) in files.iter().enumerate() {
        if files[..i].iter().any(|(p, _)| p == path) {
            return Err(io_err(
                path,
                "named twice among one command's outputs (give each output its own file)",
            ));
        }
        if path.is_dir() {
            return Err(io_err(path, "is a folder; the output needs a file's name"));
        }
    }
    Ok(())
}

/// A hard link to the file at `path` beside the set's temporary `tmp` (`…old`), if there is a
/// file there to keep; registered as a temporary, so that an interrupted run removes it.
fn keep_old(tmp: &Path, path: &Path) -> Option<PathBuf> {
    if !path.is_file() {
        return None;
    }
    let old = tmp.with_extension(format!(
        "{}old",
        tmp.extension()
            .map(|e| e.to_string_lossy().to_string())
            .unwrap_or_default()
    ));
    let _ = std::fs::remove_file(&old);
    std::fs::hard_link(path, &old).ok()?;
    pending().push(old.clone());
    Some(old)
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
