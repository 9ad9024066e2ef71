//! The trajectory file of a simulation: one Parquet row per sample, columns `t` (s),
//! one per state variable (`x, v, theta, w, a1, b1..b{N-1}`, SI units), `phase`
//! (`cutting` / `interrupted`), `chip` (m) and `bit_speed` (rad/s). The file's
//! key-value metadata holds the parameters, the run settings, its outcome, its events
//! (`drillsweep.events`) and the unit of every column (`drillsweep.units`).
//!
//! The file is written sample by sample ([`TrajectoryWriter`]) in row groups of a
//! bounded size, atomically; its size is checked before the run ([`check_size`]).

use super::metadata::{params_json, Metadata};
use super::parquet::{ParquetFile, RowGroups};
use crate::error::{Error, Result};
use crate::settings::{InvalidSetting, Setting};
use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use drillsweep_model::simulate::{
    state_names, Perturbation, SampleSink, SimEvent, SimOptions, Trajectory,
};
use drillsweep_model::{Params, Phase};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Arc;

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
    /// Every event of the run, in order.
    pub events: &'a [SimEvent],
    /// The rig and `--set` values of the run.
    pub overrides: &'a crate::overrides::Overrides,
}

impl TrajectoryRun<'_> {
    /// The file's metadata: `drillsweep.params`, `.modes`, `.perturbation`, `.rtol`,
    /// `.method`, `.horizon`, `.sample_dt`, `.outcome`, `.termination`, then
    /// `param.NAME` for every parameter, then `drillsweep.events` (JSON array of
    /// `{"kind", "t"}`, see [`events_json`]) and `drillsweep.units` (JSON object,
    /// column name to unit, see [`units`]); then `drillsweep.until`, `.window`,
    /// `.max_steps`, `.kind` (`trajectory`), `.version`, `.git_revision` (when known)
    /// and, with a rig or `--set`, `.overrides`, `.rig` and `.rig_hash`.
    pub fn metadata(&self) -> Metadata {
        use super::metadata::{
            this_revision, GIT_REVISION, KIND, OVERRIDES, RIG, RIG_HASH, THIS_VERSION, VERSION,
        };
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
        m.push("drillsweep.events", events_json(self.events));
        let units: serde_json::Map<String, serde_json::Value> = units(self.modes)
            .into_iter()
            .map(|(k, u)| (k, u.into()))
            .collect();
        m.push(
            "drillsweep.units",
            serde_json::Value::Object(units).to_string(),
        );
        m.push("drillsweep.until", o.until.as_str());
        m.push("drillsweep.window", o.window.to_string());
        m.push("drillsweep.max_steps", o.max_steps.to_string());
        m.push(KIND, super::OutputKind::Trajectory.as_str());
        m.push(VERSION, THIS_VERSION);
        if let Some(rev) = this_revision() {
            m.push(GIT_REVISION, rev);
        }
        if !self.overrides.is_empty() {
            m.push(OVERRIDES, self.overrides.to_json());
        }
        if let Some(r) = &self.overrides.rig {
            m.push(RIG, r.text.clone());
            m.push(RIG_HASH, r.hash.clone());
        }
        m
    }
}

/// The largest trajectory a run may produce: samples times [`bytes_per_sample`]
/// (bytes). The samples are held in memory until the run ends, and the file takes at
/// most about as much on disk.
pub const MAX_TRAJECTORY_BYTES: u64 = 4 << 30;

/// Bytes per sample of an N-mode trajectory (`modes` = N), in memory: `t`, the N + 4
/// state variables, `chip` and `bit_speed` (8 bytes each) and the phase (1 byte).
pub fn bytes_per_sample(modes: usize) -> u64 {
    (modes as u64 + 7) * 8 + 1
}

/// The number of samples of a run over `horizon` (s) sampled every `sample_dt` (s).
pub fn samples_of(horizon: f64, sample_dt: f64) -> u64 {
    // Positive and finite (validated); the cast saturates.
    (horizon / sample_dt).floor() as u64 + 1
}

/// Checks, before the run, that the trajectory of an N-mode run (`modes`) over
/// `horizon` sampled every `sample_dt` stays under [`MAX_TRAJECTORY_BYTES`]; returns
/// the number of samples. The error names `--sample-dt`, the size and the largest
/// rate that fits.
pub fn check_size(horizon: f64, sample_dt: f64, modes: usize) -> Result<u64> {
    let samples = samples_of(horizon, sample_dt);
    let per = bytes_per_sample(modes);
    let bytes = samples.saturating_mul(per);
    if bytes > MAX_TRAJECTORY_BYTES {
        let fits = MAX_TRAJECTORY_BYTES / per;
        // Rounded up in its fourth digit, so that the interval printed fits.
        let dt = horizon / (fits.saturating_sub(1).max(1)) as f64 * 1.001;
        return Err(InvalidSetting::new(
            Setting::SampleDt,
            sample_dt,
            format!(
                "gives {samples} samples over the {horizon} s horizon, {per} bytes each at N = {modes}: {:.3e} bytes, more than the {} GiB limit of a trajectory; sample every {dt:.3e} s or more, or shorten the horizon",
                bytes as f64,
                MAX_TRAJECTORY_BYTES >> 30
            ),
        )
        .into());
    }
    Ok(samples)
}

