//! The service: `app()` builds the router (API, WebSockets, health, metrics, static files and
//! the middleware stack), `serve()` runs it with its workers until SIGTERM or Ctrl-C and shuts
//! down gracefully. Invariant: no physics here — every computation is a call into sim-core.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{HeaderName, HeaderValue, Method, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::{Router, routing::get};
use tokio::sync::watch;
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::request_id::{
    MakeRequestId, PropagateRequestIdLayer, RequestId, SetRequestIdLayer,
};
use tower_http::services::ServeDir;
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::TraceLayer;

use crate::config::ServeConfig;
use crate::error::ApiError;
use crate::jobs::Jobs;
use crate::live::{Live, LiveLimits};
use crate::metrics::{Gauges, Metrics};
use crate::store::{JobStore, SqliteStore};

/// What every handler shares.
#[derive(Clone)]
pub struct AppState {
    /// The job system.
    pub jobs: Arc<Jobs>,
    /// Live WebSocket sessions.
    pub live: Live,
    /// Counters and histograms.
    pub metrics: Arc<Metrics>,
    /// The bearer token for writes, if any.
    pub token: Option<Arc<str>>,
    /// Largest request body (bytes).
    pub max_body_bytes: usize,
    /// Largest WebSocket message from a client (bytes).
    pub max_ws_message_bytes: usize,
    /// Becomes true when the server shuts down.
    pub shutdown: watch::Receiver<bool>,
}

/// Everything `app()` needs besides the state.
pub struct AppOptions {
    /// Folder of the static files (the playground).
    pub web_dir: std::path::PathBuf,
    /// Origins allowed by CORS (empty: CORS off).
    pub cors_origins: Vec<String>,
    /// Time limit until a response starts.
    pub request_timeout: Duration,
}

/// Request ids: a random prefix per process and a counter.
#[derive(Clone)]
struct Ids {
    prefix: Arc<str>,
    next: Arc<AtomicU64>,
}

impl MakeRequestId for Ids {
    fn make_request_id<B>(&mut self, _: &axum::http::Request<B>) -> Option<RequestId> {
        let n = self.next.fetch_add(1, Ordering::Relaxed);
        HeaderValue::from_str(&format!("{}-{n}", self.prefix))
            .ok()
            .map(RequestId::new)
    }
}

async fn healthz() -> &'static str {
    "ok\n"
}

async fn readyz(State(state): State<AppState>) -> Response {
    if *state.shutdown.borrow() {
        return (StatusCode::SERVICE_UNAVAILABLE, "shutting down\n").into_response();
    }
    match state.jobs.counts().await {
        Ok(_) => "ready\n".into_response(),
        Err(e) => e.into_response(),
    }
}

async fn metrics(State(state): State<AppState>) -> Result<Response, ApiError> {
    let gauges = Gauges {
        jobs_by_state: state.jobs.counts().await?,
        queue: state.jobs.load(),
        live_sessions: state.live.active_sessions(),
        live_frames: (state.live.frames_sent(), state.live.frames_dropped()),
    };
    Ok((
        [(
            axum::http::header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4"),
        )],
        state.metrics.render(&gauges),
    )
        .into_response())
}

async fn record_latency(State(state): State<AppState>, req: Request, next: Next) -> Response {
    let start = Instant::now();
    let response = next.run(req).await;
    state
        .metrics
        .request(response.status().as_u16(), start.elapsed());
    response
}

