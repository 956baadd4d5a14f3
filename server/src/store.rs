//! Durable jobs: the `JobStore` trait and its embedded-SQLite implementation. Invariant: a job
//! is in the store before it is acknowledged, and its results (summary and samples) land in one
//! transaction together with its `succeeded` state, so a crash leaves either no result or all.

use std::path::Path;
use std::sync::Mutex;

use rusqlite::{Connection, OptionalExtension, params};
use serde::{Deserialize, Serialize};

/// What a job does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobKind {
    /// One scenario.
    Run,
    /// A sweep: many scenarios, one row each.
    Sweep,
}

/// Where a job is in its life.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobState {
    /// Waiting for a worker.
    Queued,
    /// A worker runs it.
    Running,
    /// Finished; results are available.
    Succeeded,
    /// Could not run (the error says why).
    Failed,
    /// Canceled by a client.
    Canceled,
}

impl JobState {
    /// The key used in JSON, the database and query strings.
    pub fn key(self) -> &'static str {
        match self {
            Self::Queued => "queued",
            Self::Running => "running",
            Self::Succeeded => "succeeded",
            Self::Failed => "failed",
            Self::Canceled => "canceled",
        }
    }

    /// The state of a key.
    pub fn from_key(key: &str) -> Option<Self> {
        [
            Self::Queued,
            Self::Running,
            Self::Succeeded,
            Self::Failed,
            Self::Canceled,
        ]
        .into_iter()
        .find(|s| s.key() == key)
    }

    /// True once the job can no longer change.
    pub fn is_final(self) -> bool {
        matches!(self, Self::Succeeded | Self::Failed | Self::Canceled)
    }

    /// Every state, in life order.
    pub const ALL: [Self; 5] = [
        Self::Queued,
        Self::Running,
        Self::Succeeded,
        Self::Failed,
        Self::Canceled,
    ];
}

impl JobKind {
    fn key(self) -> &'static str {
        match self {
            Self::Run => "run",
            Self::Sweep => "sweep",
        }
    }

    fn from_key(key: &str) -> Option<Self> {
        match key {
            "run" => Some(Self::Run),
            "sweep" => Some(Self::Sweep),
            _ => None,
        }
    }
}

/// A job as stored (everything but its results).
#[derive(Clone, Debug, PartialEq)]
pub struct StoredJob {
    /// Insertion order (for stable pagination).
    pub seq: i64,
    /// The random, unguessable id.
    pub id: String,
    /// Run or sweep.
    pub kind: JobKind,
    /// Its state.
    pub state: JobState,
    /// The canonical JSON of the scenario or sweep.
    pub spec: String,
    /// The content hash of `spec`.
    pub content_hash: String,
    /// The client's `Idempotency-Key`, if it sent one.
    pub idempotency_key: Option<String>,
    /// Progress `(done, total)` as last stored.
    pub progress: (u64, u64),
    /// The error (JSON of [`crate::error::ErrorDetail`]) of a failed job.
    pub error: Option<String>,
    /// RFC 3339 timestamps.
    pub created_at: String,
    /// When a worker started it (RFC 3339).
    pub started_at: Option<String>,
    /// When it reached a final state (RFC 3339).
    pub finished_at: Option<String>,
}

/// A new job to insert.
#[derive(Clone, Debug)]
pub struct NewJob {
    /// The random id.
    pub id: String,
    /// Run or sweep.
    pub kind: JobKind,
    /// The canonical JSON of the scenario or sweep.
    pub spec: String,
    /// Its content hash.
    pub content_hash: String,
    /// The client's `Idempotency-Key`.
    pub idempotency_key: Option<String>,
    /// Total progress units (samples or runs).
    pub total: u64,
    /// RFC 3339.
    pub created_at: String,
}

