//! `drillsweep lobes`: the stability boundary W0*(Omega0) with its lobes, refined on
//! `det Delta`, in parallel over Omega0, to one Parquet file.

use crate::error::{Error, Result};
use crate::progress::Progress;
use crate::runner::{metadata, Shard};
use crate::sink::write_file;
use crate::spec::Plan;
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use drillsweep_model::boundary::{
    crossings, double_hopf, hopf_points, BoundaryOptions, BoundaryPoint,
};
use drillsweep_model::stability::{StabilityOptions, Workspace};
use drillsweep_model::Galerkin;
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Relative residual a refined boundary point must reach.
pub const RESIDUAL_TOL: f64 = 1e-12;

/// What `lobes` computed.
#[derive(Debug, Clone)]
pub struct LobesSummary {
    /// The file written.
    pub output: PathBuf,
    /// Omega0 values searched.
    pub omega0_values: usize,
    /// Hopf points found.
    pub hopf: usize,
    /// Double Hopf points found.
    pub double_hopf: usize,
    /// Wall time (s).
    pub seconds: f64,
}

/// Every boundary point of the plan's `[lobes]`, in Omega0 order (then W0), with the
/// double Hopf points where two Hopf curves of different lobes cross between
/// neighbouring Omega0 values (there the critical root changes lobe).
pub fn boundary(plan: &Plan, threads: Option<usize>, progress: bool) -> Result<Vec<BoundaryPoint>> {
    let l = plan.lobes.as_ref().ok_or_else(|| Error::Spec {
        path: plan.name.clone(),
        message: "no [lobes] table: `drillsweep lobes` needs one (see the README)".into(),
    })?;
    let g = Arc::new(Galerkin::new(l.modes));
    let opts = BoundaryOptions {
        w0_range: l.w0_range,
        scan: l.scan,
        stability: StabilityOptions {
            tolerance: l.tolerance,
            ..plan.stability.unwrap_or_default()
        },
        residual_tol: RESIDUAL_TOL,
    };
    let pool = crate::runner::pool(threads)?;
    let bar = Progress::new(l.omega0.len() as u64, progress);
    let per: Vec<Vec<BoundaryPoint>> = pool.install(|| {
        l.omega0
            .par_iter()
            .map_init(
                || Workspace::new(l.modes),
                |ws, &om| {
                    let pts = hopf_points(&plan.base, om, &g, ws, &opts);
                    bar.advance(1);
                    pts
                },
            )
            .collect()
    });
    bar.finish();
    let mut out = Vec::new();
    for (i, pts) in per.iter().enumerate() {
        out.extend_from_slice(pts);
        if let Some(next) = per.get(i + 1) {
            for guess in crossings(pts, next) {
                if let Some(dh) = double_hopf(&plan.base, &guess, RESIDUAL_TOL) {
                    out.push(dh);
                }
            }
        }
    }
    out.sort_by(|a, b| a.omega0.total_cmp(&b.omega0).then(a.w0.total_cmp(&b.w0)));
    Ok(out)
}

/// The Arrow batch of boundary points: `omega0`, `w0`, `omega`, `omega2`, `kind`,
/// `direction`, `residual`, `iterations`, `modes`.
pub fn batch(points: &[BoundaryPoint], modes: usize, meta: &[(String, String)]) -> RecordBatch {
    let f = |n: &str, t: DataType, null: bool| Field::new(n, t, null);
    let schema = Arc::new(Schema::new_with_metadata(
        vec![
            f("omega0", DataType::Float64, false),
            f("w0", DataType::Float64, false),
            f("omega", DataType::Float64, false),
            f("omega2", DataType::Float64, true),
            f("kind", DataType::Utf8, false),
            f("direction", DataType::Utf8, false),
            f("residual", DataType::Float64, false),
            f("iterations", DataType::UInt32, false),
            f("modes", DataType::UInt32, false),
        ],
        meta.iter()
            .cloned()
            .collect::<std::collections::HashMap<_, _>>(),
    ));
    let cols: Vec<ArrayRef> = vec![
        Arc::new(Float64Array::from_iter_values(
            points.iter().map(|p| p.omega0),
        )),
        Arc::new(Float64Array::from_iter_values(points.iter().map(|p| p.w0))),
        Arc::new(Float64Array::from_iter_values(
            points.iter().map(|p| p.omega),
        )),
        Arc::new(
            points
                .iter()
                .map(|p| (!p.omega2.is_nan()).then_some(p.omega2))
                .collect::<Float64Array>(),
        ),
        Arc::new(StringArray::from_iter_values(
            points.iter().map(|p| p.kind.as_str()),
        )),
        Arc::new(StringArray::from_iter_values(
            points.iter().map(|p| p.direction.as_str()),
        )),
        Arc::new(Float64Array::from_iter_values(
            points.iter().map(|p| p.residual),
        )),
        Arc::new(UInt32Array::from_iter_values(
            points.iter().map(|p| p.iterations),
        )),
        Arc::new(UInt32Array::from_iter_values(
            points.iter().map(|_| modes as u32),
        )),
    ];
    RecordBatch::try_new(schema, cols).expect("columns match the schema")
}

/// Runs `[lobes]` and writes the boundary to `output` (default: the plan's path).
pub fn run(
    plan: &Plan,
    output: Option<PathBuf>,
    threads: Option<usize>,
    progress: bool,
) -> Result<LobesSummary> {
    let t = Instant::now();
    let pts = boundary(plan, threads, progress)?;
    let l = plan.lobes.as_ref().expect("checked by boundary");
    let output = output.unwrap_or_else(|| plan.output.clone());
    let meta = metadata(plan, Shard::WHOLE);
    let b = batch(&pts, l.modes, &meta);
    write_file(&output, b.schema(), &meta, &[b])?;
    let dh = pts
        .iter()
        .filter(|p| p.kind.as_str() == "double_hopf")
        .count();
    Ok(LobesSummary {
        output,
        omega0_values: l.omega0.len(),
        hopf: pts.len() - dh,
        double_hopf: dh,
        seconds: t.elapsed().as_secs_f64(),
    })
}