/// The whole router over `state`.
pub fn app(state: &AppState, options: &AppOptions) -> Router {
    let request_id = HeaderName::from_static("x-request-id");
    let ids = Ids {
        prefix: Arc::from(
            crate::jobs::random_id().map_or_else(|_| "req".into(), |id| id[..8].to_owned()),
        ),
        next: Arc::new(AtomicU64::new(1)),
    };
    let cors = if options.cors_origins.is_empty() {
        None
    } else {
        let origins: Vec<HeaderValue> = options
            .cors_origins
            .iter()
            .filter_map(|o| HeaderValue::from_str(o).ok())
            .collect();
        Some(
            CorsLayer::new()
                .allow_origin(AllowOrigin::list(origins))
                .allow_methods([Method::GET, Method::POST, Method::DELETE])
                .allow_headers([
                    axum::http::header::CONTENT_TYPE,
                    axum::http::header::AUTHORIZATION,
                    HeaderName::from_static("idempotency-key"),
                ]),
        )
    };
    let api = crate::api::routes()
        .with_state(state.clone())
        .merge(crate::live::routes(state.live.clone()));
    let operations = Router::new()
        .route("/healthz", get(healthz))
        .route("/readyz", get(readyz))
        .route("/metrics", get(metrics))
        .with_state(state.clone());
    let mut router = Router::new()
        .nest("/api/v1", api)
        .merge(operations)
        .fallback_service(ServeDir::new(&options.web_dir).append_index_html_on_directories(true))
        .layer(DefaultBodyLimit::max(state.max_body_bytes))
        .layer(middleware::from_fn_with_state(state.clone(), record_latency))
        .layer(TimeoutLayer::with_status_code(
            StatusCode::REQUEST_TIMEOUT,
            options.request_timeout,
        ))
        .layer(PropagateRequestIdLayer::new(request_id.clone()))
        .layer(
            TraceLayer::new_for_http().make_span_with(|req: &axum::http::Request<_>| {
                let id = req
                    .headers()
                    .get("x-request-id")
                    .and_then(|v| v.to_str().ok())
                    .unwrap_or("-");
                tracing::info_span!("request", method = %req.method(), uri = %req.uri(), request_id = %id)
            })
            // Failed requests are logged once, by `ApiError` where it becomes a response.
            .on_failure(()),
        )
        .layer(SetRequestIdLayer::new(request_id, ids));
    if let Some(cors) = cors {
        router = router.layer(cors);
    }
    router
}

/// SIGTERM or Ctrl-C, registered when made: a signal that arrives after [`Signals::new`] is
/// never lost to the default action, even before [`Signals::recv`] is first polled.
struct Signals {
    #[cfg(unix)]
    terminate: tokio::signal::unix::Signal,
    #[cfg(unix)]
    interrupt: tokio::signal::unix::Signal,
}

impl Signals {
    fn new() -> std::io::Result<Self> {
        #[cfg(unix)]
        {
            use tokio::signal::unix::{SignalKind, signal};
            Ok(Self {
                terminate: signal(SignalKind::terminate())?,
                interrupt: signal(SignalKind::interrupt())?,
            })
        }
        #[cfg(not(unix))]
        Ok(Self {})
    }

    /// Waits for the first of the signals.
    async fn recv(&mut self) {
        #[cfg(unix)]
        tokio::select! {
            _ = self.terminate.recv() => {},
            _ = self.interrupt.recv() => {},
        }
        #[cfg(not(unix))]
        let _ = tokio::signal::ctrl_c().await;
    }
}

/// A running service (for tests and `grasplab serve`).
pub struct Service {
    /// The address it listens on.
    pub addr: SocketAddr,
    shutdown: watch::Sender<bool>,
    done: tokio::task::JoinHandle<()>,
}

