//! A sweep job's chunks: what a chunk claim names ([`ChunkSpan`]), what a chunk's run gives
//! back ([`ChunkResults`]) and what its commit did ([`ChunkCommit`]), and what both stores
//! share to split a sweep and to make its summary from its chunks. Invariant: a sweep's
//! chunks cover its runs `0..total` once each, in order of their index; the summary is made
//! only from every chunk's rows, in run order, in the transaction that completes the last.

use serde_json::Value;

use super::table::SweepRecord;
use super::{StoreError, StoreResult, StoredEvent};

/// A claimed chunk of a sweep: its index and its runs `first .. first + runs`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChunkSpan {
    /// Its index among the sweep's chunks, from 0.
    pub index: u64,
    /// The sweep's index of its first run.
    pub first: u64,
    /// How many runs it has.
    pub runs: u64,
}

/// What a chunk's runs produced: one typed row and one summary row (the JSON row of the
/// sweep's summary) per run, in run order, and the sweep's column keys and parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct ChunkResults {
    /// The sweep's column keys.
    pub columns: Vec<String>,
    /// The sweep's parameters (the summary's `parameters`).
    pub parameters: Vec<String>,
    /// Each run's row of the summary's `runs`.
    pub runs: Vec<Value>,
    /// Each run's row of the result table.
    pub rows: Vec<SweepRecord>,
}

/// A chunk committed: the progress events logged with it, in order, and whether it was the
/// sweep's last (the job succeeded in the same transaction).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChunkCommit {
    /// One progress event per run of the chunk.
    pub events: Vec<StoredEvent>,
    /// The job succeeded with this chunk.
    pub finished: bool,
}

/// Makes the text of a chunk's progress event from its event id, the sweep's runs done with
/// it (over all chunks) and its run's position in the chunk.
pub type ChunkEventMessage<'a> = dyn FnMut(u64, u64, usize) -> String + 'a;

/// The chunks `(first, runs)` of a sweep of `total` runs, `size` runs each (the last fewer);
/// one empty chunk for an empty sweep, so that its commit completes the job.
pub(super) fn split(total: u64, size: u64) -> Vec<(u64, u64)> {
    let size = size.max(1);
    if total == 0 {
        return vec![(0, 0)];
    }
    (0..total.div_ceil(size))
        .map(|k| (k * size, size.min(total - k * size)))
        .collect()
}

/// Checks that a chunk's results have one row of each kind per run of the chunk.
pub(super) fn check_chunk(id: &str, runs: u64, results: &ChunkResults) -> StoreResult<()> {
    let fits = |n: usize| u64::try_from(n).is_ok_and(|n| n == runs);
    if !fits(results.rows.len()) || !fits(results.runs.len()) {
        return Err(StoreError::Mismatch {
            id: id.to_owned(),
            reason: format!(
                "a chunk of {runs} runs with {} rows and {} summary rows",
                results.rows.len(),
                results.runs.len()
            ),
        });
    }
    Ok(())
}

/// The JSON text of a chunk's summary rows, as stored with its done state.
pub(super) fn runs_text(results: &ChunkResults) -> String {
    Value::from(results.runs.clone()).to_string()
}

/// The sweep's summary, `{"runs": [...], "parameters": [...]}`, from its chunks' stored
/// summary rows in chunk order (the same text as a sweep run whole makes).
pub(super) fn summary(id: &str, chunks: &[String], parameters: &[String]) -> StoreResult<String> {
    let mut runs = Vec::new();
    for text in chunks {
        match serde_json::from_str::<Value>(text) {
            Ok(Value::Array(rows)) => runs.extend(rows),
            Ok(_) | Err(_) => {
                return Err(StoreError::Damaged {
                    id: id.to_owned(),
                    reason: "a chunk's summary rows are not a JSON array".into(),
                });
            }
        }
    }
    Ok(serde_json::json!({ "runs": runs, "parameters": parameters }).to_string())
}

/// The column keys as stored (a JSON array).
pub(super) fn columns_text(columns: &[String]) -> String {
    Value::from(columns.to_vec()).to_string()
}

#[cfg(test)]
mod tests {
    use super::split;

    #[test]
    fn chunks_cover_every_run_once_in_order() {
        assert_eq!(split(10, 4), [(0, 4), (4, 4), (8, 2)]);
        assert_eq!(split(8, 4), [(0, 4), (4, 4)]);
        assert_eq!(split(3, 25), [(0, 3)]);
        assert_eq!(split(0, 25), [(0, 0)]);
        assert_eq!(split(2, 0), [(0, 1), (1, 1)], "a size of 0 counts as 1");
    }
}
