//! Load test of the live sessions: an in-process server on loopback, N concurrent clients each streaming a short preset at real-time speed; prints frames per second delivered, frame lateness (arrival against the frame's scheduled wall-clock time) and the peak RSS.
//!
//! `cargo run --release -p grasplab --example load_live -- --sessions 200 [--secs 10]
//! [--rate 30] [--preset fig7_shaping_90]`

#![expect(
    clippy::expect_used,
    reason = "a load-test tool: a failed setup step ends it with its message"
)]

use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use grasplab::service::live::{Live, LiveLimits, routes};
use serde_json::{Value, json};
use sim_core::scenario::presets;
use tokio_tungstenite::tungstenite::Message;

struct Args {
    sessions: usize,
    secs: f64,
    rate: f64,
    preset: String,
}

fn args() -> Args {
    let mut a = Args {
        sessions: 200,
        secs: 10.0,
        rate: 30.0,
        preset: "fig7_shaping_90".to_owned(),
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    for pair in argv.chunks(2) {
        let value = pair.get(1).map_or("", String::as_str);
        match pair[0].as_str() {
            "--sessions" => a.sessions = value.parse().expect("--sessions N"),
            "--secs" => a.secs = value.parse().expect("--secs S"),
            "--rate" => a.rate = value.parse().expect("--rate HZ"),
            "--preset" => value.clone_into(&mut a.preset),
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

/// `VmHWM` (peak resident set) of this process, in KiB.
fn peak_rss_kib() -> u64 {
    grasplab::service::metrics::process_memory_kib("VmHWM").unwrap_or(0)
}

/// What one client saw: frames received and the lateness of each (s).
struct ClientStats {
    frames: u64,
    dropped: u64,
    lateness: Vec<f64>,
}

async fn client(url: String, scenario: Value, rate: f64) -> ClientStats {
    let (mut ws, _) = tokio_tungstenite::connect_async(url)
        .await
        .expect("connect");
    let start = json!({"type": "start", "scenario": scenario, "speed": 1, "rate_hz": rate});
    ws.send(Message::text(start.to_string()))
        .await
        .expect("send");
    let mut stats = ClientStats {
        frames: 0,
        dropped: 0,
        lateness: Vec::new(),
    };
    let mut t0: Option<Instant> = None;
    while let Some(Ok(m)) = ws.next().await {
        let Message::Text(text) = m else { continue };
        let v: Value = serde_json::from_str(text.as_str()).expect("JSON");
        match v["type"].as_str() {
            Some("started") => t0 = Some(Instant::now()),
            Some("frame") => {
                let now = Instant::now();
                let t = v["t"].as_f64().unwrap_or(0.0);
                // Speed 1: frame at simulated time t is due t seconds after the start.
                if let Some(t0) = t0 {
                    let due = t0 + Duration::from_secs_f64(t);
                    let late = now.saturating_duration_since(due).as_secs_f64();
                    stats.lateness.push(late);
                }
                stats.frames += 1;
                stats.dropped += v["dropped"].as_u64().unwrap_or(0);
            }
            Some("ended") => break,
            _ => {}
        }
    }
    let _ = ws.close(None).await;
    stats
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((sorted.len() - 1) as f64 * p).round();
    #[expect(
        clippy::cast_possible_truncation,
        clippy::cast_sign_loss,
        reason = "an index within the slice"
    )]
    sorted[k as usize]
}

#[tokio::main]
async fn main() {
    let a = args();
    let (_shutdown, rx) = tokio::sync::watch::channel(false);
    let live = Live::new(
        LiveLimits {
            max_sessions: a.sessions + 16,
            ..LiveLimits::default()
        },
        rx,
    );
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let url = format!("ws://{}/live", listener.local_addr().expect("addr"));
    let app = routes(live.clone());
    tokio::spawn(async move {
        let _ = axum::serve(listener, app).await;
    });
    let mut sc = presets::get(&a.preset).expect("a preset name");
    sc.duration_secs = a.secs;
    let scenario: Value = serde_json::from_str(&sc.to_json_pretty()).expect("scenario JSON");
    let started = Instant::now();
    let clients: Vec<_> = (0..a.sessions)
        .map(|_| tokio::spawn(client(url.clone(), scenario.clone(), a.rate)))
        .collect();
    let mut frames = 0;
    let mut dropped = 0;
    let mut lateness = Vec::new();
    for c in clients {
        let s = c.await.expect("client task");
        frames += s.frames;
        dropped += s.dropped;
        lateness.extend(s.lateness);
    }
    let wall = started.elapsed().as_secs_f64();
    lateness.sort_by(f64::total_cmp);
    let ms = |v: f64| v * 1e3;
    println!(
        "{} sessions × {} s of {} at real time, {} Hz",
        a.sessions, a.secs, a.preset, a.rate
    );
    println!(
        "frames delivered: {frames} in {wall:.2} s = {:.0} frames/s (ideal {:.0}); dropped (coalesced) {dropped}; server counters: sent {}, dropped {}",
        frames as f64 / wall,
        a.sessions as f64 * a.rate,
        live.frames_sent(),
        live.frames_dropped()
    );
    println!(
        "frame lateness: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        ms(percentile(&lateness, 0.5)),
        ms(percentile(&lateness, 0.99)),
        ms(lateness.last().copied().unwrap_or(f64::NAN))
    );
    println!(
        "peak RSS (VmHWM, server and clients in one process): {:.1} MiB",
        peak_rss_kib() as f64 / 1024.0
    );
}
