//! End-to-end tests of the live WebSocket sessions: a real server on 127.0.0.1 (a free port) serving `live::routes`, driven by a tokio-tungstenite client; every wait is bounded by a timeout. Frames carry every sample since the previous frame, as JSON rows or binary `f64` rows; a client that keeps up gets the batch run's samples bit for bit, a slow one a bounded buffer and the count of what it missed.

#![expect(
    clippy::expect_used,
    clippy::panic,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

use std::net::SocketAddr;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use grasplab::service::live::{FRAME_MAGIC, FrameHeader, Live, LiveLimits, routes};
use grasplab::service::shed::{RunAccess, ShedLimits, Shedding};
use serde_json::{Value, json};
use sim_core::live::LiveSimulation;
use sim_core::observe::Observables;
use sim_core::scenario::presets;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

type Ws = WebSocketStream<MaybeTlsStream<TcpStream>>;

/// Longest wait for any one message.
const WAIT: Duration = Duration::from_secs(20);

struct Server {
    addr: SocketAddr,
    live: Live,
    shutdown: watch::Sender<bool>,
}

async fn server(limits: LiveLimits) -> Server {
    let (shutdown, rx) = watch::channel(false);
    let live = Live::new(limits, rx);
    let listener = TcpListener::bind("127.0.0.1:0").await.expect("bind");
    let addr = listener.local_addr().expect("addr");
    let app = routes(
        live.clone(),
        &Shedding::new(ShedLimits::default()),
        &RunAccess::open(),
    );
    tokio::spawn(async move {
        let _ = axum::serve(listener, app).await;
    });
    Server {
        addr,
        live,
        shutdown,
    }
}

impl Server {
    fn url(&self) -> String {
        format!("ws://{}/live", self.addr)
    }

    async fn connect(&self) -> Ws {
        let (ws, _) = tokio_tungstenite::connect_async(self.url())
            .await
            .expect("connect");
        ws
    }
}

async fn send(ws: &mut Ws, v: &Value) {
    ws.send(Message::text(v.to_string())).await.expect("send");
}

async fn send_text(ws: &mut Ws, text: &str) {
    ws.send(Message::text(text.to_owned())).await.expect("send");
}

/// The next JSON message (pings are skipped; a binary frame comes as its decoded JSON form,
/// see [`binary_frame`]); panics on a close or a timeout.
async fn recv(ws: &mut Ws) -> Value {
    loop {
        let m = tokio::time::timeout(WAIT, ws.next())
            .await
            .expect("a message in time")
            .expect("stream open")
            .expect("no error");
        match m {
            Message::Text(t) => return serde_json::from_str(t.as_str()).expect("JSON"),
            Message::Binary(b) => return binary_frame(&b),
            Message::Ping(_) | Message::Pong(_) => {}
            other => panic!("unexpected message {other:?}"),
        }
    }
}

/// A binary frame read as `docs/live-protocol.md` lays it out, written as the JSON frame would
/// be (`type` "frame", `seq`, `t`, `first`, `count`, `missed`, `rows`), plus `"binary": true`.
fn binary_frame(b: &[u8]) -> Value {
    assert_eq!(b[..4], FRAME_MAGIC, "magic and version");
    let h = FrameHeader::read(b).expect("a binary frame of the length its header says");
    let values: Vec<f64> = FrameHeader::values(b).collect();
    let rows: Vec<&[f64]> = values.chunks(h.columns.max(1)).collect();
    assert_eq!(rows.len(), h.count);
    json!({"type": "frame", "binary": true, "seq": h.seq, "first": h.first, "count": h.count,
           "missed": h.missed, "t": h.t, "rows": rows})
}

/// The rows of a frame as numbers (JSON `null`, a quantity the law does not define, is NaN).
fn rows_of(frame: &Value) -> Vec<Vec<f64>> {
    frame["rows"]
        .as_array()
        .expect("rows")
        .iter()
        .map(|r| {
            r.as_array()
                .expect("a row")
                .iter()
                .map(|v| v.as_f64().unwrap_or(f64::NAN))
                .collect()
        })
        .collect()
}

