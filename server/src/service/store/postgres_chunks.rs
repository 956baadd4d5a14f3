//! The PostgreSQL store's claims and sweep chunks ([`super::chunks`]). A claim takes the
//! oldest claimable job row and the oldest claimable chunk row with `FOR UPDATE SKIP LOCKED`
//! (claimers on any replica never wait on each other nor get one unit twice) and marks the
//! older. A chunk's commit holds its job's row lock (`FOR UPDATE`) to its end, so commits of
//! one sweep's chunks take turns: each sees the others' done state, its events get the next
//! ids, and exactly one of them completes the job. A renewal locks one row per statement, so
//! it never deadlocks with a commit.

use ::postgres::GenericClient;

use super::chunks::{
    self, ChunkCommit, ChunkEventMessage, ChunkResults, ChunkSpan, check_chunk, columns_text,
    runs_text,
};
use super::postgres::insert_rows;
use super::rows::{to_i64, to_u64};
use super::table::ResultRows;
use super::{Claim, JobKind, Lease, StoreResult, StoredEvent};

/// Now, in milliseconds since 1970, by the database's clock (one clock for every replica:
/// the lease times' unit).
pub(super) const NOW_MS: &str = "(EXTRACT(EPOCH FROM clock_timestamp()) * 1000)::BIGINT";

/// The job's progress: the runs of its done chunks and those done in its running ones.
const CHUNKS_DONE: &str = "(SELECT COALESCE(SUM(CASE WHEN c.state = 'done' THEN c.n_runs \
                           ELSE c.runs_done END), 0)::BIGINT FROM sweep_chunks c \
                           WHERE c.job_seq = jobs.seq)";

struct Candidate {
    seq: i64,
    id: String,
    expired: bool,
}

/// Claims the oldest claimable unit (see [`super::JobStore::claim`]), in the caller's
/// transaction.
pub(super) fn claim(
    tx: &mut impl GenericClient,
    lease: &Lease,
    at: &str,
    chunk_runs: u64,
) -> StoreResult<Option<Claim>> {
    let job = tx
        .query_opt(
            &format!(
                "SELECT seq, id, state = 'running', kind FROM jobs WHERE state = 'queued' \
                 OR (state = 'running' AND lease_expires_ms < {NOW_MS}) ORDER BY seq LIMIT 1 \
                 FOR UPDATE SKIP LOCKED"
            ),
            &[],
        )?
        .map(|r| -> StoreResult<_> {
            Ok((
                Candidate {
                    seq: r.try_get(0)?,
                    id: r.try_get(1)?,
                    expired: r.try_get(2)?,
                },
                r.try_get::<_, String>(3)?,
            ))
        })
        .transpose()?;
    let chunk = tx
        .query_opt(
            &format!(
                "SELECT c.job_seq, j.id, c.state = 'running', c.idx FROM sweep_chunks c \
                 JOIN jobs j ON j.seq = c.job_seq WHERE j.state = 'running' AND \
                 (c.state = 'queued' OR (c.state = 'running' AND c.lease_expires_ms < {NOW_MS})) \
                 ORDER BY c.job_seq, c.idx LIMIT 1 FOR UPDATE OF c SKIP LOCKED"
            ),
            &[],
        )?
        .map(|r| -> StoreResult<_> {
            Ok((
                Candidate {
                    seq: r.try_get(0)?,
                    id: r.try_get(1)?,
                    expired: r.try_get(2)?,
                },
                r.try_get::<_, i64>(3)?,
            ))
        })
        .transpose()?;
    match (job, chunk) {
        (Some((job, kind)), chunk) if chunk.as_ref().is_none_or(|(c, _)| job.seq < c.seq) => {
            if kind == JobKind::Sweep.key() {
                split(tx, &job, at, chunk_runs)?;
                take_chunk(tx, &job, 0, lease, true).map(Some)
            } else {
                take_job(tx, job, lease, at).map(Some)
            }
        }
        (_, Some((chunk, idx))) => take_chunk(tx, &chunk, idx, lease, false).map(Some),
        _ => Ok(None),
    }
}

fn take_job(
    tx: &mut impl GenericClient,
    job: Candidate,
    lease: &Lease,
    at: &str,
) -> StoreResult<Claim> {
    let fence: i64 = tx
        .query_one(
            &format!(
                "UPDATE jobs SET state = 'running', started_at = $2, progress_done = 0, \
                 fence = fence + 1, lease_owner = $3, lease_expires_ms = {NOW_MS} + $4 \
                 WHERE seq = $1 RETURNING fence"
            ),
            &[&job.seq, &at, &lease.owner, &lease.millis()],
        )?
        .try_get(0)?;
    Ok(Claim {
        id: job.id,
        fence: to_u64(fence),
        expired: job.expired,
        started: !job.expired,
        chunk: None,
    })
}

