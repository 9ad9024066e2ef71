//! The trajectory file of a simulation: one Parquet row per sample, columns `t` (s),
//! one per state variable (`x, v, theta, w, a1, b1..b{N-1}`, SI units), `phase`
//! (`cutting` / `interrupted`), `chip` (m) and `bit_speed` (rad/s). The file's
//! key-value metadata holds the parameters and the run settings.

use super::metadata::{params_json, Metadata};
use super::parquet::{ParquetFile, RowGroups};
use crate::error::{Error, Result};
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use drillsweep_model::simulate::{state_names, Perturbation, SimOptions, Trajectory};
use drillsweep_model::Params;
use serde::Serialize;
use std::path::Path;
use std::sync::Arc;

/// Rows per batch handed to the writer.
const BATCH: usize = 65_536;

/// An initial perturbation as it is recorded: the `perturbation` object of
/// `drillsweep simulate --json` and the `drillsweep.perturbation` metadata of a
/// trajectory file.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PerturbationRecord {
    /// `offsets` or `eigenvector`.
    pub kind: &'static str,
    /// Axial position offset (m); null for an eigenvector start.
    pub dx: Option<f64>,
    /// Axial speed offset (m/s); null for an eigenvector start.
    pub dv: Option<f64>,
    /// Bit speed offset (rad/s); null for an eigenvector start.
    pub dw: Option<f64>,
    /// Eigenvector amplitude relative to c0 (-); null for offsets.
    pub eigenvector: Option<f64>,
}

impl From<&Perturbation> for PerturbationRecord {
    fn from(p: &Perturbation) -> Self {
        match *p {
            Perturbation::Offsets { dx, dv, dw } => PerturbationRecord {
                kind: "offsets",
                dx: Some(dx),
                dv: Some(dv),
                dw: Some(dw),
                eigenvector: None,
            },
            Perturbation::Eigenvector { amplitude } => PerturbationRecord {
                kind: "eigenvector",
                dx: None,
                dv: None,
                dw: None,
                eigenvector: Some(amplitude),
            },
        }
    }
}

/// What a trajectory file records about its run.
#[derive(Debug, Clone, Copy)]
pub struct TrajectoryRun<'a> {
    /// The parameters (SI).
    pub params: &'a Params,
    /// Galerkin modes N.
    pub modes: usize,
    /// The initial perturbation.
    pub perturbation: &'a Perturbation,
    /// The simulation settings (with the sampling interval).
    pub options: &'a SimOptions,
    /// The run's outcome (`bounce_first`, ...).
    pub outcome: &'a str,
    /// How the run ended (`reached_horizon`, ...).
    pub termination: &'a str,
}

impl TrajectoryRun<'_> {
    /// The file's metadata: `drillsweep.params`, `.modes`, `.perturbation`, `.rtol`,
    /// `.method`, `.horizon`, `.sample_dt`, `.outcome`, `.termination`, then
    /// `param.NAME` for every parameter.
    pub fn metadata(&self) -> Metadata {
        let o = self.options;
        let mut m = Metadata::new();
        m.push("drillsweep.params", params_json(self.params));
        m.push("drillsweep.modes", self.modes.to_string());
        m.push(
            "drillsweep.perturbation",
            serde_json::to_string(&PerturbationRecord::from(self.perturbation)).unwrap_or_default(),
        );
        m.push("drillsweep.rtol", o.rtol.to_string());
        m.push("drillsweep.method", o.method.as_str());
        m.push("drillsweep.horizon", o.horizon.to_string());
        m.push(
            "drillsweep.sample_dt",
            o.sample_dt.unwrap_or(0.0).to_string(),
        );
        m.push("drillsweep.outcome", self.outcome);
        m.push("drillsweep.termination", self.termination);
        for (name, value) in self.params.entries() {
            m.push(format!("param.{name}"), value.to_string());
        }
        m
    }
}

/// Writes `tr` (samples of an N-mode run, N = `modes`) to `path` atomically, with
/// `metadata` in the file footer.
pub fn write_trajectory(
    path: &Path,
    tr: &Trajectory,
    modes: usize,
    metadata: &Metadata,
) -> Result<()> {
    let dim = modes + 4;
    if tr.dim != dim && !tr.is_empty() {
        return Err(Error::Damaged {
            path: path.to_path_buf(),
            problem: format!("trajectory has dimension {}, expected {dim}", tr.dim),
        });
    }
    let mut fields = vec![Field::new("t", DataType::Float64, false)];
    fields.extend(
        state_names(modes)
            .iter()
            .map(|n| Field::new(n, DataType::Float64, false)),
    );
    fields.push(Field::new("phase", DataType::Utf8, false));
    fields.push(Field::new("chip", DataType::Float64, false));
    fields.push(Field::new("bit_speed", DataType::Float64, false));
    let schema = Arc::new(Schema::new(fields));
    let mut w = ParquetFile::create(path, schema.clone(), metadata, RowGroups::Default)?;
    let n = tr.len();
    let mut start = 0;
    loop {
        let end = (start + BATCH).min(n);
        let mut cols: Vec<ArrayRef> = Vec::with_capacity(dim + 4);
        cols.push(Arc::new(Float64Array::from(tr.t[start..end].to_vec())));
        for i in 0..dim {
            let c: Vec<f64> = (start..end).map(|k| tr.state[k * dim + i]).collect();
            cols.push(Arc::new(Float64Array::from(c)));
        }
        let ph: Vec<&str> = tr.phase[start..end].iter().map(|p| p.as_str()).collect();
        cols.push(Arc::new(StringArray::from(ph)));
        cols.push(Arc::new(Float64Array::from(tr.chip[start..end].to_vec())));
        cols.push(Arc::new(Float64Array::from(
            tr.bit_speed[start..end].to_vec(),
        )));
        let batch =
            RecordBatch::try_new(schema.clone(), cols).map_err(|e| Error::arrow(path, e))?;
        w.write(&batch)?;
        start = end;
        if start >= n {
            break;
        }
    }
    w.finish()
}
