//! The embedded SQLite implementation of [`JobStore`]: one file in WAL mode, foreign keys so
//! that deleting a job deletes its results and artifacts, results written in one transaction
//! with the `succeeded` state. The tables are migration 1 of [`super::migrate`]; a database of
//! the hand-rolled versions before migrations is converted by [`super::schema`].

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rusqlite::{Connection, OptionalExtension, TransactionBehavior, params};

use super::events;
use super::migrate;
use super::rows::{
    SampleChunk, StoredSweepRow, check_fits, chunks_of_range, sample_chunks, samples_in_range,
    to_i64, to_u64,
};
use super::schema::upgrade;
use super::sqlite_chunks::{self, NOW_MS};
use super::table::{ResultRows, SweepRecord};
use super::{
    ChunkCommit, ChunkEventMessage, ChunkResults, Claim, Inserted, JobKind, JobResults, JobState,
    JobStore, Lease, NewJob, StoreError, StoreResult, StoredEvent, StoredJob,
};

/// The embedded SQLite store (one file, WAL journal: a committed job survives `kill -9`).
pub struct SqliteStore {
    conn: Mutex<Connection>,
}

/// The database file's name in a data folder.
pub const FILE_NAME: &str = "grasplab.sqlite3";

const COLUMNS: &str = "seq, id, kind, state, spec, content_hash, idempotency_key, progress_done, \
                       progress_total, error, created_at, started_at, finished_at";

fn job_of(row: &rusqlite::Row<'_>) -> rusqlite::Result<StoredJob> {
    let kind: String = row.get(2)?;
    let state: String = row.get(3)?;
    let bad = |col: usize, v: &str| {
        rusqlite::Error::FromSqlConversionFailure(
            col,
            rusqlite::types::Type::Text,
            format!("unknown value {v:?}").into(),
        )
    };
    Ok(StoredJob {
        seq: row.get(0)?,
        id: row.get(1)?,
        kind: JobKind::from_key(&kind).ok_or_else(|| bad(2, &kind))?,
        state: JobState::from_key(&state).ok_or_else(|| bad(3, &state))?,
        spec: row.get(4)?,
        content_hash: row.get(5)?,
        idempotency_key: row.get(6)?,
        progress: (to_u64(row.get(7)?), to_u64(row.get(8)?)),
        error: row.get(9)?,
        created_at: row.get(10)?,
        started_at: row.get(11)?,
        finished_at: row.get(12)?,
    })
}

impl SqliteStore {
    /// Opens (or creates) `grasplab.sqlite3` in `data_dir`.
    ///
    /// # Errors
    /// The folder or the database cannot be created or opened, or its migrations fail.
    pub fn open(data_dir: &Path) -> StoreResult<Self> {
        Self::open_file(&data_dir.join(FILE_NAME))
    }

    /// Opens (or creates) the database file `file` (and its folder), and migrates it holding
    /// an exclusive lock on `<file>.lock` beside it: stores opening one file at once migrate it
    /// once.
    ///
    /// # Errors
    /// The folder, the lock or the database cannot be created or opened, or its migrations
    /// fail.
    pub fn open_file(file: &Path) -> StoreResult<Self> {
        if let Some(dir) = file.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|source| StoreError::CreateDir {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        let mut lock_path = file.as_os_str().to_owned();
        lock_path.push(".lock");
        let lock_path = PathBuf::from(lock_path);
        let lock_failed = |source| StoreError::Lock {
            path: lock_path.clone(),
            source,
        };
        let lock = File::options()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock_path)
            .map_err(lock_failed)?;
        lock.lock().map_err(lock_failed)?;
        let store = Self::with(Connection::open(file)?, &file.display().to_string());
        drop(lock);
        store
    }

    /// An in-memory store (tests).
    ///
    /// # Errors
    /// SQLite failure.
    pub fn in_memory() -> StoreResult<Self> {
        Self::with(Connection::open_in_memory()?, ":memory:")
    }

    fn with(mut conn: Connection, database: &str) -> StoreResult<Self> {
        // WAL + NORMAL: a committed transaction survives a killed process; foreign keys make
        // deleting a job delete its rows and artifacts.
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        let baseline = upgrade(&mut conn, database)?;
        migrate::sqlite(&mut conn, database, baseline)?;
        Ok(Self {
            conn: Mutex::new(conn),
        })
    }

