//! The worker pool: workers claim jobs from the store's queue (any replica's submissions) and
//! run them on blocking threads under a lease they renew; an idle worker waits for a
//! submission here, the poll interval or the shutdown. At shutdown the running jobs get a
//! grace period, then go back to the queue, their leases released.

use super::Jobs;
use super::error::JobError;
use super::execute::{Interrupt, Outcome, commit_chunk, execute_chunk, execute_run};
use super::ids::now_rfc3339;
use super::queue::heartbeat;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use crate::service::error::ApiError;
use crate::service::store::{ChunkSpan, Claim, JobState, JobStore};

impl Jobs {
    /// Starts `n` workers; each stops taking jobs once `shutdown` is true.
    pub fn spawn_workers(
        self: &Arc<Self>,
        n: usize,
        shutdown: &tokio::sync::watch::Receiver<bool>,
    ) -> tokio::task::JoinSet<()> {
        let mut set = tokio::task::JoinSet::new();
        for _ in 0..n.max(1) {
            let jobs = Arc::clone(self);
            let mut shutdown = shutdown.clone();
            set.spawn(async move {
                while !*shutdown.borrow() {
                    if let Some(claim) = jobs.claim().await {
                        if *shutdown.borrow() {
                            // Claimed as the shutdown began: another replica's to run.
                            jobs.release(&claim).await;
                            break;
                        }
                        jobs.run_one(claim).await;
                        continue;
                    }
                    tokio::select! {
                        biased;
                        _ = shutdown.wait_for(|s| *s) => break,
                        () = jobs.wake.notified() => {}
                        () = tokio::time::sleep(jobs.queue.poll) => {}
                    }
                }
            });
        }
        set
    }

    /// The next job of the queue, claimed for this replica; `None` when there is none or the
    /// store fails (logged; the worker tries again after the poll interval).
    async fn claim(&self) -> Option<Claim> {
        let (lease, at) = (self.queue.lease(), now_rfc3339());
        let chunk_runs = self.queue.sweep_chunk_runs;
        match self.db(move |s| s.claim(&lease, &at, chunk_runs)).await {
            Ok(claim) => {
                if let Some(c) = &claim {
                    self.metrics.job_claimed(c.expired);
                    if c.expired {
                        tracing::info!(job = %c.id, "claimed again: its lease had ended");
                    }
                }
                claim
            }
            Err(e) => {
                tracing::error!(error = %e, "cannot claim a job");
                None
            }
        }
    }

