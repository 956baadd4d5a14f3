//! A job's events: the messages of `/jobs/{id}/events` (one tagged enum, [`JobEventMessage`]),
//! numbered per job; the log that stores each (state changes and progress, in the job store)
//! before it is sent, so a client that reconnects gets what it missed after its last id; and a
//! subscription (where to start, then what happens).
//!
//! Invariant: an event is in the store before any subscriber gets it, and subscribers get a
//! job's events in id order (one emitter at a time per job). A client that subscribes and
//! then reads the log after its id therefore misses nothing and, skipping ids it has, gets
//! nothing twice. A run's `samples` rows are the one exception: they go to the subscribers of
//! the moment only; the log keeps the same id as a `progress` event.

use std::sync::{Arc, Mutex};

use serde::Serialize;
use serde_json::Value;
use tokio::sync::broadcast;

use super::view::Job;
use crate::service::store::{JobStore, StoreError, StoredEvent};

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
    /// A run's new samples (to the subscribers of the moment; the log keeps a `progress`).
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
    /// How far the job got: a sweep's new point (with its row), or a run's samples done.
    Progress {
        /// Units done (of all, for a sweep).
        progress: EventProgress,
        /// A sweep point's row (as in the sweep's summary).
        #[serde(skip_serializing_if = "Option::is_none")]
        #[schema(value_type = Option<Object>)]
        row: Option<&'a Value>,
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

/// A message with its id: `{"id": N, "type": …, …}`.
#[derive(Serialize)]
struct Numbered<'a> {
    id: u64,
    #[serde(flatten)]
    message: &'a JobEventMessage<'a>,
}

impl JobEventMessage<'_> {
    /// The JSON text of the message as the job's event `id`.
    pub fn to_text(&self, id: u64) -> String {
        serde_json::to_string(&Numbered { id, message: self }).unwrap_or_default()
    }
}

/// One event of a job, as the JSON text sent to subscribers.
#[derive(Clone, Debug)]
pub struct JobEvent {
    /// Its number in the job's log, from 1 (the cursor of `?after=`).
    pub id: u64,
    /// The message.
    pub text: Arc<str>,
    /// True for the job's final state: nothing follows it.
    pub is_final: bool,
}

impl JobEvent {
    /// The job's state as event `id`.
    pub(super) fn state(id: u64, job: &Job) -> Self {
        Self {
            id,
            text: Arc::from(JobEventMessage::Job { job }.to_text(id)),
            is_final: job.state.is_final(),
        }
    }
}

impl From<StoredEvent> for JobEvent {
    fn from(e: StoredEvent) -> Self {
        Self {
            id: e.id,
            text: Arc::from(e.text),
            is_final: e.is_final,
        }
    }
}

/// Events a slow subscriber may fall behind by before it reads the rest from the log.
const EVENT_BUFFER: usize = 256;

/// A job's event log while it may change: stored first, then sent to its subscribers.
pub(super) struct EventLog {
    store: Arc<dyn JobStore>,
    job: String,
    sender: broadcast::Sender<JobEvent>,
    /// Held from storing an event until it is sent, so subscribers get ids in order.
    order: Mutex<()>,
}

impl EventLog {
    pub(super) fn new(store: Arc<dyn JobStore>, job: &str) -> Self {
        Self {
            store,
            job: job.to_owned(),
            sender: broadcast::channel(EVENT_BUFFER).0,
            order: Mutex::new(()),
        }
    }

    /// Whether anyone follows the job now.
    pub(super) fn followed(&self) -> bool {
        self.sender.receiver_count() > 0
    }

    /// The events from now on.
    pub(super) fn subscribe(&self) -> broadcast::Receiver<JobEvent> {
        self.sender.subscribe()
    }

