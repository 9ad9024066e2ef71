//! drillsweep's sweep machinery, as a library: specs, settings and the typed plan of
//! each command, grids, one executor for sweeps, lobe diagrams and frontiers, sinks
//! (Parquet with checkpoints, or memory), merging shards, and the I/O toolkit. No
//! flags, terminals or exit codes: the `drillsweep` binary owns those.
//!
//! The pipeline: a [`spec::Spec`] (TOML, every value checked by its [`settings`])
//! gives a typed plan ([`plan::SweepPlan`], [`plan::LobesPlan`],
//! [`plan::FrontierPlan`]); [`sweep::run`], [`lobes::run`] or [`frontier::run`]
//! computes it on an [`exec::Executor`], reporting to an [`observer::Observer`], and
//! hands the batches to a [`sink::Sink`].

pub mod error;
pub mod exec;
pub mod frontier;
pub mod grid;
pub mod io;
pub mod lobes;
pub mod merge;
pub mod observer;
pub mod plan;
pub mod point;
pub mod row;
pub mod settings;
pub mod shard;
pub mod sink;
pub mod spec;
pub mod sweep;

pub use error::{Error, Result};
