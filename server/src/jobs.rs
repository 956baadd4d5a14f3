//! Batch jobs: admission (validation and limits), a bounded pool of workers whose CPU work runs
//! on blocking threads, cooperative cancellation, progress and events, and recovery after a
//! restart. Invariant: a job's state only moves forward (queued → running → final), except that
//! a running job interrupted by a shutdown or a crash goes back to queued and runs again from
//! the start (runs are deterministic, so its results are the same).

use std::collections::HashMap;
use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime};

use serde::Serialize;
use sim_core::scenario::{Scenario, ScenarioError, Sweep, presets};
use tokio::sync::{Notify, broadcast, mpsc};

use crate::csv::{SampleColumns, json_number};
use crate::error::{ApiError, ErrorDetail};
use crate::metrics::Metrics;
use crate::record::{RecordProgress, record_until};
use crate::store::{
    Inserted, JobKind, JobResults, JobState, JobStore, NewJob, StoreError, StoredJob,
};
use crate::summary::Summary;
use crate::sweep::{header_line, run_point};

/// Limits on what a job may ask for.
#[derive(Clone, Debug)]
pub struct JobLimits {
    /// Jobs waiting for a worker; more are refused with 503 and `Retry-After`.
    pub max_queued: usize,
    /// Longest simulated duration of one run (s).
    pub max_duration_secs: f64,
    /// Most samples one run may record.
    pub max_samples: u64,
    /// Most runs in one sweep.
    pub max_sweep_runs: usize,
}

impl Default for JobLimits {
    fn default() -> Self {
        Self {
            max_queued: 10_000,
            max_duration_secs: 600.0,
            max_samples: 1_000_000,
            max_sweep_runs: 10_000,
        }
    }
}

/// A job as the API shows it.
#[derive(Clone, Debug, Serialize, serde::Deserialize, utoipa::ToSchema)]
pub struct Job {
    /// Random, unguessable id (128 bits, hex).
    pub id: String,
    /// `run` or `sweep`.
    pub kind: JobKind,
    /// `queued`, `running`, `succeeded`, `failed` or `canceled`.
    pub state: JobState,
    /// How far it got.
    pub progress: Progress,
    /// When it was submitted (RFC 3339, UTC).
    pub created_at: String,
    /// When a worker started it.
    pub started_at: Option<String>,
    /// When it reached its final state.
    pub finished_at: Option<String>,
    /// Why it failed.
    pub error: Option<ErrorDetail>,
    /// FNV-1a 64 of the canonical JSON of its scenario or sweep (`fnv1a64:` + 16 hex digits).
    pub content_hash: String,
}

/// Progress of a job.
#[derive(Clone, Debug, Serialize, serde::Deserialize, utoipa::ToSchema)]
pub struct Progress {
    /// Units done.
    pub done: u64,
    /// Units in all.
    pub total: u64,
    /// `samples` for a run, `runs` for a sweep.
    pub unit: String,
}

/// What a client submits: a scenario, a preset by name, or a sweep.
#[derive(Clone, Debug)]
pub enum JobInput {
    /// One scenario.
    Scenario(Box<Scenario>),
    /// A sweep.
    Sweep(Box<Sweep>),
}

/// The canonical form of a validated submission.
struct Admitted {
    kind: JobKind,
    spec: String,
    total: u64,
}

fn unit_of(kind: JobKind) -> &'static str {
    match kind {
        JobKind::Run => "samples",
        JobKind::Sweep => "runs",
    }
}

/// RFC 3339 UTC timestamp of now, with milliseconds.
pub fn now_rfc3339() -> String {
    humantime::format_rfc3339_millis(SystemTime::now()).to_string()
}

/// FNV-1a 64 of `text`, as `fnv1a64:` + 16 hex digits.
pub fn content_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("fnv1a64:{h:016x}")
}

