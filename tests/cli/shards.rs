//! End-to-end tests of sharded runs: `run --shard K/N`, `merge DIR` (byte
//! identity with a single-process run, missing / duplicate / foreign / unreadable
//! shards), `--resume` of one killed shard, the directory as one dataset (pyarrow,
//! DuckDB), and the scripts of `drillsweep slurm`.

use crate::common::*;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;
use std::process::Command;

/// 25 points (not a multiple of 2 or 3), invalid rows (nulls), stability and
/// simulation columns (every column type), row groups of 4 (not dividing the shares).
const GRID: &str = r#"
name = "shards"
[axes]
w0 = [5000, 20000, 30000, 45000, 60000]
omega0 = { from = 4.0, to = 31.0, steps = 5 }
modes = [4]
[stability]
tolerance = 1e-9
[simulation]
horizon = 2.0
rtol = 1e-8
perturbation = { dv = 0.01 }
[output]
path = "out/grid.parquet"
row_group = 4
"#;

fn kv(path: &Path) -> Vec<(String, String)> {
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(path).unwrap()).unwrap();
    b.metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default()
        .into_iter()
        .filter(|k| k.key != "ARROW:schema")
        .map(|k| (k.key, k.value.unwrap_or_default()))
        .collect()
}

fn shape(path: &Path) -> (Vec<i64>, Vec<u64>) {
    use arrow_array::cast::AsArray;
    let b = ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(path).unwrap()).unwrap();
    let groups = b
        .metadata()
        .row_groups()
        .iter()
        .map(|g| g.num_rows())
        .collect();
    let ids = b
        .build()
        .unwrap()
        .flat_map(|batch| {
            let batch = batch.unwrap();
            batch
                .column_by_name("point_id")
                .unwrap()
                .as_primitive::<arrow_array::types::UInt64Type>()
                .values()
                .to_vec()
        })
        .collect();
    (groups, ids)
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}{}", stdout(o), stderr(o));
}

fn one_line_error(o: &std::process::Output, code: i32) -> String {
    assert_eq!(o.status.code(), Some(code), "{}{}", stdout(o), stderr(o));
    let e = stderr(o);
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
    e
}

#[test]
fn merged_shards_are_byte_identical_to_a_whole_run() {
    let d = scratch("identity");
    std::fs::write(d.join("s.toml"), GRID).unwrap();
    ok(&run_in(&d, &["run", "s.toml", "-q", "-o", "whole.parquet"]));
    let whole = std::fs::read(d.join("whole.parquet")).unwrap();
    let whole_kv = kv(&d.join("whole.parquet"));
    assert_eq!(shape(&d.join("whole.parquet")).0, vec![4, 4, 4, 4, 4, 4, 1]);

    // N = 2 at the default paths: out/grid/part-K-of-2.parquet, merged to out/grid.parquet.
    for k in 0..2 {
        let o = run_in(
            &d,
            &[
                "run",
                "s.toml",
                "-q",
                "--shard",
                &format!("{k}/2"),
                "--threads",
                "1",
            ],
        );
        ok(&o);
        let part = d.join(format!("out/grid/part-{k}-of-2.parquet"));
        assert!(
            stdout(&o).starts_with(&format!("out/grid/part-{k}-of-2.parquet: ")),
            "{}",
            stdout(&o)
        );
        // Same metadata as the whole run, plus the shard.
        let mut want = whole_kv.clone();
        want.push(("drillsweep.shard".into(), format!("{k}/2")));
        assert_eq!(kv(&part), want);
        let (_, ids) = shape(&part);
        assert_eq!(ids, (0..25).filter(|i| i % 2 == k).collect::<Vec<u64>>());
    }
    assert!(
        !d.join("out/grid.parquet").exists(),
        "a shard must not write the whole-run path"
    );
    let o = run_in(&d, &["merge", "out/grid"]);
    ok(&o);
    assert!(
        stdout(&o).contains("out/grid.parquet: 25 points from 2 shard(s)"),
        "{}",
        stdout(&o)
    );
    assert!(
        std::fs::read(d.join("out/grid.parquet")).unwrap() == whole,
        "merge of 2 shards differs from the whole run"
    );

    // N = 3 with --output overriding the file path, merged with -o.
    for k in 0..3 {
        let out = format!("parts3/part-{k}-of-3.parquet");
        ok(&run_in(
            &d,
            &[
                "run",
                "s.toml",
                "-q",
                "--shard",
                &format!("{k}/3"),
                "-o",
                &out,
            ],
        ));
        let (groups, ids) = shape(&d.join(&out));
        assert_eq!(ids.len(), [9, 8, 8][k]);
        assert_eq!(groups.iter().sum::<i64>(), ids.len() as i64);
    }
    ok(&run_in(&d, &["merge", "parts3/", "-o", "merged3.parquet"]));
    assert!(
        std::fs::read(d.join("merged3.parquet")).unwrap() == whole,
        "merge of 3 shards differs from the whole run"
    );
    // Nothing but the merged file is written beside the parts.
    let mut left: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(
        left,
        [
            "merged3.parquet",
            "out",
            "parts3",
            "s.toml",
            "whole.parquet"
        ]
    );

    // N = 1: one shard is the whole grid.
    ok(&run_in(
        &d,
        &[
            "run",
            "s.toml",
            "-q",
            "--shard",
            "0/1",
            "-o",
            "one/part-0-of-1.parquet",
        ],
    ));
    ok(&run_in(&d, &["merge", "one"]));
    assert!(std::fs::read(d.join("one.parquet")).unwrap() == whole);
}

