//! The PostgreSQL implementation of [`JobStore`]: a shared database that several `grasplab
//! serve` replicas can use, through the blocking `postgres` client and a small `r2d2` pool of
//! its connections (the trait is synchronous and called from blocking threads). Same
//! semantics as the SQLite store, statement for statement: a job's results land in one
//! transaction with its `succeeded` state, deleting a job deletes its results and artifacts
//! (foreign keys), and the result bytes are those of [`super::rows`]. An idempotency key is
//! taken with `ON CONFLICT DO NOTHING`, so two replicas inserting one key at once get one job;
//! a job's next event id is taken holding its row's lock (`FOR UPDATE`), so two replicas
//! appending to one log at once get two ids.

use std::time::Duration;

use ::postgres::{GenericClient, Row};
use r2d2::{Pool, PooledConnection};
use r2d2_postgres::PostgresConnectionManager;
use tokio_postgres_rustls::MakeRustlsConnect;

use super::database::redact;
use super::postgres_chunks::{self, NOW_MS};
use super::rows::{
    SampleChunk, StoredSweepRow, check_fits, chunks_of_range, sample_chunks, samples_in_range,
    to_i64, to_u64,
};
use super::table::{ResultRows, SweepRecord};
use super::{
    ChunkCommit, ChunkEventMessage, ChunkResults, Claim, Inserted, JobKind, JobResults, JobState,
    JobStore, Lease, NewJob, StoreError, StoreResult, StoredEvent, StoredJob,
};
use super::{migrate, tls};

/// Connections kept open at most, per store (a replica). PostgreSQL's default limit is 100
/// connections, so a handful of replicas fit.
const POOL_SIZE: u32 = 16;

/// How long a new connection may take (an unreachable host fails after this).
const CONNECT_TIMEOUT: Duration = Duration::from_secs(5);

/// How long an operation waits for a free connection of the pool.
const CHECKOUT_TIMEOUT: Duration = Duration::from_secs(30);

const COLUMNS: &str = "seq, id, kind, state, spec, content_hash, idempotency_key, progress_done, \
                       progress_total, error, created_at, started_at, finished_at";

type Manager = PostgresConnectionManager<MakeRustlsConnect>;
type Connection = PooledConnection<Manager>;

/// The PostgreSQL store.
pub struct PostgresStore {
    /// Always `Some` but in `drop`, which takes it.
    pool: Option<Pool<Manager>>,
}

impl Drop for PostgresStore {
    /// Closes the connections on a thread of their own: the blocking client closes one with a
    /// runtime of its own, which cannot start on a tokio worker thread (where the service's
    /// last handle on the store may be dropped).
    fn drop(&mut self) {
        if let Some(pool) = self.pool.take() {
            if tokio::runtime::Handle::try_current().is_ok() {
                let _ = std::thread::spawn(move || drop(pool)).join();
            } else {
                drop(pool);
            }
        }
    }
}

fn job_of(row: &Row) -> StoreResult<StoredJob> {
    let id: String = row.try_get(1)?;
    let kind: String = row.try_get(2)?;
    let state: String = row.try_get(3)?;
    let damaged = |what: &str, v: &str| StoreError::Damaged {
        id: id.clone(),
        reason: format!("{what} {v:?}"),
    };
    Ok(StoredJob {
        seq: row.try_get(0)?,
        kind: JobKind::from_key(&kind).ok_or_else(|| damaged("kind", &kind))?,
        state: JobState::from_key(&state).ok_or_else(|| damaged("state", &state))?,
        spec: row.try_get(4)?,
        content_hash: row.try_get(5)?,
        idempotency_key: row.try_get(6)?,
        progress: (to_u64(row.try_get(7)?), to_u64(row.try_get(8)?)),
        error: row.try_get(9)?,
        created_at: row.try_get(10)?,
        started_at: row.try_get(11)?,
        finished_at: row.try_get(12)?,
        id,
    })
}

fn seq_kind_of(c: &mut impl GenericClient, id: &str) -> StoreResult<Option<(i64, JobKind)>> {
    let Some(row) = c.query_opt("SELECT seq, kind FROM jobs WHERE id = $1", &[&id])? else {
        return Ok(None);
    };
    let kind: String = row.try_get(1)?;
    let kind = JobKind::from_key(&kind).ok_or_else(|| StoreError::Damaged {
        id: id.to_owned(),
        reason: format!("kind {kind:?}"),
    })?;
    Ok(Some((row.try_get(0)?, kind)))
}

