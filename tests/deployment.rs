//! Replicas behind nginx on one PostgreSQL database, as docs/deploy.md deploys them, all real
//! processes on loopback (`deployment/harness.rs`: the cluster, N `grasplab serve`, nginx
//! with `deploy/nginx.conf`): jobs submitted through nginx to two replicas all succeed, each
//! once with its full result rows in the database; a job's events WebSocket works through
//! nginx to the end;
//! `/readyz` answers through nginx, turns 503 naming the database while PostgreSQL is down
//! under a running job, and the job and the service resume once it is back. Bounded: short runs, every wait with a limit.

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
#[expect(dead_code, reason = "these tests use only part of the cluster helper")]
mod postgres_cluster;
#[path = "common/server.rs"]
#[expect(dead_code, reason = "these tests use only part of the server helper")]
mod server;

use std::time::{Duration, Instant};

use harness::{Deployment, Follower, ResultRows, get, run_body};

/// A sweep of 6 short runs.
const SWEEP: &str = r#"{"sweep": {"preset": "fig7_shaping_90", "mode": "grid", "parameters": [
    {"path": "controller.gamma_s_deg", "values": [0, 30, 60, 90, 120, 140]},
    {"path": "duration_secs", "values": [0.3]}]}}"#;

/// The jobs a replica has run to `succeeded`, from its own `/metrics`, whose every sample
/// carries its `replica` label.
fn succeeded_on(deployment: &Deployment, k: usize) -> u64 {
    let (status, text) = get(&format!("{}/metrics", deployment.replica_url(k)));
    assert_eq!(status, 200, "{text}");
    let label = format!("{{replica=\"{}\"", deployment.replica_id(k));
    for line in text.lines().filter(|l| !l.starts_with('#')) {
        assert!(line.contains(&label), "replica {k}: {line}");
    }
    let count = format!("grasplab_job_run_seconds_count{label},state=\"succeeded\"}} ");
    text.lines()
        .find_map(|l| l.strip_prefix(count.as_str()))
        .map_or(0, |n| n.trim().parse().expect("a count"))
}

/// A gauge of the database's job counts as a replica's `/metrics` shows it.
fn jobs_in_state(deployment: &Deployment, k: usize, state: &str) -> u64 {
    let (_, text) = get(&format!("{}/metrics", deployment.replica_url(k)));
    let line = format!(
        "grasplab_jobs{{replica=\"{}\",state=\"{state}\"}} ",
        deployment.replica_id(k)
    );
    text.lines()
        .find_map(|l| l.strip_prefix(line.as_str()))
        .map_or_else(
            || panic!("no {line:?} in {text}"),
            |n| n.trim().parse().expect("a count"),
        )
}

#[test]
fn jobs_through_nginx_all_succeed_with_their_rows_once() {
    let Some(deployment) = Deployment::start("jobs", 2, &["--workers", "1"]) else {
        return;
    };
    let (status, body) = get(&format!("{}/readyz", deployment.nginx.url()));
    assert_eq!(
        (status, body.as_str()),
        (200, "ready\n"),
        "readyz through nginx"
    );
    let sweep = deployment.submit(SWEEP);
    let runs = deployment.submit_many(12, &run_body(0.5));
    let mut ids = runs.clone();
    ids.push(sweep.clone());
    deployment.wait_succeeded(&ids, Duration::from_secs(90));

    // Every job's rows are in the database, once: identical runs have identical row counts.
    let rows = deployment.result_rows();
    assert_eq!(rows.len(), ids.len());
    assert_eq!(
        rows[&sweep],
        ResultRows {
            samples: 0,
            sweep: 6
        }
    );
    let run_rows = rows[&runs[0]];
    assert!(run_rows.samples > 0 && run_rows.sweep == 0, "{run_rows:?}");
    for id in &runs {
        assert_eq!(rows[id], run_rows, "job {id}");
    }
    // nginx spread the jobs over both replicas, and each job ran once.
    let per_replica: Vec<u64> = (0..deployment.len())
        .map(|k| succeeded_on(&deployment, k))
        .collect();
    assert_eq!(per_replica.iter().sum::<u64>(), 13, "{per_replica:?}");
    assert!(per_replica.iter().all(|&n| n > 0), "{per_replica:?}");
    // The queue depth comes from the database: every replica shows all 13 jobs.
    for k in 0..deployment.len() {
        assert_eq!(
            jobs_in_state(&deployment, k, "succeeded"),
            13,
            "replica {k}"
        );
        assert_eq!(jobs_in_state(&deployment, k, "queued"), 0, "replica {k}");
    }
}

/// A job's events over WebSocket through nginx, to the end, whichever of the two replicas
/// runs the job and whichever the socket reaches.
#[test]
fn a_jobs_events_websocket_works_through_nginx() {
    let Some(deployment) = Deployment::start("events", 2, &["--workers", "1"]) else {
        return;
    };
    let sweep = deployment.submit(SWEEP);
    let follower = Follower::start(
        deployment.ws(&format!("/jobs/{sweep}/events")),
        Duration::from_mins(1),
    );
    deployment.wait_succeeded(std::slice::from_ref(&sweep), Duration::from_mins(1));
    // Progress up to every point, then the final state, then 1000.
    let (events, code, connections) = follower.join();
    assert_eq!((code, connections), (Some(1000), 1), "{events:?}");
    let last = events.last().expect("events");
    assert_eq!(
        (last["type"].as_str(), last["job"]["state"].as_str()),
        (Some("job"), Some("succeeded")),
        "{last}"
    );
    let done: Vec<u64> = events
        .iter()
        .filter(|e| e["type"] == "progress")
        .filter_map(|e| e["progress"]["done"].as_u64())
        .collect();
    assert_eq!(
        done.last(),
        Some(&6),
        "sweep progress through nginx: {events:?}"
    );
    assert!(done.windows(2).all(|w| w[0] < w[1]), "{done:?}");
    let ids: Vec<u64> = events.iter().filter_map(|e| e["id"].as_u64()).collect();
    assert!(
        ids.windows(2).all(|w| w[0] < w[1]),
        "event ids in order: {ids:?}"
    );
}

