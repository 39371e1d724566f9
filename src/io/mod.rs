//! Files: atomic writes (temp file in the same folder, then rename, so a failure never leaves a
//! partial output), `.npy` (float64, C order, rows are y), CSV, sRGB PNG and OpenEXR pictures.

use crate::error::{Error, Result};
use ndarray::Array2;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

mod console;
mod exr;
mod folder;
mod kernel;
mod picture;
mod png;

pub use self::exr::{multilayer_exr, NamedLayer};
pub use self::png::encode_png;
pub use console::{stdout_failure, write_stderr, write_stdout};
pub use folder::replace_folder;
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
/// a panic can remove them ([`remove_temporaries`]). A temporary is created and registered under
/// the one lock, and a set's renames all happen under it, so an interrupt lands between whole
/// steps: never on a file created but not yet registered, nor half way through a set's renames.
struct Pending {
    files: Vec<PathBuf>,
    /// Staged folders of [`replace_folder`], removed whole.
    folders: Vec<PathBuf>,
    /// Set by [`remove_temporaries`]: the process is ending, and no new temporary may appear.
    closing: bool,
}

static PENDING: Mutex<Pending> = Mutex::new(Pending {
    files: Vec::new(),
    folders: Vec::new(),
    closing: false,
});

fn pending() -> std::sync::MutexGuard<'static, Pending> {
    PENDING.lock().unwrap_or_else(|p| p.into_inner())
}

impl Pending {
    /// Forgets `tmp` once it has been renamed into place or removed.
    fn settle(&mut self, tmp: &Path) {
        self.files.retain(|p| p != tmp);
    }

    /// Removes every registered temporary.
    fn remove_all(&mut self) {
        for tmp in self.files.drain(..) {
            let _ = std::fs::remove_file(tmp);
        }
        for staged in self.folders.drain(..) {
            let _ = std::fs::remove_dir_all(staged);
        }
    }
}

/// Removes every temporary file this process still has open for an unfinished write, and lets
/// no new one be made; for the CLI's signal handler and panic hook, so that an interrupted run
/// leaves nothing behind. It waits for a set whose renames have begun to finish them, so the set
/// is either all old or all new (a `kill -9` cannot be caught: the next write beside the same
/// name removes what it left).
pub fn remove_temporaries() {
    let mut p = pending();
    p.closing = true;
    p.remove_all();
}

/// The error a write meets once the process has begun to end.
fn ending(path: &Path) -> Error {
    io_err(path, "the program is ending (interrupted): nothing more is written")
}

/// Refuses, before it is opened, an input `path` that exists but is not a regular file (after
/// symbolic links): a FIFO would block the read forever, a device never end it, and a folder
/// fails with the operating system's words. `what` is what the field expects ("a readable image
/// file"); a path that does not exist is left to the open, which names it.
pub fn regular_file(field: &str, path: &Path, what: &str) -> Result<()> {
    let Ok(meta) = std::fs::metadata(path) else {
        return Ok(());
    };
    if meta.is_file() {
        return Ok(());
    }
    let kind = special_kind(&meta);
    Err(Error::invalid(
        field,
        path.display(),
        format!("{what} (it is a {kind}, not a regular file)"),
    ))
}

/// What a path that is not a regular file is, in a word.
fn special_kind(meta: &std::fs::Metadata) -> &'static str {
    if meta.is_dir() {
        return "folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "FIFO";
        }
        if t.is_char_device() || t.is_block_device() {
            return "device";
        }
        if t.is_socket() {
            return "socket";
        }
    }
    "special file"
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
    // Another process's set into the same folder is renamed before or after this one, never
    // interleaved with it; then the renames happen under the registry's lock (see `Pending`).
    let _folders = lock_folders(files);
    let mut p = pending();
    let result = result.and_then(|()| match (p.closing, files.first()) {
        (true, Some((path, _))) => Err(ending(path)),
        _ => Ok(()),
    });
    if let Err(e) = result {
        for (tmp, _) in &written {
            let _ = std::fs::remove_file(tmp);
            p.settle(tmp);
        }
        return Err(e);
    }
    // The files this set replaces, kept as hard links beside them until every rename is done.
    let mut kept: Vec<(PathBuf, &Path)> = vec![];
    for (i, (tmp, path)) in written.iter().enumerate() {
        if let Some(old) = keep_old(&mut p, tmp, path) {
            kept.push((old, path));
        }
        let renamed = std::fs::rename(tmp, path);
        p.settle(tmp);
        if let Err(e) = renamed {
            for (rest, _) in &written[i..] {
                let _ = std::fs::remove_file(rest);
                p.settle(rest);
            }
            // Put back what the set had replaced; what it added new is removed.
            for (_, done) in &written[..i] {
                if !kept.iter().any(|(_, p)| p == done) {
                    let _ = std::fs::remove_file(done);
                }
            }
            for (old, path) in &kept {
                let _ = std::fs::rename(old, path);
                p.settle(old);
            }
            return Err(io_err(path, e));
        }
    }
    for (old, _) in &kept {
        let _ = std::fs::remove_file(old);
        p.settle(old);
    }
    Ok(())
}

