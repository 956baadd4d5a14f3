//! The REST API under `/api/v1`: presets, schemas, jobs and their results, the equilibrium
//! predictor, and the job events WebSocket; its OpenAPI 3 document is generated from these
//! handlers. Invariant: every failure leaves as an [`ApiError`] (one JSON shape, logged once).

use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;

use axum::body::{Body, Bytes};
use axum::extract::rejection::{BytesRejection, QueryRejection};
use axum::extract::ws::{CloseFrame, Message, WebSocket, WebSocketUpgrade};
use axum::extract::{FromRequestParts, Path, Query, State};
use axum::http::request::Parts;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::{Json, Router, routing};
use serde::Serialize;
use sim_core::equilibrium::EquilibriumOptions;
use sim_core::observe::SettleBands;
use sim_core::scenario::{Scenario, Sweep, presets};
use tokio::sync::mpsc;
use utoipa::OpenApi;

use crate::app::AppState;
use crate::error::{ApiError, ErrorBody};
use crate::jobs::{Job, JobInput, parse_job_input};
use crate::store::{JobState, JobStore};
use crate::summary::{Check, Final};

/// The API's routes, to be nested under `/api/v1`.
pub fn routes() -> Router<AppState> {
    use routing::{get, post};
    Router::new()
        .route("/openapi.json", get(openapi))
        .route("/schema/scenario.json", get(scenario_schema))
        .route("/schema/sweep.json", get(sweep_schema))
        .route("/presets", get(list_presets))
        .route("/presets/{name}", get(get_preset))
        .route("/jobs", get(list_jobs).post(submit_job))
        .route("/jobs/{id}", get(get_job).delete(delete_job))
        .route("/jobs/{id}/cancel", post(cancel_job))
        .route("/jobs/{id}/summary", get(job_summary))
        .route("/jobs/{id}/samples.csv", get(samples_csv))
        .route("/jobs/{id}/samples.json", get(samples_json))
        .route("/jobs/{id}/figures", get(list_figures))
        .route("/jobs/{id}/figures/{file}", get(get_figure))
        .route("/jobs/{id}/recording.rrd", get(get_recording))
        .route("/jobs/{id}/events", get(job_events))
        .route("/equilibrium", post(equilibrium))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
}

async fn not_found() -> ApiError {
    ApiError::not_found("route")
}

async fn method_not_allowed() -> ApiError {
    ApiError::Malformed {
        message: "this method is not allowed on this route".into(),
    }
}

/// The OpenAPI document.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "grasplab",
        description = "Simulation service for the sensorless two-finger grasp of `shared/paper.md`: batch jobs (runs and sweeps), results, figures, the equilibrium predictor. Live sessions: the WebSocket `GET /api/v1/live` (see docs/live-protocol.md).",
    ),
    paths(
        list_presets,
        get_preset,
        scenario_schema,
        sweep_schema,
        submit_job,
        list_jobs,
        get_job,
        cancel_job,
        delete_job,
        job_summary,
        samples_csv,
        samples_json,
        list_figures,
        get_figure,
        job_events,
        equilibrium
    ),
    components(schemas(Job, ErrorBody, PresetInfo, JobList, JobRequest, FigureList))
)]
pub struct ApiDoc;

/// The paths that only a build with the `rerun` feature has.
#[cfg(feature = "rerun")]
#[derive(OpenApi)]
#[openapi(paths(get_recording), components(schemas(RrdFile)))]
struct RerunApiDoc;

/// The OpenAPI document of this build (with the recording route when it has the `rerun`
/// feature).
pub fn openapi_doc() -> utoipa::openapi::OpenApi {
    #[cfg_attr(
        not(feature = "rerun"),
        expect(unused_mut, reason = "merged with the feature")
    )]
    let mut doc = ApiDoc::openapi();
    #[cfg(feature = "rerun")]
    doc.merge(RerunApiDoc::openapi());
    doc
}

async fn openapi() -> Response {
    json_text(openapi_doc().to_pretty_json().unwrap_or_default())
}

fn json_text(text: String) -> Response {
    (
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        text,
    )
        .into_response()
}

fn schema_text<T: schemars::JsonSchema>() -> Response {
    let schema = schemars::schema_for!(T);
    json_text(serde_json::to_string_pretty(&schema).unwrap_or_default())
}

