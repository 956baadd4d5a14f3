//! `/readyz`: whether this replica can serve, for a load balancer or an orchestrator. Not
//! while it shuts down, and not while its database does not answer: a `SELECT 1` through the
//! store within [`PING_TIMEOUT`] (a PostgreSQL replica waits that long at most for a pooled
//! connection; a broken one is replaced, so the answer turns back to ready once the database
//! is back). A failure is 503 with a plain-text body naming the database (without its
//! password) and the reason.

use std::time::Duration;

use axum::extract::State;
use axum::http::StatusCode;
use axum::response::{IntoResponse, Response};

use crate::service::state::AppState;

/// How long the readiness check waits for the database.
pub const PING_TIMEOUT: Duration = Duration::from_secs(2);

/// Slack beyond [`PING_TIMEOUT`] for the blocking thread itself.
const SLACK: Duration = Duration::from_millis(500);

fn unavailable(body: String) -> Response {
    (StatusCode::SERVICE_UNAVAILABLE, body).into_response()
}

/// `GET /readyz`: `ready`, or 503 saying why not.
pub async fn readyz(State(state): State<AppState>) -> Response {
    if *state.shutdown.borrow() {
        return unavailable("not ready: shutting down\n".into());
    }
    let store = state.jobs.store();
    let ping = tokio::task::spawn_blocking(move || store.ping(PING_TIMEOUT));
    let failure = match tokio::time::timeout(PING_TIMEOUT + SLACK, ping).await {
        Ok(Ok(Ok(()))) => return "ready\n".into_response(),
        Ok(Ok(Err(e))) => e.to_string(),
        Ok(Err(e)) => format!("the check failed: {e}"),
        Err(_) => format!("no answer within {} s", PING_TIMEOUT.as_secs()),
    };
    tracing::warn!(database = %state.database, reason = %failure, "not ready");
    unavailable(format!(
        "not ready: database {} does not answer: {failure}\n",
        state.database
    ))
}
