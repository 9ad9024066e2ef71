//! End-to-end tests of how the commands treat their output files: the path is checked
//! before any work, an output is locked while written, a resumed sweep never trusts
//! its checkpoints, a comment does not stop a resume, an interrupted run says how to
//! resume, and a trajectory file streams to its place with its events and units.

use crate::common::*;
use std::path::Path;
use std::process::{Command, Stdio};

/// About 2000 points at N = 64 in 80 chunks: long enough to interrupt on one thread.
const LONG: &str = r#"
name = "long"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 40 }
omega0 = { from = 1.0, to = 40.0, steps = 50 }
modes = [64]
[stability]
[output]
path = "r.parquet"
row_group = 25
"#;

const SMALL: &str = r#"
name = "small"
[axes]
w0 = [20000, 30000]
omega0 = [4.0, 9.425]
modes = [4]
[stability]
[output]
path = "small.parquet"
row_group = 2
"#;

const LOBES: &str = r#"
name = "lobes"
[lobes]
omega0 = [4.0, 8.0]
w0 = { from = 10e3, to = 60e3 }
[output]
path = "lobes.parquet"
"#;

const FRONTIER: &str = r#"
name = "frontier"
[axes]
w0 = [20000, 40000]
omega0 = [4.0]
modes = [4]
[simulation]
horizon = 1.0
[frontier]
tolerance = 1000.0
[output]
path = "frontier.parquet"
"#;

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn ids(path: &Path) -> Vec<u64> {
    use arrow_array::cast::AsArray;
    let f = std::fs::File::open(path).unwrap();
    let r = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f)
        .unwrap()
        .build()
        .unwrap();
    r.flat_map(|b| {
        b.unwrap()
            .column_by_name("point_id")
            .unwrap()
            .as_primitive::<arrow_array::types::UInt64Type>()
            .values()
            .to_vec()
    })
    .collect()
}

#[test]
fn an_unwritable_output_fails_before_any_work_and_leaves_nothing() {
    let d = scratch("output_checks");
    for (f, text) in [
        ("s.toml", SMALL),
        ("lobes.toml", LOBES),
        ("frontier.toml", FRONTIER),
    ] {
        std::fs::write(d.join(f), text).unwrap();
    }
    std::fs::create_dir_all(d.join("outdir.parquet")).unwrap();
    std::fs::create_dir_all(d.join("shards")).unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q", "-o", "ok.parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = names(&d);
    let simulate = [
        "simulate",
        "--w0",
        "30000",
        "--omega0",
        "4",
        "--horizon",
        "1",
        "--trajectory",
    ];
    for target in [
        "outdir.parquet",
        ".",
        "..",
        "/",
        "sub/",
        "ok.parquet/x.parquet",
    ] {
        let mut cases: Vec<Vec<&str>> = vec![
            vec!["run", "s.toml", "-q", "-o", target],
            vec!["lobes", "lobes.toml", "-q", "-o", target],
            vec!["frontier", "frontier.toml", "-q", "-o", target],
            vec!["merge", "shards", "-o", target],
            vec!["plot", "ok.parquet", "-o", target],
        ];
        cases.push(simulate.iter().copied().chain([target]).collect());
        for args in cases {
            let o = run_in(&d, &args);
            assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
            let e = stderr(&o);
            assert!(
                e.contains(target)
                    && (e.contains("directory") || e.contains("does not name a file")),
                "{args:?}: {e}"
            );
            assert_eq!(e.trim_end().lines().count(), 1, "{args:?}: {e}");
            assert_eq!(names(&d), before, "{args:?} left files behind");
            assert_eq!(names(&d.join("outdir.parquet")), Vec::<String>::new());
        }
    }
}

