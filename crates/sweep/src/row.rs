//! One result row per grid point, and the Arrow schema and batches built from rows.
//!
//! The columns are a contract (docs/columns.md, "Parquet schema"): `point_id`, `modes`,
//! `w0`, `omega0` and every other swept parameter, `status`, `message`, `d0`, `phi_s`,
//! `tau0`; with stability `stable`, `n_unstable`, `spectral_abscissa`, `rightmost_re`,
//! `rightmost_im`, `rightmost_kind`, `rightmost_error`, `stability_status`,
//! `n_verified`, `n_spurious`, `n_unstable_exact`, `certified`; with simulation
//! `outcome`, `first_bounce`, `first_stick`, `n_events`, `n_bounces`, `termination`,
//! `steps`, `rejected_steps`, `rhs_calls`, `t_end`, and the long-run statistics of the
//! analysis window `n_bounce`, `n_stick`, `stick_fraction`, `air_fraction`,
//! `severity`, `peak_speed_ratio`, `regime`, `decay_rate` (null for `until =
//! "first_stick"`). Each group of columns is one list
//! (`Column`: the field and how to fill it from rows), so a column is added in one
//! place.

use crate::io::Metadata;
use crate::plan::{Study, SweepPlan};
use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{ArrowError, DataType, Field, Schema, SchemaRef};
use drillsweep_model::Params;
use std::sync::Arc;

/// What happened at a point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// Every requested analysis ran to a verdict.
    Ok,
    /// The point's parameters are invalid (e.g. `W0 <= F_f`); `message` says why.
    InvalidParams,
    /// A numerical failure; `message` says which, and the columns hold what is known.
    Failed,
}

impl Status {
    /// The label in the `status` column.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::InvalidParams => "invalid_params",
            Status::Failed => "failed",
        }
    }
}

/// The stability columns of a row.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StabilityCols {
    /// `converged`, `uncertified`, `eigen_no_convergence` or `no_verified_root`.
    pub status: &'static str,
    /// Verdict (null without one).
    pub stable: Option<bool>,
    /// Roots with Re > tolerance, by the exact count (null without a verdict).
    pub n_unstable: Option<u32>,
    /// Roots with Re > tolerance by the argument principle (null when the count failed).
    pub n_unstable_exact: Option<u32>,
    /// Whether the reported roots account for every root the count finds.
    pub certified: bool,
    /// Largest verified real part (1/s).
    pub spectral_abscissa: Option<f64>,
    /// Rightmost verified root, real part (1/s).
    pub rightmost_re: Option<f64>,
    /// Rightmost verified root, imaginary part (rad/s).
    pub rightmost_im: Option<f64>,
    /// Its kind.
    pub rightmost_kind: Option<&'static str>,
    /// Its error (1/s).
    pub rightmost_error: Option<f64>,
    /// Number of verified roots.
    pub n_verified: u32,
    /// Number of spurious roots.
    pub n_spurious: u32,
}

/// The simulation columns of a row.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SimulationCols {
    /// `bounce_first`, `stick_first`, `none` or `failed`.
    pub outcome: &'static str,
    /// Time of the first bounce (s).
    pub first_bounce: Option<f64>,
    /// Time of the first stick (s).
    pub first_stick: Option<f64>,
    /// Number of events.
    pub n_events: u32,
    /// Number of bounces.
    pub n_bounces: u32,
    /// How the run ended.
    pub termination: &'static str,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations.
    pub rhs_calls: u64,
    /// Time reached (s).
    pub t_end: f64,
    /// The long-run statistics of the analysis window, for runs to the horizon.
    pub long_run: Option<drillsweep_model::simulate::LongRun>,
}

/// One row: a grid point's results. The axis values are not stored: they follow from
/// `point_id` and the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The point's position in grid order.
    pub point_id: u64,
    /// What happened.
    pub status: Status,
    /// Why, when the status is not `ok`.
    pub message: Option<String>,
    /// Steady depth of cut (m), `phi_s` (rad) and `tau0` (s); null for invalid params.
    pub steady: Option<(f64, f64, f64)>,
    /// Stability columns, when stability is on.
    pub stability: Option<StabilityCols>,
    /// Simulation columns, when simulation is on.
    pub simulation: Option<SimulationCols>,
}

/// One column of a sweep file: its field, and how its array is made from rows.
#[derive(Debug, Clone)]
struct Column {
    field: Field,
    build: fn(&[Row]) -> ArrayRef,
}