    pub(super) fn conn(&self) -> StoreResult<std::sync::MutexGuard<'_, Connection>> {
        self.conn.lock().map_err(|_| StoreError::Poisoned)
    }

    fn seq_of(conn: &Connection, id: &str) -> StoreResult<Option<i64>> {
        Ok(conn
            .query_row("SELECT seq FROM jobs WHERE id = ?1", [id], |r| r.get(0))
            .optional()?)
    }

    fn seq_kind_of(conn: &Connection, id: &str) -> StoreResult<Option<(i64, JobKind)>> {
        let found: Option<(i64, String)> = conn
            .query_row("SELECT seq, kind FROM jobs WHERE id = ?1", [id], |r| {
                Ok((r.get(0)?, r.get(1)?))
            })
            .optional()?;
        found
            .map(|(seq, kind)| {
                JobKind::from_key(&kind)
                    .map(|k| (seq, k))
                    .ok_or_else(|| StoreError::Damaged {
                        id: id.to_owned(),
                        reason: format!("kind {kind:?}"),
                    })
            })
            .transpose()
    }
}

/// True if job `seq` runs under the fencing token `fence` (no newer start, no cancel).
fn runs_under(conn: &Connection, seq: i64, fence: u64) -> StoreResult<bool> {
    Ok(conn
        .query_row(
            "SELECT 1 FROM jobs WHERE seq = ?1 AND state = 'running' AND fence = ?2",
            params![seq, to_i64(fence)],
            |_| Ok(()),
        )
        .optional()?
        .is_some())
}

/// Writes rows `first ..` of a job's result table. A run's samples are written in chunks of
/// [`super::schema::CHUNK_ROWS`], so `first` is a multiple of it.
pub(super) fn insert_rows(
    conn: &Connection,
    seq: i64,
    first: u64,
    rows: &ResultRows,
) -> StoreResult<()> {
    match rows {
        ResultRows::Samples(rows) => {
            let mut insert = conn.prepare_cached(
                "INSERT INTO samples (job_seq, chunk, n_rows, vals) VALUES (?1, ?2, ?3, ?4)",
            )?;
            for c in sample_chunks(first, rows) {
                insert.execute(params![seq, c.index, c.n_rows, c.vals])?;
            }
        }
        ResultRows::Sweep(rows) => {
            let mut insert = conn.prepare_cached(
                "INSERT INTO sweep_rows (job_seq, idx, point, parameters, status, stop_time_s, \
                 warnings, error, final_values, parameters_json) \
                 VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)",
            )?;
            for (k, r) in rows.iter().enumerate() {
                let r = StoredSweepRow::of(first + k as u64, r);
                insert.execute(params![
                    seq,
                    r.idx,
                    r.point,
                    r.parameters,
                    r.status,
                    r.stop_time_s,
                    r.warnings,
                    r.error,
                    r.final_values,
                    r.parameters_json,
                ])?;
            }
        }
    }
    Ok(())
}

/// Rows `from .. from + limit` of a run's samples: the chunks that hold them, cut to the range.
fn read_samples(
    conn: &Connection,
    id: &str,
    seq: i64,
    from: u64,
    limit: u32,
) -> StoreResult<Vec<Vec<f64>>> {
    let Some((first, last)) = chunks_of_range(from, limit) else {
        return Ok(Vec::new());
    };
    let mut stmt = conn.prepare_cached(
        "SELECT chunk, n_rows, vals FROM samples WHERE job_seq = ?1 AND chunk >= ?2 \
         AND chunk <= ?3 ORDER BY chunk",
    )?;
    let chunks = stmt
        .query_map(params![seq, first, last], |r| {
            Ok(SampleChunk {
                index: r.get(0)?,
                n_rows: r.get(1)?,
                vals: r.get(2)?,
            })
        })?
        .collect::<Result<Vec<_>, _>>()?;
    samples_in_range(id, chunks, from, limit)
}

