//! The `grasplab` application: runs scenarios, reproduces the paper's figures, sweeps parameters and benchmarks, on top of sim-core (which holds all the physics).

pub mod api;
pub mod app;
pub mod bench;
pub mod config;
pub mod csv;
pub mod error;
pub mod job_figures;
pub mod jobs;
pub mod live;
pub mod metrics;
pub mod plots;
pub mod record;
pub mod reproduce;
#[cfg(feature = "rerun")]
pub mod rerun;
pub mod rerun_target;
pub mod store;
pub mod summary;
pub mod sweep;

use anyhow::{Context, Result};
use sim_core::scenario::{Scenario, presets};

/// A scenario from a file path, or a preset by name when no such file exists.
///
/// # Errors
/// Neither a readable file nor a preset, or a file that is not a valid scenario.
pub fn load_scenario(spec: &str) -> Result<Scenario> {
    let path = std::path::Path::new(spec);
    if path.exists() {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {spec}"))?;
        return Scenario::from_json(&text)
            .with_context(|| format!("{spec} is not a valid scenario"));
    }
    presets::get(spec).with_context(|| {
        format!(
            "{spec}: no such file, and no preset of that name (presets: {})",
            presets::names().join(", ")
        )
    })
}
