//! Executing a job on a blocking thread: a run (samples streamed to subscribers, its progress
//! logged) or a chunk of a sweep (one row per point, logged with the chunk's commit), checking
//! its cancel, lease and requeue flags as it goes.

use super::error::JobError;
use super::events::{EventLog, EventProgress, JobEventMessage};

use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use sim_core::columns::ColumnTable;
use sim_core::scenario::{Scenario, Sweep};

use crate::outputs::csv::json_number;
use crate::outputs::record::{RecordProgress, record_until};
use crate::outputs::summary::Summary;
use crate::outputs::sweep_rows::SweepColumns;
use crate::service::store::{
    ChunkCommit, ChunkResults, ChunkSpan, JobResults, JobStore, ResultRows, StoreError,
};

/// A job that a worker of this replica runs, or that a client here follows while it waits:
/// its stop flags, live progress and event channel.
pub(super) struct Active {
    /// A worker of this replica runs it (set and read under the map of active jobs' lock).
    pub(super) running: AtomicBool,
    /// How many workers here run it (a sweep's chunks may run on several at once).
    pub(super) workers: AtomicUsize,
    /// A client canceled it.
    pub(super) cancel: AtomicBool,
    /// Its lease is no longer this run's (canceled on another replica, or claimed again).
    pub(super) lost: Arc<AtomicBool>,
    /// The server is shutting down: stop and put it back in the queue.
    pub(super) requeue: AtomicBool,
    /// Units done (live; the store has it from each heartbeat).
    pub(super) done: AtomicU64,
    /// Its event log, for `/jobs/{id}/events`.
    pub(super) events: EventLog,
}

impl Active {
    pub(super) fn new(store: Arc<dyn JobStore>, id: &str) -> Arc<Self> {
        Arc::new(Self {
            running: AtomicBool::new(false),
            workers: AtomicUsize::new(0),
            cancel: AtomicBool::new(false),
            lost: Arc::new(AtomicBool::new(false)),
            requeue: AtomicBool::new(false),
            done: AtomicU64::new(0),
            events: EventLog::new(store, id),
        })
    }

    /// Logs a progress event (and sends `live` in its place, if given); a storage failure
    /// costs the event, not the job.
    fn progress(&self, stored: &JobEventMessage<'_>, live: Option<&JobEventMessage<'_>>) {
        if let Err(e) = self.events.emit(stored, false, live) {
            tracing::warn!(error = %e, "cannot log a job's progress");
        }
    }
}

/// Why a run stopped before its end.
pub(super) enum Interrupt {
    Canceled,
    /// The lease is gone: the job is another run's now, or canceled elsewhere.
    Lost,
    Requeue,
}

/// How a job's (or a sweep chunk's) execution ended.
pub(super) enum Outcome<T = JobResults> {
    Done(T),
    Failed(JobError),
    Interrupted(Interrupt),
}

pub(super) fn interrupt_of(a: &Active) -> ControlFlow<Interrupt> {
    if a.cancel.load(Ordering::Relaxed) {
        ControlFlow::Break(Interrupt::Canceled)
    } else if a.lost.load(Ordering::Relaxed) {
        ControlFlow::Break(Interrupt::Lost)
    } else if a.requeue.load(Ordering::Relaxed) {
        ControlFlow::Break(Interrupt::Requeue)
    } else {
        ControlFlow::Continue(())
    }
}

pub(super) fn failed<T>(e: impl Into<JobError>) -> Outcome<T> {
    Outcome::Failed(e.into())
}

/// The least time between two events of a run (its progress in the log, its new samples to
/// live followers): a run's record reports each hundredth of it, and each logged event is a
/// database transaction on the worker's thread, so a short run logs its first and its last
/// hundredth, and a long one about twenty events a second.
const PROGRESS_EVERY: Duration = Duration::from_millis(50);

/// Logs a run's progress (`rows.len()` samples done) and sends its rows from `from` on to the
/// followers of the moment, with the same id.
fn emit_samples(active: &Active, columns: &[&str], rows: &[Vec<f64>], from: usize) {
    let progress = EventProgress {
        done: rows.len(),
        total: None,
        unit: "samples",
    };
    let live = active.events.followed().then(|| JobEventMessage::Samples {
        from,
        columns,
        rows: rows[from..]
            .iter()
            .map(|r| serde_json::Value::Array(r.iter().map(|v| json_number(*v)).collect()))
            .collect(),
        progress,
    });
    active.progress(
        &JobEventMessage::Progress {
            progress,
            row: None,
        },
        live.as_ref(),
    );
}

