//! JSON snapshots (insta) of every job event kind: `job` (ids and times redacted), a run's
//! `samples`, a sweep's `progress` with its row, `lagged`.

use serde_json::{Value, json};
use sim_core::scenario::presets;

use super::events::{JobEvent, JobEventMessage};
use super::execute::{Active, execute_run, execute_sweep};
use super::view::Job;

fn value(event: &JobEvent) -> Value {
    serde_json::from_str(&event.text).expect("JSON")
}

/// The events a job sends to a subscriber while it executes.
fn events_of(run: impl FnOnce(&Active)) -> Vec<Value> {
    let active = Active::new();
    let mut rx = active.events.subscribe();
    run(&active);
    let mut out = Vec::new();
    while let Ok(event) = rx.try_recv() {
        out.push(value(&event));
    }
    out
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
    let event = JobEvent::state(&job);
    assert!(!event.is_final);
    insta::assert_json_snapshot!("job", value(&event), {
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
    let events = events_of(|active| {
        let _ = execute_run(&spec, active);
    });
    let samples = events
        .iter()
        .find(|e| e["type"] == "samples")
        .expect("a samples event");
    insta::assert_json_snapshot!("samples", samples);
}

#[test]
fn sweep_progress() {
    let spec = r#"{"preset": "fig7_shaping_90", "parameters": [
        {"path": "duration_secs", "values": [0.01]},
        {"path": "controller.gamma_s_deg", "values": [0, 90]}], "mode": "grid"}"#;
    let events = events_of(|active| {
        let _ = execute_sweep(spec, active);
    });
    assert_eq!(events.len(), 2, "{events:?}");
    insta::assert_json_snapshot!("progress", events[1]);
}

#[test]
fn lagged() {
    let text = JobEventMessage::Lagged { missed: 3 }.to_text();
    let v: Value = serde_json::from_str(&text).expect("JSON");
    insta::assert_json_snapshot!("lagged", v);
}
