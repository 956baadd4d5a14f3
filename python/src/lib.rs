//! `grasplab._grasplab`, the native module of the `grasplab` Python package (the friendly layer
//! is the pure-Python package in `python/grasplab/`). No logic of its own: scenarios, runs,
//! equilibria and sweeps are sim-core's; records, summaries and sweep rows are
//! `grasplab-outputs`' — the same code as `grasplab run --json` and `grasplab sweep`.
//!
//! - `catalog`: `presets`, `preset_json`, `scenario_schema`, `sweep_schema`, `columns`;
//! - `scenario`: the `Scenario` class (parsed and validated, field-path errors);
//! - `run`: `run` (a run's samples as `numpy` arrays, its summary, events and hash) and
//!   `equilibrium`;
//! - `sim`: the `Sim` class (a live run: advance, parameter changes, new samples);
//! - `sweep`: `sweep` (the CLI's sweep table, on a thread pool with the interpreter released);
//! - `error`: `ScenarioError` and the mapping of sim-core's errors onto it;
//! - `json`: JSON values as Python objects.
//!
//! Rust work runs with the interpreter released (`Python::detach`), and the interpreter's
//! signals are checked between chunks of it, so Ctrl-C interrupts a long run or sweep.
//!
//! The workspace's `unsafe_code = "forbid"` holds here too: `PyO3` 0.30's macros
//! (`#[pymodule]`, `#[pyfunction]`, `#[pyclass]`, `create_exception!`) emit their unsafe FFI
//! glue with spans of `PyO3`'s own, which the lint does not count as this crate's code, so no
//! `allow` is needed (the build checks it: `forbid` cannot be overridden).

mod catalog;
mod error;
mod json;
mod run;
mod scenario;
mod sim;
mod sweep;

use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _grasplab(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<error::ScenarioError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<sim::Sim>()?;
    m.add_function(wrap_pyfunction!(catalog::presets, m)?)?;
    m.add_function(wrap_pyfunction!(catalog::preset_json, m)?)?;
    m.add_function(wrap_pyfunction!(catalog::scenario_schema, m)?)?;
    m.add_function(wrap_pyfunction!(catalog::sweep_schema, m)?)?;
    m.add_function(wrap_pyfunction!(catalog::columns, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::equilibrium, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    Ok(())
}
