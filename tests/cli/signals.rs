//! Bursts of signals (what GNU `timeout` and schedulers send): the first starts a
//! cleanup that a second cannot skip, nothing half-made is left, and the printed hint
//! is the exact command that resumes, `--set` and `--rig` included.
#![cfg(unix)]

use crate::common::*;
use std::path::Path;
use std::process::{Command, Stdio};

/// A sweep long enough to be interrupted: 1600 runs in 100 chunks.
const LONG: &str = r#"
name = "long"
[axes]
w0 = { from = 20e3, to = 60e3, steps = 40 }
omega0 = { from = 4.0, to = 20.0, steps = 40 }
modes = [8]
[simulation]
horizon = 3.0
until = "first_stick"
[output]
path = "out/r.parquet"
row_group = 16
"#;

/// Every file and directory under `d`, relative, sorted.
fn tree(d: &Path) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            out.push(p.strip_prefix(base).unwrap().display().to_string());
            if p.is_dir() {
                walk(base, &p, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(d, d, &mut out);
    out.sort();
    out
}

fn kill(pid: u32, sig: &str) {
    let s = Command::new("kill")
        .args([&format!("-{sig}"), &pid.to_string()])
        .status()
        .unwrap();
    assert!(s.success());
}

/// Starts `drillsweep run` with `extra`, waits for `chunks` finished chunks (or, with
/// 0, for the process to have started its output), sends the burst, and returns the
/// exit code and stderr.
fn interrupt(d: &Path, extra: &[&str], chunks: usize, burst: &[&str]) -> (Option<i32>, String) {
    let mut args = vec!["run", "s.toml", "-q", "--threads", "2"];
    args.extend(extra);
    let child = bin()
        .args(&args)
        .current_dir(d)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    // The checkpoint directories, beside the output (in `d` or `d/out`).
    let parts = |d: &Path| -> Vec<std::path::PathBuf> {
        [d.to_path_buf(), d.join("out")]
            .iter()
            .filter_map(|dir| std::fs::read_dir(dir).ok())
            .flatten()
            .filter_map(|e| e.ok())
            .map(|e| e.path())
            .filter(|p| p.is_dir() && p.to_string_lossy().ends_with(".parts"))
            .collect()
    };
    loop {
        let done = parts(d)
            .iter()
            .map(|p| checkpoint_chunks(p))
            .max()
            .unwrap_or(0);
        let started = d.join("out").exists() || !parts(d).is_empty();
        if done >= chunks && (chunks > 0 || started) {
            break;
        }
        assert!(t0.elapsed().as_secs() < 60, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    for (i, sig) in burst.iter().enumerate() {
        if i > 0 {
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        kill(child.id(), sig);
    }
    let o = child.wait_with_output().unwrap();
    (o.status.code(), stderr(&o))
}

/// Nothing but the spec and the finished chunks with their manifest: no temporary
/// file, no lock, no empty checkpoint directory.
fn only_chunks_left(d: &Path) {
    for f in tree(d) {
        let name = f.rsplit('/').next().unwrap();
        assert!(
            !name.ends_with(".tmp") && !name.ends_with(".lock"),
            "{f} left: {:?}",
            tree(d)
        );
        if f.ends_with(".parts") {
            assert!(checkpoint_chunks(&d.join(&f)) > 0, "an empty {f} left");
        }
    }
}

/// The resume hint printed on stderr, as arguments.
fn hint(e: &str) -> Vec<String> {
    let line = e
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("drillsweep run "))
        .unwrap_or_else(|| panic!("no resume hint in {e}"));
    line.split(' ').skip(1).map(str::to_string).collect()
}

#[test]
fn a_burst_of_signals_leaves_nothing_half_made_and_the_hint_resumes() {
    let d = scratch("signals_burst");
    std::fs::write(d.join("s.toml"), LONG).unwrap();
    let reference = run_in(
        &d,
        &[
            "run",
            "s.toml",
            "-q",
            "--set",
            "xi=0.03",
            "-o",
            "ref.parquet",
        ],
    );
    assert!(reference.status.success(), "{}", stderr(&reference));
    let reference = std::fs::read(d.join("ref.parquet")).unwrap();
    std::fs::remove_file(d.join("ref.parquet")).unwrap();
    for burst in [
        &["TERM", "TERM"][..],
        &["INT", "TERM"],
        &["TERM", "TERM", "INT"],
    ] {
        for chunks in [0, 3] {
            let (c, e) = interrupt(&d, &["--set", "xi=0.03"], chunks, burst);
            // 128 + the signal whose handler ran first: the threads a burst lands on run
            // in no set order on a loaded machine.
            let codes: Vec<i32> = burst
                .iter()
                .map(|s| if *s == "INT" { 130 } else { 143 })
                .collect();
            assert!(
                c.is_some_and(|c| codes.contains(&c)),
                "{burst:?} after {chunks} chunks: {c:?} {e}"
            );
            only_chunks_left(&d);
            let args = hint(&e);
            assert!(
                args.windows(2).any(|w| w == ["--set", "xi=0.03"]),
                "{args:?}"
            );
            let o = bin()
                .args(&args)
                .arg("-q")
                .current_dir(&d)
                .output()
                .unwrap();
            assert!(o.status.success(), "{args:?}: {}", stderr(&o));
            let out = d.join("out/r+xi=0.03.parquet");
            assert_eq!(std::fs::read(&out).unwrap(), reference, "{burst:?}");
            std::fs::remove_dir_all(d.join("out")).unwrap();
        }
    }
}

#[test]
fn chunks_of_another_run_name_the_command_that_resumes_them() {
    let d = scratch("signals_other_run");
    std::fs::write(d.join("s.toml"), LONG).unwrap();
    let (c, _) = interrupt(&d, &["--set", "xi=0.03", "-o", "x.parquet"], 2, &["TERM"]);
    assert_eq!(c, Some(143));
    // The same output without the --set: its chunks are not this run's.
    let o = run_in(&d, &["run", "s.toml", "-q", "-o", "x.parquet", "--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("from another spec, rig, --set or shard")
            && e.contains(
                "they resume with `drillsweep run s.toml -o x.parquet --set xi=0.03 --resume`"
            ),
        "{e}"
    );
    // And without --resume: the message says how to complete them.
    let o = run_in(
        &d,
        &["run", "s.toml", "-q", "-o", "x.parquet", "--set", "xi=0.03"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains(
            "complete it with `drillsweep run s.toml -o x.parquet --set xi=0.03 --resume`"
        ),
        "{}",
        stderr(&o)
    );
    // The chunks were not touched: the printed command completes them.
    let o = run_in(
        &d,
        &[
            "run",
            "s.toml",
            "-q",
            "-o",
            "x.parquet",
            "--set",
            "xi=0.03",
            "--resume",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("resumed:"), "{}", stdout(&o));
}
