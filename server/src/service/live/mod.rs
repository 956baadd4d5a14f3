//! Live WebSocket sessions (`GET /live`): a client starts a scenario, receives every sample it makes in frames (JSON rows, or binary `f64` rows) and changes its parameters while it runs; invariant: stepping runs off the async workers (`spawn_blocking`), and what waits for a slow client is bounded (at most [`LiveLimits::max_buffered_samples`] rows, the rest counted as missed, never queued without bound).
//!
//! The protocol (JSON text messages, and binary frames for who asks; `docs/live-protocol.md`
//! has the full account):
//!
//! Client → server, each an object with a `"type"`:
//!
//! - `{"type":"start","preset":"fig7_shaping_90"}` or `{"type":"start","scenario":{…}}` (a
//!   scenario file's content), with the options `rate_hz` (frames per wall-clock second, > 0,
//!   at most [`LiveLimits::max_frame_rate_hz`], default 30 or that limit) and `speed`
//!   (simulated seconds per wall-clock second: a number, default 1, or `"max"`: as fast as
//!   the client reads), and the subscription's `columns` and `format` (as `subscribe`). A
//!   second `start` replaces the run.
//! - `{"type":"subscribe","columns":[…],"format":"json"|"binary"}`: the frames' columns (keys
//!   of the run's table, as `started` lists them; omitted: all) and format (default JSON).
//! - `{"type":"set", …}` with the fields of [`sim_core::live::ParameterChange`]
//!   (`gamma_s_deg` | `gamma_s_rad`, `gamma_s_ramp_secs`, `gamma_s_profile`, `f_d_n`, `kv`,
//!   `sensor_error_deg`): applied at the current simulated time; a γs change ramps from the
//!   current value (Remark 1).
//! - `{"type":"pause"}`, `{"type":"resume"}`, `{"type":"step"}` (one frame while paused),
//!   `{"type":"reset"}` (back to the initial state of the started scenario),
//!   `{"type":"stop"}` (ends the run; the session stays open).
//!
//! Server → client:
//!
//! - `{"type":"started","scenario","law","n_joints","duration_secs","sample_interval_secs",
//!   "rate_hz","speed","frame_period_secs","frame_sim_secs","tip_radius_m",
//!   "initial_adjustment","columns","subscription"}`; `{"type":"subscribed","format","columns",
//!   "from_sample"}`;
//! - `{"type":"frame","seq","t","first","count","missed","rows"}`, or a binary message of the
//!   same (a 48-byte header, then little-endian `f64` rows; [`FRAME_MAGIC`]): samples `first`
//!   to `first + count − 1` in the subscribed columns, `missed` samples lost before them;
//! - `{"type":"ack","of":"set"|"pause"|"resume"|"step"|"reset"|"stop","t", …}`;
//! - `{"type":"event","t","event":{"kind","finger","corner","time_secs","action"}}` for each
//!   health event (`sim_core::health`), recorded (`finger_singular` by default; the run goes
//!   on) or stopping, sent before the first frame at or after its time;
//! - `{"type":"ended","status","t","missed","summary"}` when the run reaches its duration, a
//!   health stop (`contact_lost`, …) or a `stop` (`"stopped"`); the summary has the keys of
//!   `grasplab run --json`, its hash and checks over every sample;
//! - `{"type":"error","error":{"code","message","field"}}` (the body of an `ApiError`); a bad message
//!   never closes the session.
//!
//! Close codes: 1000 idle for [`LiveLimits::idle_timeout`], 1001 server shutting down, 1008 the
//! client does not read (a send blocked for twice the ping interval, or no pong for three),
//! 1009 a message larger than four times [`LiveLimits::max_message_bytes`] (smaller oversized
//! messages get a `too_large` error), 1002 a protocol error. A full pool refuses the upgrade
//! with 503 and `Retry-After`. A `start` waits while [`LiveLimits::max_starting_sessions`] runs
//! are in their first [`START_TRANSIENT_SECS`] (their costliest part), at most
//! [`MAX_START_WAIT`].

pub mod error;
mod limits;
mod messages;
mod outbox;
mod protocol;
mod run;
mod session;
#[cfg(test)]
mod snapshot_tests;

pub use error::LiveError;
pub use limits::{LiveLimits, MAX_START_WAIT, START_TRANSIENT_SECS};
pub use messages::{FRAME_HEADER_BYTES, FRAME_MAGIC, FrameHeader};
pub use protocol::{
    ClientMessage, Command, DEFAULT_RATE_HZ, Format, MAX_SPEED, Speed, StartMessage, StartRequest,
    SubscribeMessage, Subscription, parse_message,
};

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use axum::Router;
use axum::extract::State;
use axum::extract::ws::WebSocketUpgrade;
use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::http::HeaderMap;
use axum::response::Response;
use axum::routing::get;
use tokio::sync::{OwnedSemaphorePermit, Semaphore, watch};

use crate::service::error::{ApiError, ErrorBody};
use crate::service::shed::{Costly, RunAccess, Shedding};
use session::session;

/// The live-session service: limits, the shutdown signal and counters, shared by every session.
#[derive(Clone)]
pub struct Live {
    inner: Arc<Inner>,
}

