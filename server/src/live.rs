//! Live WebSocket sessions (`GET /live`): a client starts a scenario, watches it as a stream of frames and changes its parameters while it runs; invariant: stepping runs off the async workers (`spawn_blocking`), and what waits for a slow client is bounded (intermediate frames are coalesced and counted, never queued without bound).
//!
//! The protocol (JSON text messages; `docs/live-protocol.md` has the full account):
//!
//! Client → server, each an object with a `"type"`:
//!
//! - `{"type":"start","preset":"fig7_shaping_90"}` or `{"type":"start","scenario":{…}}` (a
//!   scenario file's content), with the options `rate_hz` (frames per wall-clock second, > 0,
//!   at most [`LiveLimits::max_frame_rate_hz`], default 30 or that limit) and `speed`
//!   (simulated seconds per wall-clock second: a number, default 1, or `"max"`: as fast as
//!   the client reads). A second `start` replaces the run.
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
//! - `{"type":"started","scenario","law","n_joints","duration_secs","rate_hz","speed",
//!   "frame_period_secs","frame_sim_secs","tip_radius_m","initial_adjustment"}`;
//! - `{"type":"frame","seq","t","dropped","state":{"q_rad","qdot_rad_per_s","object"},
//!   "observables":{…}}`: frame `seq` shows simulated time `t`; `dropped` frames were
//!   coalesced since the previous frame sent (so `seq` jumps by `dropped + 1`);
//! - `{"type":"ack","of":"set"|"pause"|"resume"|"step"|"reset"|"stop","t", …}`;
//! - `{"type":"event","t","event":{"kind","finger","corner","time_secs","action"}}` for each
//!   health event (`sim_core::health`), recorded (`finger_singular` by default; the run goes
//!   on) or stopping, sent before the first frame at or after its time;
//! - `{"type":"ended","status","t","summary"}` when the run reaches its duration, a health stop
//!   (`contact_lost`, …) or a `stop` (`"stopped"`); the summary has the keys of
//!   `grasplab run --json`;
//! - `{"type":"error","error":{"code","message","field"}}` ([`ApiError::body`]); a bad message
//!   never closes the session.
//!
//! Close codes: 1000 idle for [`LiveLimits::idle_timeout`], 1001 server shutting down, 1008 the
//! client does not read (a send blocked for twice the ping interval, or no pong for three),
//! 1009 a message larger than four times [`LiveLimits::max_message_bytes`] (smaller oversized
//! messages get a `too_large` error), 1002 a protocol error. A full pool refuses the upgrade
//! with 503 and `Retry-After`.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::Router;
use axum::extract::State;
use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::response::{IntoResponse, Response};
use axum::routing::get;
use futures_util::stream::SplitSink;
use futures_util::{SinkExt, StreamExt};
use serde::Serialize;
use serde_json::{Map, Value};
use sim_core::initial::InitialAdjustment;
use sim_core::live::{LawParameters, LiveSimulation, ParameterChange};
use sim_core::math::rad_to_deg;
use sim_core::observe::{EquilibriumReport, Observables, RunChecks, SettleBands};
use sim_core::scenario::{BuiltScenario, Scenario, presets};
use sim_core::simulation::Status;
use tokio::sync::{Notify, watch};
use tokio::task::JoinHandle;
use tokio::time::Instant;

use crate::error::ApiError;
use crate::record::RunRecord;
use crate::summary::{Adjustment, EventEntry, Summary};

/// Limits of the live sessions.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveLimits {
    /// Most sessions at once; one more is refused with 503 and `Retry-After`. Default 64.
    pub max_sessions: usize,
    /// Largest client message (bytes); a larger one gets a `too_large` error, one over four
    /// times this closes the session with 1009. Default 1 MiB.
    pub max_message_bytes: usize,
    /// Longest simulated duration of a live run (s). Default 600.
    pub max_duration_secs: f64,
    /// Highest `rate_hz` (frames per wall-clock second). Default 60.
    pub max_frame_rate_hz: f64,
    /// A session with no client message and no running simulation for this long is closed
    /// (1000). Default 60 s.
    pub idle_timeout: Duration,
    /// Interval of the server's pings. A client that takes no message for twice this, or
    /// answers no ping for three times this, is closed (1008). Default 15 s.
    pub ping_interval: Duration,
}

impl Default for LiveLimits {
    fn default() -> Self {
        Self {
            max_sessions: 64,
            max_message_bytes: 1 << 20,
            max_duration_secs: 600.0,
            max_frame_rate_hz: 60.0,
            idle_timeout: Duration::from_secs(60),
            ping_interval: Duration::from_secs(15),
        }
    }
}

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
    dropped: AtomicU64,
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
                limits,
                shutdown,
                active: AtomicUsize::new(0),
                sent: AtomicU64::new(0),
                dropped: AtomicU64::new(0),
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

    /// Frames coalesced away (never sent) because a client was slower than the stream.
    pub fn frames_dropped(&self) -> u64 {
        self.inner.dropped.load(Ordering::Relaxed)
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

/// The routes of the live service: `GET /live` (a WebSocket upgrade).
pub fn routes(live: Live) -> Router {
    Router::new().route("/live", get(upgrade)).with_state(live)
}

/// Seconds a refused client should wait.
const RETRY_AFTER_SECS: u32 = 5;

async fn upgrade(State(live): State<Live>, ws: WebSocketUpgrade) -> Response {
    if *live.inner.shutdown.borrow() {
        return ApiError::Busy {
            what: "the server (shutting down)".to_owned(),
            retry_after_secs: RETRY_AFTER_SECS,
        }
        .into_response();
    }
    let Some(slot) = live.acquire() else {
        return ApiError::Busy {
            what: format!(
                "the live-session pool ({} sessions)",
                live.inner.limits.max_sessions
            ),
            retry_after_secs: RETRY_AFTER_SECS,
        }
        .into_response();
    };
    let hard = hard_message_limit(&live.inner.limits);
    ws.max_message_size(hard)
        .max_frame_size(hard)
        .on_upgrade(move |socket| session(socket, slot))
}

/// Messages above this close the session (1009); between the soft and this limit they get an
/// error.
fn hard_message_limit(limits: &LiveLimits) -> usize {
    limits.max_message_bytes.saturating_mul(4).max(4096)
}

// ---------------------------------------------------------------------------------------------
// Messages

/// How fast simulated time runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Speed {
    /// Simulated seconds per wall-clock second.
    Factor(f64),
    /// As fast as the client reads: the next frame is computed when the previous one is sent.
    Max,
}