fn column(name: &str, ty: DataType, build: fn(&[Row]) -> ArrayRef) -> Column {
    Column {
        field: Field::new(name, ty, true),
        build,
    }
}

fn f64s(rows: &[Row], f: impl Fn(&Row) -> Option<f64>) -> ArrayRef {
    Arc::new(rows.iter().map(f).collect::<Float64Array>())
}

fn u32s(rows: &[Row], f: impl Fn(&Row) -> Option<u32>) -> ArrayRef {
    Arc::new(rows.iter().map(f).collect::<UInt32Array>())
}

fn u64s(rows: &[Row], f: impl Fn(&Row) -> Option<u64>) -> ArrayRef {
    Arc::new(rows.iter().map(f).collect::<UInt64Array>())
}

fn bools(rows: &[Row], f: impl Fn(&Row) -> Option<bool>) -> ArrayRef {
    Arc::new(rows.iter().map(f).collect::<BooleanArray>())
}

fn strs<'a>(rows: &'a [Row], f: impl Fn(&'a Row) -> Option<&'a str>) -> ArrayRef {
    Arc::new(rows.iter().map(f).collect::<StringArray>())
}

/// `message`, `d0`, `phi_s`, `tau0` (after the required `status`).
fn point_columns() -> Vec<Column> {
    use DataType::*;
    vec![
        column("message", Utf8, |r| strs(r, |r| r.message.as_deref())),
        column("d0", Float64, |r| f64s(r, |r| r.steady.map(|s| s.0))),
        column("phi_s", Float64, |r| f64s(r, |r| r.steady.map(|s| s.1))),
        column("tau0", Float64, |r| f64s(r, |r| r.steady.map(|s| s.2))),
    ]
}

/// The stability columns.
fn stability_columns() -> Vec<Column> {
    use DataType::*;
    fn st(r: &Row) -> Option<StabilityCols> {
        r.stability
    }
    vec![
        column(crate::columns::STABLE, Boolean, |r| {
            bools(r, |r| st(r)?.stable)
        }),
        column("n_unstable", UInt32, |r| u32s(r, |r| st(r)?.n_unstable)),
        column(crate::columns::SPECTRAL_ABSCISSA, Float64, |r| {
            f64s(r, |r| st(r)?.spectral_abscissa)
        }),
        column(crate::columns::RIGHTMOST_RE, Float64, |r| {
            f64s(r, |r| st(r)?.rightmost_re)
        }),
        column("rightmost_im", Float64, |r| {
            f64s(r, |r| st(r)?.rightmost_im)
        }),
        column("rightmost_kind", Utf8, |r| {
            strs(r, |r| st(r)?.rightmost_kind)
        }),
        column(crate::columns::RIGHTMOST_ERROR, Float64, |r| {
            f64s(r, |r| st(r)?.rightmost_error)
        }),
        column("stability_status", Utf8, |r| {
            strs(r, |r| Some(st(r)?.status))
        }),
        column("n_verified", UInt32, |r| {
            u32s(r, |r| Some(st(r)?.n_verified))
        }),
        column("n_spurious", UInt32, |r| {
            u32s(r, |r| Some(st(r)?.n_spurious))
        }),
        column("n_unstable_exact", UInt32, |r| {
            u32s(r, |r| st(r)?.n_unstable_exact)
        }),
        column("certified", Boolean, |r| {
            bools(r, |r| Some(st(r)?.certified))
        }),
    ]
}

