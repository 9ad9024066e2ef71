//! `drillsweep lobes`: the exact lobe diagram of a `[lobes]` table (every Hopf curve in
//! closed form, [`drillsweep_model::lobes`]), with each point's kind, direction and
//! whether it is on the stability boundary (the exact count), and the double Hopf
//! points where lobes cross, to one Parquet file. The points are evaluated in
//! parallel; the rows do not depend on the number of threads.

use crate::error::Result;
use crate::io::{write_file, Metadata};
use crate::plan::LobesPlan;
use crate::progress::Progress;
use crate::shard::Shard;
use arrow_array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt32Array};
use arrow_schema::{DataType, Field, Schema};
use drillsweep_model::boundary::{BoundaryPoint, Direction, PointKind};
use drillsweep_model::charmat::{CharMatrix, C64};
use drillsweep_model::count::{count_right_of, CountStats};
use drillsweep_model::lobes::{crossings, hopf_facts, LobeModel, LobeWindow};
use rayon::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

/// Relative residual a refined boundary point must reach (the former scan's
/// refinement; the closed-form points are exact to the conditioning of the phase).
pub const RESIDUAL_TOL: f64 = 1e-12;

/// What `lobes` computed.
#[derive(Debug, Clone)]
pub struct LobesSummary {
    /// The file written.
    pub output: PathBuf,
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
    /// Evaluations of `det Delta` by the exact counts.
    pub evaluations: u64,
    /// Wall time (s).
    pub seconds: f64,
}

/// The diagram of `[lobes]`: rows in Omega0 order (then W0), and the counts' work.
pub fn boundary(
    plan: &LobesPlan,
    threads: Option<usize>,
    progress: bool,
) -> Result<(Vec<BoundaryPoint>, u64)> {
    let l = &plan.lobes;
    let lo = l.omega0.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = l.omega0.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let win = LobeWindow {
        omega0: (lo, hi),
        w0: l.w0_range,
        resolution: l.resolution,
    };
    let model = LobeModel::new(&plan.study.base);
    let lobes = model.trace(&win, &l.omega0);
    let jobs: Vec<(u32, drillsweep_model::lobes::LobeSample)> = lobes
        .iter()
        .flat_map(|lobe| lobe.samples.iter().map(move |s| (lobe.id, *s)))
        .collect();
    let cross = if hi > lo {
        crossings(&model, &lobes, &win)
    } else {
        Vec::new()
    };
    let pool = crate::runner::pool(threads)?;
    let bar = Progress::new((jobs.len() + cross.len()) as u64, progress);
    let (mut out, evals): (Vec<BoundaryPoint>, Vec<u64>) = pool.install(|| {
        let hopf = jobs.par_iter().map(|&(id, s)| {
            let mut st = CountStats::default();
            let f = hopf_facts(&model, s.omega0, s.w0, s.omega, l.tolerance, &mut st);
            bar.advance(1);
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
        });
        let dh = cross.par_iter().map(|c| {
            let p = model.params(c.at.0, c.at.1);
            let cm = CharMatrix::from_params(&p, &p.derived());
            let res = cm
                .relative_residual(C64::new(0.0, c.omega.0))
                .max(cm.relative_residual(C64::new(0.0, c.omega.1)));
            let mut st = CountStats::default();
            let on = count_right_of(&cm, l.tolerance, &mut st)
                .ok()
                .map(|n| n.roots == 0);
            bar.advance(1);
            let p = BoundaryPoint {
                omega0: c.at.0,
                w0: c.at.1,
                omega: c.omega.0,
                omega2: c.omega.1,
                kind: PointKind::DoubleHopf,
                direction: Direction::None,
                residual: res,
                iterations: 0,
                lobe: Some(c.lobes.0),
                lobe2: Some(c.lobes.1),
                piece: None,
                on_boundary: on,
            };
            (p, st.evaluations)
        });
        hopf.chain(dh).unzip()
    });
    bar.finish();
    out.sort_by(|a, b| {
        a.omega0
            .total_cmp(&b.omega0)
            .then(a.w0.total_cmp(&b.w0))
            .then(a.omega.total_cmp(&b.omega))
    });
    Ok((out, evals.iter().sum()))
}

/// The Arrow batch of boundary points: `omega0`, `w0`, `omega`, `omega2`, `kind`,
/// `direction`, `residual`, `iterations`, `modes`, `lobe`, `lobe2`, `piece`,
/// `on_boundary`.
pub fn batch(points: &[BoundaryPoint], modes: usize, meta: &Metadata) -> RecordBatch {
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
            f("lobe", DataType::UInt32, true),
            f("lobe2", DataType::UInt32, true),
            f("piece", DataType::UInt32, true),
            f("on_boundary", DataType::Boolean, true),
        ],
        meta.to_map(),
    ));
    let f64s = |g: fn(&BoundaryPoint) -> f64| -> ArrayRef {
        Arc::new(Float64Array::from_iter_values(points.iter().map(g)))
    };
    let u32s = |g: fn(&BoundaryPoint) -> Option<u32>| -> ArrayRef {
        Arc::new(points.iter().map(g).collect::<UInt32Array>())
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
        Arc::new(StringArray::from_iter_values(
            points.iter().map(|p| p.kind.as_str()),
        )),
        Arc::new(StringArray::from_iter_values(
            points.iter().map(|p| p.direction.as_str()),
        )),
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
    ];
    RecordBatch::try_new(schema, cols).expect("columns match the schema")
}

/// Runs `[lobes]` and writes the diagram to `output` (default: the plan's path).
pub fn run(
    plan: &LobesPlan,
    output: Option<PathBuf>,
    threads: Option<usize>,
    progress: bool,
) -> Result<LobesSummary> {
    let t = Instant::now();
    let (pts, evaluations) = boundary(plan, threads, progress)?;
    let l = &plan.lobes;
    let output = output.unwrap_or_else(|| plan.study.output.clone());
    let meta = plan.study.metadata(Shard::WHOLE);
    let b = batch(&pts, l.modes, &meta);
    write_file(&output, b.schema(), &meta, &[b])?;
    let dh = pts
        .iter()
        .filter(|p| p.kind == PointKind::DoubleHopf)
        .count();
    let mut ids: Vec<u32> = pts.iter().filter_map(|p| p.lobe).collect();
    ids.sort_unstable();
    ids.dedup();
    let lo = l.omega0.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = l.omega0.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Ok(LobesSummary {
        output,
        omega0_range: (lo, hi),
        lobes: ids.len(),
        hopf: pts.len() - dh,
        on_boundary: pts
            .iter()
            .filter(|p| p.kind != PointKind::DoubleHopf && p.on_boundary == Some(true))
            .count(),
        double_hopf: dh,
        evaluations,
        seconds: t.elapsed().as_secs_f64(),
    })
}
