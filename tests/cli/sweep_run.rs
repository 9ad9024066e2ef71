//! End-to-end tests of `drillsweep run`: the embedded default, thread-count
//! independence, invalid points as rows, spec errors, and kill + resume.

use crate::common::*;
use arrow_array::Array;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::path::Path;

fn read(path: &Path) -> (Vec<arrow_array::RecordBatch>, Vec<(String, String)>) {
    let f = std::fs::File::open(path).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    // The Arrow schema carries the spec too (pyarrow shows only that one).
    assert!(b.schema().metadata().contains_key("drillsweep.spec"));
    let kv = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default()
        .into_iter()
        .map(|k| (k.key, k.value.unwrap_or_default()))
        .collect();
    let batches = b.build().unwrap().collect::<Result<Vec<_>, _>>().unwrap();
    (batches, kv)
}

fn column<'a>(b: &'a arrow_array::RecordBatch, name: &str) -> &'a arrow_array::ArrayRef {
    b.column_by_name(name)
        .unwrap_or_else(|| panic!("column {name}"))
}

const SMALL: &str = r#"
name = "small"
[axes]
w0 = [5000, 20000, 30000]
omega0 = { from = 4.0, to = 9.425, steps = 4 }
modes = [4, 8]
[stability]
tolerance = 1e-9
[output]
path = "out/small.parquet"
row_group = 5
"#;

