//! Batch jobs: admission (validation and limits), a bounded pool of workers that claim jobs
//! from the store's queue under a lease (`queue.rs`; any replica on one database takes any
//! job) and run them on blocking threads, cooperative cancellation, progress and events, and
//! recovery after a restart. Invariant: a job's state only moves forward (queued → running →
//! final), except that a running job interrupted by a shutdown, a crash or an ended lease goes
//! back to queued (or is claimed again) and runs again from the start (runs are deterministic,
//! so its results are the same).

mod admission;
pub mod artifacts;
pub mod error;
mod events;
mod execute;
mod ids;
mod queue;
#[cfg(test)]
mod snapshot_tests;
mod view;
mod worker;

pub use admission::{JobInput, JobLimits};
pub use error::JobError;
pub use events::{EventProgress, JobEvent, JobEventMessage, Subscription};
pub use ids::{content_hash, now_rfc3339, random_id};
pub use queue::{QueueConfig, default_replica_id};
pub use view::{Job, Progress};

use execute::Active;
use view::unit_of;

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use tokio::sync::{Notify, broadcast};

use crate::service::metrics::Metrics;
use crate::service::store::{Inserted, JobKind, JobState, JobStore, NewJob, StoreError, StoredJob};

/// The job system: the store (which is the queue), this replica's workers' shared state.
pub struct Jobs {
    store: Arc<dyn JobStore>,
    limits: JobLimits,
    queue: QueueConfig,
    /// A job was submitted here: one idle worker looks for it at once.
    wake: Notify,
    active: Mutex<HashMap<String, Arc<Active>>>,
    running: AtomicUsize,
    idle: Notify,
    metrics: Arc<Metrics>,
}

impl Jobs {
    /// A job system over `store` with the default queue settings (a random replica id).
    pub fn new(store: Arc<dyn JobStore>, limits: JobLimits, metrics: Arc<Metrics>) -> Arc<Self> {
        Self::with_queue(store, limits, QueueConfig::default(), metrics)
    }

    /// A job system over `store`; call [`Jobs::recover`] and [`Jobs::spawn_workers`] next.
    pub fn with_queue(
        store: Arc<dyn JobStore>,
        limits: JobLimits,
        queue: QueueConfig,
        metrics: Arc<Metrics>,
    ) -> Arc<Self> {
        Arc::new(Self {
            store,
            limits,
            queue,
            wake: Notify::new(),
            active: Mutex::new(HashMap::new()),
            running: AtomicUsize::new(0),
            idle: Notify::new(),
            metrics,
        })
    }

    /// The limits.
    pub fn limits(&self) -> &JobLimits {
        &self.limits
    }

