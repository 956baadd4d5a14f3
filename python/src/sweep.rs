//! `sweep`: a sweep file's runs (sim-core's `SweepPlan`, run `i` made from `i` alone), each run
//! to its end by `grasplab-outputs`' `SweepColumns` — the code of `grasplab sweep` — on a rayon
//! pool with the interpreter released, a bounded chunk at a time with a signal check between
//! chunks; returned column by column, equal to the CLI's CSV row for row.

use grasplab_outputs::sweep_rows::{SweepColumns, SweepRecord};
use grasplab_outputs::sweep_shards::ShardId;
use numpy::IntoPyArray;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use sim_core::scenario::{Sweep, SweepPlan};

use crate::error::from_scenario;
use crate::json::to_python;

/// Runs per worker thread in one chunk, as the CLI's runner: the wait for a chunk's slowest run
/// is small beside the chunk, and a signal is noticed within a chunk's time.
const RUNS_PER_THREAD: usize = 32;

/// Runs the sweep file `text` (or shard `shard` = `(K, N)` of it: the runs whose index is K
/// modulo N) on `workers` threads (default: one per core). Returns a dict: `keys` (the CSV
/// header's columns in order) and `columns` (key → values): `index` and `warnings` as `int64`
/// arrays; numeric parameters, `stop_time_s` and the final values as `float64` arrays (NaN for
/// an empty cell); `status`, `error` (`None` for an empty cell) and non-numeric parameters (any
/// JSON value) as lists.
///
/// # Errors
/// `ScenarioError` for a sweep that does not read or plan; `ValueError` for a shard with
/// `K >= N`; `KeyboardInterrupt` when interrupted.
#[pyfunction]
#[pyo3(signature = (text, workers = None, shard = None))]
pub fn sweep<'py>(
    py: Python<'py>,
    text: &str,
    workers: Option<usize>,
    shard: Option<(usize, usize)>,
) -> PyResult<Bound<'py, PyDict>> {
    let text = text.to_owned();
    let (plan, columns) = py
        .detach(move || {
            let plan = Sweep::from_json(&text).and_then(|s| s.plan())?;
            let columns = SweepColumns::of(&plan)?;
            Ok((plan, columns))
        })
        .map_err(|e| from_scenario(&e))?;
    let indices: Vec<usize> = match shard {
        None => (0..plan.len()).collect(),
        Some((k, n)) => ShardId::new(k, n)
            .ok_or_else(|| PyValueError::new_err(format!("shard {k}/{n}: K must be below N")))?
            .indices(plan.len())
            .collect(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(workers.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the worker threads: {e}")))?;
    let chunk_len = pool.current_num_threads().max(1) * RUNS_PER_THREAD;
    let mut records = Vec::with_capacity(indices.len());
    for chunk in indices.chunks(chunk_len) {
        let rows: Vec<SweepRecord> = py.detach(|| {
            pool.install(|| {
                chunk
                    .par_iter()
                    .map(|&i| columns.record(&columns.run_index(&plan, i)))
                    .collect()
            })
        });
        records.extend(rows);
        py.check_signals()?;
    }
    table(py, &plan, &columns, &records)
}

/// The records as the dict of columns `sweep` returns.
fn table<'py>(
    py: Python<'py>,
    plan: &SweepPlan,
    columns: &SweepColumns,
    records: &[SweepRecord],
) -> PyResult<Bound<'py, PyDict>> {
    let keys = columns.keys();
    let out = PyDict::new(py);
    let count = |v: u64| i64::try_from(v).unwrap_or(i64::MAX);
    out.set_item(
        &keys[0],
        records
            .iter()
            .map(|r| count(r.index))
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    let params = columns.params().len();
    for (j, numeric) in plan.numeric_parameters().into_iter().enumerate() {
        let values = records.iter().map(|r| &r.parameters[j]);
        if numeric {
            let numbers: Vec<f64> = values.map(|v| v.as_f64().unwrap_or(f64::NAN)).collect();
            out.set_item(&keys[1 + j], numbers.into_pyarray(py))?;
        } else {
            let list = PyList::empty(py);
            for v in values {
                list.append(to_python(py, v)?)?;
            }
            out.set_item(&keys[1 + j], list)?;
        }
    }
    let p = 1 + params;
    let statuses: Vec<&str> = records.iter().map(|r| r.status.as_str()).collect();
    out.set_item(&keys[p], statuses)?;
    let stops: Vec<f64> = records
        .iter()
        .map(|r| r.stop_time_s.unwrap_or(f64::NAN))
        .collect();
    out.set_item(&keys[p + 1], stops.into_pyarray(py))?;
    let warnings: Vec<i64> = records.iter().map(|r| count(r.warnings)).collect();
    out.set_item(&keys[p + 2], warnings.into_pyarray(py))?;
    let errors: Vec<Option<&str>> = records.iter().map(|r| r.error.as_deref()).collect();
    out.set_item(&keys[p + 3], errors)?;
    for (v, key) in keys[p + 4..].iter().enumerate() {
        let values: Vec<f64> = records.iter().map(|r| r.values[v]).collect();
        out.set_item(key, values.into_pyarray(py))?;
    }
    let result = PyDict::new(py);
    result.set_item("keys", keys)?;
    result.set_item("columns", out)?;
    Ok(result)
}
