//! One result row per grid point, and the Arrow schema and batches built from rows.
//!
//! The columns are a contract (see the README's "Parquet schema"): `point_id`, `modes`,
//! `w0`, `omega0` and every other swept parameter, `status`, `message`, `d0`, `phi_s`,
//! `tau0`; with stability `stable`, `n_unstable`, `spectral_abscissa`, `rightmost_re`,
//! `rightmost_im`, `rightmost_kind`, `rightmost_error` (plus `stability_status`,
//! `n_verified`, `n_spurious`, `n_unstable_exact`, `certified`); with simulation `outcome`, `first_bounce`,
//! `first_stick`, `n_events`, `termination`, `steps`, `rhs_calls` (plus
//! `n_bounces`, `rejected_steps`, `t_end`).

use crate::io::Metadata;
use crate::plan::{Study, SweepPlan};
use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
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

/// The columns of a plan's output, and how to fill them.
#[derive(Debug, Clone)]
pub struct Layout {
    /// The Arrow schema, with the metadata.
    pub schema: SchemaRef,
    params: Vec<&'static str>,
    stability: bool,
    simulation: bool,
}

impl Layout {
    /// The layout of `plan`'s output, with `metadata` in the Arrow schema.
    pub fn new(plan: &SweepPlan, metadata: &Metadata) -> Self {
        let mut params: Vec<&'static str> = plan.study.grid.axis_names();
        for always in ["w0", "omega0"] {
            if !params.contains(&always) {
                params.push(always);
            }
        }
        params.sort_by_key(|n| drillsweep_model::Params::NAMES.iter().position(|x| x == n));
        let f = |n: &str, t: DataType, null: bool| Field::new(n, t, null);
        let mut fields = vec![
            f("point_id", DataType::UInt64, false),
            f("modes", DataType::UInt32, false),
        ];
        for p in &params {
            fields.push(f(p, DataType::Float64, false));
        }
        fields.extend([
            f("status", DataType::Utf8, false),
            f("message", DataType::Utf8, true),
            f("d0", DataType::Float64, true),
            f("phi_s", DataType::Float64, true),
            f("tau0", DataType::Float64, true),
        ]);
        let stability = plan.analyses.stability().is_some();
        if stability {
            fields.extend([
                f("stable", DataType::Boolean, true),
                f("n_unstable", DataType::UInt32, true),
                f("spectral_abscissa", DataType::Float64, true),
                f("rightmost_re", DataType::Float64, true),
                f("rightmost_im", DataType::Float64, true),
                f("rightmost_kind", DataType::Utf8, true),
                f("rightmost_error", DataType::Float64, true),
                f("stability_status", DataType::Utf8, true),
                f("n_verified", DataType::UInt32, true),
                f("n_spurious", DataType::UInt32, true),
                f("n_unstable_exact", DataType::UInt32, true),
                f("certified", DataType::Boolean, true),
            ]);
        }
        let simulation = plan.analyses.simulation().is_some();
        if simulation {
            fields.extend([
                f("outcome", DataType::Utf8, true),
                f("first_bounce", DataType::Float64, true),
                f("first_stick", DataType::Float64, true),
                f("n_events", DataType::UInt32, true),
                f("n_bounces", DataType::UInt32, true),
                f("termination", DataType::Utf8, true),
                f("steps", DataType::UInt64, true),
                f("rejected_steps", DataType::UInt64, true),
                f("rhs_calls", DataType::UInt64, true),
                f("t_end", DataType::Float64, true),
            ]);
        }
        Layout {
            schema: Arc::new(Schema::new_with_metadata(fields, metadata.to_map())),
            params,
            stability,
            simulation,
        }
    }

    /// An Arrow batch of `rows` (in order), with the axis values of `study`'s grid.
    pub fn batch(&self, rows: &[Row], study: &Study) -> RecordBatch {
        let mut cols: Vec<ArrayRef> = Vec::with_capacity(self.schema.fields().len());
        let points: Vec<_> = rows
            .iter()
            .map(|r| study.grid.point(r.point_id, &study.base))
            .collect();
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
        cols.push(Arc::new(
            rows.iter()
                .map(|r| r.message.as_deref())
                .collect::<StringArray>(),
        ));
        for k in 0..3 {
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| r.steady.map(|s| [s.0, s.1, s.2][k]))
                    .collect::<Float64Array>(),
            ));
        }
        if self.stability {
            let s = |r: &Row| r.stability;
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).and_then(|s| s.stable))
                    .collect::<BooleanArray>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).and_then(|s| s.n_unstable))
                    .collect::<UInt32Array>(),
            ));
            for get in [
                |s: StabilityCols| s.spectral_abscissa,
                |s: StabilityCols| s.rightmost_re,
                |s: StabilityCols| s.rightmost_im,
            ] {
                cols.push(Arc::new(
                    rows.iter()
                        .map(|r| s(r).and_then(get))
                        .collect::<Float64Array>(),
                ));
            }
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).and_then(|s| s.rightmost_kind))
                    .collect::<StringArray>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).and_then(|s| s.rightmost_error))
                    .collect::<Float64Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).map(|s| s.status))
                    .collect::<StringArray>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).map(|s| s.n_verified))
                    .collect::<UInt32Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).map(|s| s.n_spurious))
                    .collect::<UInt32Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).and_then(|s| s.n_unstable_exact))
                    .collect::<UInt32Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| s(r).map(|s| s.certified))
                    .collect::<BooleanArray>(),
            ));
        }
        if self.simulation {
            let m = |r: &Row| r.simulation;
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).map(|s| s.outcome))
                    .collect::<StringArray>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).and_then(|s| s.first_bounce))
                    .collect::<Float64Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).and_then(|s| s.first_stick))
                    .collect::<Float64Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).map(|s| s.n_events))
                    .collect::<UInt32Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).map(|s| s.n_bounces))
                    .collect::<UInt32Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).map(|s| s.termination))
                    .collect::<StringArray>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).map(|s| s.steps))
                    .collect::<UInt64Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).map(|s| s.rejected_steps))
                    .collect::<UInt64Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).map(|s| s.rhs_calls))
                    .collect::<UInt64Array>(),
            ));
            cols.push(Arc::new(
                rows.iter()
                    .map(|r| m(r).map(|s| s.t_end))
                    .collect::<Float64Array>(),
            ));
        }
        RecordBatch::try_new(self.schema.clone(), cols).expect("columns match the layout's schema")
    }
}