impl Serialize for Speed {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Self::Factor(v) => s.serialize_f64(*v),
            Self::Max => s.serialize_str("max"),
        }
    }
}

/// The largest numeric `speed`.
pub const MAX_SPEED: f64 = 1e4;

/// Default `rate_hz` (capped at the limit).
pub const DEFAULT_RATE_HZ: f64 = 30.0;

/// A parsed `start` message.
#[derive(Clone, Debug, PartialEq)]
pub struct StartRequest {
    /// The scenario (a preset's, or the one given).
    pub scenario: Box<Scenario>,
    /// Frames per wall-clock second.
    pub rate_hz: f64,
    /// Simulated seconds per wall-clock second.
    pub speed: Speed,
}

/// A client message.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Start (or replace) the run.
    Start(StartRequest),
    /// Change parameters.
    Set(ParameterChange),
    /// Pause the stream.
    Pause,
    /// Resume it.
    Resume,
    /// One frame while paused.
    Step,
    /// Back to the initial state.
    Reset,
    /// End the run.
    Stop,
}

impl Command {
    fn name(&self) -> &'static str {
        match self {
            Self::Start(_) => "start",
            Self::Set(_) => "set",
            Self::Pause => "pause",
            Self::Resume => "resume",
            Self::Step => "step",
            Self::Reset => "reset",
            Self::Stop => "stop",
        }
    }
}

const TYPES: &str = "start, set, pause, resume, step, reset, stop";

fn invalid(field: impl Into<String>, reason: impl Into<String>) -> ApiError {
    ApiError::InvalidField {
        field: field.into(),
        reason: reason.into(),
    }
}

/// Parses a client message; `limits` bound `rate_hz` and the scenario's duration.
///
/// # Errors
/// [`ApiError::Malformed`] for text that is not a JSON object, [`ApiError::InvalidField`]
/// naming the field (`type`, `rate_hz`, `gamma_s_deg`, …) and [`ApiError::Invalid`] for a
/// scenario refused by sim-core (its path under `scenario.`).
pub fn parse_message(text: &str, limits: &LiveLimits) -> Result<Command, ApiError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value: Value = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let message = format!("not valid JSON: {}", e.inner());
        if path == "." || path.is_empty() || path == "?" {
            ApiError::Malformed { message }
        } else {
            invalid(path, message)
        }
    })?;
    de.end().map_err(|e| ApiError::Malformed {
        message: format!("not valid JSON: {e}"),
    })?;
    let Value::Object(mut map) = value else {
        return Err(ApiError::Malformed {
            message: "a message is a JSON object with a \"type\"".to_owned(),
        });
    };
    let kind = match map.remove("type") {
        Some(Value::String(s)) => s,
        Some(other) => {
            return Err(invalid("type", format!("must be a string, got {other}")));
        }
        None => return Err(invalid("type", format!("missing (one of {TYPES})"))),
    };
    let bare = |map: &Map<String, Value>, command: Command| match map.keys().next() {
        Some(k) => Err(invalid(
            k.clone(),
            format!("unknown field of a `{}` message", command.name()),
        )),
        None => Ok(command),
    };
    match kind.as_str() {
        "start" => parse_start(map, limits).map(Command::Start),
        "set" => ParameterChange::from_json(&Value::Object(map).to_string())
            .map(Command::Set)
            .map_err(|e| invalid(e.field, e.reason)),
        "pause" => bare(&map, Command::Pause),
        "resume" => bare(&map, Command::Resume),
        "step" => bare(&map, Command::Step),
        "reset" => bare(&map, Command::Reset),
        "stop" => bare(&map, Command::Stop),
        other => Err(invalid(
            "type",
            format!("unknown message type `{other}` (one of {TYPES})"),
        )),
    }
}

fn parse_start(mut map: Map<String, Value>, limits: &LiveLimits) -> Result<StartRequest, ApiError> {
    let scenario = map.remove("scenario");
    let preset = map.remove("preset");
    let rate = map.remove("rate_hz");
    let speed = map.remove("speed");
    if let Some(k) = map.keys().next() {
        return Err(invalid(
            k.clone(),
            "unknown field of a `start` message (scenario, preset, rate_hz, speed)",
        ));
    }
    let scenario = match (scenario, preset) {
        (Some(_), Some(_)) => {
            return Err(invalid("preset", "give scenario or preset, not both"));
        }
        (None, None) => return Err(invalid("scenario", "give scenario or preset")),
        (None, Some(Value::String(name))) => presets::get(&name).ok_or_else(|| {
            invalid(
                "preset",
                format!(
                    "no preset `{name}` (presets: {})",
                    presets::names().join(", ")
                ),
            )
        })?,
        (None, Some(other)) => {
            return Err(invalid("preset", format!("must be a string, got {other}")));
        }
        (Some(v), None) => Scenario::from_json(&v.to_string())
            .map_err(|e| ApiError::Invalid(e.under("scenario")))?,
    };
    if scenario.duration_secs > limits.max_duration_secs {
        return Err(invalid(
            "scenario.duration_secs",
            format!(
                "a live run is at most {} s, got {}",
                limits.max_duration_secs, scenario.duration_secs
            ),
        ));
    }
    let max_rate = limits.max_frame_rate_hz;
    let rate_hz = match rate {
        None => DEFAULT_RATE_HZ.min(max_rate),
        Some(v) => match v.as_f64() {
            Some(r) if r > 0.0 && r <= max_rate => r,
            _ => {
                return Err(invalid(
                    "rate_hz",
                    format!("must be a number > 0 and <= {max_rate}, got {v}"),
                ));
            }
        },
    };
    let speed = match speed {
        None => Speed::Factor(1.0),
        Some(Value::String(s)) if s == "max" => Speed::Max,
        Some(v) => match v.as_f64() {
            Some(x) if x > 0.0 && x <= MAX_SPEED => Speed::Factor(x),
            _ => {
                return Err(invalid(
                    "speed",
                    format!("must be a number > 0 and <= {MAX_SPEED}, or \"max\", got {v}"),
                ));
            }
        },
    };
    Ok(StartRequest {
        scenario: Box::new(scenario),
        rate_hz,
        speed,
    })
}

