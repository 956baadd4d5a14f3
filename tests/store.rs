//! The one store test suite: every check below runs against both stores, the embedded SQLite
//! store (a fresh file each) and the PostgreSQL store (a fresh database each, on a throw-away
//! cluster of this test's own: tests/common/postgres.rs). Every `JobStore` method is covered:
//! a job's life and its results round trip bit for bit, idempotency keys (also inserted at once
//! from several threads), list paging, counts, cancel, requeue, recovery, delete, failures, and
//! each job's event log (numbered from 1, read after an id, appended from several threads at
//! once without a gap, deleted with the job), and sweep chunks (`store/chunks.rs`).
//! Then what replicas sharing one PostgreSQL database rely on: two stores over it claim every
//! job exactly once and agree on idempotency keys; a start-up gives back only its own
//! replica's jobs and sweep chunks there (and every running job and chunk on SQLite, one
//! node's store, which keeps a sweep's done chunks). Then the
//! migrations of both stores: two stores opening one database at once migrate it
//! once, and a database newer than the binary is refused. Last, `grasplab serve --database`:
//! a bad or unreachable database stops it at once with a clear message, and a server on
//! PostgreSQL runs jobs through the REST API whose results read back, also from another server
//! on the same database, the same as a server on SQLite serves them.

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

#[path = "store/chunks.rs"]
mod chunks;
#[expect(dead_code, reason = "these tests use only part of the shared helpers")]
mod common;
#[path = "common/postgres.rs"]
#[expect(dead_code, reason = "these tests use only part of the cluster helper")]
mod postgres_cluster;
#[path = "common/server.rs"]
#[expect(dead_code, reason = "these tests use only part of the server helper")]
mod server;
#[path = "store/suite.rs"]
mod suite;

use std::process::Command;
use std::sync::{Arc, Barrier};
use std::time::{Duration, Instant};

use common::TempDir;
use grasplab::service::store::{
    Claim, Inserted, JobState, JobStore, Lease, MIGRATION_HISTORY, MIGRATION_VERSION,
    PostgresStore, SqliteStore, StoreError,
};
use postgres_cluster::Cluster;
use serde_json::Value;
use server::{BIN, Server};

#[test]
fn the_sqlite_store_passes_the_store_suite() {
    for (name, check) in suite::CHECKS.iter().chain(&chunks::CHECKS) {
        let dir = TempDir::new(&format!("suite-{name}"));
        let store = SqliteStore::open(dir.path()).expect("open");
        eprintln!("sqlite: {name}");
        check(&store);
    }
}

#[test]
fn the_postgres_store_passes_the_store_suite() {
    let Some(cluster) = Cluster::start("suite") else {
        return;
    };
    for (name, check) in suite::CHECKS.iter().chain(&chunks::CHECKS) {
        let url = cluster.create_database(name);
        let store = PostgresStore::connect(&url).expect("connect");
        eprintln!("postgres: {name}");
        check(&store);
    }
}

#[test]
fn two_postgres_stores_over_one_database_claim_every_job_once_and_share_idempotency_keys() {
    let Some(cluster) = Cluster::start("replicas") else {
        return;
    };
    let url = cluster.create_database("replicas");
    let stores: Vec<PostgresStore> = (0..2)
        .map(|_| PostgresStore::connect(&url).expect("connect"))
        .collect();
    let n = 200;
    for k in 0..n {
        stores[k % 2]
            .insert(&suite::new_job(&format!("j{k:03}"), None))
            .expect("insert");
    }
    let barrier = Barrier::new(8);
    let claimed: Vec<Claim> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8)
            .map(|t| {
                let (store, barrier) = (&stores[t % 2], &barrier);
                s.spawn(move || {
                    let lease = suite::lease_of(&format!("replica-{t}"), 60_000);
                    barrier.wait();
                    let mut mine = Vec::new();
                    while let Some(c) = store.claim(&lease, "t", suite::CHUNK_RUNS).expect("claim")
                    {
                        mine.push(c);
                    }
                    mine
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("thread"))
            .collect()
    });
    let mut ids: Vec<&str> = claimed.iter().map(|c| c.id.as_str()).collect();
    ids.sort_unstable();
    ids.dedup();
    assert_eq!(
        (claimed.len(), ids.len()),
        (n, n),
        "every job claimed exactly once"
    );
    // One idempotency key sent to both stores at once: one job.
    let barrier = Barrier::new(2);
    let inserted: Vec<Inserted> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|k| {
                let (store, barrier) = (&stores[k], &barrier);
                s.spawn(move || {
                    barrier.wait();
                    store
                        .insert(&suite::new_job(&format!("key{k}"), Some("same")))
                        .expect("insert")
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("thread"))
            .collect()
    });
    let ids: Vec<&str> = inserted
        .iter()
        .map(|i| match i {
            Inserted::New(j) | Inserted::Existing(j) => j.id.as_str(),
        })
        .collect();
    assert_eq!(ids[0], ids[1], "both answer the one job");
    assert_eq!(
        inserted
            .iter()
            .filter(|i| matches!(i, Inserted::New(_)))
            .count(),
        1
    );
}

