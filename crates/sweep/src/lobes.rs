//! `drillsweep lobes`: the exact lobe diagram of a `[lobes]` table (every Hopf curve in
//! closed form, [`drillsweep_model::lobes`]), with each point's kind, direction and
//! whether it is on the stability boundary (the exact count), and the double Hopf
//! points where lobes cross. The points are evaluated by the [`Executor`]; the rows do
//! not depend on the number of threads.

use crate::error::{Error, Result};
use crate::exec::Executor;
use crate::io::Metadata;
use crate::plan::LobesPlan;
use crate::settings::CriticalityScope;
use crate::shard::Shard;
use crate::sink::Sink;
use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array};
use arrow_schema::{ArrowError, DataType, Field, Schema, SchemaRef};
use drillsweep_model::boundary::{BoundaryPoint, Direction, PointKind};
use drillsweep_model::charmat::{CharMatrix, C64};
use drillsweep_model::count::{count_right_of, CountStats};
use drillsweep_model::criticality::{
    hopf_criticality, Criticality, CriticalityOptions, CriticalityStatus, HopfCriticality,
};
use drillsweep_model::lobes::{
    crossings, hopf_facts, LobeCrossing, LobeModel, LobeSample, LobeWindow,
};
use drillsweep_model::Galerkin;
use std::sync::Arc;
use std::time::Instant;

/// What `lobes` computed.
#[derive(Debug, Clone, PartialEq)]
pub struct LobesSummary {
    /// The Omega0 range of the diagram (rad/s).
    pub omega0_range: (f64, f64),
    /// Lobes (Hopf curves) that enter the window.
    pub lobes: usize,
    /// Hopf points (curve samples and the points at the listed Omega0 values).
    pub hopf: usize,
    /// Hopf points on the stability boundary.
    pub on_boundary: usize,
    /// Double Hopf points.
    pub double_hopf: usize,
    /// Hopf points on the boundary whose criticality converged, by verdict:
    /// subcritical, supercritical, degenerate.
    pub boundary_criticality: [usize; 3],
    /// Hopf points whose criticality did not converge (a status other than
    /// `converged`).
    pub criticality_failed: usize,
    /// Evaluations of `det Delta` by the exact counts.
    pub evaluations: u64,
    /// Wall time (s).
    pub seconds: f64,
}