/// JSON Schema (2020-12) of a scenario file.
#[utoipa::path(get, path = "/api/v1/schema/scenario.json", tag = "schemas",
    responses((status = 200, description = "JSON Schema of a scenario", body = Object)))]
async fn scenario_schema() -> Response {
    schema_text::<Scenario>()
}

/// JSON Schema (2020-12) of a sweep file.
#[utoipa::path(get, path = "/api/v1/schema/sweep.json", tag = "schemas",
    responses((status = 200, description = "JSON Schema of a sweep", body = Object)))]
async fn sweep_schema() -> Response {
    schema_text::<Sweep>()
}

/// A built-in scenario.
#[derive(Serialize, utoipa::ToSchema)]
pub struct PresetInfo {
    /// Its name, e.g. `fig7_shaping_90`.
    name: String,
    /// What it shows.
    description: Option<String>,
    /// Where its scenario is.
    href: String,
}

/// The built-in scenarios (the paper's simulated figures).
#[utoipa::path(get, path = "/api/v1/presets", tag = "presets",
    responses((status = 200, description = "The presets", body = [PresetInfo])))]
async fn list_presets() -> Json<Vec<PresetInfo>> {
    Json(
        presets::names()
            .iter()
            .filter_map(|name| presets::get(name))
            .map(|s| PresetInfo {
                href: format!("/api/v1/presets/{}", s.name),
                name: s.name,
                description: s.description,
            })
            .collect(),
    )
}

/// One preset, as a scenario.
#[utoipa::path(get, path = "/api/v1/presets/{name}", tag = "presets",
    params(("name" = String, Path, description = "Preset name")),
    responses((status = 200, description = "The scenario", body = Object),
              (status = 404, description = "No such preset", body = ErrorBody)))]
async fn get_preset(Path(name): Path<String>) -> Result<Response, ApiError> {
    let s = presets::get(&name).ok_or_else(|| ApiError::not_found(format!("preset {name}")))?;
    Ok(json_text(s.to_json_pretty()))
}

/// The body of `POST /jobs`: exactly one of the three.
#[derive(Serialize, utoipa::ToSchema)]
pub struct JobRequest {
    /// A scenario (see `/api/v1/schema/scenario.json`).
    #[schema(value_type = Option<Object>)]
    scenario: Option<serde_json::Value>,
    /// A preset's name.
    preset: Option<String>,
    /// A sweep (see `/api/v1/schema/sweep.json`).
    #[schema(value_type = Option<Object>)]
    sweep: Option<serde_json::Value>,
}

/// Write access: the bearer token, when the server has one.
pub struct WriteAccess;

impl FromRequestParts<AppState> for WriteAccess {
    type Rejection = ApiError;

    async fn from_request_parts(parts: &mut Parts, state: &AppState) -> Result<Self, ApiError> {
        let Some(token) = state.token.as_deref() else {
            return Ok(Self);
        };
        let given = parts
            .headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        match given {
            Some(given) if constant_time_eq(given.as_bytes(), token.as_bytes()) => Ok(Self),
            _ => Err(ApiError::Unauthorized),
        }
    }
}

/// Compares without an early exit, so timing does not tell how much of a guess was right.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0_u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn body_bytes(body: Result<Bytes, BytesRejection>, limit: usize) -> Result<Bytes, ApiError> {
    body.map_err(|e| {
        if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::TooLarge { limit_bytes: limit }
        } else {
            ApiError::Malformed {
                message: e.body_text(),
            }
        }
    })
}

/// Submits a run (a scenario or a preset) or a sweep. Validated in full before it is queued;
/// with an `Idempotency-Key`, a retry returns the job of the first submission.
#[utoipa::path(post, path = "/api/v1/jobs", tag = "jobs",
    request_body(content = JobRequest, description = "`{\"scenario\": …}`, `{\"preset\": \"fig7_shaping_90\"}` or `{\"sweep\": …}`"),
    params(("Idempotency-Key" = Option<String>, Header, description = "Makes a retried submission return the same job")),
    responses((status = 202, description = "Accepted; `Location` is the job", body = Job),
              (status = 400, description = "Malformed body", body = ErrorBody),
              (status = 401, description = "Token required", body = ErrorBody),
              (status = 409, description = "Idempotency key reused for other content", body = ErrorBody),
              (status = 413, description = "Body too large", body = ErrorBody),
              (status = 422, description = "Invalid scenario or sweep (the field is named)", body = ErrorBody),
              (status = 503, description = "Queue full (`Retry-After`)", body = ErrorBody)),
    security((), ("bearer" = [])))]
