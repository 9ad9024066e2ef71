//! What an interrupted process must remove: every temporary file, lock file and
//! directory this process is creating is registered here while it exists, under one
//! lock. [`interrupt`] takes that lock, forbids any new file or directory from then on,
//! and removes what is registered, so that a process that exits right after leaves
//! nothing half-made behind, whatever its other threads were doing (a chunk being
//! stored, the output being finished).
//!
//! The sweep library knows no signals: the binary calls [`interrupt`] from its
//! signal watcher before it exits.

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

#[derive(Debug, Default)]
struct Registry {
    /// Set by [`interrupt`]: nothing new may be created.
    frozen: bool,
    /// Temporary and lock files that exist now.
    files: Vec<PathBuf>,
    /// Directories created by this process (removed by [`interrupt`] if empty).
    dirs: Vec<PathBuf>,
}

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    frozen: false,
    files: Vec::new(),
    dirs: Vec::new(),
});

fn registry() -> std::sync::MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|p| p.into_inner())
}

/// The error of an attempt to create something after [`interrupt`].
fn interrupted(path: &Path) -> Error {
    Error::io(
        path,
        std::io::Error::new(
            std::io::ErrorKind::Interrupted,
            "the process is being interrupted",
        ),
    )
}

/// Creates the file `path` with `create` and registers it, unless the process is being
/// interrupted; the missing parent directories are created (and registered) first.
pub(crate) fn create_file<T>(
    path: &Path,
    create: impl FnOnce(&Path) -> std::io::Result<T>,
) -> Result<T> {
    let mut r = registry();
    if r.frozen {
        return Err(interrupted(path));
    }
    create_dirs(&mut r, path.parent())?;
    let t = create(path).map_err(|e| Error::io(path, e))?;
    r.files.push(path.to_path_buf());
    Ok(t)
}

/// Creates the directory `dir` and its missing ancestors (registered), unless the
/// process is being interrupted.
pub(crate) fn create_dir(dir: &Path) -> Result<()> {
    let mut r = registry();
    if r.frozen {
        return Err(interrupted(dir));
    }
    create_dirs(&mut r, Some(dir))
}

fn create_dirs(r: &mut Registry, dir: Option<&Path>) -> Result<()> {
    let Some(dir) = dir.filter(|d| !d.as_os_str().is_empty()) else {
        return Ok(());
    };
    if dir.is_dir() {
        return Ok(());
    }
    create_dirs(r, dir.parent())?;
    match std::fs::create_dir(dir) {
        Ok(()) => {
            r.dirs.push(dir.to_path_buf());
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && dir.is_dir() => Ok(()),
        Err(e) => Err(Error::io(dir, e)),
    }
}

/// Runs `f` (a rename that finishes a file) and unregisters `path`, unless the process
/// is being interrupted (then `path` is already gone, and `f` does not run).
pub(crate) fn finish_file(path: &Path, f: impl FnOnce() -> Result<()>) -> Result<()> {
    let mut r = registry();
    if r.frozen {
        return Err(interrupted(path));
    }
    f()?;
    if let Some(i) = r.files.iter().position(|p| p == path) {
        r.files.remove(i);
    }
    Ok(())
}

/// Removes the registered file `path` (an unfinished temporary file, a lock file).
pub(crate) fn remove_file(path: &Path) {
    let mut r = registry();
    let _ = std::fs::remove_file(path);
    if let Some(i) = r.files.iter().position(|p| p == path) {
        r.files.remove(i);
    }
}

/// Removes the directories this process created that are empty now (after
/// [`interrupt`] and the removal of what else it left, e.g. checkpoints without a
/// finished chunk).
pub fn tidy() {
    let r = registry();
    for d in r.dirs.iter().rev() {
        let _ = std::fs::remove_dir(d);
    }
}

/// Unregisters `path` without removing it (a file that turned out not to be ours).
pub(crate) fn forget(path: &Path) {
    let mut r = registry();
    if let Some(i) = r.files.iter().position(|p| p == path) {
        r.files.remove(i);
    }
}

/// From now on nothing can be created; removes every registered file, and the
/// directories this process created that are empty then. Returns the files removed.
pub fn interrupt() -> Vec<PathBuf> {
    let mut r = registry();
    r.frozen = true;
    let files = std::mem::take(&mut r.files);
    for f in &files {
        let _ = std::fs::remove_file(f);
    }
    // Deepest first; `remove_dir` leaves a directory that holds anything.
    for d in r.dirs.iter().rev() {
        let _ = std::fs::remove_dir(d);
    }
    files
}
