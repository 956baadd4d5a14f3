//! The fault test of a deployment (issue 12): three replicas behind nginx on one PostgreSQL
//! database (`deployment/harness.rs`, as docs/deploy.md deploys them), 200 short run jobs and a
//! sweep of 1,000 runs submitted through nginx, and the replica running the sweep killed with
//! `kill -9` when it is about half done, then started again. The sweep runs in chunks of 25
//! runs that every replica claims; the killed replica's chunk is claimed again when its lease
//! ends. Every job ends `succeeded` once, with its result rows once (read in the database); the
//! sweep's table is byte-identical to the same sweep on one SQLite node; a client that followed
//! the sweep's events through nginx saw its progress reach 100% and its final state across the
//! kill. Bounded: short runs and leases, every wait with a limit.

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;
#[path = "deployment/harness.rs"]
mod harness;
#[path = "deployment/nginx.rs"]
mod nginx;
#[path = "common/postgres.rs"]
#[expect(dead_code, reason = "this test uses only part of the cluster helper")]
mod postgres_cluster;
#[path = "common/server.rs"]
#[expect(dead_code, reason = "this test uses only part of the server helper")]
mod server;

use std::time::{Duration, Instant};

use common::TempDir;
use harness::{Deployment, Follower, get, run_body, submit_to};
use serde_json::Value;
use server::Server;

/// Runs in the sweep: 40 values of γs × 25 object positions, each run 0.5 simulated seconds.
const SWEEP_RUNS: u64 = 1000;

fn sweep_body() -> String {
    serde_json::json!({"sweep": {"preset": "fig7_shaping_90", "mode": "grid", "parameters": [
        {"path": "controller.gamma_s_deg", "from": 0.0, "to": 140.0, "steps": 40},
        {"path": "initial.object.x_m", "from": 0.0172, "to": 0.0178, "steps": 25},
        {"path": "duration_secs", "values": [0.5]}]}})
    .to_string()
}

/// Every replica: one worker, short leases, so a killed replica's work is claimed again
/// within seconds; the sweep in chunks of 25 runs, which any replica claims.
const FLAGS: [&str; 12] = [
    "--workers",
    "1",
    "--lease-ms",
    "2000",
    "--heartbeat-ms",
    "400",
    "--poll-ms",
    "100",
    "--max-duration-secs",
    "5",
    "--sweep-chunk-runs",
    "25",
];

/// The body of `GET url`, which must answer 200.
fn body(url: &str) -> String {
    let (status, text) = get(url);
    assert_eq!(status, 200, "{url}: {text}");
    text
}

/// The sweep's result table and summary on one SQLite node (the default store).
fn on_one_sqlite_node(sweep: &str) -> (String, String) {
    let dir = TempDir::new("fault-sqlite");
    let node = Server::start(dir.path(), &["--workers", "2"]);
    let id = submit_to(&node.api("/jobs"), sweep);
    let deadline = Instant::now() + Duration::from_mins(3);
    loop {
        let job: Value =
            serde_json::from_str(&body(&node.api(&format!("/jobs/{id}")))).expect("a job");
        match job["state"].as_str() {
            Some("succeeded") => break,
            Some("queued" | "running") => {}
            _ => panic!("the SQLite node's sweep did not succeed: {job}"),
        }
        assert!(Instant::now() < deadline, "SQLite sweep: {job}");
        std::thread::sleep(Duration::from_millis(100));
    }
    (
        body(&node.api(&format!("/jobs/{id}/samples.csv"))),
        body(&node.api(&format!("/jobs/{id}/summary"))),
    )
}

/// A replica that holds a lease on one of the sweep's chunks now (`replica-K` → K), if any.
fn sweep_runner(deployment: &Deployment, id: &str) -> Option<usize> {
    let owners: Vec<String> = deployment
        .cluster
        .client(deployment.database_name())
        .query(
            "SELECT c.lease_owner FROM sweep_chunks c JOIN jobs j ON j.seq = c.job_seq \
             WHERE j.id = $1 AND c.state = 'running' AND c.lease_owner IS NOT NULL",
            &[&id],
        )
        .expect("the sweep's chunk leases")
        .iter()
        .map(|r| r.get(0))
        .collect();
    (0..deployment.len()).find(|&k| owners.iter().any(|o| o == deployment.replica_id(k)))
}

