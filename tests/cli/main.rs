//! End-to-end tests of the built `drillsweep` binary, one test program for all of them:
//! each module drives the real binary through its commands and reads what it writes.
//! One program rather than one per file, because every test program links the Parquet
//! readers: fourteen of them cost minutes of linking and gigabytes of disk in a cold CI.

// Helpers that some modules use and others do not.
#[allow(dead_code)]
mod common;

mod boundaries;
mod certified;
mod ci_small;
mod compare;
mod estimates;
mod fuzz;
mod input_checks;
mod limits_and_messages;
mod orbits;
mod output_files;
mod overwrites;
mod params_check;
mod plot;
mod plot_planes;
mod provenance;
mod python_readers;
mod rigs;
mod shards;
mod signals;
mod simulate;
mod stability;
mod study_axes;
mod sweep_run;
