//! A sweep's rows as a picture (`grasplab sweep plot` and a sweep job's `plot.svg`): the table
//! of a sweep ([`SweepTable`], read from its CSV or from a job's stored rows) checked against
//! the columns asked for ([`PlotRequest`]) and turned into the figures crate's
//! [`SweepFigure`], values in the unit a person reads (sim-core's column table: angles in
//! degrees).
//!
//! A parameter column of numbers is a numeric axis; one holding anything else (JSON text such
//! as `"tactile"` or an object) is a categorical axis, its values in first-appearance order.

use grasplab_figures::{
    AxisScale, FigureError, RenderedFigure, SweepAxis, SweepFigure, SweepPoint,
};
use sim_core::columns::ColumnTable;
use sim_core::model::MAX_LINKS;

/// One cell of a sweep's table.
#[derive(Clone, Debug, PartialEq)]
pub enum TableCell {
    /// A number.
    Number(f64),
    /// Text: a status, an error message, or a parameter's JSON text.
    Text(String),
    /// No value.
    Empty,
}

impl TableCell {
    /// A CSV cell's text: empty, a number, or text.
    pub fn from_text(text: &str) -> Self {
        if text.is_empty() {
            Self::Empty
        } else if let Ok(v) = text.parse::<f64>() {
            Self::Number(v)
        } else {
            Self::Text(text.to_owned())
        }
    }

    /// A JSON cell (a job's row as the API's JSON rows hold it): numbers, null, text; any other
    /// JSON value as its text.
    pub fn from_json(value: &serde_json::Value) -> Self {
        match value {
            serde_json::Value::Null => Self::Empty,
            serde_json::Value::Number(n) => n.as_f64().map_or(Self::Empty, Self::Number),
            serde_json::Value::String(s) => Self::from_text(s),
            other => Self::Text(other.to_string()),
        }
    }

    fn number(&self) -> f64 {
        match self {
            Self::Number(v) => *v,
            Self::Text(_) | Self::Empty => f64::NAN,
        }
    }

    /// The category a parameter's cell names: a JSON string's content, other JSON as written.
    fn category(&self) -> Option<String> {
        match self {
            Self::Number(v) => Some(format!("{v}")),
            Self::Text(t) => Some(match serde_json::from_str::<serde_json::Value>(t) {
                Ok(serde_json::Value::String(s)) => s,
                _ => t.clone(),
            }),
            Self::Empty => None,
        }
    }
}

/// The columns every sweep table has, in order, after `index` and the parameters.
const STATUS_COLUMNS: [&str; 4] = ["status", "stop_time_s", "warnings", "error"];

/// A sweep's table: `index`, the swept parameters, `status`, `stop_time_s`, `warnings`,
/// `error`, then the final values (the layout of `grasplab-outputs`' `SweepColumns`).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepTable {
    columns: Vec<String>,
    rows: Vec<Vec<TableCell>>,
    status: usize,
}

impl SweepTable {
    /// The table of `columns` and `rows` (a short row is read as ending in empty cells).
    ///
    /// # Errors
    /// [`PlotError::NotASweep`] when the columns are not a sweep's.
    pub fn new(columns: Vec<String>, rows: Vec<Vec<TableCell>>) -> Result<Self, PlotError> {
        if columns.first().map(String::as_str) != Some("index") {
            return Err(PlotError::NotASweep { missing: "index" });
        }
        let status = columns
            .iter()
            .position(|c| c == "status")
            .ok_or(PlotError::NotASweep { missing: "status" })?;
        if let Some(missing) = STATUS_COLUMNS
            .iter()
            .enumerate()
            .find(|(k, name)| columns.get(status + k).map(String::as_str) != Some(**name))
            .map(|(_, name)| *name)
        {
            return Err(PlotError::NotASweep { missing });
        }
        Ok(Self {
            columns,
            rows,
            status,
        })
    }

    /// The swept parameters' columns.
    pub fn parameters(&self) -> &[String] {
        &self.columns[1..self.status]
    }

