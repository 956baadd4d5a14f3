//! A sweep's chunks across replicas: a sweep of 40 runs in chunks of 5 submitted to one of two
//! replicas runs on both, succeeds once, and its `samples.csv` (the result table) (and summary) is byte for byte
//! that of the same sweep run as one chunk on one SQLite node; with one replica killed
//! (`kill -9`) mid-sweep, its chunk is claimed again after its lease by the other, and the
//! table is still the same, every run once in the database.

use std::time::{Duration, Instant};

use common::TempDir;
use postgres_cluster::Cluster;
use server::Server;

use super::{QUEUE, common, get, json, metric, postgres_cluster, replica_with, server, submit};
use super::{sweep_body, wait_for_state};

/// Runs and runs per chunk of the sweep here.
const RUNS: usize = 40;
const CHUNK: &str = "5";
/// [`RUNS`] as the database counts rows.
const ROWS: i64 = 40;

/// A sweep's chunks as stored: `(owner, state, fence)` each, in chunk order.
type Chunks = Vec<(String, String, i64)>;

/// The sweep's `samples.csv` (the result table) and summary on one SQLite node (one worker, one chunk).
fn single_node(dir: &TempDir, body: &str) -> (String, String) {
    let node = Server::start(
        &dir.path().join("single"),
        &["--workers", "1", "--sweep-chunk-runs", "1000"],
    );
    let id = submit(&node, body);
    wait_for_state(&node, &id, "succeeded", Duration::from_mins(2));
    let csv = get(&node.api(&format!("/jobs/{id}/samples.csv")));
    let summary = get(&node.api(&format!("/jobs/{id}/summary")));
    assert_eq!((csv.0, summary.0), (200, 200));
    assert!(node.terminate().success());
    (csv.1, summary.1)
}

/// A replica with chunks of [`CHUNK`] runs.
fn chunked(dir: &TempDir, name: &str, url: &str) -> Server {
    replica_with(dir, name, url, &QUEUE, &["--sweep-chunk-runs", CHUNK])
}

/// The sweep's chunks as the database has them: `(owner, state, fence)` in chunk order, and
/// its rows' count and distinct run indexes.
fn stored(cluster: &Cluster, db: &str, id: &str) -> (Chunks, (i64, i64)) {
    let mut client = cluster.client(db);
    let chunks = client
        .query(
            "SELECT COALESCE(c.lease_owner, ''), c.state, c.fence FROM sweep_chunks c JOIN jobs j \
             ON j.seq = c.job_seq WHERE j.id = $1 ORDER BY c.idx",
            &[&id],
        )
        .expect("chunks")
        .iter()
        .map(|r| (r.get(0), r.get(1), r.get(2)))
        .collect();
    let rows = client
        .query_one(
            "SELECT COUNT(*), COUNT(DISTINCT r.idx) FROM sweep_rows r JOIN jobs j \
             ON j.seq = r.job_seq WHERE j.id = $1",
            &[&id],
        )
        .expect("rows");
    (chunks, (rows.get(0), rows.get(1)))
}

/// The job's logged progress events' `done`, in log order.
fn logged_progress(server: &Server, id: &str) -> Vec<u64> {
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let (events, code) = runtime.block_on(super::follow(
        server.ws(&format!("/jobs/{id}/events?after=0")),
    ));
    assert_eq!(code, Some(1000));
    events
        .iter()
        .filter(|e| e["type"] == "progress")
        .filter_map(|e| e["progress"]["done"].as_u64())
        .collect()
}