struct Inner {
    limits: LiveLimits,
    shutdown: watch::Receiver<bool>,
    active: AtomicUsize,
    sent: AtomicU64,
    merged: AtomicU64,
    missed: AtomicU64,
    /// Places of the runs in their start (see [`LiveLimits::max_starting_sessions`]).
    starting: Arc<Semaphore>,
}

impl core::fmt::Debug for Live {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Live")
            .field("limits", &self.inner.limits)
            .field("active_sessions", &self.active_sessions())
            .finish_non_exhaustive()
    }
}

impl Live {
    /// The service; every session closes (1001) when `shutdown` becomes true.
    pub fn new(limits: LiveLimits, shutdown: watch::Receiver<bool>) -> Self {
        Self {
            inner: Arc::new(Inner {
                starting: Arc::new(Semaphore::new(limits.max_starting_sessions.max(1))),
                limits,
                shutdown,
                active: AtomicUsize::new(0),
                sent: AtomicU64::new(0),
                merged: AtomicU64::new(0),
                missed: AtomicU64::new(0),
            }),
        }
    }

    /// Sessions open now.
    pub fn active_sessions(&self) -> usize {
        self.inner.active.load(Ordering::Relaxed)
    }

    /// Frames sent to clients so far, over all sessions.
    pub fn frames_sent(&self) -> u64 {
        self.inner.sent.load(Ordering::Relaxed)
    }

    /// Frames merged into a later frame (their rows sent with it) because a client was slower
    /// than the stream.
    pub fn frames_merged(&self) -> u64 {
        self.inner.merged.load(Ordering::Relaxed)
    }

    /// Samples that clients missed (they fell further behind than
    /// [`LiveLimits::max_buffered_samples`]).
    pub fn samples_missed(&self) -> u64 {
        self.inner.missed.load(Ordering::Relaxed)
    }

    /// A place among the runs in their start: at once if one is free, else when one is (at
    /// most [`MAX_START_WAIT`], then none: the run starts anyway).
    async fn starting_place(&self) -> Option<OwnedSemaphorePermit> {
        let places = Arc::clone(&self.inner.starting);
        tokio::time::timeout(MAX_START_WAIT, places.acquire_owned())
            .await
            .ok()?
            .ok()
    }

    /// A session slot, if the pool is not full.
    fn acquire(&self) -> Option<Slot> {
        let max = self.inner.limits.max_sessions;
        self.inner
            .active
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| {
                (n < max).then_some(n + 1)
            })
            .ok()
            .map(|_| Slot(self.clone()))
    }
}

/// A place in the session pool, given back on drop.
struct Slot(Live);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.inner.active.fetch_sub(1, Ordering::AcqRel);
    }
}

/// The routes of the live service: `GET /live` (a WebSocket upgrade), its opening bounded by
/// `shed`, behind `access`.
pub fn routes(live: Live, shed: &Shedding, access: &RunAccess) -> Router {
    let route = access.guard(shed.limit(Costly::LiveOpening, get(upgrade)));
    Router::new().route("/live", route).with_state(live)
}

/// Seconds a refused client should wait.
const RETRY_AFTER_SECS: u32 = 5;

/// A live session (WebSocket, JSON text messages and binary frames; docs/live-protocol.md):
/// start a scenario, receive its samples as it runs, change its parameters on the way.
#[utoipa::path(get, path = "/api/v1/live", tag = "live", operation_id = "live",
    responses((status = 101, description = "WebSocket upgrade; then the session's messages (`x-websocket-messages`, docs/live-protocol.md)"),
              (status = 400, description = "Not a WebSocket upgrade (the field names the header)", body = ErrorBody),
              (status = 401, description = "Token required (a server with `--token`, without `--anonymous-live`)", body = ErrorBody),
              (status = 503, description = "The session pool is full, too many sessions are opening at once, or the server is shutting down",
               headers(("Retry-After" = u32, description = "Seconds to wait")), body = ErrorBody)),
    security((), ("bearer" = [])))]
pub(crate) async fn upgrade(
    State(live): State<Live>,
    headers: HeaderMap,
    ws: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let ws = crate::service::api::checked_upgrade(&headers, ws)?;
    if *live.inner.shutdown.borrow() {
        return Err(LiveError::ShuttingDown {
            retry_after_secs: RETRY_AFTER_SECS,
        }
        .into());
    }
    let slot = live.acquire().ok_or(LiveError::PoolFull {
        max_sessions: live.inner.limits.max_sessions,
        retry_after_secs: RETRY_AFTER_SECS,
    })?;
    let hard = hard_message_limit(&live.inner.limits);
    Ok(ws
        .max_message_size(hard)
        .max_frame_size(hard)
        .read_buffer_size(READ_BUFFER_BYTES)
        .on_upgrade(move |socket| session(socket, slot)))
}

/// The socket's read buffer. tungstenite zero-fills its free capacity before every read
/// attempt, and a session polls its socket at every turn of its loop: at the default 128 KiB
/// that zeroing was a quarter of the server's time under load (200 sessions). Client messages
/// are small; larger ones are read in several reads.
const READ_BUFFER_BYTES: usize = 4096;

/// Messages above this close the session (1009); between the soft and this limit they get an
/// error.
fn hard_message_limit(limits: &LiveLimits) -> usize {
    limits.max_message_bytes.saturating_mul(4).max(4096)
}