/// What a run produced: the summary JSON and one line per sample (CSV cells).
#[derive(Clone, Debug, Default)]
pub struct JobResults {
    /// The summary (JSON text).
    pub summary: String,
    /// The CSV header line.
    pub header: String,
    /// One CSV line per sample (run) or per sweep point.
    pub rows: Vec<String>,
}

/// Inserting a job: new, or the one already stored under the same idempotency key.
#[derive(Clone, Debug, PartialEq)]
pub enum Inserted {
    /// A new job.
    New(StoredJob),
    /// A job with this idempotency key existed.
    Existing(StoredJob),
}

/// A storage failure (the detail is logged, never shown to clients).
#[derive(Debug, thiserror::Error)]
#[error("job store: {0}")]
pub struct StoreError(String);

impl From<rusqlite::Error> for StoreError {
    fn from(e: rusqlite::Error) -> Self {
        Self(e.to_string())
    }
}

/// Result of the store's operations.
pub type StoreResult<T> = Result<T, StoreError>;

/// Where jobs and their results live. Synchronous: call it from blocking threads. A shared
/// database (several server instances) would implement the same trait.
pub trait JobStore: Send + Sync {
    /// Inserts a job, or returns the existing one with the same idempotency key.
    ///
    /// # Errors
    /// Storage failure.
    fn insert(&self, job: &NewJob) -> StoreResult<Inserted>;
    /// A job by id.
    ///
    /// # Errors
    /// Storage failure.
    fn get(&self, id: &str) -> StoreResult<Option<StoredJob>>;
    /// Up to `limit` jobs with `seq > after`, oldest first, optionally of one state.
    ///
    /// # Errors
    /// Storage failure.
    fn list(&self, state: Option<JobState>, after: i64, limit: u32) -> StoreResult<Vec<StoredJob>>;
    /// Number of jobs in each state.
    ///
    /// # Errors
    /// Storage failure.
    fn count_by_state(&self) -> StoreResult<Vec<(JobState, u64)>>;
    /// Marks a queued job running; false if it was not queued (e.g. canceled meanwhile).
    ///
    /// # Errors
    /// Storage failure.
    fn start(&self, id: &str, at: &str) -> StoreResult<bool>;
    /// Stores the results and marks the job succeeded, in one transaction.
    ///
    /// # Errors
    /// Storage failure.
    fn succeed(&self, id: &str, at: &str, results: &JobResults) -> StoreResult<()>;
    /// Marks the job failed with the error JSON.
    ///
    /// # Errors
    /// Storage failure.
    fn fail(&self, id: &str, at: &str, error_json: &str) -> StoreResult<()>;
    /// Marks a queued or running job canceled; false if it had already finished.
    ///
    /// # Errors
    /// Storage failure.
    fn cancel(&self, id: &str, at: &str) -> StoreResult<bool>;
    /// Puts a running job back in the queue (shutdown before it finished).
    ///
    /// # Errors
    /// Storage failure.
    fn requeue(&self, id: &str) -> StoreResult<()>;
    /// Deletes a finished job and its results; false if there was no such finished job.
    ///
    /// # Errors
    /// Storage failure.
    fn delete(&self, id: &str) -> StoreResult<bool>;
    /// After a crash or a restart: every running job goes back to queued; returns the ids of all
    /// queued jobs, oldest first.
    ///
    /// # Errors
    /// Storage failure.
    fn recover(&self) -> StoreResult<Vec<String>>;
    /// The summary JSON of a succeeded job.
    ///
    /// # Errors
    /// Storage failure.
    fn summary(&self, id: &str) -> StoreResult<Option<String>>;
    /// The CSV header of a succeeded job's rows.
    ///
    /// # Errors
    /// Storage failure.
    fn header(&self, id: &str) -> StoreResult<Option<String>>;
    /// Up to `limit` result rows from index `from`.
    ///
    /// # Errors
    /// Storage failure.
    fn rows(&self, id: &str, from: u64, limit: u32) -> StoreResult<Vec<String>>;
    /// A cached artifact (e.g. a figure), by name.
    ///
    /// # Errors
    /// Storage failure.
    fn artifact(&self, id: &str, name: &str) -> StoreResult<Option<Vec<u8>>>;
    /// Caches an artifact.
    ///
    /// # Errors
    /// Storage failure.
    fn put_artifact(&self, id: &str, name: &str, bytes: &[u8]) -> StoreResult<()>;
}

