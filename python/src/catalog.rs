//! What the package describes of itself: the presets, the JSON Schemas of scenario and sweep
//! files (sim-core's, as the service's `/api/v1/schema/*.json`), and the column table
//! (`/api/v1/schema/columns.json`).

use grasplab_outputs::sweep_rows::hand_joints;
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use sim_core::columns::ColumnTable;
use sim_core::scenario::{presets as builtin, schema};

use crate::json::serialize;
use crate::scenario::Scenario;

/// The preset whose hand `columns()` describes by default: the paper's (Table I), as the
/// service's `columns.json`.
const PAPERS_HAND: &str = "fig7_shaping_90";

/// The names of the built-in scenarios (the paper's simulated figures).
#[pyfunction]
pub fn presets() -> Vec<&'static str> {
    builtin::names().to_vec()
}

/// The scenario file of preset `name`, as pretty JSON text.
///
/// # Errors
/// `KeyError` for an unknown name.
#[pyfunction]
pub fn preset_json(name: &str) -> PyResult<String> {
    builtin::get(name)
        .map(|s| s.to_json_pretty())
        .ok_or_else(|| unknown_preset(name))
}

/// The JSON Schema (2020-12) of a scenario file, as a dict (the service's, `$id` included).
#[pyfunction]
pub fn scenario_schema(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    serialize(py, &schema::scenario_schema())
}

/// The JSON Schema (2020-12) of a sweep file, as a dict (the service's, `$id` included).
#[pyfunction]
pub fn sweep_schema(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    serialize(py, &schema::sweep_schema())
}

/// The column table document of `scenario`'s hand (the paper's hand by default).
#[pyfunction]
#[pyo3(signature = (scenario = None))]
pub fn columns<'py>(py: Python<'py>, scenario: Option<&Scenario>) -> PyResult<Bound<'py, PyAny>> {
    let joints = match scenario {
        Some(s) => hand_joints(s.inner()),
        None => hand_joints(&builtin::get(PAPERS_HAND).ok_or_else(|| unknown_preset(PAPERS_HAND))?),
    };
    serialize(py, &ColumnTable::new(joints).document())
}

/// The `KeyError` of an unknown preset, listing the known ones.
pub fn unknown_preset(name: &str) -> PyErr {
    PyKeyError::new_err(format!(
        "no preset `{name}` (presets: {})",
        builtin::names().join(", ")
    ))
}