async fn submit_job(
    State(state): State<AppState>,
    _: WriteAccess,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = body_bytes(body, state.max_body_bytes)?;
    let key = match headers.get("idempotency-key") {
        None => None,
        Some(v) => {
            let k = v.to_str().ok().filter(|k| !k.is_empty() && k.len() <= 200);
            Some(
                k.ok_or_else(|| ApiError::InvalidField {
                    field: "Idempotency-Key".into(),
                    reason: "must be 1 to 200 visible ASCII characters".into(),
                })?
                .to_owned(),
            )
        }
    };
    let input: JobInput = parse_job_input(&body)?;
    let (job, _new) = state.jobs.submit(input, key).await?;
    let location = format!("/api/v1/jobs/{}", job.id);
    Ok((
        StatusCode::ACCEPTED,
        [(header::LOCATION, location)],
        Json(job),
    )
        .into_response())
}

/// A page of jobs.
#[derive(Serialize, utoipa::ToSchema)]
pub struct JobList {
    /// The jobs, oldest first.
    jobs: Vec<Job>,
    /// Pass as `after` for the next page; absent on the last page.
    next: Option<String>,
}

/// Lists jobs, oldest first, optionally of one state; paginated by the `after` cursor.
#[utoipa::path(get, path = "/api/v1/jobs", tag = "jobs",
    params(("state" = Option<String>, Query, description = "queued, running, succeeded, failed or canceled"),
           ("limit" = Option<u32>, Query, description = "1 to 1000, default 100"),
           ("after" = Option<String>, Query, description = "The `next` cursor of the previous page")),
    responses((status = 200, description = "A page", body = JobList),
              (status = 422, description = "Bad query", body = ErrorBody)))]
async fn list_jobs(
    State(state): State<AppState>,
    query: Result<Query<HashMap<String, String>>, QueryRejection>,
) -> Result<Json<JobList>, ApiError> {
    let Query(q) = query.map_err(|e| ApiError::Malformed {
        message: e.body_text(),
    })?;
    if let Some(k) = q
        .keys()
        .find(|k| !["state", "limit", "after"].contains(&k.as_str()))
    {
        return Err(ApiError::InvalidField {
            field: k.clone(),
            reason: "unknown query parameter (state, limit, after)".into(),
        });
    }
    let job_state = q
        .get("state")
        .map(|s| {
            JobState::from_key(s).ok_or_else(|| ApiError::InvalidField {
                field: "state".into(),
                reason: format!(
                    "must be queued, running, succeeded, failed or canceled, got {s:?}"
                ),
            })
        })
        .transpose()?;
    let limit = q
        .get("limit")
        .map(|l| {
            l.parse::<u32>()
                .ok()
                .filter(|l| (1..=1000).contains(l))
                .ok_or_else(|| ApiError::InvalidField {
                    field: "limit".into(),
                    reason: format!("must be an integer from 1 to 1000, got {l:?}"),
                })
        })
        .transpose()?
        .unwrap_or(100);
    let after = q
        .get("after")
        .map(|a| {
            a.parse::<i64>().map_err(|_| ApiError::InvalidField {
                field: "after".into(),
                reason: format!("must be the `next` cursor of a previous page, got {a:?}"),
            })
        })
        .transpose()?
        .unwrap_or(0);
    let (jobs, next) = state.jobs.list(job_state, after, limit).await?;
    Ok(Json(JobList {
        jobs,
        next: next.map(|n| n.to_string()),
    }))
}

/// A job: its state, progress and error.
#[utoipa::path(get, path = "/api/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "The job", body = Job),
              (status = 404, description = "No such job", body = ErrorBody)))]
async fn get_job(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Job>, ApiError> {
    Ok(Json(state.jobs.get(&id).await?))
}

/// Cancels a queued or running job (it stops within a few milliseconds of simulated work).
#[utoipa::path(post, path = "/api/v1/jobs/{id}/cancel", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "The canceled job", body = Job),
              (status = 401, description = "Token required", body = ErrorBody),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Already finished", body = ErrorBody)),
    security((), ("bearer" = [])))]