impl Service {
    /// Starts the service: opens the store, recovers interrupted jobs, starts the workers and
    /// listens.
    ///
    /// # Errors
    /// Bad configuration, the store cannot be opened, or the address cannot be bound.
    pub async fn start(config: &ServeConfig) -> anyhow::Result<Self> {
        let limits = config.job_limits()?;
        let data_dir = config.data_dir.clone();
        let store: Arc<dyn JobStore> =
            Arc::new(tokio::task::spawn_blocking(move || SqliteStore::open(&data_dir)).await??);
        let metrics = Arc::new(Metrics::default());
        let jobs = Jobs::new(store, limits, Arc::clone(&metrics));
        let recovered = jobs.recover().await?;
        if recovered > 0 {
            tracing::info!(jobs = recovered, "resuming queued and interrupted jobs");
        }
        let (shutdown_tx, shutdown_rx) = watch::channel(false);
        let live = Live::new(
            LiveLimits {
                max_sessions: config.max_live_sessions(),
                max_message_bytes: config.max_ws_message_bytes(),
                max_duration_secs: config.max_duration_secs,
                ..LiveLimits::default()
            },
            shutdown_rx.clone(),
        );
        let state = AppState {
            jobs: Arc::clone(&jobs),
            live,
            metrics,
            token: config.token.as_deref().map(Arc::from),
            max_body_bytes: config.max_body_bytes(),
            max_ws_message_bytes: config.max_ws_message_bytes(),
            shutdown: shutdown_rx.clone(),
        };
        let router = app(
            &state,
            &AppOptions {
                web_dir: config.web_dir.clone(),
                cors_origins: config.cors_origins.clone(),
                request_timeout: config.request_timeout(),
            },
        );
        let listener = tokio::net::TcpListener::bind(config.addr).await?;
        let addr = listener.local_addr()?;
        let mut workers = jobs.spawn_workers(config.workers(), &shutdown_rx);
        let grace = Duration::from_secs(config.shutdown_grace_secs);
        let mut server_shutdown = shutdown_rx.clone();
        let done = tokio::spawn(async move {
            let server = axum::serve(listener, router).with_graceful_shutdown(async move {
                let _ = server_shutdown.wait_for(|s| *s).await;
            });
            let mut drain_signal = shutdown_rx.clone();
            let drain = async move {
                let _ = drain_signal.wait_for(|s| *s).await;
                jobs.drain(grace).await;
                while workers.join_next().await.is_some() {}
            };
            // Open connections get the grace period plus a little to finish after the signal.
            let mut hard_stop = shutdown_rx.clone();
            let deadline = async move {
                let _ = hard_stop.wait_for(|s| *s).await;
                tokio::time::sleep(grace + Duration::from_secs(2)).await;
            };
            let serve = async {
                tokio::select! {
                    r = server => if let Err(e) = r { tracing::error!(error = %e, "server error") },
                    () = deadline => tracing::warn!("connections still open after the grace period; closing"),
                }
            };
            tokio::join!(serve, drain);
            tracing::info!("stopped");
        });
        Ok(Self {
            addr,
            shutdown: shutdown_tx,
            done,
        })
    }

    /// Starts the shutdown: stop accepting, close WebSockets, let jobs finish or requeue them.
    pub fn shutdown(&self) {
        let _ = self.shutdown.send(true);
    }

    /// Waits until the service has stopped.
    ///
    /// # Errors
    /// The service task panicked.
    pub async fn stopped(self) -> anyhow::Result<()> {
        self.done.await?;
        Ok(())
    }
}

/// `grasplab serve`: runs until SIGTERM or Ctrl-C.
///
/// # Errors
/// Startup failures (see [`Service::start`]).
pub async fn serve(config: ServeConfig) -> anyhow::Result<()> {
    // Before the URL is printed: whoever reads it may send SIGTERM at once.
    let mut signals = Signals::new()?;
    let service = Service::start(&config).await?;
    let host = if service.addr.ip().is_unspecified() {
        "127.0.0.1".to_owned()
    } else {
        service.addr.ip().to_string()
    };
    let url = format!("http://{host}:{}/", service.addr.port());
    println!("grasplab is serving the playground at {url} (API: {url}api/v1/openapi.json)");
    tracing::info!(%url, workers = config.workers(), data_dir = %config.data_dir.display(), "listening");
    signals.recv().await;
    tracing::info!("shutting down");
    service.shutdown();
    service.stopped().await
}

