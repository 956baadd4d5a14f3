//! The SQLite store's claims and sweep chunks ([`super::chunks`]): every function runs in the
//! caller's transaction (an immediate one for claims and commits, so two processes on one
//! file take turns).

use rusqlite::{Connection, OptionalExtension, params};

use super::chunks::{
    self, ChunkCommit, ChunkEventMessage, ChunkResults, ChunkSpan, check_chunk, columns_text,
    runs_text,
};
use super::events;
use super::rows::{to_i64, to_u64};
use super::sqlite::insert_rows;
use super::table::ResultRows;
use super::{Claim, JobKind, Lease, StoreResult, StoredEvent};

/// Now, in milliseconds since 1970, by SQLite's clock (the lease times' unit).
pub(super) const NOW_MS: &str = "CAST((julianday('now') - 2440587.5) * 86400000.0 AS INTEGER)";

/// The job's progress: the runs of its done chunks and those done in its running ones.
const CHUNKS_DONE: &str = "(SELECT COALESCE(SUM(CASE WHEN c.state = 'done' THEN c.n_runs \
                           ELSE c.runs_done END), 0) FROM sweep_chunks c WHERE c.job_seq = jobs.seq)";

struct Candidate {
    seq: i64,
    id: String,
    expired: bool,
}

/// Claims the oldest claimable unit (see [`super::JobStore::claim`]).
pub(super) fn claim(
    tx: &Connection,
    lease: &Lease,
    at: &str,
    chunk_runs: u64,
) -> StoreResult<Option<Claim>> {
    let job: Option<(Candidate, String)> = tx
        .query_row(
            &format!(
                "SELECT seq, id, state = 'running', kind FROM jobs WHERE state = 'queued' \
                 OR (state = 'running' AND lease_expires_ms < {NOW_MS}) ORDER BY seq LIMIT 1"
            ),
            [],
            |r| {
                Ok((
                    Candidate {
                        seq: r.get(0)?,
                        id: r.get(1)?,
                        expired: r.get(2)?,
                    },
                    r.get(3)?,
                ))
            },
        )
        .optional()?;
    let chunk: Option<(Candidate, i64)> = tx
        .query_row(
            &format!(
                "SELECT c.job_seq, j.id, c.state = 'running', c.idx FROM sweep_chunks c \
                 JOIN jobs j ON j.seq = c.job_seq WHERE j.state = 'running' AND \
                 (c.state = 'queued' OR (c.state = 'running' AND c.lease_expires_ms < {NOW_MS})) \
                 ORDER BY c.job_seq, c.idx LIMIT 1"
            ),
            [],
            |r| {
                Ok((
                    Candidate {
                        seq: r.get(0)?,
                        id: r.get(1)?,
                        expired: r.get(2)?,
                    },
                    r.get(3)?,
                ))
            },
        )
        .optional()?;
    match (job, chunk) {
        (Some((job, kind)), chunk) if chunk.as_ref().is_none_or(|(c, _)| job.seq < c.seq) => {
            if kind == JobKind::Sweep.key() {
                split(tx, &job, at, chunk_runs)?;
                take_chunk(tx, &job, 0, lease, true)
            } else {
                take_job(tx, job, lease, at).map(Some)
            }
        }
        (_, Some((chunk, idx))) => take_chunk(tx, &chunk, idx, lease, false),
        _ => Ok(None),
    }
}

fn take_job(tx: &Connection, job: Candidate, lease: &Lease, at: &str) -> StoreResult<Claim> {
    let fence: i64 = tx.query_row(
        &format!(
            "UPDATE jobs SET state = 'running', started_at = ?2, progress_done = 0, \
             fence = fence + 1, lease_owner = ?3, lease_expires_ms = {NOW_MS} + ?4 \
             WHERE seq = ?1 RETURNING fence"
        ),
        params![job.seq, at, lease.owner, lease.millis()],
        |r| r.get(0),
    )?;
    Ok(Claim {
        id: job.id,
        fence: to_u64(fence),
        expired: job.expired,
        started: !job.expired,
        chunk: None,
    })
}

