//! The `Sim` class: sim-core's `LiveSimulation`, the one live run of the service's sessions and
//! the playground's `Sim` — advanced as far as the caller says (with the interpreter
//! released), parameter changes (γs with a Remark-1 ramp, `f_d`, `k_v`, the sensor error), the
//! newest sample rows as arrays, and the trajectory hash, equal to the batch run's when the run
//! is uninterrupted however it is advanced.

use std::sync::{Mutex, MutexGuard, PoisonError};

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sim_core::live::{LiveSimulation, ParameterChange};

use crate::error::{from_scenario, scenario_error};
use crate::json::serialize;
use crate::scenario::Scenario;

/// Sample rows kept for `samples_since` unless `history` says otherwise.
const DEFAULT_HISTORY: usize = 100_000;

/// A live run of a scenario. The run sits behind a mutex (a Python object may be used from
/// any thread); it is locked with the interpreter released, so a waiting thread never holds
/// the GIL.
#[pyclass(module = "grasplab._grasplab")]
pub struct Sim {
    name: String,
    run: Mutex<LiveSimulation>,
}

impl Sim {
    /// The run (a panic cannot leave it half changed: sim-core's steps do not panic).
    fn run(&self) -> MutexGuard<'_, LiveSimulation> {
        self.run.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

#[pymethods]
impl Sim {
    /// Starts `scenario`, keeping the newest `history` sample rows for `samples_since`.
    #[new]
    #[pyo3(signature = (scenario, history = DEFAULT_HISTORY))]
    fn new(py: Python<'_>, scenario: &Scenario, history: usize) -> PyResult<Self> {
        let scenario = scenario.inner().clone();
        let name = scenario.name.clone();
        py.detach(move || {
            scenario
                .build()
                .and_then(|built| LiveSimulation::with_history(built, history.max(1)))
        })
        .map(|run| Self {
            name,
            run: Mutex::new(run),
        })
        .map_err(|e| from_scenario(&e))
    }

    /// Advances to simulated time `t_secs` (s), or to the run's end or stop if sooner; returns
    /// the status (`running`, `finished` or the stop reason).
    fn advance(&self, py: Python<'_>, t_secs: f64) -> &'static str {
        py.detach(|| self.run().advance(t_secs)).key()
    }

    /// Advances by `span_secs` (s) of simulated time; returns the status.
    fn advance_by(&self, py: Python<'_>, span_secs: f64) -> &'static str {
        py.detach(|| self.run().advance_by(span_secs)).key()
    }

    /// Changes the control parameters from now on: the JSON text of a live `set` change
    /// (`{"gamma_s_deg": 45, "gamma_s_ramp_secs": 0.5, "f_d_n": 3, "kv": 0.006,
    /// "sensor_error_deg": [1, -1]}`, any subset). Returns the law's parameters after it.
    /// Raises `ScenarioError` naming the field (`gamma_s_deg`, `kv[1]`) when refused; nothing
    /// changes then.
    fn set<'py>(&self, py: Python<'py>, change: &str) -> PyResult<Bound<'py, PyAny>> {
        let change =
            ParameterChange::from_json(change).map_err(|e| scenario_error(&e.field, &e.reason))?;
        let parameters = py
            .detach(|| self.run().apply(&change))
            .map_err(|e| scenario_error(&e.field, &e.reason))?;
        serialize(py, &parameters)
    }

    /// The law's parameters now (`law`, `f_d_n`, `kv`, and by law `gamma_s_deg`, …).
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialize(py, &self.run().parameters())
    }

    /// Back to the scenario's start (the history and hash too).
    fn reset(&self, py: Python<'_>) -> PyResult<()> {
        py.detach(|| self.run().reset())
            .map_err(|e| from_scenario(&e))
    }

    /// `running`, `finished`, or why the run stopped.
    #[getter]
    fn status(&self) -> &'static str {
        self.run().status().key()
    }

    /// Simulated time now (s).
    #[getter]
    fn time_secs(&self) -> f64 {
        self.run().state().t_secs
    }

    /// Samples made so far (the next sample's number).
    #[getter]
    fn sample_count(&self) -> u64 {
        self.run().sample_count()
    }

    /// sim-core's trajectory hash of every sample so far, 16 hex digits (the batch run's, and
    /// the CLI's, when uninterrupted by changes).
    #[getter]
    fn trajectory_hash(&self) -> String {
        format!("{:016x}", self.run().trajectory_hash())
    }

    /// The kept sample rows from sample number `k` on (from the oldest kept one if `k` is
    /// older): `(first, columns)` with `first` the number of the first row and `columns` key →
    /// 1-D `float64` array (the column table's keys, SI units).
    fn samples_since<'py>(&self, py: Python<'py>, k: u64) -> PyResult<(u64, Bound<'py, PyDict>)> {
        let run = self.run();
        let history = run.history();
        let mut rows = Vec::new();
        let (first, count) = history.copy_since(k, None, &mut rows);
        let width = history.width();
        let out = PyDict::new(py);
        for (c, column) in run.table().samples().iter().enumerate() {
            let values: Vec<f64> = (0..count).map(|r| rows[r * width + c]).collect();
            out.set_item(&column.key, values.into_pyarray(py))?;
        }
        Ok((first, out))
    }

    fn __repr__(&self) -> String {
        format!(
            "Sim({:?}, t={} s, status={})",
            self.name,
            self.run().state().t_secs,
            self.run().status().key()
        )
    }
}
