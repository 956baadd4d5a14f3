//! A succeeded job's result table as typed data, and the one way out of it. The column keys are
//! kept once per job; the rows are [`ResultRows`]: a run's samples (one `f64` per column) or a
//! sweep's points ([`SweepRecord`]). Every answer, CSV or JSON, is made from a row's
//! cells (`grasplab-outputs`' `Cell`: [`Row::cells`], then [`Row::csv_line`] or [`Row::json`], the
//! very formatting of `grasplab sweep` and `grasplab run --out`). The `f64` values are
//! stored as little-endian bytes ([`encode_f64s`]), so they come back bit for bit (NaN and its
//! payload, infinities, `-0.0`, subnormals).

use serde_json::Value;

use crate::outputs::csv::{Cell, csv_line, json_cell, json_number, value_cell};

pub use crate::outputs::sweep_rows::SweepRecord;

/// The rows of a result table (all of one job, or a page of them): of one kind, as the job is.
#[derive(Clone, Debug, PartialEq)]
pub enum ResultRows {
    /// A run's samples: one `f64` per column in each row.
    Samples(Vec<Vec<f64>>),
    /// A sweep's points, one row each.
    Sweep(Vec<SweepRecord>),
}

/// One row of a result table.
#[derive(Clone, Copy, Debug)]
pub enum Row<'a> {
    /// A sample of a run.
    Sample(&'a [f64]),
    /// A point of a sweep.
    Sweep(&'a SweepRecord),
}

/// Where the parts of a sweep row are among its column keys: `index`, the parameters,
/// `status`, `stop_time_s`, `warnings`, `error`, then the final values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SweepLayout {
    /// Number of parameter columns.
    pub parameters: usize,
    /// Number of final-value columns.
    pub values: usize,
}

/// The columns of a sweep row between its parameters and its final values.
const SWEEP_MIDDLE: [&str; 4] = ["status", "stop_time_s", "warnings", "error"];

impl SweepLayout {
    /// The layout of a sweep's column keys.
    ///
    /// # Errors
    /// The keys are not `index, <parameters>, status, stop_time_s, warnings, error, <values>`.
    pub fn of<S: AsRef<str>>(keys: &[S]) -> Result<Self, String> {
        let keys: Vec<&str> = keys.iter().map(AsRef::as_ref).collect();
        let status = keys.iter().position(|k| *k == SWEEP_MIDDLE[0]);
        match status {
            Some(s)
                if keys.first() == Some(&"index") && keys.get(s..s + 4) == Some(&SWEEP_MIDDLE) =>
            {
                Ok(Self {
                    parameters: s - 1,
                    values: keys.len() - s - 4,
                })
            }
            _ => Err(format!(
                "a sweep's columns are index, <parameters>, status, stop_time_s, warnings, \
                 error, <values>; got {}",
                keys.join(",")
            )),
        }
    }

    /// Number of columns.
    pub fn width(self) -> usize {
        1 + self.parameters + SWEEP_MIDDLE.len() + self.values
    }

    /// The keys of the final values among a sweep's column keys, with this many parameters.
    pub fn value_keys<S>(keys: &[S], parameters: usize) -> &[S] {
        keys.get(1 + parameters + SWEEP_MIDDLE.len()..)
            .unwrap_or_default()
    }
}

impl SweepLayout {
    /// The layout of a typed row.
    pub fn of_record(r: &SweepRecord) -> Self {
        Self {
            parameters: r.parameters.len(),
            values: r.values.len(),
        }
    }
}

impl ResultRows {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Self::Samples(rows) => rows.len(),
            Self::Sweep(rows) => rows.len(),
        }
    }

    /// True when there is no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The rows, in order.
    pub fn iter(&self) -> impl Iterator<Item = Row<'_>> {
        let (samples, sweep) = match self {
            Self::Samples(rows) => (rows.as_slice(), [].as_slice()),
            Self::Sweep(rows) => ([].as_slice(), rows.as_slice()),
        };
        samples
            .iter()
            .map(|r| Row::Sample(r))
            .chain(sweep.iter().map(Row::Sweep))
    }
}

impl<'a> Row<'a> {
    /// Number of cells.
    pub fn width(self) -> usize {
        match self {
            Self::Sample(values) => values.len(),
            Self::Sweep(r) => SweepLayout::of_record(r).width(),
        }
    }

    /// The cells, in column order.
    pub fn cells(self) -> Vec<Cell<'a>> {
        match self {
            Self::Sample(values) => values.iter().map(|v| Cell::Number(*v)).collect(),
            Self::Sweep(r) => r.cells(),
        }
    }

    /// The row as a CSV line (no newline).
    pub fn csv_line(self) -> String {
        csv_line(&self.cells())
    }

    /// The row as a JSON array.
    pub fn json(self) -> Value {
        Value::Array(self.cells().into_iter().map(json_cell).collect())
    }
}

