//! Parameter sweeps: a base scenario (inline or a preset) and parameters addressed by dotted
//! paths, whose values (numbers, or any JSON: a string, a whole `controller` object) are
//! combined on a grid or by seeded uniform sampling. A [`SweepPlan`] makes run `i` from `i`
//! alone, on demand, re-parsed through its JSON form: no sweep is ever held in memory whole.
//!
//! ```json
//! {
//!   "preset": "fig7_shaping_90",
//!   "parameters": [
//!     { "path": "controller.gamma_s_deg", "values": [0, 45, 90, 140] },
//!     { "path": "initial.object.x_m", "from": 0.0174, "to": 0.0177, "steps": 3 }
//!   ],
//!   "mode": "grid"
//! }
//! ```
//!
//! `"mode": {"random": {"count": 50, "seed": 1}}` draws each parameter uniformly in
//! `[from, to]` (or uniformly among its `values`) instead.
//!
//! A value replaces the whole fragment at its path: `{"path": "controller", "values": [{"law":
//! "tactile", …}, {"law": "shaping", …}]}` sweeps the control law. The path `preset` sweeps the
//! base itself (`"values": ["fig3_shaping_140", "fig7_shaping_90"]`; the sweep then gives
//! neither `base` nor `preset`), and is applied before the other parameters.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::{EditorSchema, Scenario, ScenarioError, json, presets};

mod path;
mod plan;
#[cfg(test)]
mod tests;

pub use plan::SweepPlan;

/// Most runs a sweep may have: a sanity limit (a sweep is never expanded in memory; at about
/// 10 ms a run, 10^9 runs are a thousand cores' month). Servers set their own, lower limit.
pub const MAX_RUNS: usize = 1_000_000_000;

/// The parameter path that sweeps the base scenario among presets.
pub const PRESET_PATH: &str = "preset";

/// A set of runs derived from one scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// The file's JSON Schema, for editors (a URL or path, e.g. `/api/v1/schema/sweep.json`;
    /// any string). Optional; ignored: never written back.
    #[serde(rename = "$schema", default, skip_serializing)]
    pub schema: EditorSchema,
    /// The base scenario, inline. Give exactly one of `base` and `preset`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<Scenario>,
    /// The name of a preset to use as the base (see [`presets::names`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preset: Option<String>,
    /// The swept parameters (at least one).
    pub parameters: Vec<SweepParameter>,
    /// How values are combined. Optional, default `"grid"`.
    #[serde(default)]
    pub mode: SweepMode,
}

/// One swept parameter: its path in the scenario's JSON and its values. Give either `values`
/// (any JSON values), or `from` and `to` (numbers, with `steps` on a grid).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct SweepParameter {
    /// Dotted path with `[i]` indices, e.g. `initial.object.x_m`,
    /// `hand.fingers[0].links[2].length_m`, `controller.sensor.angle_error_deg[0]`. The last
    /// field may be absent from the base (e.g. an optional `friction_coefficient`). `preset`
    /// sweeps the base among the presets.
    pub path: String,
    /// The values, listed: numbers, or any JSON value, which replaces the fragment at `path`
    /// (a string, an object such as a whole `controller`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<Value>>,
    /// Start of the range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<f64>,
    /// End of the range (included).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub to: Option<f64>,
    /// Number of evenly spaced grid values from `from` to `to`, both included (>= 1; 1 gives
    /// `from`). Grid mode only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<usize>,
}

/// How the parameters' values are combined.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SweepMode {
    /// Every combination (the last parameter varies fastest): `"grid"`.
    #[default]
    Grid,
    /// `count` runs, each parameter drawn independently and uniformly, reproducibly from
    /// `seed`: `{"random": {"count": n, "seed": s}}`.
    Random {
        /// Number of runs (1 to [`MAX_RUNS`]).
        count: usize,
        /// Seed of the generator.
        seed: u64,
    },
}

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRun {
    /// Position in the sweep, from 0.
    pub index: usize,
    /// The value given to each parameter, by path.
    pub parameters: Vec<(String, Value)>,
    /// The scenario with those values applied (parsed, not yet built).
    pub scenario: Scenario,
}

impl Sweep {
    /// Parses a sweep file.
    ///
    /// # Errors
    /// [`ScenarioError::Json`] naming the field path (inside `base`, as for a scenario).
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        json::parse(text)
    }

    /// The sweep as pretty JSON.
    pub fn to_json_pretty(&self) -> String {
        json::pretty(&json::to_value(self))
    }

    /// The base scenario: `base`, or the preset named by `preset`.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] at `base` or `preset` when neither or both are given, or the
    /// preset is unknown.
    pub fn base_scenario(&self) -> Result<Scenario, ScenarioError> {
        match (&self.base, &self.preset) {
            (Some(base), None) => Ok(base.clone()),
            (None, Some(name)) => presets::get(name).ok_or_else(|| {
                ScenarioError::invalid(
                    "preset",
                    format!(
                        "unknown preset `{name}`, expected one of {}",
                        presets::names().join(", ")
                    ),
                )
            }),
            (Some(_), Some(_)) => Err(ScenarioError::invalid(
                "preset",
                "base is given too; give exactly one of base and preset",
            )),
            (None, None) => Err(ScenarioError::invalid(
                "base",
                "missing: give base (a scenario) or preset (a preset's name)",
            )),
        }
    }

    /// Checks the sweep and returns its plan, whose runs are made on demand from their index.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming the sweep field (`parameters[0].path`,
    /// `parameters[1].values[2]`, `mode`, …) for a bad path, a bad range, too many runs, or a
    /// listed value that does not make a scenario (with the run it first occurs in).
    pub fn plan(&self) -> Result<SweepPlan, ScenarioError> {
        SweepPlan::new(self)
    }
}