async fn cancel_job(
    State(state): State<AppState>,
    _: WriteAccess,
    Path(id): Path<String>,
) -> Result<Json<Job>, ApiError> {
    Ok(Json(state.jobs.cancel(&id).await?))
}

/// Deletes a finished job and its results.
#[utoipa::path(delete, path = "/api/v1/jobs/{id}", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 204, description = "Deleted"),
              (status = 401, description = "Token required", body = ErrorBody),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not finished; cancel it first", body = ErrorBody)),
    security((), ("bearer" = [])))]
async fn delete_job(
    State(state): State<AppState>,
    _: WriteAccess,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    state.jobs.delete(&id).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// The summary: for a run, what `grasplab run --json` prints; for a sweep, one row per run.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/summary", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "The summary", body = Object),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not succeeded (yet)", body = ErrorBody)))]
async fn job_summary(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    Ok(json_text(state.jobs.summary(&id).await?))
}

/// Rows read from the store per chunk of a streamed download.
const ROWS_PER_CHUNK: u32 = 500;

/// Streams a job's rows, formatted chunk by chunk on a blocking thread; memory stays bounded
/// by a few chunks whatever the size of the result.
fn stream_rows(
    store: Arc<dyn JobStore>,
    id: String,
    format: fn(&str, bool) -> String,
    head: String,
    tail: &'static str,
) -> Body {
    let (tx, rx) = mpsc::channel::<Result<Bytes, std::io::Error>>(4);
    tokio::task::spawn_blocking(move || {
        if tx.blocking_send(Ok(Bytes::from(head))).is_err() {
            return;
        }
        let mut from = 0_u64;
        loop {
            let rows = match store.rows(&id, from, ROWS_PER_CHUNK) {
                Ok(rows) => rows,
                Err(e) => {
                    tracing::error!(job = %id, error = %e, "cannot read rows");
                    let _ = tx.blocking_send(Err(std::io::Error::other("storage failure")));
                    return;
                }
            };
            if rows.is_empty() {
                break;
            }
            let mut chunk = String::new();
            for (k, line) in rows.iter().enumerate() {
                chunk.push_str(&format(line, from == 0 && k == 0));
            }
            from += rows.len() as u64;
            if tx.blocking_send(Ok(Bytes::from(chunk))).is_err() {
                return;
            }
        }
        let _ = tx.blocking_send(Ok(Bytes::from_static(tail.as_bytes())));
    });
    Body::from_stream(futures_util::stream::unfold(rx, |mut rx| async move {
        rx.recv().await.map(|item| (item, rx))
    }))
}

/// The samples of a run (one row per sample, one column per observable, units in the header),
/// or the table of a sweep (one row per run), as CSV. Streamed.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/samples.csv", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "CSV", content_type = "text/csv", body = String),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not succeeded (yet)", body = ErrorBody)))]
async fn samples_csv(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    state.jobs.require_succeeded(&id).await?;
    let header = result_header(&state, &id).await?;
    let head = format!("{header}\n");
    let body = stream_rows(
        state.jobs.store(),
        id.clone(),
        |line, _| format!("{line}\n"),
        head,
        "",
    );
    Ok((
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("text/csv; charset=utf-8"),
            ),
            (
                header::CONTENT_DISPOSITION,
                HeaderValue::from_str(&format!("attachment; filename=\"{id}.csv\""))
                    .unwrap_or_else(|_| HeaderValue::from_static("attachment")),
            ),
        ],
        body,
    )
        .into_response())
}

async fn result_header(state: &AppState, id: &str) -> Result<String, ApiError> {
    let store = state.jobs.store();
    let key = id.to_owned();
    tokio::task::spawn_blocking(move || store.header(&key))
        .await
        .map_err(ApiError::internal)?
        .map_err(ApiError::internal)?
        .ok_or_else(|| ApiError::not_found(format!("results of job {id}")))
}

/// Splits one CSV line (cells quoted with `"` may hold commas; `""` is a quote).
fn csv_cells(line: &str) -> Vec<String> {
    let mut cells = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => cells.push(std::mem::take(&mut cell)),
            (c, _) => cell.push(c),
        }
    }
    cells.push(cell);
    cells
}

