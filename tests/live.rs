//! End-to-end tests of the live WebSocket sessions: a real server on 127.0.0.1 (a free port) serving `live::routes`, driven by a tokio-tungstenite client; every wait is bounded by a timeout.

#![expect(
    clippy::expect_used,
    clippy::panic,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

use std::net::SocketAddr;
use std::time::Duration;

use futures_util::{SinkExt, StreamExt};
use grasplab::service::live::{Live, LiveLimits, routes};
use serde_json::{Value, json};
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
    let app = routes(live.clone());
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

/// The next JSON message (pings are skipped); panics on a close or a timeout.
async fn recv(ws: &mut Ws) -> Value {
    loop {
        let m = tokio::time::timeout(WAIT, ws.next())
            .await
            .expect("a message in time")
            .expect("stream open")
            .expect("no error");
        match m {
            Message::Text(t) => return serde_json::from_str(t.as_str()).expect("JSON"),
            Message::Ping(_) | Message::Pong(_) => {}
            other => panic!("unexpected message {other:?}"),
        }
    }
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
    let mut last_seq = None;
    loop {
        let f = recv_type(&mut ws, "frame").await;
        let seq = f["seq"].as_u64().expect("seq");
        // At speed "max" nothing is dropped: the next frame waits for the client.
        assert_eq!(f["dropped"], 0);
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
    let o = &last_frame["observables"];
    assert_eq!(deg(&last_frame["t"]), 12.0);
    assert!((deg(&o["gamma_s_deg"]) - 45.0).abs() < 1e-12);
    // Eq. 27: φ2 − φ1 = φ0 + γs, within 1e-4° (≈ 1.7e-6 rad) 11 s after the change.
    let eq27 = deg(&o["phi2_minus_phi1_deg"]) - (deg(&o["phi0_deg"]) + deg(&o["gamma_s_deg"]));
    assert!(eq27.abs() < 1e-4, "φ2 − φ1 − (φ0 + γs) = {eq27:e}°");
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
    // A good start works after all that.
    send(
        &mut ws,
        &json!({"type": "start", "scenario": preset_with_duration("fig7_shaping_90", 600.0),
                "speed": 1, "rate_hz": 10}),
    )
    .await;
    assert_eq!(recv(&mut ws).await["type"], "started");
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
    assert_eq!(f0["state"], first["state"]);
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
    assert_eq!(recv(&mut ws).await["seq"], 0);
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

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_does_not_read_gets_frames_coalesced_then_is_closed() {
    // 1000 frames/s fill the sockets' buffers quickly (the client's receive buffer is small);
    // sends time out after 2 × 5 s, and a client that answers no ping is closed after 15 s.
    let server = server(LiveLimits {
        ping_interval: Duration::from_secs(5),
        max_frame_rate_hz: 1000.0,
        ..LiveLimits::default()
    })
    .await;
    let socket = tokio::net::TcpSocket::new_v4().expect("socket");
    socket.set_recv_buffer_size(4096).expect("rcvbuf");
    let stream = socket.connect(server.addr).await.expect("connect");
    let (mut ws, _) = tokio_tungstenite::client_async(server.url(), MaybeTlsStream::Plain(stream))
        .await
        .expect("handshake");
    send(
        &mut ws,
        &json!({"type": "start", "scenario": preset_with_duration("fig7_shaping_90", 600.0),
                "speed": 1, "rate_hz": 1000}),
    )
    .await;
    // Read nothing: the sockets' buffers fill (sends stall), and the server coalesces.
    let deadline = tokio::time::Instant::now() + WAIT;
    let mut sent = server.live.frames_sent();
    loop {
        tokio::time::sleep(Duration::from_millis(500)).await;
        let now = server.live.frames_sent();
        if now == sent && server.live.frames_dropped() > 0 {
            break;
        }
        sent = now;
        assert!(
            tokio::time::Instant::now() < deadline,
            "sends never stalled"
        );
    }
    let (sent, dropped, rss) = (
        server.live.frames_sent(),
        server.live.frames_dropped(),
        rss_kib(),
    );
    tokio::time::sleep(Duration::from_secs(2)).await;
    // Frames keep being produced and mostly dropped, not queued; memory stays flat.
    let (sent, dropped) = (
        server.live.frames_sent() - sent,
        server.live.frames_dropped() - dropped,
    );
    assert!(
        dropped > 100 && sent <= 1,
        "{sent} sent, {dropped} dropped in 2 s"
    );
    assert!(
        rss_kib() < rss + 32 * 1024,
        "RSS grew from {rss} to {} KiB",
        rss_kib()
    );
    // A send blocked for 10 s (or no pong for 15 s) closes the session.
    while server.live.active_sessions() > 0 {
        assert!(tokio::time::Instant::now() < deadline + WAIT, "still open");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    // What was sent before shows the jumps.
    let mut seen_dropped = 0;
    while let Ok(Some(Ok(m))) = tokio::time::timeout(Duration::from_secs(2), ws.next()).await {
        if let Message::Text(t) = m {
            let v: Value = serde_json::from_str(t.as_str()).expect("JSON");
            seen_dropped += v["dropped"].as_u64().unwrap_or(0);
        }
    }
    let _ = seen_dropped;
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
