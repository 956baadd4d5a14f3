//! What every handler shares: the job system, the live sessions, metrics, the token and the
//! limits of a request, and the shutdown signal.

use std::sync::Arc;

use tokio::sync::watch;

use crate::service::jobs::Jobs;
use crate::service::live::Live;
use crate::service::metrics::Metrics;

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    /// The job system.
    pub jobs: Arc<Jobs>,
    /// Live WebSocket sessions.
    pub live: Live,
    /// Counters and histograms.
    pub metrics: Arc<Metrics>,
    /// The bearer token for writes, if any.
    pub token: Option<Arc<str>>,
    /// Largest request body (bytes).
    pub max_body_bytes: usize,
    /// Largest WebSocket message from a client (bytes).
    pub max_ws_message_bytes: usize,
    /// Becomes true when the server shuts down.
    pub shutdown: watch::Receiver<bool>,
    /// The job store's database as shown (its URL without the password): `/readyz` names it.
    pub database: Arc<str>,
    /// This replica's id (`--replica-id`): the `replica` label of `/metrics`.
    pub replica_id: Arc<str>,
}
