//! The job events WebSocket (`GET /jobs/{id}/events`): the current state, then progress,
//! samples and state changes until the final state.

use std::time::Duration;

use axum::body::Bytes;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::http::HeaderMap;
use axum::response::Response;

use super::upgrade;
use crate::service::error::{ApiError, ErrorBody};
use crate::service::jobs::JobEventMessage;
use crate::service::state::AppState;

/// Interval of WebSocket pings on event streams.
pub(super) const PING_EVERY: Duration = Duration::from_secs(20);

/// A job's events as they happen (WebSocket, JSON text messages): first `{"type":"job"}` with
/// the current state, then `progress` / `samples` (a run's new samples with their columns) and
/// `job` on every state change; `lagged` when a slow reader missed events. Closes (1000) after
/// the final state (1001 when the server shuts down).
#[utoipa::path(get, path = "/api/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 101, description = "WebSocket upgrade; then the job's messages (`x-websocket-messages`)"),
              (status = 400, description = "Not a WebSocket upgrade (the field names the header)", body = ErrorBody),
              (status = 404, description = "No such job", body = ErrorBody)))]
pub(super) async fn job_events(
    State(state): State<AppState>,
    Path(id): Path<String>,
    headers: HeaderMap,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let ws = upgrade::checked(&headers, ws)?;
    let sub = state.jobs.subscribe(&id).await?;
    let shutdown = state.shutdown.clone();
    Ok(ws
        .max_message_size(state.max_ws_message_bytes)
        .on_upgrade(move |socket| follow_job(socket, sub, shutdown)))
}

pub(super) fn close(code: u16, reason: &'static str) -> Message {
    Message::Close(Some(CloseFrame {
        code,
        reason: reason.into(),
    }))
}

pub(super) async fn follow_job(
    mut socket: WebSocket,
    sub: crate::service::jobs::Subscription,
    mut shutdown: tokio::sync::watch::Receiver<bool>,
) {
    if socket
        .send(Message::Text(sub.current.text.to_string().into()))
        .await
        .is_err()
    {
        return;
    }
    let Some(mut events) = sub.events else {
        let _ = socket.send(close(1000, "the job has finished")).await;
        return;
    };
    let mut ping = tokio::time::interval(PING_EVERY);
    ping.tick().await;
    let stopping = async move {
        let _ = shutdown.wait_for(|s| *s).await;
    };
    tokio::pin!(stopping);
    loop {
        tokio::select! {
            event = events.recv() => match event {
                Ok(event) => {
                    if socket.send(Message::Text(event.text.to_string().into())).await.is_err() {
                        return;
                    }
                    if event.is_final {
                        let _ = socket.send(close(1000, "the job has finished")).await;
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Lagged(missed)) => {
                    let text = JobEventMessage::Lagged { missed }.to_text();
                    if socket.send(Message::Text(text.into())).await.is_err() {
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Closed) => {
                    let _ = socket.send(close(1000, "the job has finished")).await;
                    return;
                }
            },
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Close(_)) | Err(_)) | None => return,
                Some(Ok(_)) => {}
            },
            _ = ping.tick() => {
                if socket.send(Message::Ping(Bytes::new())).await.is_err() {
                    return;
                }
            }
            () = &mut stopping => {
                let _ = socket.send(close(1001, "the server is shutting down")).await;
                return;
            }
        }
    }
}