#[test]
fn a_sweeps_chunks_run_on_both_replicas_and_its_table_is_one_nodes() {
    let Some(cluster) = Cluster::start("replicas-chunks") else {
        return;
    };
    let url = cluster.create_database("chunks");
    let dir = TempDir::new("replicas-chunks");
    let body = sweep_body(RUNS);
    let (csv, summary) = single_node(&dir, &body);
    assert_eq!(
        csv.lines().count(),
        RUNS + 1,
        "a header and one line per run"
    );

    let (a, b) = (chunked(&dir, "a", &url), chunked(&dir, "b", &url));
    let id = submit(&a, &body);
    let job = wait_for_state(&b, &id, "succeeded", Duration::from_mins(2));
    assert_eq!(job["progress"]["done"], RUNS, "{job}");
    for r in [&a, &b] {
        assert_eq!(
            get(&r.api(&format!("/jobs/{id}/samples.csv"))),
            (200, csv.clone()),
            "byte for byte one node's table"
        );
        assert_eq!(
            get(&r.api(&format!("/jobs/{id}/summary"))),
            (200, summary.clone())
        );
    }
    let (chunks, rows) = stored(&cluster, "chunks", &id);
    assert_eq!(chunks.len(), RUNS / 5);
    assert!(
        chunks
            .iter()
            .all(|(_, state, fence)| state == "done" && *fence == 1)
    );
    for name in ["a", "b"] {
        assert!(
            chunks.iter().any(|(owner, _, _)| owner == name),
            "replica {name} ran chunks: {chunks:?}"
        );
    }
    assert_eq!(rows, (ROWS, ROWS), "every run once");
    assert_eq!(
        logged_progress(&b, &id),
        (1..=RUNS as u64).collect::<Vec<_>>(),
        "the log counts every run once, in order, over both replicas' chunks"
    );
    let succeeded = cluster
        .client("chunks")
        .query_one(
            "SELECT COUNT(*) FROM job_events e JOIN jobs j ON j.seq = e.job_seq \
             WHERE j.id = $1 AND e.is_final",
            &[&id],
        )
        .expect("final events");
    assert_eq!(succeeded.get::<_, i64>(0), 1, "the job succeeded once");
    assert!(a.terminate().success() && b.terminate().success());
}

#[test]
fn a_replica_killed_mid_sweep_has_its_chunk_claimed_again_and_the_table_is_the_same() {
    let Some(cluster) = Cluster::start("replicas-chunks-kill") else {
        return;
    };
    let url = cluster.create_database("chunkskill");
    let dir = TempDir::new("replicas-chunks-kill");
    let body = sweep_body(RUNS);
    let (csv, summary) = single_node(&dir, &body);

    let (a, b) = (chunked(&dir, "a", &url), chunked(&dir, "b", &url));
    let id = submit(&a, &body);
    // Killed once both replicas have done some chunks, well before the end.
    let deadline = Instant::now() + Duration::from_mins(1);
    loop {
        let (chunks, _) = stored(&cluster, "chunkskill", &id);
        let done_by = |name: &str| {
            chunks
                .iter()
                .any(|(owner, state, _)| owner == name && state == "done")
        };
        if done_by("a") && done_by("b") {
            break;
        }
        assert!(Instant::now() < deadline, "{chunks:?}");
        std::thread::sleep(Duration::from_millis(20));
    }
    a.crash();
    let killed = Instant::now();
    let job = wait_for_state(&b, &id, "succeeded", Duration::from_mins(2));
    assert_eq!(job["progress"]["done"], RUNS, "{job}");
    assert!(killed.elapsed() > Duration::from_secs(1), "after the lease");
    assert!(
        metric(&b, "grasplab_lease_expiries_total") >= 1.0,
        "the killed replica's chunk was claimed again after its lease"
    );
    assert_eq!(
        get(&b.api(&format!("/jobs/{id}/samples.csv"))),
        (200, csv),
        "byte for byte one node's table"
    );
    assert_eq!(get(&b.api(&format!("/jobs/{id}/summary"))), (200, summary));
    let (chunks, rows) = stored(&cluster, "chunkskill", &id);
    assert!(
        chunks.iter().all(|(_, state, _)| state == "done"),
        "{chunks:?}"
    );
    assert!(
        chunks
            .iter()
            .any(|(owner, _, fence)| owner == "b" && *fence == 2),
        "a chunk claimed twice, done by B: {chunks:?}"
    );
    assert_eq!(rows, (ROWS, ROWS), "no run twice, none lost");
    assert_eq!(
        logged_progress(&b, &id),
        (1..=RUNS as u64).collect::<Vec<_>>(),
        "every run counted once"
    );
    let json_summary = json(&get(&b.api(&format!("/jobs/{id}/summary"))).1);
    assert_eq!(json_summary["runs"].as_array().map(Vec::len), Some(RUNS));
    assert!(b.terminate().success());
}
