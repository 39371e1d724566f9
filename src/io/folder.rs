//! A folder of outputs replaced as a whole: the new set is written into a hidden sibling folder,
//! and the two folders are exchanged in one step (Linux's `renameat2(RENAME_EXCHANGE)`), so
//! that a reader, or a `kill -9` at any instant, finds the old set or the new one and never a
//! mix. Files the writer does not own are carried over (hard links before the exchange, so both
//! folders hold them throughout; a subfolder is moved after it), and what an interrupted run left
//! is put back or removed by the next. No crate does this exchange; `nix` makes the call.

use super::{ending, io_err, pending};
use crate::error::Result;
use std::path::{Path, PathBuf};

/// Marks a sibling folder as this module's: `.{name}{SWAP}{pid}`.
const SWAP: &str = ".swap-";

/// Linux's `EINVAL`: what `renameat2` answers on a file system that cannot exchange.
const EINVAL: i32 = 22;

/// Replaces the folder `dir` by one holding `files` (name, bytes) and whatever `dir` held that
/// is not among `owned` (the names this writer may put there: those it does not write this time
/// are gone with the old set). Creates `dir` if it is absent.
///
/// A new folder appears whole by one rename. Where the exchange is not available (not Linux, or
/// a file system without it) an existing folder gets the files as a set written into it
/// ([`super::write_set`]): every file whole, but a `kill -9` during the renames can leave a mix
/// of two runs.
pub fn replace_folder(dir: &Path, files: &[(String, Vec<u8>)], owned: &[&str]) -> Result<()> {
    // A link to a folder: the folder it names is replaced, and the link stays a link.
    let resolved;
    let dir = if dir.is_symlink() {
        resolved = std::fs::canonicalize(dir).map_err(|e| io_err(dir, e))?;
        resolved.as_path()
    } else {
        dir
    };
    if dir.exists() && !dir.is_dir() {
        return Err(io_err(dir, "is a file; the output is a folder"));
    }
    let (parent, name) = split(dir)?;
    std::fs::create_dir_all(&parent).map_err(|e| io_err(&parent, e))?;
    // Another process replacing the same folder does it before or after this one: unlocked, a
    // second run found the folder absent, staged, and then could not rename onto the first's
    // (three renders into one new folder at once: 20 of 20 rounds had a run fail with "Directory
    // not empty"), and its carried-over files could be a stale view.
    let _parent_lock = super::lock_folder(&parent);
    sweep(&parent, &name, dir, owned);
    let existed = dir.exists();
    if existed && !cfg!(target_os = "linux") {
        return in_place(dir, files, owned);
    }
    let staged = parent.join(format!(".{name}{SWAP}{}", std::process::id()));
    stage(&staged, dir, files, owned)?;
    let mut p = pending();
    p.folders.retain(|f| f != &staged);
    if p.closing {
        let _ = std::fs::remove_dir_all(&staged);
        return Err(ending(dir));
    }
    // A new folder appears whole by one rename; an old one is exchanged with the staged one.
    let placed = if existed {
        exchange(&staged, dir)
    } else {
        std::fs::rename(&staged, dir)
    };
    match placed {
        // `staged` now holds the old set: carry its subfolders over, then remove it.
        Ok(()) => {
            if existed {
                settle_old(&staged, dir, owned);
            }
            Ok(())
        }
        // A file system without the exchange: the set goes in place instead.
        Err(e) if existed && e.raw_os_error() == Some(EINVAL) => {
            let _ = std::fs::remove_dir_all(&staged);
            drop(p);
            in_place(dir, files, owned)
        }
        Err(e) => {
            let _ = std::fs::remove_dir_all(&staged);
            Err(io_err(dir, e))
        }
    }
}

/// The folder's parent (`.` for a bare name) and its own name.
fn split(dir: &Path) -> Result<(PathBuf, String)> {
    let name = dir
        .file_name()
        .ok_or_else(|| io_err(dir, "not a folder's name"))?
        .to_string_lossy()
        .to_string();
    let parent = match dir.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    Ok((parent, name))
}

/// The set written into `dir` itself, and the owned names it does not write removed.
fn in_place(dir: &Path, files: &[(String, Vec<u8>)], owned: &[&str]) -> Result<()> {
    let set: Vec<(PathBuf, Vec<u8>)> = files.iter().map(|(n, b)| (dir.join(n), b.clone())).collect();
    super::write_set(&set)?;
    for stale in owned.iter().filter(|o| !files.iter().any(|(n, _)| n == *o)) {
        let path = dir.join(stale);
        if path.is_file() {
            std::fs::remove_file(&path).map_err(|e| io_err(&path, e))?;
        }
    }
    Ok(())
}