/// Polls `url` until it answers `status` (within `within`); the body.
fn wait_for_status(url: &str, status: u16, within: Duration) -> String {
    let deadline = Instant::now() + within;
    loop {
        let (got, body) = get(url);
        if got == status {
            return body;
        }
        assert!(
            Instant::now() < deadline,
            "{url}: {got} {body}, not {status} within {within:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn readyz_fails_while_the_database_is_down_and_the_service_comes_back() {
    let flags = [
        "--workers",
        "1",
        "--lease-ms",
        "2000",
        "--heartbeat-ms",
        "400",
    ];
    let Some(mut deployment) = Deployment::start("ready", 1, &flags) else {
        return;
    };
    let direct = format!("{}/readyz", deployment.replica_url(0));
    let through = format!("{}/readyz", deployment.nginx.url());
    // A long job, running when the database stops: 10 runs of 600 simulated seconds (about
    // 0.6 s each here), stopped after its first.
    let interrupted = deployment.submit(
        r#"{"sweep": {"preset": "fig7_shaping_90", "mode": "grid", "parameters": [
            {"path": "controller.gamma_s_deg", "from": 0, "to": 140, "steps": 10},
            {"path": "duration_secs", "values": [600]},
            {"path": "integrator", "values": [{"method": "dopri5", "rtol": 1e-8, "atol": 1e-10}]}]}}"#,
    );
    let deadline = Instant::now() + Duration::from_secs(30);
    while deployment.job(&interrupted)["progress"]["done"] == 0 {
        assert!(Instant::now() < deadline, "the long run did not start");
        std::thread::sleep(Duration::from_millis(50));
    }

    deployment.cluster.stop();
    let started = Instant::now();
    let (status, body) = get(&direct);
    assert!(
        started.elapsed() < Duration::from_secs(4),
        "readyz took {:?}",
        started.elapsed()
    );
    assert_eq!(status, 503, "{body}");
    let shown = format!("database {} does not answer", deployment.database);
    assert!(
        body.starts_with("not ready: ") && body.contains(&shown),
        "{body}"
    );
    let (status, body) = get(&through);
    assert_eq!(status, 503, "through nginx: {body}");
    // /healthz stays up: the process lives, only its database is away.
    assert_eq!(
        get(&format!("{}/healthz", deployment.replica_url(0))).0,
        200
    );

    deployment.cluster.restart();
    wait_for_status(&direct, 200, Duration::from_secs(15));
    assert_eq!(get(&through).0, 200, "through nginx");
    // The job that the outage interrupted (its heartbeat and its outcome could not be stored)
    // resumes once the database is back.
    deployment.wait_succeeded(&[interrupted], Duration::from_mins(1));
    let id = deployment.submit(&run_body(0.5));
    deployment.wait_succeeded(&[id], Duration::from_secs(30));
    // A replica killed and started again on its port serves again through nginx.
    deployment.kill(0);
    deployment.restart(0);
    let id = deployment.submit(&run_body(0.5));
    deployment.wait_succeeded(&[id], Duration::from_secs(30));
}

#[test]
fn retention_deletes_old_finished_jobs_on_any_replica_once() {
    let Some(mut deployment) =
        Deployment::start("retention", 2, &["--workers", "1", "--retention-days", "3"])
    else {
        return;
    };
    let ids = deployment.submit_many(3, &run_body(0.2));
    deployment.wait_succeeded(&ids, Duration::from_mins(1));
    // Two of them finished long ago, as the database sees it.
    let aged = deployment
        .cluster
        .client(deployment.database_name())
        .execute(
            "UPDATE jobs SET finished_at = '2026-01-01T00:00:00.000Z' WHERE id = $1 OR id = $2",
            &[&ids[0], &ids[1]],
        )
        .expect("age two jobs");
    assert_eq!(aged, 2);
    // Both replicas start again and run a pass at start, at about the same time.
    deployment.kill(0);
    deployment.kill(1);
    deployment.restart(0);
    deployment.restart(1);
    let deadline = Instant::now() + Duration::from_secs(10);
    while deployment.result_rows().len() > 1 {
        assert!(Instant::now() < deadline, "{:?}", deployment.result_rows());
        std::thread::sleep(Duration::from_millis(100));
    }
    let rows = deployment.result_rows();
    assert!(
        rows.contains_key(&ids[2]) && rows[&ids[2]].samples > 0,
        "{rows:?}"
    );
    for id in &ids[..2] {
        let (status, body) = get(&deployment.api(&format!("/jobs/{id}")));
        assert_eq!(status, 404, "{id}: {body}");
    }
    assert_eq!(deployment.job(&ids[2])["state"], "succeeded");
    let events: i64 = deployment
        .cluster
        .client(deployment.database_name())
        .query_one("SELECT COUNT(DISTINCT job_seq) FROM job_events", &[])
        .expect("events")
        .get(0);
    assert_eq!(events, 1, "only the kept job has events left");
}