/// The embedded SQLite store (one file, WAL journal: a committed job survives `kill -9`).
pub struct SqliteStore {
    conn: Mutex<Connection>,
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS jobs (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    id TEXT NOT NULL UNIQUE,
    kind TEXT NOT NULL,
    state TEXT NOT NULL,
    spec TEXT NOT NULL,
    content_hash TEXT NOT NULL,
    idempotency_key TEXT UNIQUE,
    progress_done INTEGER NOT NULL DEFAULT 0,
    progress_total INTEGER NOT NULL,
    error TEXT,
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    summary TEXT,
    header TEXT
);
CREATE INDEX IF NOT EXISTS jobs_state ON jobs(state, seq);
CREATE TABLE IF NOT EXISTS rows (
    job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    idx INTEGER NOT NULL,
    line TEXT NOT NULL,
    PRIMARY KEY (job_seq, idx)
) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS artifacts (
    job_seq INTEGER NOT NULL REFERENCES jobs(seq) ON DELETE CASCADE,
    name TEXT NOT NULL,
    content BLOB NOT NULL,
    PRIMARY KEY (job_seq, name)
) WITHOUT ROWID;
";

const COLUMNS: &str = "seq, id, kind, state, spec, content_hash, idempotency_key, progress_done, \
                       progress_total, error, created_at, started_at, finished_at";

fn to_u64(v: i64) -> u64 {
    u64::try_from(v).unwrap_or(0)
}

fn to_i64(v: u64) -> i64 {
    i64::try_from(v).unwrap_or(i64::MAX)
}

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
    /// The folder or the database cannot be created or opened.
    pub fn open(data_dir: &Path) -> StoreResult<Self> {
        std::fs::create_dir_all(data_dir)
            .map_err(|e| StoreError(format!("cannot create {}: {e}", data_dir.display())))?;
        Self::with(Connection::open(data_dir.join("grasplab.sqlite3"))?)
    }

    /// An in-memory store (tests).
    ///
    /// # Errors
    /// SQLite failure.
    pub fn in_memory() -> StoreResult<Self> {
        Self::with(Connection::open_in_memory()?)
    }

    fn with(conn: Connection) -> StoreResult<Self> {
        // WAL + NORMAL: a committed transaction survives a killed process; foreign keys make
        // deleting a job delete its rows and artifacts.
        conn.pragma_update(None, "journal_mode", "WAL")?;
        conn.pragma_update(None, "synchronous", "NORMAL")?;
        conn.pragma_update(None, "foreign_keys", "ON")?;
        conn.busy_timeout(std::time::Duration::from_secs(5))?;
        conn.execute_batch(SCHEMA)?;
        Ok(Self {
            conn: Mutex::new(conn),
        })
    }