    /// After the workers stopped taking jobs: waits up to `grace` for running jobs to finish,
    /// then stops the rest and puts them back in the queue (they run again at the next start).
    pub async fn drain(&self, grace: Duration) {
        let deadline = Instant::now() + grace;
        while self.running.load(Ordering::Relaxed) > 0 {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                break;
            }
            let _ = tokio::time::timeout(left, self.idle.notified()).await;
        }
        // Again at each turn: a claim that was under way when the workers stopped taking jobs
        // may start a run after the first turn.
        while self.running.load(Ordering::Relaxed) > 0 {
            if let Ok(map) = self.active.lock() {
                for a in map.values() {
                    a.requeue.store(true, Ordering::Relaxed);
                }
            }
            let _ = tokio::time::timeout(Duration::from_millis(50), self.idle.notified()).await;
        }
    }

    /// Puts a claimed job or chunk back in the queue, its lease released.
    async fn release(&self, claim: &Claim) {
        let (id, fence, chunk) = (claim.id.clone(), claim.fence, claim.chunk);
        let released = self
            .db(move |s| match chunk {
                Some(c) => s.requeue_chunk(&id, c.index, fence),
                None => s.requeue(&id, fence),
            })
            .await;
        if let Err(e) = released {
            tracing::error!(job = %claim.id, error = %e, "cannot release a claimed job");
        }
    }

    async fn run_one(&self, claim: Claim) {
        if let Some(span) = claim.chunk {
            return self.run_chunk(claim, span).await;
        }
        let Claim { id, fence, .. } = claim;
        let id = id.as_str();
        let job = match self.stored(id).await {
            Ok(Some(job)) => job,
            Ok(None) => return,
            Err(e) => {
                // The lease ends by itself and another worker claims the job again.
                tracing::error!(job = id, error = %e, "cannot read a claimed job");
                return;
            }
        };
        let active = self.activate_running(id);
        self.running.fetch_add(1, Ordering::Relaxed);
        self.publish_state(id).await;
        let (key, lease, progress) = (id.to_owned(), self.queue.lease(), Arc::clone(&active));
        let beating = tokio::spawn(heartbeat(
            Arc::clone(&self.store),
            id.to_owned(),
            self.queue.heartbeat,
            Arc::new(move |s: &dyn JobStore| {
                s.renew(&key, fence, &lease, progress.done.load(Ordering::Relaxed))
            }),
            Arc::clone(&active.lost),
        ));
        tracing::info!(job = id, kind = ?job.kind, "job started");
        let clock = Instant::now();
        let exec_active = Arc::clone(&active);
        let outcome = tokio::task::spawn_blocking(move || execute_run(&job.spec, &exec_active))
            .await
            .unwrap_or_else(|e| Outcome::Failed(JobError::Task(e)));
        beating.abort();
        let key = id.to_owned();
        let at = now_rfc3339();
        let stored = match outcome {
            Outcome::Done(results) => {
                self.metrics
                    .job_finished(JobState::Succeeded, clock.elapsed());
                self.db(move |s| s.succeed(&key, fence, &at, &results))
                    .await
                    .map(Some)
            }
            Outcome::Failed(e) => {
                self.metrics.job_finished(JobState::Failed, clock.elapsed());
                // A failed job keeps the error body its failure would have as a response.
                let detail = ApiError::from(e).body().error;
                let text = serde_json::to_string(&detail).unwrap_or_default();
                self.db(move |s| s.fail(&key, fence, &at, &text))
                    .await
                    .map(Some)
            }
            Outcome::Interrupted(Interrupt::Canceled) => {
                // `cancel` stored and logged the final state.
                self.metrics
                    .job_finished(JobState::Canceled, clock.elapsed());
                Ok(None)
            }
            Outcome::Interrupted(Interrupt::Lost) => {
                // Canceled on another replica (which logged it), or claimed again: not this
                // run's to store.
                Ok(None)
            }
            Outcome::Interrupted(Interrupt::Requeue) => {
                self.db(move |s| s.requeue(&key, fence)).await.map(Some)
            }
        };
        match stored {
            Ok(None) => {}
            // Canceled meanwhile, or started again under a newer fencing token: the outcome
            // of this run is not the job's.
            Ok(Some(false)) => {
                tracing::info!(job = id, "outcome not stored: canceled or restarted");
            }
            Ok(Some(true)) => self.publish_state(id).await,
            Err(e) => tracing::error!(job = id, error = %e, "cannot store the job's outcome"),
        }
        tracing::info!(job = id, secs = clock.elapsed().as_secs_f64(), "job ended");
        self.deactivate(id);
        self.running.fetch_sub(1, Ordering::Relaxed);
        self.idle.notify_waiters();
    }

    /// Runs one chunk of a sweep under its own lease and stores it (the job succeeds with its
    /// last chunk, in the store's commit).
    async fn run_chunk(&self, claim: Claim, span: ChunkSpan) {
        let Claim {
            id, fence, started, ..
        } = claim;
        let id = id.as_str();
        let job = match self.stored(id).await {
            Ok(Some(job)) => job,
            Ok(None) => return,
            Err(e) => {
                tracing::error!(job = id, error = %e, "cannot read a claimed chunk's job");
                return;
            }
        };
        let active = self.activate_running(id);
        self.running.fetch_add(1, Ordering::Relaxed);
        if started {
            self.publish_state(id).await;
        }
        let (lost, done) = (
            Arc::new(AtomicBool::new(false)),
            Arc::new(AtomicU64::new(0)),
        );
        let (key, lease, progress) = (id.to_owned(), self.queue.lease(), Arc::clone(&done));
        let beating = tokio::spawn(heartbeat(
            Arc::clone(&self.store),
            id.to_owned(),
            self.queue.heartbeat,
            Arc::new(move |s: &dyn JobStore| {
                s.renew_chunk(
                    &key,
                    span.index,
                    fence,
                    &lease,
                    progress.load(Ordering::Relaxed),
                )
            }),
            Arc::clone(&lost),
        ));
        tracing::info!(
            job = id,
            chunk = span.index,
            runs = span.runs,
            "chunk started"
        );
        let clock = Instant::now();
        let (spec, exec_active) = (job.spec.clone(), Arc::clone(&active));
        let outcome = tokio::task::spawn_blocking(move || {
            execute_chunk(&spec, span, &exec_active, &lost, &done)
        })
        .await
        .unwrap_or_else(|e| Outcome::Failed(JobError::Task(e)));
        beating.abort();
        let (key, at, total) = (id.to_owned(), now_rfc3339(), job.progress.1);
        let stored = match outcome {
            Outcome::Done(results) => {
                let (store, a) = (Arc::clone(&self.store), Arc::clone(&active));
                let claim = (span.index, fence);
                self.db(move |_| {
                    commit_chunk(&a, store.as_ref(), &key, claim, total, &at, &results)
                })
                .await
                .map(|c| c.map(|c| c.finished))
            }
            Outcome::Failed(e) => {
                let detail = ApiError::from(e).body().error;
                let text = serde_json::to_string(&detail).unwrap_or_default();
                self.db(move |s| s.fail_chunk(&key, span.index, fence, &at, &text))
                    .await
                    .map(|failed| failed.then_some(true))
            }
            Outcome::Interrupted(Interrupt::Canceled | Interrupt::Lost) => Ok(None),
            Outcome::Interrupted(Interrupt::Requeue) => self
                .db(move |s| s.requeue_chunk(&key, span.index, fence))
                .await
                .map(|_| None),
        };
        match stored {
            // More chunks to go (or nothing of this run's to store).
            Ok(None | Some(false)) => {}
            Ok(Some(true)) => {
                if let Ok(Some(job)) = self.stored(id).await {
                    self.metrics.job_finished(job.state, clock.elapsed());
                }
                self.publish_state(id).await;
            }
            Err(e) => tracing::error!(job = id, error = %e, "cannot store the chunk's outcome"),
        }
        tracing::info!(
            job = id,
            chunk = span.index,
            secs = clock.elapsed().as_secs_f64(),
            "chunk ended"
        );
        self.deactivate(id);
        self.running.fetch_sub(1, Ordering::Relaxed);
        self.idle.notify_waiters();
    }
}