    /// Runs a store operation on a blocking thread.
    async fn db<T: Send + 'static>(
        &self,
        f: impl FnOnce(&dyn JobStore) -> Result<T, StoreError> + Send + 'static,
    ) -> Result<T, JobError> {
        let store = Arc::clone(&self.store);
        Ok(tokio::task::spawn_blocking(move || f(store.as_ref())).await??)
    }

    fn active(&self, id: &str) -> Option<Arc<Active>> {
        self.active.lock().ok()?.get(id).cloned()
    }

    /// The job's active entry, made if there is none (a client here follows a job that waits).
    fn activate(&self, id: &str) -> Option<Arc<Active>> {
        let mut map = self.active.lock().ok()?;
        let a = map
            .entry(id.to_owned())
            .or_insert_with(|| Active::new(Arc::clone(&self.store), id));
        Some(Arc::clone(a))
    }

    /// The job's active entry, marked run by a worker here (under the map's lock, so that
    /// [`Jobs::unfollow`] never drops the entry of a run).
    fn activate_running(&self, id: &str) -> Arc<Active> {
        let Ok(mut map) = self.active.lock() else {
            let a = Active::new(Arc::clone(&self.store), id);
            a.running.store(true, Ordering::Relaxed);
            return a;
        };
        let a = map
            .entry(id.to_owned())
            .or_insert_with(|| Active::new(Arc::clone(&self.store), id));
        a.running.store(true, Ordering::Relaxed);
        a.workers.fetch_add(1, Ordering::Relaxed);
        Arc::clone(a)
    }

    /// A worker here ended its run of the job (a run job, or one chunk of a sweep): the entry
    /// goes with the last worker here that runs it.
    fn deactivate(&self, id: &str) {
        if let Ok(mut map) = self.active.lock()
            && map
                .get(id)
                .is_none_or(|a| a.workers.fetch_sub(1, Ordering::Relaxed) <= 1)
        {
            map.remove(id);
        }
    }

    /// A client here stopped following the job: its entry goes unless a worker here runs it
    /// or another client follows it (a job that waited here may have run on another replica).
    pub(crate) fn unfollow(&self, id: &str) {
        if let Ok(mut map) = self.active.lock()
            && map
                .get(id)
                .is_some_and(|a| !a.running.load(Ordering::Relaxed) && !a.events.followed())
        {
            map.remove(id);
        }
    }

    /// Whether a worker of this replica runs the job now.
    pub(crate) fn runs_here(&self, id: &str) -> bool {
        self.active(id)
            .is_some_and(|a| a.running.load(Ordering::Relaxed))
    }

    /// The job's events from now on, when it is active here (run here, or waiting and followed
    /// here); `None` otherwise (its events are read from the store's log).
    pub(crate) fn local_events(&self, id: &str) -> Option<broadcast::Receiver<JobEvent>> {
        self.active(id).map(|a| a.events.subscribe())
    }

    /// The API view of a stored job, with live progress for a running one.
    fn view(&self, job: &StoredJob) -> Job {
        let done = match (job.state, self.active(&job.id)) {
            // A sweep's chunks may run on several workers and replicas: its stored progress
            // is the sum of theirs.
            (JobState::Running, Some(a))
                if job.kind == JobKind::Run && a.running.load(Ordering::Relaxed) =>
            {
                a.done.load(Ordering::Relaxed)
            }
            _ => job.progress.0,
        };
        Job {
            id: job.id.clone(),
            kind: job.kind,
            state: job.state,
            progress: Progress {
                done,
                total: job.progress.1,
                unit: unit_of(job.kind).to_owned(),
            },
            created_at: job.created_at.clone(),
            started_at: job.started_at.clone(),
            finished_at: job.finished_at.clone(),
            error: job
                .error
                .as_deref()
                .and_then(|e| serde_json::from_str(e).ok()),
            content_hash: job.content_hash.clone(),
        }
    }

    /// Logs the job's state as it is stored now, and sends it to its subscribers here (those
    /// on other replicas read it from the log).
    async fn publish_state(&self, id: &str) {
        let Ok(Some(job)) = self.stored(id).await else {
            return;
        };
        let job = self.view(&job);
        let (active, store, key) = (self.active(id), Arc::clone(&self.store), id.to_owned());
        let logged = tokio::task::spawn_blocking(move || {
            let message = JobEventMessage::Job { job: &job };
            let is_final = job.state.is_final();
            match active {
                Some(a) => a.events.emit(&message, is_final, None),
                None => store.append_event(&key, is_final, &mut |n| message.to_text(n)),
            }
            .map_err(|e| e.to_string())
        })
        .await
        .map_err(|e| e.to_string())
        .and_then(|r| r);
        if let Err(e) = logged {
            tracing::error!(job = id, error = %e, "cannot log the job's state");
        }
    }

    async fn stored(&self, id: &str) -> Result<Option<StoredJob>, JobError> {
        let id = id.to_owned();
        self.db(move |s| s.get(&id)).await
    }

    /// Validates and stores a submission, then queues it. Returns the job and whether it is
    /// new (false: the idempotency key named an existing job with the same content).
    ///
    /// # Errors
    /// 422 invalid, 409 idempotency key reused with other content, 503 queue full, 500 store.
    pub async fn submit(
        &self,
        input: JobInput,
        idempotency_key: Option<String>,
    ) -> Result<(Job, bool), JobError> {
        let limits = self.limits.clone();
        let admitted = tokio::task::spawn_blocking(move || limits.admit(&input)).await??;
        // The queue is the store's, shared by every replica on it.
        let queued = self.db(|s| s.count_by_state()).await?.into_iter();
        let queued = queued
            .filter(|(s, _)| *s == JobState::Queued)
            .map(|(_, n)| n)
            .sum::<u64>();
        if queued >= self.limits.max_queued as u64 {
            return Err(JobError::QueueFull {
                max_queued: self.limits.max_queued,
                retry_after_secs: 5,
            });
        }
        let new = NewJob {
            id: random_id()?,
            kind: admitted.kind,
            content_hash: content_hash(&admitted.spec),
            spec: admitted.spec,
            idempotency_key,
            total: admitted.total,
            created_at: now_rfc3339(),
        };
        let hash = new.content_hash.clone();
        match self.db(move |s| s.insert(&new)).await? {
            Inserted::Existing(job) if job.content_hash != hash => {
                Err(JobError::IdempotencyConflict)
            }
            Inserted::Existing(job) => Ok((self.view(&job), false)),
            Inserted::New(job) => {
                self.enqueue(&job.id).await;
                self.metrics.job_submitted();
                Ok((self.view(&job), true))
            }
        }
    }

    /// Logs the job's (queued) state, then wakes a worker here: its `running` comes after it.
    async fn enqueue(&self, id: &str) {
        self.publish_state(id).await;
        self.wake.notify_one();
    }

    /// At the start: puts back in the queue the running jobs that this replica may know to be
    /// dead ([`JobStore::recover`]); the others are claimed again when their lease ends.
    /// Returns how many went back.
    ///
    /// # Errors
    /// Storage failure.
    pub async fn recover(&self) -> Result<u64, JobError> {
        let lease = self.queue.lease();
        self.db(move |s| s.recover(&lease)).await
    }

    /// A job by id.
    ///
    /// # Errors
    /// 404 unknown id, 500 store.
    pub async fn get(&self, id: &str) -> Result<Job, JobError> {
        let job = self
            .stored(id)
            .await?
            .ok_or_else(|| JobError::NotFound { id: id.to_owned() })?;
        Ok(self.view(&job))
    }

    /// A page of jobs after the cursor `after` (a job's `seq`), and the next cursor.
    ///
    /// # Errors
    /// 500 store.
    pub async fn list(
        &self,
        state: Option<JobState>,
        after: i64,
        limit: u32,
    ) -> Result<(Vec<Job>, Option<i64>), JobError> {
        let jobs = self.db(move |s| s.list(state, after, limit)).await?;
        let next = if jobs.len() == limit as usize {
            jobs.last().map(|j| j.seq)
        } else {
            None
        };
        Ok((jobs.iter().map(|j| self.view(j)).collect(), next))
    }

    /// Cancels a queued or running job; a run here stops within one progress step, a run on
    /// another replica at its next heartbeat (its lease renewal is refused).
    ///
    /// # Errors
    /// 404 unknown, 409 already finished, 500 store.
    pub async fn cancel(&self, id: &str) -> Result<Job, JobError> {
        let job = self.get(id).await?;
        if job.state.is_final() {
            return Err(JobError::AlreadyFinished {
                id: id.to_owned(),
                state: Some(job.state),
            });
        }
        let (key, at) = (id.to_owned(), now_rfc3339());
        if !self.db(move |s| s.cancel(&key, &at)).await? {
            return Err(JobError::AlreadyFinished {
                id: id.to_owned(),
                state: None,
            });
        }
        // A run here stops now; one on another replica at its next heartbeat.
        if let Some(a) = self.active(id) {
            a.cancel.store(true, Ordering::Relaxed);
        }
        self.publish_state(id).await;
        self.get(id).await
    }

    /// Deletes a finished job and its results.
    ///
    /// # Errors
    /// 404 unknown, 409 not finished, 500 store.
    pub async fn delete(&self, id: &str) -> Result<(), JobError> {
        let job = self.get(id).await?;
        if !job.state.is_final() {
            return Err(JobError::NotFinished {
                id: id.to_owned(),
                state: job.state,
            });
        }
        let key = id.to_owned();
        if self.db(move |s| s.delete(&key)).await? {
            Ok(())
        } else {
            Err(JobError::NotFound { id: id.to_owned() })
        }
    }

    /// The job's summary JSON (a run: the `grasplab run --json` summary; a sweep: its rows).
    ///
    /// # Errors
    /// 404 unknown, 409 not succeeded, 500 store.
    pub async fn summary(&self, id: &str) -> Result<String, JobError> {
        self.require_succeeded(id).await?;
        let key = id.to_owned();
        self.db(move |s| s.summary(&key))
            .await?
            .ok_or_else(|| JobError::NoResult {
                what: "summary",
                id: id.to_owned(),
            })
    }

    /// Checks that a job exists and succeeded; returns it.
    ///
    /// # Errors
    /// 404 unknown, 409 not (yet) succeeded.
    pub async fn require_succeeded(&self, id: &str) -> Result<StoredJob, JobError> {
        let job = self
            .stored(id)
            .await?
            .ok_or_else(|| JobError::NotFound { id: id.to_owned() })?;
        if job.state != JobState::Succeeded {
            return Err(JobError::NotSucceeded {
                id: id.to_owned(),
                state: job.state,
            });
        }
        Ok(job)
    }

    /// The store (for streaming results).
    pub fn store(&self) -> Arc<dyn JobStore> {
        Arc::clone(&self.store)
    }

    /// Subscribes to a job's events: after the client's last id `after`, read from the log;
    /// or, without one, from the job's state now (the head, numbered as the log's last event).
    /// A finished job whose log lacks its final state (a crash between storing the state and
    /// logging it, or a job of an older schema) gets it logged now.
    ///
    /// # Errors
    /// 404 unknown, 500 store.
    pub async fn subscribe(&self, id: &str, after: Option<u64>) -> Result<Subscription, JobError> {
        // Subscribe, then read the log's end, then the state: each is at least as new as the
        // one before, so nothing between them is missed. A job not final gets an entry here,
        // so that a run here sends it its samples.
        let known = self
            .stored(id)
            .await?
            .ok_or_else(|| JobError::NotFound { id: id.to_owned() })?;
        let events = if known.state.is_final() {
            None
        } else {
            self.activate(id).map(|a| a.events.subscribe())
        };
        let key = id.to_owned();
        let (mut last, logged_final) = self.db(move |s| s.event_log_end(&key)).await?;
        let job = self.get(id).await?;
        if job.state.is_final() && !logged_final {
            let (key, view) = (id.to_owned(), job.clone());
            let appended = self
                .db(move |s| {
                    s.append_event(&key, true, &mut |n| {
                        JobEventMessage::Job { job: &view }.to_text(n)
                    })
                })
                .await?;
            last = appended.unwrap_or(last);
        }
        let events = if job.state.is_final() { None } else { events };
        Ok(match after {
            Some(after) => Subscription {
                head: None,
                after,
                events,
            },
            None => Subscription {
                head: Some(JobEvent::state(last, &job)),
                after: last,
                events,
            },
        })
    }

    /// Up to `limit` logged events of a job after the id `after`.
    ///
    /// # Errors
    /// 500 store.
    pub async fn events_after(
        &self,
        id: &str,
        after: u64,
        limit: u32,
    ) -> Result<Vec<JobEvent>, JobError> {
        let key = id.to_owned();
        let events = self.db(move |s| s.events_after(&key, after, limit)).await?;
        Ok(events.into_iter().map(JobEvent::from).collect())
    }

    /// Number of jobs this replica's workers run now.
    pub fn running(&self) -> usize {
        self.running.load(Ordering::Relaxed)
    }

    /// Counts by state from the store.
    ///
    /// # Errors
    /// 500 store.
    pub async fn counts(&self) -> Result<Vec<(JobState, u64)>, JobError> {
        self.db(|s| s.count_by_state()).await
    }
}