/// The smallest and largest of the listed Omega0 values (rad/s).
fn omega0_range(plan: &LobesPlan) -> (f64, f64) {
    let om = &plan.lobes.omega0;
    (
        om.iter().copied().fold(f64::INFINITY, f64::min),
        om.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// One row of a lobes file: the point, and at a Hopf point its criticality for the
/// Galerkin ODE of the plan's N (`None` at a double Hopf point, or when the point's
/// parameters are refused).
pub type LobeRow = (BoundaryPoint, Option<HopfCriticality>);

/// Criticality of the Hopf point `p` for the Galerkin ODE of `galerkin` (module
/// [`drillsweep_model::criticality`]); `None` if its parameters are refused.
fn criticality_of(
    model: &LobeModel,
    galerkin: &Arc<Galerkin>,
    p: &BoundaryPoint,
) -> Option<HopfCriticality> {
    let base = model.params(p.omega0, p.w0);
    hopf_criticality(
        &base,
        galerkin,
        p.omega0,
        p.w0,
        p.omega,
        &CriticalityOptions::default(),
    )
    .ok()
}

/// The Hopf point of lobe `id` at sample `s`: kind, direction and `on_boundary`.
fn hopf_point(model: &LobeModel, tolerance: f64, id: u32, s: LobeSample) -> (BoundaryPoint, u64) {
    let mut st = CountStats::default();
    let f = hopf_facts(model, s.omega0, s.w0, s.omega, tolerance, &mut st);
    let p = BoundaryPoint {
        omega0: s.omega0,
        w0: s.w0,
        omega: s.omega,
        omega2: f64::NAN,
        kind: PointKind::Hopf(f.kind),
        direction: f.direction,
        residual: f.residual,
        iterations: 0,
        lobe: Some(id),
        lobe2: None,
        piece: Some(s.piece),
        on_boundary: f.on_boundary,
    };
    (p, st.evaluations)
}

/// The double Hopf point where two lobes cross, with `on_boundary` by the exact count.
fn double_hopf_point(model: &LobeModel, tolerance: f64, c: &LobeCrossing) -> (BoundaryPoint, u64) {
    let p = model.params(c.at.0, c.at.1);
    let cm = CharMatrix::from_params(&p, &p.derived());
    let residual = cm
        .relative_residual(C64::new(0.0, c.omega.0))
        .max(cm.relative_residual(C64::new(0.0, c.omega.1)));
    let mut st = CountStats::default();
    let on = count_right_of(&cm, tolerance, &mut st)
        .ok()
        .map(|n| n.roots == 0);
    let p = BoundaryPoint {
        omega0: c.at.0,
        w0: c.at.1,
        omega: c.omega.0,
        omega2: c.omega.1,
        kind: PointKind::DoubleHopf,
        direction: Direction::None,
        residual,
        iterations: 0,
        lobe: Some(c.lobes.0),
        lobe2: Some(c.lobes.1),
        piece: None,
        on_boundary: on,
    };
    (p, st.evaluations)
}

/// The closed form of `plan`'s parameter set, its window, and its lobes traced in it
/// (cheap: no count, no criticality).
pub fn traced(plan: &LobesPlan) -> (LobeModel, LobeWindow, Vec<drillsweep_model::lobes::Lobe>) {
    let l = &plan.lobes;
    let win = LobeWindow {
        omega0: omega0_range(plan),
        w0: l.w0_range,
        resolution: l.resolution,
    };
    let model = LobeModel::new(&plan.study.base);
    let lobes = model.trace(&win, &l.omega0);
    (model, win, lobes)
}

/// The diagram of `plan`: its rows in Omega0 order (then W0, then omega), and the
/// evaluations of `det Delta` the counts took.
pub fn diagram(plan: &LobesPlan, exec: &Executor) -> (Vec<LobeRow>, u64) {
    let l = &plan.lobes;
    let (lo, hi) = omega0_range(plan);
    let (model, win, lobes) = traced(plan);
    let samples: Vec<(u32, LobeSample)> = lobes
        .iter()
        .flat_map(|lobe| lobe.samples.iter().map(move |s| (lobe.id, *s)))
        .collect();
    let cross = if hi > lo {
        crossings(&model, &lobes, &win)
    } else {
        Vec::new()
    };
    exec.observer()
        .begin("points", (samples.len() + cross.len()) as u64);
    let scratch = exec.scratch::<()>();
    let galerkin = Arc::new(Galerkin::new(l.modes));
    let mut out = exec.map(&scratch, 0..samples.len() as u64, |_, i| {
        let (id, s) = samples[i as usize];
        let (p, evaluations) = hopf_point(&model, l.tolerance, id, s);
        let wanted = match l.criticality {
            CriticalityScope::All => true,
            CriticalityScope::Boundary => p.on_boundary == Some(true),
            CriticalityScope::None => false,
        };
        let c = wanted
            .then(|| criticality_of(&model, &galerkin, &p))
            .flatten();
        ((p, c), evaluations)
    });
    out.extend(exec.map(&scratch, 0..cross.len() as u64, |_, i| {
        let (p, evaluations) = double_hopf_point(&model, l.tolerance, &cross[i as usize]);
        ((p, None), evaluations)
    }));
    exec.observer().end();
    let evaluations = out.iter().map(|p| p.1).sum();
    let mut points: Vec<LobeRow> = out.into_iter().map(|p| p.0).collect();
    points.sort_by(|(a, _), (b, _)| {
        a.omega0
            .total_cmp(&b.omega0)
            .then(a.w0.total_cmp(&b.w0))
            .then(a.omega.total_cmp(&b.omega))
    });
    (points, evaluations)
}

/// The schema of a lobes file: `omega0`, `w0`, `omega`, `omega2`, `kind`, `direction`,
/// `residual`, `iterations`, `modes`, `lobe`, `lobe2`, `piece`, `on_boundary`, and the
/// criticality of each Hopf point for the Galerkin ODE of `modes` (null at double Hopf
/// points and outside `[lobes] criticality`; the numbers null unless
/// `criticality_status` is `converged`):
/// `criticality_status`, `w0_galerkin` (N), `l1` (`s^-1 [z]^-2`), `l1_w` (s^2),
/// `criticality`, `k_w` (rad^2 s^-2 N^-1).
pub fn schema(meta: &Metadata) -> SchemaRef {
    let f = |n: &str, t: DataType, null: bool| Field::new(n, t, null);
    Arc::new(Schema::new_with_metadata(
        vec![
            f(crate::columns::OMEGA0, DataType::Float64, false),
            f(crate::columns::W0, DataType::Float64, false),
            f(crate::columns::OMEGA, DataType::Float64, false),
            f("omega2", DataType::Float64, true),
            f(crate::columns::KIND, DataType::Utf8, false),
            f(crate::columns::DIRECTION, DataType::Utf8, false),
            f("residual", DataType::Float64, false),
            f("iterations", DataType::UInt32, false),
            f(crate::columns::MODES, DataType::UInt32, false),
            f(crate::columns::LOBE, DataType::UInt32, true),
            f("lobe2", DataType::UInt32, true),
            f(crate::columns::PIECE, DataType::UInt32, true),
            f(crate::columns::ON_BOUNDARY, DataType::Boolean, true),
            f("criticality_status", DataType::Utf8, true),
            f("w0_galerkin", DataType::Float64, true),
            f("l1", DataType::Float64, true),
            f("l1_w", DataType::Float64, true),
            f(crate::columns::CRITICALITY, DataType::Utf8, true),
            f("k_w", DataType::Float64, true),
        ],
        meta.to_map(),
    ))
}

/// The Arrow batch of lobe rows (`modes` for its column) in `schema`.
pub fn batch(
    rows: &[LobeRow],
    modes: usize,
    schema: SchemaRef,
) -> std::result::Result<RecordBatch, ArrowError> {
    let points: Vec<BoundaryPoint> = rows.iter().map(|r| r.0).collect();
    let points = &points[..];
    let crit: Vec<Option<&HopfCriticality>> = rows.iter().map(|r| r.1.as_ref()).collect();
    fn converged<'a>(c: &Option<&'a HopfCriticality>) -> Option<&'a HopfCriticality> {
        c.filter(|c| c.status == CriticalityStatus::Converged)
    }
    let crit_f64s = |g: fn(&HopfCriticality) -> f64| -> ArrayRef {
        Arc::new(
            crit.iter()
                .map(|c| converged(c).map(g))
                .collect::<Float64Array>(),
        )
    };
    let f64s = |g: fn(&BoundaryPoint) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(points.iter().map(g)))
    };
    let u32s = |g: fn(&BoundaryPoint) -> Option<u32>| -> ArrayRef {
        Arc::new(points.iter().map(g).collect::<UInt32Array>())
    };
    let strs = |g: fn(&BoundaryPoint) -> &'static str| -> ArrayRef {
        Arc::new(StringArray::from_iter_values(points.iter().map(g)))
    };
    let cols: Vec<ArrayRef> = vec![
        f64s(|p| p.omega0),
        f64s(|p| p.w0),
        f64s(|p| p.omega),
        Arc::new(
            points
                .iter()
                .map(|p| (!p.omega2.is_nan()).then_some(p.omega2))
                .collect::<Float64Array>(),
        ),
        strs(|p| p.kind.as_str()),
        strs(|p| p.direction.as_str()),
        f64s(|p| p.residual),
        Arc::new(UInt32Array::from_iter_values(
            points.iter().map(|p| p.iterations),
        )),
        Arc::new(UInt32Array::from_iter_values(
            points.iter().map(|_| modes as u32),
        )),
        u32s(|p| p.lobe),
        u32s(|p| p.lobe2),
        u32s(|p| p.piece),
        Arc::new(
            points
                .iter()
                .map(|p| p.on_boundary)
                .collect::<BooleanArray>(),
        ),
        Arc::new(
            crit.iter()
                .map(|c| c.map(|c| c.status.as_str()))
                .collect::<StringArray>(),
        ),
        crit_f64s(|c| c.w0),
        crit_f64s(|c| c.l1),
        crit_f64s(|c| c.l1_w),
        Arc::new(
            crit.iter()
                .map(|c| converged(c).and_then(|c| c.criticality).map(|v| v.as_str()))
                .collect::<StringArray>(),
        ),
        crit_f64s(|c| c.k_w),
    ];
    RecordBatch::try_new(schema, cols)
}

