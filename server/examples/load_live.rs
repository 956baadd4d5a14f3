//! Load test of the live sessions: N concurrent clients, each streaming a preset at real-time speed with the playground's default subscription (binary frames of every column, all the samples since the previous frame); prints when the sessions started, frames and samples per second delivered, the samples missed, frame lateness (arrival against the frame's scheduled wall-clock time, over the run and by simulated time) and peak memory.
//!
//! Against a `grasplab serve` of its own process, what the README's figures measure
//! (`scripts/load-live.sh` does all of it and adds the CPU times and the load average):
//!
//! ```text
//! grasplab serve --addr 127.0.0.1:8089 &
//! cargo run --release -p grasplab --example load_live -- --url ws://127.0.0.1:8089/api/v1/live \
//!     --sessions 200 [--secs 10] [--rate 30] [--preset fig7_shaping_90] [--server-pid PID]
//! ```
//!
//! The clients connect at once (`--ramp-secs S`: one after another over S seconds).
//! Without `--url` the server runs in this process, on loopback (generator and server then
//! share one runtime, which the lateness shows). `--format json` asks for JSON frames instead.

#![expect(
    clippy::expect_used,
    reason = "a load-test tool: a failed setup step ends it with its message"
)]

use std::time::{Duration, Instant};

use axum::serve::ListenerExt as _;
use futures_util::{SinkExt, StreamExt};
use grasplab::service::live::{FrameHeader, Live, LiveLimits, routes};
use grasplab::service::shed::{RunAccess, ShedLimits, Shedding};
use serde_json::{Value, json};
use sim_core::scenario::presets;
use tokio_tungstenite::tungstenite::Message;
use tokio_tungstenite::tungstenite::protocol::WebSocketConfig;

/// The client's read buffer (bytes): a frame of 34 rows of 55 columns is 15 KB.
const READ_BUFFER_BYTES: usize = 32 << 10;

struct Args {
    url: Option<String>,
    sessions: usize,
    secs: f64,
    rate: f64,
    preset: String,
    format: String,
    server_pid: Option<u32>,
    ramp_secs: f64,
}