#[test]
fn missing_duplicate_foreign_and_unreadable_shards_are_named() {
    let d = scratch("errors");
    std::fs::write(d.join("s.toml"), GRID).unwrap();
    std::fs::write(
        d.join("other.toml"),
        GRID.replace("tolerance = 1e-9", "tolerance = 1e-8"),
    )
    .unwrap();
    for k in 0..3 {
        ok(&run_in(
            &d,
            &["run", "s.toml", "-q", "--shard", &format!("{k}/3")],
        ));
    }
    ok(&run_in(
        &d,
        &[
            "run",
            "other.toml",
            "-q",
            "--shard",
            "1/3",
            "-o",
            "foreign/part-1-of-3.parquet",
        ],
    ));
    ok(&run_in(
        &d,
        &[
            "run",
            "s.toml",
            "-q",
            "--shard",
            "0/2",
            "-o",
            "two/part-0-of-2.parquet",
        ],
    ));
    let dir = d.join("out/grid");
    let part = |k: u64| dir.join(format!("part-{k}-of-3.parquet"));
    let good1 = std::fs::read(part(1)).unwrap();
    let merged = d.join("out/grid.parquet");
    let merge = || run_in(&d, &["merge", "out/grid"]);

    // Missing.
    std::fs::remove_file(part(1)).unwrap();
    let e = one_line_error(&merge(), 2);
    assert!(
        e.contains("DIR \"out/grid\"")
            && e.contains("missing shard(s) 1 (part-1-of-3.parquet) of 3"),
        "{e}"
    );
    assert!(!merged.exists(), "no file on error");
    // Missing, with the checkpoints of an interrupted run: say how to finish it.
    std::fs::create_dir_all(dir.join(".part-1-of-3.parquet.parts")).unwrap();
    let e = one_line_error(&merge(), 2);
    assert!(e.contains("interrupted") && e.contains("--resume"), "{e}");
    std::fs::remove_dir_all(dir.join(".part-1-of-3.parquet.parts")).unwrap();

    // Foreign: shard 1 of another spec.
    std::fs::copy(d.join("foreign/part-1-of-3.parquet"), part(1)).unwrap();
    let e = one_line_error(&merge(), 2);
    let other_hash = kv(&part(1))
        .into_iter()
        .find(|(k, _)| k == "drillsweep.spec_hash")
        .unwrap()
        .1;
    assert!(
        e.contains("missing shard(s) 1 (part-1-of-3.parquet) of 3"),
        "{e}"
    );
    assert!(
        e.contains("foreign file(s)")
            && e.contains(&format!(
                "part-1-of-3.parquet (spec_hash {other_hash}, shard 1/3"
            )),
        "{e}"
    );
    assert!(!merged.exists());
    std::fs::write(part(1), &good1).unwrap();

    // Foreign: a shard of the same spec split another way.
    std::fs::copy(
        d.join("two/part-0-of-2.parquet"),
        dir.join("part-0-of-2.parquet"),
    )
    .unwrap();
    let e = one_line_error(&merge(), 2);
    assert!(
        e.contains("foreign file(s)")
            && e.contains("part-0-of-2.parquet (spec_hash")
            && e.contains("shard 0/2"),
        "{e}"
    );
    assert!(!e.contains("missing"), "{e}");
    std::fs::remove_file(dir.join("part-0-of-2.parquet")).unwrap();

    // Duplicate.
    std::fs::copy(part(0), dir.join("copy.parquet")).unwrap();
    let e = one_line_error(&merge(), 2);
    assert!(
        e.contains("shard 0/3 is present 2 times (copy.parquet, part-0-of-3.parquet)"),
        "{e}"
    );
    std::fs::remove_file(dir.join("copy.parquet")).unwrap();

    // A shard renamed to another shard's name.
    std::fs::rename(part(2), dir.join("part-1-of-3.parquet.bak")).unwrap();
    std::fs::rename(part(1), part(2)).unwrap();
    let e = one_line_error(&merge(), 2);
    assert!(
        e.contains("part-2-of-3.parquet (named as shard 2/3 but holds shard 1/3)"),
        "{e}"
    );
    std::fs::rename(part(2), part(1)).unwrap();
    std::fs::rename(dir.join("part-1-of-3.parquet.bak"), part(2)).unwrap();

    // Unreadable: exit 1, naming the file.
    let good2 = std::fs::read(part(2)).unwrap();
    std::fs::write(part(2), b"not parquet").unwrap();
    let e = one_line_error(&merge(), 1);
    assert!(e.contains("part-2-of-3.parquet"), "{e}");
    std::fs::write(part(2), &good2).unwrap();

    // The merged file must not replace a shard.
    let e = one_line_error(
        &run_in(
            &d,
            &["merge", "out/grid", "-o", "out/grid/part-0-of-3.parquet"],
        ),
        2,
    );
    assert!(
        e.contains("--output") && e.contains("is one of the shard files"),
        "{e}"
    );

    // Empty and absent directories: input that is not there is bad input (exit 2).
    std::fs::create_dir_all(d.join("empty")).unwrap();
    let e = one_line_error(&run_in(&d, &["merge", "empty"]), 2);
    assert!(e.contains("holds no shard files"), "{e}");
    let e = one_line_error(&run_in(&d, &["merge", "absent"]), 2);
    assert!(e.contains("absent"), "{e}");

    // And after all that, the directory merges.
    ok(&merge());
    assert!(merged.exists());
}