#[test]
fn a_replica_killed_mid_sweep_loses_nothing_and_runs_nothing_twice() {
    let Some(mut deployment) = Deployment::start("fault", 3, &FLAGS) else {
        return;
    };
    let sweep_body = sweep_body();
    let sweep = deployment.submit(&sweep_body);
    let follower = Follower::start(
        deployment.ws(&format!("/jobs/{sweep}/events")),
        Duration::from_mins(4),
    );
    let runs = deployment.submit_many(200, &run_body(0.2));

    // Half done: kill the replica that runs it, then start it again.
    let deadline = Instant::now() + Duration::from_mins(3);
    let killed = loop {
        let job = deployment.job(&sweep);
        let done = job["progress"]["done"].as_u64().expect("progress");
        if done >= SWEEP_RUNS / 2
            && let Some(k) = sweep_runner(&deployment, &sweep)
        {
            break k;
        }
        assert!(
            job["state"] != "succeeded" && Instant::now() < deadline,
            "the sweep was not killed half done: {job}"
        );
        std::thread::sleep(Duration::from_millis(50));
    };
    deployment.kill(killed);
    deployment.restart(killed);

    let mut ids = runs.clone();
    ids.push(sweep.clone());
    deployment.wait_succeeded(&ids, Duration::from_mins(4));

    // The sweep ran on more than one replica, and the killed replica's chunk was claimed again.
    let (replicas, max_fence): (i64, i64) = {
        let row = deployment
            .cluster
            .client(deployment.database_name())
            .query_one(
                "SELECT COUNT(DISTINCT c.lease_owner), MAX(c.fence) FROM sweep_chunks c \
                 JOIN jobs j ON j.seq = c.job_seq WHERE j.id = $1",
                &[&sweep],
            )
            .expect("the sweep's chunks");
        (row.get(0), row.get(1))
    };
    assert!(
        replicas >= 2,
        "the sweep's chunks ran on {replicas} replica(s)"
    );
    assert!(
        max_fence >= 2,
        "no chunk was claimed again (fence {max_fence})"
    );

    // Exactly once, as the database has it: each job's final state logged once, its rows once.
    let finals = deployment
        .cluster
        .client(deployment.database_name())
        .query(
            "SELECT j.id, j.state, (SELECT COUNT(*) FROM job_events e \
             WHERE e.job_seq = j.seq AND e.is_final) FROM jobs j",
            &[],
        )
        .expect("final events");
    assert_eq!(finals.len(), ids.len());
    for row in &finals {
        let (id, state, logged): (String, String, i64) = (row.get(0), row.get(1), row.get(2));
        assert_eq!((state.as_str(), logged), ("succeeded", 1), "job {id}");
    }
    let rows = deployment.result_rows();
    let sweep_rows = rows[&sweep];
    assert_eq!(
        (sweep_rows.samples, sweep_rows.sweep),
        (0, i64::try_from(SWEEP_RUNS).expect("runs")),
        "the sweep's rows"
    );
    let run_rows = rows[&runs[0]];
    assert!(run_rows.samples > 0 && run_rows.sweep == 0, "{run_rows:?}");
    for id in &runs {
        assert_eq!(
            rows[id], run_rows,
            "job {id}: identical runs, identical rows"
        );
    }

    // The same table, byte for byte, as on one SQLite node.
    let csv = body(&deployment.api(&format!("/jobs/{sweep}/samples.csv")));
    let summary = body(&deployment.api(&format!("/jobs/{sweep}/summary")));
    let (sqlite_csv, sqlite_summary) = on_one_sqlite_node(&sweep_body);
    assert_eq!(csv.lines().count(), 1 + 1000, "header and one row per run");
    assert!(
        csv == sqlite_csv,
        "the sweep's CSV differs from one SQLite node's"
    );
    assert!(
        summary == sqlite_summary,
        "the sweep's summary differs from one SQLite node's"
    );

    // The follower saw progress to 100% and the final state, with ids in order, whether or not
    // its socket was on the killed replica (then it resumed after its last id).
    let (events, code, connections) = follower.join();
    assert_eq!(code, Some(1000), "{connections} connections");
    let ids_seen: Vec<u64> = events.iter().filter_map(|e| e["id"].as_u64()).collect();
    assert!(
        ids_seen.windows(2).all(|w| w[0] < w[1]),
        "event ids in order across {connections} connections"
    );
    let done: Vec<u64> = events
        .iter()
        .filter(|e| e["type"] == "progress")
        .filter_map(|e| e["progress"]["done"].as_u64())
        .collect();
    assert_eq!(done.last(), Some(&SWEEP_RUNS), "progress to 100%");
    let last = events.last().expect("events");
    assert_eq!(last["job"]["state"], "succeeded", "{last}");
}
