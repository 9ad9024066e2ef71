//! Ctrl-C (SIGINT) and SIGTERM (what `scancel`, a SLURM time limit and GNU `timeout`
//! send) while a command writes its output: the progress line is cleared, every
//! temporary and lock file removed (also those other threads are writing: the sweep
//! library's [`guard::interrupt`] forbids new files first), finished checkpoint chunks
//! kept, and stderr says how to resume; the exit code is 128 + the signal (130 for
//! Ctrl-C, 143 for SIGTERM).
//!
//! std has no signal API: a small `signal()` binding installs a handler that only
//! stores the first signal and writes a byte to a pipe (all a handler may safely do);
//! a watcher thread, woken by the pipe at once, does the rest. Further signals (GNU
//! `timeout` signals the process and then its group, so two arrive within
//! microseconds) change nothing: the cleanup that the first one started always runs
//! to its end before the process exits.

use drillsweep_sweep::io::guard;
use drillsweep_sweep::io::{lock_path, parts_dir, tmp_path, Checkpoints};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::{Mutex, Once};

/// The first signal received (0: none yet).
static SIGNAL: AtomicI32 = AtomicI32::new(0);

/// What is being written, for the cleanup and the message.
static WRITING: Mutex<Option<Writing>> = Mutex::new(None);

/// The output a command is writing.
#[derive(Debug, Clone)]
pub struct Writing {
    /// The output file.
    pub output: PathBuf,
    /// For a sweep with checkpoints: the command line that resumes it.
    pub resume: Option<String>,
    /// Whether the output is this process's: locked, and checked to replace nothing
    /// of another kind or study. Before that, a signal removes nothing but what this
    /// process registered itself (see [`guard`]), for another run may own the rest.
    pub claimed: bool,
}

/// Installs the handlers and the watcher (once): called first thing in `main`, so that
/// no file is made before a signal would clean it up.
pub fn install() {
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let Some(wake) = imp::install() else {
            return;
        };
        // If the thread cannot start, the signals keep their default action.
        let started = std::thread::Builder::new()
            .name("drillsweep-signals".into())
            .spawn(move || {
                imp::wait(wake);
                finish(SIGNAL.load(Ordering::SeqCst))
            });
        if started.is_err() {
            imp::restore();
        }
    });
}

/// Records what is being written, for the cleanup.
pub fn guard(writing: Writing) {
    *WRITING.lock().unwrap_or_else(|p| p.into_inner()) = Some(writing);
}

/// Cleans up, says what is left and how to resume, and exits with 128 + `sig`.
fn finish(sig: i32) -> ! {
    // First: no thread may create a file any more, and none that is being made stays.
    guard::interrupt();
    let writing = WRITING.lock().unwrap_or_else(|p| p.into_inner()).clone();
    // Holding stderr stops the progress bar from drawing again before the exit.
    let err = std::io::stderr();
    let mut err = err.lock();
    if err.is_terminal() {
        let _ = err.write_all(b"\r\x1b[2K");
    }
    let name = if sig == imp::SIGTERM {
        "SIGTERM"
    } else {
        "Ctrl-C"
    };
    let msg = match writing {
        Some(w) => clean(&w),
        None => String::new(),
    };
    guard::tidy();
    let _ = writeln!(err, "drillsweep: interrupted ({name}){msg}");
    let _ = err.flush();
    std::process::exit(128 + sig)
}

/// Removes what an interrupted write leaves that is of no use; says what is kept.
fn clean(w: &Writing) -> String {
    if !w.claimed {
        return match &w.resume {
            Some(cmd) => format!(": nothing was written; run again with:\n  {cmd}"),
            None => format!(": {} was not written", w.output.display()),
        };
    }
    // The guard removed every file this process was making; these are belt and braces
    // for the files of the output.
    let _ = std::fs::remove_file(tmp_path(&w.output));
    let parts = parts_dir(&w.output);
    let chunks = Checkpoints::count(&parts);
    if chunks == 0 {
        let _ = std::fs::remove_dir_all(&parts);
    }
    // Our lock dies with us; its file need not stay.
    let _ = std::fs::remove_file(lock_path(&w.output));
    match (&w.resume, chunks) {
        (Some(cmd), n) if n > 0 => format!(
            ": {n} finished chunk(s) kept in {}; resume with:\n  {cmd}",
            parts.display()
        ),
        (Some(cmd), _) => format!(": no chunk was finished; run again with:\n  {cmd}"),
        (None, _) => format!(": {} was not written", w.output.display()),
    }
}

/// The command line that resumes `drillsweep run`: its spec, output, shard and the
/// rig and `--set` flags (`overrides`) as given.
pub fn resume_command(
    spec: Option<&Path>,
    output: Option<&Path>,
    shard: Option<&str>,
    overrides: &[String],
) -> String {
    let quote = |s: String| {
        if s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,".contains(c))
        {
            s
        } else {
            format!("'{}'", s.replace('\'', r"'\''"))
        }
    };
    let mut cmd = String::from("drillsweep run");
    if let Some(s) = spec {
        cmd.push(' ');
        cmd.push_str(&quote(s.display().to_string()));
    }
    if let Some(o) = output {
        cmd.push_str(" -o ");
        cmd.push_str(&quote(o.display().to_string()));
    }
    if let Some(s) = shard {
        cmd.push_str(" --shard ");
        cmd.push_str(&quote(s.to_string()));
    }
    for f in overrides {
        cmd.push(' ');
        cmd.push_str(&quote(f.clone()));
    }
    cmd.push_str(" --resume");
    cmd
}