    fn conn(&self) -> StoreResult<std::sync::MutexGuard<'_, Connection>> {
        self.conn
            .lock()
            .map_err(|_| StoreError("a thread panicked while holding the database".into()))
    }

    fn seq_of(conn: &Connection, id: &str) -> StoreResult<Option<i64>> {
        Ok(conn
            .query_row("SELECT seq FROM jobs WHERE id = ?1", [id], |r| r.get(0))
            .optional()?)
    }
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

    fn start(&self, id: &str, at: &str) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "UPDATE jobs SET state = 'running', started_at = ?2, progress_done = 0 \
             WHERE id = ?1 AND state = 'queued'",
            params![id, at],
        )?;
        Ok(n == 1)
    }

    fn succeed(&self, id: &str, at: &str, results: &JobResults) -> StoreResult<()> {
        let mut conn = self.conn()?;
        let tx = conn.transaction()?;
        let seq = Self::seq_of(&tx, id)?
            .ok_or_else(|| StoreError(format!("job {id} vanished while running")))?;
        {
            let mut insert =
                tx.prepare_cached("INSERT INTO rows (job_seq, idx, line) VALUES (?1, ?2, ?3)")?;
            for (i, line) in results.rows.iter().enumerate() {
                insert.execute(params![seq, to_i64(i as u64), line])?;
            }
        }
        tx.execute(
            "UPDATE jobs SET state = 'succeeded', finished_at = ?2, summary = ?3, header = ?4, \
             progress_done = progress_total WHERE seq = ?1",
            params![seq, at, results.summary, results.header],
        )?;
        tx.commit()?;
        Ok(())
    }

    fn fail(&self, id: &str, at: &str, error_json: &str) -> StoreResult<()> {
        self.conn()?.execute(
            "UPDATE jobs SET state = 'failed', finished_at = ?2, error = ?3 WHERE id = ?1",
            params![id, at, error_json],
        )?;
        Ok(())
    }

    fn cancel(&self, id: &str, at: &str) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "UPDATE jobs SET state = 'canceled', finished_at = ?2 \
             WHERE id = ?1 AND state IN ('queued', 'running')",
            params![id, at],
        )?;
        Ok(n == 1)
    }

    fn requeue(&self, id: &str) -> StoreResult<()> {
        self.conn()?.execute(
            "UPDATE jobs SET state = 'queued', started_at = NULL, progress_done = 0 \
             WHERE id = ?1 AND state = 'running'",
            [id],
        )?;
        Ok(())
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

    fn header(&self, id: &str) -> StoreResult<Option<String>> {
        Ok(self
            .conn()?
            .query_row("SELECT header FROM jobs WHERE id = ?1", [id], |r| r.get(0))
            .optional()?
            .flatten())
    }

    fn rows(&self, id: &str, from: u64, limit: u32) -> StoreResult<Vec<String>> {
        let conn = self.conn()?;
        let Some(seq) = Self::seq_of(&conn, id)? else {
            return Ok(Vec::new());
        };
        let mut stmt = conn.prepare_cached(
            "SELECT line FROM rows WHERE job_seq = ?1 AND idx >= ?2 ORDER BY idx LIMIT ?3",
        )?;
        let lines = stmt.query_map(params![seq, to_i64(from), limit], |r| r.get(0))?;
        Ok(lines.collect::<Result<_, _>>()?)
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
}

#[cfg(test)]
mod tests {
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
        assert!(store.start("a", "t1").unwrap());
        assert!(!store.start("a", "t1").unwrap(), "only a queued job starts");
        let results = JobResults {
            summary: "{\"status\":\"finished\"}".into(),
            header: "t_s,f".into(),
            rows: (0..5).map(|i| format!("{i},4")).collect(),
        };
        store.succeed("a", "t2", &results).unwrap();
        let job = store.get("a").unwrap().unwrap();
        assert_eq!(job.state, JobState::Succeeded);
        assert_eq!(job.progress, (10, 10));
        assert_eq!(store.rows("a", 3, 10).unwrap(), vec!["3,4", "4,4"]);
        assert_eq!(store.header("a").unwrap().as_deref(), Some("t_s,f"));
        assert!(
            !store.cancel("a", "t3").unwrap(),
            "a finished job is not canceled"
        );
        store.put_artifact("a", "fig.svg", b"<svg/>").unwrap();
        assert_eq!(store.artifact("a", "fig.svg").unwrap().unwrap(), b"<svg/>");
        assert!(store.delete("a").unwrap());
        assert!(store.get("a").unwrap().is_none());
        assert!(store.rows("a", 0, 10).unwrap().is_empty());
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
        assert!(store.start("b", "t").unwrap());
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
