//! What a run leaves behind, shared by the command line and the service: the record of a run,
//! its JSON summary, the samples CSV, a sweep's rows, the paper's figures and (feature
//! `rerun`) Rerun recordings. Depends on sim-core and the figures crate only.

pub mod csv;
pub mod plots;
pub mod record;
#[cfg(feature = "rerun")]
pub mod rerun;
pub mod rerun_target;
pub mod summary;
pub mod sweep_rows;