/// The unit of every column of an N-mode trajectory file (`modes` = N), by name:
/// the value of `drillsweep.units`.
pub fn units(modes: usize) -> Vec<(String, &'static str)> {
    let mut u = vec![("t".to_string(), "s")];
    for name in state_names(modes) {
        let unit = match name.as_str() {
            "v" => "m/s",
            "theta" => "rad",
            "w" => "rad/s",
            _ => "m",
        };
        u.push((name, unit));
    }
    u.push(("phase".into(), "-"));
    u.push(("chip".into(), "m"));
    u.push(("bit_speed".into(), "rad/s"));
    u
}

/// The events of a run as the `drillsweep.events` metadata: a JSON array of
/// `{"kind": "bounce" | "recontact" | "stick", "t": seconds}`, in order (the `events`
/// of `drillsweep simulate --json`).
pub fn events_json(events: &[SimEvent]) -> String {
    let list: Vec<_> = events
        .iter()
        .map(|e| serde_json::json!({ "kind": e.kind.as_str(), "t": e.t }))
        .collect();
    serde_json::Value::Array(list).to_string()
}

/// The schema of an N-mode trajectory file.
fn schema(modes: usize) -> SchemaRef {
    let mut fields = vec![Field::new(crate::columns::T, DataType::Float64, false)];
    fields.extend(
        state_names(modes)
            .iter()
            .map(|n| Field::new(n, DataType::Float64, false)),
    );
    fields.push(Field::new(crate::columns::PHASE, DataType::Utf8, false));
    fields.push(Field::new(crate::columns::CHIP, DataType::Float64, false));
    fields.push(Field::new(
        crate::columns::BIT_SPEED,
        DataType::Float64,
        false,
    ));
    Arc::new(Schema::new(fields))
}

/// Rows per row group of an N-mode trajectory: about 8 MiB of samples, at least 1024
/// rows, so that the writer's memory does not grow with the length of the run.
pub fn rows_per_group(modes: usize) -> usize {
    ((8 << 20) / bytes_per_sample(modes)).max(1024) as usize
}

/// A trajectory file being written, sample by sample, in row groups of
/// [`rows_per_group`] rows: memory holds one row group, whatever the length of the
/// run. The file appears at its path only on [`TrajectoryWriter::finish`]; dropped
/// before, it leaves nothing.
pub struct TrajectoryWriter {
    file: ParquetFile,
    schema: SchemaRef,
    path: PathBuf,
    dim: usize,
    /// `t`, the state variables, `chip`, `bit_speed` of the buffered samples.
    columns: Vec<Vec<f64>>,
    phase: Vec<&'static str>,
    rows: usize,
    samples: u64,
    /// The first failure of a sample handed over as a [`SampleSink`] (which cannot
    /// return one); later samples are dropped and [`TrajectoryWriter::finish`] returns it.
    failed: Option<Error>,
}

impl TrajectoryWriter {
    /// Starts the trajectory file of an N-mode run (`modes` = N) at `path` (creating
    /// its directory if needed).
    pub fn create(path: &Path, modes: usize) -> Result<Self> {
        let schema = schema(modes);
        let file =
            ParquetFile::create(path, schema.clone(), &Metadata::new(), RowGroups::PerWrite)?;
        let rows = rows_per_group(modes);
        let dim = modes + 4;
        Ok(TrajectoryWriter {
            file,
            schema,
            path: path.to_path_buf(),
            dim,
            columns: (0..dim + 3).map(|_| Vec::with_capacity(rows)).collect(),
            phase: Vec::with_capacity(rows),
            rows,
            samples: 0,
            failed: None,
        })
    }

    /// Appends one sample: time `t` (s), the state (N + 4 values, SI), the phase, the
    /// chip (m) and the bit speed (rad/s).
    pub fn push(
        &mut self,
        t: f64,
        state: &[f64],
        phase: Phase,
        chip: f64,
        bit_speed: f64,
    ) -> Result<()> {
        if state.len() != self.dim {
            return Err(Error::damaged(
                &self.path,
                format!(
                    "a sample has {} state values, expected {}",
                    state.len(),
                    self.dim
                ),
            ));
        }
        self.columns[0].push(t);
        for (c, &y) in self.columns[1..=self.dim].iter_mut().zip(state) {
            c.push(y);
        }
        self.columns[self.dim + 1].push(chip);
        self.columns[self.dim + 2].push(bit_speed);
        self.phase.push(phase.as_str());
        self.samples += 1;
        if self.phase.len() >= self.rows {
            self.flush()?;
        }
        Ok(())
    }

