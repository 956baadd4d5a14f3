//! A job's events: the JSON text sent to the subscribers of `/jobs/{id}/events`, and a
//! subscription (the current state first, then what happens).

use std::sync::Arc;

use tokio::sync::broadcast;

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
    pub(super) fn progress(event: &serde_json::Value) -> Self {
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
