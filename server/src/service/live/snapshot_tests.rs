//! JSON snapshots (insta) of every client message kind (parsed and written back, or its error)
//! and every server message kind, JSON and binary frames included (a binary frame decoded
//! field by field, its header also as hex), from a session driven message by message (no wall
//! clock: the run is paused and stepped). Column keys are redacted (they are sim-core's table,
//! pinned there) and checked against `column_names` here instead.

#![expect(
    clippy::panic,
    reason = "tests: a failed expectation is a failed test, with its message"
)]

use std::sync::Arc;

use serde_json::{Value, json};
use sim_core::columns::column_names;
use sim_core::json::parse_with_path;
use sim_core::scenario::presets;
use tokio::sync::watch;
use tokio::time::Instant;

use super::Live;
use super::error::LiveError;
use super::limits::LiveLimits;
use super::messages::{FRAME_HEADER_BYTES, FrameHeader};
use super::outbox::{Out, Outbox};
use super::protocol::Format;
use super::protocol::{ClientMessage, parse_message};
use super::session::Session;
use crate::service::error::ApiError;

fn session() -> (Session, watch::Sender<bool>) {
    let (tx, rx) = watch::channel(false);
    let live = Live::new(LiveLimits::default(), rx);
    let now = Instant::now();
    let s = Session {
        outbox: Arc::new(Outbox::new(live.clone())),
        live,
        run: None,
        last_activity: now,
        last_heard: now,
        overflow: false,
    };
    (s, tx)
}

/// Sends `message` to the session and returns what it answered, as JSON values.
async fn exchange(s: &mut Session, message: &Value) -> Vec<Value> {
    let mut in_flight = None;
    s.on_text(&message.to_string(), &mut in_flight).await;
    assert!(in_flight.is_none(), "no stepping task left running");
    let items: Vec<Out> = s.outbox.lock().items.drain(..).collect();
    items
        .into_iter()
        .map(|item| {
            let text = match item {
                Out::Text(t) => t,
                Out::Frame(f) if f.format == Format::Binary => return binary(&f.into_binary()),
                Out::Frame(f) => f.to_json(),
                Out::Ping => panic!("no ping expected"),
            };
            serde_json::from_str(&text).expect("JSON")
        })
        .collect()
}

/// A binary frame, decoded field by field as `docs/live-protocol.md` lays it out, with its
/// header in hex (8 bytes a word).
fn binary(bytes: &[u8]) -> Value {
    let h = FrameHeader::read(bytes).expect("a binary frame");
    let values: Vec<f64> = FrameHeader::values(bytes).collect();
    let header: String = bytes[..FRAME_HEADER_BYTES]
        .chunks(8)
        .map(|word| {
            word.iter().fold(String::new(), |mut hex, b| {
                use std::fmt::Write as _;
                let _ = write!(hex, "{b:02x}");
                hex
            })
        })
        .collect::<Vec<_>>()
        .join(" ");
    json!({
        "type": "binary frame",
        "header_hex": header,
        "magic": String::from_utf8_lossy(&bytes[..3]),
        "version": bytes[3],
        "columns": h.columns,
        "seq": h.seq,
        "first": h.first,
        "rows": h.count,
        "missed": h.missed,
        "t": h.t,
        "values": values.chunks(h.columns.max(1)).collect::<Vec<_>>(),
    })
}

/// The paper's hand's column keys (3 joints per finger).
fn table() -> Vec<String> {
    column_names([3, 3])
}

/// Replaces the column keys at `pointer` (checked to be `expected`) by a marker.
fn redact_columns(message: &Value, pointer: &str, expected: &[String]) -> Value {
    let mut m = message.clone();
    let at = m.pointer_mut(pointer).expect("columns");
    assert_eq!(*at, json!(expected), "{pointer} of {message}");
    *at = json!(format!("[{} keys of column_names([3, 3])]", expected.len()));
    m
}

fn of_type<'a>(messages: &'a [Value], kind: &str) -> &'a Value {
    messages
        .iter()
        .find(|m| m["type"] == kind)
        .unwrap_or_else(|| panic!("no {kind} in {messages:?}"))
}

/// A short run sampled every 10 ms (frames of a few rows).
fn sparse(name: &str, duration_secs: f64) -> Value {
    let mut sc = presets::get(name).expect("preset");
    sc.duration_secs = duration_secs;
    sc.sample_interval_secs = 0.01;
    serde_json::from_str(&sc.to_json_pretty()).expect("scenario JSON")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 1)]