pub(super) fn execute_run(spec: &str, active: &Active) -> Outcome {
    let scenario = match Scenario::from_json(spec) {
        Ok(s) => s,
        Err(e) => return failed(e),
    };
    let sim = match scenario
        .build()
        .and_then(sim_core::scenario::BuiltScenario::start)
    {
        Ok(sim) => sim,
        Err(e) => return failed(e),
    };
    let fingers = sim.model().fingers();
    let n_joints = [fingers[0].n_joints(), fingers[1].n_joints()];
    // The columns of `grasplab run --out`'s samples.csv (sim-core's column table).
    let table = ColumnTable::new(n_joints);
    let columns: Vec<String> = table.samples().iter().map(|c| c.key.clone()).collect();
    let column_refs: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    // Rows up to `sent` are in an event; the last event left at `sent_at`.
    let (mut sent, mut sent_at) = (0, None::<Instant>);
    let flow = record_until(&scenario.name, sim, &mut |p: RecordProgress<'_>| {
        for o in p.new_samples {
            let mut values = Vec::with_capacity(columns.len());
            table.sample_values(o, &mut values);
            rows.push(values);
        }
        active.done.store(p.done as u64, Ordering::Relaxed);
        if sent_at.is_none_or(|t| t.elapsed() >= PROGRESS_EVERY) {
            emit_samples(active, &column_refs, &rows, sent);
            (sent, sent_at) = (rows.len(), Some(Instant::now()));
        }
        interrupt_of(active)
    });
    let run = match flow {
        ControlFlow::Continue(run) => run,
        ControlFlow::Break(why) => return Outcome::Interrupted(why),
    };
    if sent < rows.len() {
        emit_samples(active, &column_refs, &rows, sent);
    }
    let summary = Summary::of(&run);
    match serde_json::to_string(&summary) {
        Ok(summary) => Outcome::Done(JobResults {
            summary,
            columns,
            rows: ResultRows::Samples(rows),
        }),
        Err(e) => failed(e),
    }
}

/// Runs a chunk of a sweep, runs `span.first .. span.first + span.runs`, on the calling
/// (blocking) thread; `lost` is this chunk's own lease loss, `done` its runs done (for its
/// heartbeat). Its progress events are logged with its commit.
pub(super) fn execute_chunk(
    spec: &str,
    span: ChunkSpan,
    active: &Active,
    lost: &AtomicBool,
    done: &AtomicU64,
) -> Outcome<ChunkResults> {
    // The columns of `grasplab sweep`'s CSV.
    let (plan, layout) = match Sweep::from_json(spec)
        .and_then(|s| s.plan())
        .and_then(|plan| SweepColumns::of(&plan).map(|layout| (plan, layout)))
    {
        Ok(p) => p,
        Err(e) => return failed(e),
    };
    let first = usize::try_from(span.first).unwrap_or(usize::MAX);
    let end = first
        .saturating_add(usize::try_from(span.runs).unwrap_or(usize::MAX))
        .min(plan.len());
    let mut rows = Vec::with_capacity(end.saturating_sub(first));
    let mut runs = Vec::with_capacity(end.saturating_sub(first));
    for k in first..end {
        if let ControlFlow::Break(why) = interrupt_of(active) {
            return Outcome::Interrupted(why);
        }
        if lost.load(Ordering::Relaxed) {
            return Outcome::Interrupted(Interrupt::Lost);
        }
        let row = layout.run_index(&plan, k);
        rows.push(layout.record(&row));
        runs.push(layout.to_json(&row));
        done.store((k + 1 - first) as u64, Ordering::Relaxed);
    }
    Outcome::Done(ChunkResults {
        columns: layout.keys(),
        parameters: layout.params().to_vec(),
        runs,
        rows,
    })
}

/// Commits a chunk's results (blocking: the store), logging one progress event per run, as
/// the run's row with the sweep's runs done over all its chunks, and sends them to the
/// subscribers here. `None` for a stale or canceled chunk (nothing written).
///
/// # Errors
/// Storage failure.
pub(super) fn commit_chunk(
    active: &Active,
    store: &dyn JobStore,
    id: &str,
    claim: (u64, u64),
    total: u64,
    at: &str,
    results: &ChunkResults,
) -> Result<Option<ChunkCommit>, StoreError> {
    let (chunk, fence) = claim;
    let total = usize::try_from(total).unwrap_or(usize::MAX);
    let mut message = |event: u64, done: u64, k: usize| {
        JobEventMessage::Progress {
            progress: EventProgress {
                done: usize::try_from(done).unwrap_or(usize::MAX),
                total: Some(total),
                unit: "runs",
            },
            row: results.runs.get(k),
        }
        .to_text(event)
    };
    active.events.logged(|| {
        let committed = store.commit_chunk(id, chunk, fence, at, results, &mut message)?;
        let events = committed
            .as_ref()
            .map(|c| c.events.clone())
            .unwrap_or_default();
        Ok((committed, events))
    })
}
