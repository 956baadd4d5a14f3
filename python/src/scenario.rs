//! The `Scenario` class: a scenario file parsed and validated by sim-core (every range check of
//! `Scenario::build`, the initial projection included), immutable; it pickles as its JSON text.

use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::catalog::unknown_preset;
use crate::error::from_scenario;

/// A validated scenario (a scenario file's contents).
#[pyclass(module = "grasplab._grasplab", frozen)]
pub struct Scenario {
    inner: sim_core::scenario::Scenario,
}

impl Scenario {
    /// sim-core's scenario.
    pub fn inner(&self) -> &sim_core::scenario::Scenario {
        &self.inner
    }

    /// Checks `inner` as a run would (build, with the initial projection), so that an invalid
    /// scenario is refused where it is loaded.
    fn validated(
        inner: sim_core::scenario::Scenario,
    ) -> Result<Self, sim_core::scenario::ScenarioError> {
        inner.build()?;
        Ok(Self { inner })
    }
}

#[pymethods]
impl Scenario {
    /// Parses and validates scenario JSON text.
    ///
    /// Raises `ScenarioError` naming the field (`object.shape.radius_m`) and the reason.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Self> {
        let text = text.to_owned();
        py.detach(move || sim_core::scenario::Scenario::from_json(&text).and_then(Self::validated))
            .map_err(|e| from_scenario(&e))
    }

    /// The built-in scenario `name` (`KeyError` if there is none).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        let inner = sim_core::scenario::presets::get(name).ok_or_else(|| unknown_preset(name))?;
        Self::validated(inner).map_err(|e| from_scenario(&e))
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The scenario as pretty JSON text (a scenario file; `from_json` reads it back exactly).
    fn to_json(&self) -> String {
        self.inner.to_json_pretty()
    }

    fn __repr__(&self) -> String {
        format!("Scenario({:?})", self.inner.name)
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }

    /// Pickles as `Scenario.from_json(text)`.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let from_json = py.get_type::<Self>().getattr("from_json")?;
        let args = PyTuple::new(py, [slf.get().to_json()])?;
        PyTuple::new(py, [from_json.into_any(), args.into_any()])
    }
}