/// Rows `from .. from + limit` of a sweep's table.
fn read_sweep(
    conn: &Connection,
    id: &str,
    seq: i64,
    from: u64,
    limit: u32,
) -> StoreResult<Vec<SweepRecord>> {
    let mut stmt = conn.prepare_cached(
        "SELECT idx, point, parameters, status, stop_time_s, warnings, error, final_values, \
         parameters_json FROM sweep_rows WHERE job_seq = ?1 AND idx >= ?2 ORDER BY idx LIMIT ?3",
    )?;
    let rows = stmt
        .query_map(params![seq, to_i64(from), limit], |r| {
            Ok(StoredSweepRow {
                idx: r.get(0)?,
                point: r.get(1)?,
                parameters: r.get(2)?,
                status: r.get(3)?,
                stop_time_s: r.get(4)?,
                warnings: r.get(5)?,
                error: r.get(6)?,
                final_values: r.get(7)?,
                parameters_json: r.get(8)?,
            })
        })?
        .collect::<Result<Vec<_>, _>>()?;
    rows.into_iter().map(|r| r.record(id)).collect()
}

impl JobStore for SqliteStore {
    fn insert(&self, job: &NewJob) -> StoreResult<Inserted> {
        let mut conn = self.conn()?;
        let tx = conn.transaction()?;
        if let Some(key) = &job.idempotency_key {
            let existing = tx
                .query_row(
                    &format!("SELECT {COLUMNS} FROM jobs WHERE idempotency_key = ?1"),
                    [key],
                    job_of,
                )
                .optional()?;
            if let Some(existing) = existing {
                return Ok(Inserted::Existing(existing));
            }
        }
        tx.execute(
            "INSERT INTO jobs (id, kind, state, spec, content_hash, idempotency_key, \
             progress_total, created_at) VALUES (?1, ?2, 'queued', ?3, ?4, ?5, ?6, ?7)",
            params![
                job.id,
                job.kind.key(),
                job.spec,
                job.content_hash,
                job.idempotency_key,
                to_i64(job.total),
                job.created_at
            ],
        )?;
        let stored = tx.query_row(
            &format!("SELECT {COLUMNS} FROM jobs WHERE id = ?1"),
            [&job.id],
            job_of,
        )?;
        tx.commit()?;
        Ok(Inserted::New(stored))
    }

    fn get(&self, id: &str) -> StoreResult<Option<StoredJob>> {
        Ok(self
            .conn()?
            .query_row(
                &format!("SELECT {COLUMNS} FROM jobs WHERE id = ?1"),
                [id],
                job_of,
            )
            .optional()?)
    }

    fn list(&self, state: Option<JobState>, after: i64, limit: u32) -> StoreResult<Vec<StoredJob>> {
        let conn = self.conn()?;
        let mut stmt = conn.prepare_cached(&format!(
            "SELECT {COLUMNS} FROM jobs WHERE seq > ?1 AND (?2 IS NULL OR state = ?2) \
             ORDER BY seq LIMIT ?3"
        ))?;
        let rows = stmt.query_map(params![after, state.map(JobState::key), limit], job_of)?;
        Ok(rows.collect::<Result<_, _>>()?)
    }

    fn count_by_state(&self) -> StoreResult<Vec<(JobState, u64)>> {
        let conn = self.conn()?;
        let mut stmt = conn.prepare_cached("SELECT state, COUNT(*) FROM jobs GROUP BY state")?;
        let counted: Vec<(String, i64)> = stmt
            .query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?
            .collect::<Result<_, _>>()?;
        Ok(JobState::ALL
            .into_iter()
            .map(|s| {
                let n = counted
                    .iter()
                    .find(|(k, _)| k == s.key())
                    .map_or(0, |(_, n)| to_u64(*n));
                (s, n)
            })
            .collect())
    }

    fn claim(&self, lease: &Lease, at: &str, sweep_chunk_runs: u64) -> StoreResult<Option<Claim>> {
        let mut conn = self.conn()?;
        // Immediate: the write lock from the first statement, so two processes on one file
        // claim one after the other.
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let claim = sqlite_chunks::claim(&tx, lease, at, sweep_chunk_runs)?;
        tx.commit()?;
        Ok(claim)
    }

