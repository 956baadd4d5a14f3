//! The command line's subcommands that are more than a call: `reproduce`, `sweep` (the parallel
//! runner), `sweep plot` (a sweep's picture), `shape import` and `bench`, and how `run` finds its scenario ([`load_scenario`]). `main.rs` parses
//! the flags and prints.

pub mod bench;
pub mod reproduce;
pub mod shape;
pub mod sweep;
pub mod sweep_plot;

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
