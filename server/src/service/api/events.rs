//! The job events WebSocket (`GET /jobs/{id}/events[?after=ID]`): the current state, or the
//! logged events after the client's last id, then progress, samples and state changes until
//! the final state: from the run when it runs on this replica, else read from the store's log
//! every [`POLL_EVERY`] (a job that another replica runs; a run's `samples` come only from
//! the replica that runs it, its log has their `progress`).

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::rejection::QueryRejection;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, Query, State};
use axum::http::HeaderMap;
use axum::response::Response;
use tokio::sync::broadcast;
use tokio::sync::broadcast::error::RecvError;

use super::upgrade;
use crate::service::error::{ApiError, ErrorBody};
use crate::service::jobs::{JobError, JobEvent, Jobs, Subscription};
use crate::service::state::AppState;

/// Interval of WebSocket pings on event streams.
const PING_EVERY: Duration = Duration::from_secs(20);

/// Logged events read from the store at a time (a resuming or slow client).
const PAGE: u32 = 500;

/// How often a follower reads the job's log when no run here sends it the events (the job
/// waits, or runs on another replica).
const POLL_EVERY: Duration = Duration::from_millis(200);

/// Polls with nothing new before a follower looks at the job's state.
const STATE_EVERY: u32 = 5;

/// A job's events as they happen (WebSocket, JSON text messages, each with its `id`, numbered
/// per job from 1). Without `after`: first `{"type":"job"}` with the current state (its `id`
/// the last logged event's), then `progress` / `samples` (a run's new samples with their
/// columns) and `job` on every state change. With `after=ID` (the id of the last event a
/// client got): every logged event after it (state changes and progress; a run's samples as
/// their `progress`), then the same. A slow reader catches up from the log. Closes (1000)
/// after the final state (1001 when the server shuts down).
#[utoipa::path(get, path = "/api/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "Job id"),
           ("after" = Option<u64>, Query, description = "Resume after this event id (the `id` of the last event received)")),
    responses((status = 101, description = "WebSocket upgrade; then the job's messages (`x-websocket-messages`)"),
              (status = 400, description = "Not a WebSocket upgrade (the field names the header)", body = ErrorBody),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 422, description = "Bad query", body = ErrorBody)))]
pub(super) async fn job_events(
    State(state): State<AppState>,
    Path(id): Path<String>,
    query: Result<Query<HashMap<String, String>>, QueryRejection>,
    headers: HeaderMap,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let ws = upgrade::checked(&headers, ws)?;
    let Query(q) = query.map_err(|e| ApiError::Malformed {
        message: e.body_text(),
    })?;
    if let Some(k) = q.keys().find(|k| k.as_str() != "after") {
        return Err(ApiError::InvalidField {
            field: k.clone(),
            reason: "unknown query parameter (after)".into(),
        });
    }
    let after = q
        .get("after")
        .map(|a| {
            a.parse::<u64>().map_err(|_| ApiError::InvalidField {
                field: "after".into(),
                reason: format!("must be the id of an event, a whole number, got {a:?}"),
            })
        })
        .transpose()?;
    let sub = state.jobs.subscribe(&id, after).await?;
    let follow = Follow {
        jobs: Arc::clone(&state.jobs),
        id,
        shutdown: state.shutdown.clone(),
    };
    Ok(ws
        .max_message_size(state.max_ws_message_bytes)
        .on_upgrade(move |socket| follow.run(socket, sub)))
}

fn close(code: u16, reason: &'static str) -> Message {
    Message::Close(Some(CloseFrame {
        code,
        reason: reason.into(),
    }))
}

/// Whether the stream goes on after a send.
enum Sent {
    More,
    Final,
    Gone,
}

/// One client following one job.
struct Follow {
    jobs: Arc<Jobs>,
    id: String,
    shutdown: tokio::sync::watch::Receiver<bool>,
}

impl Follow {
    async fn send(socket: &mut WebSocket, event: &JobEvent, cursor: &mut u64) -> Sent {
        if socket
            .send(Message::Text(event.text.to_string().into()))
            .await
            .is_err()
        {
            return Sent::Gone;
        }
        *cursor = event.id;
        if event.is_final {
            let _ = socket.send(close(1000, "the job has finished")).await;
            Sent::Final
        } else {
            Sent::More
        }
    }

    /// Sends the logged events after `cursor`, a page at a time. With `unless_run_here`, a
    /// page read while a run here began is not sent: that run's events come from it, a run's
    /// with their samples.
    async fn catch_up(
        &self,
        socket: &mut WebSocket,
        cursor: &mut u64,
        unless_run_here: bool,
    ) -> Sent {
        loop {
            let page = match self.jobs.events_after(&self.id, *cursor, PAGE).await {
                Ok(page) => page,
                Err(e) => {
                    tracing::error!(job = %self.id, error = %e, "cannot read the job's events");
                    let _ = socket
                        .send(close(1011, "cannot read the job's events"))
                        .await;
                    return Sent::Gone;
                }
            };
            if unless_run_here && self.jobs.runs_here(&self.id) {
                return Sent::More;
            }
            let full = page.len() == PAGE as usize;
            for event in &page {
                match Self::send(socket, event, cursor).await {
                    Sent::More => {}
                    done => return done,
                }
            }
            if !full {
                return Sent::More;
            }
        }
    }

