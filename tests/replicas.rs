//! Replicas of `grasplab serve` sharing one PostgreSQL database (a throw-away cluster of this
//! test's own: tests/common/postgres.rs), as real processes with short leases (1.5 s, a
//! heartbeat every 0.3 s): jobs submitted to either run once on either; the queued-job limit
//! counts the database's queue; a cancel on one replica stops the run on the other within a
//! heartbeat; a client following a job on the replica that does not run it gets its progress to
//! the end and its final state, and resumes after an id on the other replica; a replica killed
//! with `kill -9` has its job claimed again by the other once the lease ends, and one that shuts
//! down releases its job to the other at once. A sweep's chunks run on both replicas, and its
//! table is byte for byte that of the same sweep on one SQLite node, also when one replica is
//! killed mid-sweep (tests/replicas/chunks.rs).

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

#[path = "replicas/chunks.rs"]
mod chunks;
#[expect(dead_code, reason = "these tests use only part of the shared helpers")]
mod common;
#[path = "common/postgres.rs"]
#[expect(dead_code, reason = "these tests use only part of the cluster helper")]
mod postgres_cluster;
#[path = "common/server.rs"]
mod server;

use std::time::{Duration, Instant};

use common::TempDir;
use futures_util::StreamExt as _;
use postgres_cluster::Cluster;
use serde_json::Value;
use server::Server;
use tokio_tungstenite::tungstenite::Message;

/// The queue's settings of every replica here: one worker, short leases.
const QUEUE: [&str; 8] = [
    "--workers",
    "1",
    "--lease-ms",
    "1500",
    "--heartbeat-ms",
    "300",
    "--poll-ms",
    "100",
];

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_mins(1)))
        .build()
        .into()
}

fn get(url: &str) -> (u16, String) {
    let mut r = agent().get(url).call().expect("request");
    let status = r.status().as_u16();
    (status, r.body_mut().read_to_string().expect("body"))
}