fn args() -> Args {
    let mut a = Args {
        url: None,
        sessions: 200,
        secs: 10.0,
        rate: 30.0,
        preset: "fig7_shaping_90".to_owned(),
        format: "binary".to_owned(),
        server_pid: None,
        ramp_secs: 0.0,
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    for pair in argv.chunks(2) {
        let value = pair.get(1).map_or("", String::as_str);
        match pair[0].as_str() {
            "--url" => a.url = Some(value.to_owned()),
            "--sessions" => a.sessions = value.parse().expect("--sessions N"),
            "--secs" => a.secs = value.parse().expect("--secs S"),
            "--rate" => a.rate = value.parse().expect("--rate HZ"),
            "--preset" => value.clone_into(&mut a.preset),
            "--format" => value.clone_into(&mut a.format),
            "--server-pid" => a.server_pid = Some(value.parse().expect("--server-pid PID")),
            "--ramp-secs" => a.ramp_secs = value.parse().expect("--ramp-secs S"),
            other => panic!("unknown argument {other}"),
        }
    }
    a
}

/// A memory field (`VmHWM`: the peak resident set) of process `pid`'s status, in KiB.
fn memory_kib(pid: &str, field: &str) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status
        .lines()
        .find(|l| l.starts_with(&format!("{field}:")))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// What one client saw: frames and samples received, samples missed, bytes received, when its
/// run started (s after the generator began), and each frame's simulated time and lateness (s).
#[derive(Default)]
struct ClientStats {
    frames: u64,
    samples: u64,
    missed: u64,
    bytes: u64,
    started_at: Vec<f64>,
    lateness: Vec<(f64, f64)>,
}

impl ClientStats {
    /// A frame at simulated time `t` with `count` rows, `missed` missed before them.
    fn frame(&mut self, t0: Option<Instant>, t: f64, count: u64, missed: u64) {
        // Speed 1: the frame at simulated time t is due t seconds after the start.
        if let Some(t0) = t0 {
            let due = t0 + Duration::from_secs_f64(t);
            let late = Instant::now().saturating_duration_since(due).as_secs_f64();
            self.lateness.push((t, late));
        }
        self.frames += 1;
        self.samples += count;
        self.missed += missed;
    }

    fn add(&mut self, other: Self) {
        self.frames += other.frames;
        self.samples += other.samples;
        self.missed += other.missed;
        self.bytes += other.bytes;
        self.started_at.extend(other.started_at);
        self.lateness.extend(other.lateness);
    }
}

/// `p50 …, p99 …, max …` (ms) of the lateness of the frames at simulated times in `[from, to)`.
fn lateness_line(lateness: &[(f64, f64)], from: f64, to: f64) -> String {
    let mut l: Vec<f64> = lateness
        .iter()
        .filter(|(t, _)| *t >= from && *t < to)
        .map(|(_, late)| *late)
        .collect();
    l.sort_by(f64::total_cmp);
    let ms = |v: f64| v * 1e3;
    format!(
        "{} frames, p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        l.len(),
        ms(percentile(&l, 0.5)),
        ms(percentile(&l, 0.99)),
        ms(l.last().copied().unwrap_or(f64::NAN))
    )
}

async fn client(
    url: String,
    scenario: Value,
    rate: f64,
    format: String,
    began: Instant,
) -> ClientStats {
    // tungstenite zero-fills the read buffer's free capacity before each read: keep it near a
    // frame's size (the default is 128 KiB).
    let config = WebSocketConfig::default().read_buffer_size(READ_BUFFER_BYTES);
    let (mut ws, _) = tokio_tungstenite::connect_async_with_config(url, Some(config), true)
        .await
        .expect("connect");
    // The playground's default subscription: every column (no `columns`), binary frames.
    let start = json!({"type": "start", "scenario": scenario, "speed": 1, "rate_hz": rate,
                       "format": format});
    ws.send(Message::text(start.to_string()))
        .await
        .expect("send");
    let mut stats = ClientStats::default();
    let mut t0: Option<Instant> = None;
    while let Some(Ok(m)) = ws.next().await {
        match m {
            Message::Binary(b) => {
                stats.bytes += b.len() as u64;
                let h = FrameHeader::read(&b).expect("a binary frame");
                stats.frame(t0, h.t, h.count as u64, h.missed);
            }
            Message::Text(text) => {
                stats.bytes += text.len() as u64;
                let v: Value = serde_json::from_str(text.as_str()).expect("JSON");
                match v["type"].as_str() {
                    Some("started") => {
                        t0 = Some(Instant::now());
                        stats.started_at.push(began.elapsed().as_secs_f64());
                    }
                    Some("frame") => stats.frame(
                        t0,
                        v["t"].as_f64().unwrap_or(0.0),
                        v["count"].as_u64().unwrap_or(0),
                        v["missed"].as_u64().unwrap_or(0),
                    ),
                    Some("ended") => break,
                    _ => {}
                }
            }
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

/// An in-process server on loopback (when no `--url` is given): its URL and counters.
async fn in_process(sessions: usize) -> (String, Live) {
    let (shutdown, rx) = tokio::sync::watch::channel(false);
    // Kept open for the life of the process.
    std::mem::forget(shutdown);
    let live = Live::new(
        LiveLimits {
            max_sessions: sessions + 16,
            ..LiveLimits::default()
        },
        rx,
    );
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let url = format!("ws://{}/live", listener.local_addr().expect("addr"));
    let shed = Shedding::new(ShedLimits {
        live_opening: sessions + 16,
        ..ShedLimits::default()
    });
    let app = routes(live.clone(), &shed, &RunAccess::open());
    // As `grasplab serve`: no Nagle on the accepted sockets.
    let listener = listener.tap_io(|tcp| {
        let _ = tcp.set_nodelay(true);
    });
    tokio::spawn(async move {
        let _ = axum::serve(listener, app).await;
    });
    (url, live)
}

#[tokio::main]
async fn main() {
    let a = args();
    let (url, live) = if let Some(url) = &a.url {
        (url.clone(), None)
    } else {
        let (url, live) = in_process(a.sessions).await;
        (url, Some(live))
    };
    let mut sc = presets::get(&a.preset).expect("a preset name");
    sc.duration_secs = a.secs;
    let samples_per_sec = 1.0 / sc.sample_interval_secs;
    let scenario: Value = serde_json::from_str(&sc.to_json_pretty()).expect("scenario JSON");
    let started = Instant::now();
    let clients: Vec<_> = (0..a.sessions)
        .map(|k| {
            // With --ramp-secs, the clients connect one after another over that time.
            let delay = Duration::from_secs_f64(a.ramp_secs * k as f64 / a.sessions as f64);
            let (url, scenario, format) = (url.clone(), scenario.clone(), a.format.clone());
            tokio::spawn(async move {
                tokio::time::sleep(delay).await;
                client(url, scenario, a.rate, format, started).await
            })
        })
        .collect();
    let mut total = ClientStats::default();
    for c in clients {
        total.add(c.await.expect("client task"));
    }
    let wall = started.elapsed().as_secs_f64();
    total.started_at.sort_by(f64::total_cmp);
    println!(
        "{} sessions × {} s of {} at real time, {} Hz, {} frames, against {}",
        a.sessions,
        a.secs,
        a.preset,
        a.rate,
        a.format,
        a.url.as_deref().unwrap_or("an in-process server")
    );
    println!(
        "sessions started (their `started` came) from {:.3} s to {:.3} s after the first connect",
        total.started_at.first().copied().unwrap_or(f64::NAN),
        total.started_at.last().copied().unwrap_or(f64::NAN)
    );
    println!(
        "frames delivered: {} in {wall:.2} s = {:.0} frames/s (ideal {:.0}); samples {} = {:.0}/s (ideal {:.0}), missed {}; {:.1} MB/s",
        total.frames,
        total.frames as f64 / wall,
        a.sessions as f64 * a.rate,
        total.samples,
        total.samples as f64 / wall,
        a.sessions as f64 * samples_per_sec,
        total.missed,
        total.bytes as f64 / wall / 1e6,
    );
    if let Some(live) = &live {
        println!(
            "server counters: frames sent {}, merged {}; samples missed {}",
            live.frames_sent(),
            live.frames_merged(),
            live.samples_missed()
        );
    }
    println!(
        "frame lateness: {}",
        lateness_line(&total.lateness, f64::NEG_INFINITY, f64::INFINITY)
    );
    for (from, to) in [(0.0, 0.1), (0.1, 0.3), (0.3, 1.0), (1.0, f64::INFINITY)] {
        println!(
            "  frames at t in [{from}, {to}) s: {}",
            lateness_line(&total.lateness, from, to)
        );
    }
    let mib = |kib: Option<u64>| kib.map_or(f64::NAN, |k| k as f64 / 1024.0);
    match (&a.url, a.server_pid) {
        (None, _) => println!(
            "peak RSS (VmHWM, server and clients in one process): {:.1} MiB",
            mib(memory_kib("self", "VmHWM"))
        ),
        (Some(_), pid) => println!(
            "peak RSS (VmHWM): generator {:.1} MiB, server {}",
            mib(memory_kib("self", "VmHWM")),
            pid.map_or_else(
                || "(give --server-pid)".to_owned(),
                |p| format!("{:.1} MiB", mib(memory_kib(&p.to_string(), "VmHWM")))
            )
        ),
    }
}
