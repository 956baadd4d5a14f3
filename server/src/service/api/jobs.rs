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
    params(("Idempotency-Key" = Option<String>, Header, pattern = r"^[!-~](?:[ -~]{0,198}[!-~])?$",
             description = "Makes a retried submission return the same job: 1 to 200 visible ASCII characters (inner spaces allowed)")),
    responses((status = 202, description = "Accepted; `Location` is the job", body = Job,
               headers(("Location" = String, description = "The job's URL"))),
              (status = 400, description = "Malformed body", body = ErrorBody),
              (status = 401, description = "Token required", body = ErrorBody),
              (status = 404, description = "No such preset", body = ErrorBody),
              (status = 409, description = "Idempotency key reused for other content", body = ErrorBody),
              (status = 413, description = "Body too large", body = ErrorBody),
              (status = 422, description = "Invalid scenario or sweep (the field is named), a server limit exceeded, or a bad `Idempotency-Key`", body = ErrorBody),
              (status = 503, description = "Queue full", body = ErrorBody,
               headers(("Retry-After" = u32, description = "Seconds to wait")))),
    security(("bearer" = [])))]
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
            let k = v.to_str().ok().filter(|k| is_idempotency_key(k));
            Some(
                k.ok_or_else(|| ApiError::InvalidField {
                    field: "Idempotency-Key".into(),
                    reason: "must be 1 to 200 visible ASCII characters, inner spaces allowed"
                        .into(),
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

/// Whether `key` is of the documented form: 1 to 200 characters from `' '` to `'~'`, not
/// starting or ending with a space (`^[!-~](?:[ -~]{0,198}[!-~])?$`).
fn is_idempotency_key(key: &str) -> bool {
    (1..=200).contains(&key.len())
        && key.bytes().all(|b| (b' '..=b'~').contains(&b))
        && !key.starts_with(' ')
        && !key.ends_with(' ')
}

/// Whether `cursor` is of the documented form of `after` (`^[0-9]{1,18}$`).
fn is_cursor(cursor: &str) -> bool {
    (1..=18).contains(&cursor.len()) && cursor.bytes().all(|b| b.is_ascii_digit())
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
    params(("state" = Option<JobState>, Query, description = "Only jobs in this state"),
           ("limit" = Option<u32>, Query, minimum = 1, maximum = 1000, description = "1 to 1000, default 100"),
           ("after" = Option<String>, Query, pattern = "^[0-9]{1,18}$", description = "The `next` cursor of the previous page")),
    responses((status = 200, description = "A page", body = JobList),
              (status = 400, description = "A query that is not `key=value` pairs", body = ErrorBody),
              (status = 422, description = "Bad query (the field is named)", body = ErrorBody)))]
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
                .filter(|n| (1..=1000).contains(n) && l.bytes().all(|b| b.is_ascii_digit()))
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
            a.parse::<i64>()
                .ok()
                .filter(|_| is_cursor(a))
                .ok_or_else(|| ApiError::InvalidField {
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
    security(("bearer" = [])))]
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
    security(("bearer" = [])))]
pub(super) async fn delete_job(
    State(state): State<AppState>,
    _: WriteAccess,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    state.jobs.delete(&id).await?;
    Ok(StatusCode::NO_CONTENT)
}

#[cfg(test)]
mod tests {
    use super::{is_cursor, is_idempotency_key};

    #[test]
    fn idempotency_keys_and_cursors_have_their_documented_forms() {
        for ok in ["a", "retry 1", "~!", &"k".repeat(200)] {
            assert!(is_idempotency_key(ok), "{ok}");
        }
        for bad in ["", " a", "a ", "tab\there", "é", &"k".repeat(201)] {
            assert!(!is_idempotency_key(bad), "{bad}");
        }
        assert!(is_cursor("0") && is_cursor("123456789012345678"));
        for bad in ["", "+5", "-1", "1.0", "1234567890123456789"] {
            assert!(!is_cursor(bad), "{bad}");
        }
    }
}
