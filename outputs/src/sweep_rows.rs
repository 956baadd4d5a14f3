//! The rows of a sweep ([`SweepColumns`]): one run per point and its row as CSV and JSON — the
//! point's parameters, its status and its final values under the column table's keys
//! (`grasplab sweep` and sweep jobs).

use std::io::Write;

use serde_json::Value;
use sim_core::columns::ColumnTable;
use sim_core::observe::{ChecksTracker, Observables, RunChecks};
use sim_core::scenario::{Scenario, ScenarioError, SweepPlan, SweepRun};
use sim_core::simulation::Status;

use crate::csv::{Cell, csv_line, json_cell, value_cell};

/// The joints per finger of a scenario's hand.
pub fn hand_joints(scenario: &Scenario) -> [usize; 2] {
    scenario.hand.fingers.each_ref().map(|f| f.links.len())
}

/// The columns of a sweep's rows: `index`, the swept parameters, `status`, `stop_time_s`,
/// `warnings`, `error`, then the final value of every per-sample column and every run-wide
/// quantity of the column table, under the table's keys.
#[derive(Clone, Debug)]
pub struct SweepColumns {
    params: Vec<String>,
    table: ColumnTable,
}

impl SweepColumns {
    /// The layout of a sweep with the parameters `params` (dotted paths) over a hand with
    /// `n_joints` joints per finger.
    pub fn new(params: Vec<String>, n_joints: [usize; 2]) -> Self {
        Self {
            params,
            table: ColumnTable::new(n_joints),
        }
    }

    /// The layout of the sweep `plan` (its parameters and run 0's hand).
    ///
    /// # Errors
    /// Run 0's scenario error (a plan checked it: none in practice).
    pub fn of(plan: &SweepPlan) -> Result<Self, ScenarioError> {
        let first = plan.run(0)?;
        Ok(Self::new(
            plan.paths().map(str::to_owned).collect(),
            hand_joints(&first.scenario),
        ))
    }

    /// Makes run `index` of `plan` and runs it ([`SweepColumns::run_point`]); a run whose
    /// values do not make a scenario is a row with that error.
    pub fn run_index(&self, plan: &SweepPlan, index: usize) -> SweepRow {
        match plan.run(index) {
            Ok(point) => self.run_point(&point),
            Err(e) => SweepRow {
                error: Some(e.to_string()),
                ..SweepRow::error(index, plan.parameters_of(index))
            },
        }
    }

    /// The swept parameters' paths.
    pub fn params(&self) -> &[String] {
        &self.params
    }

    /// The keys of the value columns: the per-sample columns, then the run-wide quantities.
    pub fn value_keys(&self) -> impl Iterator<Item = &str> {
        self.table
            .samples()
            .iter()
            .chain(self.table.run_wide())
            .map(|c| c.key.as_str())
    }

    /// Every column's key, in order.
    pub fn keys(&self) -> Vec<String> {
        let mut keys = vec!["index".to_owned()];
        keys.extend(self.params.iter().cloned());
        keys.extend(["status", "stop_time_s", "warnings", "error"].map(str::to_owned));
        keys.extend(self.value_keys().map(str::to_owned));
        keys
    }

    /// The CSV header line (no newline).
    pub fn header(&self) -> String {
        self.keys().join(",")
    }

    /// Runs one point of the sweep to its end: a point that cannot start, or whose hand has
    /// other joint counts than the sweep's columns, is a row with its error.
    pub fn run_point(&self, point: &SweepRun) -> SweepRow {
        let mut row = SweepRow::error(point.index, point.parameters.clone());
        let joints = hand_joints(&point.scenario);
        if joints != self.table.n_joints() {
            row.error = Some(format!(
                "hand: this point's fingers have {joints:?} joints where the sweep's columns have \
                 {:?}; sweep hands of one size at a time",
                self.table.n_joints()
            ));
            return row;
        }
        let started = point
            .scenario
            .build()
            .and_then(sim_core::scenario::BuiltScenario::start);
        match started {
            Err(e) => row.error = Some(e.to_string()),
            Ok(mut sim) => {
                let mut last = None;
                let mut tracker = ChecksTracker::default();
                let status: Status = sim.advance(f64::INFINITY, &mut |v| {
                    let o = Observables::from_view(v);
                    tracker.add(&o);
                    last = Some(o);
                });
                status.key().clone_into(&mut row.status);
                if let Status::Stopped { time_secs, .. } = status {
                    row.stop_time_s = Some(time_secs);
                }
                row.warnings = sim.events().warnings();
                row.last = last;
                row.checks = tracker.checks();
            }
        }
        row
    }