// ---------------------------------------------------------------------------------------------
// Server messages

/// One frame: the observables of a state, with its place in the stream.
#[derive(Clone, Debug)]
struct Frame {
    seq: u64,
    dropped: u64,
    n_joints: [usize; 2],
    obs: Observables,
}

#[derive(Serialize)]
struct FrameMessage<'a> {
    #[serde(rename = "type")]
    kind: &'static str,
    seq: u64,
    t: f64,
    dropped: u64,
    state: FrameState<'a>,
    observables: FrameObservables,
}

#[derive(Serialize)]
struct FrameState<'a> {
    q_rad: [&'a [f64]; 2],
    qdot_rad_per_s: [&'a [f64]; 2],
    object: ObjectState,
}

#[derive(Serialize)]
struct ObjectState {
    x_m: f64,
    y_m: f64,
    theta_rad: f64,
    vx_m_per_s: f64,
    vy_m_per_s: f64,
    omega_rad_per_s: f64,
}

/// The observables of record/summary, named as there with their units; NaN (a quantity the law
/// does not define) is `null`.
#[derive(Serialize)]
struct FrameObservables {
    f_c_n: [f64; 2],
    f_n: [f64; 2],
    lambda_n: [f64; 2],
    delta_f_n: [f64; 2],
    delta_lambda_n: [f64; 2],
    delta_n_n: [f64; 2],
    s_n_nm: f64,
    alpha_deg: f64,
    phi0_deg: f64,
    phi_deg: f64,
    gamma_s_deg: f64,
    phi2_minus_phi1_deg: f64,
    force_angle_deg: [f64; 2],
    force_angle_geometric_deg: [f64; 2],
    line_angle_deg: f64,
    contact_angle_deg: [f64; 2],
    interaction_length_m: f64,
    tip_distance_m: f64,
    tip_m: [[f64; 2]; 2],
    contact_point_m: [[f64; 2]; 2],
    v_j: f64,
    w_w: f64,
    kinetic_j: f64,
    dissipated_j: f64,
    actuator_work_j: f64,
    friction_needed: [f64; 2],
    max_position_residual_m: f64,
}

impl Frame {
    fn to_json(&self) -> String {
        let o = &self.obs;
        let deg = rad_to_deg;
        let [n0, n1] = self.n_joints;
        let message = FrameMessage {
            kind: "frame",
            seq: self.seq,
            t: o.t_secs,
            dropped: self.dropped,
            state: FrameState {
                q_rad: [&o.q_rad[0][..n0], &o.q_rad[1][..n1]],
                qdot_rad_per_s: [&o.qdot_rad_per_s[0][..n0], &o.qdot_rad_per_s[1][..n1]],
                object: ObjectState {
                    x_m: o.object_pose[0],
                    y_m: o.object_pose[1],
                    theta_rad: o.object_pose[2],
                    vx_m_per_s: o.object_velocity[0],
                    vy_m_per_s: o.object_velocity[1],
                    omega_rad_per_s: o.object_velocity[2],
                },
            },
            observables: FrameObservables {
                f_c_n: o.contact_force_n,
                f_n: o.normal_force_n,
                lambda_n: o.tangential_force_n,
                delta_f_n: o.delta_f_n,
                delta_lambda_n: o.delta_lambda_n,
                delta_n_n: o.delta_n_n,
                s_n_nm: o.s_n_nm,
                alpha_deg: deg(o.alpha_rad),
                phi0_deg: deg(o.phi0_rad),
                phi_deg: deg(o.phi_rad),
                gamma_s_deg: deg(o.gamma_s_rad),
                phi2_minus_phi1_deg: deg(o.finger_angle_diff_rad),
                force_angle_deg: o.force_angle_rad.map(deg),
                force_angle_geometric_deg: o.force_angle_geometric_rad.map(deg),
                line_angle_deg: deg(o.line_angle_rad),
                contact_angle_deg: o.contact_angle_rad.map(deg),
                interaction_length_m: o.interaction_length_m,
                tip_distance_m: o.tip_distance_m,
                tip_m: o.tip_m.map(|p| [p.x, p.y]),
                contact_point_m: o.contact_point_m.map(|p| [p.x, p.y]),
                v_j: o.lyapunov_v_j,
                w_w: o.dissipation_w,
                kinetic_j: o.kinetic_energy_j,
                dissipated_j: o.dissipated_j,
                actuator_work_j: o.actuator_work_j,
                friction_needed: o.friction_needed,
                max_position_residual_m: o.max_position_residual_m,
            },
        };
        serde_json::to_string(&message).unwrap_or_default()
    }
}

fn error_message(e: &ApiError) -> String {
    #[derive(Serialize)]
    struct Msg {
        #[serde(rename = "type")]
        kind: &'static str,
        #[serde(flatten)]
        body: crate::error::ErrorBody,
    }
    tracing::debug!(code = e.code(), message = %e, "live message refused");
    to_json(&Msg {
        kind: "error",
        body: e.body(),
    })
}

fn to_json<T: Serialize>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_default()
}

fn ack(of: &str, t: f64, parameters: Option<LawParameters>) -> String {
    let mut m = Map::new();
    m.insert("type".into(), "ack".into());
    m.insert("of".into(), of.into());
    m.insert("t".into(), t.into());
    if let Some(p) = parameters {
        m.insert(
            "parameters".into(),
            serde_json::to_value(p).unwrap_or(Value::Null),
        );
    }
    Value::Object(m).to_string()
}

// ---------------------------------------------------------------------------------------------
// The outbox: the bounded, coalescing queue between the session and the socket writer

enum Out {
    Frame(Box<Frame>),
    Text(String),
    Ping,
}

/// Most control messages (acks, errors, pings) waiting for the writer; beyond it the client
/// is not reading and the session closes.
const MAX_QUEUED_CONTROL: usize = 256;

#[derive(Default)]
struct OutboxQueue {
    items: VecDeque<Out>,
    control: usize,
    frames: usize,
    close: Option<(u16, String)>,
}

/// Messages for the writer, in order. A frame pushed behind a frame still waiting replaces
/// it (the waiting one is dropped and counted), so the queue holds at most one frame between
/// two control messages.
struct Outbox {
    queue: Mutex<OutboxQueue>,
    /// Wakes the writer.
    ready: Notify,
    /// Wakes the session when the writer took a frame.
    drained: Notify,
    live: Live,
}