/// A random id of 128 bits from the operating system, in hex.
///
/// # Errors
/// The operating system's random source failed.
pub fn random_id() -> Result<String, ApiError> {
    let mut bytes = [0_u8; 16];
    getrandom::fill(&mut bytes).map_err(ApiError::internal)?;
    Ok(bytes.iter().fold(String::with_capacity(32), |mut s, b| {
        use std::fmt::Write as _;
        let _ = write!(s, "{b:02x}");
        s
    }))
}

/// Number of samples a scenario records: both ends of the duration included.
fn sample_count(s: &Scenario) -> u64 {
    let n = (s.duration_secs / s.sample_interval_secs).floor();
    if n.is_finite() && n >= 0.0 {
        // Saturating: huge counts are refused by the limit check anyway.
        #[expect(
            clippy::cast_possible_truncation,
            clippy::cast_sign_loss,
            reason = "finite, non-negative and floored; `as` saturates at u64::MAX"
        )]
        let n = n as u64;
        n.saturating_add(1)
    } else {
        u64::MAX
    }
}

impl JobLimits {
    fn check_scenario(&self, s: &Scenario, path: &str) -> Result<(), ApiError> {
        let field = |f: &str| {
            if path.is_empty() {
                f.to_owned()
            } else {
                format!("{path}.{f}")
            }
        };
        if s.duration_secs > self.max_duration_secs {
            return Err(ApiError::InvalidField {
                field: field("duration_secs"),
                reason: format!(
                    "must be <= {} s on this server, got {}",
                    self.max_duration_secs, s.duration_secs
                ),
            });
        }
        let n = sample_count(s);
        if n > self.max_samples {
            return Err(ApiError::InvalidField {
                field: field("sample_interval_secs"),
                reason: format!(
                    "the run would record {n} samples; at most {} on this server",
                    self.max_samples
                ),
            });
        }
        Ok(())
    }

    /// Validates a submission fully (the scenario builds and its initial state projects onto
    /// contact; a sweep expands and each point builds) and returns its canonical form.
    fn admit(&self, input: &JobInput) -> Result<Admitted, ApiError> {
        match input {
            JobInput::Scenario(s) => {
                self.check_scenario(s, "scenario")?;
                s.build()
                    .and_then(sim_core::scenario::BuiltScenario::start)
                    .map_err(|e| prefix("scenario", e))?;
                Ok(Admitted {
                    kind: JobKind::Run,
                    spec: s.to_json_pretty(),
                    total: sample_count(s),
                })
            }
            JobInput::Sweep(sw) => {
                let points = sw.expand().map_err(|e| prefix("sweep", e))?;
                if points.len() > self.max_sweep_runs {
                    return Err(ApiError::InvalidField {
                        field: "sweep.parameters".into(),
                        reason: format!(
                            "the sweep has {} runs; at most {} on this server",
                            points.len(),
                            self.max_sweep_runs
                        ),
                    });
                }
                for p in &points {
                    self.check_scenario(&p.scenario, &format!("runs[{}]", p.index))?;
                    p.scenario
                        .build()
                        .map_err(|e| prefix(&format!("runs[{}]", p.index), e))?;
                }
                Ok(Admitted {
                    kind: JobKind::Sweep,
                    spec: sw.to_json_pretty(),
                    total: points.len() as u64,
                })
            }
        }
    }
}

