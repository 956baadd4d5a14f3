//! `run`: a scenario run to its end by `grasplab-outputs`' `record_until` (the CLI's
//! `grasplab run`), returned as the samples column by column (`numpy` `float64` arrays keyed by
//! the column table), the summary of `grasplab run --json` (`Summary::of`, serialized by serde
//! as the CLI does), the health events and the trajectory hash. `equilibrium`: the predicted
//! resting state (`POST /api/v1/equilibrium`'s document).

use std::ops::ControlFlow;

use grasplab_outputs::equilibrium::EquilibriumSummary;
use grasplab_outputs::record::{RunRecord, record_until};
use grasplab_outputs::summary::Summary;
use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sim_core::columns::ColumnTable;
use sim_core::equilibrium::EquilibriumError;

use crate::error::{from_scenario, scenario_error};
use crate::json::serialize;
use crate::scenario::Scenario;

/// Runs `scenario` to its end with the interpreter released, checking for signals (Ctrl-C)
/// after each hundredth of the duration. Returns a dict: `name`, `keys` (the sample columns in
/// table order), `samples` (key → 1-D `float64` array, one value per sample), `summary` (the
/// dict of `grasplab run --json`), `trajectory_hash` (16 hex digits, as the summary's).
///
/// # Errors
/// `ScenarioError` for a scenario that does not start; `KeyboardInterrupt` (or the signal
/// handler's exception) when interrupted.
#[pyfunction]
pub fn run<'py>(py: Python<'py>, scenario: &Scenario) -> PyResult<Bound<'py, PyDict>> {
    let scenario = scenario.inner().clone();
    let record =
        py.detach(move || -> PyResult<RunRecord> {
            let sim = scenario
                .build()
                .and_then(sim_core::scenario::BuiltScenario::start)
                .map_err(|e| from_scenario(&e))?;
            let flow = record_until(&scenario.name, sim, &mut |_| match Python::attach(|py| {
                py.check_signals()
            }) {
                Ok(()) => ControlFlow::Continue(()),
                Err(interrupted) => ControlFlow::Break(interrupted),
            });
            match flow {
                ControlFlow::Continue(record) => Ok(record),
                ControlFlow::Break(interrupted) => Err(interrupted),
            }
        })?;
    let summary = Summary::of(&record);
    let table = ColumnTable::new(record.n_joints);
    let keys: Vec<&str> = table.samples().iter().map(|c| c.key.as_str()).collect();
    let n = record.samples.len();
    let values = py.detach(|| table.sample_columns(&record.samples));
    // One buffer, `(columns, samples)`; each key's array is a row of it (a view, no copy).
    let buffer = values.into_pyarray(py).reshape([keys.len(), n])?;
    let samples = PyDict::new(py);
    for (i, key) in keys.iter().enumerate() {
        samples.set_item(key, buffer.as_any().get_item(i)?)?;
    }
    let out = PyDict::new(py);
    out.set_item("name", &record.name)?;
    out.set_item("keys", keys)?;
    out.set_item("samples", samples)?;
    out.set_item("trajectory_hash", summary.trajectory_hash.clone())?;
    out.set_item("summary", serialize(py, &summary)?)?;
    Ok(out)
}

/// The predicted equilibrium of `scenario` (shaping controller): a dict with `final` (the
/// summary's `final` keys at rest), `equilibrium` (section III-A's checks) and `solver`, the
/// document of `POST /api/v1/equilibrium`.
///
/// # Errors
/// `ScenarioError` at `controller.law` when the law is not the shaping controller, at `.` when
/// no equilibrium is found.
#[pyfunction]
pub fn equilibrium<'py>(py: Python<'py>, scenario: &Scenario) -> PyResult<Bound<'py, PyAny>> {
    let scenario = scenario.inner().clone();
    let summary = py.detach(move || -> PyResult<EquilibriumSummary> {
        let built = scenario.build().map_err(|e| from_scenario(&e))?;
        EquilibriumSummary::predict(&built).map_err(|e| match e {
            EquilibriumError::NotShaping { .. } => scenario_error("controller.law", &e.to_string()),
            other => scenario_error(".", &other.to_string()),
        })
    })?;
    serialize(py, &summary)
}
