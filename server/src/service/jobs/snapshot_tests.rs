//! JSON snapshots (insta) of every job event kind: `job` (ids and times redacted), a run's
//! `samples` as sent and its `progress` as logged, a sweep's `progress` with its row.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64};

use serde_json::{Value, json};
use sim_core::scenario::presets;

use super::events::JobEvent;
use super::execute::{Active, Outcome, commit_chunk, execute_chunk, execute_run};
use super::view::Job;
use crate::service::store::{JobKind, JobStore, NewJob, SqliteStore};

fn value(text: &str) -> Value {
    serde_json::from_str(text).expect("JSON")
}

/// The events a job sends to a subscriber while it executes, and those it logs.
fn events_of(
    kind: JobKind,
    spec: &str,
    total: u64,
    run: impl FnOnce(&Active, &dyn JobStore),
) -> (Vec<Value>, Vec<Value>) {
    let store = Arc::new(SqliteStore::in_memory().expect("a store"));
    store
        .insert(&NewJob {
            id: "j".into(),
            kind,
            spec: spec.into(),
            content_hash: "h".into(),
            idempotency_key: None,
            total,
            created_at: "t".into(),
        })
        .expect("a job");
    let active = Active::new(Arc::clone(&store) as Arc<dyn JobStore>, "j");
    let mut rx = active.events.subscribe();
    run(&active, store.as_ref());
    let mut sent = Vec::new();
    while let Ok(event) = rx.try_recv() {
        sent.push(value(&event.text));
    }
    let logged = store.events_after("j", 0, 1000).expect("the log");
    let logged: Vec<Value> = logged.iter().map(|e| value(&e.text)).collect();
    let ids = |events: &[Value]| -> Vec<u64> {
        events
            .iter()
            .map(|e| e["id"].as_u64().expect("an id"))
            .collect()
    };
    assert_eq!(
        ids(&sent),
        ids(&logged),
        "each event sent is logged, with its id"
    );
    assert_eq!(ids(&logged), (1..=logged.len() as u64).collect::<Vec<_>>());
    (sent, logged)
}

#[test]
fn job_state() {
    let job: Job = serde_json::from_value(json!({
        "id": "3f2a9c0e5b7d41e8a6c4f1b2d3e4f5a6",
        "kind": "run",
        "state": "running",
        "progress": {"done": 120, "total": 500, "unit": "samples"},
        "created_at": "2026-12-18T12:00:00.123Z",
        "started_at": "2026-12-18T12:00:00.456Z",
        "finished_at": null,
        "error": null,
        "content_hash": "fnv1a64:0123456789abcdef",
    }))
    .expect("a job");
    let event = JobEvent::state(7, &job);
    assert!(!event.is_final);
    insta::assert_json_snapshot!("job", value(&event.text), {
        ".job.id" => "[id]",
        ".job.created_at" => "[time]",
        ".job.started_at" => "[time]",
        ".job.content_hash" => "[hash]",
    });
}

#[test]
fn run_samples() {
    let mut sc = presets::get("fig7_shaping_90").expect("preset");
    sc.duration_secs = 0.004;
    sc.sample_interval_secs = 0.002;
    let spec = sc.to_json_pretty();
    let (sent, logged) = events_of(JobKind::Run, &spec, 1, |active, _| {
        let _ = execute_run(&spec, active);
    });
    let samples = sent
        .iter()
        .find(|e| e["type"] == "samples")
        .expect("a samples event");
    insta::assert_json_snapshot!("samples", samples);
    let progress = logged
        .iter()
        .find(|e| e["id"] == samples["id"])
        .expect("logged");
    insta::assert_json_snapshot!("run_progress", progress);
}

#[test]
fn sweep_progress() {
    let spec = r#"{"preset": "fig7_shaping_90", "parameters": [
        {"path": "duration_secs", "values": [0.01]},
        {"path": "controller.gamma_s_deg", "values": [0, 90]}], "mode": "grid"}"#;
    let (sent, logged) = events_of(JobKind::Sweep, spec, 2, |active, store| {
        let lease = super::QueueConfig::default().lease();
        let claim = store
            .claim(&lease, "t", 25)
            .expect("claim")
            .expect("a chunk");
        let span = claim.chunk.expect("a chunk");
        let (lost, done) = (AtomicBool::new(false), AtomicU64::new(0));
        let Outcome::Done(results) = execute_chunk(spec, span, active, &lost, &done) else {
            panic!("the chunk did not run");
        };
        let committed = commit_chunk(active, store, "j", (0, claim.fence), 2, "t", &results)
            .expect("commit")
            .expect("committed");
        assert!(committed.finished, "one chunk: the job succeeded with it");
    });
    assert_eq!(sent.len(), 2, "{sent:?}");
    assert_eq!(sent, logged, "a sweep's events are logged as sent");
    insta::assert_json_snapshot!("progress", sent[1]);
}
