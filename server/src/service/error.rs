//! `ApiError`: the one error type of the service; it maps every failure to an HTTP status and the
//! stable JSON body `{"error": {"code", "message", "field"}}`, and is logged once, where it is
//! turned into a response.

use axum::Json;
use axum::http::{HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use sim_core::scenario::ScenarioError;

use crate::outputs::sweep_plot::PlotError;
use crate::service::jobs::error::JobError;
use crate::service::live::error::LiveError;
use crate::service::shed::{Overloaded, RETRY_AFTER_SECS};
use crate::service::store::StoreError;

/// Why a request failed. The variant decides the status; the message is safe to show (no
/// internal detail: storage failures are logged in full and answered with a generic message).
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    /// 400: the body is not JSON, or not of the expected shape (no scenario field to blame).
    #[error("{message}")]
    Malformed {
        /// What the parser said.
        message: String,
    },
    /// 400: a request header that is missing or not of its documented form (e.g. the headers
    /// of a WebSocket upgrade).
    #[error("{header}: {reason}")]
    BadHeader {
        /// The header, e.g. `Sec-WebSocket-Key`.
        header: String,
        /// What it must be.
        reason: String,
    },
    /// 422: a well-formed scenario or sweep that sim-core's validation refused.
    #[error("{0}")]
    Invalid(#[from] ScenarioError),
    /// 422: a request field (not a scenario field) out of range.
    #[error("{field}: {reason}")]
    InvalidField {
        /// The field, e.g. `limit`.
        field: String,
        /// What it must be.
        reason: String,
    },
    /// 405: a method the route does not have (the response's `Allow` header lists those it has).
    #[error("this method is not allowed on this route")]
    MethodNotAllowed,
    /// 404: no such job, preset or route.
    #[error("{what} not found")]
    NotFound {
        /// What was looked for, e.g. `job 7f3a…`.
        what: String,
    },
    /// 409: the request conflicts with the resource's state (e.g. cancelling a finished job).
    #[error("{0}")]
    Conflict(String),
    /// 401: a request that changes something lacks the bearer token, or has a wrong one.
    #[error("a valid bearer token is required (Authorization: Bearer …)")]
    Unauthorized,
    /// 413: the body is larger than the configured limit.
    #[error("the request body is larger than the limit of {limit_bytes} bytes")]
    TooLarge {
        /// The limit.
        limit_bytes: usize,
    },
    /// 503 with `Retry-After`: the queue, the live-session pool or the bound of a costly kind
    /// of request is full.
    #[error("{what} is full; retry in {retry_after_secs} s")]
    Busy {
        /// What is full, e.g. `the job queue (1000 jobs)`.
        what: String,
        /// Seconds the client should wait.
        retry_after_secs: u32,
    },
    /// 501: a feature this build does not have (e.g. Rerun recordings without the `rerun`
    /// cargo feature); the message says how to get it.
    #[error("{0}")]
    NotImplemented(String),
    /// 500: storage or another internal failure; the detail is logged, not returned.
    #[error("internal error")]
    Internal(String),
}

impl ApiError {
    /// The HTTP status of this error.
    pub fn status(&self) -> StatusCode {
        match self {
            Self::Malformed { .. } | Self::BadHeader { .. } => StatusCode::BAD_REQUEST,
            Self::Invalid(_) | Self::InvalidField { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            Self::NotFound { .. } => StatusCode::NOT_FOUND,
            Self::MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
            Self::Conflict(_) => StatusCode::CONFLICT,
            Self::Unauthorized => StatusCode::UNAUTHORIZED,
            Self::TooLarge { .. } => StatusCode::PAYLOAD_TOO_LARGE,
            Self::Busy { .. } => StatusCode::SERVICE_UNAVAILABLE,
            Self::NotImplemented(_) => StatusCode::NOT_IMPLEMENTED,
            Self::Internal(_) => StatusCode::INTERNAL_SERVER_ERROR,
        }
    }

    /// The stable machine-readable code, e.g. `invalid_scenario`.
    pub fn code(&self) -> &'static str {
        match self {
            Self::Malformed { .. } => "malformed",
            Self::BadHeader { .. } => "bad_header",
            Self::Invalid(_) => "invalid_scenario",
            Self::InvalidField { .. } => "invalid_field",
            Self::NotFound { .. } => "not_found",
            Self::MethodNotAllowed => "method_not_allowed",
            Self::Conflict(_) => "conflict",
            Self::Unauthorized => "unauthorized",
            Self::TooLarge { .. } => "too_large",
            Self::Busy { .. } => "busy",
            Self::NotImplemented(_) => "not_implemented",
            Self::Internal(_) => "internal",
        }
    }

    /// The offending field's path, when there is one.
    pub fn field(&self) -> Option<&str> {
        match self {
            Self::Invalid(e) => Some(e.field()),
            Self::InvalidField { field, .. } | Self::BadHeader { header: field, .. } => Some(field),
            _ => None,
        }
    }

    /// The JSON body (also sent as the error message of a WebSocket session).
    pub fn body(&self) -> ErrorBody {
        ErrorBody {
            error: ErrorDetail {
                code: self.code().to_owned(),
                message: self.to_string(),
                field: self.field().map(str::to_owned),
            },
        }
    }

    /// A 404 for `what`.
    pub fn not_found(what: impl Into<String>) -> Self {
        Self::NotFound { what: what.into() }
    }

    /// A 500 whose detail goes to the log only.
    pub fn internal(detail: impl std::fmt::Display) -> Self {
        Self::Internal(detail.to_string())
    }
}

/// The error body of every failed request: `{"error": {"code", "message", "field"}}`.
#[derive(Clone, Debug, Serialize, serde::Deserialize, utoipa::ToSchema)]
pub struct ErrorBody {
    /// The error.
    pub error: ErrorDetail,
}

/// Code, message and field of an error.
#[derive(Clone, Debug, Serialize, serde::Deserialize, utoipa::ToSchema)]
pub struct ErrorDetail {
    /// Stable code: `malformed`, `bad_header`, `invalid_scenario`, `invalid_field`, `not_found`,
    /// `method_not_allowed`, `conflict`,
    /// `unauthorized`, `too_large`, `busy`, `not_implemented`, `internal`.
    pub code: String,
    /// Human-readable reason.
    pub message: String,
    /// Path of the offending field (e.g. `object.shape.radius_m`), when there is one.
    pub field: Option<String>,
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        let status = self.status();
        // Logged once, here: server faults as errors with their detail, client faults briefly.
        match &self {
            Self::Internal(detail) => tracing::error!(%detail, "internal error"),
            other => tracing::info!(code = other.code(), message = %other, "request refused"),
        }
        let retry = match &self {
            Self::Busy {
                retry_after_secs, ..
            } => Some(*retry_after_secs),
            _ => None,
        };
        let mut response = (status, Json(self.body())).into_response();
        if let Some(secs) = retry {
            response
                .headers_mut()
                .insert(header::RETRY_AFTER, HeaderValue::from(secs));
        }
        response
    }
}