#[cfg(test)]
mod tests {
    use axum::body::Body;
    use axum::http::{Request, header};
    use http_body_util::BodyExt as _;
    use tower::ServiceExt as _;

    use super::*;
    use crate::jobs::JobLimits;

    fn test_app(token: Option<&str>, max_body_bytes: usize) -> Router {
        test_app_serving(token, max_body_bytes, std::path::Path::new("/nonexistent"))
    }

    fn test_app_serving(
        token: Option<&str>,
        max_body_bytes: usize,
        web_dir: &std::path::Path,
    ) -> Router {
        test_app_with(token, max_body_bytes, web_dir, JobLimits::default())
    }

    fn test_app_with(
        token: Option<&str>,
        max_body_bytes: usize,
        web_dir: &std::path::Path,
        limits: JobLimits,
    ) -> Router {
        let store: Arc<dyn JobStore> = Arc::new(SqliteStore::in_memory().unwrap());
        let metrics = Arc::new(Metrics::default());
        let jobs = Jobs::new(store, limits, Arc::clone(&metrics));
        let (_tx, rx) = watch::channel(false);
        let state = AppState {
            jobs,
            live: Live::new(LiveLimits::default(), rx.clone()),
            metrics,
            token: token.map(Arc::from),
            max_body_bytes,
            max_ws_message_bytes: 1 << 16,
            shutdown: rx,
        };
        app(
            &state,
            &AppOptions {
                web_dir: web_dir.to_path_buf(),
                cors_origins: Vec::new(),
                request_timeout: Duration::from_secs(10),
            },
        )
    }

    async fn call(app: &Router, req: Request<Body>) -> (StatusCode, HeaderMap, serde_json::Value) {
        let response = app.clone().oneshot(req).await.unwrap();
        let status = response.status();
        let headers = response.headers().clone();
        let bytes = response.into_body().collect().await.unwrap().to_bytes();
        let json = serde_json::from_slice(&bytes).unwrap_or(serde_json::Value::Null);
        (status, headers, json)
    }

    use axum::http::HeaderMap;

    fn post(uri: &str, body: impl Into<Body>) -> Request<Body> {
        Request::post(uri)
            .header(header::CONTENT_TYPE, "application/json")
            .body(body.into())
            .unwrap()
    }

    async fn submit_scenario(
        app: &Router,
        scenario: &serde_json::Value,
    ) -> (StatusCode, HeaderMap, serde_json::Value) {
        let body = serde_json::json!({ "scenario": scenario }).to_string();
        call(app, post("/api/v1/jobs", body)).await
    }

    fn get(uri: &str) -> Request<Body> {
        Request::get(uri).body(Body::empty()).unwrap()
    }

    fn assert_error(json: &serde_json::Value, code: &str) {
        assert_eq!(json["error"]["code"], code, "{json}");
        assert!(
            json["error"]["message"]
                .as_str()
                .is_some_and(|m| !m.is_empty())
        );
    }

    #[tokio::test]
    async fn presets_schemas_and_openapi_are_served() {
        let app = test_app(None, 1 << 20);
        let (status, _, presets) = call(&app, get("/api/v1/presets")).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(
            presets.as_array().unwrap().len(),
            sim_core::scenario::presets::names().len()
        );
        let (status, _, preset) = call(&app, get("/api/v1/presets/fig7_shaping_90")).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(preset["controller"]["gamma_s_deg"], 90.0);
        let (status, _, body) = call(&app, get("/api/v1/presets/nope")).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
        assert_error(&body, "not_found");
        let (_, _, schema) = call(&app, get("/api/v1/schema/scenario.json")).await;
        assert_eq!(schema["type"], "object");
        assert!(schema["properties"]["object"].is_object());
        let (_, _, schema) = call(&app, get("/api/v1/schema/sweep.json")).await;
        assert!(schema["properties"]["parameters"].is_object());
        let (_, _, doc) = call(&app, get("/api/v1/openapi.json")).await;
        assert!(doc["openapi"].as_str().unwrap().starts_with("3."));
        for path in [
            "/api/v1/jobs",
            "/api/v1/jobs/{id}/samples.csv",
            "/api/v1/equilibrium",
        ] {
            assert!(doc["paths"][path].is_object(), "{path} documented");
        }
        let (status, _, body) = call(&app, get("/api/v1/no/such/route")).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
        assert_error(&body, "not_found");
    }