/// Splits a sweep (queued, or run whole under an ended lease by an older binary; its row is
/// locked) into queued chunks and marks it running without a lease of its own.
fn split(
    tx: &mut impl GenericClient,
    job: &Candidate,
    at: &str,
    chunk_runs: u64,
) -> StoreResult<()> {
    tx.execute("DELETE FROM sweep_chunks WHERE job_seq = $1", &[&job.seq])?;
    tx.execute("DELETE FROM sweep_rows WHERE job_seq = $1", &[&job.seq])?;
    let total: i64 = tx
        .query_one(
            "UPDATE jobs SET state = 'running', started_at = $2, progress_done = 0, \
             fence = fence + 1, lease_owner = NULL, lease_expires_ms = NULL WHERE seq = $1 \
             RETURNING progress_total",
            &[&job.seq, &at],
        )?
        .try_get(0)?;
    let insert = tx.prepare(
        "INSERT INTO sweep_chunks (job_seq, idx, first_run, n_runs, state) \
         VALUES ($1, $2, $3, $4, 'queued')",
    )?;
    for (k, (first, runs)) in chunks::split(to_u64(total), chunk_runs)
        .into_iter()
        .enumerate()
    {
        tx.execute(
            &insert,
            &[&job.seq, &to_i64(k as u64), &to_i64(first), &to_i64(runs)],
        )?;
    }
    Ok(())
}

fn take_chunk(
    tx: &mut impl GenericClient,
    job: &Candidate,
    idx: i64,
    lease: &Lease,
    started: bool,
) -> StoreResult<Claim> {
    let r = tx.query_one(
        &format!(
            "UPDATE sweep_chunks SET state = 'running', fence = fence + 1, runs_done = 0, \
             lease_owner = $3, lease_expires_ms = {NOW_MS} + $4 WHERE job_seq = $1 AND idx = $2 \
             RETURNING fence, first_run, n_runs"
        ),
        &[&job.seq, &idx, &lease.owner, &lease.millis()],
    )?;
    Ok(Claim {
        id: job.id.clone(),
        fence: to_u64(r.try_get(0)?),
        expired: job.expired,
        started,
        chunk: Some(ChunkSpan {
            index: to_u64(idx),
            first: to_u64(r.try_get(1)?),
            runs: to_u64(r.try_get(2)?),
        }),
    })
}

/// The job's seq and the chunk's `(first_run, n_runs)` if the job runs and the chunk runs
/// under `fence`; the job's row stays locked to the transaction's end.
fn running_chunk(
    tx: &mut impl GenericClient,
    id: &str,
    chunk: u64,
    fence: u64,
) -> StoreResult<Option<(i64, u64, u64)>> {
    let Some(job) = tx.query_opt(
        "SELECT seq FROM jobs WHERE id = $1 AND state = 'running' FOR UPDATE",
        &[&id],
    )?
    else {
        return Ok(None);
    };
    let seq: i64 = job.try_get(0)?;
    let Some(c) = tx.query_opt(
        "SELECT first_run, n_runs FROM sweep_chunks WHERE job_seq = $1 AND idx = $2 \
         AND state = 'running' AND fence = $3 FOR UPDATE",
        &[&seq, &to_i64(chunk), &to_i64(fence)],
    )?
    else {
        return Ok(None);
    };
    Ok(Some((seq, to_u64(c.try_get(0)?), to_u64(c.try_get(1)?))))
}

/// A chunk's heartbeat: one statement extends its lease (if the job runs and the chunk runs
/// under `fence`), a second stores the job's progress; each locks one row.
pub(super) fn renew(
    c: &mut impl GenericClient,
    id: &str,
    chunk: u64,
    fence: u64,
    lease: &Lease,
    done: u64,
) -> StoreResult<bool> {
    let renewed = c.query_opt(
        &format!(
            "UPDATE sweep_chunks c SET lease_expires_ms = {NOW_MS} + $4, runs_done = $5 \
             FROM jobs j WHERE j.id = $1 AND j.state = 'running' AND c.job_seq = j.seq \
             AND c.idx = $2 AND c.state = 'running' AND c.fence = $3 RETURNING c.job_seq"
        ),
        &[
            &id,
            &to_i64(chunk),
            &to_i64(fence),
            &lease.millis(),
            &to_i64(done),
        ],
    )?;
    let Some(row) = renewed else {
        return Ok(false);
    };
    let seq: i64 = row.try_get(0)?;
    c.execute(
        &format!("UPDATE jobs SET progress_done = {CHUNKS_DONE} WHERE seq = $1"),
        &[&seq],
    )?;
    Ok(true)
}

