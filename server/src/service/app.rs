//! The router: `app()` builds it (API, WebSockets, health, metrics, static files and the
//! middleware stack). Invariant: no physics here — every computation is a call into sim-core.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{HeaderName, HeaderValue, Method, StatusCode};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::{Router, routing::get};
use tower_http::cors::{AllowOrigin, CorsLayer};
use tower_http::request_id::{
    MakeRequestId, PropagateRequestIdLayer, RequestId, SetRequestIdLayer,
};
use tower_http::services::{ServeDir, ServeFile};
use tower_http::timeout::TimeoutLayer;
use tower_http::trace::TraceLayer;

use crate::service::error::ApiError;
use crate::service::metrics::{self, Gauges};
use crate::service::ready;
use crate::service::shed::{RunAccess, ShedLimits, Shedding};
use crate::service::state::AppState;
use crate::service::store::JobState;

/// Everything `app()` needs besides the state.
pub struct AppOptions {
    /// Folder of the static files (the playground).
    pub web_dir: std::path::PathBuf,
    /// Origins allowed by CORS (empty: CORS off).
    pub cors_origins: Vec<String>,
    /// Time limit until a response starts.
    pub request_timeout: Duration,
    /// Bounds of the costly requests.
    pub shed: ShedLimits,
    /// Whether `/live` and `POST /equilibrium` go without the token.
    pub anonymous_live: bool,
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

async fn metrics(State(state): State<AppState>) -> Result<Response, ApiError> {
    let jobs_by_state = state.jobs.counts().await?;
    let queued = jobs_by_state
        .iter()
        .filter(|(s, _)| *s == JobState::Queued)
        .map(|(_, n)| usize::try_from(*n).unwrap_or(usize::MAX))
        .sum();
    let gauges = Gauges {
        queue: (queued, state.jobs.running()),
        jobs_by_state,
        live_sessions: state.live.active_sessions(),
        live_frames: (state.live.frames_sent(), state.live.frames_merged()),
        live_samples_missed: state.live.samples_missed(),
    };
    Ok((
        [(
            axum::http::header::CONTENT_TYPE,
            HeaderValue::from_static("text/plain; version=0.0.4"),
        )],
        metrics::label_replica(&state.metrics.render(&gauges), &state.replica_id),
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
            crate::service::jobs::random_id()
                .map_or_else(|_| "req".into(), |id| id[..8].to_owned()),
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
    let shed = Shedding::new(options.shed);
    let access = RunAccess {
        token: state.token.clone(),
        anonymous: options.anonymous_live,
    };
    let api = crate::service::api::routes(&shed, &access)
        .with_state(state.clone())
        .merge(crate::service::live::routes(
            state.live.clone(),
            &shed,
            &access,
        ))
        .method_not_allowed_fallback(crate::service::api::method_not_allowed);
    let operations = Router::new()
        .route("/healthz", get(healthz))
        .route("/readyz", get(ready::readyz))
        .route("/metrics", get(metrics))
        .with_state(state.clone());
    let mut router = Router::new()
        .nest("/api/v1", api)
        // Swagger UI over `/api/v1/openapi.json` (web/api-docs.html, web/vendor/swagger-ui).
        .route_service(
            "/api/docs",
            ServeFile::new(options.web_dir.join("api-docs.html")),
        )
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
                tracing::info_span!("request", method = %req.method(), uri = %crate::service::shed::logged_uri(req.uri()), request_id = %id)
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

#[cfg(test)]
mod tests {
    use axum::body::Body;
    use axum::http::{Request, header};
    use http_body_util::BodyExt as _;
    use tokio::sync::watch;
    use tower::ServiceExt as _;

    use super::*;
    use crate::service::jobs::{JobLimits, Jobs};
    use crate::service::live::{Live, LiveLimits};
    use crate::service::metrics::Metrics;
    use crate::service::store::{JobStore, SqliteStore};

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
            database: Arc::from("sqlite://:memory:"),
            replica_id: Arc::from("test-1"),
        };
        app(
            &state,
            &AppOptions {
                web_dir: web_dir.to_path_buf(),
                cors_origins: Vec::new(),
                request_timeout: Duration::from_secs(10),
                shed: ShedLimits::default(),
                anonymous_live: false,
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
        assert_eq!(
            schema["$id"], "/api/v1/schema/scenario.json",
            "its own path"
        );
        let file = include_str!("../../../schemas/scenario.schema.json");
        assert_eq!(
            schema,
            serde_json::from_str::<serde_json::Value>(file).unwrap(),
            "the committed file"
        );
        let (_, _, schema) = call(&app, get("/api/v1/schema/sweep.json")).await;
        assert!(schema["properties"]["parameters"].is_object());
        assert_eq!(schema["$id"], "/api/v1/schema/sweep.json", "its own path");
        let file = include_str!("../../../schemas/sweep.schema.json");
        assert_eq!(
            schema,
            serde_json::from_str::<serde_json::Value>(file).unwrap(),
            "the committed file"
        );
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
        std::fs::write(web.join("api-docs.html"), "<h1>API</h1>").unwrap();
        let response = app.clone().oneshot(get("/api/docs")).await.unwrap();
        assert_eq!(response.status(), StatusCode::OK, "/api/docs");
        let body = response.into_body().collect().await.unwrap().to_bytes();
        assert_eq!(&body[..], b"<h1>API</h1>", "/api/docs is web/api-docs.html");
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
        assert!(
            text.contains("grasplab_jobs{replica=\"test-1\",state=\"queued\"} 0"),
            "{text}"
        );
        assert!(
            text.contains(
                "grasplab_http_request_seconds_count{replica=\"test-1\",status=\"2xx\"} 2"
            ),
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
