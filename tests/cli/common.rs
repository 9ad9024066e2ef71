//! Helpers shared by the end-to-end tests: the built binary and scratch directories.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `drillsweep` binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_drillsweep"))
}

/// A fresh scratch directory under the target dir, removed first if it exists.
pub fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs the binary with `args` in `dir`.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .args(args)
        .current_dir(dir)
        .output()
        .expect("binary runs")
}

/// The repository root (for the shipped specs).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Stderr as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Stdout as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Number of finished checkpoint chunks in a `.<name>.parts` directory (0 if absent).
pub fn checkpoint_chunks(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .map(|it| {
            it.filter(|e| {
                let n = e.as_ref().unwrap().file_name();
                let n = n.to_string_lossy();
                n.starts_with("chunk-") && n.ends_with(".parquet")
            })
            .count()
        })
        .unwrap_or(0)
}

/// SIGKILLs `child` as soon as `parts` holds `n` finished chunks (panics if the run
/// ends first or makes no progress in 60 s), and returns how many chunks it kept.
pub fn kill_after_chunks(child: &mut std::process::Child, parts: &Path, n: usize) -> usize {
    let t0 = std::time::Instant::now();
    while checkpoint_chunks(parts) < n {
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(60),
            "no progress"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run finished before it could be killed"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    checkpoint_chunks(parts)
}

/// Whether `python3` can import `module`. With `DRILLSWEEP_REQUIRE_PYARROW=1` (set by
/// `.ci/run`, which installs pyarrow and duckdb) a missing module is a failure, so CI
/// can never pass a reader test without really reading.
pub fn python_can_import(module: &str) -> bool {
    let required = std::env::var("DRILLSWEEP_REQUIRE_PYARROW").is_ok_and(|v| v == "1");
    let have = Command::new("python3")
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        have || !required,
        "DRILLSWEEP_REQUIRE_PYARROW=1 but python3 cannot import {module}"
    );
    if !have {
        eprintln!("skipped: python3 cannot import {module}");
    }
    have
}

/// The file-level key-value metadata (the footer) of a Parquet file.
pub fn footer(path: &Path) -> std::collections::HashMap<String, String> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let r = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    r.metadata()
        .file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default()
}

/// Every shipped spec (`sweeps/*.toml`), sorted.
pub fn shipped_specs() -> Vec<PathBuf> {
    let mut specs: Vec<PathBuf> = std::fs::read_dir(root().join("sweeps"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    specs.sort();
    specs
}

/// A spec that every command that computes can run in a second: a small grid with
/// stability and simulation, a frontier, lobes and orbits.
pub const EVERY_COMMAND: &str = r#"
name = "every"
[axes]
w0 = [30e3, 60e3]
omega0 = [8.0, 12.0]
modes = [8]
[stability]
[simulation]
horizon = 2.0
until = "first_stick"
[frontier]
tolerance = 5000.0
[lobes]
omega0 = [8.0, 12.0]
w0 = { from = 10e3, to = 150e3 }
criticality = "none"
[orbits]
omega0 = [12.0]
w0 = { from = 10e3, to = 150e3 }
max_points = 4
[output]
path = "out/every.parquet"
"#;