/// Splits a sweep (queued, or run whole under an ended lease by an older binary) into queued
/// chunks and marks it running without a lease of its own.
fn split(tx: &Connection, job: &Candidate, at: &str, chunk_runs: u64) -> StoreResult<()> {
    tx.execute("DELETE FROM sweep_chunks WHERE job_seq = ?1", [job.seq])?;
    tx.execute("DELETE FROM sweep_rows WHERE job_seq = ?1", [job.seq])?;
    let total: i64 = tx.query_row(
        "UPDATE jobs SET state = 'running', started_at = ?2, progress_done = 0, \
         fence = fence + 1, lease_owner = NULL, lease_expires_ms = NULL WHERE seq = ?1 \
         RETURNING progress_total",
        params![job.seq, at],
        |r| r.get(0),
    )?;
    let mut insert = tx.prepare_cached(
        "INSERT INTO sweep_chunks (job_seq, idx, first_run, n_runs, state) \
         VALUES (?1, ?2, ?3, ?4, 'queued')",
    )?;
    for (k, (first, runs)) in chunks::split(to_u64(total), chunk_runs)
        .into_iter()
        .enumerate()
    {
        insert.execute(params![
            job.seq,
            to_i64(k as u64),
            to_i64(first),
            to_i64(runs)
        ])?;
    }
    Ok(())
}

fn take_chunk(
    tx: &Connection,
    job: &Candidate,
    idx: i64,
    lease: &Lease,
    started: bool,
) -> StoreResult<Option<Claim>> {
    let taken: (i64, i64, i64) = tx.query_row(
        &format!(
            "UPDATE sweep_chunks SET state = 'running', fence = fence + 1, runs_done = 0, \
             lease_owner = ?3, lease_expires_ms = {NOW_MS} + ?4 WHERE job_seq = ?1 AND idx = ?2 \
             RETURNING fence, first_run, n_runs"
        ),
        params![job.seq, idx, lease.owner, lease.millis()],
        |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
    )?;
    Ok(Some(Claim {
        id: job.id.clone(),
        fence: to_u64(taken.0),
        expired: job.expired,
        started,
        chunk: Some(ChunkSpan {
            index: to_u64(idx),
            first: to_u64(taken.1),
            runs: to_u64(taken.2),
        }),
    }))
}

/// The job's seq and the chunk's `(first_run, n_runs)` if the job runs and the chunk runs
/// under `fence`.
fn running_chunk(
    tx: &Connection,
    id: &str,
    chunk: u64,
    fence: u64,
) -> StoreResult<Option<(i64, u64, u64)>> {
    let found: Option<(i64, i64, i64)> = tx
        .query_row(
            "SELECT j.seq, c.first_run, c.n_runs FROM jobs j JOIN sweep_chunks c \
             ON c.job_seq = j.seq WHERE j.id = ?1 AND j.state = 'running' AND c.idx = ?2 \
             AND c.state = 'running' AND c.fence = ?3",
            params![id, to_i64(chunk), to_i64(fence)],
            |r| Ok((r.get(0)?, r.get(1)?, r.get(2)?)),
        )
        .optional()?;
    Ok(found.map(|(seq, first, runs)| (seq, to_u64(first), to_u64(runs))))
}

pub(super) fn renew(
    tx: &Connection,
    id: &str,
    chunk: u64,
    fence: u64,
    lease: &Lease,
    done: u64,
) -> StoreResult<bool> {
    let Some((seq, _, _)) = running_chunk(tx, id, chunk, fence)? else {
        return Ok(false);
    };
    tx.execute(
        &format!(
            "UPDATE sweep_chunks SET lease_expires_ms = {NOW_MS} + ?3, runs_done = ?4 \
             WHERE job_seq = ?1 AND idx = ?2"
        ),
        params![seq, to_i64(chunk), lease.millis(), to_i64(done)],
    )?;
    tx.execute(
        &format!("UPDATE jobs SET progress_done = {CHUNKS_DONE} WHERE seq = ?1"),
        [seq],
    )?;
    Ok(true)
}