#[test]
fn run_without_spec_writes_the_embedded_map() {
    let d = scratch("default");
    let o = run_in(&d, &["run", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let path = d.join("results/nw2013-lobes.parquet");
    let (batches, kv) = read(&path);
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 46 * 79);
    let keys: Vec<&str> = kv.iter().map(|(k, _)| k.as_str()).collect();
    for k in [
        "drillsweep.spec",
        "drillsweep.params",
        "drillsweep.version",
        "drillsweep.spec_hash",
    ] {
        assert!(keys.contains(&k), "metadata {k}: {keys:?}");
    }
    let b = &batches[0];
    for c in [
        "point_id",
        "w0",
        "omega0",
        "modes",
        "status",
        "message",
        "d0",
        "phi_s",
        "tau0",
        "stable",
        "n_unstable",
        "spectral_abscissa",
        "rightmost_re",
        "rightmost_im",
        "rightmost_kind",
        "rightmost_error",
    ] {
        column(b, c);
    }
    assert!(stdout(&o).contains("3634 points"));
    // No temporary file or checkpoint is left behind.
    let left: Vec<_> = std::fs::read_dir(d.join("results"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
}

#[test]
fn expo_sweep_is_the_same_bit_for_bit_for_1_and_2_threads() {
    // Runs through bounce, re-contact, slow rotation and stick, on two N (each thread
    // keeps one workspace per N, whose levels are shared by its runs).
    let spec = r#"
name = "expo-threads"
[axes]
w0 = { from = 10e3, to = 60e3, steps = 3 }
omega0 = [4.0, 11.0]
modes = [16, 32]
[simulation]
horizon = 3.0
rtol = 1e-8
method = "expo"
perturbation = { dv = 0.01 }
until = "horizon"
[output]
path = "e.parquet"
"#;
    let d = scratch("expo_threads");
    std::fs::write(d.join("s.toml"), spec).unwrap();
    let a = run_in(
        &d,
        &["run", "s.toml", "--threads", "1", "-q", "-o", "one.parquet"],
    );
    let b = run_in(
        &d,
        &["run", "s.toml", "--threads", "2", "-q", "-o", "two.parquet"],
    );
    assert!(a.status.success() && b.status.success(), "{}", stderr(&a));
    let (x, y) = (
        std::fs::read(d.join("one.parquet")).unwrap(),
        std::fs::read(d.join("two.parquet")).unwrap(),
    );
    assert_eq!(x, y, "files differ between 1 and 2 threads");
    assert!(stdout(&a).contains("12 points (12 ok"), "{}", stdout(&a));
}

#[test]
fn same_rows_bit_for_bit_for_1_and_2_threads() {
    let d = scratch("threads");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let a = run_in(
        &d,
        &["run", "s.toml", "--threads", "1", "-o", "one.parquet"],
    );
    let b = run_in(
        &d,
        &["run", "s.toml", "--threads", "2", "-o", "two.parquet"],
    );
    assert!(a.status.success() && b.status.success(), "{}", stderr(&a));
    let (x, y) = (
        std::fs::read(d.join("one.parquet")).unwrap(),
        std::fs::read(d.join("two.parquet")).unwrap(),
    );
    assert_eq!(x, y, "files differ between 1 and 2 threads");
    let (batches, _) = read(&d.join("one.parquet"));
    // Row groups of 5 rows, in point order.
    let meta = ParquetRecordBatchReaderBuilder::try_new(
        std::fs::File::open(d.join("one.parquet")).unwrap(),
    )
    .unwrap()
    .metadata()
    .clone();
    let groups: Vec<i64> = meta.row_groups().iter().map(|g| g.num_rows()).collect();
    assert_eq!(groups, vec![5, 5, 5, 5, 4]);
    let ids: Vec<u64> = batches
        .iter()
        .flat_map(|b| {
            use arrow_array::cast::AsArray;
            column(b, "point_id")
                .as_primitive::<arrow_array::types::UInt64Type>()
                .values()
                .to_vec()
        })
        .collect();
    assert_eq!(ids, (0..24).collect::<Vec<u64>>());
}

#[test]
fn invalid_points_are_rows_not_aborts() {
    use arrow_array::cast::AsArray;
    let d = scratch("invalid");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (batches, _) = read(&d.join("out/small.parquet"));
    let mut invalid = 0;
    for b in &batches {
        let st = column(b, "status").as_string::<i32>();
        let msg = column(b, "message").as_string::<i32>();
        let w0 = column(b, "w0").as_primitive::<arrow_array::types::Float64Type>();
        let d0 = column(b, "d0");
        for i in 0..b.num_rows() {
            if w0.value(i) == 5000.0 {
                assert_eq!(st.value(i), "invalid_params");
                assert!(msg.value(i).contains("F_f"), "{}", msg.value(i));
                assert!(d0.is_null(i));
                invalid += 1;
            } else {
                assert_eq!(st.value(i), "ok");
                assert!(msg.is_null(i));
            }
        }
    }
    assert_eq!(invalid, 8);
}

#[test]
fn bad_specs_exit_2_and_write_nothing() {
    let d = scratch("badspec");
    let cases = [
        (
            "name = \"x\"\n[stability]\ntolerance = 1e-9\nfoo = 1\n",
            "line 4",
        ),
        (
            "name = \"x\"\n[axes]\nw0 = { from = 1e4, to = 2e4, steps = 0 }\n[stability]\n",
            "axes.w0.steps",
        ),
        ("name = \"x\"\n[axes]\nw0 = [1e4, 2e4\n", "line"),
        ("name = \"x\"\n", "nothing to compute"),
        (
            "name = \"x\"\n[lobes]\nomega0 = [1.0]\nw0 = { from = 1e4, to = 2e4 }\n",
            "nothing for `drillsweep run`",
        ),
    ];
    for (i, (spec, needle)) in cases.iter().enumerate() {
        let f = format!("bad{i}.toml");
        std::fs::write(d.join(&f), spec).unwrap();
        let o = run_in(&d, &["run", &f, "-o", "x.parquet"]);
        assert_eq!(o.status.code(), Some(2), "{spec}");
        let e = stderr(&o);
        assert!(e.contains(needle) && e.contains(&f), "{e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(!d.join("x.parquet").exists());
    }
    let o = run_in(&d, &["run", "missing.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("missing.toml"));
    let o = run_in(&d, &["run", "--threads", "0"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn killed_run_resumes_to_the_same_file() {
    let d = scratch("sweep_resume");
    // About 2000 points at N = 64 on one thread, 80 chunks: long enough to kill.
    let spec = r#"
name = "resume"
[axes]
w0 = { from = 10e3, to = 100e3, steps = 40 }
omega0 = { from = 1.0, to = 40.0, steps = 50 }
modes = [64]
[stability]
[output]
path = "r.parquet"
row_group = 25
"#;
    std::fs::write(d.join("s.toml"), spec).unwrap();
    let reference = run_in(&d, &["run", "s.toml", "-q", "-o", "reference.parquet"]);
    assert!(reference.status.success());

    let mut child = bin()
        .args(["run", "s.toml", "-q", "--threads", "1"])
        .current_dir(&d)
        .spawn()
        .unwrap();
    let parts = d.join(".r.parquet.parts");
    let kept = kill_after_chunks(&mut child, &parts, 3);
    assert!((3..80).contains(&kept), "{kept}");

    // Without --resume the finished work is not thrown away.
    let o = run_in(&d, &["run", "s.toml", "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));
    assert_eq!(checkpoint_chunks(&parts), kept);

    let o = run_in(&d, &["run", "s.toml", "-q", "--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains(&format!("resumed: {kept} of 80 chunks reused")),
        "{out}"
    );
    assert_eq!(
        std::fs::read(d.join("r.parquet")).unwrap(),
        std::fs::read(d.join("reference.parquet")).unwrap(),
        "a resumed run's file must equal an uninterrupted run's"
    );
    assert!(!parts.exists(), "checkpoints are removed after success");

    // Checkpoints of another spec are refused.
    std::fs::create_dir_all(&parts).unwrap();
    std::fs::write(parts.join("manifest.txt"), "0000000000000000").unwrap();
    std::fs::write(parts.join("chunk-00000000.parquet"), b"PAR1").unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q", "--resume"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("another spec"), "{}", stderr(&o));
}

#[test]
fn run_set_overrides_a_model_parameter_and_refuses_an_axis() {
    let d = scratch("run-set");
    std::fs::write(d.join("s.toml"), SMALL).unwrap();
    let o = run_in(&d, &["run", "s.toml", "-q", "-o", "a.parquet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run_in(
        &d,
        &[
            "run",
            "s.toml",
            "-q",
            "-o",
            "b.parquet",
            "--set",
            "xi=0.005",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (a, _) = read(&d.join("a.parquet"));
    let (b, kv) = read(&d.join("b.parquet"));
    let sa = |bs: &[arrow_array::RecordBatch]| -> Vec<Option<f64>> {
        bs.iter()
            .flat_map(|b| {
                let c = column(b, "spectral_abscissa")
                    .as_any()
                    .downcast_ref::<arrow_array::Float64Array>()
                    .unwrap()
                    .clone();
                c.iter().collect::<Vec<_>>()
            })
            .collect()
    };
    assert_ne!(sa(&a), sa(&b));
    let params = &kv.iter().find(|(k, _)| k == "drillsweep.params").unwrap().1;
    assert!(params.contains("\"xi\":0.005"), "{params}");
    let spec = &kv.iter().find(|(k, _)| k == "drillsweep.spec").unwrap().1;
    assert!(spec.contains("# override: model.xi = 0.005"), "{spec}");
    // A swept parameter cannot be fixed; a bad value is refused by the [model] rule.
    let o = run_in(
        &d,
        &["run", "s.toml", "-q", "-o", "c.parquet", "--set", "w0=4e4"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`axes.w0`"), "{}", stderr(&o));
    let o = run_in(
        &d,
        &["run", "s.toml", "-q", "-o", "c.parquet", "--set", "nope=1"],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown parameter `nope`"),
        "{}",
        stderr(&o)
    );
    assert!(!d.join("c.parquet").exists());
}