#[test]
fn a_postgres_start_gives_back_its_own_replicas_jobs_and_leases_those_from_before_leases() {
    let Some(cluster) = Cluster::start("recover") else {
        return;
    };
    let url = cluster.create_database("recover");
    let store = PostgresStore::connect(&url).expect("connect");
    for id in ["mine", "theirs", "old"] {
        store.insert(&suite::new_job(id, None)).expect("insert");
    }
    let (mine, theirs) = (suite::lease(), suite::lease_of("replica-b", 60_000));
    store.start("mine", &mine, "t").expect("start");
    store.start("theirs", &theirs, "t").expect("start");
    // A job that a binary from before leases runs: running, no lease.
    cluster
        .client("recover")
        .execute(
            "UPDATE jobs SET state = 'running', fence = 1 WHERE id = 'old'",
            &[],
        )
        .expect("an old binary's start");
    assert!(
        store
            .claim(&theirs, "t", suite::CHUNK_RUNS)
            .expect("claim")
            .is_none(),
        "a job without a lease is not claimed"
    );
    let restarted = suite::lease_of("replica-a", 50);
    assert_eq!(store.recover(&restarted).expect("recover"), 1);
    let state = |id: &str| store.get(id).expect("get").expect("job").state;
    assert_eq!(
        (state("mine"), state("theirs"), state("old")),
        (JobState::Queued, JobState::Running, JobState::Running),
        "only this replica's own job goes back; another's keeps its lease"
    );
    let claimed = store
        .claim(&theirs, "t", suite::CHUNK_RUNS)
        .expect("claim")
        .expect("mine");
    assert_eq!(claimed.id, "mine");
    std::thread::sleep(Duration::from_millis(100));
    let claimed = store
        .claim(&theirs, "t", suite::CHUNK_RUNS)
        .expect("claim")
        .expect("the old binary's job, its lease ended");
    assert_eq!(
        (claimed.id.as_str(), claimed.fence, claimed.expired),
        ("old", 2, true)
    );
}

#[test]
fn a_sqlite_start_gives_back_every_running_job() {
    let dir = TempDir::new("recover-sqlite");
    let store = SqliteStore::open(dir.path()).expect("open");
    for id in ["mine", "theirs"] {
        store.insert(&suite::new_job(id, None)).expect("insert");
    }
    store.start("mine", &suite::lease(), "t").expect("start");
    store
        .start("theirs", &suite::lease_of("replica-b", 60_000), "t")
        .expect("start");
    assert_eq!(
        store.recover(&suite::lease()).expect("recover"),
        2,
        "one node's store: whatever ran is gone"
    );
    assert_eq!(
        store.count_by_state().expect("counts")[0],
        (JobState::Queued, 2)
    );
}

/// A sweep `s` of 6 runs in chunks of 2: chunk 0 done, chunk 1 running under `lease`,
/// chunk 2 queued.
fn half_done_sweep(store: &dyn JobStore, lease: &Lease) {
    chunks::sweep(store, "s", 6);
    let first = store
        .claim(&suite::lease(), "t", 2)
        .expect("claim")
        .expect("chunk 0");
    let span = first.chunk.expect("a chunk");
    assert!(chunks::commit(store, "s", span, first.fence).is_some());
    let running = store.claim(lease, "t", 2).expect("claim").expect("chunk 1");
    assert_eq!(running.chunk.map(|c| c.index), Some(1));
}