/// Writes rows `first ..` of a job's result table (a run's samples from 0 only).
pub(super) fn insert_rows(
    c: &mut impl GenericClient,
    seq: i64,
    first: u64,
    rows: &ResultRows,
) -> StoreResult<()> {
    match rows {
        ResultRows::Samples(rows) => {
            let insert = c.prepare(
                "INSERT INTO samples (job_seq, chunk, n_rows, vals) VALUES ($1, $2, $3, $4)",
            )?;
            for k in sample_chunks(first, rows) {
                c.execute(&insert, &[&seq, &k.index, &k.n_rows, &k.vals])?;
            }
        }
        ResultRows::Sweep(rows) => {
            let insert = c.prepare(
                "INSERT INTO sweep_rows (job_seq, idx, point, parameters, status, stop_time_s, \
                 warnings, error, final_values, parameters_json) \
                 VALUES ($1, $2, $3, $4, $5, $6, $7, $8, $9, $10)",
            )?;
            for (k, r) in rows.iter().enumerate() {
                let r = StoredSweepRow::of(first + k as u64, r);
                c.execute(
                    &insert,
                    &[
                        &seq,
                        &r.idx,
                        &r.point,
                        &r.parameters,
                        &r.status,
                        &r.stop_time_s,
                        &r.warnings,
                        &r.error,
                        &r.final_values,
                        &r.parameters_json,
                    ],
                )?;
            }
        }
    }
    Ok(())
}

fn read_samples(
    c: &mut Connection,
    id: &str,
    seq: i64,
    from: u64,
    limit: u32,
) -> StoreResult<Vec<Vec<f64>>> {
    let Some((first, last)) = chunks_of_range(from, limit) else {
        return Ok(Vec::new());
    };
    let chunks = c
        .query(
            "SELECT chunk, n_rows, vals FROM samples WHERE job_seq = $1 AND chunk >= $2 \
             AND chunk <= $3 ORDER BY chunk",
            &[&seq, &first, &last],
        )?
        .iter()
        .map(|r| {
            Ok(SampleChunk {
                index: r.try_get(0)?,
                n_rows: r.try_get(1)?,
                vals: r.try_get(2)?,
            })
        })
        .collect::<StoreResult<Vec<_>>>()?;
    samples_in_range(id, chunks, from, limit)
}

fn read_sweep(
    c: &mut Connection,
    id: &str,
    seq: i64,
    from: u64,
    limit: u32,
) -> StoreResult<Vec<SweepRecord>> {
    c.query(
        "SELECT idx, point, parameters, status, stop_time_s, warnings, error, final_values, \
         parameters_json FROM sweep_rows WHERE job_seq = $1 AND idx >= $2 ORDER BY idx LIMIT $3",
        &[&seq, &to_i64(from), &i64::from(limit)],
    )?
    .iter()
    .map(|r| {
        StoredSweepRow {
            idx: r.try_get(0)?,
            point: r.try_get(1)?,
            parameters: r.try_get(2)?,
            status: r.try_get(3)?,
            stop_time_s: r.try_get(4)?,
            warnings: r.try_get(5)?,
            error: r.try_get(6)?,
            final_values: r.try_get(7)?,
            parameters_json: r.try_get(8)?,
        }
        .record(id)
    })
    .collect()
}

impl PostgresStore {
    /// Connects to the database of a `postgres://` URL (TLS as its `sslmode` and
    /// `sslrootcert` say: `tls.rs`), migrates it under the advisory lock, and keeps a pool of
    /// connections to it.
    ///
    /// # Errors
    /// [`StoreError::Url`] for a parameter of the URL that is refused, named;
    /// [`StoreError::Connect`] (at once for a refused connection, after 5 s for a host that
    /// does not answer, or a certificate that is not trusted) naming the URL without its
    /// password; a failed or refused migration.
    pub fn connect(url: &str) -> StoreResult<Self> {
        let shown = redact(url);
        let failed = |reason: String| StoreError::Connect {
            url: shown.clone(),
            reason,
        };
        let (mut config, tls) = tls::configure(url)?;
        if config.get_connect_timeout().is_none() {
            config.connect_timeout(CONNECT_TIMEOUT);
        }
        let mut client = config.connect(tls.clone()).map_err(|e| failed(chain(&e)))?;
        migrate::postgres(&mut client, &shown)?;
        drop(client);
        let pool = Pool::builder()
            .max_size(POOL_SIZE)
            .min_idle(Some(1))
            .connection_timeout(CHECKOUT_TIMEOUT)
            .build(PostgresConnectionManager::new(config, tls))?;
        Ok(Self { pool: Some(pool) })
    }