/// Parses the body of `POST /jobs`: `{"scenario": {...}}`, `{"preset": "name"}` or
/// `{"sweep": {...}}` — exactly one of them.
///
/// # Errors
/// 400 for a body that is not a JSON object with one of these keys; 422 (with the field path
/// inside the scenario or sweep) for one that does not validate; 404 for an unknown preset.
pub fn parse_job_input(body: &[u8]) -> Result<JobInput, ApiError> {
    let value: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| ApiError::Malformed {
            message: format!("the body is not JSON: {e}"),
        })?;
    let serde_json::Value::Object(map) = value else {
        return Err(ApiError::Malformed {
            message: "the body must be a JSON object with `scenario`, `preset` or `sweep`".into(),
        });
    };
    let keys: Vec<&str> = map.keys().map(String::as_str).collect();
    match keys.as_slice() {
        ["scenario"] => {
            let text = map["scenario"].to_string();
            let s = Scenario::from_json(&text).map_err(|e| prefix("scenario", e))?;
            Ok(JobInput::Scenario(Box::new(s)))
        }
        ["preset"] => {
            let name = map["preset"]
                .as_str()
                .ok_or_else(|| ApiError::InvalidField {
                    field: "preset".into(),
                    reason: "must be a string (see GET /api/v1/presets)".into(),
                })?;
            let s =
                presets::get(name).ok_or_else(|| ApiError::not_found(format!("preset {name}")))?;
            Ok(JobInput::Scenario(Box::new(s)))
        }
        ["sweep"] => {
            let text = map["sweep"].to_string();
            let s = Sweep::from_json(&text).map_err(|e| prefix("sweep", e))?;
            Ok(JobInput::Sweep(Box::new(s)))
        }
        _ => Err(ApiError::Malformed {
            message: format!(
                "the body must have exactly one of `scenario`, `preset` or `sweep`; it has {keys:?}"
            ),
        }),
    }
}

/// The error with its field path under `root` (e.g. `scenario.object.shape.radius_m`).
fn prefix(root: &str, e: ScenarioError) -> ApiError {
    ApiError::Invalid(e.under(root))
}

/// A job that a worker may run: its cancel flags, live progress and event channel.
struct Active {
    /// A client canceled it.
    cancel: AtomicBool,
    /// The server is shutting down: stop and put it back in the queue.
    requeue: AtomicBool,
    /// Units done (live; the store has it only at start and end).
    done: AtomicU64,
    /// Events for `/jobs/{id}/events`.
    events: broadcast::Sender<JobEvent>,
}

impl Active {
    fn new() -> Arc<Self> {
        Arc::new(Self {
            cancel: AtomicBool::new(false),
            requeue: AtomicBool::new(false),
            done: AtomicU64::new(0),
            events: broadcast::channel(EVENT_BUFFER).0,
        })
    }
}

/// Events a slow subscriber may fall behind by before it is told it missed some.
const EVENT_BUFFER: usize = 256;

/// Why a run stopped before its end.
enum Interrupt {
    Canceled,
    Requeue,
}

/// How a job's execution ended.
enum Outcome {
    Done(JobResults),
    Failed(ErrorDetail),
    Interrupted(Interrupt),
}

/// The job system: the store, the queue, the workers' shared state.
pub struct Jobs {
    store: Arc<dyn JobStore>,
    limits: JobLimits,
    queue: mpsc::UnboundedSender<String>,
    receiver: tokio::sync::Mutex<mpsc::UnboundedReceiver<String>>,
    active: Mutex<HashMap<String, Arc<Active>>>,
    queued: AtomicUsize,
    running: AtomicUsize,
    idle: Notify,
    metrics: Arc<Metrics>,
}

/// One event of a job, as the JSON text sent to subscribers.
#[derive(Clone, Debug)]
pub struct JobEvent {
    /// The message.
    pub text: Arc<str>,
    /// True for the job's final state: nothing follows it.
    pub is_final: bool,
}

impl JobEvent {
    /// A progress or samples event.
    fn progress(event: &serde_json::Value) -> Self {
        Self {
            text: Arc::from(event.to_string()),
            is_final: false,
        }
    }
}

/// A job's event stream: the current state first, then what happens.
pub struct Subscription {
    /// The job as it is now (JSON event text).
    pub current: JobEvent,
    /// Later events; `None` when the job had already finished.
    pub events: Option<broadcast::Receiver<JobEvent>>,
}

