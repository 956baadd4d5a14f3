//! A sweep's rows as Apache Parquet (feature `parquet`): the columns of the sweep CSV, typed —
//! `index` and `warnings` as `UInt64`, a parameter as `Float64` when all its values are numbers
//! and as its JSON text (`Utf8`) otherwise, `status` and `error` as `Utf8`, `stop_time_s` and the
//! final values as `Float64`, null where the CSV cell is empty (no value, NaN, infinities).
//! Written a row group at a time, so memory stays flat.

use std::io::Write;
use std::sync::Arc;

use arrow_array::builder::{Float64Builder, StringBuilder, UInt64Builder};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::errors::ParquetError;

use crate::outputs::csv::{Cell, value_cell};
use crate::outputs::sweep_rows::SweepRecord;

/// Rows per row group.
const GROUP_ROWS: usize = 4096;

/// Writes sweep rows as Parquet.
pub struct ParquetRows<W: Write + Send> {
    writer: ArrowWriter<W>,
    schema: SchemaRef,
    numeric: Vec<bool>,
    rows: Vec<SweepRecord>,
}

impl<W: Write + Send> ParquetRows<W> {
    /// A writer of rows with the sweep CSV's column `keys`, whose parameters are numeric as
    /// `numeric` says (one flag per parameter).
    ///
    /// # Errors
    /// Parquet's, or keys that are not a sweep's.
    pub fn new(out: W, keys: &[String], numeric: &[bool]) -> Result<Self, ParquetError> {
        let p = numeric.len();
        if keys.len() < p + 5 {
            return Err(ParquetError::General(format!(
                "{} columns for {p} parameters: not a sweep's",
                keys.len()
            )));
        }
        let field = |k: &String, t: DataType, nullable: bool| Field::new(k.as_str(), t, nullable);
        let mut fields = vec![field(&keys[0], DataType::UInt64, false)];
        for (k, n) in keys[1..=p].iter().zip(numeric) {
            fields.push(if *n {
                field(k, DataType::Float64, false)
            } else {
                field(k, DataType::Utf8, false)
            });
        }
        fields.push(field(&keys[p + 1], DataType::Utf8, false));
        fields.push(field(&keys[p + 2], DataType::Float64, true));
        fields.push(field(&keys[p + 3], DataType::UInt64, false));
        fields.push(field(&keys[p + 4], DataType::Utf8, true));
        fields.extend(
            keys[p + 5..]
                .iter()
                .map(|k| field(k, DataType::Float64, true)),
        );
        let schema: SchemaRef = Arc::new(Schema::new(fields));
        Ok(Self {
            writer: ArrowWriter::try_new(out, schema.clone(), None)?,
            schema,
            numeric: numeric.to_vec(),
            rows: Vec::with_capacity(GROUP_ROWS),
        })
    }

    /// Adds a row (written with its row group).
    ///
    /// # Errors
    /// Parquet's, or a row of another sweep's shape.
    pub fn push(&mut self, row: SweepRecord) -> Result<(), ParquetError> {
        self.rows.push(row);
        if self.rows.len() >= GROUP_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the last row group and the footer.
    ///
    /// # Errors
    /// Parquet's.
    pub fn finish(mut self) -> Result<(), ParquetError> {
        self.flush()?;
        self.writer.close()?;
        Ok(())
    }

    fn flush(&mut self) -> Result<(), ParquetError> {
        if self.rows.is_empty() {
            return Ok(());
        }
        let rows = std::mem::take(&mut self.rows);
        let n_values = self.schema.fields().len() - self.numeric.len() - 5;
        let finite = |v: f64| v.is_finite().then_some(v);
        let mut columns: Vec<ArrayRef> = Vec::with_capacity(self.schema.fields().len());
        let mut index = UInt64Builder::new();
        index.extend(rows.iter().map(|r| Some(r.index)));
        columns.push(Arc::new(index.finish()));
        for (k, numeric) in self.numeric.iter().enumerate() {
            if *numeric {
                let mut b = Float64Builder::new();
                b.extend(
                    rows.iter()
                        .map(|r| r.parameters.get(k).and_then(serde_json::Value::as_f64)),
                );
                columns.push(Arc::new(b.finish()));
            } else {
                let mut b = StringBuilder::new();
                for r in &rows {
                    b.append_option(r.parameters.get(k).map(|v| match value_cell(v) {
                        Cell::Number(x) => format!("{x:?}"),
                        _ => v.to_string(),
                    }));
                }
                columns.push(Arc::new(b.finish()));
            }
        }
        let mut status = StringBuilder::new();
        let mut stop = Float64Builder::new();
        let mut warnings = UInt64Builder::new();
        let mut error = StringBuilder::new();
        for r in &rows {
            status.append_value(&r.status);
            stop.append_option(r.stop_time_s.and_then(finite));
            warnings.append_value(r.warnings);
            error.append_option(r.error.as_deref());
        }
        columns.push(Arc::new(status.finish()));
        columns.push(Arc::new(stop.finish()));
        columns.push(Arc::new(warnings.finish()));
        columns.push(Arc::new(error.finish()));
        for k in 0..n_values {
            let mut b = Float64Builder::new();
            b.extend(
                rows.iter()
                    .map(|r| r.values.get(k).copied().and_then(finite)),
            );
            columns.push(Arc::new(b.finish()));
        }
        let batch = RecordBatch::try_new(self.schema.clone(), columns)?;
        self.writer.write(&batch)
    }
}
