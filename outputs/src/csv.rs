//! The samples of a run as CSV: one row per sample, one column per observable, a header whose names carry the units.

use std::fmt::Write as _;
use std::io::{self, Write};

use sim_core::columns::ColumnTable;
use sim_core::observe::Observables;

/// The columns of a hand's samples (sim-core's [`ColumnTable`], shared with the wasm bindings),
/// to format one sample at a time (e.g. for storage).
pub struct SampleColumns {
    table: ColumnTable,
}

impl SampleColumns {
    /// The columns for a hand with `n_joints` joints per finger.
    pub fn new(n_joints: [usize; 2]) -> Self {
        Self {
            table: ColumnTable::new(n_joints),
        }
    }

    /// The column table.
    pub fn table(&self) -> &ColumnTable {
        &self.table
    }

    /// The header line (no newline).
    pub fn header(&self) -> String {
        let keys: Vec<&str> = self
            .table
            .samples()
            .iter()
            .map(|c| c.key.as_str())
            .collect();
        keys.join(",")
    }

    /// One sample as a CSV line (no newline, cells as [`push_cell`] writes them); `values` is
    /// left holding the sample's values in column order (for callers that also need them).
    pub fn line(&self, o: &Observables, values: &mut Vec<f64>) -> String {
        let mut line = String::new();
        self.push_line(&mut line, o, values);
        line
    }

    fn push_line(&self, line: &mut String, o: &Observables, values: &mut Vec<f64>) {
        values.clear();
        self.table.sample_values(o, values);
        for (k, v) in values.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            push_cell(line, *v);
        }
    }
}

/// Appends one CSV cell: the shortest decimal that reads back to the same `f64` (`{:?}`), or
/// nothing for NaN and infinities.
pub fn push_cell(line: &mut String, v: f64) {
    if v.is_finite() {
        let _ = write!(line, "{v:?}");
    }
}

/// One cell of a result row, as the answers show it (the one formatting of the samples and
/// sweep CSV and of their JSON rows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Cell<'a> {
    /// A measured value: CSV as the shortest decimal that reads back to it, JSON as a number;
    /// empty / `null` for NaN and infinities (which neither can hold).
    Number(f64),
    /// A count or an index: an integer.
    Count(u64),
    /// A key (a status): as is.
    Key(&'a str),
    /// Free text (an error message): in CSV quoted, with `"` written `'`.
    Text(&'a str),
    /// A JSON value other than a number (a swept string or object): in CSV its JSON text,
    /// quoted as RFC 4180 says (`"` written `""`); in JSON the value itself.
    Json(&'a serde_json::Value),
    /// No value: empty / `null`.
    Empty,
}

/// Cells as one CSV line (no newline).
pub fn csv_line(cells: &[Cell<'_>]) -> String {
    let mut line = String::new();
    for (k, cell) in cells.iter().enumerate() {
        if k > 0 {
            line.push(',');
        }
        match *cell {
            Cell::Number(v) => push_cell(&mut line, v),
            Cell::Count(n) => line.push_str(&n.to_string()),
            Cell::Key(s) => line.push_str(s),
            Cell::Text(s) => {
                line.push('"');
                line.push_str(&s.replace('"', "'"));
                line.push('"');
            }
            Cell::Json(v) => {
                line.push('"');
                line.push_str(&v.to_string().replace('"', "\"\""));
                line.push('"');
            }
            Cell::Empty => {}
        }
    }
    line
}

/// The cell of a swept parameter's value: a number that an `f64` holds exactly as a number
/// (as every swept number was before values could be any JSON), anything else as JSON.
pub fn value_cell(v: &serde_json::Value) -> Cell<'_> {
    const EXACT: u64 = 1 << 53;
    let exact = v.is_f64()
        || v.as_i64().is_some_and(|i| i.unsigned_abs() <= EXACT)
        || v.as_u64().is_some_and(|u| u <= EXACT);
    match v.as_f64() {
        Some(x) if exact => Cell::Number(x),
        _ => Cell::Json(v),
    }
}

/// A cell as JSON.
pub fn json_cell(cell: Cell<'_>) -> serde_json::Value {
    match cell {
        Cell::Number(v) => json_number(v),
        Cell::Count(n) => serde_json::Value::from(n),
        Cell::Key(s) | Cell::Text(s) => serde_json::Value::from(s),
        Cell::Json(v) => v.clone(),
        Cell::Empty => serde_json::Value::Null,
    }
}

/// A number as JSON: null for NaN and infinities (which JSON cannot hold).
pub fn json_number(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}

/// Writes the header and one row per sample (see [`SampleColumns::line`]).
///
/// # Errors
/// The writer's I/O error.
pub fn write_samples(
    out: &mut impl Write,
    n_joints: [usize; 2],
    samples: &[Observables],
) -> io::Result<()> {
    let cols = SampleColumns::new(n_joints);
    writeln!(out, "{}", cols.header())?;
    let (mut line, mut values) = (String::new(), Vec::new());
    for o in samples {
        line.clear();
        cols.push_line(&mut line, o, &mut values);
        writeln!(out, "{line}")?;
    }
    Ok(())
}

/// The cells of one CSV line as [`csv_line`] writes them: split at commas outside quotes, a
/// quoted cell unquoted (`""` read as `"`).
pub fn cells(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(std::mem::take(&mut cell)),
            (c, _) => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::tests::paper_record;

    #[test]
    fn every_row_has_a_cell_per_column_and_the_values_read_back() {
        let run = paper_record(90.0, 0.3);
        let mut bytes = Vec::new();
        write_samples(&mut bytes, run.n_joints, &run.samples).expect("write");
        let text = String::from_utf8(bytes).expect("utf-8");
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().expect("header").split(',').collect();
        assert_eq!(header[0], "t_s");
        assert!(
            header.contains(&"f_c_1_n")
                && header.contains(&"q_2_3_rad")
                && header.contains(&"phi0_rad")
        );
        let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), run.samples.len());
        for (row, o) in rows.iter().zip(&run.samples) {
            assert_eq!(row.len(), header.len());
            let t: f64 = row[col("t_s")].parse().expect("t");
            assert_eq!(t, o.t_secs, "full precision");
            let f: f64 = row[col("f_1_n")].parse().expect("f");
            let l: f64 = row[col("lambda_1_n")].parse().expect("lambda");
            let fc: f64 = row[col("f_c_1_n")].parse().expect("f_c");
            assert!((libm::hypot(f, l) - fc).abs() < 1e-12);
        }
    }

    #[test]
    fn cells_read_back_what_csv_line_writes() {
        let json = serde_json::json!({"law": "tactile", "note": "a, \"b\""});
        let line = csv_line(&[
            Cell::Count(3),
            Cell::Json(&json),
            Cell::Number(0.5),
            Cell::Empty,
        ]);
        let cells = cells(&line);
        assert_eq!(cells.len(), 4);
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&cells[1]).unwrap(),
            json
        );
        assert_eq!(cells[2], "0.5");
        assert_eq!(cells[3], "");
    }
}