/// A sweep row's parameters as stored: their numbers as little-endian `f64` (NaN for a value
/// that is not a number), and, when one is not (a swept string or object, schema version 3),
/// all of them as a JSON array.
pub fn encode_parameters(parameters: &[Value]) -> (Vec<u8>, Option<String>) {
    let numbers: Vec<f64> = parameters
        .iter()
        .map(|v| match value_cell(v) {
            Cell::Number(x) => x,
            _ => f64::NAN,
        })
        .collect();
    let plain = parameters
        .iter()
        .all(|v| matches!(value_cell(v), Cell::Number(_)));
    (
        encode_f64s(&numbers),
        (!plain).then(|| Value::Array(parameters.to_vec()).to_string()),
    )
}

/// A sweep row's parameters from their stored form ([`encode_parameters`]); `None` if it does
/// not read.
pub fn decode_parameters(bytes: &[u8], json: Option<&str>) -> Option<Vec<Value>> {
    match json {
        Some(text) => match serde_json::from_str(text).ok()? {
            Value::Array(values) => Some(values),
            _ => None,
        },
        None => Some(decode_f64s(bytes)?.into_iter().map(json_number).collect()),
    }
}

/// The values as little-endian bytes, 8 per value.
pub fn encode_f64s(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The values of little-endian bytes, 8 per value; `None` if the length is not a multiple of 8.
pub fn decode_f64s(bytes: &[u8]) -> Option<Vec<f64>> {
    let chunks = bytes.chunks_exact(8);
    if !chunks.remainder().is_empty() {
        return None;
    }
    Some(
        chunks
            .map(|c| {
                let mut b = [0; 8];
                b.copy_from_slice(c);
                f64::from_le_bytes(b)
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sweep_row(error: Option<&str>) -> SweepRecord {
        SweepRecord {
            index: 3,
            parameters: vec![serde_json::json!(90.0), serde_json::json!(0.2)],
            status: if error.is_some() { "error" } else { "stopped" }.into(),
            stop_time_s: error.is_none().then_some(1.5),
            warnings: 2,
            error: error.map(str::to_owned),
            values: vec![0.25, f64::NAN, f64::INFINITY],
        }
    }

    #[test]
    fn a_sweep_row_is_written_as_grasplab_sweep_writes_it() {
        let row = sweep_row(Some("a \"b\", c"));
        assert_eq!(
            Row::Sweep(&row).csv_line(),
            "3,90.0,0.2,error,,2,\"a 'b', c\",0.25,,"
        );
        assert_eq!(
            Row::Sweep(&row).json().to_string(),
            "[3,90.0,0.2,\"error\",null,2,\"a \\\"b\\\", c\",0.25,null,null]"
        );
        let row = sweep_row(None);
        assert_eq!(
            Row::Sweep(&row).csv_line(),
            "3,90.0,0.2,stopped,1.5,2,,0.25,,"
        );
        assert_eq!(Row::Sweep(&row).width(), 10);
    }

    #[test]
    fn a_sample_row_has_a_number_per_column() {
        let values = [0.0, -0.0, 1e-300, f64::NAN, f64::NEG_INFINITY, 2.5];
        let row = Row::Sample(&values);
        assert_eq!(row.csv_line(), "0.0,-0.0,1e-300,,,2.5");
        assert_eq!(row.json().to_string(), "[0.0,-0.0,1e-300,null,null,2.5]");
    }

    #[test]
    fn the_sweep_layout_is_read_from_the_keys() {
        let keys = "index,a.b,c[0],status,stop_time_s,warnings,error,end_time_s,x";
        let keys: Vec<&str> = keys.split(',').collect();
        let layout = SweepLayout::of(&keys).unwrap();
        assert_eq!(
            layout,
            SweepLayout {
                parameters: 2,
                values: 2
            }
        );
        assert_eq!(layout.width(), keys.len());
        assert!(SweepLayout::of(&["index", "a", "status", "error", "x"]).is_err());
        assert!(SweepLayout::of(&["t_s", "x"]).is_err());
    }

    #[test]
    fn f64_bytes_round_trip_bit_for_bit() {
        let values = [
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            0.0,
            f64::MIN_POSITIVE / 2.0,
            5e-324,
            f64::MAX,
            0.1,
        ];
        let back = decode_f64s(&encode_f64s(&values)).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&values));
        assert!(decode_f64s(&[0; 7]).is_none());
    }
}