/// Claims the next chunk and commits it; its index.
fn claim_and_commit(store: &dyn JobStore) -> u64 {
    let claim = store
        .claim(&suite::lease(), "t", 2)
        .expect("claim")
        .expect("a chunk");
    let span = claim.chunk.expect("a chunk");
    assert!(chunks::commit(store, "s", span, claim.fence).is_some());
    span.index
}

#[test]
fn a_sqlite_start_gives_back_running_chunks_and_keeps_the_done_ones() {
    let dir = TempDir::new("recover-sqlite-chunks");
    let store = SqliteStore::open(dir.path()).expect("open");
    half_done_sweep(&store, &suite::lease_of("replica-b", 60_000));
    assert_eq!(
        store.recover(&suite::lease()).expect("recover"),
        1,
        "chunk 1"
    );
    let job = store.get("s").expect("get").expect("job");
    assert_eq!(
        (job.state, job.progress),
        (JobState::Running, (2, 6)),
        "chunk 0 kept"
    );
    assert_eq!([claim_and_commit(&store), claim_and_commit(&store)], [1, 2]);
    assert_eq!(
        store.get("s").expect("get").expect("job").state,
        JobState::Succeeded
    );
}

#[test]
fn a_postgres_start_gives_back_its_own_replicas_chunks_only() {
    let Some(cluster) = Cluster::start("recover-chunks") else {
        return;
    };
    let url = cluster.create_database("recoverchunks");
    let store = PostgresStore::connect(&url).expect("connect");
    let theirs = suite::lease_of("replica-b", 60_000);
    half_done_sweep(&store, &theirs);
    assert_eq!(store.recover(&suite::lease()).expect("recover"), 0);
    assert_eq!(
        claim_and_commit(&store),
        2,
        "another replica's chunk keeps its lease"
    );
    assert!(
        store
            .claim(&suite::lease(), "t", 2)
            .expect("claim")
            .is_none()
    );
    assert_eq!(
        store.recover(&theirs).expect("recover"),
        1,
        "its own, at its restart"
    );
    assert_eq!(claim_and_commit(&store), 1);
    let job = store.get("s").expect("get").expect("job");
    assert_eq!((job.state, job.progress), (JobState::Succeeded, (6, 6)));
}

/// Opens two stores at once (from two threads released together); both must succeed.
fn open_twice<S: JobStore + 'static>(
    open: impl Fn() -> Result<S, StoreError> + Send + Sync + 'static,
) -> (S, S) {
    let open = Arc::new(open);
    let barrier = Arc::new(Barrier::new(2));
    let threads: Vec<_> = (0..2)
        .map(|_| {
            let (open, barrier) = (Arc::clone(&open), Arc::clone(&barrier));
            std::thread::spawn(move || {
                barrier.wait();
                open()
            })
        })
        .collect();
    let mut stores = threads.into_iter().map(|t| {
        t.join()
            .expect("thread")
            .unwrap_or_else(|e| panic!("a store opening at the same time failed: {e}"))
    });
    let a = stores.next().expect("first");
    let b = stores.next().expect("second");
    (a, b)
}

/// Both stores see one database: a job one inserts, the other reads.
fn assert_shared(a: &dyn JobStore, b: &dyn JobStore) {
    a.insert(&suite::new_job("shared", None)).expect("insert");
    assert_eq!(b.get("shared").expect("get").expect("the job").id, "shared");
}

#[test]
fn two_sqlite_stores_opening_one_file_at_once_migrate_it_once() {
    for round in 0..5 {
        let dir = TempDir::new(&format!("migrate-once-{round}"));
        let file = dir.path().join("jobs.sqlite3");
        let opened = file.clone();
        let (a, b) = open_twice(move || SqliteStore::open_file(&opened));
        assert_shared(&a, &b);
        drop((a, b));
        let conn = rusqlite::Connection::open(&file).expect("open");
        let versions: Vec<i64> = conn
            .prepare(&format!(
                "SELECT version FROM {MIGRATION_HISTORY} ORDER BY version"
            ))
            .expect("history")
            .query_map([], |r| r.get(0))
            .expect("query")
            .collect::<Result<_, _>>()
            .expect("rows");
        assert_eq!(versions, (1..=MIGRATION_VERSION).collect::<Vec<_>>());
    }
}