/// The observables of a frame's last row (all columns subscribed).
fn last_observables(frame: &Value, n_joints: [usize; 2]) -> Observables {
    let rows = rows_of(frame);
    sim_core::columns::ColumnTable::new(n_joints)
        .sample_of(rows.last().expect("a row"))
        .expect("a full row")
}

/// The next message of `kind`, skipping frames (and only frames).
async fn recv_type(ws: &mut Ws, kind: &str) -> Value {
    loop {
        let v = recv(ws).await;
        if v["type"] == kind {
            return v;
        }
        assert_eq!(v["type"], "frame", "expected {kind}, got {v}");
    }
}

/// The close code the server sends, skipping everything before it.
async fn close_code(ws: &mut Ws) -> Option<u16> {
    loop {
        let m = tokio::time::timeout(WAIT, ws.next())
            .await
            .expect("a close in time");
        match m {
            Some(Ok(Message::Close(frame))) => return frame.map(|f| u16::from(f.code)),
            Some(Ok(_)) => {}
            Some(Err(_)) | None => return None,
        }
    }
}

fn preset_with_duration(name: &str, duration_secs: f64) -> Value {
    let mut sc = presets::get(name).expect("preset");
    sc.duration_secs = duration_secs;
    serde_json::from_str(&sc.to_json_pretty()).expect("scenario JSON")
}