pub(super) fn commit(
    tx: &Connection,
    id: &str,
    chunk: u64,
    fence: u64,
    at: &str,
    results: &ChunkResults,
    message: &mut ChunkEventMessage<'_>,
) -> StoreResult<Option<ChunkCommit>> {
    let Some((seq, first, runs)) = running_chunk(tx, id, chunk, fence)? else {
        return Ok(None);
    };
    check_chunk(id, runs, results)?;
    insert_rows(tx, seq, first, &ResultRows::Sweep(results.rows.clone()))?;
    tx.execute(
        "UPDATE sweep_chunks SET state = 'done', runs = ?3, runs_done = n_runs, \
         lease_expires_ms = NULL WHERE job_seq = ?1 AND idx = ?2",
        params![seq, to_i64(chunk), runs_text(results)],
    )?;
    let before: i64 = tx.query_row(
        "SELECT COALESCE(SUM(n_runs), 0) FROM sweep_chunks WHERE job_seq = ?1 \
         AND state = 'done' AND idx <> ?2",
        params![seq, to_i64(chunk)],
        |r| r.get(0),
    )?;
    let mut logged = Vec::with_capacity(results.runs.len());
    for k in 0..results.runs.len() {
        let done = to_u64(before) + k as u64 + 1;
        let mut text = String::new();
        let event = events::append(tx, id, false, &mut |n| {
            text = message(n, done, k);
            text.clone()
        })?;
        if let Some(event) = event {
            logged.push(StoredEvent {
                id: event,
                text,
                is_final: false,
            });
        }
    }
    let left: i64 = tx.query_row(
        "SELECT COUNT(*) FROM sweep_chunks WHERE job_seq = ?1 AND state <> 'done'",
        [seq],
        |r| r.get(0),
    )?;
    if left == 0 {
        let texts: Vec<String> = tx
            .prepare_cached("SELECT runs FROM sweep_chunks WHERE job_seq = ?1 ORDER BY idx")?
            .query_map([seq], |r| r.get(0))?
            .collect::<Result<_, _>>()?;
        let summary = chunks::summary(id, &texts, &results.parameters)?;
        tx.execute(
            "UPDATE jobs SET state = 'succeeded', finished_at = ?2, summary = ?3, columns = ?4, \
             progress_done = progress_total WHERE seq = ?1",
            params![seq, at, summary, columns_text(&results.columns)],
        )?;
    } else {
        tx.execute(
            &format!("UPDATE jobs SET progress_done = {CHUNKS_DONE} WHERE seq = ?1"),
            [seq],
        )?;
    }
    Ok(Some(ChunkCommit {
        events: logged,
        finished: left == 0,
    }))
}

pub(super) fn fail(
    tx: &Connection,
    id: &str,
    chunk: u64,
    fence: u64,
    at: &str,
    error_json: &str,
) -> StoreResult<bool> {
    let Some((seq, _, _)) = running_chunk(tx, id, chunk, fence)? else {
        return Ok(false);
    };
    tx.execute(
        "UPDATE jobs SET state = 'failed', finished_at = ?2, error = ?3 WHERE seq = ?1",
        params![seq, at, error_json],
    )?;
    Ok(true)
}

pub(super) fn requeue(tx: &Connection, id: &str, chunk: u64, fence: u64) -> StoreResult<bool> {
    let Some((seq, _, _)) = running_chunk(tx, id, chunk, fence)? else {
        return Ok(false);
    };
    tx.execute(
        "UPDATE sweep_chunks SET state = 'queued', runs_done = 0, lease_owner = NULL, \
         lease_expires_ms = NULL WHERE job_seq = ?1 AND idx = ?2",
        params![seq, to_i64(chunk)],
    )?;
    tx.execute(
        &format!("UPDATE jobs SET progress_done = {CHUNKS_DONE} WHERE seq = ?1"),
        [seq],
    )?;
    Ok(true)
}

/// One node's recovery: every running chunk back in the queue, and every running job that is
/// not a chunked sweep. Returns how many went back.
pub(super) fn recover(tx: &Connection) -> StoreResult<u64> {
    let chunks = tx.execute(
        "UPDATE sweep_chunks SET state = 'queued', runs_done = 0, lease_owner = NULL, \
         lease_expires_ms = NULL WHERE state = 'running'",
        [],
    )?;
    let jobs = tx.execute(
        "UPDATE jobs SET state = 'queued', started_at = NULL, progress_done = 0, \
         lease_owner = NULL, lease_expires_ms = NULL WHERE state = 'running' \
         AND NOT EXISTS (SELECT 1 FROM sweep_chunks c WHERE c.job_seq = jobs.seq)",
        [],
    )?;
    tx.execute(
        &format!(
            "UPDATE jobs SET progress_done = {CHUNKS_DONE} WHERE state = 'running' \
             AND EXISTS (SELECT 1 FROM sweep_chunks c WHERE c.job_seq = jobs.seq)"
        ),
        [],
    )?;
    Ok((chunks + jobs) as u64)
}