    #[tokio::test]
    async fn bad_submissions_get_their_status_and_the_field() {
        let app = test_app(None, 4096);
        let (status, _, body) = call(&app, post("/api/v1/jobs", "{not json")).await;
        assert_eq!(status, StatusCode::BAD_REQUEST);
        assert_error(&body, "malformed");
        let (status, _, body) = call(&app, post("/api/v1/jobs", r#"{"scenario": 3}"#)).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_error(&body, "invalid_scenario");
        assert_eq!(body["error"]["field"], "scenario");
        let mut s: serde_json::Value = serde_json::from_str(
            &sim_core::scenario::presets::get("fig7_shaping_90")
                .unwrap()
                .to_json_pretty(),
        )
        .unwrap();
        s["hand"]["tip_radius_m"] = serde_json::json!(-0.01);
        let (status, _, body) = submit_scenario(&app, &s).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(body["error"]["field"], "scenario.hand.tip_radius_m");
        s["hand"]["tip_radius_m"] = serde_json::json!(1e308);
        let (status, _, body) = submit_scenario(&app, &s).await;
        assert_eq!(
            status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "a huge number: {body}"
        );
        assert_eq!(body["error"]["field"], "scenario.hand.tip_radius_m");
        let (status, _, body) = call(
            &app,
            post("/api/v1/jobs", r#"{"scenario": {"duration_secs": NaN}}"#),
        )
        .await;
        assert_eq!(status, StatusCode::BAD_REQUEST, "NaN is not JSON: {body}");
        s["hand"]["colour"] = serde_json::json!("red");
        let (status, _, body) = submit_scenario(&app, &s).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(
            body["error"]["message"]
                .as_str()
                .unwrap()
                .contains("colour"),
            "{body}"
        );
        let big = format!(r#"{{"preset": "{}"}}"#, "x".repeat(5000));
        let (status, _, body) = call(&app, post("/api/v1/jobs", big)).await;
        assert_eq!(status, StatusCode::PAYLOAD_TOO_LARGE);
        assert_error(&body, "too_large");
        let (status, _, body) = call(&app, get("/api/v1/jobs?state=done")).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(body["error"]["field"], "state");
        let (status, _, body) = call(&app, get("/api/v1/jobs?limit=0")).await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(body["error"]["field"], "limit");
        let (status, _, _) = call(&app, get("/api/v1/jobs/unknown")).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
        let (status, _, body) = call(&app, post("/api/v1/jobs/unknown/cancel", "")).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
        assert_error(&body, "not_found");
    }

    #[tokio::test]
    async fn a_submission_is_accepted_stored_and_idempotent_and_writes_need_the_token() {
        let app = test_app(Some("s3cret"), 1 << 20);
        let body = r#"{"preset": "fig7_shaping_90"}"#;
        let (status, _, err) = call(&app, post("/api/v1/jobs", body)).await;
        assert_eq!(status, StatusCode::UNAUTHORIZED);
        assert_error(&err, "unauthorized");
        let with_token = |key: &str| {
            Request::post("/api/v1/jobs")
                .header(header::AUTHORIZATION, "Bearer s3cret")
                .header("idempotency-key", key)
                .body(Body::from(body))
                .unwrap()
        };
        let (status, headers, job) = call(&app, with_token("k1")).await;
        assert_eq!(status, StatusCode::ACCEPTED);
        let id = job["id"].as_str().unwrap().to_owned();
        assert_eq!(id.len(), 32);
        assert_eq!(headers[header::LOCATION], format!("/api/v1/jobs/{id}"));
        assert_eq!(job["state"], "queued");
        assert_eq!(job["kind"], "run");
        assert_eq!(job["progress"]["total"], 5001);
        assert!(
            job["content_hash"]
                .as_str()
                .unwrap()
                .starts_with("fnv1a64:")
        );
        let (_, _, again) = call(&app, with_token("k1")).await;
        assert_eq!(again["id"], id.as_str(), "same key, same job");
        let (_, _, other) = call(&app, with_token("k2")).await;
        assert_ne!(other["id"], id.as_str());
        // Reading stays open.
        let (status, _, read) = call(&app, get(&format!("/api/v1/jobs/{id}"))).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(read["id"], id.as_str());
        let (_, _, page) = call(&app, get("/api/v1/jobs?limit=1")).await;
        assert_eq!(page["jobs"].as_array().unwrap().len(), 1);
        let next = page["next"].as_str().unwrap();
        let (_, _, page2) = call(&app, get(&format!("/api/v1/jobs?limit=1&after={next}"))).await;
        assert_eq!(page2["jobs"][0]["id"], other["id"]);
        // No workers in this test: the job waits; results are a conflict until it succeeds.
        let (status, _, _) = call(&app, get(&format!("/api/v1/jobs/{id}/summary"))).await;
        assert_eq!(status, StatusCode::CONFLICT);
        let delete = || {
            Request::delete(format!("/api/v1/jobs/{id}"))
                .header(header::AUTHORIZATION, "Bearer s3cret")
                .body(Body::empty())
                .unwrap()
        };
        let (status, _, _) = call(&app, delete()).await;
        assert_eq!(status, StatusCode::CONFLICT, "a queued job is not deleted");
        let cancel = |token: &str| {
            Request::post(format!("/api/v1/jobs/{id}/cancel"))
                .header(header::AUTHORIZATION, format!("Bearer {token}"))
                .body(Body::empty())
                .unwrap()
        };
        let (status, _, _) = call(&app, cancel("wrong")).await;
        assert_eq!(status, StatusCode::UNAUTHORIZED);
        let (status, _, canceled) = call(&app, cancel("s3cret")).await;
        assert_eq!(status, StatusCode::OK);
        assert_eq!(canceled["state"], "canceled");
        let (status, _, body) = call(&app, cancel("s3cret")).await;
        assert_eq!(status, StatusCode::CONFLICT);
        assert_error(&body, "conflict");
        let (status, _, _) = call(&app, delete()).await;
        assert_eq!(status, StatusCode::NO_CONTENT);
        let (status, _, _) = call(&app, get(&format!("/api/v1/jobs/{id}"))).await;
        assert_eq!(status, StatusCode::NOT_FOUND);
    }

    #[tokio::test]
    async fn the_equilibrium_predictor_agrees_with_the_papers_theory() {
        let app = test_app(None, 1 << 20);
        let (status, _, eq) = call(
            &app,
            post("/api/v1/equilibrium", r#"{"preset": "fig6_shaping_0"}"#),
        )
        .await;
        assert_eq!(status, StatusCode::OK, "{eq}");
        for i in 0..2 {
            let f = eq["final"]["contact_force_n"][i].as_f64().unwrap();
            assert!((f - 4.0).abs() < 1e-6, "f_c = {f}");
        }
        let phi0 = eq["final"]["phi0_deg"].as_f64().unwrap();
        assert!((phi0 - -14.19).abs() < 0.01, "φ0 = {phi0}");
        assert!(
            eq["equilibrium"]
                .as_array()
                .unwrap()
                .iter()
                .all(|c| c["holds"] == true)
        );
        let (status, _, err) = call(
            &app,
            post("/api/v1/equilibrium", r#"{"preset": "fig4_tactile"}"#),
        )
        .await;
        assert_eq!(status, StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(err["error"]["field"], "scenario.controller.law");
    }

    #[tokio::test]
    async fn a_full_queue_answers_503_with_retry_after() {
        let limits = JobLimits {
            max_queued: 1,
            ..JobLimits::default()
        };
        let app = test_app_with(None, 1 << 20, std::path::Path::new("/nonexistent"), limits);
        let body = r#"{"preset": "fig7_shaping_90"}"#;
        let (status, _, _) = call(&app, post("/api/v1/jobs", body)).await;
        assert_eq!(status, StatusCode::ACCEPTED);
        let (status, headers, err) = call(&app, post("/api/v1/jobs", body)).await;
        assert_eq!(status, StatusCode::SERVICE_UNAVAILABLE);
        assert_error(&err, "busy");
        assert!(
            headers[header::RETRY_AFTER]
                .to_str()
                .unwrap()
                .parse::<u32>()
                .unwrap()
                > 0
        );
    }

    #[tokio::test]
    async fn static_files_are_served_from_the_web_folder_only() {
        let root = std::env::temp_dir().join(format!("grasplab-web-{}", std::process::id()));
        let web = root.join("web");
        std::fs::create_dir_all(&web).unwrap();
        std::fs::write(web.join("index.html"), "<h1>playground</h1>").unwrap();
        std::fs::write(root.join("secret.txt"), "secret").unwrap();
        let app = test_app_serving(None, 1 << 20, &web);
        let response = app.clone().oneshot(get("/")).await.unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        let body = response.into_body().collect().await.unwrap().to_bytes();
        assert_eq!(&body[..], b"<h1>playground</h1>");
        for uri in [
            "/../secret.txt",
            "/%2e%2e/secret.txt",
            "/..%2fsecret.txt",
            "/web/../../secret.txt",
        ] {
            let response = app.clone().oneshot(get(uri)).await.unwrap();
            assert_eq!(response.status(), StatusCode::NOT_FOUND, "{uri}");
        }
        let _ = std::fs::remove_dir_all(&root);
    }

    #[tokio::test]
    async fn health_readiness_and_metrics_answer() {
        let app = test_app(None, 1 << 20);
        let response = app.clone().oneshot(get("/healthz")).await.unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        assert!(response.headers().contains_key("x-request-id"));
        let response = app.clone().oneshot(get("/readyz")).await.unwrap();
        assert_eq!(response.status(), StatusCode::OK);
        let response = app.clone().oneshot(get("/metrics")).await.unwrap();
        let text = String::from_utf8(
            response
                .into_body()
                .collect()
                .await
                .unwrap()
                .to_bytes()
                .to_vec(),
        )
        .unwrap();
        assert!(text.contains("grasplab_jobs{state=\"queued\"} 0"), "{text}");
        assert!(
            text.contains("grasplab_http_request_seconds_count{status=\"2xx\"} 2"),
            "{text}"
        );
    }

    #[tokio::test]
    async fn recordings_need_the_rerun_feature_and_are_documented_with_it() {
        let app = test_app(None, 1 << 20);
        let uri = "/api/v1/jobs/0123456789abcdef0123456789abcdef/recording.rrd";
        let (status, _, body) = call(&app, get(uri)).await;
        let (_, _, doc) = call(&app, get("/api/v1/openapi.json")).await;
        let documented = doc["paths"]["/api/v1/jobs/{id}/recording.rrd"].is_object();
        if cfg!(feature = "rerun") {
            assert_eq!(status, StatusCode::NOT_FOUND);
            assert_error(&body, "not_found");
            assert!(documented);
        } else {
            assert_eq!(status, StatusCode::NOT_IMPLEMENTED);
            assert_error(&body, "not_implemented");
            let message = body["error"]["message"].as_str().unwrap();
            assert!(message.contains("--features rerun"), "{message}");
            assert!(
                !documented,
                "no recording route in the document without the feature"
            );
        }
    }
}
