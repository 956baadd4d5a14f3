//! End-to-end tests of `grasplab serve`: a real server process on a free loopback port, driven
//! over HTTP and WebSocket as a client would, and stopped (gracefully or with `kill -9`) by the
//! test. Results are checked against the `grasplab` command line on the same scenario.

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

mod common;
#[path = "common/server.rs"]
mod server;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{TempDir, repo};
use futures_util::{SinkExt as _, StreamExt as _};
use serde_json::Value;
use server::{BIN, Server};
use tokio_tungstenite::tungstenite::Message;

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_mins(1)))
        .build()
        .into()
}

/// `(status, body)` of a request.
fn send(req: ureq::RequestBuilder<ureq::typestate::WithBody>, body: &str) -> (u16, String) {
    let mut r = req
        .header("content-type", "application/json")
        .send(body)
        .expect("request");
    let status = r.status().as_u16();
    (status, r.body_mut().read_to_string().expect("body"))
}

fn get(url: &str) -> (u16, String) {
    let mut r = agent().get(url).call().expect("request");
    let status = r.status().as_u16();
    (status, r.body_mut().read_to_string().expect("body"))
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

fn submit(server: &Server, body: &str, token: Option<&str>) -> Value {
    let mut req = agent().post(server.api("/jobs"));
    if let Some(t) = token {
        req = req.header("authorization", &format!("Bearer {t}"));
    }
    let (status, text) = send(req, body);
    assert_eq!(status, 202, "{text}");
    json(&text)
}

fn wait_for_state(server: &Server, id: &str, states: &[&str], within: Duration) -> Value {
    let deadline = Instant::now() + within;
    loop {
        let (status, text) = get(&server.api(&format!("/jobs/{id}")));
        assert_eq!(status, 200, "{text}");
        let job = json(&text);
        if states.iter().any(|s| job["state"] == *s) {
            return job;
        }
        assert!(Instant::now() < deadline, "job {id} still {}", job["state"]);
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `grasplab` with `args`; its stdout.
fn cli(args: &[&str], cwd: &Path) -> String {
    let out = Command::new(BIN)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run grasplab");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8")
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_and_a_sweep_give_what_the_command_line_gives() {
    let dir = TempDir::new("run");
    // Sweeps in chunks of 2 runs: a sweep of 3 is assembled from two chunks.
    let server = Server::start(
        &dir.path().join("data"),
        &["--workers", "1", "--sweep-chunk-runs", "2"],
    );

    // Occupy the single worker, so the run below waits in the queue and its events are seen
    // from the start.
    let blocker = submit(&server, r#"{"preset": "fig3_shaping_140"}"#, None);
    let job = submit(&server, r#"{"preset": "fig7_shaping_90"}"#, None);
    let id = job["id"].as_str().expect("id").to_owned();
    let (mut ws, _) = tokio_tungstenite::connect_async(server.ws(&format!("/jobs/{id}/events")))
        .await
        .expect("events WebSocket");
    let mut kinds = Vec::new();
    let mut sample_rows = 0;
    let mut last_state = String::new();
    let mut closed = false;
    let deadline = tokio::time::Instant::now() + Duration::from_mins(1);
    while let Some(msg) = tokio::time::timeout_at(deadline, ws.next())
        .await
        .expect("events keep coming")
    {
        match msg.expect("message") {
            Message::Text(text) => {
                let event = json(&text);
                let kind = event["type"].as_str().expect("type").to_owned();
                if kind == "samples" {
                    sample_rows += event["rows"].as_array().expect("rows").len();
                    assert_eq!(event["columns"][0], "t_s");
                }
                if kind == "job" {
                    event["job"]["state"]
                        .as_str()
                        .expect("state")
                        .clone_into(&mut last_state);
                }
                kinds.push(kind);
            }
            Message::Close(frame) => {
                assert_eq!(frame.expect("close frame").code, 1000.into());
                closed = true;
                break;
            }
            _ => {}
        }
    }
    assert!(closed, "the stream closes after the final state");
    assert_eq!(
        kinds.first().map(String::as_str),
        Some("job"),
        "current state first"
    );
    assert_eq!(last_state, "succeeded");
    assert_eq!(sample_rows, 5001, "every sample streamed once");
    wait_for_state(
        &server,
        blocker["id"].as_str().expect("id"),
        &["succeeded"],
        Duration::from_secs(30),
    );

    // The summary and the samples are those of `grasplab run`.
    let (status, summary) = get(&server.api(&format!("/jobs/{id}/summary")));
    assert_eq!(status, 200);
    let expected = cli(
        &["run", "fig7_shaping_90", "--json", "--out", "cli"],
        dir.path(),
    );
    assert_eq!(json(&summary), json(&expected));
    let (status, csv) = get(&server.api(&format!("/jobs/{id}/samples.csv")));
    assert_eq!(status, 200);
    let cli_csv = std::fs::read_to_string(dir.path().join("cli/samples.csv")).expect("cli csv");
    assert!(
        csv == cli_csv,
        "samples.csv is byte-identical to grasplab run --out"
    );
    let (_, samples) = get(&server.api(&format!("/jobs/{id}/samples.json")));
    let samples = json(&samples);
    assert_eq!(samples["rows"].as_array().expect("rows").len(), 5001);
    assert_eq!(
        samples["columns"].as_array().expect("columns").len(),
        csv.lines().next().expect("header").split(',').count()
    );
    let (status, svg) = get(&server.api(&format!("/jobs/{id}/figures/grasping_force.svg")));
    assert_eq!(status, 200);
    assert!(svg.contains("<svg"));

    // A sweep: one row per run, the same as `grasplab sweep`.
    let sweep = r#"{"preset": "fig7_shaping_90", "parameters": [{"path": "controller.gamma_s_deg", "values": [0, 90, 140]}], "mode": "grid"}"#;
    let job = submit(&server, &format!(r#"{{"sweep": {sweep}}}"#), None);
    assert_eq!(job["kind"], "sweep");
    assert_eq!(job["progress"]["total"], 3);
    let id = job["id"].as_str().expect("id");
    wait_for_state(&server, id, &["succeeded"], Duration::from_mins(1));
    let (_, csv) = get(&server.api(&format!("/jobs/{id}/samples.csv")));
    std::fs::write(dir.path().join("sweep.json"), sweep).expect("write sweep");
    let expected = cli(&["sweep", "sweep.json"], dir.path());
    assert_eq!(csv, expected);
    let (_, summary) = get(&server.api(&format!("/jobs/{id}/summary")));
    let runs = json(&summary)["runs"].as_array().expect("runs").clone();
    assert_eq!(runs.len(), 3);
    assert!(runs.iter().all(|r| r["status"] == "finished"));

    // A sweep of whole objects (the control law): its CSV too, and its JSON rows hold the
    // objects themselves, through the store.
    let laws = r#"{"preset": "fig7_shaping_90", "parameters": [
        {"path": "controller", "values": [
            {"law": "shaping", "kv": 0.006, "f_d_n": 4, "gamma_s_deg": 90},
            {"law": "estimator", "kv": 0.006, "f_d_n": 4, "gain": 0.001}]},
        {"path": "duration_secs", "values": [0.2]}]}"#;
    let job = submit(&server, &format!(r#"{{"sweep": {laws}}}"#), None);
    let id = job["id"].as_str().expect("id");
    wait_for_state(&server, id, &["succeeded"], Duration::from_mins(1));
    let (_, csv) = get(&server.api(&format!("/jobs/{id}/samples.csv")));
    std::fs::write(dir.path().join("laws.json"), laws).expect("write sweep");
    assert_eq!(csv, cli(&["sweep", "laws.json"], dir.path()));
    let (_, rows) = get(&server.api(&format!("/jobs/{id}/samples.json")));
    let rows = json(&rows);
    assert_eq!(rows["rows"][1][1]["law"], "estimator", "{rows}");
    drop(ws.close(None).await);
    assert!(server.terminate().success(), "graceful exit");
}

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// The job's events WebSocket, from the start (`after=0`), after an id, or from now (`None`).
async fn job_events(server: &Server, id: &str, after: Option<u64>) -> Ws {
    let query = after.map_or_else(String::new, |a| format!("?after={a}"));
    tokio_tungstenite::connect_async(server.ws(&format!("/jobs/{id}/events{query}")))
        .await
        .expect("events WebSocket")
        .0
}

/// Events until `stop` says so (true) or the server closes (false, after the close frame).
async fn read_events(ws: &mut Ws, mut stop: impl FnMut(&Value) -> bool) -> (Vec<Value>, bool) {
    let mut events = Vec::new();
    let deadline = tokio::time::Instant::now() + Duration::from_mins(2);
    while let Some(msg) = tokio::time::timeout_at(deadline, ws.next())
        .await
        .expect("events keep coming")
    {
        match msg.expect("message") {
            Message::Text(text) => {
                let event = json(&text);
                let done = stop(&event);
                events.push(event);
                if done {
                    return (events, false);
                }
            }
            Message::Close(frame) => {
                assert_eq!(frame.expect("close frame").code, 1000.into());
                return (events, true);
            }
            _ => {}
        }
    }
    panic!("the stream ended without a close frame");
}

fn ids(events: &[Value]) -> Vec<u64> {
    events
        .iter()
        .map(|e| e["id"].as_u64().expect("every event has an id"))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_client_that_reconnects_after_its_last_id_gets_exactly_the_events_it_missed() {
    let dir = TempDir::new("resume");
    // Two workers on chunks of 5 runs: the log counts the runs of chunks committed in any order.
    let server = Server::start(
        &dir.path().join("data"),
        &["--workers", "2", "--sweep-chunk-runs", "5"],
    );
    // 40 runs of 60 simulated seconds (about 0.12 s of work each): one progress event per run,
    // and usually still running when the client comes back (the log serves it either way).
    let points: Vec<u32> = (0..40).map(|k| 50 + 2 * k).collect();
    let sweep = serde_json::json!({"sweep": {"preset": "fig7_shaping_90", "parameters": [
        {"path": "controller.gamma_s_deg", "values": points},
        {"path": "duration_secs", "values": [60.0]},
        // DOPRI5's 1-ms steps keep each run long (the preset's dopri5_rodas4 steps 0.1 s once
        // the grasp settles).
        {"path": "integrator", "values": [{"method": "dopri5", "rtol": 1e-8, "atol": 1e-10}]}], "mode": "grid"}});
    let job = submit(&server, &sweep.to_string(), None);
    let id = job["id"].as_str().expect("id").to_owned();

    // From the start until the third point, then the client goes away.
    let mut ws = job_events(&server, &id, Some(0)).await;
    let (first, closed) = read_events(&mut ws, |e| {
        e["type"] == "progress" && e["progress"]["done"] == 3
    })
    .await;
    assert!(!closed);
    drop(ws);
    let last = *ids(&first).last().expect("events");
    // Events it misses happen meanwhile.
    let deadline = Instant::now() + Duration::from_mins(1);
    loop {
        let now = json(&get(&server.api(&format!("/jobs/{id}"))).1);
        if now["progress"]["done"].as_u64() >= Some(6) {
            break;
        }
        assert!(Instant::now() < deadline, "{now}");
        std::thread::sleep(Duration::from_millis(10));
    }
    let mut ws = job_events(&server, &id, Some(last)).await;
    let (second, closed) = read_events(&mut ws, |_| false).await;
    assert!(closed, "the stream closes after the final state");
    assert_eq!(second[0]["progress"]["done"], 4, "the first missed event");

    // The whole log, read again from the start once the job has finished: the two
    // connections together got it exactly, each event once, in order.
    let mut ws = job_events(&server, &id, Some(0)).await;
    let (all, closed) = read_events(&mut ws, |_| false).await;
    assert!(closed);
    assert_eq!(ids(&all), (1..=all.len() as u64).collect::<Vec<_>>());
    let joined: Vec<Value> = first.iter().chain(&second).cloned().collect();
    assert_eq!(joined, all, "missed events exactly, no duplicates");
    let states: Vec<&str> = all
        .iter()
        .filter(|e| e["type"] == "job")
        .map(|e| e["job"]["state"].as_str().expect("state"))
        .collect();
    assert_eq!(states, ["queued", "running", "succeeded"]);
    let done: Vec<u64> = all
        .iter()
        .filter(|e| e["type"] == "progress")
        .map(|e| e["progress"]["done"].as_u64().expect("done"))
        .collect();
    assert_eq!(done, (1..=40).collect::<Vec<_>>(), "every point once");
    assert!(
        all.iter()
            .filter(|e| e["type"] == "progress")
            .all(|e| e["row"].is_object())
    );

    // Without `after`: the state now, numbered as the last event, and the end.
    let mut ws = job_events(&server, &id, None).await;
    let (head, closed) = read_events(&mut ws, |_| false).await;
    assert!(closed);
    assert_eq!(head.len(), 1);
    assert_eq!(head[0]["job"]["state"], "succeeded");
    assert_eq!(head[0]["id"], all.len());
    // After the last id: nothing more.
    let mut ws = job_events(&server, &id, Some(all.len() as u64)).await;
    assert_eq!(read_events(&mut ws, |_| false).await, (Vec::new(), true));

    // A run logs its progress (the samples themselves go only to who follows it live).
    let run = submit(&server, r#"{"preset": "fig7_shaping_90"}"#, None);
    let run = run["id"].as_str().expect("id");
    wait_for_state(&server, run, &["succeeded"], Duration::from_mins(1));
    let mut ws = job_events(&server, run, Some(0)).await;
    let (log, closed) = read_events(&mut ws, |_| false).await;
    assert!(closed);
    let progress: Vec<&Value> = log.iter().filter(|e| e["type"] == "progress").collect();
    let done: Vec<u64> = progress
        .iter()
        .filter_map(|e| e["progress"]["done"].as_u64())
        .collect();
    assert!(
        !done.is_empty() && done.windows(2).all(|w| w[0] < w[1]),
        "{log:?}"
    );
    assert!(
        progress
            .iter()
            .all(|e| e["progress"]["unit"] == "samples" && e.get("rows").is_none())
    );
    assert_eq!(progress.last().expect("progress")["progress"]["done"], 5001);

    // A cursor that is not an id is refused before the upgrade.
    let refused =
        tokio_tungstenite::connect_async(server.ws(&format!("/jobs/{id}/events?after=x")))
            .await
            .expect_err("refused");
    match refused {
        tokio_tungstenite::tungstenite::Error::Http(r) => assert_eq!(r.status(), 422),
        other => panic!("{other}"),
    }
    assert!(server.terminate().success());
}

#[test]
fn cancel_delete_idempotency_and_the_token() {
    let dir = TempDir::new("cancel");
    let server = Server::start(
        &dir.path().join("data"),
        &[
            "--token",
            "t0ken",
            "--workers",
            "1",
            "--max-body-bytes",
            "65536",
        ],
    );
    let (status, text) = send(
        agent().post(server.api("/jobs")),
        r#"{"preset": "fig7_shaping_90"}"#,
    );
    assert_eq!(status, 401, "{text}");
    assert_eq!(json(&text)["error"]["code"], "unauthorized");

    // A long run: 300 s of simulated time.
    let mut long = json(&get(&server.api("/presets/fig7_shaping_90")).1);
    long["duration_secs"] = Value::from(300);
    long["sample_interval_secs"] = Value::from(0.01);
    long["integrator"] = long_integrator();
    let body = serde_json::json!({ "scenario": long }).to_string();
    let keyed = |key: &str| {
        let req = agent()
            .post(server.api("/jobs"))
            .header("authorization", "Bearer t0ken")
            .header("idempotency-key", key);
        let (status, text) = send(req, &body);
        assert_eq!(status, 202, "{text}");
        json(&text)
    };
    let job = keyed("first");
    let id = job["id"].as_str().expect("id").to_owned();
    assert_eq!(
        keyed("first")["id"],
        id.as_str(),
        "a retry returns the same job"
    );
    let running = wait_for_state(&server, &id, &["running"], Duration::from_secs(10));
    assert!(running["progress"]["done"].as_u64().is_some());

    let cancel = |token: &str| {
        send(
            agent()
                .post(server.api(&format!("/jobs/{id}/cancel")))
                .header("authorization", &format!("Bearer {token}")),
            "",
        )
    };
    assert_eq!(cancel("wrong").0, 401);
    let asked = Instant::now();
    let (status, text) = cancel("t0ken");
    assert_eq!(status, 200, "{text}");
    assert_eq!(json(&text)["state"], "canceled");
    // The worker is free again soon: the next job starts.
    let next = keyed("second");
    let next_id = next["id"].as_str().expect("id");
    wait_for_state(&server, next_id, &["running"], Duration::from_secs(5));
    let freed = asked.elapsed();
    assert!(
        freed < Duration::from_secs(2),
        "cancel took effect after {freed:?}"
    );
    assert_eq!(cancel("t0ken").0, 409, "canceling twice is a conflict");

    let delete = |job: &str, token: &str| {
        let mut r = agent()
            .delete(&server.api(&format!("/jobs/{job}")))
            .header("authorization", &format!("Bearer {token}"))
            .call()
            .expect("delete");
        (
            r.status().as_u16(),
            r.body_mut().read_to_string().unwrap_or_default(),
        )
    };
    assert_eq!(
        delete(next_id, "t0ken").0,
        409,
        "a running job is not deleted"
    );
    assert_eq!(delete(&id, "nope").0, 401);
    assert_eq!(delete(&id, "t0ken").0, 204);
    assert_eq!(get(&server.api(&format!("/jobs/{id}"))).0, 404);

    // Bad input: each its status, and the server keeps serving.
    let post = |body: &str| {
        send(
            agent()
                .post(server.api("/jobs"))
                .header("authorization", "Bearer t0ken"),
            body,
        )
    };
    assert_eq!(post("{").0, 400);
    assert_eq!(post(r#"{"scenario": {"name": 3}}"#).0, 422);
    assert_eq!(post(&"x".repeat(70_000)).0, 413);
    let (status, text) = post(r#"{"preset": "fig7_shaping_90", "extra": 1}"#);
    assert_eq!(status, 400, "{text}");
    assert_eq!(get(&format!("{}/healthz", server.url)).0, 200);
}

#[test]
fn jobs_survive_a_crash_and_finish_with_the_same_results() {
    let dir = TempDir::new("crash");
    let data = dir.path().join("data");
    let preset = repo().join("scenarios/fig7_shaping_90.json");
    let mut scenario = json(&std::fs::read_to_string(preset).expect("preset file"));
    scenario["duration_secs"] = Value::from(60);
    scenario["sample_interval_secs"] = Value::from(0.01);
    scenario["integrator"] = long_integrator();

    let server = Server::start(&data, &["--workers", "1"]);
    let ids: Vec<String> = (0..3)
        .map(|k| {
            let mut s = scenario.clone();
            s["name"] = Value::from(format!("long{k}"));
            let job = submit(
                &server,
                &serde_json::json!({ "scenario": s }).to_string(),
                None,
            );
            job["id"].as_str().expect("id").to_owned()
        })
        .collect();
    wait_for_state(&server, &ids[0], &["running"], Duration::from_secs(10));
    server.crash();

    let server = Server::start(&data, &["--workers", "2"]);
    for id in &ids {
        wait_for_state(&server, id, &["succeeded"], Duration::from_mins(2));
    }
    for (k, id) in ids.iter().enumerate() {
        let mut s = scenario.clone();
        s["name"] = Value::from(format!("long{k}"));
        let file = dir.path().join(format!("long{k}.json"));
        std::fs::write(&file, s.to_string()).expect("write");
        let expected = cli(&["run", file.to_str().expect("path"), "--json"], dir.path());
        let (_, summary) = get(&server.api(&format!("/jobs/{id}/summary")));
        assert_eq!(json(&summary), json(&expected), "job {k} after the restart");
    }
    assert!(server.terminate().success());
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn shutdown_puts_running_jobs_back_and_closes_websockets() {
    let dir = TempDir::new("shutdown");
    let data = dir.path().join("data");
    let server = Server::start(&data, &["--workers", "1", "--shutdown-grace-secs", "0"]);
    let mut long = json(&get(&server.api("/presets/fig7_shaping_90")).1);
    long["duration_secs"] = Value::from(300);
    long["sample_interval_secs"] = Value::from(0.01);
    long["integrator"] = long_integrator();
    let job = submit(
        &server,
        &serde_json::json!({ "scenario": long }).to_string(),
        None,
    );
    let id = job["id"].as_str().expect("id").to_owned();
    wait_for_state(&server, &id, &["running"], Duration::from_secs(10));
    let (mut ws, _) = tokio_tungstenite::connect_async(server.ws(&format!("/jobs/{id}/events")))
        .await
        .expect("events WebSocket");
    let first = ws.next().await.expect("first").expect("message");
    assert!(first.is_text());
    let status = tokio::task::spawn_blocking(move || server.terminate())
        .await
        .expect("join");
    assert!(status.success(), "exit status {status:?}");
    let mut close_code = None;
    while let Ok(Some(Ok(msg))) = tokio::time::timeout(Duration::from_secs(5), ws.next()).await {
        if let Message::Close(frame) = msg {
            close_code = frame.map(|f| u16::from(f.code));
            break;
        }
    }
    assert_eq!(close_code, Some(1001), "going away");
    let _ = ws.send(Message::Close(None)).await;

    // The interrupted job waits in the queue for the next start.
    let server = Server::start(&data, &["--workers", "1"]);
    let job = json(&get(&server.api(&format!("/jobs/{id}"))).1);
    assert!(
        job["state"] == "queued" || job["state"] == "running",
        "{job}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_served_binary_has_live_sessions_and_the_playground() {
    let dir = TempDir::new("live");
    let web = repo().join("web");
    let web = web.to_str().expect("utf-8 path");
    let server = Server::start(&dir.path().join("data"), &["--web-dir", web]);
    let (status, page) = get(&format!("{}/", server.url));
    assert_eq!(status, 200);
    assert!(page.contains("grasplab"));
    let (mut ws, _) = tokio_tungstenite::connect_async(server.ws("/live"))
        .await
        .expect("live WebSocket");
    let start = r#"{"type": "start", "preset": "fig7_shaping_90", "speed": "max", "rate_hz": 50}"#;
    ws.send(Message::Text(start.into())).await.expect("send");
    let mut kinds = Vec::new();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(20);
    while kinds.len() < 3 {
        let msg = tokio::time::timeout_at(deadline, ws.next())
            .await
            .expect("a message")
            .expect("open")
            .expect("message");
        if let Message::Text(text) = msg {
            let m = json(&text);
            if m["type"] == "frame" {
                assert!(
                    m["rows"][0].is_array() && m["count"].as_u64() > Some(0),
                    "{m}"
                );
            }
            kinds.push(m["type"].as_str().expect("type").to_owned());
        }
    }
    assert_eq!(kinds, ["started", "frame", "frame"]);
    let (_, metrics) = get(&format!("{}/metrics", server.url));
    // Each sample is labelled with the replica (its default id here).
    let sample = |name: &str| {
        metrics.lines().find_map(|l| {
            let (_, value) = l
                .strip_prefix(name)?
                .strip_prefix("{replica=\"")?
                .split_once("\"} ")?;
            Some(value.to_owned())
        })
    };
    assert_eq!(
        sample("grasplab_live_sessions").as_deref(),
        Some("1"),
        "{metrics}"
    );
    assert_eq!(
        sample("grasplab_live_samples_missed_total").as_deref(),
        Some("0"),
        "{metrics}"
    );
    ws.send(Message::Text(r#"{"type": "stop"}"#.into()))
        .await
        .expect("stop");
    drop(ws);
    assert!(server.terminate().success());
}

/// DOPRI5 at rtol 1e-8 for a job that must last: its steps stay about 1 ms long, while the
/// preset's `dopri5_rodas4` steps 0.1 s once the grasp settles (a 300 s run then takes well
/// under a second).
fn long_integrator() -> Value {
    serde_json::json!({"method": "dopri5", "rtol": 1e-8, "atol": 1e-10})
}