/// A CSV line as a JSON array: numbers as numbers, empty cells as null, other text as strings.
fn json_row(line: &str, first: bool) -> String {
    let values: Vec<serde_json::Value> = csv_cells(line)
        .into_iter()
        .map(|c| {
            if c.is_empty() {
                serde_json::Value::Null
            } else if let Some(n) = c.parse::<f64>().ok().and_then(serde_json::Number::from_f64) {
                serde_json::Value::Number(n)
            } else {
                serde_json::Value::String(c)
            }
        })
        .collect();
    let sep = if first { "" } else { "," };
    format!("{sep}\n{}", serde_json::Value::Array(values))
}

/// The same rows as `samples.csv`, as JSON: `{"columns": [...], "rows": [[...], ...]}`.
/// Streamed.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/samples.json", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "`{\"columns\": [...], \"rows\": [[...]]}`", body = Object),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not succeeded (yet)", body = ErrorBody)))]
async fn samples_json(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    state.jobs.require_succeeded(&id).await?;
    let header = result_header(&state, &id).await?;
    let columns = serde_json::Value::from(csv_cells(&header));
    let head = format!("{{\"columns\":{columns},\"rows\":[");
    let body = stream_rows(state.jobs.store(), id, json_row, head, "\n]}\n");
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("application/json"),
        )],
        body,
    )
        .into_response())
}

/// The figures a run job offers.
#[derive(Serialize, utoipa::ToSchema)]
pub struct FigureList {
    /// `{name, href}` of each figure.
    figures: Vec<HashMap<&'static str, String>>,
}

/// The figures of a run (the plots of `grasplab reproduce`).
#[utoipa::path(get, path = "/api/v1/jobs/{id}/figures", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "Names and links", body = FigureList),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not a succeeded run", body = ErrorBody)))]
async fn list_figures(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<FigureList>, ApiError> {
    succeeded_run(&state, &id, "figures").await?;
    Ok(Json(FigureList {
        figures: crate::job_figures::NAMES
            .iter()
            .map(|n| {
                HashMap::from([
                    ("name", (*n).to_owned()),
                    ("href", format!("/api/v1/jobs/{id}/figures/{n}.svg")),
                ])
            })
            .collect(),
    }))
}

/// One figure of a run, as SVG (rendered on first request, then kept).
#[utoipa::path(get, path = "/api/v1/jobs/{id}/figures/{file}", tag = "results",
    params(("id" = String, Path, description = "Job id"),
           ("file" = String, Path, description = "`<name>.svg`, a name from `/figures`")),
    responses((status = 200, description = "SVG", content_type = "image/svg+xml", body = String),
              (status = 404, description = "No such job or figure", body = ErrorBody),
              (status = 409, description = "Not a succeeded run", body = ErrorBody)))]
async fn get_figure(
    State(state): State<AppState>,
    Path((id, file)): Path<(String, String)>,
) -> Result<Response, ApiError> {
    let name = file
        .strip_suffix(".svg")
        .filter(|n| crate::job_figures::NAMES.contains(n))
        .ok_or_else(|| ApiError::not_found(format!("figure {file}")))?
        .to_owned();
    let job = succeeded_run(&state, &id, "figures").await?;
    let store = state.jobs.store();
    let svg = tokio::task::spawn_blocking(move || {
        crate::job_figures::figure(store.as_ref(), &job, &name)
    })
    .await
    .map_err(ApiError::internal)??;
    Ok((
        [(
            header::CONTENT_TYPE,
            HeaderValue::from_static("image/svg+xml"),
        )],
        svg,
    )
        .into_response())
}

/// A succeeded run job, for results only runs have (`what`: e.g. `figures`).
///
/// # Errors
/// 404 unknown; 409 not succeeded, or a sweep.
async fn succeeded_run(
    state: &AppState,
    id: &str,
    what: &str,
) -> Result<crate::store::StoredJob, ApiError> {
    let job = state.jobs.require_succeeded(id).await?;
    if job.kind != crate::store::JobKind::Run {
        return Err(ApiError::Conflict(format!(
            "{what} exist for runs, not sweeps"
        )));
    }
    Ok(job)
}

/// The bytes of an `.rrd` file (Rerun 0.33).
#[cfg(feature = "rerun")]
#[derive(utoipa::ToSchema)]
#[schema(value_type = String, format = Binary)]
pub struct RrdFile(Vec<u8>);