async fn server_messages() {
    let (mut s, _tx) = session();
    let table = table();
    // fig7 for 0.1 s at 20 frames per simulated second (frames 0, 1 at 0.05 s, 2 at the end),
    // sampled every 10 ms, in JSON with three columns: time and finger 1's first two joints.
    let picked = vec![table[0].clone(), table[1].clone(), table[2].clone()];
    let start = json!({"type": "start", "scenario": sparse("fig7_shaping_90", 0.1),
                       "rate_hz": 20, "speed": "max", "columns": picked, "format": "json"});
    let started = exchange(&mut s, &start).await;
    assert_eq!(started.len(), 2, "{started:?}");
    let shown = redact_columns(&started[0], "/columns", &table);
    let shown = redact_columns(&shown, "/subscription/columns", &picked);
    insta::assert_json_snapshot!("started", shown);
    // Frame 0: sample 0, the initial state.
    assert_eq!(
        (started[1]["first"].clone(), started[1]["count"].clone()),
        (json!(0), json!(1))
    );
    assert_eq!(started[1]["rows"][0][0], 0.0);
    let paused = exchange(&mut s, &json!({"type": "pause"})).await;
    insta::assert_json_snapshot!("ack_pause", of_type(&paused, "ack"));
    let stepped = exchange(&mut s, &json!({"type": "step"})).await;
    insta::assert_json_snapshot!("frame", of_type(&stepped, "frame"));
    insta::assert_json_snapshot!("ack_step", of_type(&stepped, "ack"));
    // Binary frames of two other columns, in the order asked.
    let other = vec![table[5].clone(), table[0].clone()];
    let subscribed = exchange(
        &mut s,
        &json!({"type": "subscribe", "columns": other, "format": "binary"}),
    )
    .await;
    insta::assert_json_snapshot!(
        "subscribed",
        redact_columns(of_type(&subscribed, "subscribed"), "/columns", &other)
    );
    let set = exchange(
        &mut s,
        &json!({"type": "set", "gamma_s_deg": 60, "gamma_s_ramp_secs": 0.2}),
    )
    .await;
    insta::assert_json_snapshot!("ack_set", of_type(&set, "ack"));
    let last = exchange(&mut s, &json!({"type": "step"})).await;
    insta::assert_json_snapshot!("frame_binary", of_type(&last, "binary frame"));
    insta::assert_json_snapshot!("ended_finished", of_type(&last, "ended"));
    let error = exchange(&mut s, &json!({"type": "resume"})).await;
    insta::assert_json_snapshot!("error_conflict", of_type(&error, "error"));
    let reset = exchange(&mut s, &json!({"type": "reset"})).await;
    insta::assert_json_snapshot!("ack_reset", of_type(&reset, "ack"));
    let resumed = exchange(&mut s, &json!({"type": "resume"})).await;
    insta::assert_json_snapshot!("ack_resume", of_type(&resumed, "ack"));
    let stopped = exchange(&mut s, &json!({"type": "stop"})).await;
    insta::assert_json_snapshot!("ack_stop", of_type(&stopped, "ack"));
    insta::assert_json_snapshot!("ended_stopped", of_type(&stopped, "ended"));
    let error = exchange(&mut s, &json!({"type": "set", "gamma_s_deg": "45"})).await;
    insta::assert_json_snapshot!("error_invalid_field", of_type(&error, "error"));
    let error = exchange(
        &mut s,
        &json!({"type": "subscribe", "columns": [table[0], "no_such_column_x"]}),
    )
    .await;
    insta::assert_json_snapshot!("error_unknown_column", of_type(&error, "error"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 1)]
async fn event_messages() {
    let (mut s, _tx) = session();
    // Finger 1's middle joint passes q2 = 0 at t ≈ 0.1212 s: a recorded event.
    let scenario: Value = serde_json::from_str(include_str!(
        "../../../../sim-core/tests/data/ellipse_finger1_through_q2_zero.json"
    ))
    .expect("fixture");
    let start = json!({"type": "start", "scenario": scenario, "rate_hz": 10, "speed": "max"});
    exchange(&mut s, &start).await;
    exchange(&mut s, &json!({"type": "pause"})).await;
    for _ in 0..3 {
        let messages = exchange(&mut s, &json!({"type": "step"})).await;
        if let Some(event) = messages.iter().find(|m| m["type"] == "event") {
            insta::assert_json_snapshot!("event", event);
            return;
        }
    }
    panic!("no event by t = 0.3 s");
}

/// Each kind of client message, parsed and written back.
#[test]
fn client_messages() {
    let messages = [
        json!({"type": "start", "preset": "fig7_shaping_90"}),
        json!({"type": "start", "preset": "fig4_tactile", "rate_hz": 10, "speed": "max"}),
        json!({"type": "start", "preset": "fig3_shaping_140", "speed": 4}),
        json!({"type": "start", "preset": "fig7_shaping_90", "format": "binary"}),
        json!({"type": "subscribe"}),
        json!({"type": "subscribe", "format": "binary"}),
        json!({"type": "subscribe", "columns": [table()[0], table()[9]], "format": "json"}),
        json!({"type": "set", "gamma_s_deg": 45, "gamma_s_ramp_secs": 0, "gamma_s_profile": "linear"}),
        json!({"type": "set", "f_d_n": 3, "kv": [0.006, 0.007], "sensor_error_deg": [1, -1]}),
        json!({"type": "pause"}),
        json!({"type": "resume"}),
        json!({"type": "step"}),
        json!({"type": "reset"}),
        json!({"type": "stop"}),
    ];
    let parsed: Vec<Value> = messages
        .iter()
        .map(|m| {
            let message: ClientMessage = parse_with_path(&m.to_string()).expect("parses");
            assert!(parse_message(&m.to_string(), &LiveLimits::default()).is_ok());
            serde_json::to_value(message).expect("JSON")
        })
        .collect();
    let mut shown = parsed;
    shown[6] = redact_columns(
        &shown[6],
        "/columns",
        &[table()[0].clone(), table()[9].clone()],
    );
    insta::assert_json_snapshot!("client_messages", shown);
}

/// The refused client messages: code, field and message of each.
#[test]
fn client_message_errors() {
    let mut long = presets::get("fig7_shaping_90").expect("preset");
    long.duration_secs = 1e5;
    let long = format!(r#"{{"type":"start","scenario":{}}}"#, long.to_json_pretty());
    let texts = [
        "not json",
        "[1, 2]",
        r#"{"type":"jump"}"#,
        r#"{"kind":"start"}"#,
        r#"{"type":7}"#,
        r#"{"type":"set","gamma_s_deg":NaN}"#,
        r#"{"type":"set","gamma_s_deg":"45"}"#,
        r#"{"type":"set","gama":1}"#,
        r#"{"type":"set","kv":[0.006,"x"]}"#,
        r#"{"type":"pause","now":true}"#,
        r#"{"type":"start","preset":"nope"}"#,
        r#"{"type":"start","preset":7}"#,
        r#"{"type":"start"}"#,
        r#"{"type":"start","preset":"fig7_shaping_90","scenario":{}}"#,
        r#"{"type":"start","preset":"fig7_shaping_90","extra":1}"#,
        r#"{"type":"start","preset":"fig7_shaping_90","rate_hz":1000}"#,
        r#"{"type":"start","preset":"fig7_shaping_90","rate_hz":"fast"}"#,
        r#"{"type":"start","preset":"fig7_shaping_90","speed":"fast"}"#,
        r#"{"type":"start","preset":"fig7_shaping_90","speed":0}"#,
        r#"{"type":"start","scenario":{"name":"x"}}"#,
        r#"{"type":"start","scenario":{"name":NaN}}"#,
        r#"{"type":"start","preset":"fig7_shaping_90","format":"xml"}"#,
        r#"{"type":"subscribe","columns":"all"}"#,
        r#"{"type":"subscribe","columns":["t", 7]}"#,
        r#"{"type":"subscribe","format":"binary","rate":1}"#,
        &long,
        r#"{"type":"stop"} {}"#,
    ];
    let errors: Vec<Value> = texts
        .iter()
        .map(|text| {
            let e: LiveError = parse_message(text, &LiveLimits::default()).expect_err(text);
            let body = serde_json::to_value(ApiError::from(e).body()).expect("JSON");
            let shown = if text.len() > 120 {
                "(a start with a 1e5 s scenario)"
            } else {
                text
            };
            json!({"message": shown, "refused": body["error"]})
        })
        .collect();
    insta::assert_json_snapshot!("client_message_errors", errors);
}