#[test]
fn two_postgres_stores_opening_one_database_at_once_migrate_it_once() {
    let Some(cluster) = Cluster::start("migrate-once") else {
        return;
    };
    for round in 0..5 {
        let url = cluster.create_database(&format!("once_{round}"));
        let (a, b) = open_twice(move || PostgresStore::connect(&url));
        assert_shared(&a, &b);
        let versions: Vec<i64> = cluster
            .client(&format!("once_{round}"))
            .query(
                &format!("SELECT version::BIGINT FROM {MIGRATION_HISTORY} ORDER BY version"),
                &[],
            )
            .expect("history")
            .iter()
            .map(|r| r.get(0))
            .collect();
        assert_eq!(versions, (1..=MIGRATION_VERSION).collect::<Vec<_>>());
    }
}

/// The refusal of a database with migration `MIGRATION_VERSION + 1` applied.
fn assert_refused_as_newer(result: Result<impl JobStore, StoreError>, database: &str) {
    let Err(e) = result else {
        panic!("a database newer than the binary opened")
    };
    assert!(
        matches!(
            e,
            StoreError::MigrationTooNew { found, supported, .. }
                if found == MIGRATION_VERSION + 1 && supported == MIGRATION_VERSION
        ),
        "{e:?}"
    );
    let message = e.to_string();
    assert!(
        message.contains(&format!("migration version {}", MIGRATION_VERSION + 1))
            && message.contains(&format!("versions up to {MIGRATION_VERSION}"))
            && message.contains(database),
        "{message}"
    );
}

/// A history row of a migration this binary does not have (as refinery writes one).
fn newer_migration() -> String {
    format!(
        "INSERT INTO {MIGRATION_HISTORY} (version, name, applied_on, checksum) \
         VALUES ({}, 'from_the_future', '2030-01-01T00:00:00Z', '1')",
        MIGRATION_VERSION + 1
    )
}

#[test]
fn a_sqlite_database_newer_than_the_binary_is_refused_untouched() {
    let dir = TempDir::new("newer");
    let file = dir.path().join("jobs.sqlite3");
    drop(SqliteStore::open_file(&file).expect("open"));
    let conn = rusqlite::Connection::open(&file).expect("open");
    conn.execute_batch(&newer_migration()).expect("newer row");
    drop(conn);
    assert_refused_as_newer(SqliteStore::open_file(&file), "jobs.sqlite3");
    let conn = rusqlite::Connection::open(&file).expect("open");
    let rows: i64 = conn
        .query_row(
            &format!("SELECT COUNT(*) FROM {MIGRATION_HISTORY}"),
            [],
            |r| r.get(0),
        )
        .expect("count");
    assert_eq!(rows, MIGRATION_VERSION + 1, "the history is as it was");
}

#[test]
fn a_postgres_database_newer_than_the_binary_is_refused_untouched() {
    let Some(cluster) = Cluster::start("newer") else {
        return;
    };
    let url = cluster.create_database("newer");
    drop(PostgresStore::connect(&url).expect("connect"));
    let mut client = cluster.client("newer");
    client.batch_execute(&newer_migration()).expect("newer row");
    assert_refused_as_newer(PostgresStore::connect(&url), "/newer");
    let rows: i64 = client
        .query_one(&format!("SELECT COUNT(*) FROM {MIGRATION_HISTORY}"), &[])
        .expect("count")
        .get(0);
    assert_eq!(rows, MIGRATION_VERSION + 1, "the history is as it was");
}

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

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// Submits a job; its id.
fn submit(server: &Server, body: &str) -> String {
    let mut r = agent()
        .post(server.api("/jobs"))
        .header("content-type", "application/json")
        .send(body)
        .expect("request");
    let text = r.body_mut().read_to_string().expect("body");
    assert_eq!(r.status().as_u16(), 202, "{text}");
    json(&text)["id"].as_str().expect("id").to_owned()
}

/// Waits until the job has succeeded; its summary and its samples as CSV.
fn results(server: &Server, id: &str) -> (String, String) {
    let deadline = Instant::now() + Duration::from_mins(2);
    loop {
        let (status, text) = get(&server.api(&format!("/jobs/{id}")));
        assert_eq!(status, 200, "{text}");
        let job = json(&text);
        if job["state"] == "succeeded" {
            break;
        }
        assert!(
            !["failed", "canceled"].iter().any(|s| job["state"] == *s),
            "{job}"
        );
        assert!(Instant::now() < deadline, "job {id} still {}", job["state"]);
        std::thread::sleep(Duration::from_millis(50));
    }
    let (status, summary) = get(&server.api(&format!("/jobs/{id}/summary")));
    assert_eq!(status, 200, "{summary}");
    let (status, csv) = get(&server.api(&format!("/jobs/{id}/samples.csv")));
    assert_eq!(status, 200, "{csv}");
    (summary, csv)
}

