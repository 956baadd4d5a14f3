//! A job's events: the messages of `/jobs/{id}/events` (one tagged enum, [`JobEventMessage`]),
//! their JSON text as sent to subscribers, and a subscription (the current state first, then
//! what happens).

use std::sync::Arc;

use serde::Serialize;
use serde_json::Value;
use tokio::sync::broadcast;

use super::view::Job;

/// A message of the job events WebSocket, tagged by `"type"` (its schema is the document's
/// `JobEventMessage`).
#[derive(Clone, Debug, Serialize, utoipa::ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum JobEventMessage<'a> {
    /// The job's state (first, then on every change).
    Job {
        /// The job as the API shows it.
        #[schema(value_type = Job)]
        job: &'a Job,
    },
    /// A run's new samples.
    Samples {
        /// Index of the first row.
        from: usize,
        /// The column names.
        #[schema(value_type = Vec<String>)]
        columns: &'a [&'a str],
        /// One array of numbers per sample (`null` for NaN).
        #[schema(value_type = Vec<Vec<Option<f64>>>)]
        rows: Vec<Value>,
        /// Samples done.
        progress: EventProgress,
    },
    /// A sweep's new point.
    Progress {
        /// Runs done, of all.
        progress: EventProgress,
        /// The point's row (as in the sweep's summary).
        #[schema(value_type = Object)]
        row: &'a Value,
    },
    /// A slow reader missed events.
    Lagged {
        /// How many.
        missed: u64,
    },
}

/// How far a job got, as events show it.
#[derive(Clone, Copy, Debug, Serialize, utoipa::ToSchema)]
pub struct EventProgress {
    /// Units done.
    pub done: usize,
    /// Units in all (sweeps).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub total: Option<usize>,
    /// `samples` or `runs`.
    #[schema(value_type = String)]
    pub unit: &'static str,
}

impl JobEventMessage<'_> {
    /// The JSON text of the message.
    pub fn to_text(&self) -> String {
        serde_json::to_string(self).unwrap_or_default()
    }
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
    pub(super) fn progress(event: &JobEventMessage<'_>) -> Self {
        Self {
            text: Arc::from(event.to_text()),
            is_final: false,
        }
    }

    /// The job's state.
    pub(super) fn state(job: &Job) -> Self {
        Self {
            text: Arc::from(JobEventMessage::Job { job }.to_text()),
            is_final: job.state.is_final(),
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
