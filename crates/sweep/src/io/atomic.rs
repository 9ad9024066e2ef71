//! The one atomic writer: a file is written beside its target as `.<name>.tmp`,
//! synced, and renamed over the target when complete, so that a target path only ever
//! holds a finished file. An unfinished file (an error, a panic) is removed when it is
//! dropped, and by [`super::guard::interrupt`] when the process is interrupted; a
//! killed process leaves at most the hidden temporary file.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary path beside `target`: `dir/.name.tmp` (in the same directory, so that
/// the rename stays on one file system).
pub fn tmp_path(target: &Path) -> PathBuf {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    target.with_file_name(format!(".{name}.tmp"))
}

/// Creates the parent directory of `target` if it has one and it is missing.
pub fn create_parent(target: &Path) -> Result<()> {
    match target.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => super::guard::create_dir(dir),
        None => Ok(()),
    }
}

/// A file being written; it appears at its target only on [`AtomicFile::commit`].
#[derive(Debug)]
pub struct AtomicFile {
    file: File,
    tmp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl AtomicFile {
    /// Starts `target` (creating its parent directory if needed), after checking that
    /// it can be written ([`super::target::check`]).
    pub fn create(target: &Path) -> Result<Self> {
        super::target::check(target)?;
        let tmp = tmp_path(target);
        let file = super::guard::create_file(&tmp, |p| File::create(p))?;
        Ok(AtomicFile {
            file,
            tmp,
            target: target.to_path_buf(),
            committed: false,
        })
    }

    /// The path the file will have.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// The temporary path being written.
    pub fn tmp(&self) -> &Path {
        &self.tmp
    }

    /// Sets the Unix permission bits of the file (e.g. `0o755` for a script).
    #[cfg(unix)]
    pub fn set_mode(&self, mode: u32) -> Result<()> {
        use std::os::unix::fs::PermissionsExt;
        self.file
            .set_permissions(std::fs::Permissions::from_mode(mode))
            .map_err(|e| Error::io(&self.tmp, e))
    }

    /// Syncs the file and renames it to its target.
    pub fn commit(mut self) -> Result<()> {
        self.file.sync_all().map_err(|e| Error::io(&self.tmp, e))?;
        super::guard::finish_file(&self.tmp, || {
            std::fs::rename(&self.tmp, &self.target).map_err(|e| Error::io(&self.target, e))
        })?;
        self.committed = true;
        Ok(())
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.file.write(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.committed {
            super::guard::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `target` atomically.
pub fn write_atomic(target: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(target)?;
    f.write_all(bytes).map_err(|e| Error::io(&f.tmp, e))?;
    f.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_finished_file_is_left() {
        let dir = std::env::temp_dir().join(format!("drillsweep-atomic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let target = dir.join("sub/chart.svg");
        write_atomic(&target, b"<svg/>").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"<svg/>");
        assert!(!tmp_path(&target).exists());
        // Dropped before commit: neither the target nor the temporary file.
        let other = dir.join("sub/other.svg");
        let mut f = AtomicFile::create(&other).unwrap();
        f.write_all(b"half").unwrap();
        assert!(tmp_path(&other).exists());
        drop(f);
        assert!(!tmp_path(&other).exists() && !other.exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_temporary_file_is_hidden_beside_the_target() {
        assert_eq!(
            tmp_path(Path::new("results/a.parquet")),
            PathBuf::from("results/.a.parquet.tmp")
        );
    }
}
