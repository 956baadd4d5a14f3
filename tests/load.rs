//! Load shedding on loopback, bounded in requests and time: a real `grasplab serve` whose
//! costly endpoints (`POST /equilibrium`, a sweep's `plot.svg`) are saturated by many
//! concurrent clients, while `/healthz` and job submission are asked too. Every cheap request
//! succeeds, and promptly (a generous bound: no race against the clock), while the costly ones
//! beyond their bound are refused at once with 503 and `Retry-After`. And the run token: with
//! `--token`, `/live` and `POST /equilibrium` need it (header, or `access_token` for a
//! WebSocket), unless `--anonymous-live`.

#![expect(
    clippy::expect_used,
    reason = "test helpers: a failed expectation is a failed test, with its message"
)]

#[expect(
    dead_code,
    reason = "the load tests use only the temporary folders of the shared helpers"
)]
mod common;
#[path = "common/server.rs"]
#[expect(
    dead_code,
    reason = "the load tests use only part of the server helper"
)]
mod server;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::TempDir;
use server::Server;

/// Concurrent clients of each costly endpoint.
const CLIENTS: usize = 8;
/// Requests of each such client at most.
const REQUESTS_PER_CLIENT: usize = 60;
/// Cheap requests asked while the costly ones are saturated.
const PROBES: usize = 40;
/// The bound a cheap request stays within under this load. Generous: they take milliseconds;
/// this only catches one that waits behind the costly ones.
const PROMPT: Duration = Duration::from_secs(3);

fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_mins(1)))
        .build()
        .into()
}

/// Status, `Retry-After` and body of a request.
fn answer(mut r: ureq::http::Response<ureq::Body>) -> (u16, Option<String>, String) {
    let retry = r
        .headers()
        .get("retry-after")
        .and_then(|v| v.to_str().ok())
        .map(str::to_owned);
    (
        r.status().as_u16(),
        retry,
        r.body_mut().read_to_string().unwrap_or_default(),
    )
}

fn post(url: &str, body: &str, token: Option<&str>) -> (u16, Option<String>, String) {
    let mut req = agent().post(url).header("content-type", "application/json");
    if let Some(t) = token {
        req = req.header("authorization", &format!("Bearer {t}"));
    }
    answer(req.send(body).expect("request"))
}

fn get(url: &str) -> (u16, Option<String>, String) {
    answer(agent().get(url).call().expect("request"))
}

/// What the costly clients saw: successes, and refusals with their `Retry-After`.
#[derive(Default)]
struct Tally {
    ok: usize,
    shed: usize,
    shed_without_retry_after: usize,
    other: Vec<String>,
}

/// `CLIENTS` threads calling `call` until `stop` or their request count; the tally.
fn saturate(
    stop: &Arc<AtomicBool>,
    call: impl Fn() -> (u16, Option<String>, String) + Send + Sync + 'static,
) -> (Vec<std::thread::JoinHandle<()>>, Arc<Mutex<Tally>>) {
    let tally = Arc::new(Mutex::new(Tally::default()));
    let call = Arc::new(call);
    let threads = (0..CLIENTS)
        .map(|_| {
            let (stop, tally, call) = (Arc::clone(stop), Arc::clone(&tally), Arc::clone(&call));
            std::thread::spawn(move || {
                for _ in 0..REQUESTS_PER_CLIENT {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let (status, retry, body) = call();
                    let mut t = tally.lock().expect("tally");
                    match status {
                        200 => t.ok += 1,
                        503 if retry.as_deref() == Some("1") && body.contains("\"busy\"") => {
                            t.shed += 1;
                        }
                        503 => t.shed_without_retry_after += 1,
                        _ => t.other.push(format!("{status} {body}")),
                    }
                }
            })
        })
        .collect();
    (threads, tally)
}

