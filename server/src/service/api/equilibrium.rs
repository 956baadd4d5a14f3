//! `POST /equilibrium`: the shaping controller's resting state predicted without integrating
//! (sim-core's `equilibrium`), with the statements of section III-A checked there.

use axum::Json;
use axum::body::Bytes;
use axum::extract::State;
use axum::extract::rejection::BytesRejection;
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use sim_core::equilibrium::EquilibriumOptions;
use sim_core::observe::SettleBands;

use super::body::{JobRequest, body_bytes, parse_job_input};
use crate::outputs::summary::{Check, Final};
use crate::service::error::{ApiError, ErrorBody};
use crate::service::jobs::JobInput;
use crate::service::state::AppState;

/// The body of `POST /equilibrium`: a scenario or a preset (shaping controller).
#[derive(Serialize)]
pub(super) struct EquilibriumResponse {
    /// The predicted resting values (pose: the equilibrium nearest to the start).
    #[serde(rename = "final")]
    pub(super) final_state: Final,
    /// Each statement of section III-A at the predicted state.
    pub(super) equilibrium: Vec<Check>,
    pub(super) solver: SolverInfo,
}

#[derive(Serialize)]
pub(super) struct SolverInfo {
    pub(super) iterations: usize,
    pub(super) evaluations: usize,
    pub(super) gradient_norm_n: f64,
    pub(super) constraint_residual_m: f64,
    pub(super) neutral_directions: usize,
    pub(super) distance_from_initial_m: f64,
    pub(super) note: &'static str,
}

/// Predicts the final state of the shaping controller without integrating: the minimum of the
/// closed-loop potential (eq. 30) on the contact manifold.
#[utoipa::path(post, path = "/api/v1/equilibrium", tag = "equilibrium",
    request_body(content = JobRequest, description = "`{\"scenario\": …}` or `{\"preset\": …}` with the shaping controller"),
    responses((status = 200, description = "The predicted equilibrium", body = Object),
              (status = 400, description = "Malformed body", body = ErrorBody),
              (status = 422, description = "Invalid scenario, or not the shaping controller", body = ErrorBody)))]
pub(super) async fn equilibrium(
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