    fn conn(&self) -> StoreResult<Connection> {
        match &self.pool {
            Some(pool) => Ok(pool.get()?),
            None => Err(StoreError::Closed),
        }
    }
}

/// An error and its causes, `: `-separated (the client's top error alone says little, e.g.
/// "error connecting to server").
pub(super) fn chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        text.push_str(": ");
        text.push_str(&c.to_string());
        cause = c.source();
    }
    text
}

impl JobStore for PostgresStore {
    fn insert(&self, job: &NewJob) -> StoreResult<Inserted> {
        let mut c = self.conn()?;
        let inserted = c.query_opt(
            &format!(
                "INSERT INTO jobs (id, kind, state, spec, content_hash, idempotency_key, \
                 progress_total, created_at) VALUES ($1, $2, 'queued', $3, $4, $5, $6, $7) \
                 ON CONFLICT (idempotency_key) DO NOTHING RETURNING {COLUMNS}"
            ),
            &[
                &job.id,
                &job.kind.key(),
                &job.spec,
                &job.content_hash,
                &job.idempotency_key,
                &to_i64(job.total),
                &job.created_at,
            ],
        )?;
        if let Some(row) = inserted {
            return Ok(Inserted::New(job_of(&row)?));
        }
        let existing = c.query_one(
            &format!("SELECT {COLUMNS} FROM jobs WHERE idempotency_key = $1"),
            &[&job.idempotency_key],
        )?;
        Ok(Inserted::Existing(job_of(&existing)?))
    }

    fn get(&self, id: &str) -> StoreResult<Option<StoredJob>> {
        self.conn()?
            .query_opt(&format!("SELECT {COLUMNS} FROM jobs WHERE id = $1"), &[&id])?
            .map(|r| job_of(&r))
            .transpose()
    }

    fn list(&self, state: Option<JobState>, after: i64, limit: u32) -> StoreResult<Vec<StoredJob>> {
        self.conn()?
            .query(
                &format!(
                    "SELECT {COLUMNS} FROM jobs WHERE seq > $1 AND ($2::TEXT IS NULL OR \
                     state = $2) ORDER BY seq LIMIT $3"
                ),
                &[&after, &state.map(JobState::key), &i64::from(limit)],
            )?
            .iter()
            .map(job_of)
            .collect()
    }

    fn count_by_state(&self) -> StoreResult<Vec<(JobState, u64)>> {
        let counted: Vec<(String, i64)> = self
            .conn()?
            .query("SELECT state, COUNT(*) FROM jobs GROUP BY state", &[])?
            .iter()
            .map(|r| Ok((r.try_get(0)?, r.try_get(1)?)))
            .collect::<StoreResult<_>>()?;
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
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let claim = postgres_chunks::claim(&mut tx, lease, at, sweep_chunk_runs)?;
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
        postgres_chunks::renew(&mut *self.conn()?, id, chunk, fence, lease, done)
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
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let committed = postgres_chunks::commit(&mut tx, id, chunk, fence, at, results, message)?;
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
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let failed = postgres_chunks::fail(&mut tx, id, chunk, fence, at, error_json)?;
        tx.commit()?;
        Ok(failed)
    }

    fn requeue_chunk(&self, id: &str, chunk: u64, fence: u64) -> StoreResult<bool> {
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let requeued = postgres_chunks::requeue(&mut tx, id, chunk, fence)?;
        tx.commit()?;
        Ok(requeued)
    }

    fn start(&self, id: &str, lease: &Lease, at: &str) -> StoreResult<Option<u64>> {
        self.conn()?
            .query_opt(
                &format!(
                    "UPDATE jobs SET state = 'running', started_at = $2, progress_done = 0, \
                     fence = fence + 1, lease_owner = $3, lease_expires_ms = {NOW_MS} + $4 \
                     WHERE id = $1 AND state = 'queued' RETURNING fence"
                ),
                &[&id, &at, &lease.owner, &lease.millis()],
            )?
            .map(|r| Ok(to_u64(r.try_get(0)?)))
            .transpose()
    }