/// The one place a live session's refusal becomes a status and a body.
impl From<LiveError> for ApiError {
    fn from(e: LiveError) -> Self {
        match e {
            LiveError::Malformed { message } => Self::Malformed { message },
            LiveError::InvalidField { field, reason } => Self::InvalidField { field, reason },
            LiveError::Scenario(e) => Self::Invalid(e),
            LiveError::TooLarge { limit_bytes } => Self::TooLarge { limit_bytes },
            e @ (LiveError::NoRun { .. } | LiveError::Ended | LiveError::NotPaused) => {
                Self::Conflict(e.to_string())
            }
            e @ LiveError::Stepping(_) => Self::internal(e),
            LiveError::ShuttingDown { retry_after_secs } => Self::Busy {
                what: "the server (shutting down)".to_owned(),
                retry_after_secs,
            },
            LiveError::PoolFull {
                max_sessions,
                retry_after_secs,
            } => Self::Busy {
                what: format!("the live-session pool ({max_sessions} sessions)"),
                retry_after_secs,
            },
        }
    }
}

/// The one place a job system's refusal becomes a status and a body.
impl From<JobError> for ApiError {
    fn from(e: JobError) -> Self {
        match e {
            JobError::Invalid(e) => Self::Invalid(e),
            JobError::Limit { field, reason } => Self::InvalidField { field, reason },
            JobError::QueueFull {
                max_queued,
                retry_after_secs,
            } => Self::Busy {
                what: format!("the job queue ({max_queued} jobs)"),
                retry_after_secs,
            },
            e @ (JobError::IdempotencyConflict
            | JobError::AlreadyFinished { .. }
            | JobError::NotFinished { .. }
            | JobError::NotSucceeded { .. }) => Self::Conflict(e.to_string()),
            JobError::NotFound { id } => Self::not_found(format!("job {id}")),
            JobError::NoResult { what, id } => Self::not_found(format!("{what} of job {id}")),
            JobError::NoFigure { name } => Self::not_found(format!("figure {name}")),
            JobError::Store(e) => e.into(),
            e @ (JobError::Render { .. }
            | JobError::NotText { .. }
            | JobError::Summary(_)
            | JobError::Task(_)
            | JobError::Random(_)) => Self::internal(e),
            #[cfg(feature = "rerun")]
            e @ JobError::Recording(_) => Self::internal(e),
        }
    }
}

/// The one place a sweep plot's refusal becomes a status and a body: a column the sweep does
/// not have is a 422 naming the query field (`x`, `y`, `value`).
impl From<PlotError> for ApiError {
    fn from(e: PlotError) -> Self {
        match e.field() {
            Some(field) => Self::InvalidField {
                field: field.to_owned(),
                reason: e.to_string(),
            },
            None => Self::internal(e),
        }
    }
}

/// The one place a shed request becomes a response: 503 with `Retry-After`.
impl From<Overloaded> for ApiError {
    fn from(e: Overloaded) -> Self {
        Self::Busy {
            what: e.what(),
            retry_after_secs: RETRY_AFTER_SECS,
        }
    }
}

/// The one place a storage failure becomes a response: a 500 whose detail is logged only.
impl From<StoreError> for ApiError {
    fn from(e: StoreError) -> Self {
        Self::internal(e)
    }
}
