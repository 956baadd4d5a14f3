//! The embedded SQLite implementation of [`JobStore`]: one file in WAL mode, foreign keys so
//! that deleting a job deletes its rows and artifacts, results written in one transaction
//! with the `succeeded` state.

use std::path::Path;
use std::sync::Mutex;

use rusqlite::{Connection, OptionalExtension, params};

use super::{
    Inserted, JobKind, JobResults, JobState, JobStore, NewJob, StoreError, StoreResult, StoredJob,
};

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
        std::fs::create_dir_all(data_dir).map_err(|source| StoreError::CreateDir {
            path: data_dir.to_path_buf(),
            source,
        })?;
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
        self.conn.lock().map_err(|_| StoreError::Poisoned)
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
        let seq =
            Self::seq_of(&tx, id)?.ok_or_else(|| StoreError::Vanished { id: id.to_owned() })?;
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