#[cfg(feature = "rerun")]
impl IntoResponse for RrdFile {
    fn into_response(self) -> Response {
        (
            [(
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/octet-stream"),
            )],
            self.0,
        )
            .into_response()
    }
}

/// A run's Rerun recording (`.rrd`, Rerun 0.33; see docs/rerun.md): the scene on a `sim_time`
/// timeline, every observable as scalars, a blueprint, the scenario and the equilibrium report.
/// Made on first request by re-running the job's scenario (runs are deterministic), at most
/// 20 000 samples and 2 000 scenes (longer runs are thinned), then kept.
#[cfg_attr(feature = "rerun", utoipa::path(get, path = "/api/v1/jobs/{id}/recording.rrd", tag = "results",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 200, description = "The recording", content_type = "application/octet-stream", body = RrdFile),
              (status = 404, description = "No such job", body = ErrorBody),
              (status = 409, description = "Not a succeeded run", body = ErrorBody))))]
async fn get_recording(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    #[cfg(feature = "rerun")]
    {
        let job = succeeded_run(&state, &id, "recordings").await?;
        let store = state.jobs.store();
        let bytes =
            tokio::task::spawn_blocking(move || crate::rerun::job_recording(store.as_ref(), &job))
                .await
                .map_err(ApiError::internal)??;
        Ok(RrdFile(bytes).into_response())
    }
    #[cfg(not(feature = "rerun"))]
    {
        let _ = (state, id);
        Err(ApiError::NotImplemented(
            "Rerun recordings: this server was built without the `rerun` feature \
             (cargo build --release -p grasplab --features rerun)"
                .into(),
        ))
    }
}

/// Interval of WebSocket pings on event streams.
const PING_EVERY: Duration = Duration::from_secs(20);

/// A job's events as they happen (WebSocket, JSON text messages): first `{"type":"job"}` with
/// the current state, then `progress` / `samples` (a run's new samples with their columns) and
/// `job` on every state change; `lagged` when a slow reader missed events. Closes (1000) after
/// the final state.
#[utoipa::path(get, path = "/api/v1/jobs/{id}/events", tag = "jobs",
    params(("id" = String, Path, description = "Job id")),
    responses((status = 101, description = "WebSocket upgrade"),
              (status = 404, description = "No such job", body = ErrorBody)))]
async fn job_events(
    State(state): State<AppState>,
    Path(id): Path<String>,
    ws: WebSocketUpgrade,
) -> Result<Response, ApiError> {
    let sub = state.jobs.subscribe(&id).await?;
    let shutdown = state.shutdown.clone();
    Ok(ws
        .max_message_size(state.max_ws_message_bytes)
        .on_upgrade(move |socket| follow_job(socket, sub, shutdown)))
}

fn close(code: u16, reason: &'static str) -> Message {
    Message::Close(Some(CloseFrame {
        code,
        reason: reason.into(),
    }))
}