fn post(url: &str, body: &str) -> (u16, String) {
    let mut r = agent()
        .post(url)
        .header("content-type", "application/json")
        .send(body)
        .expect("request");
    let status = r.status().as_u16();
    (status, r.body_mut().read_to_string().expect("body"))
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// A replica `name` on the database `url`, its data folder in `dir`.
fn replica(dir: &TempDir, name: &str, url: &str, extra: &[&str]) -> Server {
    replica_with(dir, name, url, &QUEUE, extra)
}

/// A replica with the queue settings `queue`.
fn replica_with(dir: &TempDir, name: &str, url: &str, queue: &[&str], extra: &[&str]) -> Server {
    let mut args = queue.to_vec();
    args.extend(["--database", url, "--replica-id", name]);
    args.extend(extra);
    Server::start(&dir.path().join(name), &args)
}

/// A sweep job of `points` runs of the preset `fig7_shaping_90` over γs, each 100 simulated
/// seconds (about 0.3 s of this machine's time), a sample every 0.05 s.
fn sweep_body(points: usize) -> String {
    let gammas: Vec<f64> = (0..points)
        .map(|k| 140.0 * k as f64 / points as f64)
        .collect();
    serde_json::json!({"sweep": {"preset": "fig7_shaping_90", "mode": "grid", "parameters": [
        {"path": "controller.gamma_s_deg", "values": gammas},
        {"path": "duration_secs", "values": [100]},
        {"path": "sample_interval_secs", "values": [0.05]},
        // DOPRI5's 1-ms steps keep each run long enough to be killed in (the preset's
        // dopri5_rodas4 steps 0.1 s once the grasp settles).
        {"path": "integrator", "values": [{"method": "dopri5", "rtol": 1e-8, "atol": 1e-10}]}]}})
    .to_string()
}

/// A short run job (20 simulated seconds).
fn run_body(server: &Server) -> String {
    let mut scenario = json(&get(&server.api("/presets/fig7_shaping_90")).1);
    scenario["duration_secs"] = Value::from(20);
    scenario["sample_interval_secs"] = Value::from(0.05);
    scenario["integrator"] = serde_json::json!({"method": "dopri5", "rtol": 1e-8, "atol": 1e-10});
    serde_json::json!({ "scenario": scenario }).to_string()
}

/// Submits a job; its id.
fn submit(server: &Server, body: &str) -> String {
    let (status, text) = post(&server.api("/jobs"), body);
    assert_eq!(status, 202, "{text}");
    json(&text)["id"].as_str().expect("id").to_owned()
}

fn wait_for_state(server: &Server, id: &str, state: &str, within: Duration) -> Value {
    let deadline = Instant::now() + within;
    loop {
        let (status, text) = get(&server.api(&format!("/jobs/{id}")));
        assert_eq!(status, 200, "{text}");
        let job = json(&text);
        if job["state"] == state {
            return job;
        }
        assert!(
            Instant::now() < deadline,
            "job {id} still {} after {within:?}",
            job["state"]
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// A sample of the replica's `/metrics` (a metric without labels but its `replica`).
fn metric(server: &Server, name: &str) -> f64 {
    let (status, text) = get(&format!("{}/metrics", server.url));
    assert_eq!(status, 200, "{text}");
    text.lines()
        .find_map(|l| {
            let (_, value) = l
                .strip_prefix(name)?
                .strip_prefix("{replica=\"")?
                .split_once("\"} ")?;
            value.parse().ok()
        })
        .unwrap_or_else(|| panic!("no {name} in {text}"))
}

/// Waits until `metric` of `server` is `want`.
fn wait_for_metric(server: &Server, name: &str, want: f64, within: Duration) {
    let deadline = Instant::now() + within;
    while metric(server, name) != want {
        assert!(
            Instant::now() < deadline,
            "{name} still {} after {within:?}",
            metric(server, name)
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Follows a job's events at `url` until the stream closes: the events, and the close code.
async fn follow(url: String) -> (Vec<Value>, Option<u16>) {
    let (mut ws, _) = tokio_tungstenite::connect_async(url)
        .await
        .expect("events WebSocket");
    let mut events = Vec::new();
    let deadline = tokio::time::Instant::now() + Duration::from_mins(2);
    while let Some(msg) = tokio::time::timeout_at(deadline, ws.next())
        .await
        .expect("the stream ends in time")
    {
        match msg.expect("message") {
            Message::Text(text) => events.push(json(&text)),
            Message::Close(frame) => return (events, frame.map(|f| u16::from(f.code))),
            _ => {}
        }
    }
    (events, None)
}

#[test]
fn jobs_submitted_to_either_replica_run_once_on_either() {
    let Some(cluster) = Cluster::start("replicas-share") else {
        return;
    };
    let url = cluster.create_database("share");
    let dir = TempDir::new("replicas-share");
    let replicas = [replica(&dir, "a", &url, &[]), replica(&dir, "b", &url, &[])];
    let body = run_body(&replicas[0]);
    let ids: Vec<String> = (0..10).map(|k| submit(&replicas[k % 2], &body)).collect();
    for (k, id) in ids.iter().enumerate() {
        let job = wait_for_state(
            &replicas[(k + 1) % 2],
            id,
            "succeeded",
            Duration::from_mins(1),
        );
        assert_eq!(job["progress"]["done"], job["progress"]["total"], "{job}");
    }
    let row = cluster
        .client("share")
        .query_one(
            "SELECT COUNT(*) FILTER (WHERE state = 'succeeded'), MAX(fence), \
             COUNT(*) FILTER (WHERE lease_owner IN ('a', 'b')) FROM jobs",
            &[],
        )
        .expect("count");
    let (succeeded, fence, owned): (i64, i64, i64) = (row.get(0), row.get(1), row.get(2));
    assert_eq!(
        (succeeded, fence, owned),
        (10, 1, 10),
        "every job succeeded, claimed once, by one of the replicas"
    );
    let claimed: f64 = replicas
        .iter()
        .map(|r| metric(r, "grasplab_jobs_claimed_total"))
        .sum();
    assert!(
        (claimed - 10.0).abs() < f64::EPSILON,
        "{claimed} claims for 10 jobs"
    );
    for r in replicas {
        assert_eq!(metric(&r, "grasplab_lease_expiries_total"), 0.0);
        assert!(r.terminate().success(), "graceful exit");
    }
}

#[test]
fn cancel_limits_and_events_hold_across_replicas() {
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let Some(cluster) = Cluster::start("replicas-cancel") else {
        return;
    };
    let url = cluster.create_database("cancel");
    let dir = TempDir::new("replicas-cancel");
    // One chunk per sweep: each replica's single worker stays on its own sweep.
    let limit = ["--max-queued-jobs", "2", "--sweep-chunk-runs", "1000"];
    let a = replica(&dir, "a", &url, &limit);
    let long = sweep_body(400);
    // A long job on each replica: each one's single worker is busy.
    let on_a = submit(&a, &long);
    wait_for_state(&a, &on_a, "running", Duration::from_secs(10));
    let b = replica(&dir, "b", &url, &limit);
    let on_b = submit(&b, &long);
    wait_for_state(&b, &on_b, "running", Duration::from_secs(10));
    // Two queued, one submitted to each: the limit of 2 is the database's queue.
    let queued = [submit(&a, &long), submit(&b, &long)];
    let (status, text) = post(&a.api("/jobs"), &long);
    assert_eq!(status, 503, "a third queued job is refused: {text}");
    for id in &queued {
        let (status, text) = post(&a.api(&format!("/jobs/{id}/cancel")), "");
        assert_eq!(status, 200, "{text}");
    }

    // The progress of A's run, as B shows it (stored by A's heartbeats).
    let deadline = Instant::now() + Duration::from_secs(10);
    while json(&get(&b.api(&format!("/jobs/{on_a}"))).1)["progress"]["done"] == 0 {
        assert!(Instant::now() < deadline, "no progress of A's run on B");
        std::thread::sleep(Duration::from_millis(50));
    }

    // Canceled on B while A runs it: A's run stops within a heartbeat or two.
    let followed = runtime.spawn(follow(b.ws(&format!("/jobs/{on_a}/events"))));
    std::thread::sleep(Duration::from_millis(300));
    let (status, text) = post(&b.api(&format!("/jobs/{on_a}/cancel")), "");
    assert_eq!(status, 200, "{text}");
    assert_eq!(metric(&a, "grasplab_jobs_running"), 1.0);
    wait_for_metric(&a, "grasplab_jobs_running", 0.0, Duration::from_secs(2));
    let (events, code) = runtime.block_on(followed).expect("follower");
    assert_eq!(code, Some(1000));
    let last = events.last().expect("events");
    assert_eq!(last["job"]["state"], "canceled", "{last}");

    // A sweep that A runs (B's worker is busy), followed on B from its current state: its
    // progress to the last run, then its final state.
    let sweep = sweep_body(8);
    let swept = submit(&a, &sweep);
    let (events, code) = runtime.block_on(follow(b.ws(&format!("/jobs/{swept}/events"))));
    assert_eq!(code, Some(1000));
    assert_eq!(
        events.last().expect("events")["job"]["state"],
        "succeeded",
        "{events:?}"
    );
    let progress: Vec<u64> = events
        .iter()
        .filter(|e| e["type"] == "progress")
        .filter_map(|e| e["progress"]["done"].as_u64())
        .collect();
    assert_eq!(
        progress.last(),
        Some(&8),
        "progress to the last run: {events:?}"
    );
    assert!(progress.windows(2).all(|w| w[0] < w[1]), "{progress:?}");
    // Resumed on A after an id that B sent: the rest of the same log.
    let ids: Vec<u64> = events.iter().filter_map(|e| e["id"].as_u64()).collect();
    let middle = ids[ids.len() / 2];
    let (resumed, code) = runtime.block_on(follow(
        a.ws(&format!("/jobs/{swept}/events?after={middle}")),
    ));
    assert_eq!(code, Some(1000));
    let resumed_ids: Vec<u64> = resumed.iter().filter_map(|e| e["id"].as_u64()).collect();
    assert_eq!(resumed_ids.first(), Some(&(middle + 1)));
    assert_eq!(resumed.last(), events.last(), "the same final event");

    // Canceled on A while B runs it: B stops.
    let (status, text) = post(&a.api(&format!("/jobs/{on_b}/cancel")), "");
    assert_eq!(status, 200, "{text}");
    wait_for_metric(&b, "grasplab_jobs_running", 0.0, Duration::from_secs(2));
    assert!(a.terminate().success() && b.terminate().success());
}

#[test]
fn a_killed_replicas_job_is_claimed_again_by_another_when_its_lease_ends() {
    let Some(cluster) = Cluster::start("replicas-kill") else {
        return;
    };
    let url = cluster.create_database("kill");
    let dir = TempDir::new("replicas-kill");
    let a = replica(&dir, "a", &url, &[]);
    let id = submit(&a, &sweep_body(12));
    wait_for_state(&a, &id, "running", Duration::from_secs(10));
    let b = replica(&dir, "b", &url, &[]);
    let job = json(&get(&a.api(&format!("/jobs/{id}"))).1);
    assert_eq!(
        job["state"], "running",
        "still running on A when it is killed"
    );
    a.crash();
    let killed = Instant::now();
    wait_for_state(&b, &id, "succeeded", Duration::from_mins(2));
    assert!(
        killed.elapsed() > Duration::from_secs(1),
        "claimed again only once the lease had ended"
    );
    assert_eq!(metric(&b, "grasplab_lease_expiries_total"), 1.0);
    // The sweep is one chunk (12 runs, 25 a chunk): claimed twice, done by B.
    let row = cluster
        .client("kill")
        .query_one(
            "SELECT c.fence, c.lease_owner, c.state, j.state FROM sweep_chunks c \
             JOIN jobs j ON j.seq = c.job_seq WHERE j.id = $1",
            &[&id],
        )
        .expect("the job's chunk");
    let (fence, owner, state, job): (i64, String, String, String) =
        (row.get(0), row.get(1), row.get(2), row.get(3));
    assert_eq!(
        (fence, owner.as_str(), state.as_str(), job.as_str()),
        (2, "b", "done", "succeeded")
    );
    let (status, summary) = get(&b.api(&format!("/jobs/{id}/summary")));
    assert_eq!(status, 200, "{summary}");
    assert_eq!(json(&summary)["runs"].as_array().map(Vec::len), Some(12));
    assert!(b.terminate().success());
}

#[test]
fn a_replica_that_shuts_down_releases_its_job_to_another_at_once() {
    let Some(cluster) = Cluster::start("replicas-release") else {
        return;
    };
    let url = cluster.create_database("release");
    let dir = TempDir::new("replicas-release");
    // A lease far longer than the test: only a release lets B take the job in time.
    let queue = ["--workers", "1", "--lease-ms", "600000", "--poll-ms", "100"];
    let grace = ["--shutdown-grace-secs", "0"];
    let a = replica_with(&dir, "a", &url, &queue, &grace);
    let id = submit(&a, &sweep_body(400));
    wait_for_state(&a, &id, "running", Duration::from_secs(10));
    let b = replica_with(&dir, "b", &url, &queue, &grace);
    assert!(a.terminate().success(), "graceful exit");
    let deadline = Instant::now() + Duration::from_secs(10);
    while metric(&b, "grasplab_jobs_claimed_total") < 1.0 {
        assert!(Instant::now() < deadline, "B did not take the released job");
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(
        metric(&b, "grasplab_lease_expiries_total"),
        0.0,
        "released, not expired"
    );
    let job = json(&get(&b.api(&format!("/jobs/{id}"))).1);
    assert_eq!(job["state"], "running", "{job}");
    let (status, text) = post(&b.api(&format!("/jobs/{id}/cancel")), "");
    assert_eq!(status, 200, "{text}");
    assert!(b.terminate().success());
}
