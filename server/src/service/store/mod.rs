//! Durable jobs: the `JobStore` trait and its two implementations, embedded SQLite (the
//! default) and a shared PostgreSQL database ([`Database`] picks one from `--database`). Invariant: a job
//! is in the store before it is acknowledged, and its results (summary and result table) land
//! in one transaction together with its `succeeded` state, so a crash leaves either no result
//! or all. Results are typed data ([`table`]): the answers, CSV or JSON, are made from them on
//! the way out. Both databases get their tables from versioned migrations at start-up
//! (`migrate.rs`); a SQLite database of the older hand-rolled schema is converted first
//! (`schema.rs`).

mod chunks;
mod database;
mod events;
mod migrate;
mod postgres;
mod postgres_chunks;
mod rows;
mod schema;
mod sqlite;
mod sqlite_chunks;
pub mod table;
mod tls;

pub use chunks::{ChunkCommit, ChunkEventMessage, ChunkResults, ChunkSpan};
pub use database::Database;
pub use migrate::{HISTORY as MIGRATION_HISTORY, LATEST as MIGRATION_VERSION};
pub use postgres::PostgresStore;
pub use schema::{VERSION as SCHEMA_VERSION, current_key};
pub use sqlite::{FILE_NAME as SQLITE_FILE_NAME, SqliteStore};
pub use table::{ResultRows, Row, SweepRecord};
pub use tls::TlsMode;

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
    pub(super) fn key(self) -> &'static str {
        match self {
            Self::Run => "run",
            Self::Sweep => "sweep",
        }
    }

    pub(super) fn from_key(key: &str) -> Option<Self> {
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
    /// The error (JSON of [`crate::service::error::ErrorDetail`]) of a failed job.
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

/// What a job produced: its summary and its result table (the column keys and one typed row
/// per sample of a run, or per point of a sweep).
///
/// The summary is kept as the JSON text the job wrote, served as is: it is a document with its
/// own schema (`grasplab run --json`'s, documented by [`crate::outputs::summary::Summary`]; a
/// sweep's `runs` and `parameters`), read whole and never in parts or by field here, so a
/// typed or re-encoded copy would only add a second serialization that could drift.
#[derive(Clone, Debug, PartialEq)]
pub struct JobResults {
    /// The summary (JSON text).
    pub summary: String,
    /// The column keys, in order.
    pub columns: Vec<String>,
    /// The rows: samples for a run job, sweep points for a sweep job.
    pub rows: ResultRows,
}

/// One event of a job's log, as stored.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StoredEvent {
    /// Its number in the job's log, from 1.
    pub id: u64,
    /// The JSON text a client gets.
    pub text: String,
    /// True for the job's final state.
    pub is_final: bool,
}

/// A worker's lease on the job it runs: who holds it and for how long each claim or renewal
/// extends it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Lease {
    /// The replica's id (`--replica-id`).
    pub owner: String,
    /// How long the lease lasts from a claim or a renewal.
    pub duration: std::time::Duration,
}

impl Lease {
    /// The duration in whole milliseconds (as stored).
    pub(crate) fn millis(&self) -> i64 {
        i64::try_from(self.duration.as_millis()).unwrap_or(i64::MAX)
    }
}

