//! Ctrl-C (SIGINT) and SIGTERM (what `scancel` and a SLURM time limit send) while a
//! command writes its output: the progress line is cleared, the unfinished temporary
//! file removed, finished checkpoint chunks kept, and stderr says how to resume; the
//! exit code is 128 + the signal (130 for Ctrl-C, 143 for SIGTERM).
//!
//! std has no signal API: a two-line `signal()` binding installs a handler that only
//! stores the signal number (all a handler may safely do), and a watcher thread does
//! the rest. A second signal during the cleanup ends the process at once.

use drillsweep_sweep::io::{lock_path, parts_dir, tmp_path, Checkpoints};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicI32, Ordering};
use std::sync::{Mutex, Once};

/// The signal received (0: none yet).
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
}

/// Installs the handlers (once) and records what is being written.
pub fn guard(writing: Writing) {
    *WRITING.lock().unwrap_or_else(|p| p.into_inner()) = Some(writing);
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        imp::install();
        // If the thread cannot start, the signals keep their default action.
        let _ = std::thread::Builder::new()
            .name("drillsweep-signals".into())
            .spawn(watch);
    });
}

fn watch() {
    loop {
        let sig = SIGNAL.load(Ordering::SeqCst);
        if sig != 0 {
            finish(sig);
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Cleans up, says what is left and how to resume, and exits with 128 + `sig`.
fn finish(sig: i32) -> ! {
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
    let _ = writeln!(err, "drillsweep: interrupted ({name}){msg}");
    let _ = err.flush();
    std::process::exit(128 + sig)
}

/// Removes what an interrupted write leaves that is of no use; says what is kept.
fn clean(w: &Writing) -> String {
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

/// The command line that resumes `drillsweep run`: its spec, output and shard as given.
pub fn resume_command(spec: Option<&Path>, output: Option<&Path>, shard: Option<&str>) -> String {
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
    cmd.push_str(" --resume");
    cmd
}

#[cfg(unix)]
mod imp {
    use super::SIGNAL;
    use std::sync::atomic::Ordering;

    pub const SIGINT: i32 = 2;
    pub const SIGTERM: i32 = 15;

    extern "C" {
        fn signal(signum: i32, handler: extern "C" fn(i32)) -> usize;
        fn _exit(status: i32) -> !;
    }

    extern "C" fn on_signal(sig: i32) {
        // A second signal: the user insists.
        if SIGNAL.swap(sig, Ordering::SeqCst) != 0 {
            // SAFETY: _exit is async-signal-safe.
            unsafe { _exit(128 + sig) }
        }
    }

    pub fn install() {
        for sig in [SIGINT, SIGTERM] {
            // SAFETY: the handler only touches an atomic (or calls _exit).
            unsafe {
                signal(sig, on_signal);
            }
        }
    }
}

#[cfg(not(unix))]
mod imp {
    pub const SIGTERM: i32 = 15;
    pub fn install() {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_resume_command_repeats_the_run_as_given() {
        assert_eq!(
            resume_command(Some(Path::new("s.toml")), None, None),
            "drillsweep run s.toml --resume"
        );
        assert_eq!(
            resume_command(
                Some(Path::new("my spec.toml")),
                Some(Path::new("out/x.parquet")),
                Some("1/4")
            ),
            "drillsweep run 'my spec.toml' -o out/x.parquet --shard 1/4 --resume"
        );
        assert_eq!(resume_command(None, None, None), "drillsweep run --resume");
    }
}