    /// A poll of the log, when no run here sends the job's events: what another replica's run
    /// logged after `cursor`. A run here that began since gets followed from now on (`live`).
    /// After [`STATE_EVERY`] polls with nothing new, the job's state is looked at: a job that
    /// has ended (its final event logged before the cursor, which a race of two replicas can
    /// cause) gets its state sent as the final event; a job that is gone ends the stream.
    async fn poll(
        &self,
        socket: &mut WebSocket,
        cursor: &mut u64,
        live: &mut Option<broadcast::Receiver<JobEvent>>,
        quiet: &mut u32,
    ) -> Sent {
        if live.is_some() && self.jobs.runs_here(&self.id) {
            return Sent::More;
        }
        if live.is_none() {
            // Subscribed before the log is read: nothing between them is missed.
            *live = self.jobs.local_events(&self.id);
        }
        let before = *cursor;
        let sent = self.catch_up(socket, cursor, live.is_some()).await;
        if !matches!(sent, Sent::More) || *cursor != before {
            *quiet = 0;
            return sent;
        }
        *quiet += 1;
        if *quiet < STATE_EVERY {
            return Sent::More;
        }
        *quiet = 0;
        match self.jobs.get(&self.id).await {
            Ok(job) if job.state.is_final() => match self.jobs.subscribe(&self.id, None).await {
                Ok(Subscription {
                    head: Some(head), ..
                }) => {
                    let mut at = head.id;
                    Self::send(socket, &head, &mut at).await
                }
                Ok(_) | Err(_) => Sent::More,
            },
            Ok(_) => Sent::More,
            Err(JobError::NotFound { .. }) => {
                let _ = socket.send(close(1000, "the job was deleted")).await;
                Sent::Gone
            }
            Err(e) => {
                tracing::warn!(job = %self.id, error = %e, "cannot read the followed job");
                Sent::More
            }
        }
    }

    async fn run(self, mut socket: WebSocket, sub: Subscription) {
        self.follow(&mut socket, sub).await;
        self.jobs.unfollow(&self.id);
    }

    async fn follow(&self, socket: &mut WebSocket, sub: Subscription) {
        let mut cursor = sub.after;
        let caught_up = match &sub.head {
            // Every event after the head's id came after the subscription: the live ones have
            // them all, a run's samples with their rows (a poll catches up the others).
            Some(head) => Self::send(socket, head, &mut cursor).await,
            None => self.catch_up(socket, &mut cursor, false).await,
        };
        if !matches!(caught_up, Sent::More) {
            return;
        }
        let Some(events) = sub.events else {
            let _ = socket.send(close(1000, "the job has finished")).await;
            return;
        };
        let mut live = Some(events);
        let mut ping = tokio::time::interval(PING_EVERY);
        ping.tick().await;
        let mut poll = tokio::time::interval(POLL_EVERY);
        poll.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        poll.tick().await;
        let mut quiet = 0;
        let mut shutdown = self.shutdown.clone();
        let stopping = async move {
            let _ = shutdown.wait_for(|s| *s).await;
        };
        tokio::pin!(stopping);
        loop {
            // Biased: the shutdown, then the run's events, so that what the run's channel holds
            // is sent before a poll of the log could send their logged twins (a run's samples
            // as `progress`).
            let sent = tokio::select! {
                biased;
                () = &mut stopping => {
                    let _ = socket.send(close(1001, "the server is shutting down")).await;
                    Sent::Gone
                }
                event = next_live(&mut live) => match event {
                    // Already sent from the log.
                    Ok(event) if event.id <= cursor => Sent::More,
                    Ok(event) => Self::send(socket, &event, &mut cursor).await,
                    Err(RecvError::Lagged(_)) => self.catch_up(socket, &mut cursor, false).await,
                    // The run here ended (finished, or its job went back to the queue or to
                    // another replica): the log from now on.
                    Err(RecvError::Closed) => {
                        live = None;
                        self.catch_up(socket, &mut cursor, false).await
                    }
                },
                incoming = socket.recv() => match incoming {
                    Some(Ok(Message::Close(_)) | Err(_)) | None => Sent::Gone,
                    Some(Ok(_)) => Sent::More,
                },
                _ = ping.tick() => {
                    if socket.send(Message::Ping(Bytes::new())).await.is_err() {
                        Sent::Gone
                    } else {
                        Sent::More
                    }
                }
                _ = poll.tick() => self.poll(socket, &mut cursor, &mut live, &mut quiet).await,
            };
            if !matches!(sent, Sent::More) {
                return;
            }
        }
    }
}

/// The next event of the run here, or never when there is none.
async fn next_live(
    live: &mut Option<broadcast::Receiver<JobEvent>>,
) -> Result<JobEvent, RecvError> {
    match live {
        Some(events) => events.recv().await,
        None => std::future::pending().await,
    }
}