/// Locks (`flock`, exclusive) each folder the set's files go into, in one order, so that two
/// processes writing sets into one folder rename them one set after the other: without it, two
/// runs of `psf --out p.npy` at once could leave one's `.npy` beside the other's sidecar (1 of 40
/// rounds of six such pairs did). The locks are released when the guards are dropped; a folder
/// that cannot be locked is written unlocked.
fn lock_folders(files: &[(&Path, &[u8])]) -> Vec<nix::fcntl::Flock<std::fs::File>> {
    let mut folders: Vec<PathBuf> = files
        .iter()
        .map(|(path, _)| match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        })
        .collect();
    folders.sort();
    folders.dedup();
    folders.iter().filter_map(|d| lock_folder(d)).collect()
}

/// An exclusive `flock` on the folder `dir`, held until the guard is dropped; `None` where the
/// folder cannot be opened or locked (the write then goes unlocked).
pub(crate) fn lock_folder(dir: &Path) -> Option<nix::fcntl::Flock<std::fs::File>> {
    let f = std::fs::File::open(dir).ok()?;
    nix::fcntl::Flock::lock(f, nix::fcntl::FlockArg::LockExclusive).ok()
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
fn keep_old(pending: &mut Pending, tmp: &Path, path: &Path) -> Option<PathBuf> {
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
    pending.files.push(old.clone());
    Some(old)
}

/// Writes `bytes` to a temporary file beside `path` (`.<name>.tmp<pid>`, synced), after removing
/// any `.<name>.tmp*` an interrupted run left there (a process no longer running: a concurrent
/// run's temporaries are left to it); returns the temporary file's path.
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
            let file_name = entry.file_name().to_string_lossy().to_string();
            if let Some(rest) = file_name.strip_prefix(&stale) {
                // `.<name>.tmp<pid>` or `…<pid>old`: a live process's (another run writing the
                // same output now) is its own, to rename or remove; only a dead one's is stale.
                let pid: String = rest.chars().take_while(char::is_ascii_digit).collect();
                let alive = pid != std::process::id().to_string() && Path::new("/proc").join(&pid).exists();
                if !alive {
                    let _ = std::fs::remove_file(entry.path());
                }
            }
        }
    }
    let tmp = dir.join(format!("{stale}{}", std::process::id()));
    let mut file = {
        // Created and registered in one step (see `Pending`).
        let mut p = pending();
        if p.closing {
            return Err(ending(path));
        }
        let file = std::fs::File::create(&tmp).map_err(|e| io_err(path, e))?;
        p.files.push(tmp.clone());
        file
    };
    let result = file.write_all(bytes).and_then(|()| file.sync_all());
    drop(file);
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        pending().settle(&tmp);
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
        assert!(tmp.is_file() && pending().files.contains(&tmp));
        write_atomic(&dir.join("whole.bin"), b"abc").unwrap();
        // What `remove_temporaries` does, short of ending this process's writes (the other
        // tests run in it).
        pending().remove_all();
        assert!(!tmp.exists(), "the unfinished write's temporary is gone");
        assert!(!pending().files.contains(&tmp));
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name())
            .collect();
        assert_eq!(left, ["whole.bin"], "the finished write is untouched");
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A write sweeps the temporaries a dead process left beside its output, and leaves those of
    /// a live one (another run writing the same output at the same time), which had been removed
    /// under it, failing its rename.
    #[test]
    fn a_concurrent_runs_temporaries_are_left_to_it() {
        let dir = std::env::temp_dir().join(format!("blurlab-io-concurrent-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        // The parent process is alive for as long as this test runs; no pid is 4294967295.
        let live = dir.join(format!(".p.npy.tmp{}", std::os::unix::process::parent_id()));
        let dead = dir.join(".p.npy.tmp4294967295");
        let dead_old = dir.join(".p.npy.tmp4294967295old");
        for f in [&live, &dead, &dead_old] {
            std::fs::write(f, b"x").unwrap();
        }
        write_atomic(&dir.join("p.npy"), b"abc").unwrap();
        assert!(live.exists(), "a live process's temporary was removed");
        assert!(
            !dead.exists() && !dead_old.exists(),
            "a dead process's temporaries were kept"
        );
        assert_eq!(std::fs::read(dir.join("p.npy")).unwrap(), b"abc");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
