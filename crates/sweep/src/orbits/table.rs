//! The columns of an orbits file: one row per orbit of every branch.

use super::BranchRun;
use crate::io::Metadata;
use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{ArrowError, DataType, Field, Schema, SchemaRef};
use drillsweep_model::criticality::HopfCriticality;
use drillsweep_model::orbit::Orbit;
use drillsweep_model::Parameter;
use std::sync::Arc;

/// The schema of an orbits file. Per orbit: `omega0` (rad/s), `w0` (N), `period` (s),
/// `amp_x` (m), `amp_w` (rad/s), `min_chip` (-, of `c0`), `min_speed` (-, of Omega0),
/// `floquet_max` (-), `stable`, `n_unstable`, `special`, `phases`, `residual` (-),
/// `trivial_error` (-); per branch, on each of its rows: `branch` (its index in the
/// file), `point` (the row's index in the branch), `modes`, `hopf_w0` (the exact W0*
/// it started from, N), `hopf_omega` (rad/s), `hopf_kind`, `hopf_on_boundary`,
/// `criticality`, `l1_w`
/// (s^2), `k_w` (rad^2 s^-2 N^-1) and `end` (why the branch ended); the work of each
/// row: `newton_iterations` and `steps`; then per orbit `stick_fraction` and
/// `interrupted_fraction` (-, of the period: the time stuck and out of contact).
///
/// A branch in a parameter other than W0 adds, at the end: `parameter` (its name),
/// `value` (the row's value of it, in its unit) and `hopf_value` (the exact Hopf value
/// the branch started from); `w0` and `hopf_w0` are then the W0 of the branch (and
/// `omega0` varies along a branch in Omega0).
pub fn schema(meta: &Metadata, parameter: Parameter) -> SchemaRef {
    let f = |n: &str, t: DataType, null: bool| Field::new(n, t, null);
    use DataType::{Boolean, Float64, UInt32, UInt64, Utf8};
    let mut fields = vec![
        f(crate::columns::OMEGA0, Float64, false),
        f(crate::columns::W0, Float64, false),
        f(crate::columns::PERIOD, Float64, false),
        f(crate::columns::AMP_X, Float64, false),
        f(crate::columns::AMP_W, Float64, false),
        f(crate::columns::MIN_CHIP, Float64, false),
        f(crate::columns::MIN_SPEED, Float64, false),
        f(crate::columns::FLOQUET_MAX, Float64, false),
        f(crate::columns::STABLE, Boolean, false),
        f("n_unstable", UInt32, false),
        f(crate::columns::SPECIAL, Utf8, false),
        f("phases", Utf8, false),
        f("residual", Float64, false),
        f("trivial_error", Float64, false),
        f(crate::columns::BRANCH, UInt32, false),
        f("point", UInt32, false),
        f(crate::columns::MODES, UInt32, false),
        f("hopf_w0", Float64, false),
        f("hopf_omega", Float64, false),
        f("hopf_kind", Utf8, false),
        f(crate::columns::HOPF_ON_BOUNDARY, Boolean, true),
        f(crate::columns::CRITICALITY, Utf8, true),
        f("l1_w", Float64, true),
        f("k_w", Float64, true),
        f("end", Utf8, false),
        f("newton_iterations", UInt32, false),
        f("steps", UInt64, false),
        f("stick_fraction", Float64, false),
        f("interrupted_fraction", Float64, false),
    ];
    if parameter != Parameter::W0 {
        fields.extend([
            f(crate::columns::PARAMETER, Utf8, false),
            f(crate::columns::VALUE, Float64, false),
            f("hopf_value", Float64, false),
        ]);
    }
    Arc::new(Schema::new_with_metadata(fields, meta.to_map()))
}

/// One row: (branch index, point index, the branch, the orbit).
type Row<'a> = (u32, u32, &'a BranchRun, &'a Orbit);

/// The rows of `runs` (`modes` for its column) in `schema`.
pub fn batch(
    runs: &[BranchRun],
    modes: usize,
    schema: SchemaRef,
) -> Result<RecordBatch, ArrowError> {
    let rows: Vec<Row<'_>> = runs
        .iter()
        .enumerate()
        .flat_map(|(b, run)| {
            run.branch
                .rows
                .iter()
                .enumerate()
                .map(move |(k, o)| (b as u32, k as u32, run, o))
        })
        .collect();
    let orbit_f64 = |g: fn(&Orbit) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(rows.iter().map(|r| g(r.3))))
    };
    let run_f64 = |g: fn(&BranchRun) -> Option<f64>| -> ArrayRef {
        Arc::new(rows.iter().map(|r| g(r.2)).collect::<Float64Array>())
    };
    let strs = |g: &dyn Fn(&Row<'_>) -> Option<String>| -> ArrayRef {
        Arc::new(rows.iter().map(g).collect::<StringArray>())
    };
    let u32s = |g: &dyn Fn(&Row<'_>) -> u32| -> ArrayRef {
        Arc::new(UInt32Array::from_iter_values(rows.iter().map(g)))
    };
    fn converged(r: &BranchRun) -> Option<HopfCriticality> {
        let c = r.branch.criticality;
        c.criticality.is_some().then_some(c)
    }
    let mut cols: Vec<ArrayRef> = vec![
        orbit_f64(|o| o.omega0),
        orbit_f64(|o| o.w0),
        orbit_f64(|o| o.period),
        orbit_f64(|o| o.amp_x),
        orbit_f64(|o| o.amp_w),
        orbit_f64(|o| o.min_chip),
        orbit_f64(|o| o.min_speed),
        orbit_f64(|o| o.floquet_max),
        Arc::new(
            rows.iter()
                .map(|r| Some(r.3.stable))
                .collect::<BooleanArray>(),
        ),
        u32s(&|r| r.3.n_unstable),
        strs(&|r| Some(r.3.special.as_str().to_string())),
        strs(&|r| Some(r.3.phases.clone())),
        orbit_f64(|o| o.residual),
        orbit_f64(|o| o.trivial_error),
        u32s(&|r| r.0),
        u32s(&|r| r.1),
        u32s(&|_| modes as u32),
        run_f64(|r| Some(r.hopf.w0)),
        run_f64(|r| Some(r.hopf.omega)),
        strs(&|r| Some(r.2.hopf.kind.as_str().to_string())),
        Arc::new(
            rows.iter()
                .map(|r| r.2.hopf.on_boundary)
                .collect::<BooleanArray>(),
        ),
        strs(&|r| {
            converged(r.2)
                .and_then(|c| c.criticality)
                .map(|c| c.as_str().to_string())
        }),
        run_f64(|r| converged(r).map(|c| c.l1_w)),
        run_f64(|r| converged(r).map(|c| c.k_w)),
        strs(&|r| Some(r.2.branch.end.as_str().to_string())),
        u32s(&|r| r.3.newton_iterations),
        Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| r.3.steps),
        )),
        orbit_f64(|o| o.stick_fraction),
        orbit_f64(|o| o.interrupted_fraction),
    ];
    if schema.column_with_name(crate::columns::PARAMETER).is_some() {
        cols.extend([
            strs(&|r| Some(r.2.parameter.name().to_string())),
            orbit_f64(|o| o.value),
            run_f64(|r| Some(r.hopf.value)),
        ]);
    }
    RecordBatch::try_new(schema, cols)
}