/// A claimed job: its id and its new fencing token.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Claim {
    /// The job.
    pub id: String,
    /// Its fencing token under this claim.
    pub fence: u64,
    /// True if it was running under a lease that had ended (a lease expiry), false if it was
    /// queued.
    pub expired: bool,
    /// True if this claim started the job (it was queued and is now running).
    pub started: bool,
    /// The chunk of a sweep claimed (`fence` is the chunk's token); `None` for a run job.
    pub chunk: Option<ChunkSpan>,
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
pub enum StoreError {
    /// SQLite refused an operation.
    #[error("job store: {0}")]
    Sqlite(#[from] rusqlite::Error),
    /// PostgreSQL refused an operation.
    #[error("job store: {0}")]
    Postgres(#[from] ::postgres::Error),
    /// No connection of the pool could be had in time.
    #[error("job store: no database connection: {0}")]
    Pool(#[from] r2d2::Error),
    /// The database cannot be reached at start-up.
    #[error("job store: cannot connect to {url}: {reason}")]
    Connect {
        /// The database URL, without its password.
        url: String,
        /// Why, as the client said it.
        reason: String,
    },
    /// `--database` is not a URL of a store this binary has.
    #[error("job store: {url}: {reason}")]
    Url {
        /// The URL given, without its password.
        url: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A migration failed (its transaction is rolled back).
    #[error("job store: migration: {0}")]
    Migration(#[from] refinery::Error),
    /// The database has a migration applied that this binary does not have.
    #[error(
        "job store: {database} has migration version {found} applied, and this grasplab knows \
         versions up to {supported}: use a grasplab at least as new as the one that migrated it"
    )]
    MigrationTooNew {
        /// The database.
        database: String,
        /// Its newest applied migration.
        found: i64,
        /// The newest migration of this binary.
        supported: i64,
    },
    /// The lock held while migrating cannot be taken.
    #[error("job store: cannot lock {}: {source}", path.display())]
    Lock {
        /// The lock file.
        path: std::path::PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The data folder cannot be created.
    #[error("job store: cannot create {}: {source}", path.display())]
    CreateDir {
        /// The folder.
        path: std::path::PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The store is being closed (its connections are gone).
    #[error("job store: closed")]
    Closed,
    /// A thread panicked while it held the database.
    #[error("job store: a thread panicked while holding the database")]
    Poisoned,
    /// A running job's row disappeared before its results were stored.
    #[error("job store: job {id} vanished while running")]
    Vanished {
        /// The job.
        id: String,
    },
    /// The database was written by a newer grasplab (a schema this binary does not know).
    #[error(
        "job store: {database} has schema version {found}, and this grasplab knows versions up \
         to {supported}: open it with a newer grasplab"
    )]
    TooNew {
        /// The database file.
        database: String,
        /// Its schema version.
        found: i64,
        /// The newest version this binary reads and writes.
        supported: i64,
    },
    /// A job's results of an older schema do not read as that schema's (the database is left
    /// as it was).
    #[error("job store: cannot convert the results of job {id} to schema version {to}: {reason}")]
    Convert {
        /// The job.
        id: String,
        /// The version converted to.
        to: i64,
        /// What did not read.
        reason: String,
    },
    /// Results to store do not fit their job (a table of the other kind, rows of another width).
    #[error("job store: the results of job {id} do not fit it: {reason}")]
    Mismatch {
        /// The job.
        id: String,
        /// How.
        reason: String,
    },
    /// Stored results do not read back (a damaged database).
    #[error("job store: the stored results of job {id} are damaged: {reason}")]
    Damaged {
        /// The job.
        id: String,
        /// What did not read.
        reason: String,
    },
}

/// Result of the store's operations.
pub type StoreResult<T> = Result<T, StoreError>;

/// Where jobs and their results live. Synchronous: call it from blocking threads.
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
    /// Claims the oldest claimable unit of work for `lease.owner`: a run job that is queued or
    /// running under a lease that ended (its replica died or stalled; [`Claim::expired`]), or
    /// a chunk of a sweep. The oldest job comes first; a sweep's chunks are claimed in index
    /// order. A sweep's first claim splits it into chunks of `sweep_chunk_runs` runs (the job
    /// becomes running, without a lease of its own) and claims its first chunk; its other
    /// chunks are claimable while the job runs, queued or with an ended lease. The claim marks
    /// the job or chunk running under a new fencing token, one more than its last, with its
    /// progress back at 0 and the lease ending `lease.duration` from now by the database's
    /// clock, in one transaction; two claimers, on one store or on two over one database,
    /// never get the same unit. `None` when nothing is claimable. A run job's worker renews
    /// the lease ([`JobStore::renew`]) and passes the token to [`JobStore::succeed`],
    /// [`JobStore::fail`] or [`JobStore::requeue`]; a chunk's, to the `_chunk` methods.
    ///
    /// # Errors
    /// Storage failure.
    fn claim(&self, lease: &Lease, at: &str, sweep_chunk_runs: u64) -> StoreResult<Option<Claim>>;
    /// The heartbeat of a chunk's worker: extends the lease of chunk `chunk` of the sweep `id`
    /// running under `fence` and stores its runs done `done` (the job's progress becomes the
    /// runs of its done chunks and those done in its running ones); false, with nothing
    /// written, if the job no longer runs (canceled) or the chunk no longer runs under that
    /// token (claimed again after its lease ended).
    ///
    /// # Errors
    /// Storage failure.
    fn renew_chunk(
        &self,
        id: &str,
        chunk: u64,
        fence: u64,
        lease: &Lease,
        done: u64,
    ) -> StoreResult<bool>;
    /// Stores a chunk's rows and marks it done, in one transaction, if the job runs and the
    /// chunk runs under `fence`; logs one progress event per run (`message` makes its text
    /// from its id, the sweep's runs done with it and its place in the chunk); and, if it was
    /// the sweep's last chunk, marks the job succeeded with its summary (every chunk's rows in
    /// run order) and column keys, in the same transaction. `None`, with nothing written, for
    /// a stale or canceled worker.
    ///
    /// # Errors
    /// [`StoreError::Mismatch`] for results that are not one row of each kind per run,
    /// storage failure.
    fn commit_chunk(
        &self,
        id: &str,
        chunk: u64,
        fence: u64,
        at: &str,
        results: &ChunkResults,
        message: &mut ChunkEventMessage<'_>,
    ) -> StoreResult<Option<ChunkCommit>>;
    /// Marks the sweep failed with the error JSON if its chunk `chunk` still runs under
    /// `fence`; false, with nothing written, otherwise.
    ///
    /// # Errors
    /// Storage failure.
    fn fail_chunk(
        &self,
        id: &str,
        chunk: u64,
        fence: u64,
        at: &str,
        error_json: &str,
    ) -> StoreResult<bool>;
    /// Puts a chunk running under `fence` back in the queue, its lease released (shutdown);
    /// false if it no longer runs under that token.
    ///
    /// # Errors
    /// Storage failure.
    fn requeue_chunk(&self, id: &str, chunk: u64, fence: u64) -> StoreResult<bool>;
    /// Claims the queued job `id` as [`JobStore::claim`] does and returns its fencing token;
    /// `None` if it was not queued (e.g. canceled meanwhile, or claimed by another worker).
    ///
    /// # Errors
    /// Storage failure.
    fn start(&self, id: &str, lease: &Lease, at: &str) -> StoreResult<Option<u64>>;
    /// The worker's heartbeat: extends the lease of a job running under `fence` to
    /// `lease.duration` from now and stores its progress `done`; false, with nothing written,
    /// if it no longer runs under that token (canceled, or claimed again after the lease
    /// ended): the worker stops.
    ///
    /// # Errors
    /// Storage failure.
    fn renew(&self, id: &str, fence: u64, lease: &Lease, done: u64) -> StoreResult<bool>;
    /// Stores the results and marks the job succeeded, in one transaction, if it still runs
    /// under `fence`; false, with nothing written, if it was canceled or started again under
    /// a newer token meanwhile (a stale worker).
    ///
    /// # Errors
    /// [`StoreError::Vanished`] for a job that is gone, results that do not fit, or storage
    /// failure.
    fn succeed(&self, id: &str, fence: u64, at: &str, results: &JobResults) -> StoreResult<bool>;
    /// Marks the job failed with the error JSON if it still runs under `fence`; false, with
    /// nothing written, otherwise.
    ///
    /// # Errors
    /// Storage failure.
    fn fail(&self, id: &str, fence: u64, at: &str, error_json: &str) -> StoreResult<bool>;
    /// Marks a queued or running job canceled; false if it had already finished.
    ///
    /// # Errors
    /// Storage failure.
    fn cancel(&self, id: &str, at: &str) -> StoreResult<bool>;
    /// Puts a job running under `fence` back in the queue, its lease released (shutdown
    /// before it finished: another replica claims it at once); false if it no longer runs
    /// under that token.
    ///
    /// # Errors
    /// Storage failure.
    fn requeue(&self, id: &str, fence: u64) -> StoreResult<bool>;
    /// Deletes a finished job and its results; false if there was no such finished job.
    ///
    /// # Errors
    /// Storage failure.
    fn delete(&self, id: &str) -> StoreResult<bool>;
    /// At a replica's start: gives back at once the running jobs and chunks that this replica
    /// may know to be dead, and returns how many went back to the queue. The SQLite store is
    /// one node's (an embedded file is one server's), so every running run job and chunk goes
    /// back (a chunked sweep stays running, its done chunks kept). On PostgreSQL, those leased
    /// by `lease.owner` (a previous process of a replica with a stable `--replica-id`) go back;
    /// a running job without a lease nor chunks (started by a binary from before leases) gets
    /// one of `lease.duration`, so that it is claimed again if nobody renews it; every other
    /// job and chunk is left to its lease.
    ///
    /// # Errors
    /// Storage failure.
    fn recover(&self, lease: &Lease) -> StoreResult<u64>;
    /// The summary JSON of a succeeded job.
    ///
    /// # Errors
    /// Storage failure.
    fn summary(&self, id: &str) -> StoreResult<Option<String>>;
    /// The column keys of a succeeded job's result table.
    ///
    /// # Errors
    /// Storage failure.
    fn columns(&self, id: &str) -> StoreResult<Option<Vec<String>>>;
    /// Up to `limit` rows of a job's result table from index `from` (none for an unknown job or
    /// one without results).
    ///
    /// # Errors
    /// Storage failure.
    fn rows(&self, id: &str, from: u64, limit: u32) -> StoreResult<ResultRows>;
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
    /// Appends the job's next event (state changes and progress) and returns its id, one more
    /// than the last one's; `message` makes its text from the id. `None` for an unknown job.
    ///
    /// # Errors
    /// Storage failure.
    fn append_event(
        &self,
        id: &str,
        is_final: bool,
        message: &mut dyn FnMut(u64) -> String,
    ) -> StoreResult<Option<u64>>;
    /// Up to `limit` of the job's events with an id above `after`, in order.
    ///
    /// # Errors
    /// Storage failure.
    fn events_after(&self, id: &str, after: u64, limit: u32) -> StoreResult<Vec<StoredEvent>>;
    /// The id of the job's last event (0 for none) and whether its final state is logged.
    ///
    /// # Errors
    /// Storage failure.
    fn event_log_end(&self, id: &str) -> StoreResult<(u64, bool)>;
    /// Answers a trivial query (`SELECT 1`), waiting at most `timeout` for a connection (the
    /// readiness check, `/readyz`).
    ///
    /// # Errors
    /// The database does not answer: unreachable, down, or no connection free in time.
    fn ping(&self, timeout: std::time::Duration) -> StoreResult<()>;
    /// Deletes every finished job (succeeded, failed, canceled) whose `finished_at` is before
    /// `cutoff` (the same RFC 3339 form, so text order is time order), with its results,
    /// artifacts and events (`--retention-days`); the number deleted. One `DELETE`: safe when
    /// several replicas run it at once (each row goes once).
    ///
    /// # Errors
    /// Storage failure.
    fn delete_finished_before(&self, cutoff: &str) -> StoreResult<u64>;
}