impl Jobs {
    /// A job system over `store`; call [`Jobs::recover`] and [`Jobs::spawn_workers`] next.
    pub fn new(store: Arc<dyn JobStore>, limits: JobLimits, metrics: Arc<Metrics>) -> Arc<Self> {
        let (queue, receiver) = mpsc::unbounded_channel();
        Arc::new(Self {
            store,
            limits,
            queue,
            receiver: tokio::sync::Mutex::new(receiver),
            active: Mutex::new(HashMap::new()),
            queued: AtomicUsize::new(0),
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
    ) -> Result<T, ApiError> {
        let store = Arc::clone(&self.store);
        tokio::task::spawn_blocking(move || f(store.as_ref()))
            .await
            .map_err(ApiError::internal)?
            .map_err(ApiError::internal)
    }

    fn active(&self, id: &str) -> Option<Arc<Active>> {
        self.active.lock().ok()?.get(id).cloned()
    }

    fn activate(&self, id: &str) -> Arc<Active> {
        let a = Active::new();
        if let Ok(mut map) = self.active.lock() {
            map.insert(id.to_owned(), Arc::clone(&a));
        }
        a
    }

    fn deactivate(&self, id: &str) {
        if let Ok(mut map) = self.active.lock() {
            map.remove(id);
        }
    }

    /// The API view of a stored job, with live progress for a running one.
    fn view(&self, job: &StoredJob) -> Job {
        let done = match (job.state, self.active(&job.id)) {
            (JobState::Running, Some(a)) => a.done.load(Ordering::Relaxed),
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

    fn job_event(job: &Job) -> JobEvent {
        let event = serde_json::json!({ "type": "job", "job": job });
        JobEvent {
            text: Arc::from(event.to_string()),
            is_final: job.state.is_final(),
        }
    }

    async fn publish_state(&self, id: &str) {
        if let (Some(a), Ok(Some(job))) = (self.active(id), self.stored(id).await) {
            let _ = a.events.send(Self::job_event(&self.view(&job)));
        }
    }

    async fn stored(&self, id: &str) -> Result<Option<StoredJob>, ApiError> {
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
    ) -> Result<(Job, bool), ApiError> {
        let limits = self.limits.clone();
        let admitted = tokio::task::spawn_blocking(move || limits.admit(&input))
            .await
            .map_err(ApiError::internal)??;
        if self.queued.load(Ordering::Relaxed) >= self.limits.max_queued {
            return Err(ApiError::Busy {
                what: format!("the job queue ({} jobs)", self.limits.max_queued),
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
            Inserted::Existing(job) if job.content_hash != hash => Err(ApiError::Conflict(
                "this Idempotency-Key was used for a different submission".into(),
            )),
            Inserted::Existing(job) => Ok((self.view(&job), false)),
            Inserted::New(job) => {
                self.enqueue(&job.id);
                self.metrics.job_submitted();
                Ok((self.view(&job), true))
            }
        }
    }

    fn enqueue(&self, id: &str) {
        self.activate(id);
        self.queued.fetch_add(1, Ordering::Relaxed);
        // The receiver lives as long as `self`; a send cannot fail while we exist.
        let _ = self.queue.send(id.to_owned());
    }

    /// After a start: puts interrupted jobs back in the queue, oldest first. Returns how many.
    ///
    /// # Errors
    /// Storage failure.
    pub async fn recover(&self) -> Result<usize, ApiError> {
        let ids = self.db(|s| s.recover()).await?;
        for id in &ids {
            self.enqueue(id);
        }
        Ok(ids.len())
    }

    /// A job by id.
    ///
    /// # Errors
    /// 404 unknown id, 500 store.
    pub async fn get(&self, id: &str) -> Result<Job, ApiError> {
        let job = self
            .stored(id)
            .await?
            .ok_or_else(|| ApiError::not_found(format!("job {id}")))?;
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
    ) -> Result<(Vec<Job>, Option<i64>), ApiError> {
        let jobs = self.db(move |s| s.list(state, after, limit)).await?;
        let next = if jobs.len() == limit as usize {
            jobs.last().map(|j| j.seq)
        } else {
            None
        };
        Ok((jobs.iter().map(|j| self.view(j)).collect(), next))
    }

    /// Cancels a queued or running job; it stops within one progress step of its run.
    ///
    /// # Errors
    /// 404 unknown, 409 already finished, 500 store.
    pub async fn cancel(&self, id: &str) -> Result<Job, ApiError> {
        let job = self.get(id).await?;
        if job.state.is_final() {
            return Err(ApiError::Conflict(format!(
                "job {id} has already finished ({})",
                job.state.key()
            )));
        }
        let (key, at) = (id.to_owned(), now_rfc3339());
        if !self.db(move |s| s.cancel(&key, &at)).await? {
            return Err(ApiError::Conflict(format!("job {id} has already finished")));
        }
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
    pub async fn delete(&self, id: &str) -> Result<(), ApiError> {
        let job = self.get(id).await?;
        if !job.state.is_final() {
            return Err(ApiError::Conflict(format!(
                "job {id} is {}; cancel it first",
                job.state.key()
            )));
        }
        let key = id.to_owned();
        if self.db(move |s| s.delete(&key)).await? {
            Ok(())
        } else {
            Err(ApiError::not_found(format!("job {id}")))
        }
    }

    /// The job's summary JSON (a run: the `grasplab run --json` summary; a sweep: its rows).
    ///
    /// # Errors
    /// 404 unknown, 409 not succeeded, 500 store.
    pub async fn summary(&self, id: &str) -> Result<String, ApiError> {
        self.require_succeeded(id).await?;
        let key = id.to_owned();
        self.db(move |s| s.summary(&key))
            .await?
            .ok_or_else(|| ApiError::not_found(format!("summary of job {id}")))
    }

    /// Checks that a job exists and succeeded; returns it.
    ///
    /// # Errors
    /// 404 unknown, 409 not (yet) succeeded.
    pub async fn require_succeeded(&self, id: &str) -> Result<StoredJob, ApiError> {
        let job = self
            .stored(id)
            .await?
            .ok_or_else(|| ApiError::not_found(format!("job {id}")))?;
        if job.state != JobState::Succeeded {
            return Err(ApiError::Conflict(format!(
                "job {id} is {}; results exist once it has succeeded",
                job.state.key()
            )));
        }
        Ok(job)
    }

    /// The store (for streaming results).
    pub fn store(&self) -> Arc<dyn JobStore> {
        Arc::clone(&self.store)
    }

    /// Subscribes to a job's events.
    ///
    /// # Errors
    /// 404 unknown.
    pub async fn subscribe(&self, id: &str) -> Result<Subscription, ApiError> {
        // Subscribe before reading the state, so nothing between the two is missed.
        let events = self.active(id).map(|a| a.events.subscribe());
        let job = self.get(id).await?;
        let events = if job.state.is_final() { None } else { events };
        Ok(Subscription {
            current: Self::job_event(&job),
            events,
        })
    }

    /// Number of jobs waiting and running (for metrics and readiness).
    pub fn load(&self) -> (usize, usize) {
        (
            self.queued.load(Ordering::Relaxed),
            self.running.load(Ordering::Relaxed),
        )
    }

    /// Counts by state from the store.
    ///
    /// # Errors
    /// 500 store.
    pub async fn counts(&self) -> Result<Vec<(JobState, u64)>, ApiError> {
        self.db(|s| s.count_by_state()).await
    }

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
                loop {
                    let next = {
                        let mut rx = jobs.receiver.lock().await;
                        tokio::select! {
                            biased;
                            _ = shutdown.wait_for(|s| *s) => None,
                            id = rx.recv() => id,
                        }
                    };
                    let Some(id) = next else { break };
                    jobs.queued.fetch_sub(1, Ordering::Relaxed);
                    jobs.run_one(&id).await;
                }
            });
        }
        set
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
        if let Ok(map) = self.active.lock() {
            for a in map.values() {
                a.requeue.store(true, Ordering::Relaxed);
            }
        }
        while self.running.load(Ordering::Relaxed) > 0 {
            let _ = tokio::time::timeout(Duration::from_millis(50), self.idle.notified()).await;
        }
    }

    async fn run_one(&self, id: &str) {
        let key = id.to_owned();
        let at = now_rfc3339();
        let started = match self.db(move |s| s.start(&key, &at)).await {
            Ok(started) => started,
            Err(e) => {
                tracing::error!(job = id, error = %e, "cannot start job");
                false
            }
        };
        if !started {
            // Canceled while queued.
            self.deactivate(id);
            return;
        }
        let Ok(Some(job)) = self.stored(id).await else {
            self.deactivate(id);
            return;
        };
        let active = self.active(id).unwrap_or_else(|| self.activate(id));
        self.running.fetch_add(1, Ordering::Relaxed);
        self.publish_state(id).await;
        tracing::info!(job = id, kind = ?job.kind, "job started");
        let clock = Instant::now();
        let exec_active = Arc::clone(&active);
        let outcome = tokio::task::spawn_blocking(move || execute(&job, &exec_active))
            .await
            .unwrap_or_else(|e| {
                Outcome::Failed(
                    ApiError::internal(format!("job panicked: {e}"))
                        .body()
                        .error,
                )
            });
        let key = id.to_owned();
        let at = now_rfc3339();
        let stored = match outcome {
            Outcome::Done(results) => {
                self.metrics
                    .job_finished(JobState::Succeeded, clock.elapsed());
                self.db(move |s| s.succeed(&key, &at, &results)).await
            }
            Outcome::Failed(detail) => {
                self.metrics.job_finished(JobState::Failed, clock.elapsed());
                let text = serde_json::to_string(&detail).unwrap_or_default();
                self.db(move |s| s.fail(&key, &at, &text)).await
            }
            Outcome::Interrupted(Interrupt::Canceled) => {
                self.metrics
                    .job_finished(JobState::Canceled, clock.elapsed());
                Ok(())
            }
            Outcome::Interrupted(Interrupt::Requeue) => self.db(move |s| s.requeue(&key)).await,
        };
        if let Err(e) = stored {
            tracing::error!(job = id, error = %e, "cannot store the job's outcome");
        }
        self.publish_state(id).await;
        tracing::info!(job = id, secs = clock.elapsed().as_secs_f64(), "job ended");
        self.deactivate(id);
        self.running.fetch_sub(1, Ordering::Relaxed);
        self.idle.notify_waiters();
    }
}

fn interrupt_of(a: &Active) -> ControlFlow<Interrupt> {
    if a.cancel.load(Ordering::Relaxed) {
        ControlFlow::Break(Interrupt::Canceled)
    } else if a.requeue.load(Ordering::Relaxed) {
        ControlFlow::Break(Interrupt::Requeue)
    } else {
        ControlFlow::Continue(())
    }
}

fn failed(e: impl Into<ApiError>) -> Outcome {
    Outcome::Failed(e.into().body().error)
}

/// Runs a job to its end on the calling (blocking) thread.
fn execute(job: &StoredJob, active: &Active) -> Outcome {
    match job.kind {
        JobKind::Run => execute_run(&job.spec, active),
        JobKind::Sweep => execute_sweep(&job.spec, active),
    }
}

fn execute_run(spec: &str, active: &Active) -> Outcome {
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
    let columns = SampleColumns::new([fingers[0].n_joints(), fingers[1].n_joints()]);
    let header = columns.header();
    let column_names: Vec<&str> = header.split(',').collect();
    let mut rows = Vec::new();
    let mut values = Vec::new();
    let flow = record_until(&scenario.name, sim, &mut |p: RecordProgress<'_>| {
        let from = rows.len();
        let streaming = active.events.receiver_count() > 0;
        let mut batch = Vec::new();
        for o in p.new_samples {
            rows.push(columns.line(o, &mut values));
            if streaming {
                batch.push(serde_json::Value::Array(
                    values.iter().map(|v| json_number(*v)).collect(),
                ));
            }
        }
        active.done.store(p.done as u64, Ordering::Relaxed);
        if streaming {
            let event = serde_json::json!({
                "type": "samples",
                "from": from,
                "columns": column_names,
                "rows": batch,
                "progress": { "done": p.done, "unit": "samples" },
            });
            active.events.send(JobEvent::progress(&event)).ok();
        }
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
            header,
            rows,
        }),
        Err(e) => failed(ApiError::internal(e)),
    }
}

fn execute_sweep(spec: &str, active: &Active) -> Outcome {
    let points = match Sweep::from_json(spec).and_then(|s| s.expand()) {
        Ok(p) => p,
        Err(e) => return failed(e),
    };
    let params: Vec<String> = points.first().map_or_else(Vec::new, |p| {
        p.parameters.iter().map(|(k, _)| k.clone()).collect()
    });
    let mut rows = Vec::with_capacity(points.len());
    let mut table = Vec::with_capacity(points.len());
    for (k, point) in points.iter().enumerate() {
        if let ControlFlow::Break(why) = interrupt_of(active) {
            return Outcome::Interrupted(why);
        }
        let row = run_point(point);
        rows.push(row.csv_line());
        table.push(row.to_json());
        active.done.store(k as u64 + 1, Ordering::Relaxed);
        if active.events.receiver_count() > 0 {
            let event = serde_json::json!({
                "type": "progress",
                "progress": { "done": k + 1, "total": points.len(), "unit": "runs" },
                "row": table.last(),
            });
            active.events.send(JobEvent::progress(&event)).ok();
        }
    }
    let summary = serde_json::json!({ "runs": table, "parameters": params });
    Outcome::Done(JobResults {
        summary: summary.to_string(),
        header: header_line(&params),
        rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_job_body_needs_exactly_one_of_scenario_preset_sweep() {
        assert!(matches!(
            parse_job_input(b"[1]"),
            Err(ApiError::Malformed { .. })
        ));
        assert!(matches!(
            parse_job_input(b"{\"preset\":\"fig7_shaping_90\",\"sweep\":{}}"),
            Err(ApiError::Malformed { .. })
        ));
        assert!(matches!(
            parse_job_input(b"{\"preset\":\"nope\"}"),
            Err(ApiError::NotFound { .. })
        ));
        assert!(matches!(
            parse_job_input(b"{\"preset\":\"fig7_shaping_90\"}"),
            Ok(JobInput::Scenario(_))
        ));
    }

    #[test]
    fn a_scenario_error_names_the_field_under_its_root() {
        let mut s: serde_json::Value =
            serde_json::from_str(&presets::get("fig7_shaping_90").unwrap().to_json_pretty())
                .unwrap();
        s["object"]["shape"]["radius_m"] = serde_json::Value::from(-0.01);
        let body = serde_json::json!({ "scenario": s }).to_string();
        let err = parse_job_input(body.as_bytes())
            .and_then(|input| JobLimits::default().admit(&input).map(|_| ()))
            .unwrap_err();
        assert_eq!(err.field(), Some("scenario.object.shape.radius_m"));
        assert!(err.to_string().contains("must be > 0"), "{err}");
    }

    #[test]
    fn limits_refuse_long_runs_and_many_samples() {
        let mut s = presets::get("fig7_shaping_90").unwrap();
        let limits = JobLimits {
            max_duration_secs: 10.0,
            max_samples: 1000,
            ..JobLimits::default()
        };
        s.duration_secs = 20.0;
        let e = limits.check_scenario(&s, "scenario").unwrap_err();
        assert_eq!(e.field(), Some("scenario.duration_secs"));
        s.duration_secs = 5.0;
        let e = limits.check_scenario(&s, "").unwrap_err();
        assert_eq!(e.field(), Some("sample_interval_secs"));
        s.sample_interval_secs = 0.01;
        assert!(limits.check_scenario(&s, "").is_ok());
        assert_eq!(sample_count(&s), 501);
    }

    #[test]
    fn ids_are_random_and_hashes_are_stable() {
        let (a, b) = (random_id().unwrap(), random_id().unwrap());
        assert_eq!(a.len(), 32);
        assert_ne!(a, b);
        assert_eq!(content_hash(""), "fnv1a64:cbf29ce484222325");
        assert_eq!(content_hash("a"), "fnv1a64:af63dc4c8601ec8c");
    }
}
