//! `POST /equilibrium`: the shaping controller's resting state predicted without integrating
//! (sim-core's `equilibrium`), with the statements of section III-A checked there.

use crate::outputs::equilibrium::EquilibriumSummary;
use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::response::{IntoResponse, Response};
use sim_core::equilibrium::EquilibriumError;

use super::body::{EquilibriumRequest, body_bytes, parse_scenario_input};
use crate::service::error::{ApiError, ErrorBody};
use crate::service::state::AppState;

/// Predicts the final state of the shaping controller without integrating: the minimum of the
/// closed-loop potential (eq. 30) on the contact manifold.
#[utoipa::path(post, path = "/api/v1/equilibrium", tag = "equilibrium",
    request_body(content = EquilibriumRequest, description = "`{\"scenario\": …}` or `{\"preset\": …}` with the shaping controller"),
    responses((status = 200, description = "The predicted equilibrium", body = Object),
              (status = 400, description = "Malformed body (a sweep included)", body = ErrorBody),
              (status = 401, description = "Token required (a server with `--token`, without `--anonymous-live`)", body = ErrorBody),
              (status = 404, description = "No such preset", body = ErrorBody),
              (status = 413, description = "Body too large", body = ErrorBody),
              (status = 422, description = "Invalid scenario, or not the shaping controller, or no equilibrium found", body = ErrorBody),
              (status = 503, description = "Too many of these at once", body = ErrorBody,
               headers(("Retry-After" = u32, description = "Seconds to wait")))),
    security((), ("bearer" = [])))]
pub(super) async fn equilibrium(
    State(state): State<AppState>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    let body = body_bytes(body, state.max_body_bytes)?;
    let scenario = parse_scenario_input(&body)?;
    let response = tokio::task::spawn_blocking(move || -> Result<EquilibriumSummary, ApiError> {
        let built = scenario.build()?;
        EquilibriumSummary::predict(&built).map_err(|e| match e {
            EquilibriumError::NotShaping { .. } => ApiError::InvalidField {
                field: "scenario.controller.law".into(),
                reason: e.to_string(),
            },
            other => ApiError::InvalidField {
                field: "scenario".into(),
                reason: other.to_string(),
            },
        })
    })
    .await
    .map_err(ApiError::internal)??;
    Ok(Json(response).into_response())
}