/// Writes the new set into `staged` (registered, so a signal removes it) and hard-links into it
/// every file of `dir` that is not owned; a subfolder waits for [`settle_old`].
fn stage(staged: &Path, dir: &Path, files: &[(String, Vec<u8>)], owned: &[&str]) -> Result<()> {
    let _ = std::fs::remove_dir_all(staged);
    {
        let mut p = pending();
        if p.closing {
            return Err(ending(dir));
        }
        std::fs::create_dir(staged).map_err(|e| io_err(staged, e))?;
        p.folders.push(staged.to_path_buf());
    }
    let fail = |e: std::io::Error, path: &Path| {
        let _ = std::fs::remove_dir_all(staged);
        pending().folders.retain(|f| f != staged);
        io_err(path, e)
    };
    for (name, bytes) in files {
        let path = staged.join(name);
        let written = std::fs::File::create(&path).and_then(|mut f| {
            std::io::Write::write_all(&mut f, bytes)?;
            f.sync_all()
        });
        written.map_err(|e| fail(e, &dir.join(name)))?;
    }
    if !dir.exists() {
        return Ok(());
    }
    for entry in std::fs::read_dir(dir).map_err(|e| fail(e, dir))?.flatten() {
        let file_name = entry.file_name();
        let name = file_name.to_string_lossy();
        let kept = !is_owned(&name, owned) && !files.iter().any(|(n, _)| *n == name);
        if kept && entry.file_type().is_ok_and(|t| t.is_file()) {
            std::fs::hard_link(entry.path(), staged.join(&file_name)).map_err(|e| fail(e, &entry.path()))?;
        }
    }
    Ok(())
}

/// After the exchange `old` holds the previous set: its subfolders (and anything else not a
/// file) move into `dir`, then its files go (owned ones, or links whose other name is in `dir`)
/// and the folder with them. What cannot be placed is left, for the next run to retry.
fn settle_old(old: &Path, dir: &Path, owned: &[&str]) {
    let Ok(entries) = std::fs::read_dir(old) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let target = dir.join(&name);
        let is_file = entry.file_type().is_ok_and(|t| t.is_file());
        let owned_name = is_owned(&name.to_string_lossy(), owned);
        if is_file && (owned_name || same_file(&entry.path(), &target)) {
            let _ = std::fs::remove_file(entry.path());
        } else if dir.is_dir() && !target.exists() {
            let _ = std::fs::rename(entry.path(), &target);
        }
    }
    let _ = std::fs::remove_dir(old);
}

/// Whether the entry `name` is the writer's: one of `owned`, or a temporary an interrupted write
/// of one left (`.{owned}.tmp…`, [`super::write_set`]'s).
fn is_owned(name: &str, owned: &[&str]) -> bool {
    owned.iter().any(|o| {
        name == *o
            || name
                .strip_prefix('.')
                .is_some_and(|n| n.starts_with(&format!("{o}.tmp")))
    })
}

/// Whether `a` and `b` are one file (two names of one inode).
#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_: &Path, _: &Path) -> bool {
    false
}

/// Puts back or removes what an interrupted run left beside `dir`: a staged folder of a process
/// that is gone. Before its exchange it holds a new set and links (removed); after it, the old
/// set and the subfolders not yet moved (moved now), exactly what [`settle_old`] does.
fn sweep(parent: &Path, name: &str, dir: &Path, owned: &[&str]) {
    let prefix = format!(".{name}{SWAP}");
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.flatten() {
        let file_name = entry.file_name().to_string_lossy().to_string();
        let Some(pid) = file_name.strip_prefix(&prefix).and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        let alive = pid != std::process::id() && Path::new(&format!("/proc/{pid}")).exists();
        if !alive && entry.file_type().is_ok_and(|t| t.is_dir()) {
            settle_old(&entry.path(), dir, owned);
        }
    }
}

/// Exchanges the folders `a` and `b` in one step.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<()> {
    use nix::fcntl::{renameat2, RenameFlags, AT_FDCWD};
    renameat2(AT_FDCWD, a, AT_FDCWD, b, RenameFlags::RENAME_EXCHANGE).map_err(std::io::Error::from)
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<()> {
    Err(std::io::Error::new(
        std::io::ErrorKind::Unsupported,
        "no folder exchange here",
    ))
}