    /// Appends every sample of `tr`.
    pub fn push_all(&mut self, tr: &Trajectory) -> Result<()> {
        if tr.dim != self.dim && !tr.is_empty() {
            return Err(Error::damaged(
                &self.path,
                format!("trajectory has dimension {}, expected {}", tr.dim, self.dim),
            ));
        }
        for k in 0..tr.len() {
            self.push(
                tr.t[k],
                tr.sample(k),
                tr.phase[k],
                tr.chip[k],
                tr.bit_speed[k],
            )?;
        }
        Ok(())
    }

    /// Samples written so far.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Writes the buffered samples as one row group.
    fn flush(&mut self) -> Result<()> {
        // Columns in the schema's order: t, the state, phase, chip, bit_speed.
        let chip = self.dim + 1;
        let mut cols: Vec<ArrayRef> = Vec::with_capacity(self.dim + 4);
        for (i, c) in self.columns.iter_mut().enumerate() {
            if i == chip {
                let phase = std::mem::replace(&mut self.phase, Vec::with_capacity(self.rows));
                cols.push(Arc::new(StringArray::from(phase)));
            }
            let values = std::mem::replace(c, Vec::with_capacity(self.rows));
            cols.push(Arc::new(Float64Array::from(values)));
        }
        let batch = RecordBatch::try_new(self.schema.clone(), cols)
            .map_err(|e| Error::arrow(&self.path, e))?;
        self.file.write(&batch)
    }

    /// Writes the last samples and `metadata` (known at the end of the run: the
    /// outcome, the events) and puts the file in place; returns the number of samples.
    pub fn finish(mut self, metadata: &Metadata) -> Result<u64> {
        if let Some(e) = self.failed.take() {
            return Err(e);
        }
        if !self.phase.is_empty() || self.samples == 0 {
            self.flush()?;
        }
        self.file.append_metadata(metadata);
        self.file.finish()?;
        Ok(self.samples)
    }
}

/// The writer as the sink of a run ([`Simulator::run_sampled`]): each sample goes to the
/// file as it is made. A failure to write stops the writing and is returned by
/// [`TrajectoryWriter::finish`].
///
/// [`Simulator::run_sampled`]: drillsweep_model::simulate::Simulator::run_sampled
impl SampleSink for TrajectoryWriter {
    fn start(&mut self, dim: usize) {
        if dim != self.dim && self.failed.is_none() {
            self.failed = Some(Error::damaged(
                &self.path,
                format!("the run has dimension {dim}, the file {}", self.dim),
            ));
        }
    }