async fn follow_job(
    mut socket: WebSocket,
    sub: crate::jobs::Subscription,
    mut shutdown: tokio::sync::watch::Receiver<bool>,
) {
    if socket
        .send(Message::Text(sub.current.text.to_string().into()))
        .await
        .is_err()
    {
        return;
    }
    let Some(mut events) = sub.events else {
        let _ = socket.send(close(1000, "the job has finished")).await;
        return;
    };
    let mut ping = tokio::time::interval(PING_EVERY);
    ping.tick().await;
    let stopping = async move {
        let _ = shutdown.wait_for(|s| *s).await;
    };
    tokio::pin!(stopping);
    loop {
        tokio::select! {
            event = events.recv() => match event {
                Ok(event) => {
                    if socket.send(Message::Text(event.text.to_string().into())).await.is_err() {
                        return;
                    }
                    if event.is_final {
                        let _ = socket.send(close(1000, "the job has finished")).await;
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Lagged(missed)) => {
                    let text = serde_json::json!({ "type": "lagged", "missed": missed }).to_string();
                    if socket.send(Message::Text(text.into())).await.is_err() {
                        return;
                    }
                }
                Err(tokio::sync::broadcast::error::RecvError::Closed) => {
                    let _ = socket.send(close(1000, "the job has finished")).await;
                    return;
                }
            },
            incoming = socket.recv() => match incoming {
                Some(Ok(Message::Close(_)) | Err(_)) | None => return,
                Some(Ok(_)) => {}
            },
            _ = ping.tick() => {
                if socket.send(Message::Ping(Bytes::new())).await.is_err() {
                    return;
                }
            }
            () = &mut stopping => {
                let _ = socket.send(close(1001, "the server is shutting down")).await;
                return;
            }
        }
    }
}

/// The body of `POST /equilibrium`: a scenario or a preset (shaping controller).
#[derive(Serialize)]
struct EquilibriumResponse {
    /// The predicted resting values (pose: the equilibrium nearest to the start).
    #[serde(rename = "final")]
    final_state: Final,
    /// Each statement of section III-A at the predicted state.
    equilibrium: Vec<Check>,
    solver: SolverInfo,
}

#[derive(Serialize)]
struct SolverInfo {
    iterations: usize,
    evaluations: usize,
    gradient_norm_n: f64,
    constraint_residual_m: f64,
    neutral_directions: usize,
    distance_from_initial_m: f64,
    note: &'static str,
}

/// Predicts the final state of the shaping controller without integrating: the minimum of the
/// closed-loop potential (eq. 30) on the contact manifold.
#[utoipa::path(post, path = "/api/v1/equilibrium", tag = "equilibrium",
    request_body(content = JobRequest, description = "`{\"scenario\": …}` or `{\"preset\": …}` with the shaping controller"),
    responses((status = 200, description = "The predicted equilibrium", body = Object),
              (status = 400, description = "Malformed body", body = ErrorBody),
              (status = 422, description = "Invalid scenario, or not the shaping controller", body = ErrorBody)))]
async fn equilibrium(
    State(state): State<AppState>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = body_bytes(body, state.max_body_bytes)?;
    let JobInput::Scenario(scenario) = parse_job_input(&body)? else {
        return Err(ApiError::Malformed {
            message: "the body must have `scenario` or `preset`".into(),
        });
    };
    let response = tokio::task::spawn_blocking(move || -> Result<EquilibriumResponse, ApiError> {
        let built = scenario.build()?;
        let refused = |e: sim_core::equilibrium::EquilibriumError| ApiError::InvalidField {
            field: "scenario".into(),
            reason: e.to_string(),
        };
        let prediction = built
            .predict_equilibrium(&EquilibriumOptions::default())
            .map_err(|e| match e {
                sim_core::equilibrium::EquilibriumError::NotShaping { .. } => {
                    ApiError::InvalidField {
                        field: "scenario.controller.law".into(),
                        reason: e.to_string(),
                    }
                }
                other => refused(other),
            })?;
        let o = prediction.observables(&built.model).map_err(refused)?;
        let report = prediction
            .report(&built.model, SettleBands::default())
            .map_err(refused)?;
        Ok(EquilibriumResponse {
            final_state: Final::of(Some(&o)),
            equilibrium: Check::all_of(&report),
            solver: SolverInfo {
                iterations: prediction.iterations,
                evaluations: prediction.evaluations,
                gradient_norm_n: prediction.gradient_norm_n,
                constraint_residual_m: prediction.constraint_residual_m,
                neutral_directions: prediction.neutral_directions,
                distance_from_initial_m: prediction.distance_from_initial_m,
                note: "forces and angles are those of every equilibrium; the equilibria form a family along the neutral directions (the grasp moving rigidly), and the pose given is the member nearest to the start",
            },
        })
    })
    .await
    .map_err(ApiError::internal)??;
    Ok(Json(response).into_response())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_cells_respect_quotes_and_json_rows_type_their_cells() {
        assert_eq!(csv_cells("1,\"a, b\",,x"), vec!["1", "a, b", "", "x"]);
        assert_eq!(csv_cells("\"say \"\"hi\"\"\""), vec!["say \"hi\""]);
        assert_eq!(json_row("1.5,,finished", true), "\n[1.5,null,\"finished\"]");
        assert_eq!(json_row("2", false), ",\n[2.0]");
    }

    #[test]
    fn tokens_compare_equal_only_when_equal() {
        assert!(constant_time_eq(b"secret", b"secret"));
        assert!(!constant_time_eq(b"secret", b"secreT"));
        assert!(!constant_time_eq(b"secret", b"secret!"));
    }
}