    /// The columns a value can be plotted from: every one but `index`, the parameters,
    /// `status` and `error`.
    pub fn value_columns(&self) -> impl Iterator<Item = &str> {
        self.columns[self.status + 1..]
            .iter()
            .map(String::as_str)
            .filter(|c| *c != "error")
    }

    /// The runs.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no run.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    fn column(&self, k: usize) -> impl Iterator<Item = &TableCell> {
        self.rows
            .iter()
            .map(move |r| r.get(k).unwrap_or(&TableCell::Empty))
    }

    fn parameter(&self, field: &'static str, name: &str) -> Result<usize, PlotError> {
        self.parameters()
            .iter()
            .position(|p| p == name)
            .map(|k| k + 1)
            .ok_or_else(|| PlotError::UnknownParameter {
                field,
                name: name.to_owned(),
                available: self.parameters().to_vec(),
            })
    }

    /// The axis of parameter column `k` and each run's coordinate on it.
    fn axis(&self, k: usize) -> (SweepAxis, Vec<f64>) {
        let label = self.columns[k].clone();
        let cells: Vec<&TableCell> = self.column(k).collect();
        if cells.iter().all(|c| !matches!(c, TableCell::Text(_))) {
            let coordinates = cells.iter().map(|c| c.number()).collect();
            return (
                SweepAxis {
                    label,
                    scale: AxisScale::Numeric,
                },
                coordinates,
            );
        }
        let mut names: Vec<String> = Vec::new();
        let coordinates = cells
            .iter()
            .map(|c| {
                c.category().map_or(f64::NAN, |name| {
                    let index = names.iter().position(|n| *n == name).unwrap_or_else(|| {
                        names.push(name);
                        names.len() - 1
                    });
                    index as f64
                })
            })
            .collect();
        let axis = SweepAxis {
            label,
            scale: AxisScale::Categorical(names),
        };
        (axis, coordinates)
    }
}

/// What to plot: the parameter on x, optionally one on y (a heatmap), and the value's column.
#[derive(Clone, Copy, Debug)]
pub struct PlotRequest<'a> {
    /// The x parameter's column.
    pub x: &'a str,
    /// The y parameter's column, for a heatmap.
    pub y: Option<&'a str>,
    /// The value's column key.
    pub value: &'a str,
}

/// Why a sweep could not be plotted. [`PlotError::field`] names the request field to blame
/// (the messages do not: the command line says `--x`, the API `x`).
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The table is not a sweep's.
    #[error("not a sweep's table: it has no {missing} column where a sweep's has one")]
    NotASweep {
        /// The column missing.
        missing: &'static str,
    },
    /// `x` or `y` is not a swept parameter.
    #[error(
        "{name:?} is not a parameter of this sweep; its parameters: {}",
        available.join(", ")
    )]
    UnknownParameter {
        /// `x` or `y`.
        field: &'static str,
        /// The column asked for.
        name: String,
        /// The sweep's parameters.
        available: Vec<String>,
    },
    /// `value` is not a column of the table.
    #[error("{name:?} is not a value column of this sweep; its columns: {}", available.join(", "))]
    UnknownValue {
        /// The column asked for.
        name: String,
        /// The value columns.
        available: Vec<String>,
    },
    /// `y` is the x parameter.
    #[error("{name:?} is already the x parameter; a heatmap needs two different parameters")]
    SameParameter {
        /// The parameter.
        name: String,
    },
    /// No run has anything to draw (e.g. the value column is empty in every row).
    #[error("no run of the sweep has a {name} value to draw")]
    NoData {
        /// The value column.
        name: String,
    },
    /// The figure could not be drawn.
    #[error(transparent)]
    Figure(FigureError),
}

impl PlotError {
    /// The request field to blame: `x`, `y` or `value`.
    pub fn field(&self) -> Option<&'static str> {
        match self {
            Self::UnknownParameter { field, .. } => Some(field),
            Self::SameParameter { .. } => Some("y"),
            Self::UnknownValue { .. } | Self::NoData { .. } => Some("value"),
            Self::NotASweep { .. } | Self::Figure(_) => None,
        }
    }
}