#[test]
fn saturated_costly_endpoints_shed_load_while_health_and_submission_stay_prompt() {
    let dir = TempDir::new("load");
    let server = Server::start(
        &dir.path().join("data"),
        &[
            "--workers",
            "1",
            "--max-equilibrium-requests",
            "2",
            "--max-render-requests",
            "2",
        ],
    );
    // A small sweep whose plot is drawn on every request.
    let sweep = r#"{"sweep": {"preset": "fig7_shaping_90", "parameters": [
        {"path": "controller.gamma_s_deg", "values": [45, 90, 140]},
        {"path": "duration_secs", "values": [0.5]}], "mode": "grid"}}"#;
    let (status, _, job) = post(&server.api("/jobs"), sweep, None);
    assert_eq!(status, 202, "{job}");
    let job: serde_json::Value = serde_json::from_str(&job).expect("JSON");
    let id = job["id"].as_str().expect("id").to_owned();
    let deadline = Instant::now() + Duration::from_mins(1);
    while !get(&server.api(&format!("/jobs/{id}")))
        .2
        .contains("\"succeeded\"")
    {
        assert!(Instant::now() < deadline, "the sweep did not finish");
        std::thread::sleep(Duration::from_millis(20));
    }

    let stop = Arc::new(AtomicBool::new(false));
    let equilibrium_url = server.api("/equilibrium");
    let (eq_threads, eq) = saturate(&stop, move || {
        post(&equilibrium_url, r#"{"preset": "fig6_shaping_0"}"#, None)
    });
    let plot_url = server.api(&format!(
        "/jobs/{id}/plot.svg?x=controller.gamma_s_deg&value=phi0_rad"
    ));
    let (plot_threads, plots) = saturate(&stop, move || get(&plot_url));

    // Meanwhile: health checks and job submissions, each answered promptly.
    let mut slowest = (Duration::ZERO, Duration::ZERO);
    for k in 0..PROBES {
        let asked = Instant::now();
        let (status, _, body) = get(&format!("{}/healthz", server.url));
        slowest.0 = slowest.0.max(asked.elapsed());
        assert_eq!((status, body.as_str()), (200, "ok\n"), "healthz {k}");
        if k % 4 == 0 {
            let asked = Instant::now();
            let (status, _, body) = post(
                &server.api("/jobs"),
                r#"{"preset": "fig7_shaping_90"}"#,
                None,
            );
            slowest.1 = slowest.1.max(asked.elapsed());
            assert_eq!(status, 202, "submission {k}: {body}");
        }
    }
    stop.store(true, Ordering::Relaxed);
    for t in eq_threads.into_iter().chain(plot_threads) {
        t.join().expect("client thread");
    }
    for (name, tally) in [("equilibrium", &eq), ("plot.svg", &plots)] {
        let t = tally.lock().expect("tally");
        println!(
            "{name}: {} answered, {} shed with Retry-After",
            t.ok, t.shed
        );
        assert!(
            t.other.is_empty(),
            "{name}: {} others, first {:?}",
            t.other.len(),
            t.other.first()
        );
        assert_eq!(
            t.shed_without_retry_after, 0,
            "{name}: every 503 has Retry-After"
        );
        assert!(t.ok > 0, "{name}: some are answered");
        assert!(t.shed > 0, "{name}: beyond the bound of 2, some are shed");
    }
    println!(
        "slowest healthz {:?}, slowest submission {:?}",
        slowest.0, slowest.1
    );
    assert!(slowest.0 < PROMPT, "healthz took {:?}", slowest.0);
    assert!(slowest.1 < PROMPT, "a submission took {:?}", slowest.1);
    assert!(server.terminate().success());
}

/// The HTTP status of a `/live` upgrade (101 when it opens).
fn live_status(server: &Server, query: &str, bearer: Option<&str>) -> u16 {
    use tokio_tungstenite::tungstenite::client::IntoClientRequest as _;
    let mut req = server
        .ws(&format!("/live{query}"))
        .into_client_request()
        .expect("request");
    if let Some(t) = bearer {
        req.headers_mut().insert(
            "authorization",
            format!("Bearer {t}").parse().expect("header"),
        );
    }
    match tokio_tungstenite::tungstenite::connect(req) {
        Ok((mut ws, response)) => {
            let _ = ws.close(None);
            response.status().as_u16()
        }
        Err(tokio_tungstenite::tungstenite::Error::Http(r)) => r.status().as_u16(),
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn with_a_token_live_sessions_and_the_equilibrium_need_it_unless_anonymous_live() {
    let dir = TempDir::new("token");
    let equilibrium = r#"{"preset": "fig6_shaping_0"}"#;
    let server = Server::start(&dir.path().join("data"), &["--token", "t0ken"]);
    assert_eq!(live_status(&server, "", None), 401);
    assert_eq!(live_status(&server, "", Some("wrong")), 401);
    assert_eq!(live_status(&server, "", Some("t0ken")), 101);
    assert_eq!(live_status(&server, "?access_token=t0ken", None), 101);
    assert_eq!(post(&server.api("/equilibrium"), equilibrium, None).0, 401);
    assert_eq!(
        post(&server.api("/equilibrium"), equilibrium, Some("t0ken")).0,
        200
    );
    assert!(server.terminate().success());

    let server = Server::start(
        &dir.path().join("data"),
        &["--token", "t0ken", "--anonymous-live"],
    );
    assert_eq!(live_status(&server, "", None), 101);
    assert_eq!(post(&server.api("/equilibrium"), equilibrium, None).0, 200);
    let job = r#"{"preset": "fig7_shaping_90"}"#;
    assert_eq!(
        post(&server.api("/jobs"), job, None).0,
        401,
        "jobs still need it"
    );
    assert!(server.terminate().success());
}
