//! `sweeps/ci-small.toml` end-to-end through the binary: stability and
//! simulation columns, invalid points as rows, metadata.

use crate::common::*;
use arrow_array::cast::AsArray;
use arrow_array::Array;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

#[test]
fn ci_small_spec_runs_end_to_end() {
    let d = scratch("ci_small");
    let spec = root().join("sweeps/ci-small.toml");
    let o = run_in(
        &d,
        &["run", spec.to_str().unwrap(), "-q", "-o", "ci.parquet"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let f = std::fs::File::open(d.join("ci.parquet")).unwrap();
    let b = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let batches: Vec<_> = b.build().unwrap().collect::<Result<_, _>>().unwrap();
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 24);
    let (mut bounce, mut none, mut invalid) = (0, 0, 0);
    for b in &batches {
        let st = b.column_by_name("status").unwrap().as_string::<i32>();
        let out = b.column_by_name("outcome").unwrap().as_string::<i32>();
        let fb = b.column_by_name("first_bounce").unwrap();
        let steps = b.column_by_name("steps").unwrap();
        let stable = b.column_by_name("stable").unwrap().as_boolean();
        for i in 0..b.num_rows() {
            match st.value(i) {
                "invalid_params" => {
                    invalid += 1;
                    assert!(out.is_null(i) && stable.is_null(i));
                }
                "ok" => {
                    assert!(!steps.is_null(i));
                    match out.value(i) {
                        "bounce_first" => {
                            bounce += 1;
                            assert!(!fb.is_null(i));
                            // Bounce first at a point the linear analysis calls unstable.
                            assert!(!stable.value(i));
                        }
                        "none" => {
                            none += 1;
                            assert!(fb.is_null(i));
                        }
                        other => panic!("unexpected outcome {other}"),
                    }
                }
                other => panic!("unexpected status {other}"),
            }
        }
    }
    assert_eq!(invalid, 6);
    assert!(bounce >= 6, "{bounce}");
    assert!(none >= 6, "{none}");
}