impl Outbox {
    fn new(live: Live) -> Self {
        Self {
            queue: Mutex::new(OutboxQueue::default()),
            ready: Notify::new(),
            drained: Notify::new(),
            live,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, OutboxQueue> {
        // A poisoned queue still holds valid data (pushes and pops do not panic midway).
        self.queue
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    fn push_frame(&self, mut frame: Frame) {
        let mut q = self.lock();
        if let Some(Out::Frame(old)) = q.items.back() {
            frame.dropped += old.dropped + 1;
            self.live.inner.dropped.fetch_add(1, Ordering::Relaxed);
            q.items.pop_back();
            q.frames -= 1;
        }
        q.items.push_back(Out::Frame(Box::new(frame)));
        q.frames += 1;
        drop(q);
        self.ready.notify_one();
    }

    /// Queues a control message; false when too many are waiting.
    fn push(&self, item: Out) -> bool {
        let mut q = self.lock();
        if q.control >= MAX_QUEUED_CONTROL {
            return false;
        }
        q.control += 1;
        q.items.push_back(item);
        drop(q);
        self.ready.notify_one();
        true
    }

    fn has_frame(&self) -> bool {
        self.lock().frames > 0
    }

    /// Asks the writer to send a close frame now, ahead of what is waiting.
    fn close(&self, code: u16, reason: String) {
        let mut q = self.lock();
        q.items.clear();
        q.control = 0;
        q.frames = 0;
        q.close = Some((code, reason));
        drop(q);
        self.ready.notify_one();
    }

    /// The next message to send, or the close.
    async fn next(&self) -> Result<Out, (u16, String)> {
        loop {
            {
                let mut q = self.lock();
                if let Some(close) = q.close.take() {
                    return Err(close);
                }
                if let Some(item) = q.items.pop_front() {
                    match item {
                        Out::Frame(_) => q.frames -= 1,
                        _ => q.control -= 1,
                    }
                    return Ok(item);
                }
            }
            self.ready.notified().await;
        }
    }
}

fn close_message(code: u16, reason: &str) -> Message {
    Message::Close(Some(CloseFrame {
        code,
        reason: Utf8Bytes::from(reason),
    }))
}

/// Sends what the outbox gives; a send blocked longer than `send_timeout` closes with 1008.
async fn write_loop(
    mut sink: SplitSink<WebSocket, Message>,
    outbox: Arc<Outbox>,
    send_timeout: Duration,
) {
    let grace = Duration::from_secs(1);
    loop {
        let (message, is_frame) = match outbox.next().await {
            Ok(Out::Frame(f)) => (Message::Text(f.to_json().into()), true),
            Ok(Out::Text(s)) => (Message::Text(s.into()), false),
            Ok(Out::Ping) => (Message::Ping(axum::body::Bytes::new()), false),
            Err((code, reason)) => {
                let _ = tokio::time::timeout(grace, sink.send(close_message(code, &reason))).await;
                break;
            }
        };
        match tokio::time::timeout(send_timeout, sink.send(message)).await {
            Ok(Ok(())) => {
                if is_frame {
                    outbox.live.inner.sent.fetch_add(1, Ordering::Relaxed);
                    outbox.drained.notify_one();
                }
            }
            Ok(Err(_)) => break,
            Err(_) => {
                let reason = format!(
                    "client too slow: a send blocked for more than {} s",
                    send_timeout.as_secs_f64()
                );
                tracing::info!(%reason, "closing a live session");
                let _ = tokio::time::timeout(grace, sink.send(close_message(1008, &reason))).await;
                break;
            }
        }
    }
    let _ = tokio::time::timeout(grace, sink.close()).await;
}

// ---------------------------------------------------------------------------------------------
// Sessions

/// Simulated time advanced between two checks of the interrupt flag (s).
const SUBSTEP_SIM_SECS: f64 = 0.02;

/// What a stepping task gives back: the simulation, and whether it reached its target.
type Chunk = (LiveSimulation, bool);

/// Advances `sim` to `target` on the blocking pool, in sub-steps that check `interrupt`.
fn spawn_chunk(
    mut sim: LiveSimulation,
    target: f64,
    interrupt: Arc<AtomicBool>,
) -> JoinHandle<Chunk> {
    tokio::task::spawn_blocking(move || {
        while sim.status() == Status::Running && sim.state().t_secs < target {
            if interrupt.load(Ordering::Relaxed) {
                return (sim, false);
            }
            let before = sim.state().t_secs;
            sim.advance((before + SUBSTEP_SIM_SECS).min(target), &mut |_| ());
            if sim.state().t_secs <= before && sim.status() == Status::Running {
                break;
            }
        }
        (sim, true)
    })
}

/// Folds the run checks over the frames, and keeps the last frame's observables.
#[derive(Clone, Debug, Default)]
struct Tracker {
    first: Option<Observables>,
    last: Option<Observables>,
    checks: Option<RunChecks>,
    frames: usize,
}

impl Tracker {
    fn push(&mut self, o: &Observables) {
        let first = *self.first.get_or_insert(*o);
        let c = RunChecks::from_samples(&[first, *o]);
        self.checks = Some(match self.checks {
            None => c,
            Some(m) => RunChecks {
                energy_balance_rel_err: m.energy_balance_rel_err.max(c.energy_balance_rel_err),
                max_constraint_residual_m: m
                    .max_constraint_residual_m
                    .max(c.max_constraint_residual_m),
            },
        });
        self.last = Some(*o);
        self.frames += 1;
    }
}

/// A started scenario.
struct Run {
    /// The scenario as built, for `reset`.
    built: BuiltScenario,
    name: String,
    n_joints: [usize; 2],
    tip_radius_m: f64,
    /// `None` while a stepping task holds it.
    sim: Option<LiveSimulation>,
    speed: Speed,
    frame_sim_secs: f64,
    next_seq: u64,
    paused: bool,
    /// The `ended` message is sent (or queued).
    ended: bool,
    /// A frame computed ahead, waiting for its wall-clock time.
    held: Option<(Frame, Instant)>,
    /// The held frame is the last one.
    ending: bool,
    /// Wall-clock instant and simulated time that pace the stream.
    anchor: (Instant, f64),
    tracker: Tracker,
    interrupt: Arc<AtomicBool>,
    adjustment: InitialAdjustment,
    /// Entries of the simulation's event log already turned into `event` messages.
    events_seen: usize,
    /// `event` messages to send before the next frame (or `ended`).
    pending_events: Vec<String>,
}

impl Run {
    fn t(&self) -> f64 {
        self.sim.as_ref().map_or(f64::NAN, |s| s.state().t_secs)
    }

    fn due(&self, t: f64) -> Instant {
        match self.speed {
            Speed::Factor(f) => {
                let ahead = ((t - self.anchor.1) / f).max(0.0);
                self.anchor.0 + Duration::from_secs_f64(ahead.min(1e6))
            }
            Speed::Max => Instant::now(),
        }
    }

    /// The frame of the current state; the events new since the last frame wait in
    /// `pending_events` to go out before it.
    fn frame(&mut self) -> Option<Frame> {
        let sim = self.sim.as_ref()?;
        let obs = sim.observables();
        let log = sim.simulation().events().events();
        for e in &log[self.events_seen.min(log.len())..] {
            self.pending_events.push(to_json(&EventMessage {
                kind: "event",
                t: obs.t_secs,
                event: EventEntry::of(e),
            }));
        }
        self.events_seen = log.len();
        self.tracker.push(&obs);
        let seq = self.next_seq;
        self.next_seq += 1;
        Some(Frame {
            seq,
            dropped: 0,
            n_joints: self.n_joints,
            obs,
        })
    }

    fn ended_message(&self, status: &str) -> String {
        #[derive(Serialize)]
        struct Ended<'a> {
            #[serde(rename = "type")]
            kind: &'static str,
            status: &'a str,
            t: f64,
            summary: Summary,
        }
        let sim_status = self
            .sim
            .as_ref()
            .map_or(Status::Running, LiveSimulation::status);
        let last = self.tracker.last;
        let report = match (&self.sim, last) {
            (Some(sim), Some(o)) => sim.equilibrium_theory().map(|theory| {
                EquilibriumReport::new(theory, self.tip_radius_m, &[o], SettleBands::default())
            }),
            _ => None,
        };
        let record = RunRecord {
            name: self.name.clone(),
            status: sim_status,
            events: self
                .sim
                .as_ref()
                .map(|s| s.simulation().events().clone())
                .unwrap_or_default(),
            adjustment: self.adjustment,
            n_joints: self.n_joints,
            samples: last.into_iter().collect(),
            report,
            checks: self.tracker.checks.unwrap_or(RunChecks::from_samples(&[])),
            scenes: None,
            trajectory_hash: None,
        };
        let mut summary = Summary::of(&record);
        summary.samples = self.tracker.frames;
        to_json(&Ended {
            kind: "ended",
            status,
            t: self.t(),
            summary,
        })
    }
}

/// `{"type":"event","t","event":{"kind","finger","corner","time_secs","action"}}`: a health
/// event of the run, sent before the first frame at or after its time.
#[derive(Serialize)]
struct EventMessage {
    #[serde(rename = "type")]
    kind: &'static str,
    /// The simulated time of the frame it precedes (s).
    t: f64,
    event: EventEntry,
}

/// Why a session ends: the close frame to send, if any.
type Close = Option<(u16, String)>;

struct Session {
    live: Live,
    outbox: Arc<Outbox>,
    run: Option<Run>,
    last_activity: Instant,
    last_heard: Instant,
    /// The outbox refused a message: the client is not reading.
    overflow: bool,
}

impl Session {
    fn limits(&self) -> &LiveLimits {
        &self.live.inner.limits
    }

    fn send(&mut self, text: String) {
        if !self.outbox.push(Out::Text(text)) {
            self.overflow = true;
        }
    }

    fn send_error(&mut self, e: &ApiError) {
        self.send(error_message(e));
    }

    fn is_running(&self) -> bool {
        self.run.as_ref().is_some_and(|r| !r.paused && !r.ended)
    }

    /// Whether a stepping task should start now.
    fn wants_chunk(&self, in_flight: bool) -> bool {
        !in_flight
            && self.run.as_ref().is_some_and(|r| {
                !r.paused
                    && !r.ended
                    && r.held.is_none()
                    && r.sim
                        .as_ref()
                        .is_some_and(|s| s.status() == Status::Running)
                    && (r.speed != Speed::Max || !self.outbox.has_frame())
            })
    }

    /// Waiting for the writer to take a frame before computing the next (speed `max`).
    fn waits_for_drain(&self, in_flight: bool) -> bool {
        !in_flight
            && self.run.as_ref().is_some_and(|r| {
                r.speed == Speed::Max
                    && !r.paused
                    && !r.ended
                    && r.sim
                        .as_ref()
                        .is_some_and(|s| s.status() == Status::Running)
            })
            && self.outbox.has_frame()
    }

    fn start_chunk(&mut self, in_flight: &mut Option<JoinHandle<Chunk>>) {
        let Some(run) = self.run.as_mut() else { return };
        let Some(sim) = run.sim.take() else { return };
        let target = run.next_seq as f64 * run.frame_sim_secs;
        run.interrupt.store(false, Ordering::Relaxed);
        *in_flight = Some(spawn_chunk(sim, target, Arc::clone(&run.interrupt)));
    }

    /// Takes back the simulation from a finished stepping task; a completed chunk gives a frame
    /// (sent now when `immediate` or at speed `max`, else held for its time).
    fn on_chunk(&mut self, result: Result<Chunk, tokio::task::JoinError>, immediate: bool) {
        let Some(run) = self.run.as_mut() else { return };
        let (sim, completed) = match result {
            Ok(chunk) => chunk,
            Err(e) => {
                self.run = None;
                self.send_error(&ApiError::internal(format!("stepping failed: {e}")));
                return;
            }
        };
        run.sim = Some(sim);
        if !completed {
            return;
        }
        let Some(frame) = run.frame() else { return };
        let last = run
            .sim
            .as_ref()
            .is_some_and(|s| s.status() != Status::Running);
        if immediate || run.speed == Speed::Max {
            self.deliver(frame);
            if last {
                self.finish(None);
            }
        } else {
            let due = run.due(frame.obs.t_secs);
            run.held = Some((frame, due));
            run.ending = last;
        }
    }

    /// Sends the held frame (and `ended` after the last one).
    fn emit_held(&mut self) {
        let Some(run) = self.run.as_mut() else { return };
        let Some((frame, _)) = run.held.take() else {
            return;
        };
        let ending = run.ending;
        self.deliver(frame);
        if ending {
            self.finish(None);
        }
    }

    /// Sends the pending `event` messages, then queues `frame`.
    fn deliver(&mut self, frame: Frame) {
        self.send_pending_events();
        self.outbox.push_frame(frame);
    }

    fn send_pending_events(&mut self) {
        let Some(run) = self.run.as_mut() else { return };
        for message in std::mem::take(&mut run.pending_events) {
            self.send(message);
        }
    }

    /// Sends `ended` (status `stopped` when given, else the simulation's), after any pending
    /// `event` messages.
    fn finish(&mut self, status: Option<&str>) {
        self.send_pending_events();
        let Some(run) = self.run.as_mut() else { return };
        if run.ended {
            return;
        }
        run.ended = true;
        run.ending = false;
        let key = status.map_or_else(
            || {
                run.sim
                    .as_ref()
                    .map_or("stopped", |s| s.status().key())
                    .to_owned()
            },
            str::to_owned,
        );
        let message = run.ended_message(&key);
        self.send(message);
    }

    /// Interrupts and awaits the stepping task, so that the simulation is at hand.
    async fn quiesce(&mut self, in_flight: &mut Option<JoinHandle<Chunk>>) {
        if let Some(handle) = in_flight.take() {
            if let Some(run) = &self.run {
                run.interrupt.store(true, Ordering::Relaxed);
            }
            let result = handle.await;
            self.on_chunk(result, false);
        }
    }

    async fn on_text(&mut self, text: &str, in_flight: &mut Option<JoinHandle<Chunk>>) {
        if text.len() > self.limits().max_message_bytes {
            let e = ApiError::TooLarge {
                limit_bytes: self.limits().max_message_bytes,
            };
            self.send_error(&e);
            return;
        }
        let command = match parse_message(text, self.limits()) {
            Ok(c) => c,
            Err(e) => {
                self.send_error(&e);
                return;
            }
        };
        self.quiesce(in_flight).await;
        if let Err(e) = self.execute(command).await {
            self.send_error(&e);
        }
    }

    async fn execute(&mut self, command: Command) -> Result<(), ApiError> {
        let name = command.name();
        if let Command::Start(request) = command {
            return self.start(&request);
        }
        let no_run = || ApiError::Conflict(format!("no run to {name}: send start first"));
        let run = self.run.as_mut().ok_or_else(no_run)?;
        match command {
            Command::Start(_) => {}
            Command::Set(change) => {
                if run.ended {
                    return Err(ApiError::Conflict(
                        "the run has ended: reset or start".to_owned(),
                    ));
                }
                let sim = run.sim.as_mut().ok_or_else(no_run)?;
                let parameters = sim.apply(&change).map_err(|e| invalid(e.field, e.reason))?;
                let t = run.t();
                self.send(ack("set", t, Some(parameters)));
            }
            Command::Pause => {
                if run.held.is_some() {
                    self.emit_held();
                }
                if let Some(run) = self.run.as_mut() {
                    run.paused = true;
                    let t = run.t();
                    self.send(ack("pause", t, None));
                }
            }
            Command::Resume => {
                if run.ended {
                    return Err(ApiError::Conflict(
                        "the run has ended: reset or start".to_owned(),
                    ));
                }
                run.paused = false;
                run.anchor = (Instant::now(), run.t());
                let t = run.t();
                self.send(ack("resume", t, None));
            }
            Command::Step => {
                if !run.paused {
                    return Err(ApiError::Conflict(
                        "step works while paused: pause first".to_owned(),
                    ));
                }
                if run.ended {
                    return Err(ApiError::Conflict(
                        "the run has ended: reset or start".to_owned(),
                    ));
                }
                if run.held.is_some() {
                    self.emit_held();
                } else if let Some(sim) = run.sim.take() {
                    let target = run.next_seq as f64 * run.frame_sim_secs;
                    run.interrupt.store(false, Ordering::Relaxed);
                    let result = spawn_chunk(sim, target, Arc::clone(&run.interrupt)).await;
                    self.on_chunk(result, true);
                }
                if let Some(run) = self.run.as_ref() {
                    let t = run.t();
                    self.send(ack("step", t, None));
                }
            }
            Command::Reset => {
                let sim = LiveSimulation::start(run.built.clone()).map_err(ApiError::Invalid)?;
                run.sim = Some(sim);
                run.held = None;
                run.ended = false;
                run.ending = false;
                run.next_seq = 0;
                run.tracker = Tracker::default();
                run.anchor = (Instant::now(), 0.0);
                run.events_seen = 0;
                run.pending_events.clear();
                self.send(ack("reset", 0.0, None));
                self.emit_first_frame();
            }
            Command::Stop => {
                run.held = None;
                let t = run.t();
                self.send(ack("stop", t, None));
                self.finish(Some("stopped"));
            }
        }
        Ok(())
    }

    fn emit_first_frame(&mut self) {
        if let Some(run) = self.run.as_mut()
            && let Some(frame) = run.frame()
        {
            self.deliver(frame);
        }
    }

    fn start(&mut self, request: &StartRequest) -> Result<(), ApiError> {
        #[derive(Serialize)]
        struct Started<'a> {
            #[serde(rename = "type")]
            kind: &'static str,
            scenario: &'a str,
            law: LawParameters,
            n_joints: [usize; 2],
            duration_secs: f64,
            rate_hz: f64,
            speed: Speed,
            frame_period_secs: Option<f64>,
            frame_sim_secs: f64,
            tip_radius_m: f64,
            initial_adjustment: Adjustment,
        }
        self.run = None;
        let scenario = &request.scenario;
        let mut built = scenario
            .build()
            .map_err(|e| ApiError::Invalid(e.under("scenario")))?;
        // Frames read the current state; the simulation's own sample grid is not used.
        built.options.sample_interval_secs = built.options.duration_secs;
        let sim = LiveSimulation::start(built.clone())
            .map_err(|e| ApiError::Invalid(e.under("scenario")))?;
        let fingers = sim.simulation().model().fingers();
        let n_joints = [fingers[0].n_joints(), fingers[1].n_joints()];
        let tip_radius_m = sim.simulation().model().tip_radius_m();
        let adjustment = *sim.simulation().initial_adjustment();
        let frame_sim_secs = match request.speed {
            Speed::Factor(f) => f / request.rate_hz,
            Speed::Max => 1.0 / request.rate_hz,
        };
        let started = to_json(&Started {
            kind: "started",
            scenario: &scenario.name,
            law: sim.parameters(),
            n_joints,
            duration_secs: built.options.duration_secs,
            rate_hz: request.rate_hz,
            speed: request.speed,
            frame_period_secs: match request.speed {
                Speed::Factor(_) => Some(1.0 / request.rate_hz),
                Speed::Max => None,
            },
            frame_sim_secs,
            tip_radius_m,
            initial_adjustment: Adjustment::of(&adjustment),
        });
        self.run = Some(Run {
            built,
            name: scenario.name.clone(),
            n_joints,
            tip_radius_m,
            sim: Some(sim),
            speed: request.speed,
            frame_sim_secs,
            next_seq: 0,
            paused: false,
            ended: false,
            held: None,
            ending: false,
            anchor: (Instant::now(), 0.0),
            tracker: Tracker::default(),
            interrupt: Arc::new(AtomicBool::new(false)),
            adjustment,
            events_seen: 0,
            pending_events: Vec::new(),
        });
        self.send(started);
        self.emit_first_frame();
        Ok(())
    }
}

/// The close code of a read error: 1009 for a message over the hard limit, else 1002.
fn read_error_close(e: &axum::Error) -> (u16, String) {
    let text = e.to_string();
    if text.contains("too long") || text.contains("Space limit") {
        (1009, "message too big".to_owned())
    } else {
        (1002, format!("protocol error: {text}"))
    }
}

async fn session(socket: WebSocket, slot: Slot) {
    let live = slot.0.clone();
    let limits = live.inner.limits.clone();
    let (sink, mut stream) = socket.split();
    let outbox = Arc::new(Outbox::new(live.clone()));
    let send_timeout = (limits.ping_interval * 2).max(Duration::from_secs(1));
    let mut writer = tokio::spawn(write_loop(sink, Arc::clone(&outbox), send_timeout));
    let mut shutdown = live.inner.shutdown.clone();
    let now = Instant::now();
    let mut s = Session {
        live,
        outbox: Arc::clone(&outbox),
        run: None,
        last_activity: now,
        last_heard: now,
        overflow: false,
    };
    let mut ping = tokio::time::interval_at(now + limits.ping_interval, limits.ping_interval);
    let mut in_flight: Option<JoinHandle<Chunk>> = None;
    let close: Close = loop {
        if s.overflow {
            break Some((
                1008,
                "client not reading: too many queued messages".to_owned(),
            ));
        }
        if *shutdown.borrow() {
            break Some((1001, "server shutting down".to_owned()));
        }
        if s.is_running() {
            s.last_activity = Instant::now();
        }
        if s.wants_chunk(in_flight.is_some()) {
            s.start_chunk(&mut in_flight);
            continue;
        }
        let held_due = s.run.as_ref().and_then(|r| r.held.as_ref().map(|h| h.1));
        let drain = s.waits_for_drain(in_flight.is_some());
        let idle_at = s.last_activity + limits.idle_timeout;
        let running = s.is_running();
        tokio::select! {
            biased;
            changed = shutdown.changed() => {
                if changed.is_err() || *shutdown.borrow() {
                    break Some((1001, "server shutting down".to_owned()));
                }
            }
            _ = &mut writer => break None,
            message = stream.next() => {
                s.last_heard = Instant::now();
                s.last_activity = s.last_heard;
                match message {
                    None => break None,
                    Some(Err(e)) => break Some(read_error_close(&e)),
                    Some(Ok(Message::Text(text))) => s.on_text(text.as_str(), &mut in_flight).await,
                    Some(Ok(Message::Binary(_))) => s.send_error(&ApiError::Malformed {
                        message: "binary messages are not supported: send JSON text".to_owned(),
                    }),
                    Some(Ok(Message::Close(_))) => break Some((1000, "bye".to_owned())),
                    Some(Ok(Message::Ping(_) | Message::Pong(_))) => {}
                }
            }
            result = async {
                match in_flight.as_mut() {
                    Some(h) => h.await,
                    None => std::future::pending().await,
                }
            }, if in_flight.is_some() => {
                in_flight = None;
                s.on_chunk(result, false);
            }
            () = async {
                match held_due {
                    Some(due) => tokio::time::sleep_until(due).await,
                    None => std::future::pending().await,
                }
            }, if held_due.is_some() => s.emit_held(),
            () = outbox.drained.notified(), if drain => {}
            _ = ping.tick() => {
                if s.last_heard.elapsed() > limits.ping_interval * 3 {
                    break Some((1008, "no pong: the client does not read".to_owned()));
                }
                if !outbox.push(Out::Ping) {
                    s.overflow = true;
                }
            }
            () = tokio::time::sleep_until(idle_at), if !running => {
                break Some((1000, format!("idle for {} s", limits.idle_timeout.as_secs_f64())));
            }
        }
    };
    if let (Some(handle), Some(run)) = (in_flight.take(), s.run.as_ref()) {
        run.interrupt.store(true, Ordering::Relaxed);
        drop(handle);
    }
    if let Some((code, reason)) = close {
        outbox.close(code, reason);
        // The writer sends the close frame; a writer stuck on a slow client is bounded by its
        // own timeouts.
        if tokio::time::timeout(send_timeout + Duration::from_secs(2), &mut writer)
            .await
            .is_err()
        {
            writer.abort();
        }
    } else {
        writer.abort();
    }
    drop(slot);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Command, ApiError> {
        parse_message(text, &LiveLimits::default())
    }

    fn field_of(text: &str) -> (String, Option<String>) {
        let e = parse(text).expect_err("refused");
        (e.code().to_owned(), e.field().map(str::to_owned))
    }

    #[test]
    fn start_messages_parse_with_their_options_and_defaults() {
        let Command::Start(s) =
            parse(r#"{"type":"start","preset":"fig7_shaping_90"}"#).expect("ok")
        else {
            panic!("not a start")
        };
        assert_eq!(s.scenario.name, "fig7_shaping_90");
        assert_eq!((s.rate_hz, s.speed), (30.0, Speed::Factor(1.0)));
        let Command::Start(s) =
            parse(r#"{"type":"start","preset":"fig4_tactile","rate_hz":10,"speed":"max"}"#)
                .expect("ok")
        else {
            panic!("not a start")
        };
        assert_eq!((s.rate_hz, s.speed), (10.0, Speed::Max));
        let scenario = presets::get("fig3_shaping_140")
            .expect("preset")
            .to_json_pretty();
        let text = format!(r#"{{"type":"start","scenario":{scenario},"speed":4}}"#);
        let Command::Start(s) = parse(&text).expect("ok") else {
            panic!("not a start")
        };
        assert_eq!(s.scenario.name, "fig3_shaping_140");
        assert_eq!(s.speed, Speed::Factor(4.0));
    }

    #[test]
    fn control_and_set_messages_parse() {
        assert_eq!(parse(r#"{"type":"pause"}"#).expect("ok"), Command::Pause);
        assert_eq!(parse(r#"{"type":"resume"}"#).expect("ok"), Command::Resume);
        assert_eq!(parse(r#"{"type":"step"}"#).expect("ok"), Command::Step);
        assert_eq!(parse(r#"{"type":"reset"}"#).expect("ok"), Command::Reset);
        assert_eq!(parse(r#"{"type":"stop"}"#).expect("ok"), Command::Stop);
        let Command::Set(c) =
            parse(r#"{"type":"set","gamma_s_deg":45,"gamma_s_ramp_secs":0}"#).expect("ok")
        else {
            panic!("not a set")
        };
        assert_eq!(c.gamma_s_deg, Some(45.0));
        assert_eq!(c.gamma_s_ramp_secs, Some(0.0));
    }

    #[test]
    fn bad_messages_are_refused_with_the_field_named() {
        assert_eq!(field_of("not json"), ("malformed".into(), None));
        assert_eq!(field_of("[1, 2]"), ("malformed".into(), None));
        assert_eq!(
            field_of(r#"{"type":"jump"}"#),
            ("invalid_field".into(), Some("type".into()))
        );
        assert_eq!(
            field_of(r#"{"kind":"start"}"#),
            ("invalid_field".into(), Some("type".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"set","gamma_s_deg":NaN}"#),
            ("invalid_field".into(), Some("gamma_s_deg".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"set","gamma_s_deg":"45"}"#),
            ("invalid_field".into(), Some("gamma_s_deg".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"set","gama":1}"#),
            ("invalid_field".into(), Some("gama".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"pause","now":true}"#),
            ("invalid_field".into(), Some("now".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start","preset":"nope"}"#),
            ("invalid_field".into(), Some("preset".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start"}"#),
            ("invalid_field".into(), Some("scenario".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start","preset":"fig7_shaping_90","rate_hz":1000}"#),
            ("invalid_field".into(), Some("rate_hz".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start","preset":"fig7_shaping_90","speed":"fast"}"#),
            ("invalid_field".into(), Some("speed".into()))
        );
        assert_eq!(
            field_of(r#"{"type":"start","scenario":{"name":"x"}}"#),
            ("invalid_scenario".into(), Some("scenario.hand".into()))
        );
        let mut sc = presets::get("fig7_shaping_90").expect("preset");
        sc.object.mass_kg = -1.0;
        let text = format!(r#"{{"type":"start","scenario":{}}}"#, sc.to_json_pretty());
        // Range checks happen when the session builds the scenario.
        let Command::Start(s) = parse(&text).expect("parses") else {
            panic!("not a start")
        };
        let e = s.scenario.build().expect_err("refused");
        assert_eq!(e.under("scenario").field(), "scenario.object.mass_kg");
        sc.object.mass_kg = 0.08;
        sc.duration_secs = 1e5;
        let text = format!(r#"{{"type":"start","scenario":{}}}"#, sc.to_json_pretty());
        assert_eq!(
            field_of(&text),
            (
                "invalid_field".into(),
                Some("scenario.duration_secs".into())
            )
        );
    }

    #[test]
    fn frames_serialize_with_named_fields_and_null_for_undefined_quantities() {
        let mut sc = presets::get("fig4_tactile").expect("preset");
        sc.duration_secs = 0.01;
        let sim = LiveSimulation::start(sc.build().expect("build")).expect("start");
        let frame = Frame {
            seq: 3,
            dropped: 1,
            n_joints: [3, 3],
            obs: sim.observables(),
        };
        let v: Value = serde_json::from_str(&frame.to_json()).expect("json");
        assert_eq!(v["type"], "frame");
        assert_eq!(v["seq"], 3);
        assert_eq!(v["dropped"], 1);
        assert_eq!(v["state"]["q_rad"][0].as_array().map(Vec::len), Some(3));
        assert!(v["observables"]["f_c_n"][1].is_f64());
        assert!(v["observables"]["phi_deg"].is_null());
        assert!(v["observables"]["gamma_s_deg"].is_null());
    }

    #[test]
    fn the_outbox_coalesces_frames_behind_frames_and_bounds_control_messages() {
        let (_tx, rx) = watch::channel(false);
        let live = Live::new(LiveLimits::default(), rx);
        let outbox = Outbox::new(live.clone());
        let mut sc = presets::get("fig7_shaping_90").expect("preset");
        sc.duration_secs = 0.01;
        let sim = LiveSimulation::start(sc.build().expect("build")).expect("start");
        let frame = |seq| Frame {
            seq,
            dropped: 0,
            n_joints: [3, 3],
            obs: sim.observables(),
        };
        for k in 0..100 {
            outbox.push_frame(frame(k));
        }
        assert!(outbox.push(Out::Text("ack".into())));
        outbox.push_frame(frame(100));
        assert_eq!(outbox.lock().items.len(), 3);
        assert_eq!(live.frames_dropped(), 99);
        let q = outbox.lock();
        let Some(Out::Frame(f)) = q.items.front() else {
            panic!("a frame first")
        };
        assert_eq!((f.seq, f.dropped), (99, 99));
        drop(q);
        for _ in 1..MAX_QUEUED_CONTROL {
            assert!(outbox.push(Out::Ping));
        }
        assert!(!outbox.push(Out::Ping));
    }
}