#[cfg(unix)]
mod imp {
    use super::SIGNAL;
    use std::sync::atomic::{AtomicI32, Ordering};

    pub const SIGINT: i32 = 2;
    pub const SIGTERM: i32 = 15;
    /// `SIG_DFL`: the default action.
    const SIG_DFL: usize = 0;

    extern "C" {
        fn signal(signum: i32, handler: usize) -> usize;
        fn pipe(fds: *mut i32) -> i32;
        fn read(fd: i32, buf: *mut u8, count: usize) -> isize;
        fn write(fd: i32, buf: *const u8, count: usize) -> isize;
    }

    /// The pipe's write end, for the handler (-1: none).
    static WAKE: AtomicI32 = AtomicI32::new(-1);

    extern "C" fn on_signal(sig: i32) {
        // Only the first signal counts; the watcher does the rest.
        let _ = SIGNAL.compare_exchange(0, sig, Ordering::SeqCst, Ordering::SeqCst);
        let fd = WAKE.load(Ordering::SeqCst);
        if fd >= 0 {
            let b = 1u8;
            // SAFETY: write is async-signal-safe; a full pipe is fine (one byte wakes).
            unsafe {
                write(fd, &b, 1);
            }
        }
    }

    /// Installs the handlers; returns the pipe's read end to wait on.
    pub fn install() -> Option<i32> {
        let mut fds = [-1i32; 2];
        // SAFETY: `fds` has room for the two descriptors.
        if unsafe { pipe(fds.as_mut_ptr()) } != 0 {
            return None;
        }
        WAKE.store(fds[1], Ordering::SeqCst);
        for sig in [SIGINT, SIGTERM] {
            // SAFETY: the handler only touches atomics and calls write.
            unsafe {
                signal(sig, on_signal as extern "C" fn(i32) as usize);
            }
        }
        Some(fds[0])
    }

    /// The default actions again (when the watcher cannot run).
    pub fn restore() {
        for sig in [SIGINT, SIGTERM] {
            // SAFETY: restoring the default action.
            unsafe {
                signal(sig, SIG_DFL);
            }
        }
    }

    /// Blocks until a signal has arrived.
    pub fn wait(fd: i32) {
        let mut b = 0u8;
        while SIGNAL.load(Ordering::SeqCst) == 0 {
            // SAFETY: one byte into `b`.
            let n = unsafe { read(fd, &mut b, 1) };
            if n < 1 {
                // An error (EINTR) or a closed pipe: poll instead.
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        }
    }
}

#[cfg(not(unix))]
mod imp {
    pub const SIGTERM: i32 = 15;
    pub fn install() -> Option<i32> {
        None
    }
    pub fn restore() {}
    pub fn wait(_fd: i32) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_resume_command_repeats_the_run_as_given() {
        assert_eq!(
            resume_command(Some(Path::new("s.toml")), None, None, &[]),
            "drillsweep run s.toml --resume"
        );
        assert_eq!(
            resume_command(
                Some(Path::new("my spec.toml")),
                Some(Path::new("out/x.parquet")),
                Some("1/4"),
                &["--rig".into(), "rigs/deep rig.toml".into(), "--set".into(), "xi=0.05".into()]
            ),
            "drillsweep run 'my spec.toml' -o out/x.parquet --shard 1/4 --rig 'rigs/deep rig.toml' --set xi=0.05 --resume"
        );
        assert_eq!(
            resume_command(None, None, None, &[]),
            "drillsweep run --resume"
        );
    }

    #[test]
    fn a_signal_before_the_output_is_claimed_removes_nothing_and_says_how_to_run_again() {
        let dir = std::env::temp_dir().join(format!("drillsweep-unclaimed-{}", std::process::id()));
        let output = dir.join("r.parquet");
        std::fs::create_dir_all(parts_dir(&output)).unwrap();
        // Another run's lock and checkpoint directory (it has no chunk yet).
        std::fs::write(lock_path(&output), "pid 1").unwrap();
        let w = Writing {
            output: output.clone(),
            resume: Some("drillsweep run s.toml --resume".into()),
            claimed: false,
        };
        assert_eq!(
            clean(&w),
            ": nothing was written; run again with:\n  drillsweep run s.toml --resume"
        );
        assert!(lock_path(&output).exists() && parts_dir(&output).is_dir());
        // Once claimed, the lock is this process's and the empty checkpoints go.
        let msg = clean(&Writing { claimed: true, ..w });
        assert!(msg.contains("no chunk was finished"), "{msg}");
        assert!(!lock_path(&output).exists() && !parts_dir(&output).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