    fn renew_chunk(
        &self,
        id: &str,
        chunk: u64,
        fence: u64,
        lease: &Lease,
        done: u64,
    ) -> StoreResult<bool> {
        let mut conn = self.conn()?;
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let renewed = sqlite_chunks::renew(&tx, id, chunk, fence, lease, done)?;
        tx.commit()?;
        Ok(renewed)
    }

    fn commit_chunk(
        &self,
        id: &str,
        chunk: u64,
        fence: u64,
        at: &str,
        results: &ChunkResults,
        message: &mut ChunkEventMessage<'_>,
    ) -> StoreResult<Option<ChunkCommit>> {
        let mut conn = self.conn()?;
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let committed = sqlite_chunks::commit(&tx, id, chunk, fence, at, results, message)?;
        tx.commit()?;
        Ok(committed)
    }

    fn fail_chunk(
        &self,
        id: &str,
        chunk: u64,
        fence: u64,
        at: &str,
        error_json: &str,
    ) -> StoreResult<bool> {
        let mut conn = self.conn()?;
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let failed = sqlite_chunks::fail(&tx, id, chunk, fence, at, error_json)?;
        tx.commit()?;
        Ok(failed)
    }

    fn requeue_chunk(&self, id: &str, chunk: u64, fence: u64) -> StoreResult<bool> {
        let mut conn = self.conn()?;
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let requeued = sqlite_chunks::requeue(&tx, id, chunk, fence)?;
        tx.commit()?;
        Ok(requeued)
    }

    fn start(&self, id: &str, lease: &Lease, at: &str) -> StoreResult<Option<u64>> {
        let fence: Option<i64> = self
            .conn()?
            .query_row(
                &format!(
                    "UPDATE jobs SET state = 'running', started_at = ?2, progress_done = 0, \
                     fence = fence + 1, lease_owner = ?3, lease_expires_ms = {NOW_MS} + ?4 \
                     WHERE id = ?1 AND state = 'queued' RETURNING fence"
                ),
                params![id, at, lease.owner, lease.millis()],
                |r| r.get(0),
            )
            .optional()?;
        Ok(fence.map(to_u64))
    }

