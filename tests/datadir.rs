//! A data folder written by an older `grasplab serve` still opens and serves its jobs: the real
//! server on a copy of `tests/data/datadir-v1` (schema 1, results as CSV text; converted when
//! the server opens it) answers what the binary that wrote it answered, saved in
//! `tests/data/datadir-v1-responses` — the same jobs in the same states, the same summaries,
//! and the same samples (CSV lines byte for byte, JSON numbers bit for bit; column keys through
//! `current_key`).

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;
#[path = "common/server.rs"]
#[expect(dead_code, reason = "these tests use only part of the server helper")]
mod server;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::{TempDir, repo};
use grasplab::service::store::{JobKind, SCHEMA_VERSION, current_key};
use serde_json::Value;
use server::Server;
use sim_core::columns::Renamed;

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

fn fixture() -> PathBuf {
    repo().join("tests/data/datadir-v1")
}

/// A saved answer of the binary that wrote the fixture.
fn saved(name: &str) -> String {
    let path = repo().join("tests/data/datadir-v1-responses").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A copy of the fixture folder (the committed one is never opened).
fn copy_fixture(to: &Path) {
    std::fs::create_dir_all(to).expect("create the copy");
    for entry in std::fs::read_dir(fixture()).expect("the fixture folder") {
        let entry = entry.expect("entry");
        std::fs::copy(entry.path(), to.join(entry.file_name())).expect("copy");
    }
}

/// Two JSON rows hold the same values: numbers bit for bit (as `f64`: an old sweep row's
/// `0.0` index is the integer `0` now) once the old one is multiplied by its column's factor
/// (a sweep's degrees become radians), everything else equal.
fn assert_same_row(served: &Value, saved: &Value, renamed: &[Renamed], what: &str) {
    let (served, saved) = (
        served.as_array().expect("a row"),
        saved.as_array().expect("a row"),
    );
    assert_eq!(served.len(), saved.len(), "{what}");
    for (k, ((a, b), r)) in served.iter().zip(saved).zip(renamed).enumerate() {
        match (a.as_f64(), b.as_f64()) {
            (Some(a), Some(b)) => assert_eq!(
                a.to_bits(),
                (b * r.factor).to_bits(),
                "{what}, cell {k} ({})",
                r.key
            ),
            _ => assert_eq!(a, b, "{what}, cell {k}"),
        }
    }
}

/// Every fixture job is listed as it was, and each of its result endpoints answers what the
/// old binary answered.
fn assert_serves_the_saved_answers(server: &Server) {
    let (status, jobs) = get(&server.api("/jobs"));
    assert_eq!(status, 200, "{jobs}");
    assert_eq!(json(&jobs), json(&saved("jobs.json")), "the job list");
    let ids = json(&saved("ids.json"));
    let statuses = saved("statuses.txt");
    for line in statuses.lines() {
        let [role, endpoint, code] = line.split(' ').collect::<Vec<_>>()[..] else {
            panic!("statuses.txt: {line:?}")
        };
        let id = ids[role].as_str().expect("id");
        let (status, job) = get(&server.api(&format!("/jobs/{id}")));
        assert_eq!(status, 200);
        assert_eq!(
            json(&job),
            json(&saved(&format!("{role}.job.json"))),
            "{role}"
        );
        let (status, body) = get(&server.api(&format!("/jobs/{id}/{endpoint}")));
        let what = format!("{role} {endpoint}");
        assert_eq!(status.to_string(), code, "{what}: {body}");
        let file = format!("{role}.{}", endpoint.replace("summary", "summary.json"));
        let old = saved(&file);
        let kind = if json(&job)["kind"] == "sweep" {
            JobKind::Sweep
        } else {
            JobKind::Run
        };
        let renamed = |keys: Vec<String>| -> Vec<Renamed> {
            keys.iter().map(|k| current_key(kind, k)).collect()
        };
        let keys = |r: &[Renamed]| r.iter().map(|r| r.key.clone()).collect::<Vec<_>>();
        match (status, endpoint) {
            (200, "summary") if kind == JobKind::Run => {
                assert_eq!(body, old, "{what}: the JSON text as stored");
            }
            (200, "summary") => {
                let (served, old) = (json(&body), json(&old));
                assert_eq!(served["parameters"], old["parameters"], "{what}");
                let runs = served["runs"].as_array().expect("runs");
                let old_runs = old["runs"].as_array().expect("runs");
                assert_eq!(runs.len(), old_runs.len(), "{what}: runs");
                for (run, old) in runs.iter().zip(old_runs) {
                    let old = old.as_object().expect("a run");
                    assert_eq!(run.as_object().expect("a run").len(), old.len(), "{what}");
                    for (k, v) in old {
                        let r = current_key(kind, k);
                        let want = match v.as_f64() {
                            Some(x) if r.factor != 1.0 => Value::from(x * r.factor),
                            _ => v.clone(),
                        };
                        assert_eq!(run[&r.key], want, "{what}: {k} → {}", r.key);
                    }
                }
            }
            (200, "samples.csv") => {
                let (mut served, mut old) = (body.lines(), old.lines());
                let header = |lines: &mut std::str::Lines<'_>| {
                    lines
                        .next()
                        .expect("a header")
                        .split(',')
                        .map(str::to_owned)
                        .collect::<Vec<_>>()
                };
                let old_keys = renamed(header(&mut old));
                assert_eq!(
                    header(&mut served),
                    keys(&old_keys),
                    "{what}: the column keys"
                );
                let (served, old): (Vec<&str>, Vec<&str>) = (served.collect(), old.collect());
                assert!(!served.is_empty(), "{what}: rows");
                if kind == JobKind::Run {
                    assert_eq!(served, old, "{what}: each row, byte for byte");
                } else {
                    assert_eq!(served.len(), old.len(), "{what}: rows");
                }
                assert!(body.ends_with('\n'));
            }
            (200, "samples.json") => {
                let (served, old) = (json(&body), json(&old));
                let old_keys = renamed(
                    old["columns"]
                        .as_array()
                        .expect("columns")
                        .iter()
                        .map(|k| k.as_str().expect("a key").to_owned())
                        .collect(),
                );
                assert_eq!(
                    served["columns"],
                    Value::from(keys(&old_keys)),
                    "{what}: the column keys"
                );
                let (served, old) = (
                    served["rows"].as_array().expect("rows"),
                    old["rows"].as_array().expect("rows"),
                );
                assert_eq!(served.len(), old.len(), "{what}: rows");
                for (k, (a, b)) in served.iter().zip(old).enumerate() {
                    assert_same_row(a, b, &old_keys, &format!("{what}, row {k}"));
                }
            }
            _ => assert_eq!(json(&body), json(&old), "{what}: the refusal"),
        }
    }
}

#[test]
fn a_data_folder_of_the_older_binary_opens_and_serves_its_jobs() {
    let dir = TempDir::new("datadir-v1");
    let data = dir.path().join("data");
    copy_fixture(&data);
    let version = |data: &Path| -> i64 {
        rusqlite::Connection::open(data.join("grasplab.sqlite3"))
            .and_then(|c| c.query_row("PRAGMA user_version", [], |r| r.get(0)))
            .expect("the schema version")
    };
    assert_eq!(version(&data), 0, "schema 1 left user_version at 0");
    let server = Server::start(&data, &["--workers", "1"]);
    assert_serves_the_saved_answers(&server);
    assert!(server.terminate().success(), "graceful exit");
    assert_eq!(version(&data), SCHEMA_VERSION, "converted");

    // Converted once: the next start opens it as it is, and serves the same.
    let server = Server::start(&data, &["--workers", "1"]);
    assert_serves_the_saved_answers(&server);
    assert!(server.terminate().success(), "graceful exit");
}
