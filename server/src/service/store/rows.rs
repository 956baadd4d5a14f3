//! The store-independent half of keeping results: whether results fit their job, a run's
//! samples cut into stored chunks of [`CHUNK_ROWS`] rows and read back from them, and a sweep
//! row as its stored cells. Both stores ([`super::sqlite`], [`super::postgres`]) write and read
//! results through these, so the bytes they keep are the same.

use super::schema::CHUNK_ROWS;
use super::table::{
    ResultRows, SweepRecord, decode_f64s, decode_parameters, encode_f64s, encode_parameters,
};
use super::{JobKind, JobResults, StoreError, StoreResult};

/// A stored count or index as `u64` (a negative one, which no store writes, reads as 0).
pub(super) fn to_u64(v: i64) -> u64 {
    u64::try_from(v).unwrap_or(0)
}

/// A count or index as the `i64` a database column holds.
pub(super) fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

/// Results fit their job: rows of its kind, each with a cell per column.
///
/// # Errors
/// [`StoreError::Mismatch`], naming the job and how.
pub(super) fn check_fits(id: &str, kind: JobKind, results: &JobResults) -> StoreResult<()> {
    let mismatch = |reason: String| StoreError::Mismatch {
        id: id.to_owned(),
        reason,
    };
    let of_kind = match &results.rows {
        ResultRows::Samples(_) => JobKind::Run,
        ResultRows::Sweep(_) => JobKind::Sweep,
    };
    if of_kind != kind {
        return Err(mismatch(format!(
            "rows of a {} for a {} job",
            of_kind.key(),
            kind.key()
        )));
    }
    let width = results.columns.len();
    match results.rows.iter().position(|r| r.width() != width) {
        Some(k) => Err(mismatch(format!("row {k} is not {width} cells wide"))),
        None => Ok(()),
    }
}

/// One stored chunk of a run's samples: `n_rows` rows of little-endian `f64`, row after row;
/// chunk `index` holds rows `index * CHUNK_ROWS ..`.
pub(super) struct SampleChunk {
    /// The chunk's number.
    pub index: i64,
    /// Rows in it.
    pub n_rows: i64,
    /// The values.
    pub vals: Vec<u8>,
}

/// Rows `first ..` of a run's samples as chunks (`first` is a multiple of [`CHUNK_ROWS`]).
pub(super) fn sample_chunks(first: u64, rows: &[Vec<f64>]) -> Vec<SampleChunk> {
    let chunk_rows = CHUNK_ROWS as u64;
    debug_assert_eq!(first % chunk_rows, 0, "samples are written in whole chunks");
    rows.chunks(CHUNK_ROWS)
        .enumerate()
        .map(|(k, chunk)| SampleChunk {
            index: to_i64(first / chunk_rows + k as u64),
            n_rows: to_i64(chunk.len() as u64),
            vals: chunk.iter().flat_map(|r| encode_f64s(r)).collect(),
        })
        .collect()
}

/// The chunks that hold rows `from .. from + limit`: the first and last chunk number, or
/// `None` for an empty range.
pub(super) fn chunks_of_range(from: u64, limit: u32) -> Option<(i64, i64)> {
    let chunk_rows = CHUNK_ROWS as u64;
    let end = from.saturating_add(u64::from(limit));
    (end > from).then(|| (to_i64(from / chunk_rows), to_i64((end - 1) / chunk_rows)))
}

/// Rows `from .. from + limit` of a run's samples, cut from the chunks that hold them (in
/// order).
///
/// # Errors
/// [`StoreError::Damaged`] for a chunk whose bytes are not whole rows.
pub(super) fn samples_in_range(
    id: &str,
    chunks: impl IntoIterator<Item = SampleChunk>,
    from: u64,
    limit: u32,
) -> StoreResult<Vec<Vec<f64>>> {
    let end = from.saturating_add(u64::from(limit));
    let mut rows = Vec::new();
    for SampleChunk {
        index,
        n_rows,
        vals,
    } in chunks
    {
        let (chunk, n_rows) = (to_u64(index), to_u64(n_rows));
        let values = decode_f64s(&vals)
            .filter(|v| n_rows > 0 && (v.len() as u64).is_multiple_of(n_rows))
            .ok_or_else(|| StoreError::Damaged {
                id: id.to_owned(),
                reason: format!("samples chunk {chunk}: {} bytes", vals.len()),
            })?;
        let width = values.len() / usize::try_from(n_rows).unwrap_or(usize::MAX);
        let first = chunk * CHUNK_ROWS as u64;
        for (k, row) in values.chunks_exact(width.max(1)).enumerate() {
            if (from..end).contains(&(first + k as u64)) {
                rows.push(row.to_vec());
            }
        }
    }
    Ok(rows)
}

/// A sweep row as stored: the parameters and final values as little-endian `f64`,
/// `stop_time_s` as one (or none), `parameters_json` the parameters as a JSON array when one is
/// not a number.
pub(super) struct StoredSweepRow {
    /// The row's place in the table.
    pub idx: i64,
    /// The sweep point's index.
    pub point: i64,
    /// The parameters as numbers.
    pub parameters: Vec<u8>,
    /// The run's status.
    pub status: String,
    /// When it stopped.
    pub stop_time_s: Option<Vec<u8>>,
    /// Its warnings.
    pub warnings: i64,
    /// Its error.
    pub error: Option<String>,
    /// Its final values.
    pub final_values: Vec<u8>,
    /// The parameters as JSON, when one is not a number.
    pub parameters_json: Option<String>,
}

impl StoredSweepRow {
    /// Row `idx` of a sweep's table.
    pub fn of(idx: u64, r: &SweepRecord) -> Self {
        let (parameters, parameters_json) = encode_parameters(&r.parameters);
        Self {
            idx: to_i64(idx),
            point: to_i64(r.index),
            parameters,
            status: r.status.clone(),
            stop_time_s: r.stop_time_s.map(|t| encode_f64s(&[t])),
            warnings: to_i64(r.warnings),
            error: r.error.clone(),
            final_values: encode_f64s(&r.values),
            parameters_json,
        }
    }

    /// The row as typed data.
    ///
    /// # Errors
    /// [`StoreError::Damaged`] for cells that do not decode.
    pub fn record(self, id: &str) -> StoreResult<SweepRecord> {
        let idx = self.idx;
        let damaged = |what: &str| StoreError::Damaged {
            id: id.to_owned(),
            reason: format!("sweep row {idx}: {what}"),
        };
        let stop_time_s = match self.stop_time_s.map(|b| decode_f64s(&b)) {
            None => None,
            Some(Some(v)) if v.len() == 1 => Some(v[0]),
            Some(_) => return Err(damaged("stop_time_s")),
        };
        Ok(SweepRecord {
            index: to_u64(self.point),
            parameters: decode_parameters(&self.parameters, self.parameters_json.as_deref())
                .ok_or_else(|| damaged("parameters"))?,
            status: self.status,
            stop_time_s,
            warnings: to_u64(self.warnings),
            error: self.error,
            values: decode_f64s(&self.final_values).ok_or_else(|| damaged("final values"))?,
        })
    }
}