    fn renew(&self, id: &str, fence: u64, lease: &Lease, done: u64) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            &format!(
                "UPDATE jobs SET lease_expires_ms = {NOW_MS} + ?3, progress_done = ?4 \
                 WHERE id = ?1 AND state = 'running' AND fence = ?2"
            ),
            params![id, to_i64(fence), lease.millis(), to_i64(done)],
        )?;
        Ok(n == 1)
    }

    fn succeed(&self, id: &str, fence: u64, at: &str, results: &JobResults) -> StoreResult<bool> {
        let mut conn = self.conn()?;
        let tx = conn.transaction()?;
        let (seq, kind) = Self::seq_kind_of(&tx, id)?
            .ok_or_else(|| StoreError::Vanished { id: id.to_owned() })?;
        if !runs_under(&tx, seq, fence)? {
            return Ok(false);
        }
        check_fits(id, kind, results)?;
        insert_rows(&tx, seq, 0, &results.rows)?;
        tx.execute(
            "UPDATE jobs SET state = 'succeeded', finished_at = ?2, summary = ?3, columns = ?4, \
             progress_done = progress_total WHERE seq = ?1",
            params![
                seq,
                at,
                results.summary,
                serde_json::Value::from(results.columns.clone()).to_string()
            ],
        )?;
        tx.commit()?;
        Ok(true)
    }

    fn fail(&self, id: &str, fence: u64, at: &str, error_json: &str) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "UPDATE jobs SET state = 'failed', finished_at = ?3, error = ?4 \
             WHERE id = ?1 AND state = 'running' AND fence = ?2",
            params![id, to_i64(fence), at, error_json],
        )?;
        Ok(n == 1)
    }

    fn cancel(&self, id: &str, at: &str) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "UPDATE jobs SET state = 'canceled', finished_at = ?2 \
             WHERE id = ?1 AND state IN ('queued', 'running')",
            params![id, at],
        )?;
        Ok(n == 1)
    }

    fn requeue(&self, id: &str, fence: u64) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "UPDATE jobs SET state = 'queued', started_at = NULL, progress_done = 0, \
             lease_owner = NULL, lease_expires_ms = NULL \
             WHERE id = ?1 AND state = 'running' AND fence = ?2",
            params![id, to_i64(fence)],
        )?;
        Ok(n == 1)
    }

    fn delete(&self, id: &str) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "DELETE FROM jobs WHERE id = ?1 AND state IN ('succeeded', 'failed', 'canceled')",
            [id],
        )?;
        Ok(n == 1)
    }

    fn recover(&self, _lease: &Lease) -> StoreResult<u64> {
        // One node's store: whatever runs, ran in a process of this node that is gone.
        let mut conn = self.conn()?;
        let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate)?;
        let n = sqlite_chunks::recover(&tx)?;
        tx.commit()?;
        Ok(n)
    }

    fn summary(&self, id: &str) -> StoreResult<Option<String>> {
        Ok(self
            .conn()?
            .query_row("SELECT summary FROM jobs WHERE id = ?1", [id], |r| r.get(0))
            .optional()?
            .flatten())
    }

    fn columns(&self, id: &str) -> StoreResult<Option<Vec<String>>> {
        let text: Option<String> = self
            .conn()?
            .query_row("SELECT columns FROM jobs WHERE id = ?1", [id], |r| r.get(0))
            .optional()?
            .flatten();
        text.map(|t| {
            serde_json::from_str(&t).map_err(|e| StoreError::Damaged {
                id: id.to_owned(),
                reason: format!("column keys: {e}"),
            })
        })
        .transpose()
    }

    fn rows(&self, id: &str, from: u64, limit: u32) -> StoreResult<ResultRows> {
        let conn = self.conn()?;
        Ok(match Self::seq_kind_of(&conn, id)? {
            None => ResultRows::Samples(Vec::new()),
            Some((seq, JobKind::Run)) => {
                ResultRows::Samples(read_samples(&conn, id, seq, from, limit)?)
            }
            Some((seq, JobKind::Sweep)) => {
                ResultRows::Sweep(read_sweep(&conn, id, seq, from, limit)?)
            }
        })
    }

    fn artifact(&self, id: &str, name: &str) -> StoreResult<Option<Vec<u8>>> {
        Ok(self
            .conn()?
            .query_row(
                "SELECT a.content FROM artifacts a JOIN jobs j ON a.job_seq = j.seq \
                 WHERE j.id = ?1 AND a.name = ?2",
                [id, name],
                |r| r.get(0),
            )
            .optional()?)
    }

    fn put_artifact(&self, id: &str, name: &str, bytes: &[u8]) -> StoreResult<()> {
        let conn = self.conn()?;
        let Some(seq) = Self::seq_of(&conn, id)? else {
            return Ok(());
        };
        conn.execute(
            "INSERT OR REPLACE INTO artifacts (job_seq, name, content) VALUES (?1, ?2, ?3)",
            params![seq, name, bytes],
        )?;
        Ok(())
    }

    fn append_event(
        &self,
        id: &str,
        is_final: bool,
        message: &mut dyn FnMut(u64) -> String,
    ) -> StoreResult<Option<u64>> {
        events::append(&*self.conn()?, id, is_final, message)
    }

    fn events_after(&self, id: &str, after: u64, limit: u32) -> StoreResult<Vec<StoredEvent>> {
        events::after(&*self.conn()?, id, after, limit)
    }

    fn event_log_end(&self, id: &str) -> StoreResult<(u64, bool)> {
        events::end(&*self.conn()?, id)
    }

    /// The file is local: no connection to wait for (`timeout` unused; the caller bounds a
    /// wait behind a long transaction).
    fn ping(&self, _timeout: std::time::Duration) -> StoreResult<()> {
        self.conn()?.query_row("SELECT 1", [], |_| Ok(()))?;
        Ok(())
    }

    fn delete_finished_before(&self, cutoff: &str) -> StoreResult<u64> {
        let n = self.conn()?.execute(
            "DELETE FROM jobs WHERE state IN ('succeeded', 'failed', 'canceled') \
             AND finished_at < ?1",
            [cutoff],
        )?;
        Ok(n as u64)
    }
}