/// The simulation columns.
fn simulation_columns() -> Vec<Column> {
    use DataType::*;
    fn sim(r: &Row) -> Option<SimulationCols> {
        r.simulation
    }
    fn lr(r: &Row) -> Option<drillsweep_model::simulate::LongRun> {
        r.simulation?.long_run
    }
    vec![
        column(crate::columns::OUTCOME, Utf8, |r| {
            strs(r, |r| Some(sim(r)?.outcome))
        }),
        column("first_bounce", Float64, |r| {
            f64s(r, |r| sim(r)?.first_bounce)
        }),
        column("first_stick", Float64, |r| f64s(r, |r| sim(r)?.first_stick)),
        column("n_events", UInt32, |r| u32s(r, |r| Some(sim(r)?.n_events))),
        column("n_bounces", UInt32, |r| {
            u32s(r, |r| Some(sim(r)?.n_bounces))
        }),
        column("termination", Utf8, |r| {
            strs(r, |r| Some(sim(r)?.termination))
        }),
        column("steps", UInt64, |r| u64s(r, |r| Some(sim(r)?.steps))),
        column("rejected_steps", UInt64, |r| {
            u64s(r, |r| Some(sim(r)?.rejected_steps))
        }),
        column("rhs_calls", UInt64, |r| {
            u64s(r, |r| Some(sim(r)?.rhs_calls))
        }),
        column("t_end", Float64, |r| f64s(r, |r| Some(sim(r)?.t_end))),
        column("n_bounce", UInt32, |r| u32s(r, |r| Some(lr(r)?.n_bounce))),
        column("n_stick", UInt32, |r| u32s(r, |r| Some(lr(r)?.n_stick))),
        column("stick_fraction", Float64, |r| {
            f64s(r, |r| Some(lr(r)?.stick_fraction))
        }),
        column("air_fraction", Float64, |r| {
            f64s(r, |r| Some(lr(r)?.air_fraction))
        }),
        column(crate::columns::SEVERITY, Float64, |r| {
            f64s(r, |r| Some(lr(r)?.severity))
        }),
        column("peak_speed_ratio", Float64, |r| {
            f64s(r, |r| Some(lr(r)?.peak_speed_ratio))
        }),
        column(crate::columns::REGIME, Utf8, |r| {
            strs(r, |r| Some(lr(r)?.regime?.as_str()))
        }),
        column("decay_rate", Float64, |r| f64s(r, |r| lr(r)?.decay_rate)),
    ]
}

/// The columns of a sweep's output, and how to fill them.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The Arrow schema, with the file metadata.
    pub schema: SchemaRef,
    params: Vec<&'static str>,
    columns: Vec<Column>,
}

impl Layout {
    /// The layout of `plan`'s output, with `metadata` in the Arrow schema. Required
    /// columns come first: `point_id`, `modes`, the parameters (`w0`, `omega0` and
    /// every other swept one, in the order of [`Params::NAMES`]) and `status`.
    pub fn new(plan: &SweepPlan, metadata: &Metadata) -> Self {
        let mut params: Vec<&'static str> = plan.study.grid.axis_names();
        for always in [crate::columns::W0, crate::columns::OMEGA0] {
            if !params.contains(&always) {
                params.push(always);
            }
        }
        params.sort_by_key(|n| Params::NAMES.iter().position(|x| x == n));
        let mut columns = point_columns();
        if plan.analyses.stability().is_some() {
            columns.extend(stability_columns());
        }
        if plan.analyses.simulation().is_some() {
            columns.extend(simulation_columns());
        }
        let required = |n: &str, t: DataType| Field::new(n, t, false);
        let mut fields = vec![
            required("point_id", DataType::UInt64),
            required(crate::columns::MODES, DataType::UInt32),
        ];
        fields.extend(params.iter().map(|p| required(p, DataType::Float64)));
        fields.push(required(crate::columns::STATUS, DataType::Utf8));
        fields.extend(columns.iter().map(|c| c.field.clone()));
        Layout {
            schema: Arc::new(Schema::new_with_metadata(fields, metadata.to_map())),
            params,
            columns,
        }
    }

    /// An Arrow batch of `rows` (in order), with the axis values of `study`'s grid.
    pub fn batch(&self, rows: &[Row], study: &Study) -> Result<RecordBatch, ArrowError> {
        let points: Vec<_> = rows
            .iter()
            .map(|r| study.grid.point(r.point_id, &study.base))
            .collect();
        let mut cols: Vec<ArrayRef> = Vec::with_capacity(self.schema.fields().len());
        cols.push(Arc::new(UInt64Array::from_iter_values(
            rows.iter().map(|r| r.point_id),
        )));
        cols.push(Arc::new(UInt32Array::from_iter_values(
            points.iter().map(|p| p.modes as u32),
        )));
        for name in &self.params {
            cols.push(Arc::new(Float64Array::from_iter_values(
                points
                    .iter()
                    .map(|p| p.params.get(name).unwrap_or(f64::NAN)),
            )));
        }
        cols.push(Arc::new(StringArray::from_iter_values(
            rows.iter().map(|r| r.status.as_str()),
        )));
        cols.extend(self.columns.iter().map(|c| (c.build)(rows)));
        RecordBatch::try_new(self.schema.clone(), cols)
    }
}
