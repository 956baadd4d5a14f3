//! Executing a job on a blocking thread: a run (samples streamed to subscribers, its progress
//! logged) or a sweep (one row per point, logged), checking its cancel and requeue flags as it
//! goes.

use super::error::JobError;
use super::events::{EventLog, EventProgress, JobEventMessage};

use std::ops::ControlFlow;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use sim_core::columns::ColumnTable;
use sim_core::scenario::{Scenario, Sweep};

use crate::outputs::csv::json_number;
use crate::outputs::record::{RecordProgress, record_until};
use crate::outputs::summary::Summary;
use crate::outputs::sweep_rows::SweepColumns;
use crate::service::store::{JobKind, JobResults, JobStore, ResultRows, StoredJob};

/// A job that a worker of this replica runs, or that a client here follows while it waits:
/// its stop flags, live progress and event channel.
pub(super) struct Active {
    /// A worker of this replica runs it (set and read under the map of active jobs' lock).
    pub(super) running: AtomicBool,
    /// A client canceled it.
    pub(super) cancel: AtomicBool,
    /// Its lease is no longer this run's (canceled on another replica, or claimed again).
    pub(super) lost: AtomicBool,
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
            cancel: AtomicBool::new(false),
            lost: AtomicBool::new(false),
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

/// How a job's execution ended.
pub(super) enum Outcome {
    Done(JobResults),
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

pub(super) fn failed(e: impl Into<JobError>) -> Outcome {
    Outcome::Failed(e.into())
}

/// Runs a job to its end on the calling (blocking) thread.
pub(super) fn execute(job: &StoredJob, active: &Active) -> Outcome {
    match job.kind {
        JobKind::Run => execute_run(&job.spec, active),
        JobKind::Sweep => execute_sweep(&job.spec, active),
    }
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
    let flow = record_until(&scenario.name, sim, &mut |p: RecordProgress<'_>| {
        let from = rows.len();
        let streaming = active.events.followed();
        let mut batch = Vec::new();
        for o in p.new_samples {
            let mut values = Vec::with_capacity(columns.len());
            table.sample_values(o, &mut values);
            if streaming {
                batch.push(serde_json::Value::Array(
                    values.iter().map(|v| json_number(*v)).collect(),
                ));
            }
            rows.push(values);
        }
        active.done.store(p.done as u64, Ordering::Relaxed);
        let progress = EventProgress {
            done: p.done,
            total: None,
            unit: "samples",
        };
        let live = streaming.then(|| JobEventMessage::Samples {
            from,
            columns: &column_refs,
            rows: batch,
            progress,
        });
        active.progress(
            &JobEventMessage::Progress {
                progress,
                row: None,
            },
            live.as_ref(),
        );
        interrupt_of(active)
    });
    let run = match flow {
        ControlFlow::Continue(run) => run,
        ControlFlow::Break(why) => return Outcome::Interrupted(why),
    };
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

pub(super) fn execute_sweep(spec: &str, active: &Active) -> Outcome {
    // The columns of `grasplab sweep`'s CSV.
    let (plan, layout) = match Sweep::from_json(spec)
        .and_then(|s| s.plan())
        .and_then(|plan| SweepColumns::of(&plan).map(|layout| (plan, layout)))
    {
        Ok(p) => p,
        Err(e) => return failed(e),
    };
    let mut rows = Vec::with_capacity(plan.len());
    let mut table = Vec::with_capacity(plan.len());
    for k in 0..plan.len() {
        if let ControlFlow::Break(why) = interrupt_of(active) {
            return Outcome::Interrupted(why);
        }
        let row = layout.run_index(&plan, k);
        rows.push(layout.record(&row));
        let row = layout.to_json(&row);
        active.done.store(k as u64 + 1, Ordering::Relaxed);
        active.progress(
            &JobEventMessage::Progress {
                progress: EventProgress {
                    done: k + 1,
                    total: Some(plan.len()),
                    unit: "runs",
                },
                row: Some(&row),
            },
            None,
        );
        table.push(row);
    }
    let summary = serde_json::json!({ "runs": table, "parameters": layout.params() });
    Outcome::Done(JobResults {
        summary: summary.to_string(),
        columns: layout.keys(),
        rows: ResultRows::Sweep(rows),
    })
}