/// `grasplab serve` with a database it cannot use: it must exit at once, with an error that
/// names the database without its password.
fn assert_refused(database_flag: Option<&str>, database_env: Option<&str>, says: &str) {
    let dir = TempDir::new("refused");
    let mut command = Command::new(BIN);
    command
        .args(["serve", "--addr", "127.0.0.1:0", "--data-dir"])
        .arg(dir.path())
        .env_remove("GRASPLAB_DATABASE_URL");
    if let Some(url) = database_flag {
        command.args(["--database", url]);
    }
    if let Some(url) = database_env {
        command.env("GRASPLAB_DATABASE_URL", url);
    }
    let started = Instant::now();
    let out = command.output().expect("run grasplab serve");
    let elapsed = started.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "it served: {stderr}");
    assert!(
        elapsed < Duration::from_secs(10),
        "took {elapsed:?} to fail: {stderr}"
    );
    assert!(stderr.contains(says), "{stderr}");
    assert!(
        !stderr.contains("hunter2"),
        "the password is shown: {stderr}"
    );
    assert!(
        !dir.path().join("grasplab.sqlite3").exists(),
        "no SQLite store was made instead"
    );
}

#[test]
fn serve_refuses_an_unknown_scheme_and_an_unreachable_database_at_once() {
    assert_refused(
        Some("mysql://root:hunter2@127.0.0.1/jobs"),
        None,
        "--database: job store: mysql://root:***@127.0.0.1/jobs: unknown scheme \"mysql\"",
    );
    // Nothing listens on a port just freed: the connection is refused at once.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let url = format!("postgres://grasplab:hunter2@127.0.0.1:{port}/jobs");
    let shown = format!("cannot connect to postgres://grasplab:***@127.0.0.1:{port}/jobs");
    assert_refused(Some(&url), None, &shown);
    assert_refused(None, Some(&url), &shown);
}

#[test]
fn serve_on_postgres_runs_jobs_whose_results_any_server_on_it_reads_back() {
    let Some(cluster) = Cluster::start("serve") else {
        return;
    };
    let url = cluster.create_database("serve");
    let (sqlite_dir, first_dir, second_dir) = (
        TempDir::new("serve-sqlite"),
        TempDir::new("serve-pg-1"),
        TempDir::new("serve-pg-2"),
    );
    let reference = Server::start(sqlite_dir.path(), &["--workers", "1"]);
    let first = Server::start(first_dir.path(), &["--workers", "1", "--database", &url]);
    let run = r#"{"preset": "fig7_shaping_90"}"#;
    let sweep = r#"{"sweep": {"preset": "fig7_shaping_90", "mode": "grid", "parameters": [
        {"path": "controller.gamma_s_deg", "values": [0, 90, 140]},
        {"path": "duration_secs", "values": [0.3]}]}}"#;
    let mut ids = Vec::new();
    for body in [run, sweep] {
        let want = results(&reference, &submit(&reference, body));
        let id = submit(&first, body);
        assert_eq!(
            results(&first, &id),
            want,
            "{body}: as the SQLite server serves it"
        );
        ids.push((id, want));
    }
    assert!(first.terminate().success(), "graceful exit");
    assert!(
        !first_dir.path().join("grasplab.sqlite3").exists(),
        "the jobs went to PostgreSQL, not to the data folder"
    );
    // Another server on the same database (another data folder) serves the same jobs.
    let second = Server::start(second_dir.path(), &["--database", &url]);
    for (id, want) in &ids {
        assert_eq!(
            &results(&second, id),
            want,
            "job {id} from the second server"
        );
    }
    let (_, list) = get(&second.api("/jobs"));
    assert_eq!(
        json(&list)["jobs"].as_array().map(Vec::len),
        Some(2),
        "{list}"
    );
    let jobs: i64 = cluster
        .client("serve")
        .query_one("SELECT COUNT(*) FROM jobs WHERE state = 'succeeded'", &[])
        .expect("count")
        .get(0);
    assert_eq!(jobs, 2, "both jobs are in the database, succeeded");
    assert!(second.terminate().success(), "graceful exit");
    drop(reference);
}