    /// Stores `stored` as the job's next event, then sends it, or `live` in its place with the
    /// same id (a run's samples), to the subscribers. Blocking (the store). Returns its id.
    ///
    /// # Errors
    /// Storage failure (nothing is sent).
    pub(super) fn emit(
        &self,
        stored: &JobEventMessage<'_>,
        is_final: bool,
        live: Option<&JobEventMessage<'_>>,
    ) -> Result<Option<u64>, StoreError> {
        let _order = self
            .order
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let mut text = None;
        let Some(id) = self.store.append_event(&self.job, is_final, &mut |id| {
            let t = stored.to_text(id);
            text = Some(t.clone());
            t
        })?
        else {
            return Ok(None);
        };
        if self.followed() {
            let text = match live {
                Some(live) => live.to_text(id),
                None => text.unwrap_or_default(),
            };
            let _ = self.sender.send(JobEvent {
                id,
                text: Arc::from(text),
                is_final,
            });
        }
        Ok(Some(id))
    }

    /// Runs `append`, a store operation that logs events of the job (a sweep chunk's commit),
    /// then sends the events it logged, in order, to the subscribers; holding the order lock
    /// throughout, so two workers here committing chunks of one job send their ids in order.
    /// Blocking (the store).
    ///
    /// # Errors
    /// Storage failure (nothing is sent).
    pub(super) fn logged<T>(
        &self,
        append: impl FnOnce() -> Result<(T, Vec<StoredEvent>), StoreError>,
    ) -> Result<T, StoreError> {
        let _order = self
            .order
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let (value, events) = append()?;
        if self.followed() {
            for e in events {
                let _ = self.sender.send(JobEvent::from(e));
            }
        }
        Ok(value)
    }
}

/// A job's event stream: where it starts, then what happens.
pub struct Subscription {
    /// The job's state as of event `after`, when the client gave no `?after` (then the stream
    /// goes on from there).
    pub head: Option<JobEvent>,
    /// The id after which the log is read (the client's `?after`, or the head's id).
    pub after: u64,
    /// Later events; `None` when the job had already finished (the log has them all).
    pub events: Option<broadcast::Receiver<JobEvent>>,
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::service::jobs::{JobLimits, Jobs};
    use crate::service::metrics::Metrics;
    use crate::service::store::{JobKind, JobStore, NewJob, SqliteStore};

    #[tokio::test]
    async fn a_finished_job_whose_log_lacks_its_final_state_gets_it_once_when_followed() {
        // A job that failed with no event logged: a crash between the two writes, or a job of
        // an older schema.
        let store = Arc::new(SqliteStore::in_memory().unwrap());
        store
            .insert(&NewJob {
                id: "old".into(),
                kind: JobKind::Run,
                spec: "{}".into(),
                content_hash: "h".into(),
                idempotency_key: None,
                total: 1,
                created_at: "t".into(),
            })
            .unwrap();
        let lease = crate::service::jobs::QueueConfig::default().lease();
        assert_eq!(store.start("old", &lease, "t").unwrap(), Some(1));
        let error = r#"{"code":"internal","message":"x","field":null}"#;
        assert!(store.fail("old", 1, "t", error).unwrap());
        let shared: Arc<dyn JobStore> = Arc::clone(&store) as Arc<dyn JobStore>;
        let jobs = Jobs::new(shared, JobLimits::default(), Arc::new(Metrics::default()));

        let sub = jobs.subscribe("old", Some(0)).await.unwrap();
        assert!(sub.head.is_none() && sub.events.is_none());
        let log = jobs.events_after("old", 0, 10).await.unwrap();
        assert_eq!(log.len(), 1);
        assert!(log[0].is_final && log[0].id == 1);
        let event: serde_json::Value = serde_json::from_str(&log[0].text).unwrap();
        assert_eq!(
            (event["id"].as_u64(), event["job"]["state"].as_str()),
            (Some(1), Some("failed"))
        );
        // Followed again, from now: its state as event 1, nothing appended.
        let sub = jobs.subscribe("old", None).await.unwrap();
        let head = sub.head.unwrap();
        assert!(head.is_final && head.id == 1 && sub.after == 1);
        assert_eq!(store.event_log_end("old").unwrap(), (1, true));
    }
}
