//! What a run leaves behind, shared by the command line and the service. The record of a run,
//! its JSON summary, the samples CSV and a sweep's rows are the pure `grasplab-outputs` crate's
//! (re-exported here at their old paths; the wasm bindings use the same code); here are the
//! paper's figures, a sweep's picture and (feature `rerun`) Rerun recordings. Depends on sim-core,
//! `grasplab-outputs` and the figures crate only.

pub use grasplab_outputs::{csv, equilibrium, record, summary, sweep_rows, sweep_shards};
#[cfg(feature = "parquet")]
pub mod parquet;
pub mod plots;
#[cfg(feature = "rerun")]
pub mod rerun;
pub mod rerun_target;
pub mod sweep_plot;
