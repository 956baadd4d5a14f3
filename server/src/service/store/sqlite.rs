//! The embedded SQLite implementation of [`JobStore`]: one file in WAL mode, foreign keys so
//! that deleting a job deletes its results and artifacts, results written in one transaction
//! with the `succeeded` state. The tables are migration 1 of [`super::migrate`]; a database of
//! the hand-rolled versions before migrations is converted by [`super::schema`].

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use rusqlite::{Connection, OptionalExtension, params};

use super::events;
use super::migrate;
use super::rows::{
    SampleChunk, StoredSweepRow, check_fits, chunks_of_range, sample_chunks, samples_in_range,
    to_i64, to_u64,
};
use super::schema::upgrade;
use super::table::{ResultRows, SweepRecord};
use super::{
    Inserted, JobKind, JobResults, JobState, JobStore, NewJob, StoreError, StoreResult,
    StoredEvent, StoredJob,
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

    fn start(&self, id: &str, at: &str) -> StoreResult<Option<u64>> {
        let fence: Option<i64> = self
            .conn()?
            .query_row(
                "UPDATE jobs SET state = 'running', started_at = ?2, progress_done = 0, \
                 fence = fence + 1 WHERE id = ?1 AND state = 'queued' RETURNING fence",
                params![id, at],
                |r| r.get(0),
            )
            .optional()?;
        Ok(fence.map(to_u64))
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
            "UPDATE jobs SET state = 'queued', started_at = NULL, progress_done = 0 \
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

    fn recover(&self) -> StoreResult<Vec<String>> {
        let mut conn = self.conn()?;
        let tx = conn.transaction()?;
        tx.execute(
            "UPDATE jobs SET state = 'queued', started_at = NULL, progress_done = 0 \
             WHERE state = 'running'",
            [],
        )?;
        let ids = {
            let mut stmt = tx.prepare("SELECT id FROM jobs WHERE state = 'queued' ORDER BY seq")?;
            stmt.query_map([], |r| r.get(0))?
                .collect::<Result<Vec<String>, _>>()?
        };
        tx.commit()?;
        Ok(ids)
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
}

#[cfg(test)]
mod tests {
    use super::super::schema::CHUNK_ROWS;
    use super::*;

    fn new_job(id: &str, key: Option<&str>) -> NewJob {
        NewJob {
            id: id.into(),
            kind: JobKind::Run,
            spec: "{}".into(),
            content_hash: "h".into(),
            idempotency_key: key.map(str::to_owned),
            total: 10,
            created_at: "2026-01-01T00:00:00Z".into(),
        }
    }

    #[test]
    fn a_job_goes_through_its_life_and_its_results_land_with_succeeded() {
        let store = SqliteStore::in_memory().unwrap();
        let Inserted::New(job) = store.insert(&new_job("a", None)).unwrap() else {
            panic!("new job expected");
        };
        assert_eq!(job.state, JobState::Queued);
        assert_eq!(store.start("a", "t1").unwrap(), Some(1));
        assert_eq!(
            store.start("a", "t1").unwrap(),
            None,
            "only a queued job starts"
        );
        let results = JobResults {
            summary: "{\"status\":\"finished\"}".into(),
            columns: vec!["t_s".into(), "f".into()],
            rows: ResultRows::Samples((0..5).map(|i| vec![f64::from(i), 4.0]).collect()),
        };
        assert!(store.succeed("a", 1, "t2", &results).unwrap());
        let job = store.get("a").unwrap().unwrap();
        assert_eq!(job.state, JobState::Succeeded);
        assert_eq!(job.progress, (10, 10));
        assert_eq!(
            store.rows("a", 3, 10).unwrap(),
            ResultRows::Samples(vec![vec![3.0, 4.0], vec![4.0, 4.0]])
        );
        assert_eq!(
            store.columns("a").unwrap(),
            Some(vec!["t_s".to_owned(), "f".to_owned()])
        );
        assert!(
            !store.cancel("a", "t3").unwrap(),
            "a finished job is not canceled"
        );
        store.put_artifact("a", "fig.svg", b"<svg/>").unwrap();
        assert_eq!(store.artifact("a", "fig.svg").unwrap().unwrap(), b"<svg/>");
        assert!(store.delete("a").unwrap());
        assert!(store.get("a").unwrap().is_none());
        assert!(store.rows("a", 0, 10).unwrap().is_empty());
        let left: i64 = store
            .conn()
            .unwrap()
            .query_row("SELECT COUNT(*) FROM samples", [], |r| r.get(0))
            .unwrap();
        assert_eq!(left, 0, "deleting a job deletes its samples");
    }

    fn bits(rows: &ResultRows) -> Vec<Vec<u64>> {
        match rows {
            ResultRows::Samples(rows) => rows
                .iter()
                .map(|r| r.iter().map(|v| v.to_bits()).collect())
                .collect(),
            ResultRows::Sweep(rows) => rows
                .iter()
                .map(|r| {
                    let mut b = vec![r.index, r.warnings];
                    b.extend(
                        r.parameters
                            .iter()
                            .map(|v| sim_core::hash::fnv1a64(v.to_string().as_bytes())),
                    );
                    b.extend(r.stop_time_s.map(f64::to_bits));
                    b.extend(r.values.iter().map(|v| v.to_bits()));
                    b
                })
                .collect(),
        }
    }

    /// Values that text formats lose or bend: NaN (with its sign and payload), infinities,
    /// `-0.0`, subnormals, the extremes.
    const SPECIAL: [f64; 10] = [
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7ff8_0000_dead_beef),
        f64::INFINITY,
        f64::NEG_INFINITY,
        -0.0,
        5e-324,
        f64::MIN_POSITIVE / 3.0,
        f64::MAX,
        -0.1,
    ];

    #[test]
    fn samples_come_back_bit_for_bit_from_any_range() {
        let store = SqliteStore::in_memory().unwrap();
        store.insert(&new_job("a", None)).unwrap();
        assert_eq!(store.start("a", "t").unwrap(), Some(1));
        // More rows than two chunks, each row a rotation of the special values.
        let n = 2 * CHUNK_ROWS + 7;
        let rows: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let mut r = SPECIAL.to_vec();
                r.rotate_left(i % SPECIAL.len());
                r.push(i as f64);
                r
            })
            .collect();
        let columns: Vec<String> = (0..=SPECIAL.len()).map(|k| format!("c{k}")).collect();
        let results = JobResults {
            summary: "{}".into(),
            columns,
            rows: ResultRows::Samples(rows.clone()),
        };
        assert!(store.succeed("a", 1, "t", &results).unwrap());
        let all = ResultRows::Samples(rows.clone());
        assert_eq!(bits(&store.rows("a", 0, 10_000).unwrap()), bits(&all));
        for (from, limit) in [(0, 1), (99, 2), (100, 100), (150, 500), (n as u64 - 1, 9)] {
            let start = usize::try_from(from).unwrap();
            let end = (start + limit as usize).min(n);
            let want = ResultRows::Samples(rows[start..end].to_vec());
            let got = store.rows("a", from, limit).unwrap();
            assert_eq!(bits(&got), bits(&want), "rows {from} +{limit}");
        }
        assert!(store.rows("a", n as u64, 10).unwrap().is_empty());
        assert!(store.rows("a", 5, 0).unwrap().is_empty());
    }

    #[test]
    fn sweep_rows_come_back_bit_for_bit() {
        let store = SqliteStore::in_memory().unwrap();
        let mut job = new_job("s", None);
        job.kind = JobKind::Sweep;
        store.insert(&job).unwrap();
        assert_eq!(store.start("s", "t").unwrap(), Some(1));
        let rows: Vec<SweepRecord> = (0..4_usize)
            .map(|i| SweepRecord {
                index: i as u64,
                // A number (`-0.0` kept), and a swept object (stored as JSON).
                parameters: if i == 3 {
                    vec![
                        serde_json::json!(-0.0),
                        serde_json::json!({"law": "tactile", "kv": [1, 2]}),
                    ]
                } else {
                    vec![serde_json::json!(-0.0), serde_json::json!(i as f64 * 0.5)]
                },
                status: if i == 1 { "error" } else { "stopped" }.into(),
                stop_time_s: (i != 1).then_some(SPECIAL[i + 4]),
                warnings: i as u64 * 1000,
                error: (i == 1).then(|| "cannot \"start\", here".to_owned()),
                values: SPECIAL.to_vec(),
            })
            .collect();
        let mut columns = vec![
            "index",
            "p",
            "q",
            "status",
            "stop_time_s",
            "warnings",
            "error",
        ];
        columns.extend(["v"; SPECIAL.len()]);
        let results = JobResults {
            summary: "{}".into(),
            columns: columns.iter().map(|c| (*c).to_owned()).collect(),
            rows: ResultRows::Sweep(rows.clone()),
        };
        assert!(store.succeed("s", 1, "t", &results).unwrap());
        let got = store.rows("s", 0, 100).unwrap();
        assert_eq!(bits(&got), bits(&ResultRows::Sweep(rows.clone())));
        let ResultRows::Sweep(got) = got else {
            panic!("sweep rows expected")
        };
        assert_eq!(got[1].error, rows[1].error);
        assert_eq!(got[1].stop_time_s, None);
        assert_eq!(got[2].status, "stopped");
        assert_eq!(got[3].parameters, rows[3].parameters);
        assert!(
            got[0].parameters[0]
                .as_f64()
                .is_some_and(f64::is_sign_negative)
        );
        assert_eq!(
            bits(&store.rows("s", 2, 1).unwrap()),
            bits(&ResultRows::Sweep(rows[2..3].to_vec()))
        );
    }

    #[test]
    fn results_that_do_not_fit_their_job_are_refused() {
        let store = SqliteStore::in_memory().unwrap();
        store.insert(&new_job("a", None)).unwrap();
        assert_eq!(store.start("a", "t").unwrap(), Some(1));
        let wrong_width = JobResults {
            summary: "{}".into(),
            columns: vec!["t_s".into()],
            rows: ResultRows::Samples(vec![vec![0.0], vec![1.0, 2.0]]),
        };
        let e = store.succeed("a", 1, "t", &wrong_width).unwrap_err();
        assert!(e.to_string().contains("row 1"), "{e}");
        let wrong_kind = JobResults {
            summary: "{}".into(),
            columns: Vec::new(),
            rows: ResultRows::Sweep(Vec::new()),
        };
        assert!(matches!(
            store.succeed("a", 1, "t", &wrong_kind),
            Err(StoreError::Mismatch { .. })
        ));
        assert_eq!(store.get("a").unwrap().unwrap().state, JobState::Running);
    }

    #[test]
    fn the_idempotency_key_returns_the_first_job() {
        let store = SqliteStore::in_memory().unwrap();
        assert!(matches!(
            store.insert(&new_job("a", Some("k"))).unwrap(),
            Inserted::New(_)
        ));
        let Inserted::Existing(job) = store.insert(&new_job("b", Some("k"))).unwrap() else {
            panic!("existing job expected");
        };
        assert_eq!(job.id, "a");
        assert!(store.get("b").unwrap().is_none());
    }

    #[test]
    fn recovery_requeues_interrupted_jobs_in_order_and_running_jobs_cannot_be_deleted() {
        let store = SqliteStore::in_memory().unwrap();
        for id in ["a", "b", "c"] {
            store.insert(&new_job(id, None)).unwrap();
        }
        assert_eq!(store.start("b", "t").unwrap(), Some(1));
        assert!(!store.delete("b").unwrap());
        assert!(store.cancel("c", "t").unwrap());
        assert_eq!(store.recover().unwrap(), vec!["a", "b"]);
        let counts = store.count_by_state().unwrap();
        assert!(counts.contains(&(JobState::Queued, 2)));
        assert!(counts.contains(&(JobState::Canceled, 1)));
        let page = store.list(Some(JobState::Queued), 0, 1).unwrap();
        assert_eq!(page.len(), 1);
        assert_eq!(page[0].id, "a");
        let next = store.list(Some(JobState::Queued), page[0].seq, 10).unwrap();
        assert_eq!(next.len(), 1);
        assert_eq!(next[0].id, "b");
    }
}
