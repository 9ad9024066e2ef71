//! The advisory lock of an output: `.<name>.lock` beside it, locked with the operating
//! system's file lock (`flock` on Unix, `LockFileEx` on Windows) for as long as a
//! command writes the output (and its checkpoints). A second command on the same output
//! fails at once, saying which process holds it (pid, host, since when).
//!
//! Stale locks cannot happen: the operating system releases the lock when its process
//! ends, however it ends (a `SIGKILL`, a node reboot). A lock file left by a killed
//! run is only a file: the next run takes it over. The file's text (pid, host, start
//! time) is for the message only. On a file system without locks (some network file
//! systems) no lock is taken, and [`OutputLock::is_held`] says so.

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

/// The lock file of an output: `.<name>.lock` beside it.
pub fn lock_path(output: &Path) -> PathBuf {
    let name = output
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "output".into());
    output.with_file_name(format!(".{name}.lock"))
}

/// The lock of an output, held until dropped (which deletes the lock file).
#[derive(Debug)]
pub struct OutputLock {
    path: PathBuf,
    file: Option<File>,
}

/// How many times a lock file deleted by its holder between our open and our lock is
/// opened again before giving up (one retry is almost always enough).
const ATTEMPTS: usize = 16;

impl OutputLock {
    /// Locks `output` (creating its parent directory if needed). Fails with
    /// [`Error::Locked`] when another process holds the lock.
    pub fn acquire(output: &Path) -> Result<OutputLock> {
        let path = lock_path(output);
        for _ in 0..ATTEMPTS {
            // Registered, so that an interrupt removes it with the temporary files.
            let mut file = super::guard::create_file(&path, |p| {
                OpenOptions::new()
                    .read(true)
                    .write(true)
                    .create(true)
                    .truncate(false)
                    .open(p)
            })?;
            match file.try_lock() {
                Ok(()) => {}
                Err(TryLockError::WouldBlock) => {
                    // Another process's lock file: not ours to remove.
                    super::guard::forget(&path);
                    let mut holder = String::new();
                    let _ = file.read_to_string(&mut holder);
                    return Err(Error::Locked {
                        output: output.to_path_buf(),
                        lock: path,
                        holder: describe(holder.trim()),
                    });
                }
                // No locks on this file system: go on without one.
                Err(TryLockError::Error(e)) if e.kind() == std::io::ErrorKind::Unsupported => {
                    super::guard::forget(&path);
                    return Ok(OutputLock { path, file: None });
                }
                Err(TryLockError::Error(e)) => {
                    super::guard::forget(&path);
                    return Err(Error::io(&path, e));
                }
            }
            // The holder deletes the file before it unlocks: if ours was deleted (or
            // replaced) in between, the lock we hold guards nothing. Open it again.
            if !same_file(&file, &path) {
                super::guard::forget(&path);
                continue;
            }
            file.set_len(0).map_err(|e| Error::io(&path, e))?;
            file.rewind().map_err(|e| Error::io(&path, e))?;
            file.write_all(holder_text().as_bytes())
                .and_then(|_| file.flush())
                .map_err(|e| Error::io(&path, e))?;
            return Ok(OutputLock {
                path,
                file: Some(file),
            });
        }
        Err(Error::io(
            &path,
            std::io::Error::other("the lock file keeps being replaced by another process"),
        ))
    }

    /// Whether an operating-system lock is held (false on a file system without locks).
    pub fn is_held(&self) -> bool {
        self.file.is_some()
    }

    /// The lock file.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Deleted while still locked, so that no one can lock the old file after us.
        if self.file.is_some() {
            super::guard::remove_file(&self.path);
        }
        self.file = None;
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}

/// This machine's name, if it can be found without a system call binding.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .ok()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok())
        .or_else(|| std::env::var("COMPUTERNAME").ok())
        .unwrap_or_else(|| "unknown host".into())
}

/// The text of a lock file: `pid=1234 host=node7 since=2026-12-15T08:00:00Z`.
fn holder_text() -> String {
    let since = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    format!(
        "pid={} host={} since={}\n",
        std::process::id(),
        host_name(),
        utc(since)
    )
}

/// The holder as a phrase: `process 1234 on node7 since 2026-12-15T08:00:00Z`.
fn describe(text: &str) -> String {
    let field = |k: &str| {
        text.split_whitespace()
            .find_map(|w| w.strip_prefix(k)?.strip_prefix('='))
            .map(str::to_string)
    };
    match (field("pid"), field("host"), field("since")) {
        (Some(pid), Some(host), Some(since)) => {
            format!("process {pid} on {host} since {since}")
        }
        _ => "another process (it has not written its name yet)".into(),
    }
}

/// Seconds since 1970 as `YYYY-MM-DDTHH:MM:SSZ` (UTC).
pub fn utc(secs: u64) -> String {
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date of a day count (Howard Hinnant's algorithm), days from 1970-01-01.
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates_are_civil() {
        assert_eq!(utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc(1_781_510_400 + 3_661), "2026-06-15T09:01:01Z");
    }

    #[test]
    fn a_second_lock_fails_naming_the_holder_and_the_file_goes_with_the_lock() {
        let dir = std::env::temp_dir().join(format!("drillsweep-lock-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let out = dir.join("sub/map.parquet");
        let lock = OutputLock::acquire(&out).unwrap();
        assert!(lock.is_held());
        assert_eq!(lock.path(), dir.join("sub/.map.parquet.lock"));
        // Another open file description conflicts, even in the same process.
        let e = OutputLock::acquire(&out).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("process {} on ", std::process::id())) && msg.contains("since"),
            "{msg}"
        );
        assert!(e.is_bad_input());
        drop(lock);
        assert!(!lock_path(&out).exists());
        // A lock file left by a killed run is not a lock.
        std::fs::write(lock_path(&out), "pid=1 host=elsewhere since=x\n").unwrap();
        let again = OutputLock::acquire(&out).unwrap();
        let text = std::fs::read_to_string(again.path()).unwrap();
        assert!(
            text.starts_with(&format!("pid={} ", std::process::id())),
            "{text}"
        );
        drop(again);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