    /// A row's final values, in the order of [`SweepColumns::value_keys`] (NaN when there is none).
    pub fn values(&self, row: &SweepRow) -> Vec<f64> {
        let mut values = Vec::new();
        match &row.last {
            Some(o) => self.table.sample_values(o, &mut values),
            None => values.resize(self.table.samples().len(), f64::NAN),
        }
        self.table.run_values(&row.checks, &mut values);
        values
    }

    /// A row as typed data: its final values as the CSV's value columns hold them.
    pub fn record(&self, row: &SweepRow) -> SweepRecord {
        SweepRecord {
            index: row.index as u64,
            parameters: row.parameters.iter().map(|(_, v)| v.clone()).collect(),
            status: row.status.clone(),
            stop_time_s: row.stop_time_s,
            warnings: row.warnings,
            error: row.error.clone(),
            values: self.values(row),
        }
    }

    /// A row as a CSV line (no newline).
    pub fn csv_line(&self, row: &SweepRow) -> String {
        self.record(row).csv_line()
    }

    /// A row as a JSON object with the keys of the CSV header (null for no value).
    pub fn to_json(&self, row: &SweepRow) -> serde_json::Value {
        let record = self.record(row);
        serde_json::Value::Object(
            self.keys()
                .into_iter()
                .zip(record.cells().into_iter().map(json_cell))
                .collect(),
        )
    }
}

/// One point of a sweep as typed data: what `grasplab sweep` writes as one CSV line, and what
/// the job store keeps.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepRecord {
    /// Index of the point in the sweep.
    pub index: u64,
    /// The value of each varied parameter, in column order (a number, or any JSON value).
    pub parameters: Vec<Value>,
    /// The status key, or `error`.
    pub status: String,
    /// When the run stopped early (s).
    pub stop_time_s: Option<f64>,
    /// Health events recorded without stopping the run.
    pub warnings: u64,
    /// The error message of a point that could not start.
    pub error: Option<String>,
    /// The final values, in column order after `error` (NaN where there is none).
    pub values: Vec<f64>,
}

impl SweepRecord {
    /// The cells, in column order: index, parameters, status, stop time, warnings, error, the
    /// final values.
    pub fn cells(&self) -> Vec<Cell<'_>> {
        let mut cells = Vec::with_capacity(6 + self.parameters.len() + self.values.len());
        cells.push(Cell::Count(self.index));
        cells.extend(self.parameters.iter().map(value_cell));
        cells.push(Cell::Key(&self.status));
        cells.push(self.stop_time_s.map_or(Cell::Empty, Cell::Number));
        cells.push(Cell::Count(self.warnings));
        cells.push(self.error.as_deref().map_or(Cell::Empty, Cell::Text));
        cells.extend(self.values.iter().map(|v| Cell::Number(*v)));
        cells
    }

    /// The row as a CSV line (no newline).
    pub fn csv_line(&self) -> String {
        csv_line(&self.cells())
    }
}

/// The outcome of one sweep point.
#[derive(Clone, Debug)]
pub struct SweepRow {
    /// Index of the point in the sweep.
    pub index: usize,
    /// `(path, value)` of each varied parameter.
    pub parameters: Vec<(String, Value)>,
    /// The status key, or `error`.
    pub status: String,
    /// When the run stopped early (s).
    pub stop_time_s: Option<f64>,
    /// Health events recorded without stopping the run (kept or counted).
    pub warnings: u64,
    /// The error message, for points that could not start.
    pub error: Option<String>,
    /// The last sample.
    pub last: Option<Observables>,
    /// The run-wide quantities over its samples.
    pub checks: RunChecks,
}

impl SweepRow {
    /// The row of a run that has not run: status `error`, no values yet.
    fn error(index: usize, parameters: Vec<(String, Value)>) -> Self {
        Self {
            index,
            parameters,
            status: "error".into(),
            stop_time_s: None,
            warnings: 0,
            error: None,
            last: None,
            checks: ChecksTracker::default().checks(),
        }
    }
}

/// Writes the rows as CSV under the header of `columns`.
///
/// # Errors
/// The writer's I/O error.
pub fn write_rows(
    out: &mut impl Write,
    columns: &SweepColumns,
    rows: &[SweepRow],
) -> std::io::Result<()> {
    writeln!(out, "{}", columns.header())?;
    for r in rows {
        writeln!(out, "{}", columns.csv_line(r))?;
    }
    Ok(())
}
