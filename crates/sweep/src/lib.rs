//! drillsweep's sweep machinery, as a library: specs, settings and the typed plan of
//! each command, grids, one executor for sweeps, lobe diagrams, frontiers and orbits, sinks
//! (Parquet with checkpoints, or memory), merging shards, and the I/O toolkit. No
//! flags, terminals or exit codes: the `drillsweep` binary owns those.
//!
//! The pipeline: a [`spec::Spec`] (TOML, every value checked by its [`settings`])
//! gives a typed plan ([`plan::SweepPlan`], [`plan::LobesPlan`],
//! [`plan::FrontierPlan`], [`orbits::OrbitsPlan`]); [`sweep::run`], [`lobes::run`],
//! [`frontier::run`] or [`orbits::run`]
//! computes it on an [`exec::Executor`], reporting to an [`observer::Observer`], and
//! hands the batches to a [`sink::Sink`].
//!
//! A stability map of six points, in memory:
//!
//! ```
//! use arrow_array::cast::AsArray;
//! use arrow_array::types::Float64Type;
//! use drillsweep_sweep::{exec::Executor, observer::NoProgress, shard::Shard};
//! use drillsweep_sweep::{sink::MemorySink, spec::Spec, sweep};
//!
//! let plan = Spec::parse(
//!     r#"
//!     name = "doc"
//!     [axes]
//!     w0 = [20e3, 60e3]            # N
//!     omega0 = [4.0, 9.425, 31.4]  # rad/s
//!     modes = 8
//!     [stability]
//!     "#,
//! )?
//! .sweep()?;
//! let exec = Executor::new(Some(1), &NoProgress)?;
//! let mut sink = MemorySink::new();
//! let summary = sweep::run(&plan, Shard::WHOLE, &exec, &mut sink)?;
//! assert_eq!((summary.points, summary.ok), (6, 6));
//! let batch = &sink.batches()[0];
//! let abscissa = batch["spectral_abscissa"].as_primitive::<Float64Type>();
//! let stable = batch["stable"].as_boolean();
//! let tolerance = plan.analyses.stability().map(|s| s.tolerance).unwrap_or_default();
//! for i in 0..batch.num_rows() {
//!     // Stable exactly when no root is right of the line Re = tolerance (1/s).
//!     assert_eq!(stable.value(i), abscissa.value(i) <= tolerance);
//! }
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod columns;
pub mod compare;
pub mod cost;
pub mod error;
pub mod exec;
pub mod frontier;
pub mod grid;
pub mod io;
pub mod lobes;
pub mod merge;
pub mod observer;
pub mod orbits;
pub mod overrides;
pub mod params;
pub mod plan;
pub mod point;
pub mod rig;
pub mod row;
pub mod settings;
pub mod shard;
pub mod sink;
pub mod spec;
pub mod sweep;

pub use error::{Error, Result};