fn deg(v: &Value) -> f64 {
    v.as_f64().expect("a number")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_gamma_change_mid_run_settles_on_eq_27_with_the_new_gamma() {
    let server = server(LiveLimits::default()).await;
    let mut ws = server.connect().await;
    // fig7_shaping_90, run long enough to settle after the change at t ≈ 1 s.
    send(
        &mut ws,
        &json!({"type": "start", "scenario": preset_with_duration("fig7_shaping_90", 12.0),
                "speed": "max", "rate_hz": 50}),
    )
    .await;
    let started = recv(&mut ws).await;
    assert_eq!(started["type"], "started", "{started}");
    assert_eq!(started["scenario"], "fig7_shaping_90");
    assert_eq!(started["n_joints"], json!([3, 3]));
    assert_eq!(started["law"]["gamma_s_deg"], 90.0);
    assert_eq!(started["subscription"]["format"], "json");
    assert_eq!(started["subscription"]["columns"], started["columns"]);
    let mut last_seq = None;
    let mut next_sample = 0;
    loop {
        let f = recv_type(&mut ws, "frame").await;
        let seq = f["seq"].as_u64().expect("seq");
        // At speed "max" nothing is merged or missed: the next frame waits for the client.
        assert_eq!(f["missed"], 0);
        assert_eq!(f["first"], next_sample, "every sample, once");
        next_sample += f["count"].as_u64().expect("count");
        if let Some(prev) = last_seq {
            assert_eq!(seq, prev + 1);
        }
        last_seq = Some(seq);
        if deg(&f["t"]) >= 1.0 {
            break;
        }
    }
    send(&mut ws, &json!({"type": "set", "gamma_s_deg": 45})).await;
    let ack = recv_type(&mut ws, "ack").await;
    assert_eq!(ack["of"], "set");
    assert_eq!(ack["parameters"]["gamma_s_target_deg"], 45.0);
    let t_change = deg(&ack["t"]);
    // At speed "max" the server runs ahead of what the client has read by what the socket
    // buffers hold.
    assert!((1.0..4.0).contains(&t_change), "{ack}");
    let mut last_frame = Value::Null;
    let ended = loop {
        let v = recv(&mut ws).await;
        match v["type"].as_str() {
            Some("frame") => last_frame = v,
            Some("ended") => break v,
            _ => panic!("unexpected {v}"),
        }
    };
    assert_eq!(ended["status"], "finished", "{ended}");
    let o = last_observables(&last_frame, [3, 3]);
    assert_eq!(o.t_secs, 12.0);
    assert!((o.gamma_s_rad - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    // Eq. 27: φ2 − φ1 = φ0 + γs, within 1.7e-6 rad (1e-4°) 11 s after the change.
    let eq27 = o.finger_angle_diff_rad - (o.phi0_rad + o.gamma_s_rad);
    assert!(eq27.abs() < 1.7e-6, "φ2 − φ1 − (φ0 + γs) = {eq27:e} rad");
    let summary = &ended["summary"];
    assert_eq!(summary["final"]["gamma_s_deg"], 45.0);
    let check = summary["equilibrium"]
        .as_array()
        .expect("equilibrium")
        .iter()
        .find(|c| c["statement"] == "φ2 − φ1 = φ0 + γs")
        .expect("the eq. 27 statement");
    assert_eq!(check["holds"], true, "{check}");
    ws.close(None).await.expect("close");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_messages_get_errors_naming_the_field_and_the_session_keeps_working() {
    let server = server(LiveLimits {
        max_message_bytes: 8192,
        ..LiveLimits::default()
    })
    .await;
    let mut ws = server.connect().await;
    let error = async |ws: &mut Ws| {
        let v = recv(ws).await;
        assert_eq!(v["type"], "error", "{v}");
        v["error"].clone()
    };
    send_text(&mut ws, "this is not JSON").await;
    assert_eq!(error(&mut ws).await["code"], "malformed");
    send(&mut ws, &json!({"type": "jump"})).await;
    let e = error(&mut ws).await;
    assert_eq!(
        (e["code"].clone(), e["field"].clone()),
        (json!("invalid_field"), json!("type"))
    );
    let mut bad = preset_with_duration("fig7_shaping_90", 1.0);
    bad["object"]["mass_kg"] = json!(-1);
    send(&mut ws, &json!({"type": "start", "scenario": bad})).await;
    let e = error(&mut ws).await;
    assert_eq!(e["code"], "invalid_scenario");
    assert_eq!(e["field"], "scenario.object.mass_kg", "{e}");
    send(&mut ws, &json!({"type": "pause"})).await;
    assert_eq!(error(&mut ws).await["code"], "conflict");
    send(&mut ws, &json!({"type": "subscribe", "format": "binary"})).await;
    assert_eq!(
        error(&mut ws).await["code"],
        "conflict",
        "subscribe needs a run"
    );
    let table = sim_core::columns::column_names([3, 3]);
    send(
        &mut ws,
        &json!({"type": "start", "preset": "fig7_shaping_90",
                "columns": [table[0], "q9_9_nowhere", table[1]]}),
    )
    .await;
    let e = error(&mut ws).await;
    assert_eq!(e["field"], "columns[1]", "{e}");
    assert!(
        e["message"]
            .as_str()
            .expect("message")
            .contains("`q9_9_nowhere`"),
        "the error names the key: {e}"
    );
    // A good start works after all that.
    send(
        &mut ws,
        &json!({"type": "start", "scenario": preset_with_duration("fig7_shaping_90", 600.0),
                "speed": 1, "rate_hz": 10}),
    )
    .await;
    assert_eq!(recv(&mut ws).await["type"], "started");
    send(
        &mut ws,
        &json!({"type": "subscribe", "columns": [table[0], table[0]]}),
    )
    .await;
    let e = recv_type(&mut ws, "error").await["error"].clone();
    assert_eq!(e["field"], "columns[1]", "a key twice: {e}");
    // NaN is not JSON, but the error still names the field.
    send_text(&mut ws, r#"{"type":"set","gamma_s_deg":NaN}"#).await;
    let e = recv_type(&mut ws, "error").await["error"].clone();
    assert_eq!(e["field"], "gamma_s_deg", "{e}");
    send(&mut ws, &json!({"type": "set", "gamma_s_deg": 1e9})).await;
    let e = recv_type(&mut ws, "error").await["error"].clone();
    assert_eq!(e["field"], "gamma_s_deg", "{e}");
    send(&mut ws, &json!({"type": "set", "sensor_error_deg": [1, 1]})).await;
    let e = recv_type(&mut ws, "error").await["error"].clone();
    assert_eq!(e["field"], "sensor_error_deg");
    assert!(
        e["message"]
            .as_str()
            .expect("message")
            .contains("shaping law has no"),
        "{e}"
    );
    // Over the limit: an error; far over it: close 1009.
    send_text(&mut ws, &" ".repeat(10_000)).await;
    assert_eq!(
        recv_type(&mut ws, "error").await["error"]["code"],
        "too_large"
    );
    send(&mut ws, &json!({"type": "set", "f_d_n": 3})).await;
    let ack = recv_type(&mut ws, "ack").await;
    assert_eq!(ack["parameters"]["f_d_n"], 3.0);
    // The stream went on throughout.
    let f = recv_type(&mut ws, "frame").await;
    assert!(f["seq"].as_u64().expect("seq") > 0);
    let _ = ws.send(Message::text(" ".repeat(100_000))).await;
    assert_eq!(close_code(&mut ws).await, Some(1009));
}

/// Every message of a run from `start` to `ended`.
async fn messages_until_ended(ws: &mut Ws) -> Vec<Value> {
    let mut out = Vec::new();
    loop {
        let v = recv(ws).await;
        let ended = v["type"] == "ended";
        out.push(v);
        if ended {
            return out;
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn health_events_are_sent_in_time_before_the_frames_that_pass_them() {
    let server = server(LiveLimits::default()).await;
    let mut ws = server.connect().await;
    // Finger 1's middle joint passes q2 = 0 at t ≈ 0.1212 s: a recorded event; the run goes on.
    let scenario: Value = serde_json::from_str(include_str!(
        "../sim-core/tests/data/ellipse_finger1_through_q2_zero.json"
    ))
    .expect("fixture");
    send(
        &mut ws,
        &json!({"type": "start", "scenario": scenario, "speed": "max", "rate_hz": 30}),
    )
    .await;
    let messages = messages_until_ended(&mut ws).await;
    let events: Vec<(usize, &Value)> = messages
        .iter()
        .enumerate()
        .filter(|(_, m)| m["type"] == "event")
        .collect();
    assert_eq!(events.len(), 1, "{events:?}");
    let (at, message) = events[0];
    let event = &message["event"];
    assert_eq!(event["kind"], "finger_singular");
    assert_eq!(event["finger"], 1);
    assert_eq!(event["action"], "record");
    let t_event = deg(&event["time_secs"]);
    assert!((t_event - 0.121_167_61).abs() < 1e-6, "{t_event}");
    // Sent just before the first frame at or after the event, which carries `t`.
    let next = &messages[at + 1];
    assert_eq!(next["type"], "frame", "{next}");
    assert_eq!(next["t"], message["t"]);
    assert!(deg(&next["t"]) >= t_event);
    let before = messages[..at]
        .iter()
        .rev()
        .find(|m| m["type"] == "frame")
        .expect("a frame before");
    assert!(deg(&before["t"]) < t_event, "{before}");
    let ended = messages.last().expect("ended");
    assert_eq!(ended["status"], "finished");
    assert_eq!(ended["summary"]["events"].as_array().map(Vec::len), Some(1));
    assert_eq!(ended["summary"]["events"][0], *event);

    // A stop is an event too, followed by `ended` with its kind.
    send(
        &mut ws,
        &json!({"type": "start", "preset": "fig14_tactile_error_5deg", "speed": "max"}),
    )
    .await;
    let messages = messages_until_ended(&mut ws).await;
    let stops: Vec<&Value> = messages.iter().filter(|m| m["type"] == "event").collect();
    assert_eq!(stops.len(), 1, "{stops:?}");
    assert_eq!(stops[0]["event"]["kind"], "contact_off_fingertip");
    assert_eq!(stops[0]["event"]["action"], "stop");
    let ended = messages.last().expect("ended");
    assert_eq!(ended["status"], "contact_off_fingertip");
    assert_eq!(
        ended["summary"]["stop"]["time_secs"],
        stops[0]["event"]["time_secs"]
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn pause_resume_step_reset_and_stop_do_what_they_say() {
    let server = server(LiveLimits::default()).await;
    let mut ws = server.connect().await;
    send(
        &mut ws,
        &json!({"type": "start", "preset": "fig7_shaping_90", "speed": 1, "rate_hz": 20}),
    )
    .await;
    let started = recv(&mut ws).await;
    assert_eq!(started["frame_period_secs"], 0.05);
    assert_eq!(started["frame_sim_secs"], 0.05);
    let first = recv_type(&mut ws, "frame").await;
    assert_eq!(
        (first["seq"].clone(), first["t"].clone()),
        (json!(0), json!(0.0))
    );
    recv_type(&mut ws, "frame").await;
    send(&mut ws, &json!({"type": "pause"})).await;
    let ack = recv_type(&mut ws, "ack").await;
    assert_eq!(ack["of"], "pause");
    let t_paused = deg(&ack["t"]);
    // Nothing comes while paused.
    let quiet = tokio::time::timeout(Duration::from_millis(400), ws.next()).await;
    assert!(quiet.is_err(), "a message while paused: {quiet:?}");
    send(&mut ws, &json!({"type": "step"})).await;
    let f = recv(&mut ws).await;
    assert_eq!(f["type"], "frame", "{f}");
    assert!(deg(&f["t"]) > t_paused);
    let ack = recv(&mut ws).await;
    assert_eq!(ack["of"], "step");
    assert_eq!(ack["t"], f["t"]);
    send(&mut ws, &json!({"type": "resume"})).await;
    assert_eq!(recv_type(&mut ws, "ack").await["of"], "resume");
    let f2 = recv_type(&mut ws, "frame").await;
    assert!(deg(&f2["t"]) > deg(&f["t"]));
    send(&mut ws, &json!({"type": "reset"})).await;
    assert_eq!(recv_type(&mut ws, "ack").await["of"], "reset");
    let f0 = recv(&mut ws).await;
    assert_eq!((f0["seq"].clone(), f0["t"].clone()), (json!(0), json!(0.0)));
    assert_eq!(f0["rows"][0], first["rows"][0], "sample 0 again");
    recv_type(&mut ws, "frame").await;
    send(&mut ws, &json!({"type": "stop"})).await;
    assert_eq!(recv_type(&mut ws, "ack").await["of"], "stop");
    let ended = recv(&mut ws).await;
    assert_eq!(ended["type"], "ended");
    assert_eq!(ended["status"], "stopped");
    assert_eq!(ended["summary"]["scenario"], "fig7_shaping_90");
    send(&mut ws, &json!({"type": "resume"})).await;
    assert_eq!(recv(&mut ws).await["error"]["code"], "conflict");
    // Reset after a stop starts the same scenario again.
    send(&mut ws, &json!({"type": "reset"})).await;
    assert_eq!(recv(&mut ws).await["of"], "reset");
    let again = recv(&mut ws).await;
    assert_eq!(
        (again["seq"].clone(), again["first"].clone()),
        (json!(0), json!(0))
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_pool_refuses_the_upgrade_with_503_and_retry_after() {
    let server = server(LiveLimits {
        max_sessions: 2,
        ..LiveLimits::default()
    })
    .await;
    let a = server.connect().await;
    let _b = server.connect().await;
    match tokio_tungstenite::connect_async(server.url()).await {
        Err(tokio_tungstenite::tungstenite::Error::Http(response)) => {
            assert_eq!(response.status(), 503);
            assert!(response.headers().contains_key("retry-after"));
            let body: Value =
                serde_json::from_slice(response.body().as_deref().unwrap_or_default())
                    .expect("JSON body");
            assert_eq!(body["error"]["code"], "busy");
        }
        other => panic!("expected a 503, got {other:?}"),
    }
    assert_eq!(server.live.active_sessions(), 2);
    drop(a);
    let deadline = tokio::time::Instant::now() + WAIT;
    while server.live.active_sessions() > 1 {
        assert!(
            tokio::time::Instant::now() < deadline,
            "the slot is not freed"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let _c = server.connect().await;
}

fn rss_kib() -> u64 {
    grasplab::service::metrics::process_memory_kib("VmRSS").unwrap_or(0)
}

/// A server with `limits` (and frames up to 1000 Hz), and a client on a socket with a small
/// receive buffer (so that the server's sends stall soon when it does not read) that sent
/// `start`.
async fn small_buffer_session(limits: LiveLimits, start: &Value) -> (Server, Ws) {
    let server = server(LiveLimits {
        max_frame_rate_hz: 1000.0,
        ..limits
    })
    .await;
    let socket = tokio::net::TcpSocket::new_v4().expect("socket");
    socket.set_recv_buffer_size(4096).expect("rcvbuf");
    let stream = socket.connect(server.addr).await.expect("connect");
    let (mut ws, _) = tokio_tungstenite::client_async(server.url(), MaybeTlsStream::Plain(stream))
        .await
        .expect("handshake");
    send(&mut ws, start).await;
    (server, ws)
}

/// Waits until the server's sends to a client that does not read have stalled: no frame sent
/// for half a second while frames are merged.
async fn until_sends_stall(server: &Server) {
    let deadline = tokio::time::Instant::now() + WAIT;
    let mut sent = server.live.frames_sent();
    loop {
        tokio::time::sleep(Duration::from_millis(500)).await;
        let now = server.live.frames_sent();
        if now == sent && server.live.frames_merged() > 0 {
            return;
        }
        sent = now;
        assert!(
            tokio::time::Instant::now() < deadline,
            "sends never stalled"
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_slow_client_gets_a_bounded_buffer_and_the_count_of_the_samples_it_missed() {
    const BOUND: usize = 500;
    // 1000 samples/s of 55 columns, 100 binary frames/s, for 8 s.
    let (server, mut ws) = small_buffer_session(
        LiveLimits {
            max_buffered_samples: BOUND,
            ..LiveLimits::default()
        },
        &json!({"type": "start", "scenario": preset_with_duration("fig7_shaping_90", 8.0),
                "speed": 1, "rate_hz": 100, "format": "binary"}),
    )
    .await;
    // Read nothing: the sockets' buffers fill, sends stall, and the waiting frame takes in the
    // new rows, at most BOUND of them; older ones are missed.
    until_sends_stall(&server).await;
    let (merged, missed, rss) = (
        server.live.frames_merged(),
        server.live.samples_missed(),
        rss_kib(),
    );
    tokio::time::sleep(Duration::from_secs(2)).await;
    let (merged, missed) = (
        server.live.frames_merged() - merged,
        server.live.samples_missed() - missed,
    );
    assert!(
        merged > 50,
        "{merged} frames merged in 2 s (100 made per second)"
    );
    assert!(
        missed > 500,
        "{missed} samples missed in 2 s (1000 made per second)"
    );
    assert!(
        rss_kib() < rss + 32 * 1024,
        "RSS grew from {rss} to {} KiB",
        rss_kib()
    );
    // Read again, to the end: every sample is either delivered once or counted as missed.
    let mut next = 0;
    let (mut delivered, mut told) = (0, 0);
    let ended = loop {
        let v = recv(&mut ws).await;
        match v["type"].as_str() {
            Some("frame") => {
                let (first, count, missed) = (
                    v["first"].as_u64().expect("first"),
                    v["count"].as_u64().expect("count"),
                    v["missed"].as_u64().expect("missed"),
                );
                assert_eq!(
                    first,
                    next + missed,
                    "the rows follow on after the missed ones"
                );
                assert!(count <= BOUND as u64, "{count} rows in one frame");
                next = first + count;
                delivered += count;
                told += missed;
            }
            Some("ended") => break v,
            _ => {}
        }
    };
    let samples = ended["summary"]["samples"].as_u64().expect("samples");
    assert_eq!(samples, 8001);
    assert_eq!(
        delivered + told,
        samples,
        "{delivered} delivered, {told} missed"
    );
    assert!(told > 1000, "{told} missed");
    assert_eq!(ended["missed"], told, "ended counts what the frames told");
    assert_eq!(server.live.samples_missed(), told);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_frame_of_more_samples_than_the_buffer_holds_has_the_newest_and_says_how_many_were_missed()
 {
    let server = server(LiveLimits {
        max_buffered_samples: 100,
        ..LiveLimits::default()
    })
    .await;
    let mut ws = server.connect().await;
    // At 1000× and 30 Hz a frame spans 33 s: the whole 1 s run (1001 samples) in one chunk.
    send(
        &mut ws,
        &json!({"type": "start", "scenario": preset_with_duration("fig7_shaping_90", 1.0),
                "speed": 1000, "format": "binary"}),
    )
    .await;
    recv_type(&mut ws, "started").await;
    let (frames, ended) = frames_until_ended(&mut ws).await;
    let shape: Vec<(u64, u64, u64)> = frames
        .iter()
        .map(|f| {
            let n = |k: &str| f[k].as_u64().expect("a count");
            (n("first"), n("count"), n("missed"))
        })
        .collect();
    assert_eq!(
        shape,
        [(0, 1, 0), (901, 100, 900)],
        "sample 0, then the newest 100"
    );
    assert_eq!(ended["missed"], 900);
    assert_eq!(
        ended["summary"]["samples"], 1001,
        "the hash and checks saw them all"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_does_not_read_is_closed() {
    // Sends time out after 2 × 1 s; a client that answers no ping is closed after 3 s.
    let (server, _ws) = small_buffer_session(
        LiveLimits {
            ping_interval: Duration::from_secs(1),
            ..LiveLimits::default()
        },
        &json!({"type": "start", "scenario": preset_with_duration("fig7_shaping_90", 600.0),
                "speed": 1, "rate_hz": 1000}),
    )
    .await;
    until_sends_stall(&server).await;
    let deadline = tokio::time::Instant::now() + WAIT;
    while server.live.active_sessions() > 0 {
        assert!(tokio::time::Instant::now() < deadline, "still open");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Every frame of a run to its end (binary or JSON), and the `ended` message.
async fn frames_until_ended(ws: &mut Ws) -> (Vec<Value>, Value) {
    let mut frames = Vec::new();
    loop {
        let v = recv(ws).await;
        match v["type"].as_str() {
            Some("frame") => frames.push(v),
            Some("ended") => return (frames, v),
            _ => {}
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn frames_keep_their_pace_while_the_integrator_takes_steps_longer_than_a_frame() {
    // Fig. 3 runs dopri5_rodas4: once its grasp settles, RODAS4 steps 0.1 s, five frames' worth
    // at 50 frames per simulated second. Each frame still takes only the samples up to its time.
    let server = server(LiveLimits::default()).await;
    let sc = presets::get("fig3_shaping_140").expect("preset");
    let mut local = LiveSimulation::start(sc.build().expect("build")).expect("start");
    local.advance(f64::INFINITY);
    let mut ws = server.connect().await;
    send(
        &mut ws,
        &json!({"type": "start", "preset": "fig3_shaping_140", "speed": "max", "rate_hz": 50,
                "format": "json"}),
    )
    .await;
    let started = recv(&mut ws).await;
    assert_eq!(started["type"], "started");
    let (frames, ended) = frames_until_ended(&mut ws).await;
    let mut next = 0;
    for (i, f) in frames.iter().enumerate() {
        let count = f["count"].as_u64().expect("count");
        assert_eq!(f["first"].as_u64(), Some(next), "frame {i}: contiguous");
        next += count;
        // Frame k is at k/50 s and holds the samples after frame k − 1's, up to its time: 20
        // at 1 ms each (frame 0 the initial sample), also after the run's last step has ended.
        let t = f["t"].as_f64().expect("t");
        let k = f["seq"].as_f64().expect("seq");
        assert!((t - k / 50.0).abs() < 1e-12, "frame {i} at {t} s");
        assert!(count <= 21, "frame {i} at {t} s carries {count} samples");
    }
    assert_eq!(next, 5001, "every sample once");
    assert_eq!(
        ended["summary"]["trajectory_hash"],
        format!("{:016x}", local.trajectory_hash()),
        "the batch run's bits"
    );
    // At 0, 0.02, …, 5 s.
    assert_eq!(frames.len(), 251);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_keeps_up_gets_the_batch_runs_samples_bit_for_bit() {
    let server = server(LiveLimits::default()).await;
    let scenario = preset_with_duration("fig7_shaping_90", 1.0);
    // What the playground's own run (the wasm Sim, over this LiveSimulation) and the batch
    // run make of the same scenario.
    let mut sc = presets::get("fig7_shaping_90").expect("preset");
    sc.duration_secs = 1.0;
    let mut local = LiveSimulation::start(sc.build().expect("build")).expect("start");
    local.advance(f64::INFINITY);
    let mut expected = Vec::new();
    local.history().copy_since(0, None, &mut expected);
    let batch = grasplab::outputs::record::record(
        "fig7_shaping_90",
        sc.build().expect("build").start().expect("start"),
        &mut |_| (),
    );
    assert_eq!(batch.trajectory_hash, Some(local.trajectory_hash()));
    // Binary at speed 4 (paced) and JSON at speed "max", each of every column.
    let mut binary = server.connect().await;
    let mut text = server.connect().await;
    send(
        &mut binary,
        &json!({"type": "start", "scenario": scenario, "speed": 4, "format": "binary"}),
    )
    .await;
    send(
        &mut text,
        &json!({"type": "start", "scenario": scenario, "speed": "max", "format": "json"}),
    )
    .await;
    for (ws, format) in [(&mut binary, "binary"), (&mut text, "json")] {
        let started = recv(ws).await;
        assert_eq!(started["subscription"]["format"], format);
        let width = started["columns"].as_array().expect("columns").len();
        let (frames, ended) = frames_until_ended(ws).await;
        let mut bits = Vec::new();
        let mut next = 0;
        for f in &frames {
            assert_eq!(
                (f["first"].as_u64(), f["missed"].as_u64()),
                (Some(next), Some(0))
            );
            next += f["count"].as_u64().expect("count");
            for row in rows_of(f) {
                assert_eq!(row.len(), width);
                bits.extend(row.iter().map(|v| v.to_bits()));
            }
            if format == "binary" {
                assert_eq!(f["binary"], true);
            }
        }
        let want: Vec<u64> = expected.iter().map(|v| v.to_bits()).collect();
        // JSON writes NaN as null: compare NaN as NaN, every other value by its bits.
        let nan = f64::NAN.to_bits();
        let same = |a: &u64, b: &u64| a == b || (f64::from_bits(*a).is_nan() && *b == nan);
        assert_eq!(bits.len(), want.len(), "{format}: as many values");
        assert!(
            want.iter().zip(&bits).all(|(a, b)| same(a, b)),
            "{format}: every sample of the local run, bit for bit"
        );
        let summary = &ended["summary"];
        assert_eq!(summary["samples"], 1001);
        assert_eq!(
            summary["trajectory_hash"],
            format!("{:016x}", local.trajectory_hash()),
            "{format}: the batch run's hash"
        );
        assert_eq!(
            summary["checks"]["energy_balance_rel_err"],
            batch.checks.energy_balance_rel_err
        );
        assert_eq!(
            summary["checks"]["max_constraint_residual_m"],
            batch.checks.max_position_residual_m
        );
        println!(
            "{format}: {} frames, {} samples, hash {}",
            frames.len(),
            next,
            summary["trajectory_hash"]
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_start_waits_while_too_many_runs_are_in_their_start() {
    let server = server(LiveLimits {
        max_starting_sessions: 1,
        ..LiveLimits::default()
    })
    .await;
    let start = json!({"type": "start", "preset": "fig7_shaping_90", "speed": 1});
    let (mut a, mut b, mut c) = (
        server.connect().await,
        server.connect().await,
        server.connect().await,
    );
    send(&mut a, &start).await;
    assert_eq!(recv(&mut a).await["type"], "started");
    let a_started = tokio::time::Instant::now();
    // B waits until A's run is past its first 0.3 simulated seconds (0.3 s at speed 1).
    send(&mut b, &start).await;
    assert_eq!(recv(&mut b).await["type"], "started");
    let waited = a_started.elapsed();
    assert!(
        waited >= Duration::from_millis(250),
        "B started {waited:?} after A"
    );
    // A paused run gives its place back at once: C starts while B is still in its start.
    send(&mut b, &json!({"type": "pause"})).await;
    assert_eq!(recv_type(&mut b, "ack").await["of"], "pause");
    let asked = tokio::time::Instant::now();
    send(&mut c, &start).await;
    assert_eq!(recv(&mut c).await["type"], "started");
    assert!(
        asked.elapsed() < Duration::from_millis(250),
        "C waited {:?}",
        asked.elapsed()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_closes_every_session_with_1001_and_idle_sessions_close_with_1000() {
    let server = server(LiveLimits {
        idle_timeout: Duration::from_secs(1),
        ..LiveLimits::default()
    })
    .await;
    let mut idle = server.connect().await;
    assert_eq!(close_code(&mut idle).await, Some(1000));
    let mut running = server.connect().await;
    send(
        &mut running,
        &json!({"type": "start", "preset": "fig7_shaping_90"}),
    )
    .await;
    assert_eq!(recv(&mut running).await["type"], "started");
    let mut quiet = server.connect().await;
    server.shutdown.send(true).expect("shutdown");
    assert_eq!(close_code(&mut running).await, Some(1001));
    assert_eq!(close_code(&mut quiet).await, Some(1001));
    // New sessions are refused.
    assert!(
        tokio_tungstenite::connect_async(server.url())
            .await
            .is_err()
    );
}