#[test]
fn bad_shard_flags_exit_2_and_write_nothing() {
    let d = scratch("flags");
    std::fs::write(d.join("s.toml"), GRID).unwrap();
    for (v, needle) in [
        ("3/3", "K must satisfy 0 <= K < N"),
        ("1/0", "N (the number of shards) must be >= 1"),
        ("-1/2", "K = \"-1\" is not a whole number"),
        ("a/2", "K = \"a\" is not a whole number"),
        ("0/two", "N = \"two\" is not a whole number"),
        ("0/2/3", "expected K/N"),
        ("2", "expected K/N"),
    ] {
        let e = one_line_error(&run_in(&d, &["run", "s.toml", "-q", "--shard", v]), 2);
        assert!(
            e.contains(&format!("--shard {v:?}: ")) && e.contains(needle),
            "{v}: {e}"
        );
    }
    assert!(!d.join("out").exists(), "nothing is written for a bad flag");
}

#[test]
fn killed_shard_resumes_to_the_same_file() {
    let d = scratch("shard_resume");
    // 500 points per shard at N = 48 on one thread, 50 chunks: long enough to kill.
    let spec = r#"
name = "resume"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 20 }
omega0 = { from = 1.0, to = 40.0, steps = 50 }
modes = [48]
[stability]
[output]
path = "r.parquet"
row_group = 10
"#;
    std::fs::write(d.join("s.toml"), spec).unwrap();
    ok(&run_in(
        &d,
        &[
            "run",
            "s.toml",
            "-q",
            "--shard",
            "1/2",
            "-o",
            "reference-1.parquet",
        ],
    ));

    let mut child = bin()
        .args(["run", "s.toml", "-q", "--threads", "1", "--shard", "1/2"])
        .current_dir(&d)
        .spawn()
        .unwrap();
    let parts = d.join("r/.part-1-of-2.parquet.parts");
    let kept = kill_after_chunks(&mut child, &parts, 3);
    assert!((3..50).contains(&kept), "{kept}");

    // The other shard runs meanwhile, unaffected by shard 1's checkpoints.
    ok(&run_in(&d, &["run", "s.toml", "-q", "--shard", "0/2"]));
    // The merge says which shard is unfinished and how to finish it.
    let e = one_line_error(&run_in(&d, &["merge", "r"]), 2);
    assert!(
        e.contains("missing shard(s) 1 (part-1-of-2.parquet: interrupted")
            && e.contains("--resume"),
        "{e}"
    );
    // Without --resume the finished chunks are kept, not thrown away.
    let e = one_line_error(&run_in(&d, &["run", "s.toml", "-q", "--shard", "1/2"]), 2);
    assert!(e.contains("--resume"), "{e}");
    assert_eq!(checkpoint_chunks(&parts), kept);
    // The checkpoints are per shard: another shard's resume does not take them.
    let o = run_in(
        &d,
        &[
            "run",
            "s.toml",
            "-q",
            "--shard",
            "1/3",
            "--resume",
            "-o",
            "r/part-1-of-2.parquet",
        ],
    );
    let e = one_line_error(&o, 2);
    assert!(e.contains("another spec"), "{e}");

    let o = run_in(&d, &["run", "s.toml", "-q", "--shard", "1/2", "--resume"]);
    ok(&o);
    assert!(
        stdout(&o).contains(&format!("resumed: {kept} of 50 chunks reused")),
        "{}",
        stdout(&o)
    );
    assert!(
        std::fs::read(d.join("r/part-1-of-2.parquet")).unwrap()
            == std::fs::read(d.join("reference-1.parquet")).unwrap(),
        "a resumed shard must equal an uninterrupted one"
    );
    assert!(!parts.exists(), "checkpoints are removed after success");
    ok(&run_in(&d, &["merge", "r"]));
    let (groups, ids) = shape(&d.join("r.parquet"));
    assert_eq!(groups, vec![10; 100]);
    assert_eq!(ids, (0..1000).collect::<Vec<u64>>());
}

