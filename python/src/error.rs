//! `grasplab.ScenarioError` (a `ValueError`), carrying the field path (`.field`, `.` for the
//! whole document) and the reason (`.reason`); its message is sim-core's `path: reason`.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

create_exception!(
    grasplab._grasplab,
    ScenarioError,
    PyValueError,
    "A scenario or sweep that does not read, validate or start. `field` is the path of the \
     offending field (`object.shape.radius_m`, `parameters[0].path`; `.` for the whole \
     document) and `reason` what is wrong with it."
);

/// A `ScenarioError` with `field` and `reason` set; `str()` is `field: reason`.
pub fn scenario_error(field: &str, reason: &str) -> PyErr {
    Python::attach(|py| {
        let err = ScenarioError::new_err(format!("{field}: {reason}"));
        let value = err.value(py);
        match (
            value.setattr("field", field),
            value.setattr("reason", reason),
        ) {
            (Ok(()), Ok(())) => err,
            (Err(e), _) | (_, Err(e)) => e,
        }
    })
}

/// sim-core's scenario error as a `ScenarioError`.
pub fn from_scenario(e: &sim_core::scenario::ScenarioError) -> PyErr {
    use sim_core::scenario::ScenarioError as E;
    let reason = match e {
        E::Json { message, .. } => message.clone(),
        E::Invalid { reason, .. } => reason.clone(),
        E::InitialState { reason, .. } => reason.to_string(),
    };
    scenario_error(e.field(), &reason)
}