/// The label (with the unit a person reads) and the factor from the stored value, of a value
/// column: from sim-core's column table, or the key itself for the table's own columns.
fn value_unit(key: &str) -> (String, f64) {
    let table = ColumnTable::new([MAX_LINKS; 2]);
    let column = table
        .samples()
        .iter()
        .chain(table.run_wide())
        .find(|c| c.key == key);
    match column {
        Some(c) => {
            let (unit, scale) = c.quantity.unit.display();
            let label = if unit.is_empty() {
                c.label()
            } else {
                format!("{} ({unit})", c.label())
            };
            (label, scale)
        }
        None if key == "stop_time_s" => ("stop time (s)".to_owned(), 1.0),
        None => (key.to_owned(), 1.0),
    }
}

/// The figure of `request` over `table`.
///
/// # Errors
/// A column asked for that the table does not have, naming the ones it has.
pub fn figure(table: &SweepTable, request: &PlotRequest<'_>) -> Result<SweepFigure, PlotError> {
    let x = table.parameter("x", request.x)?;
    let y = match request.y {
        Some(name) if name == request.x => {
            return Err(PlotError::SameParameter {
                name: name.to_owned(),
            });
        }
        Some(name) => Some(table.parameter("y", name)?),
        None => None,
    };
    let value = table
        .columns
        .iter()
        .position(|c| c == request.value)
        .filter(|_| table.value_columns().any(|c| c == request.value))
        .ok_or_else(|| PlotError::UnknownValue {
            name: request.value.to_owned(),
            available: table.value_columns().map(str::to_owned).collect(),
        })?;
    let (x_axis, xs) = table.axis(x);
    let (y_axis, ys) = match y.map(|k| table.axis(k)) {
        Some((axis, ys)) => (Some(axis), ys),
        None => (None, vec![f64::NAN; table.len()]),
    };
    let (value_label, scale) = value_unit(request.value);
    let points = table
        .rows
        .iter()
        .enumerate()
        .map(|(k, row)| {
            let cell = |c: usize| row.get(c).unwrap_or(&TableCell::Empty);
            let stop = match cell(table.status) {
                TableCell::Text(s) if s == "finished" || s == "ok" => None,
                TableCell::Text(s) => Some(s.clone()),
                TableCell::Number(v) => Some(format!("{v}")),
                TableCell::Empty => Some("unknown".to_owned()),
            };
            SweepPoint {
                x: xs[k],
                y: ys[k],
                value: cell(value).number() * scale,
                stop,
            }
        })
        .collect();
    let title = match &y_axis {
        None => format!("final {} over {}", request.value, x_axis.label),
        Some(y) => format!(
            "final {} over {} and {}",
            request.value, x_axis.label, y.label
        ),
    };
    Ok(SweepFigure {
        title,
        x: x_axis,
        y: y_axis,
        value_label,
        points,
    })
}

/// The figure of `request` over `table`, as SVG and PNG.
///
/// # Errors
/// As [`figure`]; [`PlotError::NoData`] when no run can be drawn.
pub fn render(table: &SweepTable, request: &PlotRequest<'_>) -> Result<RenderedFigure, PlotError> {
    let fig = figure(table, request)?;
    grasplab_figures::render_sweep_figure(&fig).map_err(|e| no_data(e, request))
}

/// The figure of `request` over `table`, as SVG.
///
/// # Errors
/// As [`render`].
pub fn svg(table: &SweepTable, request: &PlotRequest<'_>) -> Result<String, PlotError> {
    let fig = figure(table, request)?;
    grasplab_figures::sweep_figure_svg(&fig).map_err(|e| no_data(e, request))
}

fn no_data(e: FigureError, request: &PlotRequest<'_>) -> PlotError {
    match e {
        FigureError::NoData { .. } => PlotError::NoData {
            name: request.value.to_owned(),
        },
        e => PlotError::Figure(e),
    }
}

#[cfg(test)]
#[path = "sweep_plot_tests.rs"]
mod tests;