#[test]
fn a_trajectory_goes_into_missing_directories_with_events_and_units() {
    let d = scratch("trajectory_dirs");
    let o = run_in(
        &d,
        &[
            "simulate",
            "--w0",
            "30000",
            "--omega0",
            "4",
            "--modes",
            "4",
            "--json",
            "--trajectory",
            "f/g/t.parquet",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(names(&d.join("f/g")), vec!["t.parquet".to_string()]);
    let f = std::fs::File::open(d.join("f/g/t.parquet")).unwrap();
    let b = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let kv = b.metadata().file_metadata().key_value_metadata().unwrap();
    let meta = |k: &str| {
        let v = kv.iter().find(|e| e.key == k).and_then(|e| e.value.clone());
        serde_json::from_str::<serde_json::Value>(&v.unwrap_or_else(|| panic!("{k}"))).unwrap()
    };
    let events = meta("drillsweep.events");
    assert!(!j["events"].as_array().unwrap().is_empty());
    assert_eq!(events, j["events"], "the events of simulate --json");
    let units = meta("drillsweep.units");
    let columns: Vec<String> = b
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(units.as_object().unwrap().len(), columns.len());
    for (c, u) in [
        ("t", "s"),
        ("x", "m"),
        ("v", "m/s"),
        ("theta", "rad"),
        ("w", "rad/s"),
        ("b3", "m"),
        ("chip", "m"),
        ("bit_speed", "rad/s"),
    ] {
        assert_eq!(units[c], u, "{c}");
    }
    assert!(columns.iter().all(|c| units.get(c).is_some()), "{units}");
    let rows: i64 = b.metadata().row_groups().iter().map(|g| g.num_rows()).sum();
    assert_eq!(rows as u64, j["samples"].as_u64().unwrap());
}

#[test]
fn a_trajectory_too_large_is_refused_before_the_run() {
    let d = scratch("trajectory_size");
    let o = run_in(
        &d,
        &[
            "simulate",
            "--w0",
            "30000",
            "--omega0",
            "4",
            "--modes",
            "512",
            "--sample-dt",
            "1e-5",
            "--trajectory",
            "t.parquet",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--sample-dt") && e.contains("N = 512") && e.contains("GiB"),
        "{e}"
    );
    assert!(names(&d).is_empty(), "{:?}", names(&d));
}

#[test]
fn a_chunk_copied_over_another_is_recomputed_on_resume() {
    let d = scratch("resume_foreign_chunk");
    std::fs::write(d.join("s.toml"), LONG).unwrap();
    let reference = run_in(&d, &["run", "s.toml", "-q", "-o", "reference.parquet"]);
    assert!(reference.status.success(), "{}", stderr(&reference));
    let mut child = bin()
        .args(["run", "s.toml", "-q", "--threads", "1"])
        .current_dir(&d)
        .spawn()
        .unwrap();
    let parts = d.join(".r.parquet.parts");
    let kept = kill_after_chunks(&mut child, &parts, 3);
    std::fs::copy(
        parts.join("chunk-00000000.parquet"),
        parts.join("chunk-00000001.parquet"),
    )
    .unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("chunk 1") && e.contains("point_id 0 where point 25 belongs"),
        "{e}"
    );
    assert!(
        stdout(&o).contains(&format!("resumed: {} of 80 chunks reused", kept - 1)),
        "{}",
        stdout(&o)
    );
    assert_eq!(ids(&d.join("r.parquet")), (0..2000).collect::<Vec<u64>>());
    assert_eq!(
        std::fs::read(d.join("r.parquet")).unwrap(),
        std::fs::read(d.join("reference.parquet")).unwrap()
    );
}

#[test]
fn a_comment_added_to_the_spec_does_not_stop_a_resume() {
    let d = scratch("resume_comment");
    std::fs::write(d.join("s.toml"), LONG).unwrap();
    let mut child = bin()
        .args(["run", "s.toml", "-q", "--threads", "1"])
        .current_dir(&d)
        .spawn()
        .unwrap();
    let kept = kill_after_chunks(&mut child, &d.join(".r.parquet.parts"), 2);
    let edited = LONG.replace(
        "[stability]",
        "# the map of the paper\n[stability]  # default options",
    );
    std::fs::write(d.join("s.toml"), &edited).unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains(&format!("resumed: {kept} of 80")),
        "{}",
        stdout(&o)
    );
    // The file is that of an uninterrupted run of the edited spec.
    let o = run_in(&d, &["run", "s.toml", "-q", "-o", "reference.parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(d.join("r.parquet")).unwrap(),
        std::fs::read(d.join("reference.parquet")).unwrap()
    );
    // A changed value is another run.
    let mut child = bin()
        .args(["run", "s.toml", "-q", "--threads", "1"])
        .current_dir(&d)
        .spawn()
        .unwrap();
    kill_after_chunks(&mut child, &d.join(".r.parquet.parts"), 1);
    std::fs::write(d.join("s.toml"), edited.replace("steps = 50", "steps = 51")).unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q", "--resume"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("another spec"), "{}", stderr(&o));
}

#[test]
fn a_run_killed_before_its_first_chunk_reruns_without_resume() {
    let d = scratch("resume_nothing");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    // What a SIGKILL before the first chunk leaves.
    let parts = d.join(".small.parquet.parts");
    std::fs::create_dir_all(&parts).unwrap();
    std::fs::write(parts.join("manifest.txt"), "0123456789abcdef").unwrap();
    std::fs::write(d.join(".small.parquet.tmp"), b"PAR1").unwrap();
    std::fs::write(d.join(".small.parquet.lock"), "pid=1 host=h since=x\n").unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        names(&d),
        vec!["s.toml".to_string(), "small.parquet".to_string()]
    );
}

/// Waits until `path` exists (panics after 60 s).
fn wait_for(path: &Path) {
    let t0 = std::time::Instant::now();
    while !path.exists() {
        assert!(
            t0.elapsed().as_secs() < 60,
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

#[test]
fn a_second_run_on_the_same_output_fails_naming_the_first() {
    let d = scratch("lock");
    std::fs::write(d.join("s.toml"), LONG).unwrap();
    let mut first = bin()
        .args(["run", "s.toml", "-q", "--threads", "1", "--resume"])
        .current_dir(&d)
        .spawn()
        .unwrap();
    wait_for(&d.join(".r.parquet.parts/manifest.txt"));
    let second = run_in(&d, &["run", "s.toml", "-q", "--resume"]);
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    let e = stderr(&second);
    assert!(
        e.contains(&format!("process {} on ", first.id())) && e.contains("since"),
        "{e}"
    );
    assert!(e.contains(".r.parquet.lock"), "{e}");
    assert!(first.try_wait().unwrap().is_none(), "the first run goes on");
    let status = first.wait().unwrap();
    assert!(status.success());
    assert_eq!(ids(&d.join("r.parquet")), (0..2000).collect::<Vec<u64>>());
    assert_eq!(
        names(&d),
        vec!["r.parquet".to_string(), "s.toml".to_string()]
    );
}

#[cfg(unix)]
#[test]
fn ctrl_c_keeps_the_finished_chunks_and_says_how_to_resume() {
    let d = scratch("sigint");
    std::fs::write(d.join("s.toml"), LONG).unwrap();
    let child = bin()
        .args(["run", "s.toml", "--threads", "1"])
        .current_dir(&d)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let parts = d.join(".r.parquet.parts");
    let t0 = std::time::Instant::now();
    while checkpoint_chunks(&parts) < 2 {
        assert!(t0.elapsed().as_secs() < 60, "no progress");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("interrupted (Ctrl-C)"), "{e}");
    assert!(e.contains("drillsweep run s.toml --resume"), "{e}");
    let kept = checkpoint_chunks(&parts);
    assert!(
        kept >= 2 && e.contains(&format!("{kept} finished chunk(s) kept")),
        "{e}"
    );
    // Only the spec and the finished chunks are left.
    assert_eq!(
        names(&d),
        vec![".r.parquet.parts".to_string(), "s.toml".to_string()]
    );
    let o = run_in(&d, &["run", "s.toml", "-q", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains(&format!("resumed: {kept} of 80")),
        "{}",
        stdout(&o)
    );
    assert_eq!(ids(&d.join("r.parquet")), (0..2000).collect::<Vec<u64>>());
}

/// Sends `sig` (by name, e.g. `INT`) to `child` with the system's `kill`.
fn signal(child: &std::process::Child, sig: &str) {
    let s = Command::new("kill")
        .args([&format!("-{sig}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(s.success(), "kill -{sig}");
}

#[test]
fn ctrl_c_keeps_finished_chunks_says_how_to_resume_and_exits_130() {
    let d = scratch("ctrl_c");
    std::fs::write(d.join("s.toml"), LONG).unwrap();
    let reference = run_in(&d, &["run", "s.toml", "-q", "-o", "reference.parquet"]);
    assert!(reference.status.success(), "{}", stderr(&reference));
    for (sig, code) in [("INT", 130), ("TERM", 143)] {
        let mut child = bin()
            .args(["run", "s.toml", "-q", "--threads", "1"])
            .current_dir(&d)
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let parts = d.join(".r.parquet.parts");
        let t0 = std::time::Instant::now();
        while checkpoint_chunks(&parts) < 2 {
            assert!(t0.elapsed().as_secs() < 60, "no progress");
            assert!(child.try_wait().unwrap().is_none(), "finished too early");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        signal(&child, sig);
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(code), "SIG{sig}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(
            e.contains("finished chunk(s) kept") && e.contains("drillsweep run s.toml --resume"),
            "SIG{sig}: {e}"
        );
        // No half-written output, the chunks kept for the resume.
        assert!(!d.join("r.parquet").exists() && !d.join(".r.parquet.tmp").exists());
        assert!(checkpoint_chunks(&parts) >= 2);
        let o = run_in(&d, &["run", "s.toml", "-q", "--resume"]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert_eq!(
            std::fs::read(d.join("r.parquet")).unwrap(),
            std::fs::read(d.join("reference.parquet")).unwrap()
        );
        std::fs::remove_file(d.join("r.parquet")).unwrap();
    }
}
