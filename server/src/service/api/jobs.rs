//! The job handlers: submit (with an `Idempotency-Key`), list, read, cancel and delete.

use std::collections::HashMap;

use axum::Json;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, QueryRejection};
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;

use super::auth::WriteAccess;
use super::body::{JobRequest, body_bytes, parse_job_input};
use crate::service::error::{ApiError, ErrorBody};
use crate::service::jobs::{Job, JobInput};
use crate::service::state::AppState;
use crate::service::store::JobState;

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
pub(super) async fn submit_job(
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
    pub(super) jobs: Vec<Job>,
    /// Pass as `after` for the next page; absent on the last page.
    pub(super) next: Option<String>,
}

/// Lists jobs, oldest first, optionally of one state; paginated by the `after` cursor.
#[utoipa::path(get, path = "/api/v1/jobs", tag = "jobs",
    params(("state" = Option<String>, Query, description = "queued, running, succeeded, failed or canceled"),
           ("limit" = Option<u32>, Query, description = "1 to 1000, default 100"),
           ("after" = Option<String>, Query, description = "The `next` cursor of the previous page")),
    responses((status = 200, description = "A page", body = JobList),
              (status = 422, description = "Bad query", body = ErrorBody)))]
pub(super) async fn list_jobs(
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
pub(super) async fn get_job(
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
pub(super) async fn cancel_job(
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
pub(super) async fn delete_job(
    State(state): State<AppState>,
    _: WriteAccess,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    state.jobs.delete(&id).await?;
    Ok(StatusCode::NO_CONTENT)
}