    fn push(&mut self, t: f64, state: &[f64], phase: Phase, chip: f64, bit_speed: f64) {
        if self.failed.is_none() {
            if let Err(e) = TrajectoryWriter::push(self, t, state, phase, chip, bit_speed) {
                self.failed = Some(e);
            }
        }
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
    let mut w = TrajectoryWriter::create(path, modes)?;
    w.push_all(tr)?;
    w.finish(metadata).map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::cast::AsArray;
    use arrow_array::types::Float64Type;

    /// A run whose samples stream into the writer as it makes them gives the file, byte
    /// for byte, that the same run collected in memory and written afterwards gives: the
    /// same samples and row groups, with no sample held beyond one row group.
    #[test]
    fn a_streamed_run_writes_the_file_of_the_run_held_in_memory() {
        use drillsweep_model::simulate::Simulator;
        use drillsweep_model::Model;
        let dir = std::env::temp_dir().join(format!("drillsweep-stream-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let modes = 8;
        let params = Params {
            w0: 30e3,
            omega0: 4.0,
            ..Params::default()
        };
        let model = Model::with_modes(params, modes).unwrap();
        let pert = Perturbation::speeds(0.01, 0.0);
        // The run ends at its stick (1.15 s): more than a row group of samples in the
        // first second alone.
        let samples = rows_per_group(modes) * 3 / 2;
        let opts = SimOptions {
            horizon: 3.0,
            sample_dt: Some(1.0 / samples as f64),
            ..SimOptions::default()
        };
        let mut sim = Simulator::new(modes);
        let (held, streamed) = (dir.join("held.parquet"), dir.join("streamed.parquet"));
        let mut tr = Trajectory::default();
        let r1 = sim.run(&model, &pert, &opts, Some(&mut tr)).unwrap();
        let mut w = TrajectoryWriter::create(&held, modes).unwrap();
        w.push_all(&tr).unwrap();
        let meta = Metadata::new();
        w.finish(&meta).unwrap();
        let mut w = TrajectoryWriter::create(&streamed, modes).unwrap();
        let r2 = sim.run_sampled(&model, &pert, &opts, &mut w).unwrap();
        assert_eq!(w.finish(&meta).unwrap(), tr.len() as u64);
        assert_eq!(r1, r2);
        assert!(tr.len() >= samples, "{}", tr.len());
        assert_eq!(
            std::fs::read(&held).unwrap(),
            std::fs::read(&streamed).unwrap()
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn samples_stream_in_bounded_row_groups_and_read_back() {
        let dir = std::env::temp_dir().join(format!("drillsweep-traj-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("a/b/t.parquet");
        let modes = 512;
        let per_group = rows_per_group(modes);
        assert!(per_group as u64 * bytes_per_sample(modes) <= 8 << 20);
        let n = per_group + 7;
        let mut w = TrajectoryWriter::create(&path, modes).unwrap();
        let mut state = vec![0.0; modes + 4];
        for k in 0..n {
            state[0] = k as f64;
            state[modes + 3] = -(k as f64);
            let phase = if k % 2 == 0 {
                Phase::Cutting
            } else {
                Phase::Interrupted
            };
            w.push(k as f64 * 0.5, &state, phase, 1.0, 2.0).unwrap();
        }
        assert!(w.push(0.0, &[1.0], Phase::Cutting, 0.0, 0.0).is_err());
        let mut meta = Metadata::new();
        meta.push("drillsweep.events", "[]");
        assert!(!path.exists(), "the file appears only when finished");
        assert_eq!(w.finish(&meta).unwrap(), n as u64);
        let back = crate::io::read_file(&path).unwrap();
        assert_eq!(back.rows, n);
        let groups: Vec<usize> = back.batches.iter().map(|b| b.num_rows()).collect();
        assert_eq!(groups, vec![per_group, 7]);
        assert_eq!(back.metadata.get("drillsweep.events"), Some("[]"));
        let last = &back.batches[1];
        let x = last["x"].as_primitive::<Float64Type>();
        let b = last[format!("b{}", modes - 1).as_str()].as_primitive::<Float64Type>();
        assert_eq!(x.value(6), (n - 1) as f64);
        assert_eq!(b.value(6), -((n - 1) as f64));
        assert_eq!(
            last["t"].as_primitive::<Float64Type>().value(0),
            per_group as f64 * 0.5
        );
        let phase = back.batches[0]["phase"].as_string::<i32>();
        assert_eq!((phase.value(0), phase.value(1)), ("cutting", "interrupted"));
        assert_eq!(last["chip"].as_primitive::<Float64Type>().value(0), 1.0);
        assert_eq!(
            last["bit_speed"].as_primitive::<Float64Type>().value(0),
            2.0
        );
        // Dropped before finishing: nothing is left.
        let other = dir.join("a/b/u.parquet");
        let mut w = TrajectoryWriter::create(&other, 4).unwrap();
        w.push(0.0, &[0.0; 8], Phase::Cutting, 0.0, 1.0).unwrap();
        drop(w);
        assert!(!other.exists() && !crate::io::tmp_path(&other).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_size_limit_counts_the_modes() {
        // 1e7 samples: fine at N = 16 (1.85 GB), too much at N = 512 (41.5 GB).
        assert_eq!(check_size(100.0, 1e-5, 16).unwrap(), 10_000_001);
        let e = check_size(100.0, 1e-5, 512).unwrap_err().to_string();
        assert!(e.contains("N = 512") && e.contains("4 GiB"), "{e}");
        // The interval it proposes fits.
        let dt: f64 = e
            .split("sample every ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .unwrap()
            .parse()
            .unwrap();
        assert!(check_size(100.0, dt, 512).is_ok());
        assert_eq!(bytes_per_sample(16), 185);
        assert_eq!(samples_of(1.0, 0.01), 101);
    }

    #[test]
    fn every_column_has_a_unit_and_events_are_json() {
        let u = units(3);
        let names: Vec<&str> = u.iter().map(|(n, _)| n.as_str()).collect();
        let fields: Vec<String> = schema(3)
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        assert_eq!(names, fields);
        use drillsweep_model::simulate::EventKind;
        let events = [
            SimEvent {
                kind: EventKind::Bounce,
                t: 0.858143,
            },
            SimEvent {
                kind: EventKind::Stick,
                t: 2.5,
            },
        ];
        assert_eq!(
            events_json(&events),
            r#"[{"kind":"bounce","t":0.858143},{"kind":"stick","t":2.5}]"#
        );
    }
}