#[test]
fn pyarrow_and_duckdb_read_the_shard_directory_as_one_dataset() {
    if !python_can_import("pyarrow.dataset") {
        return;
    }
    let d = scratch("dataset");
    std::fs::write(d.join("s.toml"), GRID).unwrap();
    for k in 0..3 {
        ok(&run_in(
            &d,
            &["run", "s.toml", "-q", "--shard", &format!("{k}/3")],
        ));
    }
    let o = Command::new("python3")
        .arg(root().join("tests/check_parquet.py"))
        .arg("--dataset")
        .arg(d.join("out/grid"))
        .arg("25")
        .args([
            "point_id", "w0", "omega0", "modes", "status", "stable", "outcome", "steps",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("as one dataset: 25 rows OK"),
        "{}",
        stdout(&o)
    );
    eprintln!("{}", stdout(&o));
}

#[test]
fn slurm_writes_the_scripts_and_the_submit_command() {
    let d = scratch("slurm");
    std::fs::write(d.join("s.toml"), GRID).unwrap();
    let o = run_in(
        &d,
        &[
            "slurm",
            "s.toml",
            "--shards",
            "3",
            "--cpus",
            "2",
            "--partition",
            "short",
            "--time",
            "00:20:00",
        ],
    );
    ok(&o);
    let d = d.canonicalize().unwrap();
    let array = d.join("out/grid.slurm.sh");
    let merge = d.join("out/grid.merge.slurm.sh");
    let out = stdout(&o);
    assert!(
        out.contains(&format!("jid=$(sbatch --parsable {})", array.display())),
        "{out}"
    );
    assert!(
        out.contains(&format!(
            "--dependency=afterok:${{jid%%;*}} {}",
            merge.display()
        )),
        "{out}"
    );
    let a = std::fs::read_to_string(&array).unwrap();
    let exe = Path::new(env!("CARGO_BIN_EXE_drillsweep"))
        .canonicalize()
        .unwrap();
    for want in [
        "#SBATCH --array=0-2".to_string(),
        "#SBATCH --cpus-per-task=2".to_string(),
        "#SBATCH --partition=short".to_string(),
        "#SBATCH --time=00:20:00".to_string(),
        format!("cd {}", d.display()),
        format!(
            "exec {} run {} --shard \"$SLURM_ARRAY_TASK_ID/3\" --threads \"$SLURM_CPUS_PER_TASK\" --quiet --resume",
            exe.display(),
            d.join("s.toml").display()
        ),
    ] {
        assert!(a.lines().any(|l| l == want), "missing {want:?} in\n{a}");
    }
    let m = std::fs::read_to_string(&merge).unwrap();
    let want = format!(
        "exec {} merge {} -o {}",
        exe.display(),
        d.join("out/grid").display(),
        d.join("out/grid.parquet").display()
    );
    assert!(m.lines().any(|l| l == want), "missing {want:?} in\n{m}");

    // The script really runs its shard (as SLURM would start it, from elsewhere).
    let o = Command::new("bash")
        .arg(&array)
        .env("SLURM_ARRAY_TASK_ID", "2")
        .env("SLURM_CPUS_PER_TASK", "1")
        .current_dir("/")
        .output()
        .unwrap();
    ok(&o);
    assert_eq!(
        shape(&d.join("out/grid/part-2-of-3.parquet")).1,
        vec![2, 5, 8, 11, 14, 17, 20, 23]
    );

    // Bad values: exit 2, naming the flag; no scripts.
    for (args, needle) in [
        (vec!["--shards", "0"], "--shards \"0\": must be >= 1"),
        (
            vec!["--shards", "26"],
            "--shards \"26\": must not exceed the grid's 25 points",
        ),
        (
            vec!["--shards", "2", "--cpus", "0"],
            "--cpus \"0\": must be >= 1",
        ),
        (
            vec!["--shards", "2", "--time", "20:00"],
            "--time \"20:00\": expected HH:MM:SS",
        ),
        (
            vec!["--shards", "2", "--time", "00:61:00"],
            "--time \"00:61:00\"",
        ),
    ] {
        std::fs::remove_file(&array).ok();
        let mut all = vec!["slurm", "s.toml"];
        all.extend(args);
        let e = one_line_error(&run_in(&d, &all), 2);
        assert!(e.contains(needle), "{e}");
        assert!(!array.exists());
    }
    // --submit without sbatch: exit 1 with a reason, the scripts are still written.
    let o = bin()
        .args(["slurm", "s.toml", "--shards", "2", "--submit"])
        .current_dir(&d)
        .env("PATH", d.join("no-such-bin"))
        .output()
        .unwrap();
    let e = one_line_error(&o, 1);
    assert!(
        e.contains("sbatch") && e.contains("Without --submit"),
        "{e}"
    );
}