    fn renew(&self, id: &str, fence: u64, lease: &Lease, done: u64) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            &format!(
                "UPDATE jobs SET lease_expires_ms = {NOW_MS} + $3, progress_done = $4 \
                 WHERE id = $1 AND state = 'running' AND fence = $2"
            ),
            &[&id, &to_i64(fence), &lease.millis(), &to_i64(done)],
        )?;
        Ok(n == 1)
    }

    fn succeed(&self, id: &str, fence: u64, at: &str, results: &JobResults) -> StoreResult<bool> {
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let (seq, kind) =
            seq_kind_of(&mut tx, id)?.ok_or_else(|| StoreError::Vanished { id: id.to_owned() })?;
        // The row's lock, held to the commit: a cancel or a new start waits for it.
        let runs = tx
            .query_opt(
                "SELECT 1 FROM jobs WHERE seq = $1 AND state = 'running' AND fence = $2 \
                 FOR UPDATE",
                &[&seq, &to_i64(fence)],
            )?
            .is_some();
        if !runs {
            return Ok(false);
        }
        check_fits(id, kind, results)?;
        insert_rows(&mut tx, seq, 0, &results.rows)?;
        tx.execute(
            "UPDATE jobs SET state = 'succeeded', finished_at = $2, summary = $3, columns = $4, \
             progress_done = progress_total WHERE seq = $1",
            &[
                &seq,
                &at,
                &results.summary,
                &serde_json::Value::from(results.columns.clone()).to_string(),
            ],
        )?;
        tx.commit()?;
        Ok(true)
    }

    fn fail(&self, id: &str, fence: u64, at: &str, error_json: &str) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "UPDATE jobs SET state = 'failed', finished_at = $3, error = $4 \
             WHERE id = $1 AND state = 'running' AND fence = $2",
            &[&id, &to_i64(fence), &at, &error_json],
        )?;
        Ok(n == 1)
    }

    fn cancel(&self, id: &str, at: &str) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "UPDATE jobs SET state = 'canceled', finished_at = $2 \
             WHERE id = $1 AND state IN ('queued', 'running')",
            &[&id, &at],
        )?;
        Ok(n == 1)
    }

    fn requeue(&self, id: &str, fence: u64) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "UPDATE jobs SET state = 'queued', started_at = NULL, progress_done = 0, \
             lease_owner = NULL, lease_expires_ms = NULL \
             WHERE id = $1 AND state = 'running' AND fence = $2",
            &[&id, &to_i64(fence)],
        )?;
        Ok(n == 1)
    }

    fn delete(&self, id: &str) -> StoreResult<bool> {
        let n = self.conn()?.execute(
            "DELETE FROM jobs WHERE id = $1 AND state IN ('succeeded', 'failed', 'canceled')",
            &[&id],
        )?;
        Ok(n == 1)
    }

    fn recover(&self, lease: &Lease) -> StoreResult<u64> {
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        let requeued = tx.execute(
            "UPDATE jobs SET state = 'queued', started_at = NULL, progress_done = 0, \
             lease_owner = NULL, lease_expires_ms = NULL \
             WHERE state = 'running' AND lease_owner = $1",
            &[&lease.owner],
        )?;
        tx.execute(
            &format!(
                "UPDATE jobs SET lease_expires_ms = {NOW_MS} + $1 \
                 WHERE state = 'running' AND lease_expires_ms IS NULL \
                 AND NOT EXISTS (SELECT 1 FROM sweep_chunks c WHERE c.job_seq = jobs.seq)"
            ),
            &[&lease.millis()],
        )?;
        let chunks = postgres_chunks::recover(&mut tx, lease)?;
        tx.commit()?;
        Ok(requeued + chunks)
    }

    fn summary(&self, id: &str) -> StoreResult<Option<String>> {
        match self
            .conn()?
            .query_opt("SELECT summary FROM jobs WHERE id = $1", &[&id])?
        {
            Some(row) => Ok(row.try_get(0)?),
            None => Ok(None),
        }
    }

    fn columns(&self, id: &str) -> StoreResult<Option<Vec<String>>> {
        let text: Option<String> = match self
            .conn()?
            .query_opt("SELECT columns FROM jobs WHERE id = $1", &[&id])?
        {
            Some(row) => row.try_get(0)?,
            None => None,
        };
        text.map(|t| {
            serde_json::from_str(&t).map_err(|e| StoreError::Damaged {
                id: id.to_owned(),
                reason: format!("column keys: {e}"),
            })
        })
        .transpose()
    }

    fn rows(&self, id: &str, from: u64, limit: u32) -> StoreResult<ResultRows> {
        let mut c = self.conn()?;
        Ok(match seq_kind_of(&mut *c, id)? {
            None => ResultRows::Samples(Vec::new()),
            Some((seq, JobKind::Run)) => {
                ResultRows::Samples(read_samples(&mut c, id, seq, from, limit)?)
            }
            Some((seq, JobKind::Sweep)) => {
                ResultRows::Sweep(read_sweep(&mut c, id, seq, from, limit)?)
            }
        })
    }

    fn artifact(&self, id: &str, name: &str) -> StoreResult<Option<Vec<u8>>> {
        match self.conn()?.query_opt(
            "SELECT a.content FROM artifacts a JOIN jobs j ON a.job_seq = j.seq \
             WHERE j.id = $1 AND a.name = $2",
            &[&id, &name],
        )? {
            Some(row) => Ok(Some(row.try_get(0)?)),
            None => Ok(None),
        }
    }

    fn put_artifact(&self, id: &str, name: &str, bytes: &[u8]) -> StoreResult<()> {
        self.conn()?.execute(
            "INSERT INTO artifacts (job_seq, name, content) \
             SELECT seq, $2, $3 FROM jobs WHERE id = $1 \
             ON CONFLICT (job_seq, name) DO UPDATE SET content = EXCLUDED.content",
            &[&id, &name, &bytes],
        )?;
        Ok(())
    }

    fn append_event(
        &self,
        id: &str,
        is_final: bool,
        message: &mut dyn FnMut(u64) -> String,
    ) -> StoreResult<Option<u64>> {
        let mut c = self.conn()?;
        let mut tx = c.transaction()?;
        // An event's commit does not wait for its WAL to reach the disk: a run logs a hundred
        // progress events, each would otherwise wait for one flush (3.5 ms here against 0.4 ms),
        // on the worker's thread. The job's state and results stay durable (their own
        // transactions), and flushing them flushes every earlier event; a database crash can
        // lose only the last events, and a finished job whose log lacks its final state gets it
        // logged when followed (`Jobs::subscribe`).
        tx.batch_execute("SET LOCAL synchronous_commit TO OFF")?;
        let Some(row) = tx.query_opt("SELECT seq FROM jobs WHERE id = $1 FOR UPDATE", &[&id])?
        else {
            return Ok(None);
        };
        let seq: i64 = row.try_get(0)?;
        let last: i64 = tx
            .query_one(
                "SELECT COALESCE(MAX(id), 0) FROM job_events WHERE job_seq = $1",
                &[&seq],
            )?
            .try_get(0)?;
        let next = to_u64(last) + 1;
        tx.execute(
            "INSERT INTO job_events (job_seq, id, is_final, message) VALUES ($1, $2, $3, $4)",
            &[&seq, &to_i64(next), &is_final, &message(next)],
        )?;
        tx.commit()?;
        Ok(Some(next))
    }

    fn events_after(&self, id: &str, after: u64, limit: u32) -> StoreResult<Vec<StoredEvent>> {
        self.conn()?
            .query(
                "SELECT e.id, e.is_final, e.message FROM job_events e JOIN jobs j \
                 ON e.job_seq = j.seq WHERE j.id = $1 AND e.id > $2 ORDER BY e.id LIMIT $3",
                &[&id, &to_i64(after), &i64::from(limit)],
            )?
            .iter()
            .map(|r| {
                Ok(StoredEvent {
                    id: to_u64(r.try_get(0)?),
                    is_final: r.try_get(1)?,
                    text: r.try_get(2)?,
                })
            })
            .collect()
    }

    fn event_log_end(&self, id: &str) -> StoreResult<(u64, bool)> {
        let row = self.conn()?.query_one(
            "SELECT COALESCE(MAX(e.id), 0), COALESCE(BOOL_OR(e.is_final), FALSE) \
             FROM job_events e JOIN jobs j ON e.job_seq = j.seq WHERE j.id = $1",
            &[&id],
        )?;
        Ok((to_u64(row.try_get(0)?), row.try_get(1)?))
    }

    /// A connection checked out within `timeout` (r2d2 tests it, and replaces a broken one by
    /// a new connection: a database back after an outage is used again), then `SELECT 1`.
    fn ping(&self, timeout: Duration) -> StoreResult<()> {
        let pool = self.pool.as_ref().ok_or(StoreError::Closed)?;
        pool.get_timeout(timeout)?.simple_query("SELECT 1")?;
        Ok(())
    }

    fn delete_finished_before(&self, cutoff: &str) -> StoreResult<u64> {
        Ok(self.conn()?.execute(
            "DELETE FROM jobs WHERE state IN ('succeeded', 'failed', 'canceled') \
             AND finished_at < $1",
            &[&cutoff],
        )?)
    }
}
