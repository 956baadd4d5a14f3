//! `JobError`: why the job system refused a request or could not do its work. Each variant
//! carries its data; `From<JobError> for ApiError` (in `service::error`) gives the status and
//! the JSON body, once, where a handler answers.

use sim_core::scenario::ScenarioError;

use crate::service::store::{JobState, StoreError};

/// Why a job operation failed.
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// A scenario or sweep that sim-core refused (the field path under `scenario.`,
    /// `sweep.` or `runs[i].` for a submission).
    #[error(transparent)]
    Invalid(#[from] ScenarioError),
    /// A submission over one of the server's limits.
    #[error("{field}: {reason}")]
    Limit {
        /// The field, e.g. `scenario.duration_secs`.
        field: String,
        /// The limit.
        reason: String,
    },
    /// The queue is full.
    #[error("the job queue ({max_queued} jobs) is full")]
    QueueFull {
        /// The limit.
        max_queued: usize,
        /// Seconds the client should wait.
        retry_after_secs: u32,
    },
    /// An `Idempotency-Key` used again for other content.
    #[error("this Idempotency-Key was used for a different submission")]
    IdempotencyConflict,
    /// No job of this id.
    #[error("job {id} not found")]
    NotFound {
        /// The id asked for.
        id: String,
    },
    /// A succeeded job without this result (e.g. its `summary`).
    #[error("{what} of job {id} not found")]
    NoResult {
        /// The result, e.g. `summary`.
        what: &'static str,
        /// The job.
        id: String,
    },
    /// Cancelling a job that has finished (its state when known).
    #[error("job {id} has already finished{}", .state.map_or_else(String::new, |s| format!(" ({})", s.key())))]
    AlreadyFinished {
        /// The job.
        id: String,
        /// Its final state, when it was read.
        state: Option<JobState>,
    },
    /// Deleting a job that has not finished.
    #[error("job {id} is {}; cancel it first", .state.key())]
    NotFinished {
        /// The job.
        id: String,
        /// Its state.
        state: JobState,
    },
    /// Asking for results of a job that has not succeeded.
    #[error("job {id} is {}; results exist once it has succeeded", .state.key())]
    NotSucceeded {
        /// The job.
        id: String,
        /// Its state.
        state: JobState,
    },
    /// No figure of this name (or a run without poses to draw).
    #[error("figure {name} not found")]
    NoFigure {
        /// The name asked for.
        name: String,
    },
    /// A figure that could not be rendered.
    #[error("cannot render figure {name}: {reason}")]
    Render {
        /// The figure.
        name: String,
        /// The renderer's reason.
        reason: String,
    },
    /// A cached artifact that should be text and is not.
    #[error("artifact {file} of job {id} is not UTF-8")]
    NotText {
        /// The job.
        id: String,
        /// The artifact.
        file: String,
    },
    /// The Rerun SDK could not make the recording.
    #[cfg(feature = "rerun")]
    #[error(transparent)]
    Recording(crate::outputs::rerun::RerunError),
    /// A run's summary that does not serialize.
    #[error("cannot serialize the summary: {0}")]
    Summary(#[from] serde_json::Error),
    /// The store failed.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// A blocking task panicked or was cancelled.
    #[error("a blocking task failed: {0}")]
    Task(#[from] tokio::task::JoinError),
    /// The operating system's random source failed.
    #[error("the random source failed: {0}")]
    Random(#[from] getrandom::Error),
}