/// Appends the job's next event (its row is locked by the caller's transaction).
fn append_event(
    tx: &mut impl GenericClient,
    seq: i64,
    text: &mut dyn FnMut(u64) -> String,
) -> StoreResult<StoredEvent> {
    let last: i64 = tx
        .query_one(
            "SELECT COALESCE(MAX(id), 0) FROM job_events WHERE job_seq = $1",
            &[&seq],
        )?
        .try_get(0)?;
    let id = to_u64(last) + 1;
    let text = text(id);
    tx.execute(
        "INSERT INTO job_events (job_seq, id, is_final, message) VALUES ($1, $2, FALSE, $3)",
        &[&seq, &to_i64(id), &text],
    )?;
    Ok(StoredEvent {
        id,
        text,
        is_final: false,
    })
}

pub(super) fn commit(
    tx: &mut impl GenericClient,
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
        "UPDATE sweep_chunks SET state = 'done', runs = $3, runs_done = n_runs, \
         lease_expires_ms = NULL WHERE job_seq = $1 AND idx = $2",
        &[&seq, &to_i64(chunk), &runs_text(results)],
    )?;
    let before: i64 = tx
        .query_one(
            "SELECT COALESCE(SUM(n_runs), 0)::BIGINT FROM sweep_chunks WHERE job_seq = $1 \
             AND state = 'done' AND idx <> $2",
            &[&seq, &to_i64(chunk)],
        )?
        .try_get(0)?;
    let mut logged = Vec::with_capacity(results.runs.len());
    for k in 0..results.runs.len() {
        let done = to_u64(before) + k as u64 + 1;
        logged.push(append_event(tx, seq, &mut |n| message(n, done, k))?);
    }
    let left: i64 = tx
        .query_one(
            "SELECT COUNT(*) FROM sweep_chunks WHERE job_seq = $1 AND state <> 'done'",
            &[&seq],
        )?
        .try_get(0)?;
    if left == 0 {
        let texts = tx
            .query(
                "SELECT runs FROM sweep_chunks WHERE job_seq = $1 ORDER BY idx",
                &[&seq],
            )?
            .iter()
            .map(|r| Ok(r.try_get::<_, String>(0)?))
            .collect::<StoreResult<Vec<_>>>()?;
        let summary = chunks::summary(id, &texts, &results.parameters)?;
        tx.execute(
            "UPDATE jobs SET state = 'succeeded', finished_at = $2, summary = $3, columns = $4, \
             progress_done = progress_total WHERE seq = $1",
            &[&seq, &at, &summary, &columns_text(&results.columns)],
        )?;
    } else {
        tx.execute(
            &format!("UPDATE jobs SET progress_done = {CHUNKS_DONE} WHERE seq = $1"),
            &[&seq],
        )?;
    }
    Ok(Some(ChunkCommit {
        events: logged,
        finished: left == 0,
    }))
}

pub(super) fn fail(
    tx: &mut impl GenericClient,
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
        "UPDATE jobs SET state = 'failed', finished_at = $2, error = $3 WHERE seq = $1",
        &[&seq, &at, &error_json],
    )?;
    Ok(true)
}

pub(super) fn requeue(
    tx: &mut impl GenericClient,
    id: &str,
    chunk: u64,
    fence: u64,
) -> StoreResult<bool> {
    let Some((seq, _, _)) = running_chunk(tx, id, chunk, fence)? else {
        return Ok(false);
    };
    tx.execute(
        "UPDATE sweep_chunks SET state = 'queued', runs_done = 0, lease_owner = NULL, \
         lease_expires_ms = NULL WHERE job_seq = $1 AND idx = $2",
        &[&seq, &to_i64(chunk)],
    )?;
    tx.execute(
        &format!("UPDATE jobs SET progress_done = {CHUNKS_DONE} WHERE seq = $1"),
        &[&seq],
    )?;
    Ok(true)
}

/// A start's recovery of chunks: those leased by this replica's id (a previous process of
/// it) go back to the queue. Returns how many.
pub(super) fn recover(tx: &mut impl GenericClient, lease: &Lease) -> StoreResult<u64> {
    Ok(tx.execute(
        "UPDATE sweep_chunks SET state = 'queued', runs_done = 0, lease_owner = NULL, \
         lease_expires_ms = NULL WHERE state = 'running' AND lease_owner = $1",
        &[&lease.owner],
    )?)
}
