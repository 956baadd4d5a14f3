//! A job as the API shows it: its state, progress (live for a running job) and error.

use serde::Serialize;

use crate::service::error::ErrorDetail;
use crate::service::store::{JobKind, JobState};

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

pub(super) fn unit_of(kind: JobKind) -> &'static str {
    match kind {
        JobKind::Run => "samples",
        JobKind::Sweep => "runs",
    }
}