/// The file-level metadata of a lobes file: the study's, with `drillsweep.points` the
/// number of Omega0 values (the lobes study has no grid of its own).
pub fn metadata(plan: &LobesPlan) -> Metadata {
    let mut meta = plan.study.metadata(Shard::WHOLE);
    meta.set(
        crate::io::metadata::POINTS,
        plan.lobes.omega0.len().to_string(),
    );
    meta
}

/// Computes the diagram of `plan` on `exec` and writes it to `sink` as one batch.
pub fn run(plan: &LobesPlan, exec: &Executor, sink: &mut dyn Sink) -> Result<LobesSummary> {
    let t = Instant::now();
    let meta = metadata(plan);
    let schema = schema(&meta);
    sink.open(&schema, &meta)?;
    let (rows, evaluations) = diagram(plan, exec);
    let b =
        batch(&rows, plan.lobes.modes, schema).map_err(|e| Error::arrow(&plan.study.output, e))?;
    sink.write(0, &b, false)?;
    sink.finish()?;
    let mut boundary_criticality = [0; 3];
    let mut criticality_failed = 0;
    for (p, c) in &rows {
        // Double Hopf points and points outside `[lobes] criticality` have none.
        let Some(c) = c.as_ref().filter(|_| p.kind != PointKind::DoubleHopf) else {
            continue;
        };
        match c.criticality {
            None => criticality_failed += 1,
            Some(v) if p.on_boundary == Some(true) => {
                boundary_criticality[match v {
                    Criticality::Subcritical => 0,
                    Criticality::Supercritical => 1,
                    Criticality::Degenerate => 2,
                }] += 1
            }
            Some(_) => {}
        }
    }
    let pts: Vec<BoundaryPoint> = rows.iter().map(|r| r.0).collect();
    let double_hopf = pts
        .iter()
        .filter(|p| p.kind == PointKind::DoubleHopf)
        .count();
    let mut ids: Vec<u32> = pts.iter().filter_map(|p| p.lobe).collect();
    ids.sort_unstable();
    ids.dedup();
    Ok(LobesSummary {
        omega0_range: omega0_range(plan),
        lobes: ids.len(),
        hopf: pts.len() - double_hopf,
        on_boundary: pts
            .iter()
            .filter(|p| p.kind != PointKind::DoubleHopf && p.on_boundary == Some(true))
            .count(),
        double_hopf,
        boundary_criticality,
        criticality_failed,
        evaluations,
        seconds: t.elapsed().as_secs_f64(),
    })
}
